"""The ``pinadapt`` command: ``reproduce``, ``run``, ``sweep``, ``identify``, ``robots``,
``laws``.

One module per command, each with ``add_parser(commands)`` and ``main(args) -> int``;
options come from the registries and settings dataclasses (:mod:`.options`).
"""

from __future__ import annotations

import argparse
import sys

from ..errors import PinadaptError
from . import identify, laws, reproduce, robots, run, sweep

COMMANDS = (reproduce, run, sweep, identify, robots, laws)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``pinadapt`` command."""
    parser = argparse.ArgumentParser(
        prog="pinadapt", description="Adaptive control of robot manipulators on Pinocchio."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(commands).set_defaults(main=command.main)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (errors print one line, status 2)."""
    args = build_parser().parse_args(argv)
    try:
        return args.main(args)
    except PinadaptError as err:
        print(f"pinadapt: error: {err}", file=sys.stderr)
        return 2
