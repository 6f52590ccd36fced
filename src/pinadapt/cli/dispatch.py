"""The ``pinadapt`` command's parser and dispatch: one module per command, each with
``add_parser(commands)`` and ``main(args) -> int``; options come from the registries and
settings dataclasses (:mod:`.options`). Imported by :func:`pinadapt.cli.main` (it imports
Pinocchio, so a Ctrl-C may land here).
"""

from __future__ import annotations

import argparse
import sys
import warnings

from ..errors import (
    Interrupted,
    OutputError,
    PinadaptError,
    PinadaptWarning,
    stop_words,
    stopping_signal,
)
from . import check, excite, identify, laws, reproduce, robots, run, sweep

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


def _locked(args: argparse.Namespace) -> int:
    """The command, holding its ``--out`` folder (one run at a time in a folder)."""
    out = getattr(args, "out", None)
    if out is None:
        return args.main(args)
    from ..atomic import folder_lock
    from ..validation import output_folder

    folder = output_folder(out)
    with folder_lock(folder, f"pinadapt {args.command}"):
        return args.main(args)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status: 0 done; 1 a run stopped early, or a
    file could not be written (a full disk: one line naming the file); 2 bad input (one
    line); 130 Ctrl-C, 143 SIGTERM, 129 SIGHUP (one line, after the command has written
    what it finished). pinadapt's warnings print one line each.
    """
    args = build_parser().parse_args(argv)
    with warnings.catch_warnings():
        warnings.showwarning = _one_line_warning
        try:
            return _locked(args)
        except Interrupted as err:
            print(f"pinadapt: {err}", file=sys.stderr)
            return 128 + err.signum
        except KeyboardInterrupt:
            print(f"pinadapt: {stop_words()}", file=sys.stderr)
            return 128 + stopping_signal()
        except OutputError as err:  # a full disk, a read-only folder: what was written stays
            print(f"pinadapt: error: {err}", file=sys.stderr)
            return 1
        except PinadaptError as err:
            print(f"pinadapt: error: {err}", file=sys.stderr)
            return 2
