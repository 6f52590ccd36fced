"""The Slotine & Li (1987) gradient law, the paper's baseline, in SI or each parameter's
own unit.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..validation import diagonal_of, gain_diagonal, gain_matrix, positive_scalar
from .exponential import check_units
from .law import AdaptationScaling, EstimationLaw, LawOption, register


@register
class SlotineLiLaw(EstimationLaw):
    """Slotine & Li (1987) gradient law: d estimate / dt = Gamma u.

    In each parameter's own unit (``units="own"`` with an
    :class:`~pinadapt.laws.law.AdaptationScaling` l, gamma_ref at reset) the law runs on
    theta' = theta / l with gain ``gamma`` gamma_ref, which is, in SI units,
    Gamma = gamma_ref L gamma L with L = diag(l) (for a scalar gamma: gamma gamma_ref l_i^2
    per parameter). Without a scaling, or with ``units="si"``, Gamma = ``gamma``.

    Args:
        gamma: positive definite: a scalar, an (n,) diagonal or an (n, n) matrix. The default
            1 has the same small-signal gain as the exponential law with the same units.
        units: ``"own"`` or ``"si"``.

    """

    name = "slotine-li"
    summary = "Slotine & Li (1987) gradient law: d estimate/dt = Gamma Y' sigma"
    options = (
        LawOption("gamma", 1.0, "1", "Gamma: scalar, (n,) or (n, n) (x gamma_ref l l' own units)"),
        LawOption("units", "own", "", "'own': gains in each parameter's unit; 'si': absolute"),
    )

    _diagonal: np.ndarray | None  # Gamma's diagonal, or None for a full _gain; set at reset

    def __init__(self, gamma=1.0, units: str = "own"):
        self.gamma = gamma
        if np.ndim(gamma) == 0:
            positive_scalar(gamma, "Gamma")
        self.units = check_units(units)

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Start from ``initial`` (n,); Gamma is checked against n here."""
        estimate = np.array(initial, dtype=float)
        n = estimate.size
        scales = None
        if scaling is not None and self.units == "own":
            scales = np.sqrt(scaling.unit_gain(n))
        diagonal = gain_diagonal(self.gamma, n, "Gamma")
        with np.errstate(over="ignore", invalid="ignore"):  # checked below
            if diagonal is None:  # a full matrix: L Gamma L in own units
                gain = gain_matrix(self.gamma, n, "Gamma")
                self._gain = gain if scales is None else scales[:, None] * gain * scales[None, :]
                scaled = self._gain
                diagonal = diagonal_of(self._gain)  # a diagonal matrix runs as its diagonal
            else:
                if scales is not None:
                    diagonal = diagonal * scales**2
                scaled = diagonal
        if not np.isfinite(scaled).all():
            raise InputError(
                f"Gamma {_text(self.gamma)} in the parameters' own units leaves double "
                "precision in SI units (Gamma x their scales l^2 x gamma_ref): give a smaller "
                "Gamma"
            )
        self._diagonal = diagonal
        self._dt = math.nan  # pragma: no mutate (no dt equals it, nor None: none yet)
        self._publish(estimate)

    def update(self, u: np.ndarray, dt: float) -> None:
        """Estimate += Gamma u dt (exact for u constant over the period)."""
        if dt != self._dt:  # Gamma dt, kept for the next period of the same dt
            self._dt = dt  # pragma: no mutate (a cache: without it Gamma dt is made again)
            self._gain_dt = (self._diagonal if self._diagonal is not None else self._gain) * dt
        if self._diagonal is not None:
            step = np.multiply(self._gain_dt, u)
        else:
            step = self._gain_dt.dot(u)
        np.add(step, self._estimate, step)
        self._publish(step)

    def gain_size(self) -> int | None:
        """n for an (n,) or (n, n) Gamma, None for a scalar."""
        return None if np.ndim(self.gamma) == 0 else int(np.shape(self.gamma)[0])

    def small_signal_gain(self) -> np.ndarray:
        """Gamma, (n,) when diagonal, else (n, n)."""
        return (self._diagonal if self._diagonal is not None else self._gain).copy()

    def describe(self) -> str:
        """``"slotine-li (Gamma ..., own units)"``."""
        units = "own" if self.units == "own" else "SI"
        return f"{self.name} (Gamma {_text(self.gamma)}, {units} units)"

    def can_share(self, other: EstimationLaw) -> bool:
        """Same law with the same scalar Gamma and units."""
        return (
            isinstance(other, SlotineLiLaw)
            and type(other) is type(self)
            and np.ndim(self.gamma) == 0
            and np.ndim(other.gamma) == 0
            and float(self.gamma) == float(other.gamma)
            and self.units == other.units
        )


def _text(gamma) -> str:
    gain = np.asarray(gamma)
    return f"{float(gain):g}" if gain.ndim == 0 else f"shape {gain.shape}"
