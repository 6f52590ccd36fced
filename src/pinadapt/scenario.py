"""A default tracking scenario for any robot: what ``pinadapt run`` simulates.

From the robot's home pose, a smooth excitation (or a quintic move), a payload joins the
last revolute link part-way, friction acts on every joint, and the controller may start
from wrong parameters (the true robot's inertia scaled). The gain K and the friction scale
with the robot's inertia at the home pose (K = 100 M(q0), so M^-1 K = 100/s there), so the
same defaults suit a 2-link arm and a 7-DOF one.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin

from .controller import AdaptiveController
from .errors import InputError
from .friction import JointFriction
from .plant import Payload, Plant
from .result import Result
from .robot import Robot
from .simulate import MeasurementNoise, simulate
from .trajectory import SineExcitation, Trajectory, quintic
from .validation import gain_matrix, gain_to_json, per_joint


@dataclass(frozen=True)
class Scenario:
    """Settings of a run; None means "derived from the robot" (see :func:`build`).

    Attributes:
        duration, dt: [s]. trajectory: ``"excitation"`` or ``"quintic"``.
        amplitude: excursion per joint [rad or m] (excitation peak, quintic displacement).
        frequency: excitation base frequency [Hz].
        K_bandwidth: K = K_bandwidth * M(q0) (a full matrix) [1/s] when K is None.
        K, Lambda: gains (scalar or (nv,)); Lambda default 20 1/s.
        payload_mass: [kg], default 20 % of the robot's mass; 0 for none.
        payload_time: [s], default duration / 3. payload_link: default the last revolute link.
        friction: the plant's true friction: ``"scaled"`` (default) 0.5 M_ii(q0) N m s/rad
            viscous and 1.0 M_ii(q0) N m Coulomb, the same relative size on every robot; or
            ``"urdf"``, the URDF's ``<dynamics damping friction>`` (often far larger than a
            1 kHz loop with these gains can hold on light wrist joints).
        viscous, coulomb: override either (scalar or (nv,)).
        mass_scale: the true robot's inertias are the model's times this (1 = exact model).
        friction_scale: the true friction (viscous and Coulomb) is multiplied by this.
        noise_position, noise_velocity, seed: uniform measurement noise.
        torque_limit: None or ``"urdf"``.

    """

    duration: float = 5.0
    dt: float = 1e-3
    trajectory: str = "excitation"
    amplitude: float = 0.5
    frequency: float = 0.25
    K_bandwidth: float = 100.0
    K: object = None
    Lambda: object = 20.0
    payload_mass: float | None = None
    payload_time: float | None = None
    payload_link: str | None = None
    friction: str = "scaled"
    viscous: object = None
    coulomb: object = None
    mass_scale: float = 1.0
    friction_scale: float = 1.0
    noise_position: float = 0.0
    noise_velocity: float = 0.0
    seed: int = 0
    torque_limit: str | None = None


def last_revolute_link(robot: Robot) -> str:
    """The link moved by the last revolute or continuous joint (in model order)."""
    model = robot.model
    revolute = [
        j
        for j in range(1, model.njoints)
        if not model.joints[j].shortname().startswith("JointModelP")
    ]
    joint = revolute[-1] if revolute else model.njoints - 1
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint == joint:
            return frame.name
    raise InputError(f"{robot.name}: no link is attached to joint {model.names[joint]!r}")


def total_mass(robot: Robot) -> float:
    """Sum of the body masses [kg]."""
    return float(sum(robot.model.inertias[j].mass for j in range(1, robot.model.njoints)))


@dataclass
class Setup:
    """A scenario made concrete: the parts :func:`pinadapt.simulate` needs, plus what was
    chosen (``settings``, JSON-ready).
    """

    plant: Plant
    trajectory: Trajectory
    K: np.ndarray
    Lambda: np.ndarray
    noise: MeasurementNoise | None
    settings: dict


def build(robot: Robot, scenario: Scenario) -> Setup:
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
    mass = 0.2 * total_mass(robot) if scenario.payload_mass is None else scenario.payload_mass
    payload_time = scenario.duration / 3 if scenario.payload_time is None else scenario.payload_time
    link = scenario.payload_link or last_revolute_link(robot)
    payloads = [Payload(payload_time, mass, link)] if mass > 0 else []
    true_robot = (
        robot if scenario.mass_scale == 1.0 else robot.with_scaled_inertia(scenario.mass_scale)
    )
    plant = Plant(
        true_robot, friction=friction, payloads=payloads, torque_limit=scenario.torque_limit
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
    return Setup(plant, trajectory, K, Lambda, noise, settings)


def _trajectory(robot: Robot, scenario: Scenario) -> Trajectory:
    if scenario.trajectory == "excitation":
        return SineExcitation(robot.q0, robot, scenario.amplitude, scenario.frequency)
    if scenario.trajectory == "quintic":
        goal = robot.integrate(robot.q0, np.full(robot.nv, scenario.amplitude))
        return quintic(robot.q0, goal, scenario.duration, robot=robot)
    raise InputError(f"trajectory must be 'excitation' or 'quintic', got {scenario.trajectory!r}")


def run(
    robot: Robot, laws, scenario: Scenario | None = None, **controller_options
) -> tuple[dict[str, Result], dict]:
    """Simulate ``scenario`` once per law (a name or law object each) on the same plant.

    Returns:
        ({law name: Result}, settings) where settings says what every default became.

    """
    scenario = scenario or Scenario()
    setup = build(robot, scenario)
    controllers = [
        AdaptiveController(robot, law, K=setup.K, Lambda=setup.Lambda, **controller_options)
        for law in laws
    ]
    names = [controller.law_name for controller in controllers]
    if len(set(names)) != len(names):
        raise InputError(f"the laws must differ in name, got {names}")
    results = {
        controller.law_name: simulate(
            setup.plant, controller, setup.trajectory, scenario.duration, scenario.dt, setup.noise
        )
        for controller in controllers
    }
    return results, setup.settings
