"""From the samples a robot logged to smooth signals: clean, split at gaps, resample, filter
without phase lag, differentiate.

Real logs are irregular: steps jitter (0.7 to 9 ms in a 1 kHz log), stamps repeat, a
sample can be logged twice, the logger can miss a stretch. Here:

1. **Repeated stamps** (equal times) are merged into one sample, their mean; a **repeated
   sample** (every position equal to the previous sample's: a logger that read a stale
   state, or joints still between two encoder counts) is dropped, so that the positions
   are interpolated across it rather than held.
2. **Gaps**: a step longer than ``max(4 median steps, 0.2 / cutoff)`` ends a segment; each
   segment is processed on its own, never interpolated across.
3. Each segment is **resampled** onto an even grid at ``rate`` (linear interpolation;
   default the log's median rate) and **filtered** forwards and backwards (zero phase) by
   a Butterworth low-pass of ``order`` at ``cutoff`` [Hz]: positions, velocities and
   torques alike, so that both sides of the dynamics see the same filter.
4. **Velocities** are the logged ones, filtered, or the derivative of the filtered
   positions (when the log has none, or when asked); **accelerations** the derivative of
   the filtered velocities (central differences).
5. One cut-off period at each end of a segment (the filter's start) is left out of use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..logs import RobotLog


@dataclass(frozen=True)
class Filtering:
    """How the samples become signals.

    Attributes:
        cutoff: cut-off frequency [Hz] of the zero-phase low-pass.
        order: order of the Butterworth filter (applied twice: forwards and backwards).
        rate: resampling rate [Hz]; None: the log's median rate.
        differentiate: differentiate the filtered positions even when velocities are logged.

    """

    cutoff: float = 10.0
    order: int = 4
    rate: float | None = None
    differentiate: bool = False


@dataclass
class Cleaning:
    """What :func:`clean` did: counts of merged stamps and dropped samples."""

    repeated_stamps: int
    repeated_samples: int


def clean(log: RobotLog) -> tuple[RobotLog, Cleaning]:
    """``log`` with repeated stamps merged (mean of their samples) and repeated samples
    (every position equal to the previous sample's) dropped.
    """
    same = np.all(log.q[1:] == log.q[:-1], axis=1)
    keep = np.concatenate(([True], ~same))
    repeated_samples = int(np.sum(same))
    log = log.rows(keep)
    stamps, counts = np.unique(log.t, return_counts=True)
    repeated = int(np.sum(counts - 1))
    if repeated:
        groups = np.repeat(np.arange(len(stamps)), counts)  # t is sorted: groups in order

        def mean(x: np.ndarray) -> np.ndarray:
            sums = np.zeros((len(stamps), x.shape[1]))
            np.add.at(sums, groups, x)
            return sums / counts[:, None]

        dq = None if log.dq is None else mean(log.dq)
        log = RobotLog(stamps, mean(log.q), mean(log.tau), log.joints, dq, {}, log.source)
    return log, Cleaning(repeated, repeated_samples)


def gap_threshold(t: np.ndarray, cutoff: float) -> float:
    """The step [s] beyond which the log has a gap: max(4 median steps, 0.2 / cutoff)."""
    return max(4.0 * float(np.median(np.diff(t))), 0.2 / cutoff)


def split(t: np.ndarray, threshold: float) -> list[tuple[int, int]]:
    """Index ranges [start, stop) of the stretches of ``t`` without a step above
    ``threshold``.
    """
    breaks = np.flatnonzero(np.diff(t) > threshold) + 1
    edges = [0, *breaks.tolist(), len(t)]
    return list(zip(edges[:-1], edges[1:], strict=True))


@dataclass
class Segment:
    """One stretch of a log without gaps, resampled and filtered.

    Attributes:
        t: the even grid (n,) [s].
        q, dq, ddq: filtered positions, their velocities and accelerations (n, k).
        tau: filtered torques (n, k).
        edge: samples at each end inside the filter's start (left out of use).
        derivative: the derivative of the filtered positions (n, k) when ``dq`` is the
            logged velocity, filtered; else None.

    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    edge: int
    derivative: np.ndarray | None = None

    def differentiated(self) -> Segment:
        """The segment with the derivative of the filtered positions as its velocity."""
        if self.derivative is None:
            return self
        step = float(self.t[1] - self.t[0])
        ddq = np.gradient(self.derivative, step, axis=0)
        return Segment(self.t, self.q, self.derivative, ddq, self.tau, self.edge)

    @property
    def start(self) -> float:
        """First time [s] in use (after the filter's start)."""
        return float(self.t[self.edge])

    @property
    def stop(self) -> float:
        """Last time [s] in use."""
        return float(self.t[len(self.t) - 1 - self.edge])

    def inner(self, step: int = 1) -> np.ndarray:
        """Indices of the grid in use, every ``step``-th."""
        return np.arange(self.edge, len(self.t) - self.edge, step)

    def at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, dq, ddq (len(times), k) interpolated at ``times`` (within [start, stop])."""
        return tuple(  # type: ignore[return-value]
            np.column_stack([np.interp(times, self.t, x[:, j]) for j in range(x.shape[1])])
            for x in (self.q, self.dq, self.ddq)
        )


def smooth(
    t: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray | None,
    tau: np.ndarray,
    filtering: Filtering,
    rate: float,
) -> Segment:
    """One gap-free stretch (times ``t`` (n,), q, dq or None, tau (n, k)) resampled at
    ``rate`` [Hz] and filtered as :class:`Filtering` says.
    """
    import scipy.signal

    step = 1.0 / rate
    count = int(math.floor((t[-1] - t[0]) * rate + 1e-9)) + 1
    grid = t[0] + step * np.arange(count)

    def resampled(x: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(grid, t, x[:, j]) for j in range(x.shape[1])])

    sos = scipy.signal.butter(filtering.order, filtering.cutoff, fs=rate, output="sos")
    pad = min(count - 1, int(3 * rate / filtering.cutoff))

    def filtered(x: np.ndarray) -> np.ndarray:
        return scipy.signal.sosfiltfilt(sos, resampled(x), axis=0, padlen=pad)

    q_f = filtered(q)
    derivative = np.gradient(q_f, step, axis=0)
    edge = int(math.ceil(rate / filtering.cutoff))
    if dq is None:
        ddq = np.gradient(derivative, step, axis=0)
        return Segment(grid, q_f, derivative, ddq, filtered(tau), edge)
    dq_f = filtered(dq)
    ddq = np.gradient(dq_f, step, axis=0)
    segment = Segment(grid, q_f, dq_f, ddq, filtered(tau), edge, derivative)
    return segment.differentiated() if filtering.differentiate else segment


def segments(
    log: RobotLog, filtering: Filtering, rate: float, minimum: float
) -> tuple[list[Segment], list[tuple[float, float]]]:
    """The log's gap-free stretches, smoothed (:func:`smooth`), and the (start, stop) [s]
    of the stretches left out because they are shorter than ``minimum`` [s] plus the
    filter's two ends.
    """
    threshold = gap_threshold(log.t, filtering.cutoff)
    kept, dropped = [], []
    needed = minimum + 2.0 / filtering.cutoff
    for start, stop in split(log.t, threshold):
        t = log.t[start:stop]
        if t[-1] - t[0] < needed or stop - start < 4:
            dropped.append((float(t[0]), float(t[-1])))
            continue
        dq = None if log.dq is None else log.dq[start:stop]
        kept.append(smooth(t, log.q[start:stop], dq, log.tau[start:stop], filtering, rate))
    return kept, dropped


def median_rate(t: np.ndarray) -> float:
    """1 / the median step [Hz] of the times ``t``."""
    step = float(np.median(np.diff(t)))
    if not step > 0:
        raise InputError("the log's median time step is 0: most samples share their stamps")
    return 1.0 / step
