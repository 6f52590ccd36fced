"""``pinadapt run``: the default tracking scenario on any robot, one run per law."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import InputError, Interrupted
from ..output.viz import GHOST_THRESHOLD
from ..studies.scenario import Scenario
from ..validation import output_folder
from .options import add_law_arguments, add_settings, given_settings, laws_from
from .report import BASELINE, Progress, header, summary, written

#: Runs of at least this many simulated seconds say on stderr as each law starts.
ANNOUNCED_DURATION = 10.0
#: The laws of a run that names none.
DEFAULT_LAWS = ("exponential", "slotine-li")

EXAMPLES = """examples:
  pinadapt run --robot ur5 --out run                  exponential, Slotine-Li, no adaptation
  pinadapt run --robot arm.urdf --law barrier-natural --duration 10 --out run
  pinadapt run --robot panda --law slotine-li:gamma=0.5 --mass-scale 1.5 --noise-position 1e-4
  pinadapt run --robot ur5 --drift --law leak --law dead-zone --out drift
law options: `pinadapt laws` lists every law and its options (NAME:OPTION=VALUE)"""


def add_parser(commands) -> argparse.ArgumentParser:
    """The ``run`` sub-command's parser: every :class:`Scenario` field is an option."""
    parser = commands.add_parser(
        "run",
        help="the default tracking scenario on any robot",
        description="The default tracking scenario on any robot: a motion inside the joint "
        "limits, a payload picked up part-way, unknown friction, gains designed for the "
        "robot; each law runs on the same plant, beside no adaptation.",
        usage="pinadapt run --robot ROBOT [--law NAME ...] [--out DIR] [options]",
        epilog=EXAMPLES,
    )
    main = parser.add_argument_group("robot and output")
    main.add_argument(
        "--robot", required=True, help="URDF path, example-robot-data name, or two_link"
    )
    main.add_argument(
        "--out", type=Path, metavar="DIR", help="write metrics.json, time series, figures here"
    )
    main.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    main.add_argument(
        "--log",
        type=Path,
        metavar="FILE",
        help="write each asked law's run as a robot's log for identify --log (.csv, .npz; "
        "FILE-<law> for several)",
    )
    main.add_argument(
        "--html",
        type=Path,
        metavar="FILE",
        help="write the run as a standalone MeshCat page, every law (extra viz)",
    )
    main.add_argument(
        "--ghost",
        action=argparse.BooleanOptionalAction,
        help="draw q_des as a ghost in the --html page; default: beyond "
        f"{100 * GHOST_THRESHOLD:g} cm of error",
    )
    main.add_argument(
        "--per-joint", action="store_true", help="print every measure per joint and law"
    )
    laws = parser.add_argument_group("laws")
    options = parser.add_argument_group(
        "law options", "set that option of every chosen law that takes it; default: each law's own"
    )
    add_law_arguments(laws, default=",".join(DEFAULT_LAWS), options=options)
    laws.add_argument(
        "--no-baseline",
        action="store_true",
        help=f"do not add the run without adaptation ({BASELINE}) to compare with",
    )
    laws.add_argument(
        "--no-friction-adaptation",
        action="store_true",
        help="keep the friction estimates at their start (adapt the inertial parameters only)",
    )
    scenario = parser.add_argument_group("scenario")
    scenario.add_argument(
        "--drift",
        action="store_true",
        help="the drift study instead (60 s holding a pose with noise and a disturbance; "
        "gains designed on the default motion); the options below override it",
    )
    add_settings(scenario, Scenario)
    return parser


