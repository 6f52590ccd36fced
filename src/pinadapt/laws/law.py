"""The base class of every estimation law, and the registry that names them.

A law is reset with the initial estimate, then advanced once per control period with
``update(u, dt)``, u = Y' sigma; :attr:`EstimationLaw.estimate` is the current value.
A law that also learns from the prediction error (a filtered torque against a filtered
regressor) sets ``prediction_bandwidth`` and receives them in ``observe`` first.
A law class says what it is in class attributes (``name``, ``summary``, ``options``,
``bounded``, ``physically_consistent``) and joins the registry with :func:`register`;
the command line, ``pinadapt laws`` and :func:`pinadapt.laws.make_law` read it from there.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np


@dataclass(frozen=True)
class LawOption:
    """One keyword argument of a law's constructor, as the registry shows it.

    Attributes:
        name: the keyword (also the command-line option ``--<name>``).
        default: its default value.
        unit: its unit, ``"1"`` when dimensionless.
        help: one line.

    """

    name: str
    default: object
    unit: str
    help: str


@dataclass(frozen=True)
class AdaptationScaling:
    """Each parameter's own unit, in which a law with ``units="own"`` sets its gains.

    With theta_i = scales_i theta'_i, a law run on theta' with gain ``gamma`` (dimensionless)
    times ``reference`` is, back in SI units, the law with per-parameter gain
    gamma * reference * scales_i^2. :func:`pinadapt.sim.margins.design_scaling` chooses
    ``reference`` from the sampled-loop margin of a planned motion. Bounded laws bound each
    parameter's change by its ``extents`` (the exponential law: + extents_i / 2).

    Attributes:
        scales: l (n,) > 0, each parameter's magnitude in its own body or joint (kg, kg m,
            kg m^2, N m s/rad, N m): how fast it may move.
        reference: gamma_ref > 0 [SI], the gain of a parameter whose magnitude is 1.
        extents: (n,) > 0, how far it may move: the robot's total of that kind of
            parameter (a payload can land on any link); None: the scales.

    """

    scales: np.ndarray
    reference: float = 1.0
    extents: np.ndarray | None = None

    def part(self, piece: slice) -> AdaptationScaling:
        """The scaling of a slice of the parameters."""
        extents = None if self.extents is None else self.extents[piece]
        return AdaptationScaling(self.scales[piece], self.reference, extents)


#: Every registered law class by name, in the order they registered.
REGISTRY: dict[str, type[EstimationLaw]] = {}


def register(cls: type[EstimationLaw]) -> type[EstimationLaw]:
    """Class decorator: add a law to :data:`REGISTRY` under its ``name``."""
    if not cls.name or cls.name in REGISTRY:
        raise ValueError(f"law name {cls.name!r} is empty or already registered")
    REGISTRY[cls.name] = cls
    return cls


class EstimationLaw(ABC):
    """An estimate driven by u = Y' sigma, advanced in steps of dt.

    Subclasses implement :meth:`reset` and :meth:`update` and keep the current estimate with
    :meth:`_publish`, which makes it read-only: a value read from :attr:`estimate` is a
    snapshot that later updates do not change.
    """

    #: Short name used in reports and on the command line (the registry's key).
    name: str = ""
    #: One line for ``pinadapt laws``.
    summary: ClassVar[str] = ""
    #: The constructor's keyword arguments, with units and defaults.
    options: ClassVar[tuple[LawOption, ...]] = ()
    #: Whether the estimate stays in a bounded set whatever the input.
    bounded: ClassVar[bool] = False
    #: Whether every body's estimate stays physically consistent by construction.
    physically_consistent: ClassVar[bool] = False
    #: Bandwidth a [1/s] of the filters a / (s + a) a law that learns from the prediction
    #: error needs, else None. When set, the controller calls :meth:`observe` every period.
    prediction_bandwidth: float | None = None
    _estimate: np.ndarray = np.zeros(0)

    @abstractmethod
    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Start again from ``initial`` (n,); checks the law's gains against n.

        ``scaling`` gives each parameter's own unit; laws with ``units="own"`` set their
        gains in it, others ignore it. None: every scale 1 (plain SI units).
        """

    @abstractmethod
    def update(self, u: np.ndarray, dt: float) -> None:
        """Advance by one period: u (n,) is Y' sigma, dt [s] the period."""

    def observe(self, regressor: np.ndarray, torque: np.ndarray) -> None:  # noqa: B027
        """The filtered regressor W (m, n) and torque tau_f (m,) [N m] of this period, with
        W theta ~= tau_f for the true theta; called before :meth:`update`, only when
        :attr:`prediction_bandwidth` is set (see :mod:`pinadapt.model.filtered`).
        """

    @property
    def estimate(self) -> np.ndarray:
        """The current estimate (n,), read-only."""
        return self._estimate

    def _publish(self, estimate: np.ndarray) -> None:
        estimate.flags.writeable = False
        self._estimate = estimate

    def gain_size(self) -> int | None:
        """The number of parameters the law's gains are sized for, or None when they fit
        any number (scalar gains).
        """
        return None

    def small_signal_gain(self) -> np.ndarray:
        """The gain G of the law linearised at its current state, d estimate = G u dt:
        (n, n), or (n,) for a diagonal one. The sampled-loop margins
        (:mod:`pinadapt.sim.margins`) use it; a law that cannot say raises
        NotImplementedError.
        """
        raise NotImplementedError(f"{type(self).__name__} has no small-signal gain")

    def describe(self) -> str:
        """The law and its gains, for reports."""
        return self.name

    def can_share(self, other: EstimationLaw) -> bool:
        """Whether one instance of this law can also run ``other``'s elements (the same
        elementwise law with the same gains); :func:`stack` then makes a single law.
        """
        return False
