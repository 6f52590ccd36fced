"""``pinadapt identify``: optimise an excitation, learn the robot online and offline."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..studies.identify import IdentificationSettings
from .options import add_settings, given_settings


def add_parser(commands) -> argparse.ArgumentParser:
    """The ``identify`` sub-command's parser: every IdentificationSettings field."""
    parser = commands.add_parser(
        "identify",
        help="optimised excitation; composite and gradient laws against offline least squares",
    )
    parser.add_argument(
        "--robot", required=True, help="URDF path, example-robot-data name, two_link"
    )
    add_settings(parser, IdentificationSettings)
    parser.add_argument("--out", type=Path, help="write identification.json, .npz and PNGs here")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    return parser


def main(args: argparse.Namespace) -> int:
    """Run the study, print the errors, write the files; 1 when a run stopped early."""
    from ..model import load_robot
    from ..output.files import write_outputs
    from ..studies.identify import identify
    from ..studies.settings import with_changes

    start = time.perf_counter()
    robot = load_robot(args.robot)
    settings = with_changes(IdentificationSettings(), given_settings(args, IdentificationSettings))
    study = identify(robot, settings)
    summary = study.summary()
    print(
        f"{robot!r}: {summary['base_parameter_count']} base parameters, excitation condition "
        f"number {summary['condition_number']:.4g}, {settings.duration:g} s, mass scale "
        f"{settings.mass_scale:g}"
    )
    print(f"{'method':<15} {'base error':>11} {'friction error':>15}  status")
    for method, entry in summary["methods"].items():
        print(
            f"{method:<15} {entry['relative_error_base']:>11.4%} "
            f"{entry['relative_error_friction']:>15.4%}  {entry.get('status', 'offline')}"
        )
    if args.out is not None:
        write_outputs(args.out, summary, study.results)
        (args.out / "metrics.json").rename(args.out / "identification.json")
        print(f"wrote identification.json and time series to {args.out}")
        if not args.no_figures:
            from ..output.convergence import save_identification_figures

            save_identification_figures(study, args.out)
            print(f"wrote figures to {args.out}")
    print(f"wall time {time.perf_counter() - start:.1f} s")
    return 0 if all(r.completed for r in study.results.values()) else 1
