"""The ``pinadapt`` command: ``reproduce``, ``run``, ``check``, ``sweep``, ``identify``,
``robots``, ``laws`` (:mod:`.dispatch` parses and dispatches; one module per command).

This module imports nothing heavy, so that a Ctrl-C while the command starts (importing
Pinocchio takes a few tenths of a second) is answered like one during the work.
"""

from __future__ import annotations

import os
import sys

#: Exit status after Ctrl-C (128 + SIGINT, as a shell reports it).
INTERRUPTED = 130


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (errors print one line, status 2;
    pinadapt's warnings print one line each; Ctrl-C prints one line, status 130, after the
    command has written what it finished, or at once while the command starts).
    """
    try:
        from .dispatch import main as dispatch

        return dispatch(argv)
    except KeyboardInterrupt:
        print("pinadapt: interrupted (Ctrl-C)", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:  # `pinadapt laws | head`: the reader left, nothing to report
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
