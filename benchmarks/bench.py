#!/usr/bin/env python
"""Speed benchmark of pinadapt: controller period, closed loop, paper case, ``reproduce``.

Run from the repository root (any directory works)::

    python benchmarks/bench.py              # full run, about a minute
    python benchmarks/bench.py --quick      # smoke run, about 10 s
    python benchmarks/bench.py --markdown   # the tables in Markdown (for BENCHMARKS.md)

Every figure is the median over rounds, with the interquartile range (p25-p75) over rounds
in parentheses. Each "floor" is the Pinocchio work a period cannot avoid (the 3
``computeJointTorqueRegressor`` calls of the controller; + 4 ``aba`` per RK4 sub-step for the
closed loop), timed in the same process. Within a round every timed block is cut into
chunks and the chunks of all blocks of one robot alternate (floor, step, floor, step, ...),
so machine noise hits a figure and its floor alike; ratios are taken per round (paired),
then the median.
"""

from __future__ import annotations

import os
import sys

# One thread everywhere, before numpy / pinocchio are imported.
for _var in (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
):
    os.environ[_var] = "1"
os.environ.setdefault("MPLBACKEND", "Agg")

import argparse  # noqa: E402
import contextlib  # noqa: E402
import gc  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

import pinadapt  # noqa: E402

ROBOTS = ("two_link", "ur5", "panda", "talos_arm")
LAWS = ("exponential", "slotine-li", "barrier-natural")
DT = 1e-3
K_GAIN = 10.0
LAMBDA_GAIN = 5.0
N_STATES = 64  # distinct random states cycled through by the per-step loops
CHUNKS = 10  # pieces each timed block of a round is cut into (interleaving granularity)
SEED = 20240611

perf_ns = time.perf_counter_ns
CJTR = pin.computeJointTorqueRegressor
ABA = pin.aba


# ---------------------------------------------------------------------------------------------
# Settings, machine


class Settings:
    def __init__(self, quick: bool, rounds: int | None):
        self.quick = quick
        self.rounds = rounds or (3 if quick else 11)
        self.calls = 400 if quick else 2000  # per-step calls per round and block
        self.periods = 200 if quick else 1000  # closed-loop periods per round (1 ms each)
        self.paper_rounds = rounds or (1 if quick else 7)
        self.reproduce_rounds = 1 if quick else 5


