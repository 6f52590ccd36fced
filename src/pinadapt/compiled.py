"""The optional compiled control period (the ``pinadapt_compiled`` package in ``ext/``).

:class:`~pinadapt.controller.AdaptiveController` runs one C++ call per period when the
extension is installed and loads, the regressor is a
:class:`~pinadapt.model.regressor.SlotineLiRegressor` and the law is one the extension knows
(exponential, Slotine-Li, none, natural, barrier, barrier-natural, composite with its
filtered regressor and torque, a stack of them, and the robust modifiers leak, dead-zone and
projection over them),
robots with mimic joints included
(the regressor of the model without them, as :mod:`pinadapt.model.mimic`). Otherwise the
Python period runs; a missing or broken extension is said once per process, with a
:class:`~pinadapt.errors.CompiledUnavailableWarning`. The Python period is the reference: the
two give the same torque to 1e-12 N m for the same state (``tests/test_compiled.py``); over a
closed loop of 3000 periods the states part by a few ulps, which the gain K turns into up to
3e-12 N m (measured by ``benchmarks/agreement.py``).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .errors import CompiledUnavailableWarning
from .laws import EstimationLaw, ExponentialLaw, FixedLaw, SlotineLiLaw, StackedLaw
from .laws.barrier import BarrierLaw
from .laws.barrier_natural import BarrierNaturalLaw
from .laws.composite import CompositeLaw
from .laws.exponential import PrintedExponentialLaw
from .laws.natural import NaturalLaw
from .laws.pseudo_inertia import BASIS
from .laws.robust import DeadZoneLaw, LeakLaw, Modifier, ProjectionLaw
from .model.regressor import SlotineLiRegressor

if TYPE_CHECKING:
    from .model.filtered import FilteredRegressor
    from .model.robot import Robot

#: The exponential laws whose update is ExponentialLaw.update (their state is read after reset).
_EXPONENTIAL = (ExponentialLaw, PrintedExponentialLaw)

#: The choice of an AdaptiveController built with ``compiled=None``: None (use the extension
#: when it can run the controller), True (require it) or False (the Python period). Set from
#: the environment variable PINADAPT_COMPILED ("0" or "1") at import.
default: bool | None = {"0": False, "1": True}.get(os.environ.get("PINADAPT_COMPILED", ""))

#: The interface of pinadapt_compiled this pinadapt calls (its ``interface``, raised when
#: a binding changes).
INTERFACE = 5

_module: ModuleType | None = None
_reason: str | None = None  # why the extension is not usable, once known
_installed = False  # pinadapt_compiled is installed (it may still not be usable)
_warned = False


def choose(compiled: bool | None) -> bool | None:
    """An AdaptiveController's ``compiled`` argument, with None replaced by :data:`default`."""
    return default if compiled is None else compiled


def load() -> ModuleType | None:
    """The extension module, or None (with :func:`unavailable_reason` saying why)."""
    global _module, _reason, _installed
    if _module is not None or _reason is not None:
        return _module
    try:
        import pinadapt_compiled
    except ImportError as err:
        # installed but broken (a library missing) when the import fails inside the package
        _installed = not (isinstance(err, ModuleNotFoundError) and err.name == "pinadapt_compiled")
        _reason = (
            f"the compiled control period (pinadapt_compiled) is not installed or does not "
            f"load ({err}); from a clone, `make compiled` builds it"
        )
        return None
    _installed = True
    if pinadapt_compiled.pinocchio_version != pin.__version__:
        _reason = (
            f"pinadapt_compiled was built against pinocchio {pinadapt_compiled.pinocchio_version}"
            f", this is {pin.__version__}: rebuild it (make compiled)"
        )
        return None
    interface = getattr(pinadapt_compiled, "interface", 1)
    if interface != INTERFACE:
        _reason = (
            f"pinadapt_compiled has interface {interface}, this pinadapt needs {INTERFACE} (it "
            "was built from other sources): rebuild it (make compiled)"
        )
        return None
    _module = pinadapt_compiled
    return _module


def unavailable_reason() -> str | None:
    """Why the extension cannot be used, or None when it loads."""
    load()
    return _reason


def in_clone() -> bool:
    """Whether pinadapt runs from a clone of its repository (``ext/`` beside ``src/``), where
    ``make compiled`` can build the compiled period.
    """
    return (Path(__file__).resolve().parents[2] / "ext" / "CMakeLists.txt").is_file()


