"""Mutation testing with mutmut 3: does the test suite notice small bugs in a module.

``mutmut run`` (configured in pyproject.toml, ``[tool.mutmut]``) copies the package and the
tests into mutants/, makes every mutant of every function and method (mutmut's operators),
traces once which tests call which function, and runs each mutant of the chosen modules
against those tests. mutmut remembers its results in mutants/ and runs again only what
changed. Equivalent mutants are excluded where they live, with ``# pragma: no mutate`` and
the reason on that line.

Then one line per module: killed / all mutants (survived, no tests, timeout and the rest
count against), the lines under ``pragma: no mutate``, and a total.

Usage: python tools/mutation.py [MODULE ...] [--survivors] [--report]
  MODULE: a path under src/pinadapt (``laws/exponential.py``, or ``laws/exponential``);
  none: every module. --survivors: list the mutants that were not killed (``mutmut show
  NAME`` prints one). --report: read mutmut's results only, run nothing.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "pinadapt"
MUTANTS = ROOT / "mutants" / "src" / "pinadapt"
PRAGMA = "pragma: no mutate"


def modules(chosen: list[str]) -> list[str]:
    """The modules (paths under src/pinadapt) asked for, every module when none is."""
    every = sorted(str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py"))
    if not chosen:
        return every
    found = []
    for name in chosen:
        path = name if name.endswith(".py") else f"{name}.py"
        if path not in every:
            raise SystemExit(f"mutation: no module src/pinadapt/{path}")
        found.append(path)
    return found


def pattern(module: str) -> list[str]:
    """mutmut's name patterns of a module's mutants: its functions and its methods."""
    dotted = "pinadapt." + module.removesuffix(".py").replace("/", ".")
    dotted = dotted.removesuffix(".__init__")
    return [f"{dotted}.x_*", f"{dotted}.xǁ*"]


def results(module: str) -> dict[str, int | None]:
    """Mutant name -> mutmut's exit code of its tests (None: not run yet)."""
    meta = MUTANTS / f"{module}.meta"
    if not meta.is_file():
        return {}
    return json.loads(meta.read_text(encoding="utf-8"))["exit_code_by_key"]


def pragma_share(module: str) -> tuple[int, int]:
    """(lines with ``pragma: no mutate``, lines of code) of a module."""
    lines = [line.strip() for line in (PACKAGE / module).read_text(encoding="utf-8").splitlines()]
    code = [line for line in lines if line and not line.startswith("#")]
    return sum(PRAGMA in line for line in code), len(code)


def report(chosen: list[str], survivors: bool) -> int:
    """Print a line per module and the total; 1 when a mutant was not run."""
    from mutmut.stats import status_by_exit_code  # what each exit code of a mutant's tests means

    total: Counter = Counter()
    missing = 0
    for module in chosen:
        codes = results(module)
        if not codes:
            continue
        counts = Counter(status_by_exit_code[c] for c in codes.values())
        missing += counts["not checked"]
        total += counts
        killed, count = counts["killed"], sum(counts.values())
        against = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()) if k != "killed")
        marked, lines = pragma_share(module)
        print(
            f"{module}: {killed}/{count} ({100 * killed / count:.1f} %)"
            f"{'; ' + against if against else ''}; pragma {marked}/{lines} lines",
            flush=True,
        )
        if survivors:
            for name, c in codes.items():
                if status_by_exit_code[c] != "killed":
                    print(f"    {status_by_exit_code[c]}: {name}")
    count = sum(total.values())
    if count:
        print(f"total: {total['killed']}/{count} ({100 * total['killed'] / count:.1f} %)")
    return 1 if missing else 0


def main(argv: list[str] | None = None) -> int:
    """Run mutmut over the modules asked for (unless --report), then print the scores."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", help="paths under src/pinadapt (default: all)")
    parser.add_argument("--survivors", action="store_true", help="list the mutants not killed")
    parser.add_argument("--report", action="store_true", help="read the results, run nothing")
    args = parser.parse_args(argv)
    chosen = modules(args.modules)
    if not args.report:
        names = [p for module in chosen for p in pattern(module)]
        run = subprocess.run([sys.executable, "-m", "mutmut", "run", *names], cwd=ROOT)
        if run.returncode not in (0, 1):  # 1: some mutant survived
            print(f"mutation: mutmut run stopped with status {run.returncode}", file=sys.stderr)
            return run.returncode
    return report(chosen, args.survivors)


if __name__ == "__main__":
    sys.exit(main())
