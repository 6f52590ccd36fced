#!/usr/bin/env python
"""Where the time of one Python checked ``ctrl.step`` goes, block by block.

Runs the blocks of :meth:`pinadapt.AdaptiveController._python_step` (the Python period with a
constant K and the two-call regressor, as in ``benchmarks/bench.py``) with a clock reading
between blocks, and the three-call floor in the same loop, over 64 random states cycled
20 000 times; prints each block in µs (less the clock's own cost) and as a multiple of the
floor. The Python frames around the blocks (step, the context run, the law's method calls)
are not in any block: the sum of the blocks is less than the bench's ``step`` figure.

    taskset -c 1 .venv/bin/python benchmarks/step_blocks.py ur5 exponential
"""

from __future__ import annotations

import math
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import pinadapt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench  # noqa: E402

BLOCKS = (
    "input checks of step (_plain)",
    "e, x = [e, dq_des, ddq_des, dq], y = A x",
    "dq_r onto the diagonal of Yx",
    "regressor: 2 cJTR, difference, copy",
    "sgn(dq_r) onto the diagonal of Yx",
    "tau = Yx theta + K sigma",
    "torque finiteness (a sum)",
    "u = sigma' Yx",
    "law update",
    "estimate finiteness (when the law does not promise it)",
    "floor: 3 cJTR",
)


def main(robot_name: str = "ur5", law: str = "exponential", periods: int = 20000) -> None:
    robot = bench.independent_joints(pinadapt.load_robot(robot_name))
    states = bench.random_states(robot, np.random.default_rng(bench.SEED), bench.N_STATES)
    rows = bench.regressor_inputs(robot, states)
    ctrl = pinadapt.AdaptiveController(
        robot, law, K=bench.K_GAIN, Lambda=bench.LAMBDA_GAIN, compiled=False
    )
    model, data, cjtr, clock = (
        robot.model,
        robot.model.createData(),
        bench.CJTR,
        time.perf_counter_ns,
    )
    total = np.zeros(len(BLOCKS))

    def period(c, q, dq, q_des, dq_des, ddq_des, row):
        t = [clock()]
        c._plain(q, dq, q_des, dq_des, ddq_des, bench.DT)
        t.append(clock())
        np.subtract(q_des, q, c._x_e)
        np.concatenate((dq_des, ddq_des, dq), out=c._x_rest)
        c._A.dot(c._x, c._y)
        t.append(clock())
        np.copyto(c._Yx_dq_r, c._dq_r)
        t.append(clock())
        c._two_call(q, c._u, c._w, c._ddq_r, c._Y)
        t.append(clock())
        np.sign(c._dq_r, c._Yx_sign)
        t.append(clock())
        tau = c._Yx.dot(c._estimator.estimate)
        np.add(tau, c._K_sigma, tau)
        t.append(clock())
        math.isfinite(tau.dot(c._ones_v))
        t.append(clock())
        u = c._sigma.dot(c._Yx)
        t.append(clock())
        c._estimator.update(u, bench.DT)
        t.append(clock())
        if c._checks_estimate:
            math.isfinite(c._estimator.estimate.dot(c._ones))
        t.append(clock())
        cjtr(model, data, row[0], row[1], row[2])
        cjtr(model, data, row[0], row[3], row[1])
        cjtr(model, data, row[0], row[4], row[1])
        t.append(clock())
        total[:] += np.diff(t)

    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(2):  # the first pass warms up
            total[:] = 0.0
            ctrl.reset()
            for i in range(periods):
                period(ctrl, *states[i % len(states)], rows[i % len(rows)])
    start = clock()
    for _ in range(periods):
        clock()
    tick = (clock() - start) / periods
    per = total / periods - tick
    load = (
        " ".join(open("/proc/loadavg").read().split()[:3])
        if os.path.exists("/proc/loadavg")
        else "?"
    )
    print(f"{robot_name}, {law}: per period, over {periods} periods (load average {load})")
    for name, ns in zip(BLOCKS, per, strict=True):
        print(f"  {name:55s} {ns / 1e3:6.2f} µs  {ns / per[-1]:5.2f}x floor")
    blocks = per[:-1].sum()
    print(f"  {'sum of the blocks':55s} {blocks / 1e3:6.2f} µs  {blocks / per[-1]:5.2f}x floor")


if __name__ == "__main__":
    main(*sys.argv[1:3])
