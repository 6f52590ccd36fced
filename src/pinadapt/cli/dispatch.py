"""The ``pinadapt`` command's parser and dispatch: one module per command, each with
``add_parser(commands)`` and ``main(args) -> int``; options come from the registries and
settings dataclasses (:mod:`.options`). Imported by :func:`pinadapt.cli.main` (it imports
Pinocchio, so a Ctrl-C may land here).
"""

from __future__ import annotations

import argparse
import sys
import warnings

from ..errors import Interrupted, PinadaptError, PinadaptWarning
from . import INTERRUPTED, check, excite, identify, laws, reproduce, robots, run, sweep

COMMANDS = (reproduce, run, check, sweep, identify, excite, robots, laws)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``pinadapt`` command."""
    parser = argparse.ArgumentParser(
        prog="pinadapt", description="Adaptive control of robot manipulators on Pinocchio."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(commands).set_defaults(main=command.main)
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """pinadapt's own warnings as ``pinadapt: warning: ...``, others as Python shows them."""
    if issubclass(category, PinadaptWarning):
        print(f"pinadapt: warning: {message}", file=file or sys.stderr)
    else:
        _show_warning(message, category, filename, lineno, file, line)


_show_warning = warnings.showwarning


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (errors print one line, status 2;
    pinadapt's warnings print one line each; Ctrl-C prints one line, status 130, after the
    command has written what it finished).
    """
    args = build_parser().parse_args(argv)
    with warnings.catch_warnings():
        warnings.showwarning = _one_line_warning
        try:
            return args.main(args)
        except Interrupted as err:
            print(f"pinadapt: {err}", file=sys.stderr)
            return INTERRUPTED
        except KeyboardInterrupt:
            print("pinadapt: interrupted (Ctrl-C)", file=sys.stderr)
            return INTERRUPTED
        except PinadaptError as err:
            print(f"pinadapt: error: {err}", file=sys.stderr)
            return 2
