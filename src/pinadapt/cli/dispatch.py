"""The ``pinadapt`` command's parser and dispatch: one module per command, each with
``add_parser(commands)`` and ``main(args) -> int``; options come from the registries and
settings dataclasses (:mod:`.options`). Imported by :func:`pinadapt.cli.main` (it imports
Pinocchio, so a Ctrl-C may land here).
"""

from __future__ import annotations

import argparse
import difflib
import sys
import textwrap
import warnings
from pathlib import Path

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


#: What every command's exit status means (its --help says it too).
EXIT_STATUS = (
    "exit status: 0 done; 1 a run stopped early (a law diverged) or a file could not be "
    "written; 2 bad input; 130 Ctrl-C, 143 SIGTERM, 129 SIGHUP (what finished is written)"
)


class CommandParser(argparse.ArgumentParser):
    """argparse, with errors a person reads: one short usage line, the error, and for a
    misspelt option the options it may have meant.
    """

    def error(self, message: str):
        """Print the command's usage line, the error and a hint; exit with status 2."""
        hint = ""
        known = [o for a in self._actions for o in a.option_strings]
        for word in message.split():
            word = word.split("=")[0].rstrip(":,")
            if word.startswith("--") and word not in known:
                close = difflib.get_close_matches(word, known, n=3, cutoff=0.7)
                if close:
                    hint = f" (did you mean {' or '.join(close)}?)"
                    break
        usage = self.format_usage().strip().splitlines()
        shown = usage[0] if len(usage) == 1 else f"usage: {self.prog} [options]"
        sys.stderr.write(f"{shown}\n{self.prog}: error: {message}{hint}\n")
        sys.stderr.write(f"(`{self.prog} --help` lists every option)\n")
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``pinadapt`` command."""
    from ..version import __version__

    parser = CommandParser(
        prog="pinadapt",
        description="Adaptive control of robot manipulators on Pinocchio.",
        epilog=EXIT_STATUS,
    )
    parser.add_argument("--version", action="version", version=f"pinadapt {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=CommandParser)
    for command in COMMANDS:
        sub = command.add_parser(commands)
        sub.set_defaults(main=command.main)
        _add_overwrite(sub)
        status = textwrap.fill(EXIT_STATUS, 88)
        sub.epilog = f"{sub.epilog}\n\n{status}" if sub.epilog else status
        if sub.description:
            sub.description = textwrap.fill(sub.description, 88)
        sub.formatter_class = argparse.RawDescriptionHelpFormatter  # keeps the examples' lines
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """pinadapt's own warnings as ``pinadapt: warning: ...``, others as Python shows them."""
    if issubclass(category, PinadaptWarning):
        print(f"pinadapt: warning: {message}", file=file or sys.stderr)
    else:
        _show_warning(message, category, filename, lineno, file, line)


_show_warning = warnings.showwarning


def _locked(args: argparse.Namespace, command: str) -> int:
    """The command, holding its ``--out`` folder (one run at a time in a folder), which must
    not hold another run's files (unless ``--overwrite``) and gets a manifest of the files
    the command wrote; a folder the command made and left empty is removed.
    """
    out = getattr(args, "out", None)
    if out is None:
        return args.main(args)
    from ..atomic import folder_lock
    from ..output import manifest
    from ..validation import output_folder

    made = not Path(out).exists()
    folder = output_folder(out)
    try:
        with folder_lock(folder, f"pinadapt {args.command}"):
            kept = manifest.claim(folder, getattr(args, "overwrite", False))
            try:
                return args.main(args)
            finally:
                manifest.record(folder, kept, command)
    finally:
        if made and folder.is_dir() and not any(folder.iterdir()):
            folder.rmdir()


def _add_overwrite(parser: argparse.ArgumentParser) -> None:
    """``--overwrite`` beside a command's ``--out``."""
    for group in parser._action_groups:
        if any("--out" in action.option_strings for action in group._group_actions):
            group.add_argument(
                "--overwrite",
                action="store_true",
                help="replace the files of an earlier run in --out (refused without it)",
            )
            return


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status: 0 done; 1 a run stopped early, or a
    file could not be written (a full disk: one line naming the file); 2 bad input (one
    line); 130 Ctrl-C, 143 SIGTERM, 129 SIGHUP (one line, after the command has written
    what it finished). pinadapt's warnings print one line each.
    """
    parser = build_parser()
    args, unknown = parser.parse_known_args(argv)
    if unknown:  # said by the command's own parser, which knows its options
        command = parser._subparsers._group_actions[0].choices[args.command]  # type: ignore
        command.error(f"unrecognized arguments: {' '.join(unknown)}")
    with warnings.catch_warnings():
        warnings.showwarning = _one_line_warning
        try:
            shown = " ".join(sys.argv[1:] if argv is None else argv)
            return _locked(args, f"pinadapt {shown}")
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
