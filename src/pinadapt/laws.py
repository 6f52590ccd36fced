"""Estimation laws: how the parameter estimate moves with u = Y' sigma.

A law is reset with the initial estimate, then advanced once per control period with
``update(u, dt)``; :attr:`EstimationLaw.estimate` is the current value. A new law is one
subclass with :meth:`reset`, :meth:`update` and :attr:`estimate`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .errors import EstimatorOverflowError, InputError
from .validation import gain_matrix, positive_scalar


class EstimationLaw(ABC):
    """An estimate driven by u = Y' sigma, advanced in steps of dt."""

    #: Short name used in reports and on the command line.
    name: str = ""

    @abstractmethod
    def reset(self, initial: np.ndarray) -> None:
        """Start again from ``initial`` (n,); checks the law's gains against n."""

    @abstractmethod
    def update(self, u: np.ndarray, dt: float) -> None:
        """Advance by one period: u (n,) is Y' sigma, dt [s] the period."""

    @property
    @abstractmethod
    def estimate(self) -> np.ndarray:
        """The current estimate (n,) (a read-only view)."""

    def describe(self) -> str:
        """The law and its gains, for reports."""
        return self.name


class ExponentialLaw(EstimationLaw):
    """The exponential estimation law of Ohri & Dewan (2009), equations (3.23)/(3.24).

    Elementwise::

        s(t) = integral_0^t u dt,   estimate = initial + 2c (exp(-s / (2c)) - exp(-s / c))

    with c = ``scale`` = 1 in the paper. Its rate is gamma(s) u with
    gamma(s) = 2 exp(-s/c) - exp(-s/(2c)) (gamma(0) = 1, the Slotine-Li law with gain 1 for
    small s); the estimate never exceeds initial + c / 2. ``scale`` != 1 is an extension.

    Raises (from :meth:`update`):
        EstimatorOverflowError: when an estimate leaves double precision (exp(-s / c)
            overflows once s / c < -709, the estimate itself slightly before); the state is
            left at the last finite step.
    """

    name = "exponential"

    def __init__(self, scale: float = 1.0):
        self.scale = positive_scalar(scale, "exponential law scale")
        self._initial = np.zeros(0)
        self._integral = np.zeros(0)
        self._estimate = np.zeros(0)

    def reset(self, initial: np.ndarray) -> None:
        """Start from ``initial`` (n,) with s = 0."""
        self._initial = np.array(initial, dtype=float)
        self._integral = np.zeros_like(self._initial)
        self._estimate = self._initial.copy()

    @property
    def integral(self) -> np.ndarray:
        """The running integral s (n,) of u."""
        view = self._integral.view()
        view.flags.writeable = False
        return view

    def update(self, u: np.ndarray, dt: float) -> None:
        """Add u dt to s (forward Euler over the period), then apply the closed form (3.23)."""
        integral = self._integral + u * dt
        with np.errstate(over="ignore", invalid="ignore"):
            estimate = self._initial + self.closed_form_increment(integral, self.scale)
        if not np.all(np.isfinite(estimate)):
            index = int(np.flatnonzero(~np.isfinite(estimate))[0])
            raise EstimatorOverflowError(index, integral[index])
        self._integral = integral
        self._estimate = estimate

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

    @property
    def estimate(self) -> np.ndarray:
        """Initial + 2c (exp(-s/(2c)) - exp(-s/c)), (n,)."""
        view = self._estimate.view()
        view.flags.writeable = False
        return view

    def describe(self) -> str:
        """``"exponential"`` or ``"exponential (scale c)"``."""
        return self.name if self.scale == 1.0 else f"{self.name} (scale {self.scale:g})"


class SlotineLiLaw(EstimationLaw):
    """Slotine & Li (1987) gradient law: d estimate / dt = Gamma u.

    Args:
        gamma: Gamma, positive definite: a scalar, an (n,) diagonal or an (n, n) matrix.
            The default 1 has the same small-signal gain as the exponential law.

    """

    name = "slotine-li"

    def __init__(self, gamma=1.0):
        self.gamma = gamma
        gain = np.asarray(gamma, dtype=float)
        if gain.ndim == 0:
            positive_scalar(gamma, "Gamma")
        self._gain = np.zeros((0, 0))
        self._estimate = np.zeros(0)

    def reset(self, initial: np.ndarray) -> None:
        """Start from ``initial`` (n,); Gamma is checked against n here."""
        self._estimate = np.array(initial, dtype=float)
        self._gain = gain_matrix(self.gamma, self._estimate.size, "Gamma")
        self._diagonal = np.diag(self._gain).copy() if _is_diagonal(self._gain) else None

    def update(self, u: np.ndarray, dt: float) -> None:
        """Estimate += Gamma u dt (exact for u constant over the period)."""
        step = self._diagonal * u if self._diagonal is not None else self._gain @ u
        self._estimate = self._estimate + step * dt

    @property
    def estimate(self) -> np.ndarray:
        """The current estimate (n,)."""
        view = self._estimate.view()
        view.flags.writeable = False
        return view

    def describe(self) -> str:
        """``"slotine-li (Gamma ...)"``."""
        gain = np.asarray(self.gamma)
        text = f"{float(gain):g}" if gain.ndim == 0 else f"shape {gain.shape}"
        return f"{self.name} (Gamma {text})"


class FixedLaw(EstimationLaw):
    """No adaptation: the estimate stays at its initial value (a reference for comparisons)."""

    name = "none"

    def reset(self, initial: np.ndarray) -> None:
        """Hold ``initial`` (n,)."""
        self._estimate = np.array(initial, dtype=float)
        self._estimate.flags.writeable = False

    def update(self, u: np.ndarray, dt: float) -> None:
        """Nothing moves."""

    @property
    def estimate(self) -> np.ndarray:
        """The initial estimate (n,)."""
        return self._estimate


LAWS = {law.name: law for law in (ExponentialLaw, SlotineLiLaw, FixedLaw)}


def make_law(law: str | EstimationLaw) -> EstimationLaw:
    """A law object from its name (``"exponential"``, ``"slotine-li"``, ``"none"``) or as given."""
    if isinstance(law, EstimationLaw):
        return law
    if isinstance(law, str) and law in LAWS:
        return LAWS[law]()
    raise InputError(f"unknown law {law!r}; choose one of {sorted(LAWS)} or an EstimationLaw")


def _is_diagonal(matrix: np.ndarray) -> bool:
    return bool(np.all(matrix == np.diag(np.diag(matrix))))
