"""The robot matrix: the default scenario of ``pinadapt run`` on every fixed-base arm of
example-robot-data and on third-party URDFs loaded as shipped.

    python benchmarks/robot_matrix.py [--urdfs DIR ...] [--duration 3] [--jobs 2]
        [--plant pinocchio|mujoco] [--json FILE] [--table NAME]

For each robot: whether it loads; per law (exponential, slotine-li, none) whether the run
completes and the sum over joints of the sampled error norm; the same with a 50 % inertia
mismatch and measurement noise (``--mass-scale 1.5 --noise-position 1e-4
--noise-velocity 1e-3``); the sampled-loop margins rho_K and mu of the default gains.
A robot passes when both adaptive laws complete in both variants and each law's error is
at most 0.7 times no adaptation's (nominal) and no worse than it (mismatch and noise).
Third-party URDFs: every ``*.urdf`` under the ``--urdfs`` folders (default
``tests/data/urdfs``); ``benchmarks/fetch_urdfs.sh`` downloads more.
"""

from __future__ import annotations

import os

# One BLAS thread per process: the jobs are the parallelism, and on a loaded machine
# OpenBLAS's threads make a 190 x 190 solve (the barrier law's Newton step on a 19-body
# robot) 70 times slower than one thread (0.11 s against 1.6 ms, measured here).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import re  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from concurrent.futures import ProcessPoolExecutor, as_completed  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import tables  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
LAWS = ("exponential", "slotine-li", "none")
VARIANTS = {
    "nominal": {},
    "mismatch+noise": {"mass_scale": 1.5, "noise_position": 1e-4, "noise_velocity": 1e-3},
}
#: Largest ratio of an adaptive law's error to no adaptation's, nominal variant.
NOMINAL_RATIO = 0.7


def sources(folders: list[Path]) -> list[tuple[str, str]]:
    """(label, source) of every example-robot-data fixed-base arm and third-party URDF."""
    from pinadapt import robot_names

    found = [(name, name) for name in robot_names()]
    for folder in folders:
        for path in sorted(folder.rglob("*.urdf")):
            label = "/".join(path.relative_to(folder).parts)
            found.append((label, str(path)))
    return found


def select(folders: list[Path] | None, only: str | None) -> list[tuple[str, str]]:
    """The robots of the matrix: :func:`sources` of ``folders`` (default the test URDFs),
    those whose label contains one of the comma-separated ``only`` keys when given.
    """
    folders = folders or [ROOT / "tests" / "data" / "urdfs"]
    items = sources([f for f in folders if f.is_dir()])
    if only:
        keys = only.split(",")
        items = [i for i in items if any(k in i[0] for k in keys)]
    return items


def measure(
    item: tuple[str, str], duration: float, margin: float | None = None, plant: str = "pinocchio"
) -> dict:
    """One robot's row, simulated on ``plant`` (``pinocchio`` or ``mujoco``)."""
    import pinadapt
    from pinadapt.studies.scenario import Scenario, simulate_scenario

    label, source = item
    row: dict = {"robot": label, "source": source}
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            robot = pinadapt.load_robot(source)
        except Exception as err:  # noqa: BLE001 - a raw exception is a finding, not a stop
            kind = "refused" if isinstance(err, pinadapt.PinadaptError) else type(err).__name__
            row["load"] = f"{kind}: {err}"
            return row
        row["load"] = "ok"
        row["load_warnings"] = sorted({str(w.message) for w in caught})
    row["nq/nv"] = f"{robot.nq}/{robot.nv}"
    for variant, changes in VARIANTS.items():
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                if margin is not None:
                    changes = changes | {"adaptation_margin": margin}
                results, settings = simulate_scenario(
                    robot, list(LAWS), Scenario(duration=duration, plant=plant, **changes)
                )
        except Exception as err:  # noqa: BLE001 - a matrix reports every robot, whatever fails
            name = "" if isinstance(err, pinadapt.PinadaptError) else f"{type(err).__name__}: "
            row[variant] = {"error": f"{name}{err}"}
            continue
        cells = {}
        for law, result in results.items():
            cells[law] = {
                "completed": result.completed,
                "stopped_at": result.stopped_at,
                "message": result.message,
                "error": float(np.sum(result.metrics()["error_norm_sampled"]))
                if result.t.size
                else None,
            }
        cells["margins"] = {
            law: {"rho_K": m["rho_K"], "mu": m["mu"]} for law, m in settings["margins"].items()
        }
        cells["limits"] = settings["limits"]
        cells["warnings"] = sorted({str(w.message) for w in caught})
        row[variant] = cells
    row["passes"] = passes(row)
    row["seconds"] = round(time.perf_counter() - start, 1)
    return row