def pin_to_one_cpu(cpu: int | None) -> str:
    """Pin the process (and its children) to one CPU; returns a description."""
    if not hasattr(os, "sched_setaffinity"):
        return "not pinned (no sched_setaffinity)"
    try:
        allowed = sorted(os.sched_getaffinity(0))
        chosen = allowed[-1] if cpu is None else cpu
        os.sched_setaffinity(0, {chosen})
        return f"pinned to CPU {chosen} (of {allowed})"
    except OSError as err:
        return f"not pinned ({err})"


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def git_revision() -> str:
    root = Path(__file__).resolve().parent.parent

    def git(*args):
        return subprocess.run(
            ["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10
        ).stdout.strip()

    try:
        head = git("rev-parse", "--short", "HEAD")
        dirty = git("status", "--porcelain", "--", "src")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if not head:
        return "unknown"
    return head + (" + uncommitted changes in src/" if dirty else "")


def machine_lines(pinning: str, settings: Settings) -> list[str]:
    return [
        f"CPU: {cpu_model()}, {os.cpu_count()} logical cores; {pinning}",
        f"Python {platform.python_version()} ({platform.python_implementation()}), "
        f"numpy {np.__version__}, pinocchio {pin.__version__}, "
        f"pinadapt {getattr(pinadapt, '__version__', '?')} (git {git_revision()})",
        f"{settings.rounds} rounds; per round {settings.calls} calls per controller figure, "
        f"{settings.periods} closed-loop periods of {DT * 1e3:g} ms; "
        "median (p25-p75) over rounds",
    ]


# ---------------------------------------------------------------------------------------------
# Timing helpers


class Block:
    """A timed piece of work cut into chunks: ``run(c)`` does chunk c, ``calls`` in all.

    ``reset`` (optional) is called, untimed, before chunk 0 of every round.
    """

    def __init__(self, run: Callable[[int], object], calls: int, reset=None):
        self.run, self.calls, self.reset = run, calls, reset


def chunks_of(seq: list, chunks: int = CHUNKS) -> list[list]:
    size = -(-len(seq) // chunks)
    return [seq[i : i + size] for i in range(0, len(seq), size)]


def measure(groups: dict[str, dict[str, Block]], rounds: int) -> dict[tuple, list[float]]:
    """Ns per call of every block, one sample per round.

    In a round, the blocks of one group (one robot) alternate chunk by chunk; the block
    order is rotated from round to round. GC is off while a chunk runs (as timeit does).
    """
    samples = {(g, k): [] for g, blocks in groups.items() for k in blocks}
    for r in range(rounds):
        for g, blocks in groups.items():
            keys = list(blocks)
            shift = r % len(keys)
            keys = keys[shift:] + keys[:shift]
            total = dict.fromkeys(keys, 0)
            n_chunks = CHUNKS
            for c in range(n_chunks):
                for k in keys:
                    block = blocks[k]
                    if c == 0 and block.reset is not None:
                        block.reset()
                    enabled = gc.isenabled()
                    gc.disable()
                    start = perf_ns()
                    block.run(c)
                    elapsed = perf_ns() - start
                    if enabled:
                        gc.enable()
                    total[k] += elapsed
            for k in keys:
                samples[g, k].append(total[k] / blocks[k].calls)
    return samples


def warm_up(groups: dict[str, dict[str, Block]]) -> None:
    for blocks in groups.values():
        for block in blocks.values():
            if block.reset is not None:
                block.reset()
            for c in range(CHUNKS):
                block.run(c)


class Stat:
    """Samples of one quantity over rounds: median (p25-p75)."""

    def __init__(self, samples):
        self.samples = [float(s) for s in samples]

    @property
    def median(self) -> float:
        return statistics.median(self.samples)

    def text(self, scale: float = 1.0, digits: int = 1) -> str:
        med = self.median * scale
        if len(self.samples) < 2:
            return f"{med:.{digits}f}"
        lo, _, hi = statistics.quantiles(self.samples, n=4, method="inclusive")
        return f"{med:.{digits}f} ({lo * scale:.{digits}f}-{hi * scale:.{digits}f})"


def ratio(numerator: list[float], denominator: list[float]) -> Stat:
    return Stat([n / d for n, d in zip(numerator, denominator, strict=True)])


def us(samples: list[float] | None) -> str:
    """Ns samples shown in µs."""
    return "n/a" if not samples else Stat(samples).text(1e-3, 1)


def times(numerator: list[float] | None, denominator: list[float] | None) -> str:
    if not numerator or not denominator:
        return "n/a"
    return ratio(numerator, denominator).text(1.0, 2)


# ---------------------------------------------------------------------------------------------
# Inputs


def joint_friction(viscous, coulomb):
    return pinadapt.JointFriction(viscous, coulomb)


def prismatic_mask(robot) -> np.ndarray:
    return np.array([u == "m" for u in robot.joint_units], dtype=bool)


def random_states(robot, rng: np.random.Generator, count: int) -> list[tuple]:
    """(q, dq, q_des, dq_des, ddq_des) near robot.q0: a robot moving and tracking closely."""
    nv = robot.nv
    scale = np.where(prismatic_mask(robot), 0.01, 1.0)  # m instead of rad on prismatic joints
    states = []
    for _ in range(count):
        q = pin.integrate(robot.model, robot.q0, scale * rng.uniform(-0.3, 0.3, nv))
        dq = scale * rng.uniform(-0.5, 0.5, nv)
        q_des = pin.integrate(robot.model, q, scale * rng.uniform(-0.02, 0.02, nv))
        dq_des = dq + scale * rng.uniform(-0.1, 0.1, nv)
        ddq_des = scale * rng.uniform(-2.0, 2.0, nv)
        states.append((q, dq, q_des, dq_des, ddq_des))
    return states


def regressor_inputs(robot, states) -> list[tuple]:
    """Per state: (q, 0, ddq_r, dq + dq_r, dq - dq_r, dq, dq_r), the arguments of the three
    computeJointTorqueRegressor calls of a controller period.
    """
    zero = np.zeros(robot.nv)
    rows = []
    for q, dq, q_des, dq_des, ddq_des in states:
        dq_r = dq_des + LAMBDA_GAIN * pin.difference(robot.model, q, q_des)
        ddq_r = ddq_des + LAMBDA_GAIN * (dq_des - dq)
        rows.append((q, zero, ddq_r, dq + dq_r, dq - dq_r, dq, dq_r))
    return rows


def excitation(robot, periods: int) -> list[tuple]:
    """Desired (q, dq, ddq) per period: x_i(t) = a_i (1 - cos(w_i t)) about q0, from rest."""
    nv = robot.nv
    amplitude = np.where(prismatic_mask(robot), 0.005, 0.2)
    omega = 2 * np.pi * 0.5 * (1.0 + 0.13 * np.arange(nv))
    t = DT * np.arange(periods)[:, None]
    x = amplitude * (1 - np.cos(omega * t))
    q = [pin.integrate(robot.model, robot.q0, row) for row in x]
    dq = list(amplitude * omega * np.sin(omega * t))
    ddq = list(amplitude * omega**2 * np.cos(omega * t))
    return list(zip(q, dq, ddq, strict=True))


def floor_block(model, reg_rows: list[tuple], aba_rows: list[tuple] | None = None, n_aba=0):
    """The floor: 3 CJTR per row (+ n_aba ABA calls on the matching aba_rows (q, v, tau))."""
    data_r, data_a = model.createData(), model.createData()
    reg_chunks = chunks_of(reg_rows)
    if aba_rows is None:

        def run(c):
            for q, zero, ddq_r, v_plus, v_minus, _, _ in reg_chunks[c]:
                CJTR(model, data_r, q, zero, ddq_r)
                CJTR(model, data_r, q, v_plus, zero)
                CJTR(model, data_r, q, v_minus, zero)

        return Block(run, len(reg_rows))
    both = chunks_of(list(zip(reg_rows, aba_rows, strict=True)))
    repeat = range(n_aba)

    def run_with_aba(c):
        for (q, zero, ddq_r, v_plus, v_minus, _, _), (qa, va, tau) in both[c]:
            CJTR(model, data_r, q, zero, ddq_r)
            CJTR(model, data_r, q, v_plus, zero)
            CJTR(model, data_r, q, v_minus, zero)
            for _ in repeat:
                ABA(model, data_a, qa, va, tau)

    return Block(run_with_aba, len(reg_rows))


def two_call_floor_block(model, reg_rows: list[tuple]) -> Block:
    """The two-call floor: the 2 CJTR of the two-call regressor per row, from Python (the
    second on the model without gravity, with zero acceleration).
    """
    data = model.createData()
    coriolis = model.copy()
    coriolis.gravity = pin.Motion.Zero()
    coriolis_data = coriolis.createData()
    rows = [(q, 0.5 * vp, 0.5 * vm, ddq_r, zero) for q, zero, ddq_r, vp, vm, _, _ in reg_rows]
    pieces = chunks_of(rows)

    def run(c):
        for q, v_plus, v_minus, ddq_r, zero in pieces[c]:
            CJTR(model, data, q, v_plus, ddq_r)
            CJTR(coriolis, coriolis_data, q, v_minus, zero)

    return Block(run, len(reg_rows))


def compiled_module():
    """pinadapt's compiled period module, or None (then the compiled columns say n/a)."""
    try:
        from pinadapt import compiled
    except ImportError:  # a pinadapt from before the compiled period
        return None
    return compiled.load()


def cpp_floor_block(model, armature: bool, reg_rows: list[tuple]) -> Block | None:
    """The C++ floor: the two-call regressor alone in C++, one Python call per row."""
    module = compiled_module()
    if module is None:
        return None
    nv = model.nv
    n = 10 * (model.njoints - 1) + (nv if armature else 0) + 2 * nv
    period = module.Period(
        model,
        2,
        armature,
        np.eye(nv),
        0.0,
        np.eye(nv),
        0.0,
        np.zeros(n),
        [str(i) for i in range(n)],
    )
    period.add_fixed(0, n)
    pieces = chunks_of(reg_rows)
    regressor = period.dynamics_regressor  # returns Y: a copy of (nv, 10 bodies) included

    def run(c):
        for q, _, ddq_r, _, _, dq, dq_r in pieces[c]:
            regressor(q, dq, dq_r, ddq_r)

    return Block(run, len(reg_rows))


def on_free_model(robot, reg_rows: list[tuple], aba_rows: list[tuple] | None = None):
    """The floor's model and rows: a robot with mimic joints (Panda's fingers) is timed on
    its model without them, whose regressor and ABA Pinocchio computes (it refuses mimic
    joints), the rows mapped there (q_free = Q q + c, G v).
    """
    mimic = getattr(robot, "mimic", None)
    if mimic is None:
        return robot.model, reg_rows, aba_rows
    Q, c, G = mimic.Q, mimic.c, mimic.G
    zero = np.zeros(G.shape[0])
    reg = [
        (Q @ q + c, zero, G @ a, G @ vp, G @ vm, G @ dq, G @ dq_r)
        for q, _, a, vp, vm, dq, dq_r in reg_rows
    ]
    aba = None if aba_rows is None else [(Q @ q + c, G @ v, G @ t) for q, v, t in aba_rows]
    return mimic.free, reg, aba


def controller(robot, law, compiled: bool, **gains):
    """An AdaptiveController with the compiled or the Python period (None when asked for
    the compiled one and it is not there).
    """
    gains = gains or {"K": K_GAIN, "Lambda": LAMBDA_GAIN}
    if compiled_module() is None:
        return None if compiled else pinadapt.AdaptiveController(robot, law, **gains)
    return pinadapt.AdaptiveController(robot, law, compiled=compiled, **gains)


def aba_block(model, aba_rows: list[tuple], n_aba: int) -> Block:
    data = model.createData()
    pieces = chunks_of(aba_rows)
    repeat = range(n_aba)

    def run(c):
        for q, v, tau in pieces[c]:
            for _ in repeat:
                ABA(model, data, q, v, tau)

    return Block(run, len(aba_rows))


def load_robots(notes: list[str]) -> dict:
    robots = {}
    for name in ROBOTS:
        try:
            robots[name] = pinadapt.load_robot(name)
        except Exception as err:  # noqa: BLE001
            notes.append(f"{name}: cannot load: {err!r}")
    return robots


def independent_joints(robot, notes: list[str] | None = None):
    """The robot with its mimic joints moving on their own (Panda: the 9-joint chain), as
    the runs before the compiled period had a mimic form timed it.
    """
    if getattr(robot, "mimic", None) is None:
        return robot
    if notes is not None:
        notes.append(
            f"{robot.name}: its mimic joints move on their own here ({robot.name} as a chain)"
        )
    model, q0 = robot.uncoupled()
    return pinadapt.Robot(robot.name, model, robot.files, q0)


# ---------------------------------------------------------------------------------------------
# 1. Controller period


def bench_steps(settings: Settings, rng, notes: list[str]) -> list[list[str]]:
    robots = load_robots(notes)
    calls = settings.calls
    groups: dict[str, dict[str, Block]] = {}
    for name, robot in robots.items():
        states = random_states(robot, rng, N_STATES)
        seq = chunks_of([states[i % N_STATES] for i in range(calls)])
        reg = regressor_inputs(robot, states)
        reg_rows = [reg[i % N_STATES] for i in range(calls)]
        model, free_rows, _ = on_free_model(robot, reg_rows)
        blocks = groups[name] = {
            "floor": floor_block(model, free_rows),
            "floor2": two_call_floor_block(model, free_rows),
        }
        cpp_floor = cpp_floor_block(model, robot.dynamics_regressor.with_armature, free_rows)
        if cpp_floor is not None:
            blocks["floor_cpp"] = cpp_floor
        try:
            regressor = robot.dynamics_regressor
            out = np.empty((robot.nv, regressor.n_parameters))
            reg_seq = chunks_of(reg_rows)

            def y_call(c, regressor=regressor, reg_seq=reg_seq, out=out):
                for q, _, ddq_r, _, _, dq, dq_r in reg_seq[c]:
                    regressor(q, dq, dq_r, ddq_r, out=out)

            y_call(0)
            blocks["Y"] = Block(y_call, calls)
        except Exception as err:  # noqa: BLE001
            notes.append(f"{name}: dynamics_regressor(...) not timed: {err!r}")
        for law, path in [(law, path) for law in LAWS for path in PATHS]:
            try:
                ctrl = controller(robot, law, compiled=path == "C++")
            except Exception as err:  # noqa: BLE001
                notes.append(f"{name}/{law}: cannot build the controller: {err!r}")
                continue
            if ctrl is None:
                continue
            for method in ("step", "step_unchecked"):
                fn = getattr(ctrl, method, None)
                if fn is None:
                    notes.append(f"{name}/{law}: no AdaptiveController.{method}")
                    continue

                def run(c, fn=fn, seq=seq):
                    for q, dq, q_des, dq_des, ddq_des in seq[c]:
                        fn(q, dq, q_des, dq_des, ddq_des, DT)

                try:
                    ctrl.reset()
                    run(0)
                except Exception as err:  # noqa: BLE001
                    notes.append(f"{name}/{law}: {method} fails: {err!r}")
                    continue
                blocks[f"{law}/{path}/{method}"] = Block(run, calls, ctrl.reset)
    warm_up(groups)
    samples = measure(groups, settings.rounds)

    rows = []
    for name, robot in robots.items():
        floor = samples.get((name, "floor"))
        for law in LAWS:
            cells = [name, f"{robot.nv}/{robot.n_parameters}", law, us(floor)]
            for other in ("floor2", "floor_cpp", "Y"):
                s = samples.get((name, other))
                cells += [us(s), times(s, floor)]
            for path in PATHS:
                for method in ("step", "step_unchecked"):
                    s = samples.get((name, f"{law}/{path}/{method}"))
                    cells += [us(s), times(s, floor)]
            rows.append(cells)
    notes.append(
        "controller period: floor = 3 computeJointTorqueRegressor calls from Python (the "
        "reference line); 2 cJTR = the two-call regressor's calls from Python; C++ 2 cJTR = "
        "the same two calls in C++, one Python call; dynamics_regressor(...) = "
        "the Python regressor."
    )
    return rows


PATHS = ("Python", "C++")

STEP_HEADER = [
    "robot",
    "nv/p",
    "law",
    "floor: 3 cJTR [µs]",
    "2 cJTR [µs]",
    "×floor",
    "C++ 2 cJTR [µs]",
    "×floor",
    "dynamics_regressor(...) [µs]",
    "×floor",
    "Python step [µs]",
    "×floor",
    "Python step_unchecked [µs]",
    "×floor",
    "C++ step [µs]",
    "×floor",
    "C++ step_unchecked [µs]",
    "×floor",
]


# ---------------------------------------------------------------------------------------------
# 2. Closed loop


def bench_loop(settings: Settings, notes: list[str]) -> list[list[str]]:
    from pinadapt import Plant

    periods = settings.periods
    law = "exponential"
    groups: dict[str, dict[str, Block]] = {}
    sanity = {}
    for name, robot in load_robots(notes).items():
        try:
            try:
                inertia = np.diag(robot.mass_matrix(robot.q0))
            except Exception:  # noqa: BLE001
                inertia = np.ones(robot.nv)

            def make(robot=robot, inertia=inertia, compiled=False):
                friction = joint_friction(0.5 * inertia, 1.0 * inertia)
                try:
                    plant = Plant(robot, friction=friction, compiled=compiled)
                except TypeError:  # a pinadapt from before the compiled plant
                    plant = Plant(robot, friction=friction)
                except pinadapt.PinadaptError:  # asked for the compiled one, not there
                    plant = Plant(robot, friction=friction, compiled=False)
                # K_GAIN on the joint of largest inertia, the same bandwidth K_i / M_ii on the
                # others (a constant K of 10 N m s/rad made talos_arm's light wrist diverge)
                K = np.diag(K_GAIN * inertia / inertia.max())
                return plant, controller(robot, law, compiled=compiled, K=K, Lambda=LAMBDA_GAIN)

            # Separate objects per block: the chunks of the blocks alternate.
            (plant, ctrl), (_, ctrl_b), (plant_c, _) = make(), make(), make()
            (plant_d, ctrl_d), (plant_e, ctrl_e) = make(compiled=True), make(compiled=True)
            substeps = int(getattr(plant, "substeps", 1))
            desired = excitation(robot, periods)
            q0, v0 = robot.q0.copy(), np.zeros(robot.nv)

            # One untimed run: the tracking error, and the inputs the timed blocks replay.
            plant.reset(q0, v0)
            ctrl.reset()
            error, states, taus = 0.0, [], []
            for q_des, dq_des, ddq_des in desired:
                states.append((plant.q.copy(), plant.dq.copy(), q_des, dq_des, ddq_des))
                tau = ctrl.step_unchecked(plant.q, plant.dq, q_des, dq_des, ddq_des, DT)
                taus.append(np.array(tau))
                error = max(error, float(np.abs(pin.difference(robot.model, plant.q, q_des)).max()))
                plant.advance(tau, DT)
            sanity[name] = error
        except Exception as err:  # noqa: BLE001
            notes.append(f"closed loop {name}: fails: {err!r}")
            continue
        try:  # the ABA torque argument: the control torque minus the friction torque
            friction = plant.friction.torque
            loads = [tau - friction(s[1]) for tau, s in zip(taus, states, strict=True)]
        except Exception:  # noqa: BLE001
            loads = taus
        aba_rows = [(s[0], s[1], load) for s, load in zip(states, loads, strict=True)]
        reg_rows = regressor_inputs(robot, states)
        desired_chunks, state_chunks, tau_chunks = map(chunks_of, (desired, states, taus))

        def loop(c, plant=plant, pieces=desired_chunks, step=ctrl.step_unchecked):
            advance = plant.advance
            for q_des, dq_des, ddq_des in pieces[c]:
                tau = step(plant.q, plant.dq, q_des, dq_des, ddq_des, DT)
                advance(tau, DT)

        def ctrl_only(c, pieces=state_chunks, step=ctrl_b.step_unchecked):
            for q, dq, q_des, dq_des, ddq_des in pieces[c]:
                step(q, dq, q_des, dq_des, ddq_des, DT)

        def plant_only(c, pieces=tau_chunks, advance=plant_c.advance):
            for tau in pieces[c]:
                advance(tau, DT)

        def restart(plant=plant, ctrl=ctrl, q0=q0, v0=v0):
            plant.reset(q0, v0)
            ctrl.reset()

        compiled_blocks = {}
        if ctrl_d is not None:
            compiled_blocks = {
                "loop_cpp": Block(
                    lambda c, p=plant_d, s=ctrl_d.step_unchecked, f=loop: f(c, p, step=s),
                    periods,
                    lambda p=plant_d, k=ctrl_d, f=restart: f(p, k),
                ),
                "ctrl_cpp": Block(
                    lambda c, s=ctrl_e.step_unchecked, f=ctrl_only: f(c, step=s),
                    periods,
                    ctrl_e.reset,
                ),
                "plant_cpp": Block(
                    lambda c, a=plant_e.advance, f=plant_only: f(c, advance=a),
                    periods,
                    lambda p=plant_e, q=q0, v=v0: p.reset(q, v),
                ),
            }
        model, free_rows, free_aba = on_free_model(robot, reg_rows, aba_rows)
        groups[name] = compiled_blocks | {
            "loop": Block(loop, periods, restart),
            "floor": floor_block(model, free_rows, free_aba, 4 * substeps),
            "ctrl": Block(ctrl_only, periods, ctrl_b.reset),
            "ctrl_floor": floor_block(model, free_rows),
            "plant": Block(plant_only, periods, lambda p=plant_c, q=q0, v=v0: p.reset(q, v)),
            "plant_floor": aba_block(model, free_aba, 4 * substeps),
        }
    warm_up(groups)
    samples = measure(groups, settings.rounds)

    rows = []
    for name in groups:
        s = {part: samples[name, part] for part in groups[name]}
        second = [ns * 1000 for ns in s["loop"]]  # ns per 1000 periods: per simulated second
        second_cpp = [ns * 1000 for ns in s.get("loop_cpp", [])]
        rows.append(
            [
                name,
                us(s["ctrl"]),
                times(s["ctrl"], s["ctrl_floor"]),
                us(s.get("ctrl_cpp")),
                times(s.get("ctrl_cpp"), s["ctrl_floor"]),
                us(s["plant"]),
                times(s["plant"], s["plant_floor"]),
                us(s.get("plant_cpp")),
                times(s.get("plant_cpp"), s["plant_floor"]),
                Stat(second).text(1e-6, 1),
                times(s["loop"], s["floor"]),
                Stat(second_cpp).text(1e-6, 1) if second_cpp else "n/a",
                times(s.get("loop_cpp"), s["floor"]),
                f"{sanity[name]:.2g}",
            ]
        )
    notes.append(
        f"closed loop: {law} law, K = {K_GAIN:g} M_ii(q0) / max M_ii(q0) (diagonal), "
        f"Lambda={LAMBDA_GAIN:g}; plant friction Fv = 0.5 M_ii(q0), Fc = 1.0 M_ii(q0); "
        "RK4, plant.substeps sub-steps; desired "
        "a (1 - cos wt) about q0, a = 0.2 rad; ctrl and plant columns replay the loop's own "
        "states and torques; 1 s, Python = Python controller and plant, 1 s, C++ = both "
        "compiled; 1 s = 1000 periods (ms per simulated second = µs per period); "
        "floor = 3 cJTR + 4 aba per period; max error = largest tracking error over the "
        "simulated second (Python controller)."
    )
    return rows


LOOP_HEADER = [
    "robot",
    "Python ctrl [µs]",
    "×3 cJTR",
    "C++ ctrl [µs]",
    "×3 cJTR",
    "Python plant.advance [µs]",
    "×4 aba",
    "C++ plant.advance [µs]",
    "×4 aba",
    "1 s, Python [ms]",
    "×floor",
    "1 s, C++ [ms]",
    "×floor",
    "max error [rad]",
]


# ---------------------------------------------------------------------------------------------
# 3. The paper's case and `pinadapt reproduce`


def wall(fn: Callable[[], object]) -> float:
    start = perf_ns()
    fn()
    return perf_ns() - start


def use_compiled(path: str) -> None:
    """Every controller and plant built from now on: compiled where they can be ("C++"),
    or the Python ones; nothing to do for a pinadapt without the compiled period.
    """
    if compiled_module() is not None:
        from pinadapt import compiled

        compiled.default = None if path == "C++" else False


def bench_paper(settings: Settings, notes: list[str]) -> list[list[str]]:
    from pinadapt.studies.paper import simulate_paper_case

    rows = []
    for regressor, path in [(r, p) for r in ("paper", "pinocchio") for p in PATHS]:
        title = f'simulate_paper_case("exponential", "{regressor}"), {path}'
        if path == "C++" and compiled_module() is None:
            rows.append([title, "", "n/a", "n/a", "n/a"])
            continue
        use_compiled(path)

        def run(regressor=regressor):
            return simulate_paper_case("exponential", regressor)

        result = run()  # warm-up
        samples = len(getattr(result, "t", []))
        if not getattr(result, "completed", True):
            notes.append(f"paper case did not complete: {getattr(result, 'message', '?')}")
        runs = []
        for _ in range(settings.paper_rounds):
            gc.collect()
            runs.append(wall(run))
        rows.append(
            [
                title,
                f"{samples}",
                Stat(runs).text(1e-6, 0),
                us([x / max(samples, 1) for x in runs]),
                Stat([3e9 / x for x in runs]).text(1.0, 1),
            ]
        )
    use_compiled("C++")
    notes.append(
        'paper case: "paper" = the 6-parameter regressor (its controller period is always '
        'Python; "C++" = the compiled plant), "pinocchio" = the generic 20-parameter one '
        '("C++" = compiled controller and plant); 3 s at 1 ms, disturbance, payload at 1 s.'
    )
    return rows


def sweep_cases(quick: bool) -> list[dict]:
    """100 UR5 runs of 1 s (10 in quick mode): two laws x 5 Lambda x 5 K x 2 inertia scales."""
    from pinadapt.studies.sweep import grid

    if quick:
        return grid(robot="ur5", law=LAWS, Lambda=[5.0, 20.0], duration=1.0)[:10]
    return grid(
        robot="ur5",
        law=list(LAWS),
        Lambda=[5.0, 10.0, 20.0, 40.0, 80.0],
        K_bandwidth=[25.0, 50.0, 100.0, 200.0, 400.0],
        mass_scale=[1.0, 1.2],
        duration=1.0,
    )


def bench_sweep(settings: Settings, notes: list[str]) -> list[list[str]]:
    from pinadapt.studies.executors import run_sweep

    cases = sweep_cases(settings.quick)
    rows = []
    for path in PATHS:
        if compiled_module() is None and path == "C++":
            rows.append([f"{len(cases)} runs, {path} period", "n/a", "n/a", ""])
            continue
        use_compiled(path)
        run_sweep(cases[:2], workers=1, progress=False)  # warm-up (robot load, imports)
        gc.collect()
        start = perf_ns()
        rows_out = run_sweep(cases, workers=1, progress=False)
        elapsed = perf_ns() - start
        done = sum(row["status"] == "completed" for row in rows_out)
        rows.append(
            [
                f"{len(cases)} runs, {path} controller and plant",
                f"{elapsed * 1e-9:.2f}",
                f"{elapsed * 1e-6 / len(cases):.0f}",
                f"{done}/{len(cases)}",
            ]
        )
    use_compiled("C++")
    notes.append(
        "sweep: run_sweep(workers=1) of UR5 scenarios of 1 s at 1 ms (law x Lambda x "
        "K_bandwidth x mass_scale), one round, in process."
    )
    return rows


SWEEP_HEADER = ["sweep", "wall [s]", "per run [ms]", "completed"]


PAPER_HEADER = ["simulation", "samples", "wall [ms]", "per sample [µs]", "sim s / wall s"]


def cli_row(tmp: Path) -> list[str]:
    script = Path(sys.executable).with_name("pinadapt")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "pinadapt"]
    command += ["reproduce", "--out"]

    def run(*extra):
        return wall(lambda: subprocess.run(command + list(extra), check=True, capture_output=True))

    no_figures = run(str(tmp / "cli-sim"), "--no-figures")
    total = run(str(tmp / "cli"))
    return [
        "`pinadapt reproduce --out DIR`, new process, 1 run",
        f"{total * 1e-9:.2f}",
        f"{no_figures * 1e-9:.2f} (--no-figures)",
        f"{(total - no_figures) * 1e-9:.2f}",
    ]


def reproduce(out: Path, figures: bool) -> None:
    """What ``pinadapt reproduce --out`` does, in this process."""
    from pinadapt.output.files import write_outputs
    from pinadapt.output.paper_report import save_paper_figures
    from pinadapt.studies.paper import CASES
    from pinadapt.studies.paper import reproduce as run_cases

    document, results = run_cases()
    write_outputs(out, document, {law: results[law] for law in CASES})
    if figures:
        save_paper_figures(results, out)


def bench_reproduce(settings: Settings, notes: list[str], cold: bool) -> list[list[str]]:
    rows = []
    with tempfile.TemporaryDirectory(prefix="pinadapt-bench-") as tmp:
        tmp = Path(tmp)
        first = wall(lambda: reproduce(tmp / "first", figures=True))  # imports matplotlib
        sims, totals = [], []
        for r in range(settings.reproduce_rounds):
            gc.collect()
            sims.append(wall(lambda r=r: reproduce(tmp / f"s{r}", figures=False)))
            gc.collect()
            totals.append(wall(lambda r=r: reproduce(tmp / f"f{r}", figures=True)))
        figures = [t - s for t, s in zip(totals, sims, strict=True)]
        rows.append(
            [
                "reproduce(out), in process, warm",
                Stat(totals).text(1e-9, 2),
                Stat(sims).text(1e-9, 2),
                Stat(figures).text(1e-9, 2),
            ]
        )
        rows.append(["reproduce(out), first call (imports matplotlib)", f"{first * 1e-9:.2f}"])
        rows[-1] += ["", ""]
        if cold:
            try:
                rows.append(cli_row(tmp))
            except Exception as err:  # noqa: BLE001
                notes.append(f"`pinadapt reproduce` in a new process failed: {err!r}")
    notes.append(
        "reproduce: 5 simulations of 3 s (exponential, slotine-li, none with the paper's "
        "regressor; exponential, slotine-li with Pinocchio's) + metrics.json, .npz; figures = "
        "reproduce(figures=True) - reproduce(figures=False), paired per round."
    )
    return rows


REPRODUCE_HEADER = ["pinadapt reproduce", "total [s]", "simulation [s]", "figures [s]"]


# ---------------------------------------------------------------------------------------------
# Output


def _numeric(cell: str) -> bool:
    return cell[:1].isdigit() or cell in ("", "n/a")


def render(title: str, header: list[str], rows: list[list[str]], markdown: bool) -> str:
    if markdown:
        lines = [f"### {title}", "", "| " + " | ".join(header) + " |"]
        numeric = [all(_numeric(row[i]) for row in rows) for i in range(len(header))]
        lines.append("|" + "|".join("---:" if n else "---" for n in numeric) + "|")
        lines += ["| " + " | ".join(row) + " |" for row in rows]
        return "\n".join(lines)
    widths = [max(len(str(c)) for c in col) for col in zip(header, *rows, strict=False)]
    line = "  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))
    out = [title, "=" * len(title), line, "-" * len(line)]
    for row in rows:
        cells = (
            c.ljust(w) if i == 0 else c.rjust(w)
            for i, (c, w) in enumerate(zip(row, widths, strict=True))
        )
        out.append("  ".join(cells).rstrip())
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    global ROBOTS, LAWS
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: few rounds, short")
    parser.add_argument("--markdown", action="store_true", help="print Markdown tables")
    parser.add_argument("--rounds", type=int, help="rounds per figure (default 11, quick 3)")
    parser.add_argument("--cpu", type=int, help="CPU to pin to (default the last allowed one)")
    parser.add_argument(
        "--only",
        default="steps,loop,paper,sweep,reproduce",
        help="comma-separated sections: steps, loop, paper, sweep, reproduce (default all)",
    )
    parser.add_argument(
        "--no-cli", action="store_true", help="skip the `pinadapt reproduce` subprocess runs"
    )
    parser.add_argument("--robots", help=f"comma-separated robots (default {','.join(ROBOTS)})")
    parser.add_argument(
        "--laws", help=f"comma-separated laws or law specs (default {','.join(LAWS)})"
    )
    args = parser.parse_args(argv)
    ROBOTS = tuple(args.robots.split(",")) if args.robots else ROBOTS
    LAWS = tuple(args.laws.split(",")) if args.laws else LAWS
    settings = Settings(args.quick, args.rounds)
    wanted = {s.strip() for s in args.only.split(",") if s.strip()}
    pinning = pin_to_one_cpu(args.cpu)
    rng = np.random.default_rng(SEED)
    notes: list[str] = []
    started = time.perf_counter()

    head = machine_lines(pinning, settings)
    print("\n".join(f"- {line}" for line in head) if args.markdown else "\n".join(head))
    sections = (
        ("steps", "Controller period, one call", STEP_HEADER, bench_steps, (settings, rng)),
        (
            "loop",
            "Closed loop, exponential law, 1 ms period (per period unless stated)",
            LOOP_HEADER,
            bench_loop,
            (settings,),
        ),
        ("paper", "The paper's case, pinadapt.simulate", PAPER_HEADER, bench_paper, (settings,)),
        ("sweep", "A sweep of 100 runs (UR5, 1 s each)", SWEEP_HEADER, bench_sweep, (settings,)),
        (
            "reproduce",
            "pinadapt reproduce: the paper study (5 runs, metrics, figures)",
            REPRODUCE_HEADER,
            bench_reproduce,
            (settings,),
        ),
    )
    for key, title, header, fn, fn_args in sections:
        if key not in wanted:
            continue
        start = time.perf_counter()
        try:
            if key == "reproduce":
                rows = fn(*fn_args, notes, cold=not (args.quick or args.no_cli))
            else:
                rows = fn(*fn_args, notes)
        except Exception:  # noqa: BLE001 - report it and go on with the other sections
            notes.append(f"{key}: failed:\n{traceback.format_exc(limit=4)}")
            rows = []
        seconds = time.perf_counter() - start
        print()
        print(render(f"{title} [{seconds:.1f} s]", header, rows, args.markdown), flush=True)
    legend = [
        "cJTR = pinocchio.computeJointTorqueRegressor. Floor of a controller period: its 3 "
        "cJTR calls; of a closed-loop period: 3 cJTR + 4 aba per RK4 sub-step. "
        f"Controller inputs: {N_STATES} random states near q0, cycled; K={K_GAIN:g}, "
        f"Lambda={LAMBDA_GAIN:g}, dt={DT:g} s; GC off while the per-call figures are timed.",
        *notes,
        f"total benchmark time {time.perf_counter() - started:.0f} s",
    ]
    print()
    for note in legend:
        print(f"- {note}" if args.markdown else f"* {note}")
    return 0


if __name__ == "__main__":
    with contextlib.suppress(KeyboardInterrupt):
        sys.exit(main())
