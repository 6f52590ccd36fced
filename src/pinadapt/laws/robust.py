"""Robust modifications (Ioannou & Sun, "Robust Adaptive Control", ch. 8) that wrap any
registered law: sigma-modification (leakage toward the prior), a dead zone on ||sigma||
and parameter projection onto a box.

Each is a law of the registry with an option ``base`` (the wrapped law's name, default
``slotine-li``) and its own one parameter; any other option goes to the base law, so
``--law leak:base=exponential:rate=0.2`` or ``--law projection:base=slotine-li:gamma=0.5``.
Chains nest through ``base`` in Python: ``LeakLaw(base=DeadZoneLaw())``. A modifier acts
on the input u = Y' sigma of its base law, never on the base law's state, so it composes
with laws that keep a state of their own (the exponential law's running integral, the
natural law's pseudo-inertia factors) and keeps their guarantees: leakage and the dead
zone over the natural law stay physically consistent.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from ..errors import EstimatorOverflowError, InputError
from ..validation import positive_scalar
from .law import AdaptationScaling, EstimationLaw, LawOption, register


def _base_law(base: str | EstimationLaw, options: dict[str, Any]) -> EstimationLaw:
    from . import make_law  # the registry's builder; here to avoid an import cycle

    return make_law(base, **options)


class Modifier(EstimationLaw):
    """A law that changes the input of another one (its ``base``) before passing it on."""

    #: The modifier's own parameter (name), whose value is ``self.value``.
    parameter: ClassVar[str] = ""
    #: Options other than its own go to the base law.
    forwards_options: ClassVar[bool] = True

    def __init__(self, base: str | EstimationLaw = "slotine-li", value: float = 1.0, **options):
        self.base = _base_law(base, options)
        # the base law's: a modifier over the composite law passes its prediction on
        self.prediction_bandwidth = self.base.prediction_bandwidth
        self.value = positive_scalar(value, f"{self.name} {self.parameter}")
        self._initial = np.zeros(0)

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Reset the base law; remember the prior (the initial estimate)."""
        self.base.reset(initial, scaling)
        self._initial = self.base.estimate.copy()
        self._publish(self.base.estimate)

    def observe(self, regressor: np.ndarray, torque: np.ndarray) -> None:
        """Pass the filtered regressor and torque on to the base law."""
        self.base.observe(regressor, torque)

    def observe_sigma(self, sigma: np.ndarray) -> None:
        """Pass sigma on to the base law."""
        self.base.observe_sigma(sigma)

    def update(self, u: np.ndarray, dt: float) -> None:
        """The base law's update with the modified input."""
        self.base.update(self.modified(u, dt), dt)
        self._publish(self.base.estimate)

    def modified(self, u: np.ndarray, dt: float) -> np.ndarray:
        """The input given to the base law."""
        return u

    def gain_size(self) -> int | None:
        """The base law's."""
        return self.base.gain_size()

    def small_signal_gain(self) -> np.ndarray:
        """The base law's."""
        return self.base.small_signal_gain()

    def uses_unidentifiable(self) -> bool:
        """The base law's."""
        return self.base.uses_unidentifiable()

    def needs_scaling(self) -> bool:
        """The base law's."""
        return self.base.needs_scaling()

    def design_multiple(self) -> float | None:
        """The base law's."""
        return self.base.design_multiple()

    def design_components(self) -> tuple[EstimationLaw, ...] | None:
        """The base law's."""
        return self.base.design_components()

    def designed(self, factors: Sequence[float]) -> EstimationLaw:
        """A copy over the base law designed with ``factors``."""
        law = copy.copy(self)
        law.base = self.base.designed(factors)
        return law

    def describe(self) -> str:
        """``"<name> <parameter> <value> over <base>"``."""
        return f"{self.name} ({self.parameter} {self.value:g}) over {self.base.describe()}"

    def can_share(self, other: EstimationLaw) -> bool:
        """The same modifier and value over base laws that can share."""
        return (
            type(other) is type(self)
            and isinstance(other, Modifier)
            and other.value == self.value
            and self.base.can_share(other.base)
        )


