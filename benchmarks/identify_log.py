"""Identification from a log, measured: accuracy against the truth, and the time it takes.

For each robot, a 20 s log of the true robot tracking the exported excitation (timestamps
jittered 0.7-1.3 ms with one step in twenty up to 9 ms, 1 % of samples logged twice, torques
sampled at their instant, uniform noise 1e-4 rad on q and 1e-3 rad/s on dq, Gaussian 0.05
N m on the torque, friction of the form Gaz et al. identified on a Panda plus 0.1 dq) is
identified with the robot's URDF given with 50 % more mass and inertia in every link.
Printed per case: the base parameters' relative error, the largest held-out RMS torque
error over the joints as a multiple of the torque noise, the URDF's, whether every link is
consistent, and the wall time of `identify_log` (mean of three, in this process) and of the
command (`pinadapt identify --log`, a new process, imports included).

    python benchmarks/identify_log.py [--json results/identify-log.json]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the command runs (pinadapt.cli)

import argparse
import json
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

import pinadapt
from pinadapt.logs import RobotLog, write_log
from pinadapt.model.building import link_parameters
from pinadapt.model.urdf import read_urdf
from pinadapt.output.urdf_export import write_urdf
from pinadapt.studies.excitation import ExcitationSettings, export_excitation
from pinadapt.studies.log_identification import identify_log
from pinadapt.studies.physical_fit import physical
from pinadapt.studies.synthetic_log import LogNoise, sigmoid_friction, simulated_log

GAZ = (
    [0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489],
    [5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336],
    [0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526],
)
NOISE = LogNoise(position=1e-4, velocity=1e-3, torque=0.05)
DURATION = 20.0
CASES = (("ur5", True), ("panda", True), ("panda", False))  # (robot, velocities logged)


def wrong_urdf(robot, path):
    own = link_parameters(read_urdf(robot.files.urdf, warn_now=False))
    inertials = {}
    for name, pi in own.items():
        if pi[0] > 0:
            v = physical(pi)
            inertials[name] = np.concatenate(([1.5 * v[0]], v[1:4], 1.5 * v[4:]))
    return write_urdf(robot.files.urdf, path, inertials, {}, package_dirs=robot.files.package_dirs)


def case(name, velocities, folder, timed=True):
    robot = pinadapt.load_robot(name)
    fingers = [j for j in robot.joint_names if "finger" in j]
    arm = robot.with_locked_joints(fingers) if fingers else robot
    motion = export_excitation(arm, ExcitationSettings(duration=DURATION))
    friction = sigmoid_friction(*(np.array(p[: arm.nv]) for p in GAZ))
    log = simulated_log(arm, motion.trajectory, DURATION, lambda dq: friction(dq) + 0.1 * dq, NOISE)
    if not velocities:
        log = RobotLog(log.t, log.q, log.tau, log.joints, None)
    urdf = wrong_urdf(robot, folder / f"{name}-wrong.urdf")
    given = pinadapt.load_robot(urdf)
    times = []
    for _ in range(3 if timed else 1):
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            study = identify_log(given, log)
        times.append(time.perf_counter() - start)
    command = None
    if timed:
        path = write_log(log, folder / f"{name}.npz")
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "pinadapt", "identify", "--robot", str(urdf), "--log",
             str(path), "--out", str(folder / name)],
            check=True, capture_output=True,
        )  # fmt: skip
        command = time.perf_counter() - start
    base = study.robot.base_parameters()
    truth = base.base(arm.parameters())
    found = study.base_parameters(study.identified.model.standard)
    return {
        "robot": name,
        "dof": arm.nv,
        "samples": log.samples,
        "velocities": "logged" if velocities else "none",
        "base_error": float(np.linalg.norm(found - truth) / np.linalg.norm(truth)),
        "held_out_over_noise": max(study.held_out_rms("identified")) / NOISE.torque,
        "urdf_model_over_noise": max(study.held_out_rms("exported")) / NOISE.torque,
        "given_urdf_over_noise": max(study.held_out_rms("nominal")) / NOISE.torque,
        "consistent": study.identified.consistent(study.links),
        "identify_log_s": float(np.mean(times)),
        "command_s": command,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, velocities in CASES:
            rows.append(case(name, velocities, Path(tmp)))
    print(
        "| robot | samples | dq logged | base parameter error | held-out RMS / noise | "
        "as a URDF / noise | given URDF / noise | consistent | identify_log | command |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['robot']} ({r['dof']} DOF) | {r['samples']} | {r['velocities']} | "
            f"{r['base_error']:.3%} | {r['held_out_over_noise']:.2f} | "
            f"{r['urdf_model_over_noise']:.2f} | {r['given_urdf_over_noise']:.1f} | "
            f"{'yes' if r['consistent'] else 'NO'} | {r['identify_log_s']:.2f} s | "
            f"{r['command_s']:.2f} s |"
        )
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
