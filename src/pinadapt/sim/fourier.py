"""A finite Fourier series trajectory (Swevers et al., 1997), the excitation of identification."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..model.robot import Robot
from ..validation import positive_scalar, vector
from .trajectory import Trajectory


class FourierTrajectory(Trajectory):
    """x_i(t) = c_i + sum_l a_il / (w l) sin(w l t) - b_il / (w l) cos(w l t), w = 2 pi f.

    Periodic with period 1 / f; it does not start at rest (a closed-loop run starts the
    plant on the trajectory).

    Args:
        start: configuration (nq,) the motion is laid on.
        robot: the robot (nq, nv and the configuration space).
        a, b: coefficients (nv, H) [rad/s or m/s], H harmonics.
        frequency: f [Hz], the base frequency.
        offset: c (nv,) [rad or m], default 0.

    """

    def __init__(self, start, robot: Robot, a, b, frequency: float = 0.1, offset=None):
        super().__init__(robot, start, robot.nv)
        self.a, self.b = np.array(a, dtype=float), np.array(b, dtype=float)
        if self.a.ndim != 2 or self.a.shape[0] != robot.nv or self.a.shape != self.b.shape:
            raise InputError(
                f"Fourier coefficients a, b must both have shape ({robot.nv}, H), "
                f"got {self.a.shape} and {self.b.shape}"
            )
        if not (np.isfinite(self.a).all() and np.isfinite(self.b).all()):
            raise InputError("Fourier coefficients must be finite")
        self.frequency = positive_scalar(frequency, "frequency")
        self.offset = np.zeros(robot.nv) if offset is None else vector(offset, robot.nv, "offset")
        self._omega = 2 * np.pi * self.frequency * np.arange(1, self.a.shape[1] + 1)  # (H,)

    @property
    def period(self) -> float:
        """1 / f [s]."""
        return 1.0 / self.frequency

    def tangent(self, times: np.ndarray):
        """The series and its first two derivatives, each (N, nv)."""
        wt = times[:, None] * self._omega  # (N, H)
        sin, cos = np.sin(wt), np.cos(wt)
        w = self._omega
        x = self.offset + (sin / w) @ self.a.T - (cos / w) @ self.b.T
        dx = cos @ self.a.T + sin @ self.b.T
        ddx = -(sin * w) @ self.a.T + (cos * w) @ self.b.T
        return x, dx, ddx


class RampedTrajectory(Trajectory):
    """A motion faded in and out: x_r(t) = c w(t) x(t), w rising from 0 to 1 over ``ramp``
    [s] (quintic, zero slope and curvature at both ends), 1 in the middle, falling back to
    0 at ``duration``, 0 after it; c (nv,) scales each joint. It starts and ends at rest,
    at its start configuration, with zero acceleration.

    Args:
        inner: the motion (its robot and start are this one's).
        duration: [s]; ramp: [s], at most half the duration.
        scale: c, a number or (nv,), default 1.

    """

    def __init__(self, inner: Trajectory, duration: float, ramp: float, scale=1.0):
        super().__init__(inner.robot, inner.start, inner.nv)
        self.inner = inner
        self.duration = positive_scalar(duration, "duration")
        self.ramp = positive_scalar(ramp, "ramp")
        if self.ramp > self.duration / 2:
            raise InputError(
                f"ramp {self.ramp:g} s must be at most half the duration {self.duration:g} s"
            )
        self.scale = np.broadcast_to(np.asarray(scale, dtype=float), (inner.nv,)).copy()

    def window(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """w, dw/dt, d2w/dt2 at ``times`` (N,), each (N,)."""
        rise = np.clip(times / self.ramp, 0.0, 1.0)
        fall = np.clip((self.duration - times) / self.ramp, 0.0, 1.0)
        w = np.ones_like(times)
        dw, ddw = np.zeros_like(times), np.zeros_like(times)
        for tau, direction in ((rise, 1.0), (fall, -1.0)):
            edge = tau < 1.0
            s = tau[edge]
            w[edge] *= s**3 * (10 - 15 * s + 6 * s**2)
            dw[edge] = direction * 30 * s**2 * (1 - s) ** 2 / self.ramp
            ddw[edge] = 60 * s * (1 - s) * (1 - 2 * s) / self.ramp**2
        return w, dw, ddw

    def tangent(self, times: np.ndarray):
        """c w x, c (w' x + w x'), c (w'' x + 2 w' x' + w x''), each (N, nv)."""
        x, dx, ddx = self.inner.tangent(times)
        w, dw, ddw = (v[:, None] for v in self.window(times))
        c = self.scale
        return c * w * x, c * (dw * x + w * dx), c * (ddw * x + 2 * dw * dx + w * ddx)
