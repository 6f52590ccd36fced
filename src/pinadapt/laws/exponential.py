"""The exponential estimation law of Ohri & Dewan (2009), (3.23)/(3.24), as printed."""

from __future__ import annotations

import math

import numpy as np

from ..errors import EstimatorOverflowError
from ..validation import positive_scalar
from .law import EstimationLaw, LawOption, register


@register
class ExponentialLaw(EstimationLaw):
    """The exponential estimation law of Ohri & Dewan (2009), equations (3.23)/(3.24).

    Elementwise::

        s(t) = integral_0^t u dt,   estimate = initial + 2c (exp(-s / (2c)) - exp(-s / c))

    with c = ``scale`` = 1 in the paper. Its rate is gamma(s) u with
    gamma(s) = 2 exp(-s/c) - exp(-s/(2c)) (gamma(0) = 1, the Slotine-Li law with gain 1 for
    small s); the estimate never exceeds initial + c / 2. ``scale`` != 1 is an extension.

    Raises (from :meth:`update`):
        EstimatorOverflowError: when the estimate would leave double precision: for c = 1
            at s < -708.4 (exp(-s) itself overflows at -709.78); the state is left at the
            last finite step.
    """

    name = "exponential"
    summary = "Ohri & Dewan (2009) (3.23)/(3.24): initial + 2c(exp(-s/2c) - exp(-s/c))"
    options = (
        LawOption("scale", 1.0, "parameter's unit", "c: bound c/2 above the start; 1 is the paper"),
    )

    def __init__(self, scale: float = 1.0):
        self.scale = positive_scalar(scale, "exponential law scale")
        # The state is z = -s / (2c), so that exp(-s / (2c)) = exp(z).
        self._z_per_u = -0.5 / self.scale
        # Largest exp(z) for which exp(2z) and 2c exp(2z) stay below half the largest double.
        log_max = math.log(np.finfo(float).max)
        self._half_limit = math.exp(0.5 * (log_max - math.log(4.0 * max(1.0, self.scale))))
        self._z_cap = math.log(self._half_limit) + 1.0
        self._initial = np.zeros(0)
        self._z = np.zeros(0)
        self._ones = np.zeros(0)

    def reset(self, initial: np.ndarray) -> None:
        """Start from ``initial`` (n,) with s = 0."""
        self._initial = np.array(initial, dtype=float)
        self._z = np.zeros_like(self._initial)
        self._ones = np.ones_like(self._initial)
        self._publish(self._initial.copy())

    @property
    def integral(self) -> np.ndarray:
        """The running integral s (n,) of u."""
        return self._z * (-2.0 * self.scale)

    def update(self, u: np.ndarray, dt: float) -> None:
        """Add u dt to s (forward Euler over the period), then apply the closed form (3.23)."""
        z = self._z + u * (dt * self._z_per_u)
        half = np.minimum(z, self._z_cap)  # keeps exp finite; past the limit anyway
        np.exp(half, out=half)  # exp(-s / (2c))
        if not self._ones @ half <= self._half_limit:  # a sum: cheap; also true for NaN
            bad = ~(half <= self._half_limit)
            if bad.any():
                index = int(np.flatnonzero(bad)[0])
                raise EstimatorOverflowError(index, -2.0 * self.scale * z[index])
        estimate = half * half
        np.subtract(half, estimate, out=estimate)
        estimate *= 2.0 * self.scale
        estimate += self._initial
        self._z = z
        self._publish(estimate)

    @staticmethod
    def closed_form_increment(s: np.ndarray, scale: float = 1.0) -> np.ndarray:
        """2c (exp(-s/(2c)) - exp(-s/c)): the estimate minus its initial value."""
        half = np.exp(-0.5 * np.asarray(s) / scale)
        return 2.0 * scale * (half - half * half)

    @staticmethod
    def gain(s: np.ndarray, scale: float = 1.0) -> np.ndarray:
        """gamma(s) = 2 exp(-s/c) - exp(-s/(2c)): d estimate / dt = gamma(s) u."""
        half = np.exp(-0.5 * np.asarray(s) / scale)
        return 2.0 * half * half - half

    def describe(self) -> str:
        """``"exponential"`` or ``"exponential (scale c)"``."""
        return self.name if self.scale == 1.0 else f"{self.name} (scale {self.scale:g})"

    def can_share(self, other: EstimationLaw) -> bool:
        """Same law, same scale."""
        return type(other) is ExponentialLaw and other.scale == self.scale
