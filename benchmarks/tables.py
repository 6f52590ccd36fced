"""The measured tables of the user guide: each one is a file in docs/tables/ that one command
writes, and the guide includes the file (no number is typed into a page by hand).

The quick tables (seconds to a minute each) are written and checked here:

    python benchmarks/tables.py [NAME ...]          # write them (make tables)
    python benchmarks/tables.py --check [NAME ...]  # rerun them, compare (make docs)

``--check`` reruns each table and compares every number with the stored one: a number drifts
when it differs by more than the table's relative tolerance plus half a unit of its last
printed digit; the words of every cell must be the same. It exits 1 naming each drifted cell.
The slow tables (the robot matrices, the consistency and drift studies, the sweep engines)
are written by their own benchmark script with ``--table`` (:func:`write_table`), and each
file says the command, the commit and the date it was measured on.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the command runs (pinadapt.cli)

import argparse
import datetime
import json
import re
import subprocess
import sys
import tempfile
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TABLES = ROOT / "docs" / "tables"
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?", re.IGNORECASE)


def provenance(command: str) -> str:
    """The line under a table: the command that wrote it, the commit and the date (UTC)."""

    def git(*args: str) -> str:
        done = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True)
        return done.stdout.strip() if done.returncode == 0 else ""

    commit = git("rev-parse", "--short", "HEAD") or "unknown"
    if git("status", "--porcelain", "--untracked-files=no", "src"):
        commit += " with changes to src/"
    day = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    return f"*Written by `{command}` at commit {commit}, {day}.*"


def invoked() -> str:
    """This script's command line as typed, without its ``--table NAME``."""
    args, skip = [], False
    for arg in sys.argv[1:]:
        if skip or arg.startswith("--table"):
            skip = arg == "--table"
            continue
        args.append(arg)
    script = Path(sys.argv[0]).resolve()
    shown = script.relative_to(ROOT) if script.is_relative_to(ROOT) else script
    return " ".join(["python", str(shown), *args])


def write_table(name: str, table: str, command: str, note: str = "") -> Path:
    """Write ``docs/tables/<name>.md`` whole: the table, ``note`` (a paragraph under it)
    and its :func:`provenance`.
    """
    from pinadapt.atomic import write_text

    TABLES.mkdir(parents=True, exist_ok=True)
    parts = [table.strip(), ""] + ([note.strip(), ""] if note else []) + [provenance(command)]
    return write_text(TABLES / f"{name}.md", "\n".join(parts) + "\n")


def _rows(table: str) -> list[list[str]]:
    lines = [line for line in table.splitlines() if line.startswith("|")]
    return [[cell.strip() for cell in line.strip("|").split("|")] for line in lines[2:]]


def drifted(stored: str, fresh: str, rel: float) -> list[str]:
    """The cells of ``stored`` that ``fresh`` does not reproduce (see the module)."""
    old, new = _rows(stored), _rows(fresh)
    if len(old) != len(new):
        return [f"{len(old)} rows stored, {len(new)} measured"]
    problems = []
    for old_row, new_row in zip(old, new, strict=True):
        for column, (a, b) in enumerate(zip(old_row, new_row, strict=False)):
            if _NUMBER.sub("#", a) != _NUMBER.sub("#", b):
                problems.append(f"row {old_row[0]!r}, column {column + 1}: {a!r} is now {b!r}")
                continue
            for x, y in zip(_NUMBER.findall(a), _NUMBER.findall(b), strict=True):
                if abs(float(x) - float(y)) > rel * abs(float(y)) + _half_unit(x):
                    problems.append(
                        f"row {old_row[0]!r}, column {column + 1}: {x} is now {y} "
                        f"(tolerance {rel:g} relative)"
                    )
    return problems


def _half_unit(printed: str) -> float:
    """Half a unit of the last digit ``printed`` shows (its rounding)."""
    mantissa, _, exponent = printed.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 0.5 * 10.0 ** (int(exponent or 0) - decimals)


def _cli(*args: str) -> None:
    import contextlib
    import io

    from pinadapt.cli import main

    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        code = main(list(args))
    if code != 0:
        raise SystemExit(f"pinadapt {' '.join(args)} exited with {code}")


# --- the quick tables ---------------------------------------------------------------------

TABLE5_MEASURES = {
    "max abs error [rad]": "max_abs_error",
    "2-norm of sampled error": "error_norm_sampled",
    "RMS error [rad]": "error_rms",
    "2-norm of sampled effort": "effort_norm_sampled",
}


