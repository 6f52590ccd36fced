"""Mutation testing of pinadapt's core: does the test suite notice small bugs.

For every module of the core, each mutation site inside a function or method body
(an arithmetic, comparison or boolean operator swapped, a number changed by one, a
boolean flipped, a `not` or unary minus dropped, a keyword argument dropped, a returned
value replaced by None) makes one mutant. A mutant is run in a forked copy of one
Python process that imported pinadapt and the tests once: the mutated function's code
object replaces the original (`function.__code__`), then the tests that call that
function (found by one traced run of TEST_FILES) run with `-x`, quickest first. A mutant is
killed when a test fails or it exceeds the timeout (20 s + 5 x its tests' traced time).
The Python control period and plant run by default (PINADAPT_COMPILED=0): the optional
compiled extension would otherwise replace the mutated code. The branches that drive the
compiled period are run by tests/test_compiled.py, which asks for it (compiled=True) beside
the Python one; without the extension built (`make compiled`) they survive.
The trace is kept in .cache/mutation/, keyed by the sources, the tests and this driver.

Equivalent mutants that no test can kill are listed, each with its reason, in
tools/mutation_skip.txt (key: `path::qualname::mutation`); they are not counted.

Usage: python tools/mutation.py [module-substring ...] [--survivors] [--tests=a.py,b.py]
(modules in the order given; none: the whole core in CORE's order)
(--tests: trace only these test files, for a quick look at one module.)
Prints one line per module, `path: KILLED/TOTAL (SCORE %)`, then `total: ...`.
"""

from __future__ import annotations

import ast
import copy
import hashlib
import importlib
import json
import os
import signal
import sys
import tempfile
import time
import types
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
SKIP_FILE = ROOT / "tools" / "mutation_skip.txt"

# The core, and the test files whose tests may cover it (the reference runs, notebooks, CLI,
# figures and sweeps are left out: slow, and they only repeat what these check).
CORE = [
    "pinadapt/model/regressor.py",
    "pinadapt/model/friction.py",
    "pinadapt/model/urdf.py",
    "pinadapt/model/building.py",
    "pinadapt/model/mimic.py",
    "pinadapt/model/xmltree.py",
    "pinadapt/model/base_parameters.py",
    "pinadapt/model/filtered.py",
    "pinadapt/laws/law.py",
    "pinadapt/laws/exponential.py",
    "pinadapt/laws/slotine_li.py",
    "pinadapt/laws/stacked.py",
    "pinadapt/laws/composite.py",
    "pinadapt/laws/fixed.py",
    "pinadapt/laws/natural.py",
    "pinadapt/laws/barrier.py",
    "pinadapt/laws/barrier_natural.py",
    "pinadapt/laws/pseudo_inertia.py",
    "pinadapt/laws/robust.py",
    "pinadapt/controller/adaptive.py",
    "pinadapt/controller/period.py",
    "pinadapt/controller/diagnostics.py",
    "pinadapt/controller/gains.py",
    "pinadapt/sim/plant.py",
    "pinadapt/sim/closed_loop.py",
    "pinadapt/sim/metrics.py",
    "pinadapt/controller/margins.py",
    "pinadapt/controller/design.py",
    "pinadapt/sim/convergence.py",
]
TEST_FILES = [
    "test_regressor.py",
    "test_base_parameters.py",
    "test_robot.py",
    "test_robot_errors.py",
    "test_urdf_loader.py",
    "test_mimic.py",
    "test_laws.py",
    "test_units.py",
    "test_composite.py",
    "test_law_consistent.py",
    "test_law_barrier.py",
    "test_law_barrier_natural.py",
    "test_law_robust.py",
    "test_controller.py",
    "test_plant.py",
    "test_reliability.py",  # the plant's Coulomb chatter and sub-step cap
    "test_simulate.py",
    "test_metrics.py",
    "test_margins.py",
    "test_convergence.py",
    "test_compiled.py",  # the compiled branches of the controller and plant (compiled=True)
]

BINOPS = {
    ast.Add: ast.Sub,
    ast.Sub: ast.Add,
    ast.Mult: ast.Div,
    ast.Div: ast.Mult,
    ast.FloorDiv: ast.Div,
    ast.Mod: ast.Div,
    ast.Pow: ast.Mult,
}
CMPOPS = {
    ast.Lt: ast.LtE,
    ast.LtE: ast.Lt,
    ast.Gt: ast.GtE,
    ast.GtE: ast.Gt,
    ast.Eq: ast.NotEq,
    ast.NotEq: ast.Eq,
    ast.Is: ast.IsNot,
    ast.IsNot: ast.Is,
    ast.In: ast.NotIn,
    ast.NotIn: ast.In,
}