def main(args: argparse.Namespace) -> int:
    """Simulate the scenario once per law (and without adaptation), print the summary,
    write the files.
    """
    from ..model import load_robot
    from ..output.files import write_outputs
    from ..output.tables import format_comparison
    from ..studies.drift import DRIFT, simulate_drift
    from ..studies.scenario import simulate_scenario
    from ..studies.settings import with_changes

    check_outputs(args)
    base = DRIFT if args.drift else Scenario()
    scenario = with_changes(base, given_settings(args, Scenario))
    laws = laws_from(args, default=",".join(DEFAULT_LAWS))
    asked = list(laws)
    baseline = None
    if not args.no_baseline:
        if BASELINE not in laws:
            laws |= laws_from(argparse.Namespace(law=[BASELINE]), default=BASELINE)
        baseline = BASELINE
    robot = load_robot(args.robot)
    if args.out is not None:  # the time series, with room for the figures
        from ..validation import free_space, periods

        rows = periods(scenario.duration, scenario.dt) + 1
        floats = 2 * robot.nq + 8 * robot.nv + 3 * (robot.n_parameters + 2 * robot.nv)
        figures = 0 if args.no_figures else 4 * 2**20  # a run's PNGs: 1-3 MiB measured
        needed = 1.5 * len(laws) * rows * floats * 8 + figures
        what = f"the files of {len(laws)} law(s) over {rows} samples"
        free_space(args.out, needed, what)
    run = simulate_drift if args.drift else simulate_scenario
    progress = Progress(scenario.duration, ANNOUNCED_DURATION)
    try:
        results, settings = run(
            robot,
            laws,
            scenario,
            progress.start,
            progress.update,
            adapt_friction=not args.no_friction_adaptation,
        )
    finally:
        progress.close()
    print(header(robot, list(results), scenario, settings, args.out))
    if args.per_joint:
        metrics = {name: result.metrics() for name, result in results.items()}
        print(format_comparison(metrics, None, "per joint", label=""))
    print(summary(results, settings, baseline))
    interrupted = next((n for n, r in results.items() if r.interrupted), None)
    shown_robot = (
        robot.with_locked_joints(settings["locked_joints"]) if settings["locked_joints"] else robot
    )
    if args.log is not None:
        from ..output.files import file_stem, write_run_log

        logged = [name for name in results if name in asked]
        for name in logged:
            path = args.log
            if len(logged) > 1:
                path = path.with_name(f"{path.stem}-{file_stem(name)}{path.suffix}")
            write_run_log(results[name], shown_robot, path)
            print(f"wrote the log {path}")
    if args.out is not None:
        document = {
            "cases": {name: result.metrics() for name, result in results.items()},
            "scenario": settings,
            "controllers": {n: r.info["controller"] for n, r in results.items()},
            "status": {n: r.status for n, r in results.items()},
        }
        paths = write_outputs(args.out, document, results)
        if not args.no_figures and interrupted is None:
            from ..output.figures import save_figures

            paths += save_figures(results, args.out)
        print(written(args.out, paths))
    if interrupted is not None:
        kept = f"; kept {len(results)} run(s) in {args.out}" if args.out is not None else ""
        raise Interrupted(
            f"{results[interrupted].message} in law {interrupted} at t = "
            f"{results[interrupted].stopped_at:.6g} s{kept}"
        )
    if args.html is not None:
        from ..output.viz import export_html

        print(f"wrote {export_html(shown_robot, results, args.html, ghost=args.ghost)}")
    stopped = [name for name, result in results.items() if not result.completed]
    if stopped:
        print(f"pinadapt: {', '.join(stopped)} stopped early (exit status 1)", file=sys.stderr)
    return 1 if stopped else 0


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse, before any work, an output the run could not write (an --out that is a
    file, a --log that is not .csv or .npz, an --html without the viz extra).
    """
    if args.out is not None:
        output_folder(args.out)  # before the work: a run never ends unable to save
    if args.log is not None:
        if args.log.suffix.lower() not in (".csv", ".npz"):
            raise InputError(f"--log {str(args.log)!r}: a log is a .csv or .npz file")
        try:
            output_folder(args.log.parent)
        except InputError as err:
            raise InputError(f"--log {str(args.log)!r}: {err}") from None
    if args.html is not None:
        if args.html.is_dir():
            raise InputError(f"--html {str(args.html)!r} is a folder: give a file name")
        try:
            output_folder(args.html.parent)
        except InputError as err:
            raise InputError(f"--html {str(args.html)!r}: {err}") from None
        from ..output.viz import require_viz

        require_viz()
