"""The log a robot writes, in the two file formats pinadapt reads and writes.

A log holds, for N samples of k joints, the time of each sample and what was measured at
that instant: joint positions, optionally velocities, and joint torques (sampled, not held
over a period). Units are SI: s, rad or m, rad/s or m/s, N m or N.

``.npz`` (``numpy.savez``): arrays ``t`` (N,) (or a scalar ``dt`` for evenly spaced
samples from 0), ``q`` (N, k), ``tau`` (N, k), optionally ``dq`` (N, k), and ``joints``
(k,) strings naming the columns. Without ``joints`` the columns are taken to be the
robot's first k degrees of freedom, with a warning.

``.csv``: one header line, then one line per sample. The header names each column:
``t`` (the time), and ``q:<joint>``, ``dq:<joint>``, ``tau:<joint>`` for each joint, e.g.
``t,q:panda_joint1,q:panda_joint2,dq:panda_joint1,dq:panda_joint2,tau:panda_joint1,
tau:panda_joint2``; columns may come in any order. The joints are those with a ``q:``
column, in their order.

In both formats ``q_des``, ``dq_des`` and ``ddq_des`` (the desired motion of a controller
that logs it) may be present, as arrays or ``q_des:<joint>`` columns; anything else is
ignored with a warning.
"""

from __future__ import annotations

import io
import warnings
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_file
from ..errors import InputError, PinadaptWarning

#: At most this many samples in a log (10^7: 2.8 hours at 1 kHz); a larger file is refused
#: before it is read.
MAX_LOG_ROWS = 10_000_000
#: Signals of each joint a log may hold, and the optional ones among them.
SIGNALS = ("q", "dq", "tau", "q_des", "dq_des", "ddq_des")
OPTIONAL = ("dq", "q_des", "dq_des", "ddq_des")


class LogWarning(PinadaptWarning):
    """A log that pinadapt reads although something in it is unusual (ignored columns,
    columns without joint names, time that may not be in seconds).
    """


@dataclass
class RobotLog:
    """What a robot wrote: N samples of k joints, checked on construction.

    Attributes:
        t: sample times (N,) [s], non-decreasing (repeated stamps allowed).
        q: joint positions (N, k) [rad or m].
        tau: joint torques (N, k) [N m or N], each measured at its sample's time.
        joints: the k joint names, in column order.
        dq: joint velocities (N, k) [rad/s or m/s], or None when not logged.
        desired: optional ``q_des``, ``dq_des``, ``ddq_des`` arrays (N, k).
        source: the file it came from (for messages).

    """

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    joints: tuple[str, ...]
    dq: np.ndarray | None = None
    desired: dict[str, np.ndarray] = field(default_factory=dict)
    source: str = "<log>"

    def __post_init__(self):
        self.t = _array(self.t, "t", self.source)
        if self.t.ndim != 1:
            raise InputError(f"{self.source}: t must have shape (N,), got {self.t.shape}")
        self.joints = tuple(str(j) for j in self.joints)
        n, k = len(self.t), len(self.joints)
        if k == 0:
            raise InputError(f"{self.source}: the log names no joint")
        duplicated = sorted({j for j in self.joints if self.joints.count(j) > 1})
        if duplicated:
            raise InputError(f"{self.source}: joints {duplicated} appear more than once")
        self.q = self._signal(self.q, "q", n, k)
        self.tau = self._signal(self.tau, "tau", n, k)
        if self.dq is not None:
            self.dq = self._signal(self.dq, "dq", n, k)
        unknown = sorted(set(self.desired) - {"q_des", "dq_des", "ddq_des"})
        if unknown:
            raise InputError(f"{self.source}: unknown desired signals {unknown}")
        self.desired = {name: self._signal(x, name, n, k) for name, x in self.desired.items()}
        if n < 2:
            raise InputError(f"{self.source}: {n} sample(s); a log needs at least 2")
        if n > MAX_LOG_ROWS:
            raise InputError(f"{self.source}: {n} samples, more than {MAX_LOG_ROWS:.3g}")
        backwards = np.flatnonzero(np.diff(self.t) < 0)
        if backwards.size:
            i = int(backwards[0]) + 1
            raise InputError(
                f"{self.source}: time goes backwards at sample {i}: t = {float(self.t[i])!r} s "
                f"after {float(self.t[i - 1])!r} s (times must be non-decreasing)"
            )

    def _signal(self, value, name: str, n: int, k: int) -> np.ndarray:
        array = _array(value, name, self.source)
        if array.shape != (n, k):
            raise InputError(
                f"{self.source}: {name} must have shape (N, k) = ({n}, {k}) (N samples of t, "
                f"k joints), got {array.shape}"
            )
        bad = np.argwhere(~np.isfinite(array))
        if bad.size:
            row, column = (int(i) for i in bad[0])
            raise InputError(
                f"{self.source}: {name}:{self.joints[column]} at sample {row} (t = "
                f"{float(self.t[row])!r} s) is {float(array[row, column])!r}; every value must "
                "be finite "
                f"({len(bad)} such value(s) in {name})"
            )
        return array

    @property
    def samples(self) -> int:
        """N, the number of samples."""
        return len(self.t)

    def rows(self, keep: np.ndarray) -> RobotLog:
        """The log of the samples selected by ``keep`` (a mask or indices)."""
        return RobotLog(
            self.t[keep],
            self.q[keep],
            self.tau[keep],
            self.joints,
            None if self.dq is None else self.dq[keep],
            {name: x[keep] for name, x in self.desired.items()},
            self.source,
        )


