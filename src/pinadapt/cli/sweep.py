"""``pinadapt sweep``: a grid of runs in parallel processes, one CSV and one figure."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..errors import InputError
from ..laws import REGISTRY
from ..studies.paper import PaperProtocol
from ..studies.scenario import Scenario
from ..validation import MAX_RUNS, count, output_folder
from .options import add_grid_settings, option_name

#: The laws of a sweep that names none.
DEFAULT_LAWS = ("exponential", "slotine-li")


def expand_law(spec: str) -> list[str]:
    """The law specs of one ``--law``: each comma-separated option value is a grid axis
    (``slotine-li:gamma=0.5,2`` is ``slotine-li:gamma=0.5`` and ``slotine-li:gamma=2``).
    """
    import itertools

    name, *pairs = spec.split(":")
    choices = []
    for pair in pairs:
        key, sep, value = pair.partition("=")
        choices.append([f"{key}{sep}{v}" for v in value.split(",")] if sep else [pair])
    return [":".join([name, *combo]) for combo in itertools.product(*choices)]


def add_parser(commands) -> argparse.ArgumentParser:
    """The ``sweep`` sub-command's parser: every setting of the paper's protocol and of the
    robot scenario is a comma-separated grid axis.
    """
    parser = commands.add_parser(
        "sweep",
        help="many runs in parallel (gains, payloads, friction, seeds): one CSV, one PNG",
        usage="pinadapt sweep [--robot ROBOT ...] [--law NAME ...] [--SETTING V,V...] [options]",
        description="A grid of runs: every combination of the values given (comma-separated) "
        "of the paper's study (default) or of a robot's scenario (--robot), on parallel "
        "processes or a Dask cluster; one row per run in sweep.csv, one figure.",
        epilog="""examples:
  pinadapt sweep --K 10,30,105 --Lambda 5,20,110 --out sweep       the paper's gains
  pinadapt sweep --robot ur5 --payload-mass 0,2,4 --seeds 5 --noise-position 1e-4
  pinadapt sweep --robot panda --law slotine-li:gamma=0.5,1,2 --mass-scale 1,1.5""",
    )
    parser.add_argument(
        "--robot",
        action="append",
        help="repeat for several (default: the paper's study on two_link)",
    )
    parser.add_argument(
        "--law",
        action="append",
        metavar="NAME[:OPTION=VALUE,...]",
        help=f"repeat for several: {', '.join(REGISTRY)}; options after colons, a "
        "comma-separated value being a grid axis (slotine-li:gamma=0.5,2 is two laws); "
        "default exponential and slotine-li",
    )
    add_grid_settings(parser, PaperProtocol, Scenario, skip=("seed",))
    parser.add_argument("--seeds", type=int, default=1, help="noise seeds 0..N-1 per case")
    parser.add_argument(
        "--workers", type=int, help="processes, or LocalCluster workers (default: all cores)"
    )
    parser.add_argument(
        "--dask",
        nargs="?",
        const="local",
        metavar="SCHEDULER",
        help="run on Dask (extra dask): alone, a LocalCluster on this machine; with an "
        "address (tcp://host:8786), that scheduler's cluster",
    )
    parser.add_argument(
        "--chunk-size", type=int, help="runs per task (default: about 4 tasks per worker)"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--out", type=Path, default=Path("sweep"), help="folder (default sweep/)")
    return parser


def main(args: argparse.Namespace) -> int:
    """Run the grid, streaming rows into ``sweep.csv`` as they finish, then ``sweep.png``.

    Returns 130 after Ctrl-C (the finished rows stay in the CSV).
    """
    from ..model.loading import load_robot
    from ..output.figures import save_png, sweep_figure
    from ..output.files import RowWriter
    from ..studies.executors import SweepInterrupted, run_sweep
    from ..studies.settings import fields_of
    from ..studies.sweep import CASE_KEYS, grid

    seeds = count(args.seeds, "--seeds", maximum=MAX_RUNS)
    if args.workers is not None:
        count(args.workers, "--workers")
    output_folder(args.out)  # before the work: a sweep never ends unable to save
    skip = {*CASE_KEYS, "seeds", "workers", "no_progress", "out", "main", "command"}
    skip |= {"dask", "chunk_size", "overwrite"}
    values = {k: v for k, v in vars(args).items() if k not in skip and v is not None}
    values |= {
        "robot": args.robot or [None],
        "law": [law for spec in args.law or DEFAULT_LAWS for law in expand_law(spec)],
        "seed": list(range(seeds)),
    }
    for robot in values["robot"]:  # a setting the study does not have, by its flag
        study = PaperProtocol if robot is None else Scenario
        valid = [f.name for f in fields_of(study) if f.metadata.get("cli", True)]
        wrong = [option_name(k) for k in values if k not in [*valid, *CASE_KEYS]]
        if wrong:
            what = "the paper's study" if robot is None else "a robot's scenario (--robot)"
            raise InputError(
                f"{', '.join(wrong)}: not a setting of {what}; its settings: "
                + ", ".join(option_name(k) for k in valid)
            )
    cases = grid(**values)
    for robot in dict.fromkeys(values["robot"]):  # a robot that cannot load: before the work
        if robot is not None:
            load_robot(robot)
    table = args.out / "sweep.csv"
    writer = RowWriter(table)
    start = time.perf_counter()
    try:
        rows = run_sweep(
            cases,
            workers=args.workers,
            progress=not args.no_progress,
            on_row=lambda _, row: writer.add(row),
            dask=args.dask,
            chunk_size=args.chunk_size,
        )
    except SweepInterrupted as stop:
        from ..errors import stopping_signal

        print(f"pinadapt: {stop}; their rows are in {table}", file=sys.stderr)
        return 128 + stopping_signal()
    finally:
        writer.close()
    elapsed = time.perf_counter() - start
    writer.rewrite(rows)  # in grid order
    writer.close()
    figure = args.out / "sweep.png"
    save_png(sweep_figure(rows), figure)
    stopped = [r for r in rows if r["status"] != "completed"]
    print(
        f"{len(rows)} runs in {elapsed:.1f} s ({len(rows) / elapsed:.3g} runs/s, "
        f"{len(stopped)} stopped early or failed); wrote {table} and {figure}"
    )
    return 0
