"""Desired joint trajectories: (q, dq, ddq) at time t.

Every trajectory is a motion x(t) in the tangent space (nv,) laid on a start configuration:
q(t) = integrate(q_start, x(t)), dq = dx/dt, ddq = d2x/dt2. For the 1-DOF joints pinadapt
supports (revolute, continuous, prismatic) this is exact, continuous joints included.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..errors import InputError
from ..model.robot import Robot
from ..validation import per_joint, positive_scalar, vector


class Trajectory(ABC):
    """A desired motion. Call it with t [s] to get (q (nq,), dq (nv,), ddq (nv,)), or
    :meth:`sample` it on many times at once.
    """

    def __init__(self, robot: Robot | None, start, nv: int):
        self.robot = robot
        size = robot.nq if robot is not None else nv
        self.start = robot.configuration(start, "start") if robot else vector(start, size, "start")
        self.nq, self.nv = size, nv

    @abstractmethod
    def tangent(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x, dx/dt, d2x/dt2 at ``times`` (N,) [s], each (N, nv)."""

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q (N, nq), dq (N, nv), ddq (N, nv) at ``times`` (N,) [s]."""
        x, dx, ddx = self.tangent(np.atleast_1d(np.asarray(times, dtype=float)))
        if self.robot is None:
            q = self.start + x
        else:
            q = np.array([self.robot.integrate(self.start, row) for row in x])
        return q, dx, ddx

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, dq, ddq) at t [s]."""
        q, dq, ddq = self.sample([t])
        return q[0], dq[0], ddq[0]


class PolynomialTrajectory(Trajectory):
    """Rest to rest from ``start`` to ``goal`` in ``duration`` [s], then holds the goal.

    Args:
        start, goal: configurations (nq,); the motion is difference(start, goal) scaled by a
            cubic 3s^2 - 2s^3 or quintic 10s^3 - 15s^4 + 6s^5 profile, s = t / duration.
        robot: needed when nq != nv (continuous joints); else None works on plain vectors.

    """

    def __init__(self, start, goal, duration: float, order: int = 3, robot: Robot | None = None):
        start_arr = np.asarray(start, dtype=float)
        if robot is None and start_arr.ndim != 1:
            raise InputError(f"start must be a vector, got shape {start_arr.shape}")
        nv = robot.nv if robot is not None else start_arr.size
        super().__init__(robot, start, nv)
        goal = robot.configuration(goal, "goal") if robot else vector(goal, self.nq, "goal")
        self.goal = goal
        self.displacement = robot.difference(self.start, goal) if robot else goal - self.start
        self.duration = positive_scalar(duration, "duration")
        if order not in (3, 5):
            raise InputError(f"order must be 3 (cubic) or 5 (quintic), got {order!r}")
        self.order = order

    def profile(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s, ds/dt, d2s/dt2 of the scalar profile (s from 0 to 1) at ``times`` (N,)."""
        T = self.duration
        moving = (times > 0) & (times < T)
        s = np.clip(times / T, 0.0, 1.0)
        if self.order == 3:
            value = 3 * s**2 - 2 * s**3
            rate, curve = (6 * s - 6 * s**2) / T, (6 - 12 * s) / T**2
        else:
            value = 10 * s**3 - 15 * s**4 + 6 * s**5
            rate = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
            curve = (60 * s - 180 * s**2 + 120 * s**3) / T**2
        # Before the start and after the end the motion rests (the cubic's jump in
        # acceleration at t = 0 is its own: at t = 0 it starts accelerating).
        curve = np.where(moving | (times == 0), curve, 0.0)
        return value, np.where(moving, rate, 0.0), curve

    def tangent(self, times: np.ndarray):
        """The displacement times the profile."""
        s, ds, dds = self.profile(times)
        d = self.displacement
        return np.outer(s, d), np.outer(ds, d), np.outer(dds, d)


def cubic(start, goal, duration: float, robot: Robot | None = None) -> PolynomialTrajectory:
    """The paper's cubic rest-to-rest motion (zero velocity at both ends)."""
    return PolynomialTrajectory(start, goal, duration, order=3, robot=robot)


def quintic(start, goal, duration: float, robot: Robot | None = None) -> PolynomialTrajectory:
    """Rest to rest with zero velocity and acceleration at both ends."""
    return PolynomialTrajectory(start, goal, duration, order=5, robot=robot)


class SineExcitation(Trajectory):
    """A smooth multi-joint excitation from rest.

    Each joint follows::

        x_i(t) = sum_k a_ik (1 - cos(w_ik t))

    so q(0) = start and dq(0) = 0. With the defaults each joint gets three harmonics of its
    own base frequency, so the joints move independently (a persistently exciting motion).

    Args:
        start: configuration (nq,) around which the robot moves.
        amplitude: peak of each joint's excursion [rad or m]: scalar or (nv,); a negative
            one moves that joint the other way (between start + amplitude and start).
        frequency: base frequency [Hz]; joint i uses (1 + 0.13 i) times it, harmonics 1, 2, 3.
        robot: the robot (for nq != nv and for joint count).

    """

    harmonics = (1.0, 2.0, 3.0)
    weights = (0.5, 0.3, 0.2)

    def __init__(self, start, robot: Robot, amplitude=0.5, frequency: float = 0.25):
        super().__init__(robot, start, robot.nv)
        self.amplitude = per_joint(amplitude, robot.nv, "amplitude")
        base = positive_scalar(frequency, "frequency") * (1.0 + 0.13 * np.arange(robot.nv))
        self._omega = 2 * np.pi * np.outer(base, self.harmonics)  # (nv, 3)
        # (1 - cos) peaks at 2: halve so each joint's excursion stays within its amplitude.
        self._a = 0.5 * np.outer(self.amplitude, self.weights)

    def speed_per_amplitude(self) -> np.ndarray:
        """An upper bound of each joint's speed per unit of amplitude, (nv,) [1/s]."""
        return 0.5 * self._omega @ np.array(self.weights)

    def tangent(self, times: np.ndarray):
        """Sum of the harmonics."""
        wt = self._omega * times[:, None, None]  # (N, nv, 3)
        cos, sin = np.cos(wt), np.sin(wt)
        x = np.sum(self._a * (1 - cos), axis=2)
        dx = np.sum(self._a * self._omega * sin, axis=2)
        ddx = np.sum(self._a * self._omega**2 * cos, axis=2)
        return x, dx, ddx
