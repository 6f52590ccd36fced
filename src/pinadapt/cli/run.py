"""``pinadapt run``: the default tracking scenario on any robot, one run per law."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..studies.scenario import Scenario
from .options import add_law_arguments, add_settings, given_settings, laws_from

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
    parser.add_argument("--out", type=Path, help="write metrics.json, .npz and PNGs here")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNGs")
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
    from ..studies.scenario import simulate_scenario
    from ..studies.settings import with_changes

    robot = load_robot(args.robot)
    scenario = with_changes(Scenario(), given_settings(args, Scenario))
    laws = laws_from(args, default="exponential")
    results, settings = simulate_scenario(
        robot, laws, scenario, adapt_friction=not args.no_friction_adaptation
    )
    metrics = {name: result.metrics() for name, result in results.items()}
    shown = {k: settings[k] for k in SHOWN}
    print(f"{robot!r}: {json.dumps(shown)}")
    print(format_comparison(metrics, None, f"{robot.name}, {scenario.duration:g} s"))
    for name, result in results.items():
        margins = settings["margins"][name]
        rho = "n/a" if margins["rho_K"] is None else f"{margins['rho_K']:.3g}"
        print(
            f"{name}: {result.info['controller']}; margins rho_K {rho}, mu {margins['mu']:.3g}; "
            f"{result.status}"
        )
    if args.out is not None:
        document = {
            "cases": metrics,
            "scenario": settings,
            "status": {n: r.status for n, r in results.items()},
        }
        write_outputs(args.out, document, results)
        print(f"wrote metrics.json and time series to {args.out}")
        if not args.no_figures:
            from ..output.figures import save_figures

            save_figures(results, args.out)
            print(f"wrote figures to {args.out}")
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
