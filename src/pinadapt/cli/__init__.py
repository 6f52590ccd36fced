"""The ``pinadapt`` command: ``reproduce``, ``run``, ``check``, ``sweep``, ``identify``,
``robots``, ``laws`` (:mod:`.dispatch` parses and dispatches; one module per command).

This module imports nothing heavy, so that a Ctrl-C while the command starts (importing
Pinocchio takes a few tenths of a second) is answered like one during the work.
"""

from __future__ import annotations

import os
import signal
import sys

#: The BLAS thread pools the command gives one thread each, unless the environment sets
#: them: pinadapt's matrices are at most about 1000 wide and a control period is a chain of
#: small solves, where BLAS threads that share the cores with other work cost far more than
#: they save (2 cores at load 4: `pinadapt run --robot alex_nub_hands --law barrier
#: --duration 0.2` took 32.9 s with OpenBLAS's 2 threads, 1.3 s with one; a 1010-unknown
#: solve 160 ms against 21 ms at load 2.5). Set before numpy loads.
ONE_THREAD = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (errors print one line, status 2;
    pinadapt's warnings print one line each; Ctrl-C prints one line, status 130, after the
    command has written what it finished, or at once while the command starts). BLAS runs
    one thread per pool unless the environment says otherwise (:data:`ONE_THREAD`).
    """
    for name in ONE_THREAD:
        os.environ.setdefault(name, "1")
    previous = _stop_on_signals()
    try:
        from .dispatch import main as dispatch

        return dispatch(argv)
    except KeyboardInterrupt:
        from ..errors import stop_words, stopping_signal

        print(f"pinadapt: {stop_words()}", file=sys.stderr)
        return 128 + stopping_signal()
    except BrokenPipeError:  # `pinadapt laws | head`: the reader left, nothing to report
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _stop_on_signals() -> dict:
    """SIGTERM and SIGHUP stop the command as Ctrl-C does (what finished is written, one
    line, exit 128 + the signal): each raises :class:`~pinadapt.errors.Terminated` where it
    lands. Returns the handlers that were there (in the main thread only).
    """
    import threading

    if threading.current_thread() is not threading.main_thread():
        return {}
    from ..errors import Terminated, record_stop

    def stop(signum, frame):
        record_stop(signum)
        raise Terminated(signum)

    previous = {}
    for signum in (signal.SIGTERM, signal.SIGHUP):
        previous[signum] = signal.signal(signum, stop)
    return previous