def warn_unavailable() -> None:
    """Say once per process that the Python period runs instead of the compiled one, where
    the user can build it (a clone) or installed one that does not load (another pin, a
    library missing); a wheel installed alone says nothing (the Python period gives the
    same results).
    """
    global _warned
    if not _warned and unavailable_reason() is not None and (_installed or in_clone()):
        _warned = True
        warnings.warn(
            f"{_reason}. The Python control period is used: the same results, slower",
            CompiledUnavailableWarning,
            3,
        )


def _segments(
    law: EstimationLaw,
    start: int,
    size: int,
    modifiers: list[tuple[str, tuple]],
    projected: bool = False,
) -> list[tuple[str, int, Any]] | None:
    """The law, after its reset, as (kind, start, data) slices of theta in the SI gains it
    runs with (its scaling applied), or None when the extension lacks it; its robust
    modifiers are appended to ``modifiers`` as (kind, arguments), outermost first (a
    projection inside another one is not compiled). Reads the laws' reset state:
    ``SlotineLiLaw._diagonal`` or ``_gain``; ``ExponentialLaw._c``, ``_z_per_u``,
    ``_half_limit``; ``LeakLaw._inverse_gain`` and ``_initial``; ``ProjectionLaw.lower``
    and ``upper``; each barrier part's ``_gain``, ``_lower``, ``_layout``, ``_weights`` and
    ``_inverse_gain``; CompositeLaw's ``gain`` and ``_bound``; NaturalLaw's ``_gradient``,
    ``_lower``, ``_initial``, ``_layout``, ``_rates`` and ``_factor``.
    """
    if type(law) is StackedLaw:
        parts: list[tuple[str, int, Any]] = []
        for sub, part in zip(law.laws, law.slices, strict=True):
            pieces = _segments(
                sub, start + part.start, part.stop - part.start, modifiers, projected
            )
            if pieces is None:
                return None
            parts += pieces
        return parts
    # the three modifiers themselves, not a subclass (whose change may be its own)
    if type(law) is LeakLaw:
        inverse = law._inverse_gain
        inverse = np.diag(inverse) if inverse.ndim == 1 else inverse
        modifiers.append(("leak", (start, law.value, inverse, law._initial)))
        return _segments(law.base, start, size, modifiers, projected)
    if type(law) is DeadZoneLaw:
        modifiers.append(("dead_zone", (start, size, law.value)))
        return _segments(law.base, start, size, modifiers, projected)
    if type(law) is ProjectionLaw:
        if projected:
            return None
        modifiers.append(("projection", (start, law.lower, law.upper)))
        return _segments(law.base, start, size, modifiers, True)
    if type(law) is FixedLaw:
        return [("fixed", start, size)]
    if type(law) is SlotineLiLaw:
        diagonal = law._diagonal
        gamma = np.diag(diagonal) if diagonal is not None else np.array(law._gain, dtype=float)
        return [("gradient", start, gamma)]
    if type(law) in _EXPONENTIAL:
        assert isinstance(law, ExponentialLaw)
        return [("exponential", start, (law._c, law._z_per_u, law._half_limit))]
    if type(law) is CompositeLaw:  # never under a projection (its P couples the entries)
        if projected:
            return None
        options = (law.prediction_gain, law.least_squares, law.forgetting, law._bound)
        return [("composite", start, (law.gain, *options))]
    if type(law) is NaturalLaw:  # never under a projection: its bodies' steps are coupled
        if projected:
            return None
        bodies = (law._layout.other, law._rates, law._factor.reshape(-1, 4))
        return [("natural", start, (law._gradient, law._lower, law._initial, law.rate, *bodies))]
    barriers = _mirror_parts(law)
    if barriers is not None:  # never under a projection: ProjectionLaw refuses a coupled law
        return [("mirror", start, (size, [_mirror_part(part) for part in barriers]))]
    return None


def _mirror_parts(law: EstimationLaw) -> list[BarrierLaw] | None:
    """The parts of a law of the barrier family, each a BarrierLaw after its reset (not a
    user's subclass: its change may be its own), or None for another law.
    """
    if type(law) is BarrierLaw:
        return [law]
    if type(law) is BarrierNaturalLaw:
        return list(law._checked_parts())
    return None


def _mirror_size(part: BarrierLaw) -> int:
    """The size of ``part``'s state in the period's ``mirror_state``: its estimate, then its
    :meth:`~pinadapt.laws.barrier.DualMirror.state`.
    """
    return part.estimate.size + part._dual.state().size


