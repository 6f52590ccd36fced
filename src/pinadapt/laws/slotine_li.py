"""The Slotine & Li (1987) gradient law, the paper's baseline."""

from __future__ import annotations

import numpy as np

from ..validation import diagonal_of, gain_matrix, positive_scalar
from .law import EstimationLaw, LawOption, register


@register
class SlotineLiLaw(EstimationLaw):
    """Slotine & Li (1987) gradient law: d estimate / dt = Gamma u.

    Args:
        gamma: Gamma, positive definite: a scalar, an (n,) diagonal or an (n, n) matrix.
            The default 1 has the same small-signal gain as the exponential law.

    """

    name = "slotine-li"
    summary = "Slotine & Li (1987) gradient law: d estimate/dt = Gamma Y' sigma"
    options = (LawOption("gamma", 1.0, "SI", "Gamma: scalar, (n,) diagonal or (n, n) matrix"),)

    def __init__(self, gamma=1.0):
        self.gamma = gamma
        if np.ndim(gamma) == 0:
            positive_scalar(gamma, "Gamma")
        self._gain = np.zeros((0, 0))
        self._diagonal = None

    def reset(self, initial: np.ndarray) -> None:
        """Start from ``initial`` (n,); Gamma is checked against n here."""
        estimate = np.array(initial, dtype=float)
        self._gain = gain_matrix(self.gamma, estimate.size, "Gamma")
        self._diagonal = diagonal_of(self._gain)
        self._publish(estimate)

    def update(self, u: np.ndarray, dt: float) -> None:
        """Estimate += Gamma u dt (exact for u constant over the period)."""
        step = self._diagonal * u if self._diagonal is not None else self._gain @ u
        step *= dt
        step += self._estimate
        self._publish(step)

    def describe(self) -> str:
        """``"slotine-li (Gamma ...)"``."""
        gain = np.asarray(self.gamma)
        text = f"{float(gain):g}" if gain.ndim == 0 else f"shape {gain.shape}"
        return f"{self.name} (Gamma {text})"

    def can_share(self, other: EstimationLaw) -> bool:
        """Same law with the same scalar Gamma."""
        return (
            type(other) is SlotineLiLaw
            and np.ndim(self.gamma) == 0
            and np.ndim(other.gamma) == 0
            and float(self.gamma) == float(other.gamma)
        )