@dataclass
class Mutant:
    """One mutation: where (function qualname, line) and what (a readable label)."""

    path: str
    qualname: str
    line: int
    label: str
    code: types.CodeType
    accessor: str = "fget"  # a property's fget or fset (both carry the property's qualname)

    @property
    def key(self) -> str:
        """The mutant's name in the skip file."""
        return f"{self.path}::{self.qualname}::{self.label}"


def sites(func: ast.AST):
    """Yield (node, label, mutate) for each mutation site in a function body."""
    body_nodes = [n for stmt in func.body for n in ast.walk(stmt)]  # type: ignore[attr-defined]
    for node in body_nodes:
        if isinstance(node, ast.BinOp) and type(node.op) in BINOPS:
            new = BINOPS[type(node.op)]
            yield node, f"{type(node.op).__name__}->{new.__name__}", ("op", new())
        elif isinstance(node, ast.Compare):
            for i, op in enumerate(node.ops):
                if type(op) in CMPOPS:
                    new = CMPOPS[type(op)]
                    label = f"{type(op).__name__}->{new.__name__}#{i}"
                    yield node, label, ("cmp", i, new())
        elif isinstance(node, ast.BoolOp):
            new = ast.Or if isinstance(node.op, ast.And) else ast.And
            yield node, f"{type(node.op).__name__}->{new.__name__}", ("op", new())
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.Not, ast.USub)):
            yield node, f"drop {type(node.op).__name__}", ("unary",)
        elif isinstance(node, ast.Constant) and type(node.value) in (int, float):
            yield node, f"{node.value!r}->{node.value + 1!r}", ("value", node.value + 1)
        elif isinstance(node, ast.Constant) and type(node.value) is bool:
            yield node, f"{node.value}->{not node.value}", ("value", not node.value)
        elif isinstance(node, ast.Call):
            for i, kw in enumerate(node.keywords):
                if kw.arg is not None:
                    yield node, f"drop {kw.arg}=", ("kw", i)
        elif isinstance(node, ast.Return) and node.value is not None:
            if not (isinstance(node.value, ast.Constant) and node.value.value is None):
                yield node, "return None", ("return",)


def apply(node: ast.AST, how: tuple) -> None:
    """Mutate node in place."""
    kind = how[0]
    if kind == "op":
        node.op = how[1]  # type: ignore[attr-defined]
    elif kind == "cmp":
        node.ops[how[1]] = how[2]  # type: ignore[attr-defined]
    elif kind == "unary":
        operand = node.operand  # type: ignore[attr-defined]
        node.__class__ = type(operand)
        node.__dict__.update(operand.__dict__)
    elif kind == "value":
        node.value = how[1]  # type: ignore[attr-defined]
    elif kind == "kw":
        del node.keywords[how[1]]  # type: ignore[attr-defined]
    elif kind == "return":
        node.value = ast.Constant(None)  # type: ignore[attr-defined]


def functions(tree: ast.Module):
    """Yield (qualname, node) for module-level functions and (nested) class methods."""

    def walk(body, prefix):
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                yield prefix + node.name, node
            elif isinstance(node, ast.ClassDef):
                yield from walk(node.body, prefix + node.name + ".")

    yield from walk(tree.body, "")


def accessor(func: ast.AST) -> str:
    """A property setter (`@name.setter`) is its "fset", any other function "fget"."""
    for decorator in func.decorator_list:  # type: ignore[attr-defined]
        if isinstance(decorator, ast.Attribute) and decorator.attr == "setter":
            return "fset"
    return "fget"


def find_codes(code: types.CodeType, qualname: str) -> list[types.CodeType]:
    """The code objects named qualname inside a compiled module, in source order (a
    property's getter and setter share one qualname).
    """
    found = []
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            if const.co_qualname == qualname:
                found.append(const)
            found.extend(find_codes(const, qualname))
    return found


