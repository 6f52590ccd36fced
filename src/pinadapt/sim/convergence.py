"""Do a run's estimates learn the plant? Convergence diagnostics from the recorded series.

Computed after the run (nothing is added to the control loop), from what the run recorded:
the plant's q, dq (its true states, not the noisy measurements) and applied torque at every
sample, and the estimates theta_hat(t). The result is the same as filtering online at every
period: the filters of :mod:`pinadapt.model.filtered` are run over every recorded sample.
In base coordinates (:mod:`pinadapt.model.base_parameters`), with the filtered regressor W_k
(nv, r + 2 nv) = [Y_b, viscous, Coulomb columns] and the filtered torque tau_f,k (nv,):

- ``relative_error_base`` (N,) [1]: ||pi_b_hat(t) - pi_b(t)|| / ||pi_b(t)||, pi_b(t) the
  plant's true base parameters at t (its inertias, mass scale included, and each payload
  from the time it joins);
- ``prediction_error`` (N,) [N m]: ||tau_f - W theta_hat||, theta_hat = [pi_b_hat; beta_hat];
- ``excitation_time`` (M,) [s] and ``excitation`` (M,) [s]: the end of each of M consecutive
  windows and the smallest eigenvalue of sum_k W_b,k' W_b,k dt over it, W_b the base
  columns of W each divided by its RMS over the run (so it does not depend on units: a
  column as strong in the window as over the whole run contributes the window's length).

pi_b_hat is ``to_base @ pi_hat`` for a law on the robot's standard regressor (10 per body,
then armature) and pi_hat itself for a law on a base regressor
(:meth:`~pinadapt.model.base_parameters.BaseParameters.regressor_of`); for any other
parametrisation (e.g. the paper's 6 parameters) the relative error and the prediction
error are undefined here (None). The excitation depends on the motion only.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import numpy as np

from ..controller import AdaptiveController
from ..errors import InputError
from ..model.base_parameters import BaseParameters, BaseRegressor
from ..model.filtered import filtered_series
from ..model.robot import Robot
from .plants import PlantProtocol
from .result import Result

#: Bandwidth [1/s] of the diagnostic filters a / (s + a).
BANDWIDTH = 20.0
#: Number of excitation windows in a run (each is the run's duration / WINDOWS long).
WINDOWS = 10
#: Samples filtered at a time (bounds the memory: W of a chunk only).
CHUNK = 2000


def filtered_chunks(
    robot: Robot,
    base: BaseParameters,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    dt: float,
    bandwidth: float = BANDWIDTH,
    chunk: int = CHUNK,
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """W (n, nv, r + 2 nv) and tau_f (n, nv) in base coordinates for consecutive blocks of
    the samples q (N, nq), dq (N, nv) [rad/s], tau (N, nv) [N m] (held from sample k to
    k + 1), period dt [s] (:func:`~pinadapt.model.filtered.filtered_series`).
    """
    n = len(q)
    if not (len(dq) == len(tau) == n) or n < 2:
        raise InputError(
            f"q, dq, tau must have the same number (>= 2) of rows, got {len(q)}, {len(dq)}, "
            f"{len(tau)}"
        )
    yield from filtered_series(robot.model, base.regressor_of(), q, dq, tau, dt, bandwidth, chunk)


def relative_error(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """||estimate - truth|| / ||truth|| over the last axis (truth (n,) or one per row).

    The norms are taken without overflow in their squares (parameters near 1e154 and beyond,
    e.g. a huge payload); a difference beyond double precision gives inf.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        return _norm(estimate - truth) / _norm(truth)


def _norm(x: np.ndarray) -> np.ndarray:
    """||x|| over the last axis, scaled by the largest |entry| so that no square overflows."""
    with np.errstate(invalid="ignore"):
        scale = np.max(np.abs(x), axis=-1, keepdims=True)
        scale = np.where(np.isfinite(scale) & (scale > 0), scale, 1.0)
        return np.linalg.norm(x / scale, axis=-1) * scale[..., 0]


