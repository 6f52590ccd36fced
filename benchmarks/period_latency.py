"""The control period's latency, as a robot's loop sees it: the distribution of the time of
one ``controller.step_unchecked`` over 10^5 periods (p50, p99, p99.9, max), compiled and
Python, on UR5 and Panda, the process on one core with one BLAS thread and the garbage
collector off; and what one compiled period allocates (tracemalloc over 10^4 periods).

    python benchmarks/period_latency.py [--periods 100000]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import gc
import time
import tracemalloc

import numpy as np

import pinadapt


def states(robot, count, rng):
    """Inputs near a tracking loop's: the desired motion within 1e-3 of the measured one,
    so that the estimates move as slowly as in a run."""
    out = []
    for _ in range(count):
        q = robot.integrate(robot.q0, rng.uniform(-0.3, 0.3, robot.nv))
        q_des = robot.integrate(q, rng.uniform(-1e-3, 1e-3, robot.nv))
        dq = rng.standard_normal(robot.nv) * 0.3
        dq_des = dq + rng.uniform(-1e-3, 1e-3, robot.nv)
        out.append((q, dq, q_des, dq_des, rng.standard_normal(robot.nv)))
    return out


def latency(controller, inputs, periods):
    times = np.empty(periods)
    step = controller.step_unchecked
    n = len(inputs)
    gc.disable()
    try:
        for k in range(periods):
            if k % 10_000 == 0:
                controller.reset()  # outside the timed call: a long run's estimates stay bounded
            q, dq, q_des, dq_des, ddq_des = inputs[k % n]
            start = time.perf_counter_ns()
            step(q, dq, q_des, dq_des, ddq_des, 1e-3)
            times[k] = time.perf_counter_ns() - start
    finally:
        gc.enable()
    return times * 1e-3  # us


def allocations(controller, inputs, periods=10_000):
    """Bytes still held after ``periods`` periods (a leak), and the most held at once during
    them above the start (what one period allocates and frees: its torque array).
    """
    step = controller.step_unchecked
    for k in range(100):
        step(*inputs[k % len(inputs)], 1e-3)
    tracemalloc.start()
    start = tracemalloc.get_traced_memory()[0]
    for k in range(periods):
        step(*inputs[k % len(inputs)], 1e-3)
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return current - start, peak - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, default=100_000)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[-1]})
    rng = np.random.default_rng(0)
    print(f"{args.periods} periods each; times in microseconds")
    print("| robot | law | period | p50 | p99 | p99.9 | max |")
    print("|---|---|---|---|---|---|---|")
    for name in ("ur5", "panda"):
        robot = pinadapt.load_robot(name)
        inputs = states(robot, 256, rng)
        for law in ("slotine-li", "exponential", "barrier-natural"):
            for compiled in (True, False):
                try:
                    controller = pinadapt.AdaptiveController(robot, law, compiled=compiled)
                except pinadapt.errors.CompiledUnavailableError as err:
                    print(f"| {name} | {law} | compiled | n/a: {err.reason} | | | |")
                    continue
                latency(controller, inputs, 2000)  # warm-up
                t = latency(controller, inputs, args.periods)
                p50, p99, p999 = np.percentile(t, [50, 99, 99.9])
                kind = "compiled" if controller.compiled else "Python"
                print(
                    f"| {name} | {law} | {kind} | {p50:.1f} | {p99:.1f} | {p999:.1f} | "
                    f"{t.max():.0f} |"
                )
                if controller.compiled and law == "exponential":
                    held, peak = allocations(controller, inputs)
                    print(
                        f"|  | after 10^4 compiled periods: {held} bytes held, at most {peak} "
                        "at once | | | | | |"
                    )


if __name__ == "__main__":
    main()