@register
class LeakLaw(Modifier):
    """Sigma-modification: the base law driven by u - rate G0^-1 (theta - theta0).

    G0 is the base law's small-signal gain at the start (Gamma for the Slotine-Li law, g for
    the exponential one, in own units; a full matrix for the barrier law), theta0 the
    initial estimate (the prior). Over the Slotine-Li law this is d theta/dt = Gamma u -
    rate (theta - theta0): with ``|Gamma u| <= b``, ``|theta_i - theta0_i| <= b_i / rate``
    at all times (Ioannou & Sun, sec. 8.4.1), whatever the excitation, at the cost of a
    bias of order rate / (excitation) in the estimates. Discrete time: the leakage is
    forward Euler, stable for rate dt < 2 (the default 0.2/s at 1 ms: 2e-4).

    Args:
        base: the law to wrap. rate: the leakage rate [1/s] (time constant 1 / rate).

    """

    name = "leak"
    summary = "sigma-modification (leakage toward the prior) over any law: bounded estimates"
    parameter = "rate"
    options = (
        LawOption("base", "slotine-li", "", "the law it wraps"),
        LawOption("rate", 0.2, "1/s", "leakage rate toward the initial estimate"),
    )

    def __init__(self, base: str | EstimationLaw = "slotine-li", rate: float = 0.2, **options):
        super().__init__(base, rate, **options)
        self._inverse_gain = np.zeros(0)

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Reset the base law and take its gain at the start: G0^-1 elementwise for a
        diagonal gain (0 where G0 is), else the pseudo-inverse of the (n, n) matrix (the
        barrier law's couples bodies along the unidentifiable directions).
        """
        super().reset(initial, scaling)
        gain = self.base.small_signal_gain()
        if gain.ndim == 2 and np.count_nonzero(gain - np.diag(np.diag(gain))):
            self._inverse_gain = np.linalg.pinv(gain)
            return
        diagonal = np.diag(gain) if gain.ndim == 2 else gain
        self._inverse_gain = np.divide(
            1.0, diagonal, out=np.zeros_like(diagonal), where=diagonal > 0
        )

    def modified(self, u: np.ndarray, dt: float) -> np.ndarray:
        """u - rate G0^-1 (theta - theta0)."""
        change = self._estimate - self._initial
        if self._inverse_gain.ndim == 2:
            return u - self.value * (self._inverse_gain @ change)
        return u - self.value * self._inverse_gain * change


@register
class DeadZoneLaw(Modifier):
    """A continuous dead zone on the tracking error: the base law driven by
    ``u max(0, 1 - width / rms(sigma))``, ``rms(sigma) = ||sigma|| / sqrt(nv)``.

    Inside the zone (sigma no larger than the noise can make it) nothing adapts, so noise
    alone cannot make the estimate drift; outside, the Lyapunov argument of the base law
    holds with sigma' K sigma reduced by at most the zone (Ioannou & Sun, sec. 8.4.4).
    Size it from the measurement noise: with uniform noise of half-widths e_q [rad] and
    e_dq [rad/s], sigma's noise per joint has RMS sqrt((Lambda e_q)^2 + e_dq^2) / sqrt(3),
    0.013 rad/s for 1e-3 rad, 1e-2 rad/s and Lambda = 20/s; the default 0.05 rad/s is
    about 4 times that.

    Args:
        base: the law to wrap. width: the zone's half-width on rms(sigma) [rad/s].

    """

    name = "dead-zone"
    summary = "dead zone on ||sigma|| over any law: no adaptation inside the noise"
    parameter = "width"
    options = (
        LawOption("base", "slotine-li", "", "the law it wraps"),
        LawOption("width", 0.05, "rad/s", "no adaptation while the RMS of sigma is below it"),
    )

    def __init__(self, base: str | EstimationLaw = "slotine-li", width: float = 0.05, **options):
        super().__init__(base, width, **options)
        self._factor = 1.0

    def observe_sigma(self, sigma: np.ndarray) -> None:
        """Take rms(sigma) for the next update."""
        size = float(np.sqrt(np.mean(np.square(sigma)))) if np.size(sigma) else 0.0
        self._factor = max(0.0, 1.0 - self.value / size) if size > 0 else 0.0
        self.base.observe_sigma(sigma)

    def modified(self, u: np.ndarray, dt: float) -> np.ndarray:
        """u scaled by the zone's factor."""
        return u * self._factor


@register
class ProjectionLaw(Modifier):
    """Parameter projection onto a box: every estimate stays in [lower, upper].

    Default box: theta0 +- bound * extents, the extents of the scaling (each parameter's
    robot-wide total of its kind: a payload up to the robot's own mass fits). At each
    period the base law is advanced; if an entry would leave the box, the base law is put
    back and advanced again with that entry's input set to zero, until no entry leaves
    (an entry whose trial step overflows counts as leaving; the discrete projection
    operator of Ioannou & Sun, sec. 8.5: the motion along the boundary's normal is removed).
    For an elementwise base law (each estimate moved by its own input only: the exponential
    law, Slotine-Li with a diagonal Gamma) an entry with zero input does not move, so the
    estimate never leaves the box; a coupled base law is refused at reset.

    Args:
        base: the law to wrap. bound: the box's half-width in extents (dimensionless).
        lower, upper: (n,) explicit bounds (override ``bound``); the initial estimate must
            lie inside.

    """

    name = "projection"
    summary = "projection onto a box (default prior +- the robot's totals) over any law"
    parameter = "bound"
    bounded = True
    options = (
        LawOption("base", "slotine-li", "", "the law it wraps"),
        LawOption("bound", 1.0, "1", "box half-width, in each parameter's extent"),
    )

    def __init__(
        self,
        base: str | EstimationLaw = "slotine-li",
        bound: float = 1.0,
        lower=None,
        upper=None,
        **options,
    ):
        super().__init__(base, bound, **options)
        self._given = (lower, upper)
        self.lower = self.upper = np.zeros(0)

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Reset the base law and set the box; refuse a coupled base law."""
        super().reset(initial, scaling)
        gain = self.base.small_signal_gain()
        if gain.ndim == 2 and np.any(gain - np.diag(np.diag(gain))):
            raise InputError(
                f"projection needs an elementwise base law, {self.base.describe()} couples "
                "its parameters"
            )
        n = self._initial.size
        if scaling is None:
            width = np.maximum(np.abs(self._initial), 1.0)
        else:
            width = scaling.scales if scaling.extents is None else scaling.extents
        lower, upper = self._given
        self.lower = self._initial - self.value * width if lower is None else _bound(lower, n)
        self.upper = self._initial + self.value * width if upper is None else _bound(upper, n)
        if not np.all((self.lower <= self._initial) & (self._initial <= self.upper)):
            raise InputError("the initial estimate is outside the projection's box")

    def update(self, u: np.ndarray, dt: float) -> None:
        """Advance; redo with zero input on the entries that would leave the box."""
        saved = _state(self.base)
        frozen = np.zeros(u.shape, dtype=bool)
        while True:
            try:
                self.base.update(np.where(frozen, 0.0, u), dt)
            except EstimatorOverflowError as err:  # far outside: freeze it, try again
                index = int(err.parameter)
                if frozen[index]:
                    raise
                frozen[index] = True
                for law, state in saved:
                    vars(law).update(state)
                continue
            estimate = self.base.estimate
            outside = ((estimate < self.lower) | (estimate > self.upper)) & ~frozen
            if not outside.any():
                break
            frozen |= outside
            for law, state in saved:
                vars(law).update(state)
        self._publish(self.base.estimate)


def _bound(value, n: int) -> np.ndarray:
    array = np.array(np.broadcast_to(np.asarray(value, dtype=float), (n,)))
    if np.isnan(array).any():
        raise InputError(f"projection bounds must be numbers or +-inf, got {value!r}")
    return array


def _state(law: EstimationLaw) -> list[tuple[EstimationLaw, dict]]:
    """A shallow copy of the law's attributes and of the laws inside it (laws publish new
    arrays at each update, never write into old ones).
    """
    inner = [law.base] if isinstance(law, Modifier) else list(getattr(law, "laws", []))
    return [(law, dict(vars(law)))] + [pair for other in inner for pair in _state(other)]