def _g(value: float | None, digits: int = 4) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def table5() -> str:
    """Table 5 ours beside the printed one (`pinadapt reproduce`, 6-parameter model)."""
    with tempfile.TemporaryDirectory() as tmp:
        _cli("reproduce", "--no-figures", "--out", tmp)
        document = json.loads((Path(tmp) / "metrics.json").read_text())
    ours, paper = document["cases"], document["paper"]
    lines = [
        "| measure | joint | Case 1 ours | Case 1 paper | Case 2 ours | Case 2 paper |",
        "|---|---|---|---|---|---|",
    ]
    for label, key in TABLE5_MEASURES.items():
        for j in range(2):
            cells = [label, str(j + 1)]
            for law in ("exponential", "slotine-li"):
                printed = paper[law].get(key)
                cells += [_g(ours[law][key][j]), _g(printed[j] if printed else None, 6)]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def table5_mujoco() -> str:
    """Table 5 on the internal plant and on MuJoCo (`pinadapt reproduce --plant mujoco`)."""
    with tempfile.TemporaryDirectory() as tmp:
        _cli("reproduce", "--plant", "mujoco", "--no-figures", "--out", tmp)
        document = json.loads((Path(tmp) / "metrics.json").read_text())
    internal, mujoco = document["internal_plant"]["cases"], document["cases"]
    lines = [
        "| measure | joint | Case 1 internal | Case 1 MuJoCo | Case 2 internal | Case 2 MuJoCo |",
        "|---|---|---|---|---|---|",
    ]
    for label, key in TABLE5_MEASURES.items():
        for j in range(2):
            cells = [label, str(j + 1)]
            for law in ("exponential", "slotine-li"):
                cells += [_g(internal[law][key][j]), _g(mujoco[law][key][j])]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


MARGIN_ROBOTS = ("two_link", "ur5", "panda")
MARGIN_LAWS = ("exponential", "slotine-li", "barrier-natural")


def margins() -> str:
    """`pinadapt check`'s sampled-loop margins of the default design on the reference
    robots, for the default laws and the consistent one.
    """
    import pinadapt
    from pinadapt.studies.scenario import (
        Scenario,
        build_controllers,
        build_scenario,
        scenario_margins,
    )

    lines = [
        "| robot | law | rho_K (< 1) | where (joint, parameter) | mu (< 2) | gain reference |",
        "|---|---|---|---|---|---|",
    ]
    for name in MARGIN_ROBOTS:
        robot = pinadapt.load_robot(name)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            parts = build_scenario(robot, Scenario())
            controllers = build_controllers(list(MARGIN_LAWS), parts)
            found = scenario_margins(controllers, parts, Scenario())
        for law, margin in found.items():
            lines.append(
                f"| {name} | {law} | {margin.rho_K:.3g} | {margin.rho_joint}, "
                f"{margin.rho_parameter} | {margin.mu:.3g} | {parts.scaling.reference:.4g} |"
            )
    return "\n".join(lines)


def convergence() -> str:
    """Do the estimates learn the plant: the default scenario on UR5, 5 s (`pinadapt run`)."""
    with tempfile.TemporaryDirectory() as tmp:
        _cli(
            "run", "--robot", "ur5", "--law", "exponential", "--law", "composite", "--law",
            "none", "--duration", "5", "--no-figures", "--out", tmp,
        )  # fmt: skip
        cases = json.loads((Path(tmp) / "metrics.json").read_text())["cases"]
    lines = [
        "| law | final_relative_error_base | final_relative_error_friction | "
        "final_prediction_error [N m] |",
        "|---|---|---|---|",
    ]
    for law, found in cases.items():
        lines.append(
            f"| {law} | {100 * found['final_relative_error_base']:.3g} % | "
            f"{100 * found['final_relative_error_friction']:.3g} % | "
            f"{found['final_prediction_error']:.3g} |"
        )
    return "\n".join(lines)