def mutants(path: str) -> list[Mutant]:
    """Every mutant of one module, compiled."""
    file = SRC / path
    source = file.read_text()
    tree = ast.parse(source)
    out = []
    named = list(functions(tree))
    for position, (qualname, func) in enumerate(named):
        same = [q for q, _ in named[:position]].count(qualname)  # a setter after its getter
        for index, (node, label, how) in enumerate(list(sites(func))):
            mutated = copy.deepcopy(tree)
            target = list(functions(mutated))[position][1]
            mutated_node = list(sites(target))[index][0]
            apply(mutated_node, how)
            ast.fix_missing_locations(mutated)
            try:
                codes = find_codes(compile(mutated, str(file), "exec"), qualname)
            except (SyntaxError, ValueError):
                continue
            if len(codes) > same:
                line = node.lineno  # type: ignore[attr-defined]
                role = accessor(func)
                name = f"L{line} {label}"
                out.append(Mutant(path, qualname, line, name, codes[same], role))
    return out


def live_function(module: types.ModuleType, qualname: str, role: str = "fget"):
    """The function object behind qualname in an imported module (unwrapping decorators;
    role picks a property's getter or setter).
    """
    obj = module
    for part in qualname.split("."):
        obj = vars(obj)[part] if isinstance(obj, type) else getattr(obj, part)
        if isinstance(obj, (staticmethod, classmethod)):
            obj = obj.__func__
        elif isinstance(obj, property):
            obj = getattr(obj, role)
    while hasattr(obj, "__wrapped__"):
        obj = obj.__wrapped__
    return obj


def run_pytest(args: list[str]) -> int:
    """Pytest's exit status on args, its output discarded."""
    import pytest

    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), 1)
        os.dup2(devnull.fileno(), 2)
        return int(pytest.main(["-q", "-x", "-p", "no:cacheprovider", "-p", "no:randomly", *args]))


def in_child(job, timeout: float) -> tuple[int, float]:
    """Run job() in a forked process; its exit status (or -1 on timeout) and duration."""
    start = time.monotonic()
    pid = os.fork()
    if pid == 0:
        try:
            status = job()
        except BaseException:
            status = 3
        os._exit(status)
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status), time.monotonic() - start
        if time.monotonic() - start > timeout:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return -1, time.monotonic() - start
        time.sleep(0.02)


def trace(out: str, test_files: list[str]) -> int:
    """Run the test files, recording which tests call which core functions, and how long
    each test takes.
    """
    import threading

    import pytest

    targets = {str(SRC / path): path for path in CORE}
    calls: dict[str, set[str]] = {}
    durations: dict[str, float] = {}
    current = [""]

    class Recorder:
        @pytest.hookimpl(hookwrapper=True)
        def pytest_runtest_protocol(self, item):
            current[0], start = item.nodeid, time.monotonic()
            yield
            current[0], durations[item.nodeid] = "", time.monotonic() - start

    def profile(frame, event, arg):
        if event == "call" and current[0]:
            path = targets.get(frame.f_code.co_filename)
            if path is not None:
                calls.setdefault(f"{path}::{frame.f_code.co_qualname}", set()).add(current[0])

    sys.setprofile(profile)
    threading.setprofile(profile)
    files = [str(ROOT / "tests" / name) for name in test_files]
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), 1)
        status = pytest.main(["-q", "-p", "no:cacheprovider", *files], plugins=[Recorder()])
    sys.setprofile(None)
    record = {"calls": {k: sorted(v) for k, v in calls.items()}, "durations": durations}
    Path(out).write_text(json.dumps(record))
    return int(status)


def traced(test_files: list[str]) -> dict:
    """The trace of test_files: read from .cache/mutation/ when the sources, the tests and
    this driver are unchanged since it was recorded, else recorded (and kept) anew.
    """
    digest = hashlib.sha256("\n".join(test_files).encode())
    for file in sorted([*SRC.rglob("*.py"), *(ROOT / "tests").rglob("*.py"), Path(__file__)]):
        digest.update(str(file.relative_to(ROOT)).encode() + b"\0" + file.read_bytes())
    cache = ROOT / ".cache" / "mutation" / f"trace-{digest.hexdigest()[:16]}.json"
    if cache.exists():
        return json.loads(cache.read_text())
    cache.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile(suffix=".json") as tmp:
        status, _ = in_child(lambda: trace(tmp.name, test_files), 3600)
        if status != 0:
            raise SystemExit(f"the clean test run fails (pytest status {status})")
        record = json.loads(Path(tmp.name).read_text())
    cache.write_text(json.dumps(record))
    return record


def covering_tests(calls: dict[str, list[str]], path: str, qualname: str) -> list[str]:
    """Tests that call qualname or a function nested in it."""
    tests: set[str] = set()
    key = f"{path}::{qualname}"
    for name, ids in calls.items():
        if name == key or name.startswith(key + ".<locals>."):
            tests.update(ids)
    return sorted(tests)


