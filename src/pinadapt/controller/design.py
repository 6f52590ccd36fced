"""A controller whose adaptation gains are designed for the motion it will run.

The laws whose gains are set in each parameter's own unit (``units="own"``, and every
physically consistent law) take a :class:`~pinadapt.laws.AdaptationScaling`: the units,
and the reference gain that puts the worst sampled adaptation margin rho_K of a unit gain
at ``margin`` along a planned motion (:func:`~.margins.design_scaling`). :func:`design`
does that for any motion a user has (a trajectory, or :class:`~.margins.MotionSamples` of
their own q_des(t)); :class:`Designer` shares one design among several laws, as ``pinadapt
run`` and ``pinadapt check`` do; without a motion, :func:`robot_motion` is one made from
the robot alone (its joints swung around q0 inside their limits), which is what an
:class:`~.adaptive.AdaptiveController` that needs a scaling uses when none is given.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..laws import AdaptationScaling, EstimationLaw
from ..model.robot import Robot
from .gains import K_BANDWIDTH, LAMBDA, MARGIN, InertiaScaledGain
from .margins import Margins, Motion, MotionSamples, PlannedPath, design_scaling, sampled_margins

if TYPE_CHECKING:
    from .adaptive import AdaptiveController


@dataclass
class Designer:
    """One robot, gains and planned motion, and the design every law on them shares.

    Attributes:
        factory: the controller class (:class:`~.adaptive.AdaptiveController`).
        robot: the controller's robot; motion: the planned motion; duration, dt [s].
        K: a constant (nv, nv) gain or an :class:`~.gains.InertiaScaledGain`; Lambda.
        margin: the rho_K that unit gains in own units are designed for.
        path: the motion as the margins see it (the robot's regressor, these gains).
        scaling: the designed units and reference gain.
        design_path: the motion the laws' gains are set on, when not ``path`` (the drift
            study runs a poor motion with the default motion's gains).

    """

    factory: Callable[..., AdaptiveController]
    robot: Robot
    motion: Motion
    duration: float
    dt: float
    K: np.ndarray | InertiaScaledGain
    Lambda: np.ndarray | float
    margin: float
    path: PlannedPath
    scaling: AdaptationScaling
    design_path: PlannedPath | None = None

    @classmethod
    def on(
        cls,
        factory: Callable[..., AdaptiveController],
        robot: Robot,
        motion: Motion,
        duration: float,
        dt: float,
        K=None,
        Lambda=None,
        margin: float = MARGIN,
    ) -> Designer:
        """The design for ``motion`` over ``duration`` [s] at period ``dt`` [s]; K and
        Lambda default to :data:`K_BANDWIDTH` M(q) and :data:`LAMBDA`.

        Raises:
            InputError: gains whose margins leave double precision, a motion that excites
                no parameter, a margin outside (0, 1).

        """
        K = InertiaScaledGain(K_BANDWIDTH) if K is None else K
        Lambda = LAMBDA if Lambda is None else Lambda
        designer = factory(robot, "none", K=K, Lambda=Lambda, compiled=False)
        try:  # gains near the largest double overflow the margins' products: say so
            with np.errstate(over="raise", invalid="raise", divide="raise"):
                path = PlannedPath.of(designer, motion, duration)
                scaling = design_scaling(designer, motion, duration, dt, margin, path=path)
        except (np.linalg.LinAlgError, FloatingPointError):
            raise InputError(
                f"the sampled-loop margins of K = {K!r}, Lambda = {Lambda!r} cannot be "
                "computed: a gain this large or this small leaves double precision"
            ) from None
        return cls(factory, robot, motion, duration, dt, K, designer.Lambda, margin, path, scaling)

    def controller(self, law: str | EstimationLaw, **options) -> AdaptiveController:
        """A controller running ``law`` with these gains and scaling (``options`` as
        :class:`~.adaptive.AdaptiveController`'s). Where a law's rho_K is not gamma x the
        design margin by construction (:meth:`~pinadapt.laws.EstimationLaw.design_multiple`)
        its reference gain is rescaled so that it is on the planned motion (rho_K is linear
        in it); a law made of parts designed each on its own (``design_components``, e.g.
        :class:`~pinadapt.laws.BarrierNaturalLaw`) first gets each part's factor.
        """
        options.setdefault("scaling", self.scaling)
        controller = self._build(law, options)
        multiple = controller.estimator.design_multiple()
        if multiple is None or controller.scaling is None or not self.shares_path(controller):
            return controller
        components = controller.estimator.design_components()
        if components is not None:
            # measured only (rho_K), never run: the Python period, whatever the law asks
            measured = options | {"compiled": False}
            factors = [
                self._factor(self._build(component, measured), 1.0) or 1.0
                for component in components
            ]
            law = controller.estimator.designed(factors)
            controller = self._build(law, options)
        factor = self._factor(controller, multiple)
        if factor is None:
            return controller
        scaling = controller.scaling
        assert scaling is not None  # checked above, the same for the designed law
        options = options | {"scaling": replace(scaling, reference=scaling.reference * factor)}
        return self._build(law, options)

    def margins(self, controller: AdaptiveController) -> Margins:
        """rho_K and mu of ``controller`` along the planned motion (the shared path where
        the controller has the robot's regressor and the exact sign, as it was computed).
        """
        path = self.path if self.shares_path(controller) else None
        return sampled_margins(controller, self.motion, self.duration, self.dt, path=path)

    def shares_path(self, controller: AdaptiveController) -> bool:
        """Whether the planned path holds for ``controller`` (built with these gains): the
        robot's own regressor and the exact sign, as the path was computed with.
        """
        return (
            controller.regressor is controller.robot.dynamics_regressor
            and controller.sign_width is None
        )

    def _build(self, law, options: dict) -> AdaptiveController:
        return self.factory(self.robot, law, K=self.K, Lambda=self.Lambda, **options)

    def _factor(self, controller: AdaptiveController, multiple: float) -> float | None:
        """The factor on gamma_ref that puts ``controller``'s rho_K on the design motion at
        ``multiple`` x the design margin; None when it has no rho_K.
        """
        path = self.design_path or self.path
        rho = sampled_margins(controller, self.motion, self.duration, self.dt, path=path).rho_K
        return multiple * self.margin / rho if rho else None


@dataclass
class Design:
    """What :func:`design` returns: the ready controller and its margins on the motion."""

    controller: AdaptiveController
    margins: Margins
    designer: Designer


def design(
    factory: Callable[..., AdaptiveController],
    robot: Robot,
    law: str | EstimationLaw,
    motion: Motion | None = None,
    dt: float = 1e-3,
    *,
    duration: float | None = None,
    K=None,
    Lambda=None,
    margin: float = MARGIN,
    **options,
) -> Design:
    """A controller for ``law`` with adaptation gains designed for ``motion``
    (``pinadapt.design`` is this with the factory :class:`~.adaptive.AdaptiveController`).

    Args:
        factory: the controller class.
        robot: the controller's model.
        law: a registered law's name (``pinadapt laws``) or an EstimationLaw.
        motion: the planned motion: a trajectory, :class:`~.margins.MotionSamples` of the
            user's q_des(t) (duration: its last time), or None for :func:`robot_motion`.
        dt: the control period [s].
        duration: [s] of ``motion`` to design on (needed for a trajectory).
        K, Lambda: the gains (default :data:`K_BANDWIDTH` M(q), :data:`LAMBDA`).
        margin: the worst sampled adaptation margin rho_K unit gains are designed for.
        options: the controller's other keyword arguments.

    Returns:
        :class:`Design`: ``controller``, its ``margins`` (rho_K < 1 and mu < 2 to hold).

    """
    if motion is None:
        motion = robot_motion(robot)
    if duration is None:
        if not isinstance(motion, MotionSamples):
            raise InputError("give the duration [s] of the motion to design the gains on")
        duration = motion.duration
    designer = Designer.on(factory, robot, motion, duration, dt, K, Lambda, margin)
    controller = designer.controller(law, **options)
    return Design(controller, designer.margins(controller), designer)


#: The motion of :func:`robot_motion`: each joint's excursion [rad or m] and frequency [Hz].
ROBOT_MOTION = (0.5, 0.25)


def robot_motion(robot: Robot, duration: float = 8.0, rate: float = 100.0) -> MotionSamples:
    """A motion from the robot alone: each joint swings around q0 as
    a_i sin(2 pi f t + 2 pi i / nv) with ``(a, f)`` = :data:`ROBOT_MOTION`, a_i lowered to
    90 % of the room q0 leaves to the joint's position limits and to its velocity limit,
    sampled at ``rate`` [Hz] for ``duration`` [s].
    """
    nv = robot.nv
    amplitude, frequency = ROBOT_MOTION
    lower, upper = robot.position_limits()
    neutral = robot.q0
    angles = np.zeros(nv)
    model = robot.model
    for j in range(1, model.njoints):
        if model.nqs[j] == 1:
            angles[model.idx_vs[j]] = neutral[model.idx_qs[j]]
    room = np.minimum(upper - angles, angles - lower)
    omega = 2 * np.pi * frequency
    a = np.minimum(amplitude, 0.9 * np.where(np.isfinite(room), room, amplitude))
    a = np.minimum(a, 0.9 * robot.velocity_limit / omega)
    a = np.maximum(a, 0.0)
    t = np.arange(int(duration * rate) + 1) / rate
    phase = 2 * np.pi * np.arange(nv) / nv
    x = a * np.sin(omega * t[:, None] + phase)
    dx = a * omega * np.cos(omega * t[:, None] + phase)
    ddx = -a * omega**2 * np.sin(omega * t[:, None] + phase)
    q = np.array([robot.integrate(neutral, row) for row in x])
    return MotionSamples(t, q, dx, ddx)