def convergence(
    chunks: Iterable[tuple[np.ndarray, np.ndarray]],
    t: np.ndarray,
    estimates: np.ndarray | None,
    truth: np.ndarray | None,
    window: float,
) -> dict[str, np.ndarray | None]:
    """The diagnostics of the module docstring from the filtered data in ``chunks``
    (consecutive (W, tau_f) blocks covering the N samples t (N,) [s]).

    Args:
        estimates: theta_hat (N, r + 2 nv) in base coordinates, or None (then the relative
            error and prediction error are None).
        truth: pi_b (r,) or (N, r), or None.
        window: length [s] of each excitation window (complete windows only).

    """
    dt = float(t[1] - t[0])
    per_window = max(1, int(round(window / dt)))
    count = len(t) // per_window
    error = None
    if estimates is not None and truth is not None:
        error = relative_error(estimates[:, : truth.shape[-1]], truth)
    prediction = np.empty(len(t)) if estimates is not None else None
    grams: np.ndarray | None = None
    squares: np.ndarray | None = None
    start = 0
    with np.errstate(over="ignore", invalid="ignore"):
        for W, tau_f in chunks:
            stop = start + len(W)
            nv = W.shape[1]
            Wb = W[:, :, : W.shape[2] - 2 * nv]
            if grams is None:
                r = Wb.shape[2]
                grams, squares = np.zeros((count, r, r)), np.zeros(r)
            assert squares is not None
            squares += np.einsum("kij,kij->j", Wb, Wb)
            for w in range(start // per_window, min(count, -(-stop // per_window))):
                lo, hi = max(start, w * per_window), min(stop, (w + 1) * per_window)
                block = Wb[lo - start : hi - start].reshape(-1, Wb.shape[2])
                grams[w] += np.einsum("ki,kj->ij", block, block)  # no BLAS threads
            if prediction is not None and estimates is not None:
                residual = tau_f - np.einsum("kij,kj->ki", W, estimates[start:stop])
                prediction[start:stop] = np.linalg.norm(residual, axis=1)
            start = stop
    if start != len(t) or grams is None or squares is None:
        raise InputError(f"the filtered data cover {start} samples, the run {len(t)}")
    rms = np.sqrt(squares / len(t))
    rms[~(rms > 0)] = 1.0
    with np.errstate(over="ignore", invalid="ignore"):
        scaled = grams / np.outer(rms, rms) * dt
        finite = np.isfinite(scaled).all(axis=(1, 2))
        levels = np.full(count, np.nan)
        if finite.any():
            levels[finite] = np.linalg.eigvalsh(scaled[finite])[:, 0]
    ends = t[np.arange(1, count + 1) * per_window - 1]
    return {
        "relative_error_base": error,
        "prediction_error": prediction,
        "excitation_time": ends,
        "excitation": levels,
    }


def base_estimates(
    controller: AdaptiveController, result: Result
) -> tuple[BaseParameters, np.ndarray | None]:
    """The base parameters the run is compared in, and its estimates there, theta_hat
    (N, r + 2 nv) = [pi_b_hat; beta_hat], or None for a parametrisation that is neither
    the robot's standard regressor nor a base regressor.
    """
    regressor = controller.regressor
    if isinstance(regressor, BaseRegressor):
        base = regressor.base_parameters
        pi_b = result.parameter_estimate
    else:
        base = controller.robot.base_parameters()
        if regressor is not controller.robot.dynamics_regressor:
            return base, None
        pi_b = result.parameter_estimate @ base.to_base.T
    return base, np.hstack((pi_b, result.friction_estimate))


def true_base_parameters(plant: PlantProtocol, base: BaseParameters, t: np.ndarray) -> np.ndarray:
    """pi_b(t) (N, r) of the plant at each time t (N,) [s]: its own inertias, and with each
    payload from the time it joins (as :meth:`~pinadapt.sim.plant.Plant.robot_at`).
    """
    times = [payload.time for payload in plant.payloads]
    stages = [plant.robot, *(plant.robot_at(time) for time in times)]
    table = np.array([base.base(stage.parameters()) for stage in stages])
    index = np.searchsorted(np.asarray(times, dtype=float), t + 1e-12, side="right")
    return table[index]


def run_convergence(
    result: Result,
    plant: PlantProtocol,
    controller: AdaptiveController,
    bandwidth: float = BANDWIDTH,
    windows: int = WINDOWS,
) -> dict[str, np.ndarray | None]:
    """The diagnostics of the module docstring for ``result``, a run of ``controller`` on
    ``plant`` (window: the recorded duration / ``windows``). A run with fewer than two
    samples has no filtered data: empty excitation, no prediction error.
    """
    base, estimates = base_estimates(controller, result)
    t = result.t
    truth = true_base_parameters(plant, base, t)
    if len(t) < 2:
        error = None
        if estimates is not None and len(t):
            error = relative_error(estimates[:, : base.rank], truth)
        return {
            "relative_error_base": error,
            "prediction_error": None,
            "excitation_time": np.zeros(0),
            "excitation": np.zeros(0),
        }
    chunks = filtered_chunks(
        controller.robot,
        base,
        result.q,
        result.dq,
        result.tau_applied,
        float(t[1] - t[0]),
        bandwidth,
    )
    window = (t[-1] - t[0]) / windows
    return convergence(chunks, t, estimates, truth if estimates is not None else None, window)


def attach_convergence(
    result: Result, plant: PlantProtocol, controller: AdaptiveController
) -> Result:
    """Set the diagnostics of :func:`run_convergence` on ``result`` (its fields of the same
    names) and return it; a run stopped by Ctrl-C is left without them, and Ctrl-C while they
    are computed returns the run without them, stopped by it
    (:meth:`~pinadapt.sim.result.Result.stopped_by_ctrl_c`).
    """
    if not result.interrupted:
        try:
            for name, series in run_convergence(result, plant, controller).items():
                setattr(result, name, series)
        except KeyboardInterrupt:
            return result.stopped_by_ctrl_c()
    return result