def _mirror_part(part: BarrierLaw) -> tuple:
    """The arguments of the extension's ``add_mirror_part`` for ``part``: its G as a column
    when it is diagonal (the bodies then decouple, as the mirror step's own test finds).
    """
    G = part._inverse_gain
    if G.ndim == 2 and not np.any(G - np.diag(np.diag(G))):
        G = np.diag(G)
    if G.ndim == 1:
        G = G[:, None]
    return (
        np.array(part.estimate),
        part._gain,
        part._lower,
        part._layout.other,
        part._weights,
        G,
        BASIS.reshape(10, 16),
        f"{part.name} law",
    )


def make_period(controller: Any) -> tuple[Any | None, str | None]:
    """A compiled period for ``controller`` (an AdaptiveController after reset), or None
    and the reason it cannot have one.
    """
    module = load()
    if module is None:
        return None, _reason
    regressor = controller.regressor
    if type(regressor) is not SlotineLiRegressor:
        return None, f"the regressor is a {type(regressor).__name__}, not a SlotineLiRegressor"
    modifiers: list[tuple[str, tuple]] = []
    segments = _segments(controller.estimator, 0, controller.estimator.estimate.size, modifiers)
    if segments is None:
        return None, f"the law {controller.estimator.describe()!r} has no compiled form"
    period = module.Period(
        regressor.model,
        regressor.calls,
        regressor.with_armature,
        controller.K,
        0.0 if controller.K_schedule is None else controller.K_schedule.bandwidth,
        controller.Lambda,
        0.0 if controller.sign_width is None else controller.sign_width,
        np.array(controller.estimator.estimate),
        controller.parameter_names + controller.friction_names,
    )
    mimic = regressor.mimic
    if mimic is not None:
        period.set_mimic(mimic.free, mimic.Q, mimic.c, mimic.G)
    if any(kind == "composite" for kind, _, _ in segments):
        prediction = controller.prediction
        if prediction is None or prediction.regressor is not regressor:
            return None, "the composite law's filters are not the controller's own"
        period.set_prediction(prediction.bandwidth)
    for kind, start, data in segments:
        if kind == "fixed":
            period.add_fixed(start, data)
        elif kind == "gradient":
            period.add_gradient(start, data)
        elif kind == "composite":
            period.add_composite(start, *data)
        elif kind == "natural":
            period.add_natural(start, *data)
        elif kind == "mirror":
            size, parts = data
            period.add_mirror(start, size)
            for arguments in parts:
                period.add_mirror_part(*arguments)
        else:
            period.add_exponential(start, *data)
    for kind, arguments in modifiers:
        getattr(period, f"add_{kind}")(*arguments)
    assert period.covered()
    return period, None


def write_back(law: EstimationLaw, period: Any) -> None:
    """Put the compiled period's state (theta, z = -g s / (2c) of exponential elements, the
    barrier parts' estimates and dual states, the composite laws' P, W and prediction
    error, the natural laws' factors) into the Python law, so that it reads as if it had
    run every period itself.
    """
    gains = list(period.composite_gains())
    observed = period.prediction_state() if gains else None
    state = _State(period.estimate(), period.exponential_state(), period.mirror_state())
    state.gains, state.factors = iter(gains), iter(period.natural_factors())
    if observed is not None:
        state.W, state.error = observed[0], observed[-1]
    _write_back(law, state, slice(0, state.theta.size))


class _State:
    """The compiled period's state, read once: the parts' estimates with how many the laws
    used, the composite laws' P and the natural laws' factors in theta's order.
    """

    def __init__(self, theta: np.ndarray, z: np.ndarray, mirror: np.ndarray):
        self.theta, self.z, self.mirror, self.mirror_used = theta, z, mirror, 0
        self.gains: Iterator[np.ndarray] = iter(())
        self.factors: Iterator[np.ndarray] = iter(())
        self.W: np.ndarray | None = None
        self.error: np.ndarray | None = None


