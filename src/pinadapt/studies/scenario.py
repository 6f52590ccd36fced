"""A default tracking scenario for any robot: what ``pinadapt run`` simulates.

From the robot's home pose, a smooth excitation (or a quintic move), a payload joins the
end of the arm (:meth:`~pinadapt.model.robot.Robot.tool_link`) part-way, friction acts on
every joint, and the controller may start from wrong parameters (the true robot's inertia
scaled). The gain K and the friction scale with the robot's inertia at the home pose
(K = 100 M(q0), so M^-1 K = 100/s there), so the same defaults suit a 2-link arm and a
7-DOF one.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from functools import partial

import numpy as np

from ..controller import AdaptiveController, InertiaScaledGain
from ..controller.design import Designer
from ..controller.gains import K_BANDWIDTH, LAMBDA, MARGIN
from ..controller.margins import Margins, PlannedPath
from ..errors import InputError, MarginWarning, SimulationWarning
from ..laws import AdaptationScaling, EstimationLaw
from ..model.friction import JointFriction
from ..model.robot import Robot
from ..sim.closed_loop import MeasurementNoise, simulate
from ..sim.convergence import attach_convergence
from ..sim.limits import Excursion, fit_excursion
from ..sim.perturbations import Payload, SineDisturbance
from ..sim.plants import PLANTS, PlantProtocol, make_plant
from ..sim.result import Result
from ..sim.trajectory import SineExcitation, Trajectory, quintic
from ..validation import (
    check_numbers,
    count,
    gain_matrix,
    gain_to_json,
    noise_amplitude,
    per_joint,
    periods,
    positive_scalar,
)
from .settings import setting


@dataclass(frozen=True)
class Scenario:
    """Settings of a run; None means "derived from the robot" (see :func:`build_scenario`).

    Each field's help and unit are on the field (:func:`~pinadapt.studies.settings.setting`);
    ``pinadapt run`` offers every one as an option and ``pinadapt sweep`` as a grid axis.
    ``friction="scaled"`` gives 0.5 M_ii(q0) N m s/rad viscous and 1.0 M_ii(q0) N m Coulomb,
    the same relative size on every robot; ``"urdf"`` the URDF's ``<dynamics damping
    friction>`` (often far larger than a 1 kHz loop with these gains can hold on light
    wrist joints).
    """

    duration: float = setting(5.0, "simulated time", "s")
    dt: float = setting(1e-3, "control period", "s")
    trajectory: str = setting(
        "excitation", "desired motion", choices=("excitation", "quintic", "fourier")
    )
    amplitude: float = setting(
        0.5, "excursion per joint (excitation peak, quintic move)", "rad or m"
    )
    frequency: float = setting(0.25, "excitation base frequency", "Hz")
    K_bandwidth: float = setting(
        K_BANDWIDTH, "K(q) = K_bandwidth * M(q) when K is not given", "1/s"
    )
    K: object = setting(
        None,
        "constant gain K on sigma",
        "N m s/rad",
        vector=True,
        default_text="K_bandwidth M(q), recomputed every period",
    )
    adaptation_margin: float = setting(
        MARGIN,
        "worst sampled adaptation margin rho_K that unit gains in own units are designed for",
    )
    Lambda: object = setting(LAMBDA, "sliding-surface gain Lambda", "1/s", vector=True)
    payload_mass: float | None = setting(
        None, "payload", "kg", default_text="20 % of the robot's mass"
    )
    payload_time: float | None = setting(
        None, "when the payload joins", "s", default_text="duration / 3"
    )
    payload_link: str | None = setting(
        None, "link or frame of the payload", default_text="the end of the arm, not a finger"
    )
    friction: str = setting("scaled", "the plant's true friction", choices=("scaled", "urdf"))
    viscous: object = setting(
        None, "true viscous Fv", "N m s/rad", vector=True, default_text="from --friction"
    )
    coulomb: object = setting(
        None, "true Coulomb Fc", "N m", vector=True, default_text="from --friction"
    )
    mass_scale: float = setting(1.0, "true inertias = the model's times this (mismatch)")
    friction_scale: float = setting(1.0, "true friction times this")
    noise_position: float = setting(0.0, "uniform measurement noise on q", "rad or m")
    noise_velocity: float = setting(0.0, "uniform measurement noise on dq", "rad/s or m/s")
    seed: int = setting(0, "noise seed")
    disturbance: float = setting(
        0.0, "sine disturbance torque on every joint, times M_ii(q0)", "N m / (kg m^2)"
    )
    disturbance_frequency: float = setting(0.5, "frequency of the disturbance", "Hz")
    torque_limit: str | None = setting(
        None, "clip torques to the URDF efforts", choices=("urdf",), default_text="no limit"
    )
    plant: str = setting(
        "pinocchio", "the simulating engine (mujoco: extra mujoco)", choices=tuple(PLANTS)
    )

    def __post_init__(self):
        check_numbers(
            self,
            positive=("duration", "dt", "frequency", "K_bandwidth", "adaptation_margin"),
            nonnegative=("friction_scale", "noise_position", "noise_velocity"),
            finite=("amplitude",),
            optional_nonnegative=("payload_mass", "payload_time"),
            gains=("K", "Lambda"),
        )
        count(self.seed, "seed", minimum=0)
        noise_amplitude(self.noise_position, "noise_position")
        noise_amplitude(self.noise_velocity, "noise_velocity")
        periods(self.duration, self.dt)
        positive_scalar(self.mass_scale, "mass_scale")


@dataclass
class ScenarioParts:
    """A scenario made concrete for one robot: the parts :func:`pinadapt.simulate` needs,
    plus what every default became (``settings``, JSON-ready).

    Attributes:
        robot: the controller's robot (the one given, less any joint locked for the run).
        K: a constant (nv, nv) gain, or the scheduled :class:`InertiaScaledGain`.
        scaling: each parameter's own unit and the designed reference gain, for the laws
            whose gains are in own units.
        path: the planned motion as the margins see it (the scenario's regressor and gains).
        design_path: the motion the adaptation gains were designed on, when not ``path``
            (the drift study designs on the default motion).

    """

    robot: Robot
    plant: PlantProtocol
    trajectory: Trajectory
    K: np.ndarray | InertiaScaledGain
    Lambda: np.ndarray
    noise: MeasurementNoise | None
    scaling: AdaptationScaling
    path: PlannedPath
    settings: dict
    design_path: PlannedPath | None = None

    def designer(self) -> Designer:
        """The design every law of the run shares (:class:`~pinadapt.controller.Designer`)."""
        settings = self.settings
        return Designer(
            AdaptiveController,
            self.robot,
            self.trajectory,
            settings["duration"],
            settings["dt"],
            self.K,
            self.Lambda,
            settings["adaptation_margin"],
            self.path,
            self.scaling,
            self.design_path,
        )


def build_scenario(robot: Robot, scenario: Scenario) -> ScenarioParts:
    """Derive every default of ``scenario`` for ``robot`` and build plant and trajectory.

    Joints that move no mass (a URDF finger without ``<inertial>``) make M(q) singular: they
    are locked at q0 for the run, with a :class:`~pinadapt.errors.SimulationWarning`, and
    ``parts.robot`` is the robot without them.
    """
    massless = robot.massless_joints()
    locked = massless if len(massless) < robot.model.njoints - 1 else []
    if locked:
        warnings.warn(
            f"{robot.name}: joints {massless} move no mass (M(q0) is singular there): they are "
            "held at q0 for this run",
            SimulationWarning,
            stacklevel=2,
        )
        robot = robot.with_locked_joints(locked)
    nv = robot.nv
    inertia = np.diag(robot.mass_matrix(robot.q0))
    K: np.ndarray | InertiaScaledGain = (
        InertiaScaledGain(scenario.K_bandwidth)
        if scenario.K is None
        else gain_matrix(scenario.K, nv, "K")
    )
    Lambda = gain_matrix(scenario.Lambda, nv, "Lambda")
    if scenario.friction not in ("scaled", "urdf"):
        raise InputError(f"friction must be 'scaled' or 'urdf', got {scenario.friction!r}")
    if scenario.friction == "urdf":
        viscous, coulomb = robot.damping, robot.coulomb_friction
    else:
        viscous, coulomb = 0.5 * inertia, 1.0 * inertia
    viscous = viscous if scenario.viscous is None else per_joint(scenario.viscous, nv, "viscous")
    coulomb = coulomb if scenario.coulomb is None else per_joint(scenario.coulomb, nv, "coulomb")
    scale = scenario.friction_scale
    friction = JointFriction(scale * viscous, scale * coulomb)
    mass = 0.2 * robot.total_mass() if scenario.payload_mass is None else scenario.payload_mass
    payload_time = scenario.duration / 3 if scenario.payload_time is None else scenario.payload_time
    link = scenario.payload_link or robot.tool_link()
    payloads = [Payload(payload_time, mass, link)] if mass > 0 else []
    disturbance = None
    if scenario.disturbance:
        disturbance = SineDisturbance(
            scenario.disturbance * inertia, 2 * np.pi * scenario.disturbance_frequency
        )
    try:
        true_robot = (
            robot if scenario.mass_scale == 1.0 else robot.with_scaled_inertia(scenario.mass_scale)
        )
        plant = make_plant(
            scenario.plant,
            true_robot,
            friction=friction,
            payloads=payloads,
            disturbance=disturbance,
            torque_limit=scenario.torque_limit,
        )
        plant.steps_per_period(scenario.dt)  # a friction too stiff for dt: refused here
    except InputError as err:  # say which settings made the plant (they are not in the API's)
        raise InputError(_with_plant_settings(str(err), scenario)) from None
    trajectory, excursion = _trajectory(robot, scenario)
    designer = Designer.on(
        AdaptiveController,
        robot,
        trajectory,
        scenario.duration,
        scenario.dt,
        K,
        Lambda,
        scenario.adaptation_margin,
    )
    scaling, path = designer.scaling, designer.path
    noise = None
    if scenario.noise_position > 0 or scenario.noise_velocity > 0:
        noise = MeasurementNoise(scenario.noise_position, scenario.noise_velocity, scenario.seed)
    settings = asdict(scenario) | {
        "K": K.describe() if isinstance(K, InertiaScaledGain) else gain_to_json(K),
        "start": trajectory.start.tolist(),
        "excursion": excursion.amplitude.tolist(),
        "limits": list(excursion.notes) or "every joint moves as asked, inside its limits",
        "gain_reference": scaling.reference,
        "lowered_gains": _lowered(robot, scaling),
        "Lambda": gain_to_json(Lambda),
        "payload_mass": mass,
        "payload_time": payload_time,
        "payload_link": link if mass > 0 else None,
        "viscous": friction.viscous.tolist(),
        "coulomb": friction.coulomb.tolist(),
        "friction": scenario.friction,
        "robot": robot.name,
        "locked_joints": locked,
    }
    return ScenarioParts(robot, plant, trajectory, K, Lambda, noise, scaling, path, settings)


def _with_plant_settings(message: str, scenario: Scenario) -> str:
    """``message`` about the plant, followed by the scenario settings that made it."""
    given = [
        f"{name} = {value:g}" if isinstance(value, float) else f"{name} = {value!r}"
        for name, value, default in (
            ("mass_scale", scenario.mass_scale, 1.0),
            ("payload_mass", scenario.payload_mass, None),
            ("friction", scenario.friction, "scaled"),
            ("viscous", scenario.viscous, None),
            ("coulomb", scenario.coulomb, None),
            ("friction_scale", scenario.friction_scale, 1.0),
            ("dt", scenario.dt, 1e-3),
        )
        if value != default
    ]
    return f"{message} (with {', '.join(given)})" if given else message


def _lowered(robot: Robot, scaling: AdaptationScaling) -> dict[str, float]:
    """{parameter name: weight} of the parameters whose own-unit gain the design lowered."""
    if scaling.weights is None:
        return {}
    joints = robot.joint_names
    names = robot.parameter_names() + [f"{j}.Fv" for j in joints] + [f"{j}.Fc" for j in joints]
    return {names[i]: float(w) for i, w in enumerate(scaling.weights) if w < 1.0}


def _trajectory(robot: Robot, scenario: Scenario) -> tuple[Trajectory, Excursion]:
    """The scenario's motion, inside the joint position and velocity limits."""
    if scenario.trajectory == "excitation":
        unit = SineExcitation(robot.q0, robot, 1.0, scenario.frequency)
        fit = fit_excursion(robot, robot.q0, scenario.amplitude, unit.speed_per_amplitude())
        return SineExcitation(fit.start, robot, fit.amplitude, scenario.frequency), fit
    if scenario.trajectory == "quintic":
        peak = np.full(robot.nv, 1.875 / scenario.duration)  # quintic: max speed 15/8 D/T
        fit = fit_excursion(robot, robot.q0, scenario.amplitude, peak)
        goal = robot.integrate(fit.start, fit.amplitude)
        return quintic(fit.start, goal, scenario.duration, robot=robot), fit
    if scenario.trajectory == "fourier":  # optimised for identification (Swevers et al.)
        from .excitation import optimise_excitation

        fourier = optimise_excitation(robot, amplitude=scenario.amplitude).trajectory
        start = fourier.sample([0.0])[0][0]
        note = ("fourier: optimised inside +-amplitude and the limits",)
        return fourier, Excursion(start, fourier.offset, note)
    raise InputError(
        f"trajectory must be 'excitation', 'quintic' or 'fourier', got {scenario.trajectory!r}"
    )


def build_controllers(
    laws: Sequence[str | EstimationLaw] | Mapping[str, str | EstimationLaw],
    parts: ScenarioParts,
    **controller_options,
) -> dict[str, AdaptiveController]:
    """One controller per law with the scenario's gains and scaling, by label.

    Args:
        laws: law names or objects (labelled by their names, which must differ), or a
            mapping {label: law}.
        controller_options: passed on to :class:`~pinadapt.controller.AdaptiveController`.

    """
    designer = parts.designer()
    controllers = {}
    for label, law in laws.items() if isinstance(laws, Mapping) else ((None, law) for law in laws):
        controller = designer.controller(law, **controller_options)
        label = controller.law_name if label is None else label
        if label in controllers:
            raise InputError(f"the laws of a run must differ in name, {label!r} is given twice")
        controllers[label] = controller
    return controllers


def scenario_margins(
    controllers: Mapping[str, AdaptiveController], parts: ScenarioParts, scenario: Scenario
) -> dict[str, Margins]:
    """The sampled-loop margins of each controller along the scenario's planned motion
    (:meth:`~pinadapt.controller.Designer.margins`).
    """
    designer = parts.designer()
    return {label: designer.margins(controller) for label, controller in controllers.items()}


def simulate_scenario(
    robot: Robot,
    laws: Sequence[str | EstimationLaw] | Mapping[str, str | EstimationLaw],
    scenario: Scenario | None = None,
    on_start: Callable[[str], None] | None = None,
    on_progress: Callable[[str, float], None] | None = None,
    **controller_options,
) -> tuple[dict[str, Result], dict]:
    """Simulate ``scenario`` once per law on the same plant; warn
    (:class:`~pinadapt.errors.MarginWarning`) before it starts when a sampled-loop margin is
    exceeded.

    Args:
        laws: see :func:`build_controllers`.
        on_start: called with each law's label as it starts its periods.
        on_progress: called with a law's label and its time t [s], every hundredth of a run.
        controller_options: passed on to :class:`~pinadapt.controller.AdaptiveController`.

    Returns:
        ({label: Result}, settings) where settings says what every default became, and the
        margins of each law (``settings["margins"]``). Each Result has its convergence
        diagnostics (:mod:`pinadapt.sim.convergence`, computed after the run). After Ctrl-C
        the last Result is ``interrupted`` (without diagnostics) and the laws after it are
        not run.

    """
    scenario = scenario or Scenario()
    parts = build_scenario(robot, scenario)
    return simulate_parts(parts, laws, scenario, on_start, on_progress, **controller_options)


def simulate_parts(
    parts: ScenarioParts,
    laws: Sequence[str | EstimationLaw] | Mapping[str, str | EstimationLaw],
    scenario: Scenario,
    on_start: Callable[[str], None] | None = None,
    on_progress: Callable[[str, float], None] | None = None,
    **controller_options,
) -> tuple[dict[str, Result], dict]:
    """Run ``scenario`` made concrete as ``parts`` once per law (warning first where a
    margin is exceeded), as :func:`simulate_scenario` does after :func:`build_scenario`;
    ``on_start(label)`` is called as each law starts its periods, ``on_progress(label, t)``
    every hundredth of its run.
    """
    controllers = build_controllers(laws, parts, **controller_options)
    margins = scenario_margins(controllers, parts, scenario)
    for label, margin in margins.items():
        for line in margin.advice():
            warnings.warn(f"{parts.robot.name}, law {label}: {line}", MarginWarning, stacklevel=2)
    parts.settings["margins"] = {label: margin.to_dict() for label, margin in margins.items()}
    results = {}
    for label, controller in controllers.items():
        results[label] = attach_convergence(
            simulate(
                parts.plant,
                controller,
                parts.trajectory,
                scenario.duration,
                scenario.dt,
                parts.noise,
                on_start=None if on_start is None else partial(on_start, label),
                on_progress=None if on_progress is None else partial(on_progress, label),
            ),
            parts.plant,
            controller,
        )
        if results[label].interrupted:  # Ctrl-C stops every law, not only this one
            break
    return results, parts.settings
