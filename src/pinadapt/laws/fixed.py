"""No adaptation: the reference every adaptive law is compared with."""

from __future__ import annotations

import numpy as np

from .law import AdaptationScaling, EstimationLaw, register


@register
class FixedLaw(EstimationLaw):
    """No adaptation: the estimate stays at its initial value (a reference for comparisons)."""

    name = "none"
    summary = "no adaptation: the estimate stays at its initial value"
    bounded = True

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Hold ``initial`` (n,) (a scaling changes nothing)."""
        estimate = np.array(initial, dtype=float)
        self.finite_estimates = bool(np.isfinite(estimate).all())
        self._publish(estimate)

    def small_signal_gain(self) -> np.ndarray:
        """Zero (n,)."""
        return np.zeros_like(self._estimate)

    def update(self, u: np.ndarray, dt: float) -> None:
        """Nothing moves."""

    def can_share(self, other: EstimationLaw) -> bool:
        """Any other fixed law."""
        return type(other) is FixedLaw
