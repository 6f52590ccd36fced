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

import itertools
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..errors import InputError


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
class ParameterLayout:
    """Where each kind of parameter sits in theta: ``bodies`` blocks of 10 inertial
    parameters (Pinocchio's ``toDynamicParameters()`` order, about the joint frame origin),
    then ``armature`` rotor inertias, then ``friction`` entries (viscous, Coulomb), in that
    order; anything else (a regressor of its own parameters) counts as ``other`` before them.
    The controller fills it; laws that keep estimates physical read it, others ignore it.
    """

    bodies: int = 0
    armature: int = 0
    friction: int = 0
    other: int = 0

    @property
    def size(self) -> int:
        """The length of theta this layout describes."""
        return self.other + 10 * self.bodies + self.armature + self.friction

    def part(self, piece: slice) -> ParameterLayout:
        """The layout of theta[piece], for a slice that does not cut a body in two."""
        edges = np.cumsum([0, self.other, 10 * self.bodies, self.armature, self.friction])
        start, stop, _ = piece.indices(self.size)
        counts = [max(0, min(stop, b) - max(start, a)) for a, b in itertools.pairwise(edges)]
        if counts[1] % 10:
            raise ValueError(f"slice {piece} cuts an inertial body in two")
        return ParameterLayout(counts[1] // 10, counts[2], counts[3], counts[0])


def per_parameter(value: float | np.ndarray, size: int, name: str) -> np.ndarray:
    """A scalar or (size,) gain as a (size,) array."""
    array = np.broadcast_to(value, (size,)) if np.ndim(value) == 0 else value
    if np.shape(array) != (size,):
        raise InputError(f"{name} has shape {np.shape(value)}, the law has {size} parameters")
    return np.array(array, dtype=float)


@dataclass(frozen=True)
class AdaptationScaling:
    """Each parameter's own unit, in which a law with ``units="own"`` sets its gains.

    With theta_i = scales_i theta'_i, a law run on theta' with gain ``gamma`` (dimensionless)
    times ``reference`` x ``weights_i`` is, back in SI units, the law with per-parameter gain
    gamma * :meth:`unit_gain`_i = gamma * reference * weights_i * scales_i^2.
    :func:`pinadapt.controller.margins.design_scaling` chooses ``reference`` and ``weights`` from
    the sampled-loop margin of a planned motion. Bounded laws bound each parameter's change
    by its ``extents`` (the exponential law: + extents_i / 2).

    Attributes:
        scales: l (n,) > 0, each parameter's magnitude in its own body or joint (kg, kg m,
            kg m^2, N m s/rad, N m): how fast it may move.
        reference: gamma_ref > 0 [SI], the gain of a parameter whose magnitude is 1.
        extents: (n,) > 0, how far it may move: the robot's total of that kind of
            parameter (a payload can land on any link); None: the scales.
        layout: which entries are bodies, armature and friction (None: unknown).
        weights: (n,) > 0, each parameter's gain multiple in its own unit, balancing how
            fast the parameters adapt (:func:`~pinadapt.controller.margins.design_scaling`);
            None: all 1.
        unidentifiable: a basis (n, k) of directions no torque sees (Y N = 0 at every
            state), for laws that use it (:meth:`EstimationLaw.uses_unidentifiable`; the
            controller fills it); None: not given.

    """

    scales: np.ndarray
    reference: float = 1.0
    extents: np.ndarray | None = None
    layout: ParameterLayout | None = None
    weights: np.ndarray | None = None
    unidentifiable: np.ndarray | None = None

    def unit_gain(self, n: int) -> np.ndarray:
        """The SI gain (n,) of a law at gamma = 1: reference * weights * scales^2."""
        scales = per_parameter(self.scales, n, "scaling")
        gain = self.reference * scales**2
        return gain if self.weights is None else gain * per_parameter(self.weights, n, "weights")

    def part(self, piece: slice) -> AdaptationScaling:
        """The scaling of a slice of the parameters; of the unidentifiable directions, those
        that move only entries of the slice.
        """
        extents = None if self.extents is None else self.extents[piece]
        layout = None if self.layout is None else self.layout.part(piece)
        weights = None if self.weights is None else self.weights[piece]
        basis = self.unidentifiable
        if basis is not None:
            inside = np.zeros(basis.shape[0], dtype=bool)
            inside[piece] = True
            basis = basis[piece][:, ~np.any(basis[~inside], axis=0)]
        return AdaptationScaling(
            self.scales[piece], self.reference, extents, layout, weights, basis
        )


def checked_layout(
    law: str, initial: np.ndarray, scaling: AdaptationScaling | None
) -> tuple[np.ndarray, ParameterLayout]:
    """A float copy of ``initial`` (n,) and ``scaling.layout``, checked against it, for the
    ``law`` named, which needs to know which entries are bodies.

    Raises:
        InputError: no layout, or a layout or scales of another size than ``initial``.

    """
    estimate = np.array(initial, dtype=float)
    if scaling is None or scaling.layout is None:
        raise InputError(
            f"the {law} law needs the parameter layout (which entries are bodies): "
            "give the controller a scaling (pinadapt.design(robot, law, motion) designs one)"
        )
    layout = scaling.layout
    if layout.size != estimate.size or scaling.scales.shape != estimate.shape:
        raise InputError(
            f"layout for {layout.size} and {scaling.scales.size} scales, "
            f"the estimate has {estimate.size} parameters"
        )
    return estimate, layout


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
    #: Whether every estimate :meth:`update` publishes is finite (it raises otherwise) for
    #: the initial estimate of the last :meth:`reset`, which sets it: then a caller need not
    #: check. False: no such promise.
    finite_estimates: bool = False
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
        estimate.setflags(write=False)
        self._estimate = estimate

    def observe_sigma(self, sigma: np.ndarray) -> None:  # noqa: B027 (optional hook)
        """Told sigma (nv,) [rad/s] before each :meth:`update`; laws that use it (the dead
        zone) override this, the others ignore it.
        """

    def gain_size(self) -> int | None:
        """The number of parameters the law's gains are sized for, or None when they fit
        any number (scalar gains).
        """
        return None

    def uses_unidentifiable(self) -> bool:
        """Whether :meth:`reset` reads ``scaling.unidentifiable``: the controller then
        computes it (the base parameters of its regressor).
        """
        return False

    def needs_scaling(self) -> bool:
        """Whether :meth:`reset` needs a scaling (the parameter layout, own units): a
        controller given none then designs one from its robot alone.
        """
        return False

    def small_signal_gain(self) -> np.ndarray:
        """The gain G of the law linearised at its current state, d estimate = G u dt:
        (n, n), or (n,) for a diagonal one. The sampled-loop margins
        (:mod:`pinadapt.controller.margins`) use it; a law that cannot say raises
        NotImplementedError.
        """
        raise NotImplementedError(f"{type(self).__name__} has no small-signal gain")

    def design_multiple(self) -> float | None:
        """None when the law's small-signal gain in own units is gamma gamma_ref diag(l^2),
        so that its rho_K is gamma x the design margin by construction; else gamma, the
        multiple of the design the law asks for (its gain follows its state), and the
        scenario measures its rho_K on the planned motion and rescales gamma_ref to it.
        """
        return None

    def design_components(self) -> tuple[EstimationLaw, ...] | None:
        """None, or the laws of its parts as laws of their own: the scenario puts each at
        the design margin, gives their gamma_ref factors to :meth:`designed`, then designs
        the whole (:meth:`design_multiple`).
        """
        return None

    def designed(self, factors: Sequence[float]) -> EstimationLaw:
        """A copy whose parts' gains are multiplied by ``factors``, one per
        :meth:`design_components`.
        """
        raise NotImplementedError(f"{type(self).__name__} has no parts to design")

    def describe(self) -> str:
        """The law and its gains, for reports."""
        return self.name

    def can_share(self, other: EstimationLaw) -> bool:
        """Whether one instance of this law can also run ``other``'s elements (the same
        elementwise law with the same gains); :func:`stack` then makes a single law.
        """
        return False
