"""The loop of a robot driver with pinadapt's controller in it: what to call each period,
where the torque goes, what to do when something goes wrong.

Replace :class:`Driver` by your robot's interface (libfranka, ur_rtde, a ros2_control
hardware interface, ...): it reads the measured state and takes a joint torque. Here it is
pinadapt's simulated plant, a UR5 30 % heavier than its URDF, read at a jittered period,
with one sample that jumps, so that the example runs anywhere.

    python examples/driver_loop.py [--seconds 3] [--out driver-loop]
"""

import argparse
from pathlib import Path

import numpy as np

import pinadapt
from pinadapt.logs import LogWriter

DT = 1e-3  # the driver's nominal period [s]


class Driver:
    """Stands for the robot: read_state() -> (t [s], q (nq,), dq (nv,)), send_torque(tau)."""

    def __init__(self, robot):
        self.plant = pinadapt.Plant(robot.with_scaled_inertia(1.3))
        self.plant.reset(robot.q0, np.zeros(robot.nv))
        self.t, self.rng, self.k = 0.0, np.random.default_rng(0), 0

    def read_state(self):
        """The time [s] and the measured q (nq,), dq (nv,), as a driver hands them over."""
        self.k += 1
        q, dq = self.plant.q.copy(), self.plant.dq.copy()
        if self.k == 1500:  # a glitch: one sample 0.5 rad off on the elbow
            q[2] += 0.5
        return self.t, q, dq

    def send_torque(self, tau):
        """Hold ``tau`` (nv,) [N m] until the next period (its length jitters)."""
        step = DT * self.rng.uniform(0.9, 1.1)  # the period jitters
        self.plant.advance(tau, step)
        self.t += step

    def stop(self):
        """What a real driver does when the controller cannot go on: brakes, or zero torque."""
        self.plant.advance(np.zeros(self.plant.robot.nv), DT)


def desired(robot, t):
    """q_des, dq_des, ddq_des at t [s]: each joint swings 0.4 rad, from q0."""
    w = 2 * np.pi * 0.3
    phase = np.arange(robot.nv)
    x = 0.4 * np.sin(w * t + phase) - 0.4 * np.sin(phase)  # starts at q0
    dx, ddx = 0.4 * w * np.cos(w * t + phase), -0.4 * w**2 * np.sin(w * t + phase)
    return robot.integrate(robot.q0, x), dx, ddx


def main() -> None:
    """Run the loop (from the saved state when there is one), log it, save the state."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--out", type=Path, default=Path("driver-loop"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    state = args.out / "controller.npz"

    robot = pinadapt.load_robot("ur5")
    if state.exists():  # a restart: go on from what the last run learnt
        controller = pinadapt.AdaptiveController.load(state, robot)
    else:
        controller = pinadapt.AdaptiveController(
            robot,
            "barrier-natural",
            torque_limit="urdf",  # clipped, and a clipped joint does not wind up the estimate
            guard=pinadapt.MeasurementGuard(dt=DT, max_jump=0.1, policy="hold"),
        )
    driver = Driver(robot)
    last = None
    with LogWriter(args.out / "log.csv", robot, desired=True) as log:
        try:
            while driver.t < args.seconds:
                t, q, dq = driver.read_state()  # 1. the measured state
                dt = DT if last is None else t - last
                q_des, dq_des, ddq_des = desired(robot, t)
                tau = controller.step(q, dq, q_des, dq_des, ddq_des, dt)  # 2. the torque
                driver.send_torque(tau)  # 3. to the actuators, at once
                log.add(t, q, dq, tau, q_des, dq_des)  # 4. the log, after the torque is out
                last = t
        except pinadapt.PinadaptError as err:  # a torque that cannot be computed: stop safely
            driver.stop()
            print(f"stopped: {err}")
            raise
        finally:
            controller.save(state)  # 5. what it learnt survives the stop
    print(f"{log.rows_written} periods; wrote {args.out / 'log.csv'} and {state}")


if __name__ == "__main__":
    main()
