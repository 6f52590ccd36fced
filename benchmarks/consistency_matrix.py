"""Physical consistency over the robot matrix: the consistent laws against plain Slotine-Li.

    python benchmarks/consistency_matrix.py [--urdfs DIR ...] [--only a,b] [--duration 3]
        [--drift-duration 10] [--laws slotine-li,natural,barrier] [--jobs 2] [--json FILE]

For each robot of ``benchmarks/robot_matrix.py``: the default scenario (``--duration``)
and the drift study (``pinadapt.studies.drift.DRIFT`` cut to ``--drift-duration``; 0: not
run), each with ``--laws`` (the first is the reference of the ratios): whether the run
completes, the sum over joints of the sampled error norm, the fraction of samples at which
every body is physically consistent and the largest relative parameter change.
"""

from __future__ import annotations

import os

# One BLAS thread per process: the jobs are the parallelism, and on a loaded machine
# OpenBLAS's threads make a 190 x 190 solve (the barrier law's Newton step on a 19-body
# robot) 70 times slower than one thread (0.11 s against 1.6 ms, measured here).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import tables  # noqa: E402
from robot_matrix import measure_all, select  # noqa: E402

LAWS = ("slotine-li", "natural", "barrier")


def measure(
    item: tuple[str, str], duration: float, drift_duration: float, laws: tuple[str, ...] = LAWS
) -> dict:
    """One robot's row."""
    import pinadapt
    from pinadapt.studies.drift import DRIFT, simulate_drift
    from pinadapt.studies.scenario import Scenario, simulate_scenario

    label, source = item
    row: dict = {"robot": label}
    start = time.perf_counter()
    warnings.simplefilter("ignore")
    try:
        robot = pinadapt.load_robot(source)
    except pinadapt.PinadaptError as err:
        row["load"] = f"refused: {err}"
        return row
    row["load"] = "ok"
    row["nq/nv"] = f"{robot.nq}/{robot.nv}"
    by_label = parse_laws(laws)
    studies = {
        "default": lambda: simulate_scenario(robot, by_label, Scenario(duration=duration)),
        "drift": lambda: simulate_drift(
            robot, by_label, dataclasses.replace(DRIFT, duration=drift_duration)
        ),
    }
    if not drift_duration:
        del studies["drift"]
    for study, run in studies.items():
        try:
            results, _ = run()
        except pinadapt.PinadaptError as err:
            row[study] = {"error": str(err)}
            continue
        cells = {}
        for law, result in results.items():
            metrics = result.metrics()
            cells[law] = {
                "completed": result.completed,
                "stopped_at": result.stopped_at,
                "error": float(np.sum(metrics["error_norm_sampled"])),
                "consistent_fraction": metrics["consistent_fraction"],
                "max_relative_parameter_change": metrics["max_relative_parameter_change"],
            }
        row[study] = cells
    row["seconds"] = round(time.perf_counter() - start, 1)
    return row


def parse_laws(specs: tuple[str, ...]) -> dict:
    """{spec: law} for law specs as ``pinadapt run --law`` takes them."""
    from pinadapt.cli.options import laws_from

    return laws_from(argparse.Namespace(law=list(specs)), specs[0])


def _cell(entry: dict) -> str:
    done = "" if entry["completed"] else f", stops at {entry['stopped_at']:.3g} s"
    return f"{entry['error']:.3g} / {entry['consistent_fraction']:.1%}{done}"


def markdown(rows: list[dict]) -> str:
    """One line per robot: error / consistent fraction per study and law, and each law's
    error ratio to the first law's in the default scenario.
    """
    laws = next(
        (list(r["default"]) for r in rows if "error" not in r.get("default", {"error": 0})), []
    )
    studies = [s for s in ("default", "drift") if any(s in r for r in rows)]
    header = [f"{study}: {law}" for study in studies for law in laws]
    header[len(laws) : len(laws)] = [f"ratio {law}" for law in laws[1:]]
    lines = ["| robot | nq/nv | " + " | ".join(header) + " |", "|---" * (len(header) + 2) + "|"]
    blank = " |" * len(header)
    for row in rows:
        if row["load"] != "ok":
            lines.append(f"| {row['robot']} | - | does not load |{blank[2:]}")
            continue
        failed = [row[s]["error"] for s in studies if "error" in row[s]]
        if failed:
            reason = failed[0][:80].replace("|", "/")
            lines.append(f"| {row['robot']} | {row['nq/nv']} | {reason} |{blank[2:]}")
            continue
        default = row["default"]
        reference = default[laws[0]]
        ratios = [
            f"{default[law]['error'] / reference['error']:.2f}"
            if reference["completed"] and default[law]["completed"]
            else "-"
            for law in laws[1:]
        ]
        cells = [_cell(row[study][law]) for study in studies for law in laws]
        cells[len(laws) : len(laws)] = ratios
        lines.append(f"| {row['robot']} | {row['nq/nv']} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append(
        "cells: sum over joints of the sampled error norm / fraction of consistent samples"
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--urdfs", type=Path, action="append", help="folders of *.urdf")
    parser.add_argument("--only", help="comma-separated robot labels (substring match)")
    parser.add_argument("--duration", type=float, default=3.0)
    parser.add_argument("--drift-duration", type=float, default=10.0)
    parser.add_argument(
        "--laws",
        default=",".join(LAWS),
        help="comma-separated, as --law of pinadapt run (options after ':'); first: reference",
    )
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--json", type=Path, help="write every row here")
    parser.add_argument("--table", help="write the table into docs/tables/NAME.md")
    args = parser.parse_args(argv)
    laws = tuple(args.laws.split(","))
    import pinadapt

    try:  # a law spec that does not parse is refused here, not once per robot
        parse_laws(laws)
    except pinadapt.PinadaptError as err:
        parser.error(str(err))
    items = select(args.urdfs, args.only)
    rows = measure_all(
        items, args.jobs, args.json, measure, args.duration, args.drift_duration, laws
    )
    table = markdown(rows)
    print(table)
    if args.table:
        body, _, note = table.partition("\n\n")
        tables.write_table(args.table, body, tables.invoked(), note)
    return 0


if __name__ == "__main__":
    sys.exit(main())
