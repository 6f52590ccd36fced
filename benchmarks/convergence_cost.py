"""What the convergence diagnostics of a run cost against the run itself.

For each robot: the default scenario (5 s, law exponential, the compiled period when it is
built), the wall time of ``simulate`` and of ``run_convergence`` on its Result (median of
three, one BLAS thread), and the base parameters' QR (once per robot).

    python benchmarks/convergence_cost.py [robot ...]     # default: two_link ur5 panda
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import pinadapt  # noqa: E402
from pinadapt.sim.closed_loop import simulate  # noqa: E402
from pinadapt.sim.convergence import run_convergence  # noqa: E402
from pinadapt.studies.scenario import Scenario, build_controllers, build_scenario  # noqa: E402


def main(names: list[str]) -> None:
    """Print one line per robot."""
    warnings.simplefilter("ignore")
    print("robot      compiled  run [s]  diagnostics [s]  base QR [s]")
    for name in names:
        robot = pinadapt.load_robot(name)
        start = time.perf_counter()
        robot.base_parameters()
        qr = time.perf_counter() - start
        scenario = Scenario()
        parts = build_scenario(robot, scenario)
        controller = next(iter(build_controllers(["exponential"], parts).values()))
        runs, diagnostics = [], []
        for _ in range(3):
            start = time.perf_counter()
            result = simulate(
                parts.plant, controller, parts.trajectory, scenario.duration, scenario.dt
            )
            runs.append(time.perf_counter() - start)
            start = time.perf_counter()
            run_convergence(result, parts.plant, controller)
            diagnostics.append(time.perf_counter() - start)
        print(
            f"{name:<10} {controller.compiled!s:<9} {statistics.median(runs):7.3f}  "
            f"{statistics.median(diagnostics):15.3f}  {qr:11.3f}"
        )


if __name__ == "__main__":
    main(sys.argv[1:] or ["two_link", "ur5", "panda"])
