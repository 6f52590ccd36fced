"""The paper's performance measures, named for what they compute.

Every per-joint measure takes a (samples, nv) array and returns (nv,). The paper's
"2 norm" is the plain 2-norm of the sampled signal (the guide's Theory page, "The paper's
protocol"): its printed values are sqrt(sum_k x(t_k)^2) over the 3001 samples, not the
time-normalised RMS that its text defines; both are here, under different names.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .consistency import consistent_fraction

if TYPE_CHECKING:
    from .result import Result


def max_abs_error(error: np.ndarray) -> np.ndarray:
    """max_k ``|q~_i(t_k)|`` per joint (nv,) [rad]."""
    return np.max(np.abs(error), axis=0)


def error_norm_sampled(error: np.ndarray) -> np.ndarray:
    """The paper's "2 norm of tracking error": sqrt(sum_k q~_i(t_k)^2) per joint (nv,)."""
    return np.sqrt(np.sum(np.square(error), axis=0))


def error_rms(t: np.ndarray, error: np.ndarray) -> np.ndarray:
    """Time-normalised RMS, (1/T integral q~_i^2 dt)^(1/2) per joint (nv,) [rad], trapezoid."""
    return np.sqrt(np.trapezoid(np.square(error), t, axis=0) / (t[-1] - t[0]))


def effort_norm_sampled(tau: np.ndarray) -> np.ndarray:
    """The paper's "2 norm of control effort": sqrt(sum_k tau_i(t_k)^2) per joint (nv,)."""
    return np.sqrt(np.sum(np.square(tau), axis=0))


def effort_integral(t: np.ndarray, tau: np.ndarray) -> float:
    """integral_0^T tau' tau dt [N^2 m^2 s], trapezoid (the paper's Fig. 9 at T)."""
    return float(np.trapezoid(np.sum(np.square(tau), axis=1), t))


def effort_integral_series(t: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """integral_0^t tau' tau dt at every sample (samples,), as plotted in the paper's Fig. 9."""
    power = np.sum(np.square(tau), axis=1)
    areas = 0.5 * (power[1:] + power[:-1]) * np.diff(t)
    return np.concatenate(([0.0], np.cumsum(areas)))


#: The per-joint entries of :func:`summary`, in print order (the rows of Table 5).
MEASURES = ("max_abs_error", "error_norm_sampled", "error_rms", "effort_norm_sampled")


def summary(result: Result) -> dict[str, list[float | None] | float | None]:
    """The measures of a run as lists per joint (:data:`MEASURES`, the paper's Table 5 and
    the RMS), plus the scalar ``effort_integral`` and, when the run has its diagnostics,
    ``consistent_fraction`` and ``max_relative_parameter_change``
    (:mod:`pinadapt.sim.consistency`), and when it has its convergence diagnostics
    (:mod:`pinadapt.sim.convergence`) the scalars of :func:`convergence_summary`.

    A measure that is undefined is None (JSON null), never NaN: every one for a run with no
    sample, the RMS for a single sample (no time elapsed), any value that overflows.
    """
    t, error, tau = result.t, result.error, result.tau
    nv = error.shape[1] if error.ndim == 2 else 0
    undefined: list[float | None] = [None] * nv
    if t.size == 0:
        return (
            {**{name: undefined for name in MEASURES}, "effort_integral": None}
            | _physics(result)
            | convergence_summary(result)
        )
    with np.errstate(over="ignore", invalid="ignore"):
        measures: dict[str, list[float | None] | float | None] = {
            "max_abs_error": _finite(max_abs_error(error)),
            "error_norm_sampled": _finite(error_norm_sampled(error)),
            "error_rms": _finite(error_rms(t, error)) if t.size > 1 else undefined,
            "effort_norm_sampled": _finite(effort_norm_sampled(tau)),
        }
        integral = effort_integral(t, tau)
    integral_or_none = integral if np.isfinite(integral) else None
    return (
        {**measures, "effort_integral": integral_or_none}
        | _physics(result)
        | convergence_summary(result)
    )


def _physics(result: Result) -> dict[str, float | None]:
    """The consistency diagnostics of a run that has them (None with no sample)."""
    measures: dict[str, float | None] = {}
    eigenvalues = getattr(result, "pseudo_inertia_eigenvalue", None)
    if eigenvalues is not None:
        measures["consistent_fraction"] = (
            consistent_fraction(eigenvalues) if eigenvalues.shape[0] else None
        )
    change = getattr(result, "relative_parameter_change", None)
    if change is not None:
        measures["max_relative_parameter_change"] = float(change.max()) if change.size else None
    return measures


def convergence_summary(result: Result) -> dict[str, float | None]:
    """The convergence diagnostics of a run as scalars (empty for a run without them).

    Each is None where undefined (a parametrisation without base coordinates, no full
    window, no sample):

    - ``initial_relative_error_base``, ``final_relative_error_base`` [1]:
      ||pi_b_hat - pi_b|| / ||pi_b|| at the first and the last sample;
    - ``final_relative_error_friction`` [1]: ||beta_hat - beta|| / ||beta|| at the last
      sample, beta = [Fv; Fc] of the plant (None when the plant has no friction);
    - ``min_excitation``, ``final_excitation`` [s]: the smallest and the last of the
      windowed excitation levels;
    - ``final_prediction_error`` [N m]: the RMS of ||tau_f - W theta_hat|| over the last
      excitation window (the last tenth of the run).
    """
    levels = getattr(result, "excitation", None)
    if levels is None:
        return {}
    error = result.relative_error_base
    prediction = result.prediction_error
    truth = np.asarray(result.info.get("true_friction", []), dtype=float)
    friction = None
    final_prediction = None
    ends = result.excitation_time
    # A measure that overflows is None (below), without a RuntimeWarning on the way.
    with np.errstate(over="ignore", invalid="ignore"):
        scale = np.abs(truth).max() if truth.size else 0.0
        if len(result.friction_estimate) and 0 < scale < np.inf:  # scaled: no overflow
            off = (result.friction_estimate[-1] - truth) / scale
            friction = np.linalg.norm(off) / np.linalg.norm(truth / scale)
        if prediction is not None and ends is not None and len(ends) and len(result.t) > 1:
            dt = result.t[1] - result.t[0]
            last = max(1, int(round((ends[0] - result.t[0]) / dt)) + 1)
            final_prediction = np.sqrt(np.mean(np.square(prediction[-last:])))
    values = {
        "initial_relative_error_base": error[0] if error is not None and len(error) else None,
        "final_relative_error_base": error[-1] if error is not None and len(error) else None,
        "final_relative_error_friction": friction,
        "min_excitation": np.min(levels) if len(levels) else None,
        "final_excitation": levels[-1] if len(levels) else None,
        "final_prediction_error": final_prediction,
    }
    return {
        name: float(v) if v is not None and np.isfinite(v) else None for name, v in values.items()
    }


def _finite(values: np.ndarray) -> list[float | None]:
    """``values`` as a list, None where not finite."""
    return [float(v) if np.isfinite(v) else None for v in values]
