"""A log written as a control loop runs, in the format ``pinadapt identify --log`` reads.

:class:`LogWriter` takes one row per period (time, measured q and dq, the torque sent, and
the desired motion when given) and streams them to a ``.csv`` file (header ``t``,
``q:<joint>``, ``dq:<joint>``, ``tau:<joint>``, then ``q_des:<joint>``, ``dq_des:<joint>``):
rows are kept in a fixed buffer and written in whole lines every ``flush_rows`` rows, so
memory stays bounded for hours at 1 kHz and the file ends on a whole row after any stop
(:func:`~.format.read_log` leaves out a last line cut short by a crash, with a warning).
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from pathlib import Path
from typing import IO

import numpy as np

from ..errors import InputError
from ..model.robot import Robot


class LogWriter:
    """Rows of a robot's log, streamed to a CSV file.

    Args:
        path: the ``.csv`` file (created or emptied; its folder must exist).
        joints: the robot (its joint names; configurations are written as joint angles,
            continuous joints included) or the joint names, k of them.
        desired: whether rows carry q_des and dq_des.
        flush_rows: rows kept in memory before they are written out.

    Use it as a context manager, or call :meth:`close` at the end.

    """

    def __init__(
        self,
        path: str | Path,
        joints: Robot | Sequence[str],
        desired: bool = False,
        flush_rows: int = 1000,
    ):
        self.path = Path(path)
        if self.path.suffix.lower() != ".csv":
            raise InputError(f"{self.path}: a streamed log is a .csv file")
        self.robot = joints if isinstance(joints, Robot) else None
        self.joints = list(joints.joint_names if isinstance(joints, Robot) else joints)
        if not self.joints or len(set(self.joints)) != len(self.joints):
            raise InputError(f"a log needs distinct joint names, got {self.joints}")
        if not isinstance(flush_rows, int) or flush_rows < 1:
            raise InputError(f"flush_rows must be a whole number >= 1, got {flush_rows!r}")
        self.desired = bool(desired)
        kinds = ["q", "dq", "tau"] + (["q_des", "dq_des"] if desired else [])
        header = ["t"] + [f"{kind}:{joint}" for kind in kinds for joint in self.joints]
        self._rows = np.empty((flush_rows, len(header)))
        self._count = 0
        self.rows_written = 0
        self._file: IO[str] | None = self.path.open("w", encoding="utf-8", newline="")
        self._file.write(",".join(header) + "\n")
        self._file.flush()

    def _angles(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if self.robot is not None and self.robot.nq != self.robot.nv:
            return self.robot.angles(q[None])[0]
        return q

    def add(self, t: float, q, dq, tau, q_des=None, dq_des=None) -> None:
        """One row: time [s], measured q (nq,) and dq (nv,), the torque sent (nv,) [N m],
        and q_des, dq_des when the log has the desired motion.
        """
        if self._file is None:
            raise InputError(f"{self.path}: the log is closed")
        k = len(self.joints)
        parts = [self._angles(q), dq, tau]
        if self.desired:
            if q_des is None or dq_des is None:
                raise InputError("this log's rows need q_des and dq_des")
            parts += [self._angles(q_des), dq_des]
        row = self._rows[self._count]
        row[0] = t
        for i, part in enumerate(parts):
            values = np.asarray(part, dtype=float)
            if values.shape != (k,):
                raise InputError(
                    f"a log row's signal {i} must have shape ({k},), got {values.shape}"
                )
            row[1 + i * k : 1 + (i + 1) * k] = values
        self._count += 1
        if self._count == len(self._rows):
            self.flush()

    def flush(self) -> None:
        """Write the rows kept so far, in whole lines, and push them to the disk."""
        if self._file is None or self._count == 0:
            return
        text = io.StringIO()
        np.savetxt(text, self._rows[: self._count], delimiter=",", fmt="%.17g")
        self._file.write(text.getvalue())
        self._file.flush()
        os.fsync(self._file.fileno())
        self.rows_written += self._count
        self._count = 0

    def close(self) -> None:
        """Write what is left and close the file."""
        if self._file is None:
            return
        try:
            self.flush()
        finally:
            self._file.close()
            self._file = None

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
