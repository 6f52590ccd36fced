"""Files of a study: metrics.json, one .npz per run, and the CSV table of a sweep."""

from __future__ import annotations

import csv
import json
import os
import re
import signal
import threading
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from ..atomic import write_text


def file_stem(label: str) -> str:
    """``label`` (a law name or spec such as ``slotine-li:gamma=0.1``) as a portable file
    name part: letters, digits, ``.``, ``_`` and ``-``; anything else becomes ``_``.
    """
    return re.sub(r"[^A-Za-z0-9._-]", "_", label)


def write_outputs(out: Path, document: dict, results: dict) -> list[Path]:
    """Write ``metrics.json`` (``document``, strict JSON: a NaN or infinity in it is a bug
    and raises ValueError) and ``timeseries-<name>.npz`` for each result. A Ctrl-C while
    they are written is answered (KeyboardInterrupt) once every file is whole.
    """
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "metrics.json"]
    text = json.dumps(document, indent=2, allow_nan=False) + "\n"
    with ctrl_c_deferred():
        write_text(written[0], text)
        for name, result in results.items():
            written.append(result.to_npz(out / f"timeseries-{file_stem(name)}.npz"))
    return written


#: The signals held while files are written (each stops the command once they are whole).
HELD = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


@contextmanager
def ctrl_c_deferred() -> Iterator[None]:
    """Hold Ctrl-C (SIGINT), SIGTERM and SIGHUP that arrive inside the block until it ends,
    then answer the first as its handler would have (KeyboardInterrupt, or the command's
    :class:`~pinadapt.errors.Terminated`); outside the main thread, where no signal
    arrives, nothing changes, and a signal Python does not handle is left alone.
    """
    main = threading.current_thread() is threading.main_thread()
    if not main:
        yield
        return
    previous = {s: signal.getsignal(s) for s in HELD}
    held: list[tuple] = []
    for signum, handler in previous.items():
        if callable(handler):
            signal.signal(signum, lambda *received: held.append(received))
    try:
        yield
    finally:
        for signum, handler in previous.items():
            if callable(handler):
                signal.signal(signum, handler)
    if held:
        handler = previous[held[0][0]]
        assert callable(handler)  # only callable handlers were replaced
        handler(*held[0])


def write_csv(rows: Sequence[Mapping], path: Path) -> Path:
    """All rows in one CSV table (columns: the union of the rows' keys, first-seen order)."""
    writer = RowWriter(path)
    writer.rewrite(rows)
    writer.close()
    return path


class RowWriter:
    """A CSV table written row by row as rows arrive, so that a study stopped part-way
    keeps every finished row on disk (each row is flushed to the file when added).

    Columns are the union of the rows' keys in first-seen order; a row with a new key
    rewrites the file with the wider header (earlier rows get empty cells there).

    Args:
        path: the CSV file; it is created (with its folders) or emptied at once.

    """

    def __init__(self, path: Path):
        self.path = Path(path)
        self.rows: list[Mapping] = []
        self.columns: list[str] = []
        self._file: IO[str] | None = None
        self.rewrite([])

    def add(self, row: Mapping) -> None:
        """Append ``row`` to the file (flushed before returning)."""
        self.rows.append(row)
        if self._file is None or any(key not in self._known for key in row):
            self.rewrite(self.rows)
            return
        self._writer.writerow(row)
        self._file.flush()

    def rewrite(self, rows: Sequence[Mapping]) -> None:
        """Write the whole file anew with ``rows`` (e.g. all rows in grid order at the end)."""
        self.close()
        self.rows = list(rows)
        self.columns = list(dict.fromkeys([*self.columns, *(k for r in self.rows for k in r)]))
        self._known = set(self.columns)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        partial = self.path.with_name(self.path.name + ".partial")
        with partial.open("w", newline="") as file:
            writer = csv.DictWriter(file, fieldnames=self.columns)
            if self.columns:
                writer.writeheader()
            writer.writerows(self.rows)
        os.replace(partial, self.path)
        self._file = self.path.open("a", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=self.columns)

    def close(self) -> None:
        """Close the file (the rows are on disk already); :meth:`rewrite` opens it again."""
        if self._file is not None:
            self._file.close()
            self._file = None


def write_run_log(result, robot, path: Path) -> Path:
    """The run's log as a robot would have written it (:mod:`pinadapt.logs`): t, the
    measured q (as joint angles) and dq, the torque applied, q_des and dq_des; ``.csv`` or
    ``.npz`` by the suffix of ``path``, whole or not at all.
    """
    from ..logs import RobotLog, write_log

    done = len(result.t)  # a run that stopped early holds its samples up to then
    log = RobotLog(
        result.t,
        robot.angles(result.q),
        result.tau_applied,
        tuple(robot.joint_names),
        result.dq,
        {"q_des": robot.angles(result.q_des[:done]), "dq_des": result.dq_des[:done]},
        str(path),
    )
    return write_log(log, path)