def load_skips() -> dict[str, str]:
    """The reviewed equivalent mutants: key -> reason."""
    skips = {}
    if SKIP_FILE.exists():
        for line in SKIP_FILE.read_text().splitlines():
            if line.strip() and not line.startswith("#"):
                key, _, reason = line.partition(" # ")
                if not reason.strip():
                    raise SystemExit(f"{SKIP_FILE}: no reason given for {key}")
                skips[key.strip()] = reason.strip()
    return skips


def campaign(path: str, record: dict, skips: dict[str, str], verbose: bool):
    """Killed and total counts of one module; prints survivors when verbose."""
    module = importlib.import_module(path[:-3].replace("/", "."))
    killed = total = 0
    for mutant in mutants(path):
        if mutant.key in skips:
            continue
        total += 1
        # Quickest first: with -x a killed mutant stops at its first failing test.
        durations = record["durations"]
        tests = sorted(
            covering_tests(record["calls"], path, mutant.qualname),
            key=lambda test: durations.get(test, 1.0),
        )
        if not tests:
            if verbose:
                print(f"  survived (no test calls it) {mutant.key}", flush=True)
            continue
        function = live_function(module, mutant.qualname, mutant.accessor)
        timeout = 20.0 + 5 * sum(durations.get(test, 1.0) for test in tests)

        def job(function=function, mutant=mutant, tests=tests):
            function.__code__ = mutant.code
            return run_pytest(tests)

        status, _ = in_child(job, timeout)
        if status != 0:
            killed += 1
        elif verbose:
            print(f"  survived {mutant.key}", flush=True)
    return killed, total


def main(argv: list[str]) -> int:
    """Run the campaign over the core (or the modules named in argv)."""
    if "-h" in argv or "--help" in argv:
        print(__doc__)
        return 0
    unknown = [
        a for a in argv if a.startswith("-") and a != "--survivors" and not a.startswith("--tests=")
    ]
    if unknown:
        raise SystemExit(f"unknown options {unknown}: see --help")
    verbose = "--survivors" in argv
    chosen = [a.split("=", 1)[1].split(",") for a in argv if a.startswith("--tests=")]
    test_files = chosen[0] if chosen else TEST_FILES
    wanted = [a for a in argv if not a.startswith("--")]
    missing = [w for w in wanted if not any(w in path for path in CORE)]
    if missing:
        raise SystemExit(f"no module of the core matches {missing}; the core: {CORE}")
    sys.path.insert(0, str(SRC))
    sys.path.insert(0, str(ROOT / "tests"))
    os.chdir(ROOT)
    skips = load_skips()
    import pytest  # noqa: F401  (imported once, shared by every forked run)

    # The Python period and plant are what is mutated: the compiled extension, when installed,
    # would run instead and hide every mutant of the Python code it replaces.
    os.environ["PINADAPT_COMPILED"] = "0"
    import pinadapt.compiled

    if pinadapt.compiled.default is not False:
        raise SystemExit("PINADAPT_COMPILED=0 did not select the Python period")
    if pinadapt.compiled.unavailable_reason() is not None:
        print(
            f"# {pinadapt.compiled.unavailable_reason()}: the compiled branches of the controller"
            " and plant (tests/test_compiled.py, compiled=True) are not run and survive",
            file=sys.stderr,
        )

    for name in ["conftest", "helpers", *test_files]:  # imported once, not once per mutant
        importlib.import_module(name.removesuffix(".py"))
    start = time.monotonic()
    record = traced(test_files)
    print(f"# trace: {time.monotonic() - start:.0f} s", file=sys.stderr, flush=True)
    all_killed = all_total = 0
    chosen_paths = [path for w in wanted for path in CORE if w in path] if wanted else CORE
    for path in dict.fromkeys(chosen_paths):  # in the order asked for, each once
        begun = time.monotonic()
        killed, total = campaign(path, record, skips, verbose)
        all_killed += killed
        all_total += total
        print(f"src/{path}: {killed}/{total} ({100 * killed / max(total, 1):.1f} %)", flush=True)
        print(f"# src/{path}: {time.monotonic() - begun:.0f} s", file=sys.stderr, flush=True)
    score = 100 * all_killed / max(all_total, 1)
    print(f"total: {all_killed}/{all_total} ({score:.1f} %)")
    print(f"# {time.monotonic() - start:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
