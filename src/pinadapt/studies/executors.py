"""Where the cases of a sweep run: in this process or in a pool of local processes."""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Iterable, Iterator, Mapping

from ..errors import Interrupted, MissingExtraError
from ..validation import count
from .sweep import check_case, simulate_case


def run_sweep(
    cases: Iterable[Mapping], workers: int | None = None, progress: bool = True
) -> list[dict]:
    """Run every case, ``workers`` processes at a time (default: the cores), in order.

    Args:
        cases: dicts of settings (see :func:`~pinadapt.studies.sweep.grid`).
        workers: processes; 1 runs in this process.
        progress: show a tqdm progress bar (extra ``sweep``).

    Returns:
        One row per case, in the order of ``cases``.

    Raises:
        Interrupted: on Ctrl-C; its ``partial`` holds the rows finished so far (in order).

    """
    cases = [dict(c) for c in cases]
    for case in cases:
        check_case(case)
    workers = (os.cpu_count() or 1) if workers is None else count(workers, "workers")
    bar = _progress_bar(len(cases)) if progress else None
    rows: list[dict] = []
    try:
        if workers == 1:
            for case in cases:
                rows.append(simulate_case(case))
                if bar is not None:
                    bar.update()
        else:
            for row in _local_pool(cases, workers):
                rows.append(row)
                if bar is not None:
                    bar.update()
    except (KeyboardInterrupt, Interrupted):
        raise Interrupted(
            f"interrupted (Ctrl-C) after {len(rows)} of {len(cases)} runs", partial=rows
        ) from None
    finally:
        if bar is not None:
            bar.close()
    return rows


def _ignore_interrupts() -> None:
    """Pool workers leave Ctrl-C to the parent, which stops them (no traceback per worker)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _local_pool(cases: list[Mapping], workers: int) -> Iterator[dict]:
    """The rows of ``cases`` from ``workers`` local processes, in order; on Ctrl-C (or any
    error) the workers are stopped at once.
    """
    pool = multiprocessing.Pool(workers, initializer=_ignore_interrupts)
    try:
        yield from pool.imap(simulate_case, cases)
    finally:
        pool.terminate()
        pool.join()


def _progress_bar(total: int):
    try:
        from tqdm import tqdm
    except ImportError as err:
        raise MissingExtraError(
            "tqdm", "sweep", "or run without a progress bar: --no-progress"
        ) from err
    return tqdm(total=total, unit="run", desc="sweep")
