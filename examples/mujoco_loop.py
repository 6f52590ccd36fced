"""pinadapt's controller in a loop you own: MuJoCo stepped with its own Python API.

The loop a simulator or a robot driver runs, period after period, at 1 kHz:

    read the state -> controller.step(...) -> apply the torque -> (log the row) -> step

Here MuJoCo is the robot: its model is the UR5's URDF, read by MuJoCo's own importer
(``pinadapt.sim.mujoco_plant.mujoco_xml`` only strips the meshes it cannot read), its
state read from ``data.qpos``/``data.qvel`` and the torque written to ``data.qfrc_applied``.
The run is split in two, as a robot that restarts: the first part saves the controller's
state, the second loads it and goes on from the estimates the first part learnt, and both
append to the log that ``pinadapt identify --log`` reads.

    python examples/mujoco_loop.py [--seconds 4] [--out mujoco-loop]
"""

import argparse
from pathlib import Path

import mujoco
import numpy as np

import pinadapt
from pinadapt.logs import LogWriter
from pinadapt.sim.mujoco_plant import mujoco_xml


def desired(robot, t):
    """The motion to track at time t [s]: each joint swings 0.3 rad around q0."""
    w = 2 * np.pi * 0.4
    phase = np.arange(robot.nv)
    x = 0.3 * np.sin(w * t + phase)
    dx, ddx = 0.3 * w * np.cos(w * t + phase), -0.3 * w**2 * np.sin(w * t + phase)
    return robot.integrate(robot.q0, x), dx, ddx


def run(robot, controller, sim, start, seconds, log):
    """``seconds`` of the loop from time ``start`` [s]; returns the RMS tracking error [rad]."""
    model, data = sim
    dt = model.opt.timestep
    errors = []
    for k in range(int(round(seconds / dt))):
        t = start + k * dt
        q, dq = data.qpos.copy(), data.qvel.copy()  # 1. read the state
        q_des, dq_des, ddq_des = desired(robot, t)
        tau = controller.step(q, dq, q_des, dq_des, ddq_des, dt)  # 2. the torque
        data.qfrc_applied[:] = tau  # 3. to the robot
        log.add(t, q, dq, tau, q_des, dq_des)  # 4. the row of the log
        mujoco.mj_step(model, data)  # 5. the next period
        errors.append(q_des - q)
    return float(np.sqrt(np.mean(np.square(errors))))


def main() -> None:
    """Two parts of the loop, the controller saved after the first and loaded for the next."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=4.0, help="simulated time per part")
    parser.add_argument("--out", type=Path, default=Path("mujoco-loop"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    robot = pinadapt.load_robot("ur5")
    model = mujoco.MjModel.from_xml_string(mujoco_xml(robot))
    model.opt.timestep = 1e-3
    data = mujoco.MjData(model)
    # qpos and qvel follow the URDF's joints, as Pinocchio's q and v do for this arm.
    assert [model.joint(i).name for i in range(model.njnt)] == robot.joint_names
    q0, _, _ = desired(robot, 0.0)
    data.qpos[:] = q0
    mujoco.mj_forward(model, data)

    # A consistent law, from the robot alone (its gains designed on a motion of the robot).
    controller = pinadapt.AdaptiveController(robot, "barrier-natural")
    with LogWriter(args.out / "log.csv", robot, desired=True) as log:
        first = run(robot, controller, (model, data), 0.0, args.seconds, log)
        controller.save(args.out / "controller.npz")  # the robot stops here ...

        restored = pinadapt.AdaptiveController.load(args.out / "controller.npz", robot)
        # ... and goes on from the estimates it had learnt.
        second = run(robot, restored, (model, data), args.seconds, args.seconds, log)
    print(f"RMS tracking error: first part {first:.3g} rad, after the restart {second:.3g} rad")
    print(
        f"wrote {args.out / 'log.csv'} ({log.rows_written} rows) and {args.out / 'controller.npz'}"
    )


if __name__ == "__main__":
    main()
