"""Offline identification from a recorded run.

It uses the filtered, acceleration-free regressor of :mod:`pinadapt.model.filtered` over
the recorded q, dq, tau: W_k theta = tau_f,k with theta = [pi_b; Fv; Fc] (base inertial
parameters, then friction). Offline, theta is the weighted least-squares solution over all
samples (Gautier & Khalil: a first ordinary solve, then each joint's rows weighted by the
inverse standard deviation of its residual).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..model.base_parameters import BaseParameters
from ..model.robot import Robot
from ..sim.convergence import BANDWIDTH, filtered_chunks
from ..sim.convergence import relative_error as relative_error
from ..sim.result import Result

#: Bandwidth [1/s] of the offline filters (the run diagnostics' own).
OFFLINE_BANDWIDTH = BANDWIDTH


@dataclass
class Recording:
    """What a sensor log holds: q (N, nq), dq (N, nv) [rad/s], tau (N, nv) [N m] held from
    sample k to k + 1, and the period dt [s].
    """

    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    dt: float

    @classmethod
    def of(cls, source: Result | str | Path) -> Recording:
        """From a :class:`~pinadapt.sim.result.Result` (its applied torque) or an .npz with
        arrays q, dq, tau and t (or dt).
        """
        if isinstance(source, Result):
            return cls(source.q, source.dq, source.tau_applied, float(source.t[1] - source.t[0]))
        with np.load(source) as data:
            missing = sorted({"q", "dq", "tau"} - set(data.files))
            if missing or not ({"t", "dt"} & set(data.files)):
                raise InputError(
                    f"{source}: needs arrays q, dq, tau and t or dt; missing {missing}"
                )
            dt = float(data["dt"]) if "dt" in data.files else float(data["t"][1] - data["t"][0])
            return cls(data["q"], data["dq"], data["tau"], dt)

    def with_noise(self, robot: Robot, position: float, velocity: float, seed: int) -> Recording:
        """A copy with uniform noise of the given amplitudes on q [rad or m] and dq."""
        rng = np.random.default_rng(seed)
        q = np.array(
            [robot.integrate(qk, rng.uniform(-position, position, robot.nv)) for qk in self.q]
        )
        dq = self.dq + rng.uniform(-velocity, velocity, self.dq.shape)
        return Recording(q, dq, self.tau, self.dt)


def filtered_data(
    robot: Robot, base: BaseParameters, recording: Recording, bandwidth: float = OFFLINE_BANDWIDTH
) -> tuple[np.ndarray, np.ndarray]:
    """W (N, nv, r + 2 nv) and tau_f (N, nv) at every sample of ``recording``."""
    chunks = list(
        filtered_chunks(
            robot, base, recording.q, recording.dq, recording.tau, recording.dt, bandwidth
        )
    )
    return np.concatenate([W for W, _ in chunks]), np.concatenate([tau for _, tau in chunks])


def least_squares(W: np.ndarray, tau_f: np.ndarray, skip: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least squares theta (r + 2 nv,) from W (N, nv, n), tau_f (N, nv), leaving out
    the first ``skip`` samples (the filters' start); returns (theta, residual std per joint).
    """
    W, tau_f = W[skip:], tau_f[skip:]
    nv = W.shape[1]
    A, b = W.reshape(-1, W.shape[2]), tau_f.reshape(-1)
    scale = np.linalg.norm(A, axis=0)
    scale[scale == 0] = 1.0
    theta = np.linalg.lstsq(A / scale, b, rcond=None)[0] / scale
    residual = (b - A @ theta).reshape(-1, nv)
    std = np.maximum(residual.std(axis=0), 1e-12 * (1 + np.abs(tau_f).max()))
    weights = np.tile(1.0 / std, len(W))
    theta = np.linalg.lstsq(A * weights[:, None] / scale, b * weights, rcond=None)[0] / scale
    return theta, (tau_f - W @ theta).std(axis=0)