def passes(row: dict) -> bool:
    """Both adaptive laws complete in both variants, with the error ratios of the docstring."""
    for variant in VARIANTS:
        cells = row.get(variant, {})
        if "error" in cells or not all(cells[law]["completed"] for law in LAWS):
            return False
        limit = NOMINAL_RATIO if variant == "nominal" else 1.0
        if any(cells[law]["error"] > limit * cells["none"]["error"] for law in LAWS[:2]):
            return False
    return True


def cell(cells: dict, law: str) -> str:
    entry = cells[law]
    if not entry["completed"]:
        return f"stops at {entry['stopped_at']:.3g} s"
    if law == "none":
        return f"{entry['error']:.3g}"
    return f"{entry['error']:.3g} ({entry['error'] / cells['none']['error']:.2f})"


def markdown(rows: list[dict]) -> str:
    """The table for the guide (docs/tables/robot-matrix.md)."""
    lines = [
        "| robot | nq/nv | exponential | slotine-li | none | mismatch+noise: exp / s-l / none "
        "| rho_K | mu | passes |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        if row["load"] != "ok":
            reason = re.sub(r"\s+", " ", row["load"])[:110].replace("|", "/")
            lines.append(f"| {row['robot']} | - | {reason} | | | | | | no |")
            continue
        nominal, noisy = row["nominal"], row["mismatch+noise"]
        if "error" in nominal or "error" in noisy:
            reason = (nominal.get("error") or noisy.get("error"))[:110].replace("|", "/")
            lines.append(f"| {row['robot']} | {row['nq/nv']} | {reason} | | | | | | no |")
            continue
        margins = nominal["margins"]
        rho = max(margins[law]["rho_K"] for law in LAWS)
        mu = max(margins[law]["mu"] for law in LAWS)
        variant = " / ".join(cell(noisy, law).split(" (")[0] for law in LAWS)
        lines.append(
            f"| {row['robot']} | {row['nq/nv']} | {cell(nominal, 'exponential')} | "
            f"{cell(nominal, 'slotine-li')} | {cell(nominal, 'none')} | {variant} | "
            f"{rho:.2g} | {mu:.2g} | {'yes' if row['passes'] else 'no'} |"
        )
    loaded = [r for r in rows if r["load"] == "ok"]
    passed = [r for r in rows if r.get("passes")]
    lines.append("")
    lines.append(
        "cells: sum over joints of the sampled error norm (ratio to no adaptation); passes: "
        f"both adaptive laws complete, each at most {NOMINAL_RATIO} of no adaptation's error, "
        "and with `--mass-scale 1.5 --noise-position 1e-4 --noise-velocity 1e-3` no worse "
        f"than it. {len(passed)} of {len(rows)} robots pass ({len(loaded)} load)."
    )
    return "\n".join(lines)


def measure_all(
    items: list[tuple[str, str]], jobs: int, json_path: Path | None, measure_one, *options
) -> list[dict]:
    """``measure_one(item, *options)`` for every robot on ``jobs`` processes, in the order of
    ``items``; each finished row is reported on stderr and written to ``json_path`` at once.
    """
    start = time.perf_counter()
    rows: list[dict] = []
    with ProcessPoolExecutor(jobs) as pool:
        futures = [pool.submit(measure_one, item, *options) for item in items]
        for future in as_completed(futures):
            row = future.result()
            rows.append(row)
            verdict = {True: "passes", False: "fails"}.get(row.get("passes"), "done")
            print(
                f"{row['robot']}: {verdict} ({row.get('seconds', 0)} s)",
                file=sys.stderr,
                flush=True,
            )
            if json_path:  # every finished row is on disk
                json_path.parent.mkdir(parents=True, exist_ok=True)
                json_path.write_text(json.dumps(rows, indent=1) + "\n")
    order = [label for label, _ in items]
    rows.sort(key=lambda row: order.index(row["robot"]))
    print(f"\n{len(rows)} robots in {time.perf_counter() - start:.0f} s", file=sys.stderr)
    if json_path:
        json_path.write_text(json.dumps(rows, indent=1) + "\n")
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--urdfs", type=Path, action="append", help="folders of *.urdf")
    parser.add_argument("--only", help="comma-separated robot labels (substring match)")
    parser.add_argument("--duration", type=float, default=3.0)
    parser.add_argument("--margin", type=float, help="adaptation_margin (default: Scenario's)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--plant", default="pinocchio", choices=("pinocchio", "mujoco"))
    parser.add_argument("--json", type=Path, help="write every row here")
    parser.add_argument("--table", help="write the table into docs/tables/NAME.md")
    args = parser.parse_args(argv)
    items = select(args.urdfs, args.only)
    rows = measure_all(items, args.jobs, args.json, measure, args.duration, args.margin, args.plant)
    table = markdown(rows)
    print(table)
    if args.table:
        body, _, note = table.partition("\n\n")
        tables.write_table(args.table, body, tables.invoked(), note)
    return 0


if __name__ == "__main__":
    sys.exit(main())
