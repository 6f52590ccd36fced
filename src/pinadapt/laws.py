"""Estimation laws: how the parameter estimate moves with u = Y' sigma.

A law is reset with the initial estimate, then advanced once per control period with
``update(u, dt)``; :attr:`EstimationLaw.estimate` is the current value. A new law is one
subclass with :meth:`reset`, :meth:`update` and :attr:`estimate`.
"""

from __future__ import annotations

import copy
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np

from .errors import EstimatorOverflowError, InputError
from .validation import diagonal_of, gain_matrix, positive_scalar


class EstimationLaw(ABC):
    """An estimate driven by u = Y' sigma, advanced in steps of dt.

    Subclasses implement :meth:`reset` and :meth:`update` and keep the current estimate with
    :meth:`_publish`, which makes it read-only: a value read from :attr:`estimate` is a
    snapshot that later updates do not change.
    """

    #: Short name used in reports and on the command line.
    name: str = ""
    _estimate: np.ndarray = np.zeros(0)

    @abstractmethod
    def reset(self, initial: np.ndarray) -> None:
        """Start again from ``initial`` (n,); checks the law's gains against n."""

    @abstractmethod
    def update(self, u: np.ndarray, dt: float) -> None:
        """Advance by one period: u (n,) is Y' sigma, dt [s] the period."""

    @property
    def estimate(self) -> np.ndarray:
        """The current estimate (n,), read-only."""
        return self._estimate

    def _publish(self, estimate: np.ndarray) -> None:
        estimate.flags.writeable = False
        self._estimate = estimate

    def describe(self) -> str:
        """The law and its gains, for reports."""
        return self.name

    def can_share(self, other: EstimationLaw) -> bool:
        """Whether one instance of this law can also run ``other``'s elements (the same
        elementwise law with the same gains); :func:`stack` then makes a single law.
        """
        return False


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


class SlotineLiLaw(EstimationLaw):
    """Slotine & Li (1987) gradient law: d estimate / dt = Gamma u.

    Args:
        gamma: Gamma, positive definite: a scalar, an (n,) diagonal or an (n, n) matrix.
            The default 1 has the same small-signal gain as the exponential law.

    """

    name = "slotine-li"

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


class FixedLaw(EstimationLaw):
    """No adaptation: the estimate stays at its initial value (a reference for comparisons)."""

    name = "none"

    def reset(self, initial: np.ndarray) -> None:
        """Hold ``initial`` (n,)."""
        self._publish(np.array(initial, dtype=float))

    def update(self, u: np.ndarray, dt: float) -> None:
        """Nothing moves."""

    def can_share(self, other: EstimationLaw) -> bool:
        """Any other fixed law."""
        return type(other) is FixedLaw


class StackedLaw(EstimationLaw):
    """Several laws side by side, each on its own consecutive slice of one vector.

    Args:
        laws: the laws, in order (used as given: pass copies).
        sizes: the length of each one's slice.

    """

    def __init__(self, laws: Sequence[EstimationLaw], sizes: Sequence[int]):
        if len(laws) != len(sizes):
            raise InputError(f"{len(laws)} laws for {len(sizes)} slices")
        self.laws = list(laws)
        bounds = np.cumsum([0, *sizes])
        self.slices = [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
        self.name = " + ".join(law.name for law in self.laws)

    def reset(self, initial: np.ndarray) -> None:
        """Reset each law on its slice of ``initial``."""
        initial = np.asarray(initial, dtype=float)
        if initial.size != self.slices[-1].stop:
            raise InputError(
                f"initial has {initial.size} entries, the slices {self.slices[-1].stop}"
            )
        for law, part in zip(self.laws, self.slices, strict=True):
            law.reset(initial[part])
        self._publish(np.concatenate([law.estimate for law in self.laws]))

    def update(self, u: np.ndarray, dt: float) -> None:
        """Update each law on its slice; if one overflows, the others are put back."""
        states = [dict(vars(law)) for law in self.laws]
        for law, part in zip(self.laws, self.slices, strict=True):
            try:
                law.update(u[part], dt)
            except EstimatorOverflowError as err:
                for other, state in zip(self.laws, states, strict=True):
                    vars(other).update(state)
                raise EstimatorOverflowError(part.start + err.parameter, err.integral) from None
        self._publish(np.concatenate([law.estimate for law in self.laws]))

    def describe(self) -> str:
        """Each law's description, in order."""
        return " + ".join(law.describe() for law in self.laws)


def stack(laws: Sequence[EstimationLaw], sizes: Sequence[int]) -> EstimationLaw:
    """One law over the concatenated slices: a copy of the first law when it can share
    every other one's elements (the usual case: (3.23) and (3.24) are the same law), else a
    :class:`StackedLaw` of copies.
    """
    if all(laws[0].can_share(law) for law in laws[1:]):
        return copy.deepcopy(laws[0])
    return StackedLaw([copy.deepcopy(law) for law in laws], sizes)


LAWS = {law.name: law for law in (ExponentialLaw, SlotineLiLaw, FixedLaw)}


def make_law(law: str | EstimationLaw) -> EstimationLaw:
    """A law object from its name (``"exponential"``, ``"slotine-li"``, ``"none"``) or as given."""
    if isinstance(law, EstimationLaw):
        return law
    if isinstance(law, str) and law in LAWS:
        return LAWS[law]()
    raise InputError(f"unknown law {law!r}; choose one of {sorted(LAWS)} or an EstimationLaw")
