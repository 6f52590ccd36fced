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
