"""The paper's performance measures, named for what they compute.

Every per-joint measure takes a (samples, nv) array and returns (nv,). The paper's
"2 norm" is the plain 2-norm of the sampled signal (PAPER-NOTES section 6): its printed
values are sqrt(sum_k x(t_k)^2) over the 3001 samples, not the time-normalised RMS that its
text defines; both are here, under different names.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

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


def summary(result: Result) -> dict[str, list[float] | float]:
    """The measures of a run as lists per joint (:data:`MEASURES`, the paper's Table 5 and
    the RMS), plus the scalar ``effort_integral``.
    """
    t, error, tau = result.t, result.error, result.tau
    return {
        "max_abs_error": max_abs_error(error).tolist(),
        "error_norm_sampled": error_norm_sampled(error).tolist(),
        "error_rms": error_rms(t, error).tolist(),
        "effort_norm_sampled": effort_norm_sampled(tau).tolist(),
        "effort_integral": effort_integral(t, tau),
    }
