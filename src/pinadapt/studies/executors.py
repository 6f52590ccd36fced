"""Where the cases of a sweep run: in this process, in a pool of local processes, or on a
Dask cluster (``dask.distributed``, extra ``dask``).

Every backend runs chunks of cases (:func:`simulate_chunk`), hands each finished row to
``on_row`` as soon as its chunk is done (to stream it to a file), and returns the rows in
the order of the cases. A case that raises is a row whose status says why, never a lost
sweep. Ctrl-C stops the sweep: pending runs are cancelled and :class:`SweepInterrupted`
carries the rows finished so far.

What crosses the wire per task: the chunk of case dicts (plain values, a few hundred bytes
each) and the function by reference (workers import pinadapt); back come the row dicts.
Each worker process caches the robots it loaded (``sweep._robot``), so a robot's URDF is
parsed once per worker, not once per run.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from ..errors import InputError, MissingExtraError, PinadaptError, stop_words, warning_class
from ..validation import count
from .sweep import CASE_KEYS, check_case, simulate_case

#: ``dask=`` value that starts a LocalCluster on this machine.
LOCAL_CLUSTER = "local"
#: Chunks per worker the cases are split into when no chunk size is given: enough to
#: balance uneven runs, few enough that each task costs far more than its scheduling.
CHUNKS_PER_WORKER = 4
#: Largest default chunk [cases].
MAX_CHUNK = 16

#: The key under which a row carries its run's warnings (category name, message) from the
#: process that ran it; the sweep says each once and drops the key.
WARNINGS = "_warnings"

RowCallback = Callable[[int, dict], None]


class SweepInterrupted(PinadaptError):
    """The sweep was stopped (Ctrl-C); ``rows`` maps case index to each finished row."""

    def __init__(self, rows: dict[int, dict], total: int):
        self.rows = rows
        self.total = total
        super().__init__(f"{stop_words()}: {len(rows)} of {total} runs finished")


def simulate_chunk(chunk: Sequence[tuple[int, Mapping]]) -> list[tuple[int, dict]]:
    """Run (index, case) pairs; each gives (index, row), an error row when the case raises."""
    return [(index, _row(case)) for index, case in chunk]


def _row(case: Mapping) -> dict:
    """The case's row; the warnings its run gave travel with it (``WARNINGS``), so that the
    sweep says each once, whichever process ran it.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            row = simulate_case(case)
        except KeyboardInterrupt:
            raise
        except Exception as err:  # noqa: BLE001 - any failure of one run is that run's row
            row = error_row(case, err)
    said = {(w.category.__name__, str(w.message)) for w in caught}
    return row | {WARNINGS: sorted(said)}


def _say_once(row: dict, said: set) -> dict:
    """``row`` without its warnings, each warning said unless an earlier row said it."""
    for category, message in row.pop(WARNINGS, []):
        if (category, message) not in said:
            said.add((category, message))
            warnings.warn(message, warning_class(category), stacklevel=2)
    return row


def error_row(case: Mapping, err: BaseException) -> dict:
    """The row of a case that raised ``err`` (or whose worker died): status and message."""
    row = {k: case.get(k) for k in CASE_KEYS} | dict(case)
    row["status"] = f"error: {type(err).__name__}"
    row["message"] = str(err)
    return row


def _outcome(future, chunk) -> list[tuple[int, dict]]:
    """A finished task's rows; error rows for its cases when the task itself failed."""
    try:
        return future.result()
    except KeyboardInterrupt:
        raise
    except Exception as err:  # noqa: BLE001 - a lost worker loses no row
        return [(index, error_row(case, err)) for index, case in chunk]


def run_sweep(
    cases: Iterable[Mapping],
    workers: int | None = None,
    progress: bool = True,
    on_row: RowCallback | None = None,
    dask: str | None = None,
    chunk_size: int | None = None,
) -> list[dict]:
    """Run every case and return one row per case, in the order of ``cases``.

    Args:
        cases: dicts of settings (see :func:`~pinadapt.studies.sweep.grid`).
        workers: local processes (default: the cores); 1 runs in this process. With
            ``dask=LOCAL_CLUSTER``: the LocalCluster's workers.
        progress: show progress as runs finish: tqdm's bar (extra ``sweep``), or a line
            on stderr every tenth of the runs.
        on_row: called with (case index, row) as each run finishes, in finishing order.
        dask: None (local processes), ``"local"`` (a LocalCluster of ``workers``
            single-threaded processes) or a scheduler address such as ``tcp://host:8786``.
        chunk_size: cases per task (default: 4 tasks per worker of near-equal sizes, at most
            16 cases each; :func:`chunks`).

    Raises:
        SweepInterrupted: on Ctrl-C, with the rows finished so far (already given to
            ``on_row``).

    """
    cases = [dict(c) for c in cases]
    for case in cases:
        check_case(case)
    workers = None if workers is None else count(workers, "workers")
    if chunk_size is not None and not (isinstance(chunk_size, int) and chunk_size >= 1):
        raise InputError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    bar = _progress_bar(len(cases)) if progress else None
    done: dict[int, dict] = {}
    said: set = set()

    def finished(pairs: list[tuple[int, dict]]) -> None:
        for index, row in pairs:
            done[index] = row = _say_once(row, said)
            if on_row is not None:
                on_row(index, row)
        if bar is not None:
            bar.update(len(pairs))

    indexed = list(enumerate(cases))
    try:
        if dask is not None:
            _run_on_dask(indexed, dask, workers, chunk_size, finished)
        elif (workers or os.cpu_count() or 1) == 1:
            for pair in indexed:
                finished(simulate_chunk([pair]))
        else:
            _run_on_pool(indexed, workers or os.cpu_count() or 1, chunk_size, finished)
    except KeyboardInterrupt:
        raise SweepInterrupted(done, len(cases)) from None
    finally:
        if bar is not None:
            bar.close()
    return [done[i] for i in range(len(cases))]


