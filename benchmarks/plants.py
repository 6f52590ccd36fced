"""The default scenario on every plant: Table 5 and a robot matrix, internal plant vs MuJoCo.

    python benchmarks/plants.py [--duration 3] [--robot NAME ...]

Prints one Markdown table: per robot and plant, the sum over joints of the sampled error
norm for each law (or where the run stopped), and the wall time of the three runs.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import pinadapt
from pinadapt.studies.scenario import Scenario, simulate_scenario

ROBOTS = (
    "two_link",
    "ur5",
    "panda",
    "kinova",
    "talos_arm",
    "z1",
    "xarm7",
    "ur10",
    "double_pendulum_continuous",
    "finger_edu",
    "bravo7_no_ee",
    "baxter",
)
LAWS = ("exponential", "slotine-li", "none")


def cell(result) -> str:
    if not result.completed:
        return f"stops at {result.stopped_at:.3g} s"
    return f"{np.sum(result.metrics()['error_norm_sampled']):.3g}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=3.0)
    parser.add_argument("--robot", action="append")
    args = parser.parse_args()
    print("| robot | plant | " + " | ".join(LAWS) + " | wall time [s] |")
    print("|---|---|" + "---|" * (len(LAWS) + 1))
    for name in args.robot or ROBOTS:
        robot = pinadapt.load_robot(name)
        for plant in ("pinocchio", "mujoco"):
            start = time.perf_counter()
            results, _ = simulate_scenario(
                robot, list(LAWS), Scenario(duration=args.duration, plant=plant)
            )
            elapsed = time.perf_counter() - start
            cells = " | ".join(cell(results[law]) for law in LAWS)
            print(f"| {name} | {plant} | {cells} | {elapsed:.1f} |", flush=True)


if __name__ == "__main__":
    main()