def _write_back(law: EstimationLaw, state: _State, part: slice) -> None:
    """:func:`write_back` into ``law``, which runs on ``part`` of theta."""
    if type(law) is StackedLaw:
        for sub, own in zip(law.laws, law.slices, strict=True):
            _write_back(sub, state, slice(part.start + own.start, part.start + own.stop))
    elif isinstance(law, Modifier):
        _write_back(law.base, state, part)
    elif isinstance(law, ExponentialLaw):
        law._z = np.array(state.z[part], dtype=float)
    elif type(law) is CompositeLaw:
        law.gain = np.array(next(state.gains), dtype=float)
        if state.W is not None and state.error is not None:
            law._W, law._error = state.W[:, part].copy(), np.array(state.error, dtype=float)
    elif type(law) is NaturalLaw:
        law._factor = np.array(next(state.factors), dtype=float).reshape(-1, 4, 4)
    for barrier in _mirror_parts(law) or ():
        size, used = barrier.estimate.size, state.mirror_used
        part_state = np.array(state.mirror[used : used + _mirror_size(barrier)], dtype=float)
        barrier._publish(part_state[:size])
        barrier._dual.set_state(part_state[size:])
        state.mirror_used += part_state.size
    law._publish(np.array(state.theta[part], dtype=float))


def restore(period: Any, law: EstimationLaw, time: float) -> None:
    """Put ``law``'s state and ``time`` [s] into the compiled period: what
    :func:`write_back` puts into the law, read back out (the filters apart:
    :func:`restore_prediction`).
    """
    estimate = np.array(law.estimate)
    z, mirror = np.zeros(estimate.size), list[np.ndarray]()
    gains, factors = list[np.ndarray](), list[np.ndarray]()
    _read_state(law, z, mirror, gains, factors)
    period.restore(estimate, z, np.concatenate([np.zeros(0), *mirror]), time)
    if gains:
        period.restore_composite_gains(gains)
    if factors:
        period.restore_natural_factors(factors)


def _read_state(
    law: EstimationLaw,
    z: np.ndarray,
    mirror: list[np.ndarray],
    gains: list[np.ndarray],
    factors: list[np.ndarray],
) -> None:
    """The z (in place, 0 where not exponential) of ``law``'s exponential elements, its
    barrier parts' states (estimate, then dual state) appended to ``mirror``, its composite
    laws' P to ``gains`` and its natural laws' factors (4 nb, 4) to ``factors``, in the
    period's order.
    """
    if type(law) is StackedLaw:
        for sub, part in zip(law.laws, law.slices, strict=True):
            _read_state(sub, z[part], mirror, gains, factors)
    elif isinstance(law, Modifier):
        _read_state(law.base, z, mirror, gains, factors)
    elif isinstance(law, ExponentialLaw):
        z[:] = law._z
    elif type(law) is CompositeLaw:
        gains.append(np.array(law.gain, dtype=float))
    elif type(law) is NaturalLaw:
        factors.append(np.array(law._factor, dtype=float).reshape(-1, 4))
    mirror += [
        np.concatenate((part.estimate, part._dual.state())) for part in _mirror_parts(law) or ()
    ]


def write_back_prediction(prediction: FilteredRegressor, period: Any) -> np.ndarray:
    """Put the compiled filters' state into ``prediction``; the torque of the last period
    (nv,) [N m], which the next period's filters take.
    """
    W, torque, A, B, previous, last_torque, alpha_dt, alpha, _ = period.prediction_state()
    prediction.W, prediction.torque = W, torque
    prediction._previous = (A, B) if previous else None
    prediction._alpha = (alpha_dt, alpha)
    return last_torque


def restore_prediction(period: Any, prediction: FilteredRegressor, torque: np.ndarray) -> None:
    """Put ``prediction``'s state and the last period's ``torque`` into the compiled filters."""
    previous = prediction._previous
    A, B = previous if previous is not None else (np.zeros((0, 0)), np.zeros((0, 0)))
    period.set_prediction_state(
        prediction.W, prediction.torque, A, B, previous is not None, torque, *prediction._alpha
    )


def make_rk4(
    robots: list[Robot],
    viscous: np.ndarray,
    coulomb: np.ndarray,
    sign_width: float | None,
    amplitude: float,
    frequency: float,
) -> tuple[Any | None, str | None]:
    """The compiled RK4 period of a :class:`~pinadapt.sim.plant.Plant` (the robot of each
    payload stage, its friction and sine disturbance), or None and the reason.
    """
    module = load()
    if module is None:
        return None, _reason
    rk4 = module.Rk4Plant(
        [robot.model for robot in robots],
        viscous,
        coulomb,
        0.0 if sign_width is None else sign_width,
        amplitude,
        frequency,
    )
    mimic = robots[0].mimic
    if mimic is not None:
        free = [robot.mimic.free for robot in robots if robot.mimic is not None]
        rk4.set_mimic(free, mimic.Q, mimic.c, mimic.G)
    return rk4, None
