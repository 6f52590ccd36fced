"""``pinadapt excite``: the optimised excitation, for a real robot to execute and log."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..studies.excitation import ExcitationSettings
from .identify import hold_value
from .options import add_settings, given_settings


def add_parser(commands) -> argparse.ArgumentParser:
    """The ``excite`` sub-command's parser: every ExcitationSettings field."""
    parser = commands.add_parser(
        "excite",
        help="an optimised excitation for a real robot to execute (then: identify --log)",
        description="Optimise a Fourier excitation whose identification matrix is well "
        "conditioned and export it as t, q, dq, ddq (CSV and npz): from rest at q0 back to "
        "rest at q0, inside every position and velocity limit of the URDF and the "
        "acceleration limit given.",
    )
    parser.add_argument(
        "--robot", required=True, help="URDF path, example-robot-data name, two_link"
    )
    parser.add_argument("--out", type=Path, required=True, help="write excitation.* here")
    parser.add_argument(
        "--hold",
        type=hold_value,
        action="append",
        metavar="JOINT=VALUE",
        help="a joint that does not move (e.g. a gripper's), at VALUE [rad or m]",
    )
    add_settings(parser, ExcitationSettings)
    return parser


def main(args: argparse.Namespace) -> int:
    """Optimise, export, print the condition number and the limits used."""
    from ..model import load_robot
    from ..output.excitation import write_excitation
    from ..studies.excitation import export_excitation
    from ..studies.log_matching import held_robot
    from ..studies.settings import with_changes
    from ..validation import output_folder

    output_folder(args.out)
    start = time.perf_counter()
    settings = with_changes(ExcitationSettings(), given_settings(args, ExcitationSettings))
    robot = load_robot(args.robot)
    held = dict(args.hold or [])
    if held:
        unknown = sorted(set(held) - set(robot.joint_names))
        if unknown:
            from ..errors import InputError

            raise InputError(f"{robot.name} has no joints {unknown}: {robot.joint_names}")
        robot = held_robot(robot, list(held), held)[0]
    motion = export_excitation(robot, settings)
    paths = write_excitation(motion, robot.joint_names, settings, args.out, held)
    print(
        f"{robot!r}: {settings.duration:g} s at {settings.rate:g} Hz, condition number "
        f"{motion.condition_number:.4g}; share of the limits used:"
    )
    print(f"{'joint':<24} {'position':>9} {'velocity':>9} {'acceleration':>13}")
    for name, used in motion.limits.items():
        print(
            f"{name:<24} {used['position']:>9.1%} {used['velocity']:>9.1%} "
            f"{used['acceleration']:>13.1%}"
        )
    print(f"wrote {', '.join(p.name for p in paths)} to {args.out}")
    print(f"wall time {time.perf_counter() - start:.1f} s")
    return 0
