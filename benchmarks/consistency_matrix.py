"""Physical consistency over the robot matrix: the natural law against plain Slotine-Li.

    python benchmarks/consistency_matrix.py [--urdfs DIR ...] [--only a,b] [--duration 3]
        [--drift-duration 10] [--jobs 2] [--json FILE]

For each robot of ``benchmarks/robot_matrix.py``: the default scenario (``--duration``)
and the drift study (``pinadapt.studies.drift.DRIFT`` cut to ``--drift-duration``), each
with ``slotine-li`` and ``natural``: whether the run completes, the sum over joints of the
sampled error norm, the fraction of samples at which every body is physically consistent
and the largest relative parameter change.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from robot_matrix import measure_all, select

LAWS = ("slotine-li", "natural")


def measure(item: tuple[str, str], duration: float, drift_duration: float) -> dict:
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
    studies = {
        "default": lambda: simulate_scenario(robot, list(LAWS), Scenario(duration=duration)),
        "drift": lambda: simulate_drift(
            robot, list(LAWS), dataclasses.replace(DRIFT, duration=drift_duration)
        ),
    }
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


def _cell(entry: dict) -> str:
    done = "" if entry["completed"] else f", stops at {entry['stopped_at']:.3g} s"
    return f"{entry['error']:.3g} / {entry['consistent_fraction']:.1%}{done}"


def markdown(rows: list[dict]) -> str:
    """One line per robot: error / consistent fraction, per study and law."""
    lines = [
        "| robot | nq/nv | default: slotine-li | default: natural | ratio | "
        "drift: slotine-li | drift: natural |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        if row["load"] != "ok":
            lines.append(f"| {row['robot']} | - | does not load | | | | |")
            continue
        default, drift = row["default"], row["drift"]
        if "error" in default or "error" in drift:
            reason = (default.get("error") or drift.get("error"))[:80].replace("|", "/")
            lines.append(f"| {row['robot']} | {row['nq/nv']} | {reason} | | | | |")
            continue
        both = default["slotine-li"]["completed"] and default["natural"]["completed"]
        ratio = default["natural"]["error"] / default["slotine-li"]["error"] if both else None
        lines.append(
            f"| {row['robot']} | {row['nq/nv']} | {_cell(default['slotine-li'])} | "
            f"{_cell(default['natural'])} | {'-' if ratio is None else f'{ratio:.2f}'} | "
            f"{_cell(drift['slotine-li'])} | {_cell(drift['natural'])} |"
        )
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
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--json", type=Path, help="write every row here")
    args = parser.parse_args(argv)
    items = select(args.urdfs, args.only)
    rows = measure_all(items, args.jobs, args.json, measure, args.duration, args.drift_duration)
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
