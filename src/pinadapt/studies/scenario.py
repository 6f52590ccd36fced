"""A default tracking scenario for any robot: what ``pinadapt run`` simulates.

From the robot's home pose, a smooth excitation (or a quintic move), a payload joins the
last revolute link part-way, friction acts on every joint, and the controller may start
from wrong parameters (the true robot's inertia scaled). The gain K and the friction scale
with the robot's inertia at the home pose (K = 100 M(q0), so M^-1 K = 100/s there), so the
same defaults suit a 2-link arm and a 7-DOF one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from ..controller import AdaptiveController
from ..errors import InputError
from ..laws import EstimationLaw
from ..model.friction import JointFriction
from ..model.robot import Robot
from ..sim.closed_loop import MeasurementNoise, simulate
from ..sim.perturbations import Payload
from ..sim.plant import PLANTS, Plant, make_plant
from ..sim.result import Result
from ..sim.trajectory import SineExcitation, Trajectory, quintic
from ..validation import gain_matrix, gain_to_json, per_joint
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
    trajectory: str = setting("excitation", "desired motion", choices=("excitation", "quintic"))
    amplitude: float = setting(
        0.5, "excursion per joint (excitation peak, quintic move)", "rad or m"
    )
    frequency: float = setting(0.25, "excitation base frequency", "Hz")
    K_bandwidth: float = setting(100.0, "K = K_bandwidth * M(q0) when K is not given", "1/s")
    K: object = setting(
        None, "gain K on sigma (default K_bandwidth M(q0))", "N m s/rad", vector=True
    )
    Lambda: object = setting(20.0, "sliding-surface gain Lambda", "1/s", vector=True)
    payload_mass: float | None = setting(None, "payload (default 20 % of the robot's mass)", "kg")
    payload_time: float | None = setting(None, "when the payload joins (default duration / 3)", "s")
    payload_link: str | None = setting(
        None, "link or frame of the payload (default the last revolute link)"
    )
    friction: str = setting("scaled", "the plant's true friction", choices=("scaled", "urdf"))
    viscous: object = setting(
        None, "true viscous Fv, overrides --friction", "N m s/rad", vector=True
    )
    coulomb: object = setting(None, "true Coulomb Fc, overrides --friction", "N m", vector=True)
    mass_scale: float = setting(1.0, "true inertias = the model's times this (mismatch)")
    friction_scale: float = setting(1.0, "true friction times this")
    noise_position: float = setting(0.0, "uniform measurement noise on q", "rad or m")
    noise_velocity: float = setting(0.0, "uniform measurement noise on dq", "rad/s or m/s")
    seed: int = setting(0, "noise seed")
    torque_limit: str | None = setting(None, "clip torques to the URDF efforts", choices=("urdf",))
    plant: str = setting(
        "pinocchio", "the simulating engine (mujoco: extra mujoco)", choices=PLANTS
    )


@dataclass
class ScenarioParts:
    """A scenario made concrete for one robot: the parts :func:`pinadapt.simulate` needs,
    plus what every default became (``settings``, JSON-ready).
    """

    plant: Plant
    trajectory: Trajectory
    K: np.ndarray
    Lambda: np.ndarray
    noise: MeasurementNoise | None
    settings: dict


def build_scenario(robot: Robot, scenario: Scenario) -> ScenarioParts:
    """Derive every default of ``scenario`` for ``robot`` and build plant and trajectory."""
    nv = robot.nv
    mass_matrix = robot.mass_matrix(robot.q0)
    inertia = np.diag(mass_matrix)
    K = gain_matrix(
        scenario.K_bandwidth * mass_matrix if scenario.K is None else scenario.K, nv, "K"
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
    link = scenario.payload_link or robot.last_revolute_link()
    payloads = [Payload(payload_time, mass, link)] if mass > 0 else []
    true_robot = (
        robot if scenario.mass_scale == 1.0 else robot.with_scaled_inertia(scenario.mass_scale)
    )
    plant = make_plant(
        scenario.plant,
        true_robot,
        friction=friction,
        payloads=payloads,
        torque_limit=scenario.torque_limit,
    )
    trajectory = _trajectory(robot, scenario)
    noise = None
    if scenario.noise_position > 0 or scenario.noise_velocity > 0:
        noise = MeasurementNoise(scenario.noise_position, scenario.noise_velocity, scenario.seed)
    settings = asdict(scenario) | {
        "K": gain_to_json(K),
        "Lambda": gain_to_json(Lambda),
        "payload_mass": mass,
        "payload_time": payload_time,
        "payload_link": link if mass > 0 else None,
        "viscous": friction.viscous.tolist(),
        "coulomb": friction.coulomb.tolist(),
        "friction": scenario.friction,
        "robot": robot.name,
    }
    return ScenarioParts(plant, trajectory, K, Lambda, noise, settings)


def _trajectory(robot: Robot, scenario: Scenario) -> Trajectory:
    if scenario.trajectory == "excitation":
        return SineExcitation(robot.q0, robot, scenario.amplitude, scenario.frequency)
    if scenario.trajectory == "quintic":
        goal = robot.integrate(robot.q0, np.full(robot.nv, scenario.amplitude))
        return quintic(robot.q0, goal, scenario.duration, robot=robot)
    raise InputError(f"trajectory must be 'excitation' or 'quintic', got {scenario.trajectory!r}")


def simulate_scenario(
    robot: Robot,
    laws: Sequence[str | EstimationLaw] | Mapping[str, str | EstimationLaw],
    scenario: Scenario | None = None,
    **controller_options,
) -> tuple[dict[str, Result], dict]:
    """Simulate ``scenario`` once per law on the same plant.

    Args:
        laws: law names or objects (labelled by their names, which must differ), or a
            mapping {label: law}.
        controller_options: passed on to :class:`~pinadapt.controller.AdaptiveController`.

    Returns:
        ({label: Result}, settings) where settings says what every default became.

    """
    scenario = scenario or Scenario()
    setup = build_scenario(robot, scenario)
    controllers = {}
    for label, law in laws.items() if isinstance(laws, Mapping) else ((None, law) for law in laws):
        controller = AdaptiveController(
            robot, law, K=setup.K, Lambda=setup.Lambda, **controller_options
        )
        label = controller.law_name if label is None else label
        if label in controllers:
            raise InputError(f"the laws of a run must differ in name, {label!r} is given twice")
        controllers[label] = controller
    results = {
        label: simulate(
            setup.plant, controller, setup.trajectory, scenario.duration, scenario.dt, setup.noise
        )
        for label, controller in controllers.items()
    }
    return results, setup.settings