def _array(value, name: str, source: str) -> np.ndarray:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise InputError(f"{source}: {name} must be numbers: {err}") from None
    if name == "t":
        bad = np.flatnonzero(~np.isfinite(array.reshape(-1)))
        if bad.size:
            raise InputError(
                f"{source}: t at sample {int(bad[0])} is "
                f"{float(array.reshape(-1)[bad[0]])!r}; every time must be finite"
            )
    return array


def read_log(path: str | Path) -> RobotLog:
    """Read a ``.npz`` or ``.csv`` log (see the module for the formats).

    Raises:
        InputError: a missing or unreadable file, a format that is not npz or csv, a
            missing or misshapen signal, a value that is not a finite number (naming the
            column and the sample), time that goes backwards, more than
            :data:`MAX_LOG_ROWS` samples (refused before the file is read whole).

    Warns:
        LogWarning: ignored columns, an npz without joint names, time that may not be in
            seconds.

    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such log file")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        log = _read_npz(path)
    elif suffix == ".csv":
        log = _read_csv(path)
    else:
        raise InputError(f"{path}: a log must be a .npz or a .csv file, got {suffix or 'none'}")
    steps = np.diff(log.t)
    median = float(np.median(steps))
    if not 1e-6 <= median <= 0.5:
        warnings.warn(
            f"{path}: the median time step is {median:g}; times are read in seconds",
            LogWarning,
            stacklevel=2,
        )
    return log


def _read_npz(path: Path) -> RobotLog:
    source = str(path)
    try:
        with zipfile.ZipFile(path) as archive:
            shapes = {}
            for info in archive.infolist():
                if not info.filename.endswith(".npy"):
                    continue
                with archive.open(info) as member:
                    major, _ = np.lib.format.read_magic(member)
                    read = (
                        np.lib.format.read_array_header_1_0
                        if major == 1
                        else np.lib.format.read_array_header_2_0
                    )
                    shape = read(member)[0]
                shapes[info.filename[:-4]] = shape
    except (zipfile.BadZipFile, ValueError, OSError) as err:
        raise InputError(f"{source}: not a readable .npz file: {err}") from None
    too_long = {name: s for name, s in shapes.items() if s and s[0] > MAX_LOG_ROWS}
    if too_long:
        name, shape = next(iter(too_long.items()))
        raise InputError(
            f"{source}: {name} has {shape[0]:,} samples, more than the {MAX_LOG_ROWS:,} a log "
            "may hold"
        )
    missing = [n for n in ("q", "tau") if n not in shapes]
    if "t" not in shapes and "dt" not in shapes:
        missing.insert(0, "t")
    if missing:
        raise InputError(
            f"{source}: missing arrays {missing}; a log has t (N,), q (N, k), tau (N, k), "
            f"optionally dq (N, k) and joints (k,); it has {sorted(shapes)}"
        )
    known = {"t", "dt", "joints", *SIGNALS}
    ignored = sorted(set(shapes) - known)
    if ignored:
        warnings.warn(
            f"{source}: arrays {ignored} ignored (pinadapt reads {sorted(known)})",
            LogWarning,
            stacklevel=3,
        )
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in shapes if name in known}
    except ValueError as err:
        raise InputError(
            f"{source}: {err} (joint names must be an array of strings, e.g. "
            "np.array(names, dtype=str), not objects)"
        ) from None
    q = arrays["q"]
    if np.ndim(q) != 2:
        raise InputError(f"{source}: q must have shape (N, k), got {np.shape(q)}")
    if "joints" in arrays:
        joints = arrays["joints"]
        if joints.dtype.kind not in "US" or joints.ndim != 1:
            raise InputError(
                f"{source}: joints must be a (k,) array of strings, got {joints.dtype} "
                f"{joints.shape}"
            )
        names = tuple(str(j) for j in joints)
        if len(names) != q.shape[1]:
            raise InputError(
                f"{source}: joints names {len(names)} joints but q has {q.shape[1]} columns"
            )
    else:
        names = tuple(f"#{i}" for i in range(q.shape[1]))
    if "t" in arrays:
        t = arrays["t"]
    else:
        dt = arrays["dt"]
        if np.ndim(dt) != 0 or not float(dt) > 0:
            raise InputError(f"{source}: dt must be one positive number, got {dt!r}")
        t = np.arange(q.shape[0]) * float(dt)
    desired: dict[str, np.ndarray] = {
        n: arrays[n] for n in ("q_des", "dq_des", "ddq_des") if n in arrays
    }
    return RobotLog(t, q, arrays["tau"], names, arrays.get("dq"), desired, source)


def _count_rows(path: Path, limit: int) -> int:
    """Lines after the header, counted up to ``limit + 1`` (a larger file is not read on)."""
    count = 0
    with path.open("rb") as file:
        file.readline()
        last = b"\n"
        while chunk := file.read(1 << 22):
            count += chunk.count(b"\n")
            last = chunk[-1:]
            if count > limit:
                break
    return count + (last != b"\n")


def _read_csv(path: Path) -> RobotLog:
    source = str(path)
    try:
        with path.open(encoding="utf-8") as file:
            header = file.readline()
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"{source}: cannot read the header line: {err}") from None
    names = [c.strip() for c in header.strip().split(",")]
    if "t" not in names:
        raise InputError(
            f"{source}: the header has no 't' column; a log's header is t, q:<joint>, "
            f"dq:<joint>, tau:<joint> (got {header.strip()[:200]!r})"
        )
    columns: dict[str, dict[str, int]] = {s: {} for s in SIGNALS}
    ignored = []
    for index, name in enumerate(names):
        if name == "t":
            continue
        kind, colon, joint = name.partition(":")
        if not colon or kind not in columns or not joint:
            ignored.append(name)
            continue
        if joint in columns[kind]:
            raise InputError(f"{source}: column {name!r} appears twice")
        columns[kind][joint] = index
    if ignored:
        warnings.warn(
            f"{source}: columns {ignored} ignored (pinadapt reads t and "
            f"{', '.join(s + ':<joint>' for s in SIGNALS)})",
            LogWarning,
            stacklevel=3,
        )
    joints = list(columns["q"])
    if not joints:
        raise InputError(f"{source}: no 'q:<joint>' column: the header names no joint")
    for kind in ("tau", *OPTIONAL):
        extra = sorted(set(columns[kind]) - set(joints))
        if extra:
            raise InputError(f"{source}: columns {[f'{kind}:{j}' for j in extra]} have no q:")
    lacking = [j for j in joints if j not in columns["tau"]]
    if lacking:
        raise InputError(
            f"{source}: joints {lacking} have no torque column (tau:<joint>); every joint "
            "with a position needs its torque"
        )
    for kind in OPTIONAL:
        partial = columns[kind] and len(columns[kind]) != len(joints)
        if partial:
            missing = [j for j in joints if j not in columns[kind]]
            raise InputError(
                f"{source}: {kind} is logged for some joints but not for {missing}: log it "
                "for every joint or for none"
            )
    rows = _count_rows(path, MAX_LOG_ROWS)
    if rows > MAX_LOG_ROWS:
        raise InputError(
            f"{source}: more than {MAX_LOG_ROWS:,} samples (rows), the most a log may hold"
        )
    rows -= _cut_short(path, len(names))
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, encoding="utf-8", max_rows=rows)
    except ValueError as err:
        raise InputError(f"{source}: {_csv_problem(str(err), names)}") from None
    if data.shape[1] != len(names):
        raise InputError(
            f"{source}: rows have {data.shape[1]} values, the header names {len(names)}"
        )
    t = data[:, names.index("t")]

    def signal(kind: str) -> np.ndarray:
        return data[:, [columns[kind][j] for j in joints]]

    desired = {k: signal(k) for k in ("q_des", "dq_des", "ddq_des") if columns[k]}
    dq = signal("dq") if columns["dq"] else None
    return RobotLog(t, signal("q"), signal("tau"), tuple(joints), dq, desired, source)


def _cut_short(path: Path, columns: int) -> int:
    """1 when the file's last line has no newline and fewer values than the header (a log
    stopped while it was written: left out, with a warning), else 0.
    """
    with path.open("rb") as file:
        file.seek(max(0, path.stat().st_size - 65536))
        tail = file.read()
    if not tail or tail.endswith(b"\n"):
        return 0
    last = tail.rsplit(b"\n", 1)[-1]
    if last.count(b",") + 1 >= columns:
        return 0
    warnings.warn(
        f"{path}: its last line is cut short (a log stopped while it was written): left out",
        LogWarning,
        stacklevel=4,
    )
    return 1


def _csv_problem(message: str, names: list[str]) -> str:
    """numpy's loadtxt message with the column named (its rows count from 0 after the
    header, its columns from 1).
    """
    import re

    found = re.search(r"at row (\d+), column (\d+)", message)
    if not found:
        return f"not a table of numbers: {message}"
    row, column = int(found.group(1)), int(found.group(2))
    value = re.search(r"string '([^']*)'", message)
    shown = f"{value.group(1)!r}" if value else "a value"
    name = names[column - 1] if 0 < column <= len(names) else f"column {column}"
    return f"line {row + 2}, column {name!r}: {shown} is not a number"


def write_log(log: RobotLog, path: str | Path) -> Path:
    """Write ``log`` to ``path`` (.npz or .csv by its suffix), whole or not at all.

    The CSV holds every value with 17 significant digits, so both formats read back equal.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    signals: dict[str, Any] = {"q": log.q, "tau": log.tau}
    if log.dq is not None:
        signals["dq"] = log.dq
    signals.update(log.desired)
    if suffix == ".npz":
        buffer = io.BytesIO()
        np.savez(buffer, t=log.t, joints=np.array(log.joints, dtype=str), **signals)
        with atomic_file(path) as file:
            file.write(buffer.getvalue())
        return path
    if suffix != ".csv":
        raise InputError(f"{path}: a log is written as .npz or .csv, got {suffix or 'none'}")
    header = ["t"] + [f"{kind}:{joint}" for kind in signals for joint in log.joints]
    table = np.column_stack([log.t, *signals.values()])
    with atomic_file(path, "w") as file:
        file.write(",".join(header) + "\n")
        np.savetxt(file, table, delimiter=",", fmt="%.17g")
    return path
