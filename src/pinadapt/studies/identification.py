"""Offline identification from a recorded run, and the convergence of online estimates.

Both use the filtered, acceleration-free regressor of :mod:`pinadapt.model.filtered` over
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
from ..model.filtered import FilteredRegressor
from ..model.robot import Robot
from ..sim.result import Result

#: Bandwidth [1/s] of the offline filters.
OFFLINE_BANDWIDTH = 20.0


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
    n = len(recording.q)
    if not (len(recording.dq) == len(recording.tau) == n) or n < 2:
        raise InputError(
            f"q, dq, tau must have the same number (>= 2) of rows, got "
            f"{len(recording.q)}, {len(recording.dq)}, {len(recording.tau)}"
        )
    filters = FilteredRegressor(robot.model, base.regressor_of(), bandwidth)
    W = np.empty((n, robot.nv, base.rank + 2 * robot.nv))
    tau_f = np.empty((n, robot.nv))
    previous = np.zeros(robot.nv)
    for k in range(n):
        Wk, tk = filters.update(recording.q[k], recording.dq[k], previous, recording.dt)
        W[k], tau_f[k] = Wk, tk
        previous = recording.tau[k]
    return W, tau_f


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


def relative_error(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """||estimate - truth|| / ||truth|| over the last axis."""
    return np.linalg.norm(estimate - truth, axis=-1) / np.linalg.norm(truth)


def convergence(
    W: np.ndarray,
    tau_f: np.ndarray,
    t: np.ndarray,
    estimates: np.ndarray,
    truth: np.ndarray,
    window: float = 2.0,
) -> dict[str, np.ndarray]:
    """Diagnostics of online estimates theta_hat(t) (N, r + 2 nv) against the truth.

    The truth (r + 2 nv,) is base parameters then friction. Returned:

    - ``relative_error_base`` (N,): ||pi_b_hat - pi_b|| / ||pi_b||;
    - ``prediction_error`` (N,) [N m]: ||tau_f - W theta_hat||;
    - ``excitation_time`` (M,) [s] and ``excitation`` (M,) [s]: the smallest eigenvalue of
      sum W_b' W_b dt over each window of ``window`` [s], W_b the base-parameter columns of
      W divided by their RMS over the run (so that it does not depend on units: a column
      as strong as its average over the whole window contributes ``window``).
    """
    r = truth.size - 2 * W.shape[1]
    error = relative_error(estimates[:, :r], truth[:r])
    prediction = np.linalg.norm(tau_f - np.einsum("kij,kj->ki", W, estimates), axis=1)
    dt = float(t[1] - t[0])
    per_window = max(1, int(round(window / dt)))
    Wb = W[:, :, :r]
    rms = np.linalg.norm(Wb.reshape(-1, r), axis=0) / np.sqrt(len(t))
    rms[rms == 0] = 1.0
    ends, levels = [], []
    for start in range(0, len(t) - per_window + 1, per_window):
        block = Wb[start : start + per_window].reshape(-1, r) / rms
        levels.append(np.linalg.eigvalsh(block.T @ block * dt)[0])
        ends.append(t[start + per_window - 1])
    return {
        "relative_error_base": error,
        "prediction_error": prediction,
        "excitation_time": np.array(ends),
        "excitation": np.array(levels),
    }
