"""The exponential estimation law of Ohri & Dewan (2009), (3.23)/(3.24), as printed and in
each parameter's own unit.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from ..errors import EstimatorOverflowError, InputError
from ..validation import positive_scalar
from .law import AdaptationScaling, EstimationLaw, LawOption, per_parameter, register

#: The ways a law's gains can be read: in each parameter's own unit, or in SI units.
UNITS = ("own", "si")


#: The largest double.
_DOUBLE_MAX = float(np.finfo(float).max)


def positive_gain(value, name: str) -> float | np.ndarray:
    """A positive scalar, or an array whose every entry is finite and > 0 (its shape is
    checked against n at reset).
    """
    if np.ndim(value) == 0:
        return positive_scalar(value, name)
    array = np.array(value, dtype=float)
    if not (np.all(np.isfinite(array)) and np.all(array > 0)):
        raise InputError(f"{name} must be finite and > 0 everywhere, got {array.tolist()}")
    return array


def check_units(units: str) -> str:
    """``units`` if it is one of :data:`UNITS`."""
    if units not in UNITS:
        raise InputError(f"units must be one of {UNITS}, got {units!r}")
    return units


@register
class ExponentialLaw(EstimationLaw):
    """The exponential estimation law of Ohri & Dewan (2009), equations (3.23)/(3.24).

    Elementwise, with s the running integral of u (forward Euler over each period)::

        estimate = initial + 2c (exp(-g s / (2c)) - exp(-g s / c))

    The paper's law is c = g = 1 in SI units: :class:`PrintedExponentialLaw`. Its rate is
    g gamma(s') u with s' = g s / c and gamma(s') = 2 exp(-s') - exp(-s'/2) (gamma(0) = 1: for
    small s the Slotine-Li law with gain g); the estimate never exceeds initial + c / 2.

    In each parameter's own unit (``units="own"`` with an
    :class:`~pinadapt.laws.law.AdaptationScaling` l, gamma_ref at reset), (3.23) is applied
    to theta' = theta / l with gain ``gamma`` gamma_ref: back in SI units
    g_i = ``gamma`` gamma_ref l_i^2 (small-signal gain as Slotine-Li's in the same units) and
    c_i = ``scale`` L_i with L the scaling's extents (the robot's total of that kind of
    parameter: bound + L_i / 2; with a bound of l_i / 2 a 5 kg payload on a 0.2 kg wrist
    link saturates the law, whose gain then turns negative). Without a scaling,
    c = ``scale`` and g = ``gamma``.

    Args:
        scale: c, > 0: scalar or (n,).
        gamma: g, > 0: scalar or (n,).
        units: ``"own"`` or ``"si"`` (the scaling at reset is ignored).

    Raises (from :meth:`update`):
        EstimatorOverflowError: when the estimate would leave double precision: for c = 1
            at s < -708.4 (exp(-s) itself overflows at -709.78); the state is left at the
            last finite step.

    """

    name = "exponential"
    summary = "Ohri & Dewan (2009) (3.23)/(3.24), in each parameter's own unit"
    options: ClassVar[tuple[LawOption, ...]] = (
        LawOption("scale", 1.0, "1", "c: the estimate rises at most c/2 (x l in own units)"),
        LawOption("gamma", 1.0, "1", "small-signal gain g (x gamma_ref l^2 in own units)"),
        LawOption("units", "own", "", "'own': gains in each parameter's unit; 'si': absolute"),
    )

    def __init__(
        self,
        scale: float | np.ndarray = 1.0,
        gamma: float | np.ndarray = 1.0,
        units: str = "own",
    ):
        self.gamma = positive_gain(gamma, "exponential law gamma")
        self.scale = positive_gain(scale, "exponential law scale")
        self.units = check_units(units)

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Start from ``initial`` (n,) with s = 0, gains in the units of ``scaling``."""
        self._initial = np.array(initial, dtype=float)
        n = self._initial.size
        gain = per_parameter(self.gamma, n, "exponential law gamma")
        scale = per_parameter(self.scale, n, "exponential law scale")
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # checked below
            if scaling is not None and self.units == "own":
                gain = gain * scaling.unit_gain(n)
                extents = scaling.scales if scaling.extents is None else scaling.extents
                scale = scale * per_parameter(extents, n, "scaling extents")
            # The state is z = -g s / (2c), so that exp(-g s / (2c)) = exp(z).
            z_per_u = -0.5 * gain / scale
            self._two_c = 2.0 * scale  # inf past 9e307: the estimate is then refused
        if np.any(scale <= 0):  # extents (or scales) of the scaling that are not > 0
            raise InputError(
                "the exponential law needs a scaling whose extents (or scales) are > 0: "
                f"{np.count_nonzero(scale <= 0)} of its {n} entries are not"
            )
        if not (np.isfinite(scale).all() and np.isfinite(z_per_u).all()):
            raise InputError(
                "exponential law scale or gamma, in the parameters' own units, leaves double "
                f"precision (scale {_text(self.scale)}, gamma {_text(self.gamma)})"
            )
        self._c = scale
        self._z_per_u = z_per_u
        # Largest exp(z) for which exp(2z) and 2c exp(2z) stay below half the largest double.
        log_max = math.log(_DOUBLE_MAX)
        log_half = 0.5 * (log_max - math.log(4.0) - math.log(max(1.0, scale.max())))
        if log_half <= 0.0:  # no room even at s = 0: the first update would overflow
            raise InputError(
                f"exponential law scale {_text(self.scale)} is too large: it makes "
                f"c = {scale.max():.6g} (the scale x the scaling's extents, SI units), and "
                "the estimate initial + 2c (exp(-g s/2c) - exp(-g s/c)) leaves double "
                f"precision at once for c at or above {_DOUBLE_MAX / 4:.6g}"
            )
        self._log_half = log_half
        self._half_limit = math.exp(log_half)
        self._z_cap = log_half + 1.0  # pragma: no mutate (any cap above log_half: the same)
        self._z_caps = np.full(n, self._z_cap)
        self._dt, self._z_per_dt = math.nan, z_per_u  # the rate of the last dt (update)
        # With exp(z) <= exp(log_half), |2c (exp(z) - exp(2z))| <= max / 2 (see log_half):
        # every estimate update publishes is finite when |initial| <= max / 4.
        self.finite_estimates = bool(np.all(np.abs(self._initial) <= _DOUBLE_MAX / 4))
        self._z = np.zeros(n)
        self._z_next = np.zeros(n)  # pragma: no mutate (an out= buffer: None allocates)
        self._ones = np.ones(n)
        self._publish(self._initial.copy())

    @property
    def integral(self) -> np.ndarray:
        """The running integral s (n,) of u."""
        return self._z / self._z_per_u

    def update(self, u: np.ndarray, dt: float) -> None:
        """Add u dt to s (forward Euler over the period), then apply the closed form (3.23)."""
        if dt != self._dt:  # z advances by u dt z_per_u: the rate of this dt, kept
            self._dt, self._z_per_dt = dt, self._z_per_u * dt
        # Positional out=, ndarray.dot, arrays rather than scalars: cheaper calls (out= only
        # saves an allocation: z is the same without it).
        z = np.multiply(u, self._z_per_dt, self._z_next)  # pragma: no mutate
        np.add(z, self._z, z)
        half = np.minimum(z, self._z_caps)  # keeps exp finite; past the limit anyway
        np.exp(half, half)  # exp(-g s / (2c))
        # The sum is the cheap test (also true for NaN); the exact one follows, so < or <= here
        # give the same result.
        if not half.dot(self._ones) <= self._half_limit:  # pragma: no mutate
            bad = ~(half <= self._half_limit)
            if bad.any():
                index = int(np.flatnonzero(bad)[0])
                per_u = self._z_per_u[index]
                raise EstimatorOverflowError(
                    index, z[index] / per_u, limit=self._log_half / per_u, dt=dt
                )
        estimate = np.multiply(half, half)
        np.subtract(half, estimate, estimate)
        np.multiply(estimate, self._two_c, estimate)
        np.add(estimate, self._initial, estimate)
        self._z, self._z_next = z, self._z
        self._publish(estimate)

    def gain_size(self) -> int | None:
        """n when ``gamma`` or ``scale`` is an (n,) vector, None when both are scalars."""
        sizes = [np.size(x) for x in (self.gamma, self.scale) if np.ndim(x) > 0]
        return sizes[0] if sizes else None

    def small_signal_gain(self) -> np.ndarray:
        """g_i gamma(s'_i) at the current s (n,): g at s = 0."""
        half = np.exp(np.minimum(self._z, self._z_cap))
        return -2.0 * self._c * self._z_per_u * (2.0 * half * half - half)

    @staticmethod
    def closed_form_increment(s: np.ndarray, scale: float = 1.0, gain: float = 1.0) -> np.ndarray:
        """2c (exp(-g s/(2c)) - exp(-g s/c)): the estimate minus its initial value."""
        half = np.exp(-0.5 * gain * np.asarray(s) / scale)
        return 2.0 * scale * (half - half * half)

    @staticmethod
    def gain(s: np.ndarray, scale: float = 1.0, gain: float = 1.0) -> np.ndarray:
        """The rate per unit input, (d estimate / dt) / u = g (2 e^(-g s/c) - e^(-g s/2c))."""
        half = np.exp(-0.5 * gain * np.asarray(s) / scale)
        return gain * (2.0 * half * half - half)

    def describe(self) -> str:
        """The law, its gains and their units."""
        text = (
            [] if np.ndim(self.gamma) == 0 and self.gamma == 1.0 else [f"gamma {_text(self.gamma)}"]
        )
        text += (
            [] if np.ndim(self.scale) == 0 and self.scale == 1.0 else [f"scale {_text(self.scale)}"]
        )
        text.append("own units" if self.units == "own" else "SI units")
        return f"{self.name} ({', '.join(text)})"

    def can_share(self, other: EstimationLaw) -> bool:
        """Same law, same scalar gains and units."""
        return (
            type(other) is type(self)
            and isinstance(other, ExponentialLaw)
            and np.ndim(self.gamma) == np.ndim(self.scale) == 0
            and np.ndim(other.gamma) == np.ndim(other.scale) == 0
            and (other.gamma, other.scale, other.units) == (self.gamma, self.scale, self.units)
        )


@register
class PrintedExponentialLaw(ExponentialLaw):
    """(3.23)/(3.24) exactly as printed: c = g = 1 in SI units, whatever the robot.

    What ``pinadapt reproduce`` runs. In SI units its gain is 1 and its bound +1/2 for a
    wrist inertia of 1e-4 kg m^2 as for a 10 kg link: see :class:`ExponentialLaw` for the
    same law in each parameter's own unit.
    """

    name = "exponential-printed"
    summary = "(3.23)/(3.24) exactly as printed: unit gain and bound 1/2 in SI units"
    options = ()

    def __init__(self):
        super().__init__(units="si")  # scale c = 1 and gamma = 1: the defaults

    def describe(self) -> str:
        """``"exponential-printed"``."""
        return self.name


def _text(value) -> str:
    return f"{float(value):g}" if np.ndim(value) == 0 else f"shape {np.shape(value)}"
