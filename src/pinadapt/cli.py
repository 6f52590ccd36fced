"""The ``pinadapt`` command: ``robots``."""

from __future__ import annotations

import argparse
import sys

from .errors import PinadaptError


def _robots(args: argparse.Namespace) -> int:
    from .robot import load_robot
    from .robot_files import robot_names

    names = robot_names()
    if not args.details:
        print("\n".join(names))
        return 0
    for name in names:
        try:
            robot = load_robot(name)
        except PinadaptError as err:
            print(f"{name:28s} cannot be loaded: {err}")
            continue
        print(
            f"{name:28s} nq={robot.nq:<3d} nv={robot.nv:<3d} parameters={robot.n_parameters:<4d}"
            f" armature={'yes' if robot.slotine_li.with_armature else 'no'}"
        )
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``pinadapt`` command."""
    parser = argparse.ArgumentParser(
        prog="pinadapt", description="Adaptive control of robot manipulators on Pinocchio."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    robots = commands.add_parser("robots", help="list the robot names load_robot accepts")
    robots.add_argument("--details", action="store_true", help="load each and print its sizes")
    robots.set_defaults(run=_robots)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (errors print one line, status 2)."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except PinadaptError as err:
        print(f"pinadapt: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
