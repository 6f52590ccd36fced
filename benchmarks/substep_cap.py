"""Wall time of one control period at the plant's sub-step cap (MAX_SUBSTEPS RK4 steps).

python benchmarks/substep_cap.py            # two_link, ur5, panda
"""

import sys
import time

import numpy as np

import pinadapt
from pinadapt.model.friction import JointFriction
from pinadapt.sim.plant import MAX_SUBSTEPS


def period_at_cap(name: str, dt: float = 1e-3) -> float:
    robot = pinadapt.load_robot(name)
    plant = pinadapt.Plant(robot, friction=JointFriction(np.zeros(robot.nv), np.zeros(robot.nv)))
    plant.substeps = MAX_SUBSTEPS
    tau = np.zeros(robot.nv)
    start = time.perf_counter()
    for _ in range(5):
        plant.advance(tau, dt)
    return (time.perf_counter() - start) / 5


if __name__ == "__main__":
    for name in sys.argv[1:] or ["two_link", "ur5", "panda"]:
        seconds = period_at_cap(name)
        print(
            f"{name:10s} {MAX_SUBSTEPS} sub-steps: {1e3 * seconds:.1f} ms per period "
            f"({seconds * 1000:.0f} s per simulated second at dt = 1 ms)"
        )
