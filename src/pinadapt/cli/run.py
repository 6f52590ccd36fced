"""``pinadapt run``: the default tracking scenario on any robot, one run per law."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..errors import InputError, Interrupted
from ..studies.scenario import Scenario
from ..validation import output_folder
from .options import add_law_arguments, add_settings, given_settings, laws_from

#: Runs of at least this many simulated seconds say on stderr as each law starts.
ANNOUNCED_DURATION = 10.0

#: Settings printed before the table.
SHOWN = (
    "trajectory",
    "K",
    "Lambda",
    "payload_mass",
    "payload_time",
    "payload_link",
    "viscous",
    "coulomb",
    "friction",
    "mass_scale",
    "limits",
    "disturbance",
    "noise_position",
    "noise_velocity",
)


def add_parser(commands) -> argparse.ArgumentParser:
    """The ``run`` sub-command's parser: every :class:`Scenario` field is an option."""
    parser = commands.add_parser("run", help="the default tracking scenario on any robot")
    parser.add_argument(
        "--robot", required=True, help="URDF path, example-robot-data name, two_link"
    )
    add_law_arguments(parser, default="exponential")
    add_settings(parser, Scenario)
    parser.add_argument("--no-friction-adaptation", action="store_true")
    parser.add_argument(
        "--drift",
        action="store_true",
        help="the drift study instead (pinadapt.studies.drift.DRIFT: 60 s, slow motion, "
        "noise, disturbance; gains designed on the default motion); options override it",
    )
    parser.add_argument("--out", type=Path, help="write metrics.json, .npz and PNGs here")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    parser.add_argument(
        "--log",
        type=Path,
        help="write each law's run as the log a robot writes (.csv or .npz; several laws: "
        "FILE-<law>), which pinadapt identify --log reads",
    )
    parser.add_argument(
        "--html",
        type=Path,
        help="write the first law's run as a standalone MeshCat page (extra viz)",
    )
    return parser


def main(args: argparse.Namespace) -> int:
    """Simulate the scenario once per law, print the measures, write the files."""
    from ..model import load_robot
    from ..output.files import write_outputs
    from ..output.tables import format_comparison
    from ..studies.drift import DRIFT, simulate_drift
    from ..studies.scenario import simulate_scenario
    from ..studies.settings import with_changes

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
    base = DRIFT if args.drift else Scenario()
    scenario = with_changes(base, given_settings(args, Scenario))
    laws = laws_from(args, default="exponential")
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

    def announce(label: str) -> None:  # a run long enough to wait for says where it is
        if scenario.duration >= ANNOUNCED_DURATION:
            print(f"pinadapt: running law {label} ({scenario.duration:g} s)", file=sys.stderr)

    results, settings = run(
        robot, laws, scenario, announce, adapt_friction=not args.no_friction_adaptation
    )
    metrics = {name: result.metrics() for name, result in results.items()}
    shown = {k: settings[k] for k in SHOWN}
    print(f"{robot!r}: {json.dumps(shown)}")
    print(format_comparison(metrics, None, f"{robot.name}, {scenario.duration:g} s"))
    for name, result in results.items():
        margins = settings["margins"][name]
        rho = "n/a" if margins["rho_K"] is None else f"{margins['rho_K']:.3g}"
        consistent, change = (
            metrics[name].get(k) for k in ("consistent_fraction", "max_relative_parameter_change")
        )
        physics = (
            f"consistent at {consistent:.1%} of samples, largest relative parameter change "
            f"{change:.3g}; "
            if consistent is not None and change is not None
            else ""
        )
        print(
            f"{name}: {result.info['controller']}; margins rho_K {rho}, mu {margins['mu']:.3g}; "
            f"{physics}{result.status}"
        )
    interrupted = next((n for n, r in results.items() if r.interrupted), None)
    if args.log is not None:
        from ..output.files import file_stem, write_run_log

        shown_robot = (
            robot.with_locked_joints(settings["locked_joints"])
            if settings["locked_joints"]
            else robot
        )
        for name, result in results.items():
            path = args.log
            if len(results) > 1:
                path = path.with_name(f"{path.stem}-{file_stem(name)}{path.suffix}")
            write_run_log(result, shown_robot, path)
            print(f"wrote the log {path}")
    if args.out is not None:
        document = {
            "cases": metrics,
            "scenario": settings,
            "status": {n: r.status for n, r in results.items()},
        }
        write_outputs(args.out, document, results)
        print(f"wrote metrics.json and time series to {args.out}")
        if not args.no_figures and interrupted is None:
            from ..output.figures import save_figures

            save_figures(results, args.out)
            print(f"wrote figures to {args.out}")
    if interrupted is not None:
        kept = f"; kept {len(results)} run(s) in {args.out}" if args.out is not None else ""
        raise Interrupted(
            f"{results[interrupted].message} in law {interrupted} at t = "
            f"{results[interrupted].stopped_at:.6g} s{kept}"
        )
    if args.html is not None:
        from ..output.viz import export_html

        shown_robot = (
            robot.with_locked_joints(settings["locked_joints"])
            if settings["locked_joints"]
            else robot
        )
        export_html(shown_robot, next(iter(results.values())), args.html)
        print(f"wrote {args.html}")
    return 0 if all(r.completed for r in results.values()) else 1
