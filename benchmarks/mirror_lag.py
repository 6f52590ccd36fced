"""How far the barrier family's estimate lags the exact mirror step, over a default run.

    python benchmarks/mirror_lag.py [--robots ur5,talos_arm] [--duration 3]

Runs barrier-natural in the default scenario with the Python period and, after every
period of each part, solves the exact mirror step for the part's dual point z to 1e-8 by
damped Newton (``pinadapt.laws.barrier.mirror_step``). Prints per part the lag
||x - x*(z)|| and the exact estimate's motion in that period ||x*(z_k) - x*(z_k-1)||, both in
the Hessian's norm at x*(z) (Dikin radii), their ratio (the lag in periods of motion) and
how many periods computed the Hessian anew.
"""

from __future__ import annotations

import argparse
import math
import warnings

import numpy as np
import scipy.linalg

import pinadapt
from pinadapt.laws import barrier
from pinadapt.studies.scenario import Scenario, simulate_scenario


def measure(robot_name: str, duration: float) -> list[str]:
    """One line per part of barrier-natural on ``robot_name``."""
    records: dict[int, list[tuple[float, float]]] = {}
    kept: dict[int, int] = {}
    exact_before: dict[int, np.ndarray] = {}
    step, keep = barrier.DualMirror.step, barrier.DualMirror._keep

    def counted_keep(self, x):
        kept[id(self)] = kept.get(id(self), 0) + 1
        return keep(self, x)

    def measured_step(self, x, drive, law, first=0):
        out = step(self, x, drive, law, first)
        exact = barrier.mirror_step(out, self.z, self.weights, self.G, law)
        H = barrier.psi_hessian(barrier._inverse_terms(exact), self.weights, self.G)
        H = scipy.linalg.block_diag(*H) if H.ndim == 3 else H
        floor = float(self.weights.min())

        def norm(v):
            return math.sqrt(max(float(v @ H @ v), 0.0) / floor)

        previous = exact_before.get(id(self))
        motion = norm(exact - previous) if previous is not None else math.nan
        exact_before[id(self)] = exact
        records.setdefault(id(self), []).append((norm(out - exact), motion))
        return out

    barrier.DualMirror.step, barrier.DualMirror._keep = measured_step, counted_keep
    try:
        robot = pinadapt.load_robot(robot_name)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            simulate_scenario(
                robot, ["barrier-natural"], Scenario(duration=duration), compiled=False
            )
    finally:
        barrier.DualMirror.step, barrier.DualMirror._keep = step, keep
    lines = []
    for part, (key, values) in zip(("barrier", "natural"), records.items(), strict=True):
        lag, motion = np.array(values[1:]).T
        moving = motion > 0
        ratio = lag[moving] / motion[moving]
        lines.append(
            f"| {robot_name} | {part} | {len(values)} | {kept.get(key, 0)} | "
            f"{np.median(lag):.2e} / {lag.max():.2e} | {np.median(motion):.2e} | "
            f"{np.median(ratio):.3f} / {np.percentile(ratio, 99):.3f} / {ratio.max():.3f} |"
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="ur5,talos_arm")
    parser.add_argument("--duration", type=float, default=3.0)
    args = parser.parse_args()
    print(
        "| robot | part | periods | Hessian computed | lag p50 / max | motion p50 | "
        "lag / motion p50 / p99 / max |"
    )
    print("|---|---|---:|---:|---|---|---|")
    for name in args.robots.split(","):
        for line in measure(name, args.duration):
            print(line)


if __name__ == "__main__":
    main()
