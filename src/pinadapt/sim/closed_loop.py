"""The closed loop: controller and plant exchanging measurements and torques each period."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ..controller import AdaptiveController
from ..errors import InputError, Interrupted, PinadaptError
from ..validation import gain_to_json, noise_amplitude
from ..validation import periods as count_periods
from .consistency import diagnostics
from .plants import PlantProtocol
from .result import DIAGNOSTICS, SERIES, Result
from .trajectory import Trajectory

#: The message of a run stopped by Ctrl-C (its Result's message ends with it).


@dataclass(frozen=True)
class MeasurementNoise:
    """Uniform noise on what the controller measures: q + U(-position, position) [rad or m],
    dq + U(-velocity, velocity) [rad/s], from a seeded generator.
    """

    position: float = 0.0
    velocity: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name in ("position", "velocity"):
            value = noise_amplitude(getattr(self, name), f"noise {name} amplitude")
            object.__setattr__(self, name, value)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer):
            raise InputError(f"noise seed must be a whole number, got {self.seed!r}")
        if self.seed < 0:
            raise InputError(f"noise seed must be >= 0, got {self.seed!r}")


def simulate(
    plant: PlantProtocol,
    controller: AdaptiveController,
    trajectory: Trajectory,
    duration: float,
    dt: float = 1e-3,
    noise: MeasurementNoise | None = None,
    initial_state: tuple | None = None,
    on_start: Callable[[], None] | None = None,
    on_progress: Callable[[float], None] | None = None,
) -> Result:
    """Run the closed loop for ``duration`` [s] with control period ``dt`` [s].

    The plant starts at rest on the trajectory (or at ``initial_state`` = (q, dq)); the
    controller restarts from its initial estimates. Samples are taken at t = 0, dt, ..., T.
    ``on_start()`` is called as the first period starts (everything before is preparation),
    ``on_progress(t)`` [s] every hundredth of the run.
    If a step fails (estimator overflow, plant divergence, Ctrl-C), the Result keeps the
    samples computed so far and says when and why it stopped (``interrupted`` for Ctrl-C).

    Raises:
        InputError: before any work, for a duration or dt that is not positive, a run of
            more than :data:`~pinadapt.validation.MAX_SAMPLES` samples, or a period the plant
            cannot integrate in :data:`~pinadapt.sim.plant.MAX_SUBSTEPS` sub-steps.

    """
    periods = count_periods(duration, dt)
    duration, dt = float(duration), float(dt)
    plant.steps_per_period(dt)  # refuses, before any work, a period it cannot integrate
    robot = controller.robot
    for name, part in (("plant", plant.robot), ("trajectory", trajectory)):
        if (part.nq, part.nv) != (robot.nq, robot.nv):
            raise InputError(
                f"the {name} has (nq, nv) = ({part.nq}, {part.nv}), the controller's robot "
                f"({robot.nq}, {robot.nv})"
            )
    desired = trajectory.sample(dt * np.arange(periods + 1))
    if initial_state is None:
        plant.reset(desired[0][0], desired[1][0])
    elif not isinstance(initial_state, tuple | list) or len(initial_state) != 2:
        raise InputError(f"initial_state must be a pair (q, dq), got {initial_state!r}")
    else:
        plant.reset(*initial_state)
    controller.reset()
    rng = np.random.default_rng(noise.seed) if noise is not None else None

    rows = periods + 1
    nq, nv = robot.nq, robot.nv
    series: dict[str, Any] = {
        "t": dt * np.arange(rows),
        "q": np.empty((rows, nq)),
        "dq": np.empty((rows, nv)),
        "q_des": desired[0],
        "dq_des": desired[1],
        "error": np.empty((rows, nv)),
        "tau": np.empty((rows, nv)),
        "tau_applied": np.empty((rows, nv)),
        "parameter_estimate": np.empty((rows, controller.parameter_estimate.size)),
        "friction_estimate": np.empty((rows, controller.friction_estimate.size)),
    }
    q_out, dq_out, _, _, error_out, tau_out, applied_out, pi_out, beta_out = (
        series[name] for name in SERIES[1:]
    )
    model = robot.model
    limited = plant.torque_limit is not None
    failure: PinadaptError | None = None
    recorded = 0  # samples stored whole: a stop between two statements loses no other
    stride = max(1, rows // 100) if on_progress is not None else rows + 1
    if on_start is not None:
        on_start()
    try:
        for k in range(rows):
            try:
                q, dq = plant.q, plant.dq
                q_des, dq_des, ddq_des = desired[0][k], desired[1][k], desired[2][k]
                pi_out[k] = controller.parameter_estimate  # the estimates this period uses
                beta_out[k] = controller.friction_estimate
                q_meas, dq_meas = (q, dq) if noise is None else _measure(robot, q, dq, noise, rng)
                tau = controller.step_unchecked(q_meas, dq_meas, q_des, dq_des, ddq_des, dt)
            except PinadaptError as err:
                failure = err
                break
            q_out[k], dq_out[k] = q, dq
            error_out[k] = pin.difference(model, q, q_des)
            tau_out[k] = tau
            if limited:
                applied_out[k] = plant.applied_torque(tau)
            recorded = k + 1
            if k % stride == 0 and on_progress is not None:
                on_progress(k * dt)
            if k == periods:
                break
            try:
                plant.advance(tau, dt)
            except PinadaptError as err:
                failure = err
                break
    except KeyboardInterrupt:  # Ctrl-C, SIGTERM or SIGHUP: the samples stored are kept
        failure = Interrupted(time=recorded * dt)
    done = recorded if failure is not None else rows

    if not limited:
        np.copyto(series["tau_applied"], series["tau"])
    info = _describe(plant, controller, duration, dt, noise)
    try:
        series |= diagnostics(controller, pi_out[:done], beta_out[:done])
    except KeyboardInterrupt:  # Ctrl-C after the periods: their samples are kept, without them
        series |= dict.fromkeys(DIAGNOSTICS)
        return _result(series, done, periods, failure, info).stopped_by_ctrl_c()
    return _result(series, done, periods, failure, info)


def _result(series: dict, done: int, periods: int, failure, info: dict) -> Result:
    """The Result of ``done`` samples of ``series``, stopped by ``failure`` (None: completed)."""
    if failure is None:
        return Result(**series, info=info)
    stopped_at = getattr(failure, "time", None)
    stopped_at = float(series["t"][min(done, periods)]) if stopped_at is None else stopped_at
    return Result(
        **{name: array[:done] for name, array in series.items() if name not in DIAGNOSTICS},
        **{name: series[name] for name in DIAGNOSTICS},
        completed=False,
        message=getattr(failure, "reason", str(failure)),
        interrupted=isinstance(failure, Interrupted),
        stopped_at=stopped_at,
        info=info,
    )


def _measure(robot, q, dq, noise: MeasurementNoise, rng):
    """q and dq as a noisy sensor reads them."""
    q_meas = robot.integrate(q, rng.uniform(-noise.position, noise.position, robot.nv))
    return q_meas, dq + rng.uniform(-noise.velocity, noise.velocity, robot.nv)


def _true_parameters(plant: PlantProtocol, controller: AdaptiveController) -> list | None:
    """[[t, parameters...], ...]: the plant's true parameters from each time on (the start,
    then each payload), in the controller's layout; None when the controller's
    parametrisation is not the robot's own (the paper's six parameters).
    """
    robot = plant.robot
    own = controller.robot.dynamics_regressor.parameter_names()
    if list(controller.parameter_names) != list(own):
        return None
    steps = [[0.0, *robot.parameters().tolist()]]
    for payload in sorted(plant.payloads, key=lambda p: p.time):
        robot = robot.with_payload(payload.mass, payload.link, payload.offset)
        steps.append([payload.time, *robot.parameters().tolist()])
    return steps


def _describe(plant: PlantProtocol, controller: AdaptiveController, duration, dt, noise) -> dict:
    return {
        "robot": controller.robot.name,
        "law": controller.law_name,
        "controller": controller.describe(),
        "K": controller.K_schedule.describe()
        if controller.K_schedule is not None
        else gain_to_json(controller.K),
        "Lambda": gain_to_json(controller.Lambda),
        "adapt_friction": controller.adapt_friction,
        "duration": duration,
        "dt": dt,
        "substeps": plant.steps_per_period(dt),
        "joint_names": controller.robot.joint_names,
        "joint_units": controller.robot.joint_units,
        "parameter_names": controller.parameter_names,
        "friction_names": controller.friction_names,
        "true_friction": plant.friction.parameters.tolist(),
        "true_parameters": _true_parameters(plant, controller),
        "payloads": [asdict(p) for p in plant.payloads],
        "noise": asdict(noise) if noise is not None else None,
    }
