"""The layers of docs/ARCHITECTURE.md: imports point down only, no cycle; the developer
guide's example law works as written."""

import ast
import subprocess
import sys
from pathlib import Path

import pinadapt

PACKAGE = Path(pinadapt.__file__).parent
ROOT = Path(__file__).parents[1]

#: Layer of each top-level part of the package, bottom up.
LAYERS = {
    "errors": 0,
    "version": 0,
    "validation": 0,
    "atomic": 0,
    "logs": 1,
    "model": 1,
    "laws": 2,
    "controller": 3,
    "compiled": 3,
    "sim": 4,
    "studies": 5,
    "output": 6,
    "cli": 7,
    "__init__": 8,
    "__main__": 8,
}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path, module_level_only: bool = False) -> set[str]:
    """pinadapt modules imported by ``path``, outside ``if TYPE_CHECKING:`` blocks."""
    tree = ast.parse(path.read_text())
    package = (
        module_name(path) if path.name == "__init__.py" else module_name(path).rpartition(".")[0]
    )
    found = set()

    def visit(node, top):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            return
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and module_level_only:
            return
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            if target.startswith("pinadapt"):
                found.add(target)
                found.update(f"{target}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("pinadapt"))
        for child in ast.iter_child_nodes(node):
            visit(child, top)

    visit(tree, True)
    return found


def layer(module: str) -> int:
    parts = module.split(".")
    return LAYERS["__init__"] if len(parts) == 1 else LAYERS[parts[1]]


SOURCES = sorted(PACKAGE.rglob("*.py"))
KNOWN = {module_name(p) for p in SOURCES}


def test_every_part_of_the_package_has_a_layer():
    assert {module_name(p).split(".")[1] for p in SOURCES if "." in module_name(p)} <= set(LAYERS)


def test_no_module_imports_from_a_higher_layer():
    upward = []
    for path in SOURCES:
        mine = layer(module_name(path))
        for target in imports(path):
            if target in KNOWN and layer(target) > mine:
                upward.append(f"{module_name(path)} -> {target}")
    assert upward == []


def cycles(graph: dict[str, set[str]]) -> list[str]:
    """The import cycles of ``graph`` (module -> modules it imports), one trail each; a
    package importing its own submodules is not a cycle.
    """
    state: dict[str, int] = {}
    found = []

    def walk(node, trail):
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if nxt == node or nxt.startswith(node + "."):
                continue
            if state.get(nxt) == 1:
                found.append(" -> ".join([*trail, nxt]))
            elif nxt not in state:
                walk(nxt, [*trail, nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            walk(node, [node])
    return found


def test_no_import_cycle_even_through_imports_inside_functions():
    graph = {module_name(p): {t for t in imports(p) if t in KNOWN} for p in SOURCES}
    assert cycles(graph) == []


def test_the_cycle_check_finds_a_planted_cycle():
    graph = {module_name(p): {t for t in imports(p) if t in KNOWN} for p in SOURCES}
    # plant.py importing its subclass's module, as make_plant once did inside a function
    graph["pinadapt.sim.plant"] = graph["pinadapt.sim.plant"] | {"pinadapt.sim.mujoco_plant"}
    found = cycles(graph)
    assert found and any("pinadapt.sim.mujoco_plant -> pinadapt.sim.plant" in c for c in found)
    # a package importing its own submodule is not one
    assert cycles({"a": {"a.b"}, "a.b": set()}) == []


def test_the_law_of_the_contributing_guide_works_as_written():
    guide = (ROOT / "CONTRIBUTING.md").read_text()
    code = guide.split("```python")[1].split("```")[0]
    code = "\n".join(line[3:] for line in code.splitlines())  # the block is indented
    code = code.replace("from ..validation", "from pinadapt.validation")
    code = code.replace("from .law", "from pinadapt.laws.law")
    check = code + (
        "\nimport numpy as np, pinadapt\n"
        "from pinadapt.laws import describe_laws, make_law\n"
        "assert 'leaky' in [law['name'] for law in describe_laws()]\n"
        "law = make_law('leaky', rate=2.0)\n"
        "law.reset(np.ones(2)); law.update(np.zeros(2), 0.5)\n"
        "assert np.allclose(law.estimate, 1.0)\n"
        "law.update(np.array([1.0, -1.0]), 0.5)\n"
        "assert np.allclose(law.estimate, [1.5, 0.5])\n"
        "from pinadapt.studies.scenario import Scenario, simulate_scenario\n"
        "robot = pinadapt.load_robot('two_link')\n"
        "results, _ = simulate_scenario(robot, ['leaky'], Scenario(duration=0.2))\n"
        "assert results['leaky'].completed\n"
    )
    run = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
