"""``pinadapt robots``: the robot names load_robot accepts."""

from __future__ import annotations

import argparse
import warnings

from ..errors import PinadaptError


def add_parser(commands) -> argparse.ArgumentParser:
    """The ``robots`` sub-command's parser."""
    parser = commands.add_parser("robots", help="list the robot names load_robot accepts")
    parser.add_argument("--details", action="store_true", help="load each and print its sizes")
    return parser


def main(args: argparse.Namespace) -> int:
    """List the names (with ``--details``, load each and print its sizes)."""
    from ..model import load_robot, robot_names

    names = robot_names()
    if not args.details:
        print("\n".join(names))
        return 0
    for name in names:
        with warnings.catch_warnings(record=True) as caught:  # counted, not shown: one line each
            warnings.simplefilter("always")
            try:
                robot = load_robot(name)
            except PinadaptError as err:
                print(f"{name:28s} cannot be loaded: {err}")
                continue
        said = len({str(w.message) for w in caught})
        notes = f" warnings={said} (pinadapt check --robot {name} shows them)" if said else ""
        print(
            f"{name:28s} nq={robot.nq:<3d} nv={robot.nv:<3d} parameters={robot.n_parameters:<4d}"
            f" armature={'yes' if robot.dynamics_regressor.with_armature else 'no'}{notes}"
        )
    return 0
