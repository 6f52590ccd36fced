"""How closely the compiled period and plant reproduce the Python ones, in N m.

For each robot and law: the largest absolute torque difference over random states (three
periods each from the initial estimates), over a replay of the Python closed loop's 3000
states (the two controllers fed the same states: no feedback), and over the closed loops
themselves (3 s of the default scenario) with the controller, the plant or both compiled,
with the largest torque and the largest velocity difference of the loops.

    .venv/bin/python benchmarks/agreement.py [robot,robot,...]     # about a minute
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

import pinadapt
from pinadapt.controller import AdaptiveController
from pinadapt.sim.closed_loop import simulate
from pinadapt.studies.scenario import Scenario, build_controllers, build_scenario

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from helpers import random_state  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench  # noqa: E402

ROBOTS = ["two_link", "ur5", "panda", "double_pendulum_continuous", "talos_arm"]
LAWS = ["exponential", "slotine-li"]
DURATION = 3.0


def random_states(robot, law: str, rng: np.random.Generator) -> float:
    """Largest |tau_compiled - tau_python| [N m] over 30 random states, 3 periods each."""
    nv = robot.nv
    A = rng.standard_normal((nv, nv))
    gains = dict(K=10.0 * (A @ A.T / nv + np.eye(nv)), Lambda=rng.uniform(1, 5, nv))
    fast = AdaptiveController(robot, law, compiled=True, **gains)
    slow = AdaptiveController(robot, law, compiled=False, **gains)
    worst = 0.0
    for _ in range(30):
        fast.reset()
        slow.reset()
        q, dq, _, _ = random_state(robot, rng)
        q_des = robot.integrate(q, 0.1 * rng.standard_normal(nv))
        dq_des, ddq_des = 0.3 * rng.standard_normal((2, nv))
        for _ in range(3):
            state = (q, 0.3 * dq, q_des, dq_des, ddq_des, 1e-3)
            worst = max(worst, np.abs(fast.step(*state) - slow.step(*state)).max())
    return worst


def closed_loop(robot, law: str, controller_compiled: bool, plant_compiled: bool):
    """The default scenario's closed loop with each part compiled or not: its Result."""
    parts = build_scenario(robot, Scenario(duration=DURATION))
    plant = parts.plant
    if not plant_compiled:
        plant._rk4_compiled = None  # the Python RK4
    elif plant._rk4_compiled is None:
        raise RuntimeError("the compiled plant is not available")
    controller = build_controllers([law], parts, compiled=controller_compiled)[law]
    return simulate(plant, controller, parts.trajectory, DURATION, 1e-3, parts.noise)


def replay(robot, law: str, result) -> float:
    """Largest torque difference of the two controllers fed the states of ``result``."""
    parts = build_scenario(robot, Scenario(duration=DURATION))
    fast, slow = (build_controllers([law], parts, compiled=c)[law] for c in (True, False))
    ddq_des = parts.trajectory.sample(result.t)[2]
    worst = 0.0
    for state in zip(result.q, result.dq, result.q_des, result.dq_des, ddq_des, strict=True):
        tau = fast.step_unchecked(*state, 1e-3) - slow.step_unchecked(*state, 1e-3)
        worst = max(worst, np.abs(tau).max())
    return worst


def main() -> None:
    warnings.simplefilter("ignore")
    robots = sys.argv[1].split(",") if len(sys.argv) > 1 else ROBOTS
    rng = np.random.default_rng(1)
    print(
        "robot, law: random states | replay of 3000 states | closed loop with compiled "
        "controller+plant / controller / plant [N m] (largest |tau|, largest |d dq|)"
    )
    for name in robots:
        robot = bench.independent_joints(pinadapt.load_robot(name))
        for law in LAWS:
            python = closed_loop(robot, law, False, False)
            loops = [closed_loop(robot, law, *parts) for parts in ((1, 1), (1, 0), (0, 1))]
            tau = [np.abs(r.tau - python.tau).max() for r in loops]
            speed = max(np.abs(r.dq - python.dq).max() for r in loops)
            print(
                f"{name}, {law}: {random_states(robot, law, rng):.2g} | "
                f"{replay(robot, law, python):.2g} | "
                f"{tau[0]:.3g} / {tau[1]:.3g} / {tau[2]:.3g} "
                f"({np.abs(python.tau).max():.1f} N m, {speed:.2g} rad/s)",
                flush=True,
            )


if __name__ == "__main__":
    main()