def paper_friction() -> str:
    """Friction estimates at 3 s of the paper's protocol, three laws, against Table 3."""
    import numpy as np

    from pinadapt.laws import CompositeLaw
    from pinadapt.studies import paper

    true = np.concatenate([paper.TABLE3_VISCOUS, paper.TABLE3_COULOMB])
    lines = ["| law | Fv1, Fv2, Fc1, Fc2 at 3 s | relative error |", "|---|---|---|"]
    for law in (CompositeLaw(), "slotine-li", "exponential"):
        estimate = paper.simulate_paper_case(law).friction_estimate[-1]
        error = np.linalg.norm(estimate - true) / np.linalg.norm(true)
        name = law if isinstance(law, str) else f"{law.name} (Gamma 1)"
        lines.append(f"| {name} | {', '.join(f'{v:.3f}' for v in estimate)} | {error:.1%} |")
    return "\n".join(lines)


IDENTIFY_OPTIONS = ("--duration", "20", "--mass-scale", "1.5", "--noise-position", "1e-4")


def identification() -> str:
    """The simulated identification study (`pinadapt identify`) on UR5 and Panda."""
    lines = [
        "| robot | base parameters | condition number | composite | gradient | "
        "least squares (offline) | friction: composite / least squares |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in ("ur5", "panda"):
        with tempfile.TemporaryDirectory() as tmp:
            _cli(
                "identify", "--robot", name, *IDENTIFY_OPTIONS, "--noise-velocity", "1e-3",
                "--no-figures", "--out", tmp,
            )  # fmt: skip
            document = json.loads((Path(tmp) / "identification.json").read_text())
        error = {
            (method, part): f"{100 * found[f'relative_error_{part}']:.3g} %"
            for method, found in document["methods"].items()
            for part in ("base", "friction")
        }
        lines.append(
            f"| {name} | {document['base_parameter_count']} of "
            f"{document['standard_parameter_count']} | {document['condition_number']:.3g} | "
            f"{error['composite', 'base']} | {error['gradient', 'base']} | "
            f"{error['least-squares', 'base']} | {error['composite', 'friction']} / "
            f"{error['least-squares', 'friction']} |"
        )
    return "\n".join(lines)


def identify_log() -> str:
    """Identification from simulated messy logs (`benchmarks/identify_log.py`, accuracy)."""
    sys.path.insert(0, str(Path(__file__).parent))
    import identify_log as study

    lines = [
        "| robot | samples | dq logged | base parameter error | held-out RMS / noise | "
        "as a URDF / noise | given URDF / noise | consistent |",
        "|---|---|---|---|---|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        for name, velocities in study.CASES:
            r = study.case(name, velocities, Path(tmp), timed=False)
            lines.append(
                f"| {r['robot']} ({r['dof']} DOF) | {r['samples']} | {r['velocities']} | "
                f"{r['base_error']:.3%} | {r['held_out_over_noise']:.3g} | "
                f"{r['urdf_model_over_noise']:.3g} | {r['given_urdf_over_noise']:.4g} | "
                f"{'yes' if r['consistent'] else 'no'} |"
            )
    return "\n".join(lines)


@dataclass(frozen=True)
class Quick:
    """One quick table: how it is made, its tolerance, what it needs installed."""

    make: Callable[[], str]
    rel: float
    needs: str = ""


QUICK = {
    "table5": Quick(table5, 1e-3),
    "table5-mujoco": Quick(table5_mujoco, 1e-3, needs="mujoco"),
    "margins": Quick(margins, 1e-3),
    "convergence": Quick(convergence, 1e-2),
    "paper-friction": Quick(paper_friction, 1e-2),
    "identification": Quick(identification, 2e-2),
    "identify-log": Quick(identify_log, 2e-2),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", metavar="NAME", help=", ".join(QUICK))
    parser.add_argument("--check", action="store_true", help="rerun and compare, write nothing")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.names) - set(QUICK))
    if unknown:
        parser.error(f"no quick table {', '.join(unknown)}; they are {', '.join(QUICK)}")
    failed = False
    for name in args.names or list(QUICK):
        quick = QUICK[name]
        if quick.needs:
            try:
                __import__(quick.needs)
            except ImportError:
                print(f"{name}: skipped ({quick.needs} is not installed)", file=sys.stderr)
                continue
        fresh = quick.make()
        command = f"python benchmarks/tables.py {name}"
        if not args.check:
            print(f"wrote {write_table(name, fresh, command).relative_to(ROOT)}")
            continue
        problems = drifted((TABLES / f"{name}.md").read_text(), fresh, quick.rel)
        print(f"{name}: " + ("agrees" if not problems else f"{len(problems)} numbers drifted"))
        for problem in problems:
            print(f"  {problem}")
        failed |= bool(problems)
    if failed:
        print("a table drifted: rerun `make tables` and read the change", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