def chunks(indexed: list, workers: int, chunk_size: int | None) -> list[list]:
    """The tasks: ``chunk_size`` cases each; by default CHUNKS_PER_WORKER per worker (more
    when a chunk would exceed MAX_CHUNK cases), of sizes that differ by at most one, the
    larger first, so that the workers finish together (20 cases on 2 workers: 8 tasks of
    3, 3, 3, 3, 2, 2, 2, 2, i.e. 10 cases each, where chunks of 3 gave 12 and 8).
    """
    if chunk_size is not None:
        return [indexed[i : i + chunk_size] for i in range(0, len(indexed), chunk_size)]
    count = min(len(indexed), max(CHUNKS_PER_WORKER * workers, math.ceil(len(indexed) / MAX_CHUNK)))
    size, larger = divmod(len(indexed), count) if count else (0, 0)
    starts = [k * size + min(k, larger) for k in range(count + 1)]
    return [indexed[a:b] for a, b in zip(starts, starts[1:], strict=False)]


#: What a sweep's worker leaves to its parent: Ctrl-C, SIGTERM, SIGHUP (the parent cancels
#: the sweep, keeps the finished rows, and stops the workers).
STOPS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def _ignore_interrupts() -> None:
    """Worker initializer: the stop signals are the parent's to handle (it cancels the
    sweep).
    """
    for signum in STOPS:
        signal.signal(signum, signal.SIG_IGN)


@contextlib.contextmanager
def _interrupts_ignored():
    """Ignore Ctrl-C (SIGINT) while processes are started, so that they ignore it too (an
    ignored signal stays ignored across exec); the previous handler is restored after.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signum: signal.signal(signum, signal.SIG_IGN) for signum in STOPS}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _run_on_pool(indexed, workers: int, chunk_size, finished) -> None:
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_ignore_interrupts)
    try:
        tasks = {pool.submit(simulate_chunk, c): c for c in chunks(indexed, workers, chunk_size)}
        pending = set(tasks)
        while pending:
            complete, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in complete:
                finished(_outcome(future, tasks[future]))
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _run_on_dask(indexed, address: str, workers: int | None, chunk_size, finished) -> None:
    distributed = _distributed()
    cluster = None
    if address == LOCAL_CLUSTER:
        with _interrupts_ignored():  # the workers inherit it: Ctrl-C is this process's
            cluster = distributed.LocalCluster(
                n_workers=workers or os.cpu_count() or 1,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
        client = distributed.Client(cluster)
    else:
        try:
            client = distributed.Client(address, timeout=30)
        except (OSError, ValueError, TimeoutError) as err:
            raise InputError(f"no Dask scheduler at {address!r}: {err}") from err
    futures: list[Any] = []
    try:
        slots = workers or max(1, sum(client.nthreads().values()))
        tasks = chunks(indexed, slots, chunk_size)
        futures = [client.submit(simulate_chunk, c, pure=False) for c in tasks]
        chunk_of = {future.key: chunk for future, chunk in zip(futures, tasks, strict=True)}
        for future in distributed.as_completed(futures):
            finished(_outcome(future, chunk_of[future.key]))
    finally:
        client.cancel(futures)
        client.close()
        if cluster is not None:
            cluster.close()


def _distributed():
    try:
        import distributed
    except ImportError as err:
        raise MissingExtraError("dask.distributed", "dask") from err
    return distributed


def _progress_bar(total: int):
    """tqdm's bar (extra ``sweep``), or a line every tenth of the runs without it."""
    try:
        from tqdm import tqdm
    except ImportError:
        return _Lines(total)
    return tqdm(total=total, unit="run", desc="sweep")


class _Lines:
    """A progress "bar" without tqdm: one line on stderr at every tenth of the runs."""

    def __init__(self, total: int):
        self.total, self.n, self.start = total, 0, time.monotonic()

    def update(self, count: int) -> None:
        """``count`` more runs finished."""
        step = max(1, self.total // 10)
        before, self.n = self.n, self.n + count
        if self.n // step > before // step or self.n == self.total:
            elapsed = time.monotonic() - self.start
            print(f"sweep: {self.n} of {self.total} runs ({elapsed:.0f} s)", file=sys.stderr)

    def close(self) -> None:
        """Nothing to remove."""
