"""Composite adaptation of Slotine & Li (1989): tracking error plus prediction error.

    d theta/dt = P (Y' sigma + kappa W' (tau_f - W theta))

with W, tau_f the filtered regressor and torque (no acceleration; see
:mod:`pinadapt.model.filtered`). P is the constant Gamma (gradient gain), or, with
``least_squares``, the bounded-gain-forgetting least-squares gain

    d(P^-1)/dt = -lambda(t) P^-1 + kappa W' W,  lambda(t) = lambda_0 (1 - tr P / k_0),

P(0) = Gamma; lambda >= 0 keeps tr P <= k_0 (tr P bounds ||P||). In discrete time the
prediction term is taken implicitly, so that any gain is stable: with least squares
P+ = ((1 - lambda dt) P^-1 + dt kappa W'W)^-1 (a rank-nv Woodbury update) and
theta+ = theta + dt P+ (Y' sigma + kappa W' (tau_f - W theta)), the recursive least-squares
step; with the gradient gain (backward Euler)

    theta+ = theta + dt (I + dt kappa Gamma W' W)^-1 Gamma (Y' sigma + kappa W' (tau_f - W theta)).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..validation import gain_matrix, positive_scalar
from .exponential import check_units
from .law import AdaptationScaling, EstimationLaw, LawOption, register


@register
class CompositeLaw(EstimationLaw):
    """Slotine & Li (1989) composite adaptation, gradient or least-squares gain.

    Args:
        gamma: Gamma (P(0) with least squares), positive definite: a scalar, an (n,)
            diagonal or an (n, n) matrix, as for the gradient law.
        prediction_gain: kappa >= 0, the weight of the prediction error [1 / (N m)^2 s
            relative to the tracking term's 1 / (N m s)]; 0 gives the gradient law.
        bandwidth: a [1/s] of the filters a / (s + a) of torque and regressor.
        least_squares: use the least-squares gain P(t) instead of the constant Gamma.
        forgetting: lambda_0 [1/s] >= 0 of the bounded-gain forgetting.
        gain_bound: k_0, the bound on tr P; default tr Gamma.
        units: ``"own"``: with an :class:`~pinadapt.laws.law.AdaptationScaling` l, gamma_ref
            at reset, Gamma = gamma_ref L gamma L (L = diag(l)), as for the gradient law;
            ``"si"`` or no scaling: Gamma = ``gamma``.

    """

    name = "composite"
    summary = (
        "Slotine & Li (1989) composite: P (Y' sigma + kappa W' (tau_f - W theta)), "
        "W, tau_f filtered; P = Gamma or bounded-gain-forgetting least squares"
    )
    options = (
        LawOption("gamma", 1.0, "SI", "Gamma (P(0) with least squares): scalar, (n,) or (n, n)"),
        LawOption("prediction_gain", 1.0, "SI", "kappa: weight of the prediction error"),
        LawOption("bandwidth", 20.0, "1/s", "a of the torque and regressor filters a/(s+a)"),
        LawOption("least_squares", 0, "1", "1: least-squares gain P(t), 0: constant Gamma"),
        LawOption("forgetting", 0.0, "1/s", "lambda_0 of the bounded-gain forgetting"),
        LawOption("gain_bound", None, "SI", "k_0: tr P stays below it (default tr Gamma)"),
        LawOption("units", "own", "", "'own': gains in each parameter's unit; 'si': absolute"),
    )

    def __init__(
        self,
        gamma=1.0,
        prediction_gain: float = 1.0,
        bandwidth: float = 20.0,
        least_squares: bool = False,
        forgetting: float = 0.0,
        gain_bound: float | None = None,
        units: str = "own",
    ):
        self.gamma = gamma
        if np.ndim(gamma) == 0:
            positive_scalar(gamma, "Gamma")
        self.prediction_gain = _non_negative(prediction_gain, "prediction_gain")
        self.prediction_bandwidth = positive_scalar(bandwidth, "bandwidth")
        self.least_squares = bool(least_squares)
        self.forgetting = _non_negative(forgetting, "forgetting")
        self.gain_bound = None if gain_bound is None else positive_scalar(gain_bound, "gain_bound")
        self.units = check_units(units)
        self.gain = np.zeros((0, 0))
        self._W = np.zeros((0, 0))
        self._error = np.zeros(0)

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Start from ``initial`` (n,), P = Gamma, no prediction data yet."""
        estimate = np.array(initial, dtype=float)
        n = estimate.size
        gain = gain_matrix(self.gamma, n, "Gamma")
        if scaling is not None and self.units == "own":
            roots = np.sqrt(scaling.unit_gain(n))
            gain = roots[:, None] * gain * roots[None, :]
        self.gain = gain
        self._bound = float(np.trace(self.gain)) if self.gain_bound is None else self.gain_bound
        if self.least_squares and np.trace(self.gain) > self._bound:
            raise InputError(
                f"gain_bound {self._bound:g} is below tr Gamma {np.trace(self.gain):g}"
            )
        self._W = np.zeros((0, n))
        self._error = np.zeros(0)
        self._publish(estimate)

    def observe(self, regressor: np.ndarray, torque: np.ndarray) -> None:
        """The period's filtered regressor W (m, n) and filtered torque tau_f (m,)."""
        self._W = regressor
        self._error = torque - regressor @ self._estimate

    @property
    def prediction_error(self) -> np.ndarray:
        """tau_f - W theta (m,) [N m] at the last :meth:`observe`, before the update."""
        return self._error

    def update(self, u: np.ndarray, dt: float) -> None:
        """One period: P (least squares) then theta, as in the module docstring."""
        W, kappa = self._W, self.prediction_gain
        P = self.gain
        if self.least_squares and W.size:
            trace = float(np.trace(P))
            rate = self.forgetting * max(0.0, 1.0 - trace / self._bound)
            P = P / (1.0 - rate * dt) if rate > 0 else P
            if kappa > 0:
                PWt = P @ W.T
                inner = W @ PWt
                inner[np.diag_indices_from(inner)] += 1.0 / (dt * kappa)
                P = P - PWt @ np.linalg.solve(inner, PWt.T)
                P = 0.5 * (P + P.T)
            self.gain = P
        drive = u.copy()
        if W.size and kappa > 0:
            drive += kappa * (W.T @ self._error)
        if W.size and kappa > 0 and not self.least_squares:
            # (I + dt kappa P W'W)^-1 P = P - P W' (I / (dt kappa) + W P W')^-1 W P
            PWt = P @ W.T
            inner = W @ PWt
            inner[np.diag_indices_from(inner)] += 1.0 / (dt * kappa)
            step = P @ drive - PWt @ np.linalg.solve(inner, PWt.T @ drive)
        else:
            step = P @ drive
        step *= dt
        step += self._estimate
        self._publish(step)

    def gain_size(self) -> int | None:
        """n for an (n,) or (n, n) Gamma, None for a scalar."""
        return None if np.ndim(self.gamma) == 0 else int(np.shape(self.gamma)[0])

    def small_signal_gain(self) -> np.ndarray:
        """P now (Gamma at the start), (n, n): the gain on the tracking term Y' sigma."""
        return self.gain.copy()

    def describe(self) -> str:
        """``"composite (Gamma ..., kappa ..., a ... 1/s, least squares ...)"``."""
        gain = np.asarray(self.gamma)
        text = f"{float(gain):g}" if gain.ndim == 0 else f"shape {gain.shape}"
        gain_kind = (
            f"least squares, lambda_0 {self.forgetting:g} 1/s" if self.least_squares else "gradient"
        )
        return (
            f"{self.name} (Gamma {text}, kappa {self.prediction_gain:g}, "
            f"a {self.prediction_bandwidth:g} 1/s, {gain_kind}, "
            f"{'own' if self.units == 'own' else 'SI'} units)"
        )

    def can_share(self, other: EstimationLaw) -> bool:
        """The same options with a scalar Gamma: one law over [pi; beta] (P couples them)."""
        return (
            type(other) is CompositeLaw
            and np.ndim(self.gamma) == 0
            and np.ndim(other.gamma) == 0
            and float(self.gamma) == float(other.gamma)
            and (self.prediction_gain, self.prediction_bandwidth, self.least_squares)
            == (other.prediction_gain, other.prediction_bandwidth, other.least_squares)
            and (self.forgetting, self.gain_bound) == (other.forgetting, other.gain_bound)
            and self.units == other.units
        )


def _non_negative(value, name: str) -> float:
    number = float(value)
    if not np.isfinite(number) or number < 0:
        raise InputError(f"{name} must be a number >= 0, got {value!r}")
    return number
