"""Logs with a known truth, written the way a real robot writes them.

The true robot follows a motion exactly; at each logged instant its position, velocity
and joint torque (rigid body, Pinocchio's RNEA, plus friction) are measured with noise.
The instants are irregular as a real controller's: steps of 0.7 to 1.3 ms, one in twenty
up to 9 ms, and a few samples logged twice (the same values under a new stamp). Torques
are sampled at their instant, not held over a period.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..logs import RobotLog
from ..model.robot import Robot
from ..sim.trajectory import Trajectory


@dataclass(frozen=True)
class LogNoise:
    """Measurement noise of a simulated log: uniform on q [rad or m] and dq [rad/s or m/s]
    (the robot matrix's), Gaussian on the torque (standard deviation [N m or N]).
    """

    position: float = 1e-4
    velocity: float = 1e-3
    torque: float = 0.05


def jittered_times(duration: float, rng: np.random.Generator, nominal: float = 1e-3) -> np.ndarray:
    """Times from 0 to ``duration`` [s] with steps of 0.7 to 1.3 ``nominal`` and, one step in
    twenty, 1.3 to 9 ``nominal``.
    """
    count = int(duration / nominal * 1.2) + 10
    steps = rng.uniform(0.7, 1.3, count) * nominal
    long = rng.random(count) < 0.05
    steps[long] = rng.uniform(1.3, 9.0, long.sum()) * nominal
    t = np.concatenate(([0.0], np.cumsum(steps)))
    return t[t <= duration]


def simulated_log(
    truth: Robot,
    motion: Trajectory,
    duration: float,
    friction: Callable[[np.ndarray], np.ndarray] | None = None,
    noise: LogNoise = LogNoise(),
    seed: int = 0,
    velocities: bool = True,
    repeated: float = 0.01,
) -> RobotLog:
    """A log of ``truth`` following ``motion`` (a trajectory of ``truth``'s joints) for
    ``duration`` [s].

    Args:
        friction: the friction torque (n, nv) of velocities (n, nv), added to the rigid
            body's; default none.
        noise: the measurement noise.
        velocities: whether the log holds dq.
        repeated: fraction of samples logged a second time under the next stamp.

    """
    rng = np.random.default_rng(seed)
    t = jittered_times(duration, rng)
    q, dq, ddq = motion.sample(t)
    model, data = truth.model, truth.model.createData()
    if truth.mimic is None:
        tau = np.array([pin.rnea(model, data, *s) for s in zip(q, dq, ddq, strict=True)])
    else:
        mimic = truth.mimic
        free, free_data = mimic.free, mimic.free.createData()
        tau = np.array(
            [
                mimic.G.T
                @ pin.rnea(
                    free, free_data, mimic.configuration(a), mimic.velocity(b), mimic.velocity(c)
                )
                for a, b, c in zip(q, dq, ddq, strict=True)
            ]
        )
    if friction is not None:
        tau = tau + friction(dq)
    angles = truth.angles(q)
    angles = angles + rng.uniform(-noise.position, noise.position, angles.shape)
    measured_dq = dq + rng.uniform(-noise.velocity, noise.velocity, dq.shape)
    tau = tau + rng.normal(0.0, noise.torque, tau.shape)
    again = np.flatnonzero(rng.random(len(t) - 1) < repeated)  # sample k logged at k + 1
    for k in again:
        angles[k + 1], measured_dq[k + 1], tau[k + 1] = angles[k], measured_dq[k], tau[k]
    return RobotLog(
        t,
        angles,
        tau,
        tuple(truth.joint_names),
        measured_dq if velocities else None,
        {},
        f"<simulated log of {truth.name}>",
    )


def sigmoid_friction(phi1, phi2, phi3) -> Callable[[np.ndarray], np.ndarray]:
    """Friction per joint of the form identified on a Franka Panda by Gaz et al. (RA-L 2019):
    phi1 / (1 + exp(-phi2 (dq + phi3))) - phi1 / (1 + exp(-phi2 phi3)); each argument (nv,).
    """
    phi1, phi2, phi3 = (np.asarray(p, dtype=float) for p in (phi1, phi2, phi3))

    def torque(dq: np.ndarray) -> np.ndarray:
        return phi1 / (1 + np.exp(-phi2 * (dq + phi3))) - phi1 / (1 + np.exp(-phi2 * phi3))

    return torque
