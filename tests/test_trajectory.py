"""Trajectories: end conditions and derivatives consistent with their positions."""

import numpy as np
import pytest

import pinadapt
from pinadapt import InputError
from pinadapt.sim.trajectory import SineExcitation, cubic, quintic


def numeric_derivatives(trajectory, robot, t, h=1e-5):
    """Central differences of q (through difference for nq != nv) and of dq."""
    q_minus, dq_minus, _ = trajectory(t - h)
    q_plus, dq_plus, _ = trajectory(t + h)
    if robot is None:
        velocity = (q_plus - q_minus) / (2 * h)
    else:
        velocity = robot.difference(q_minus, q_plus) / (2 * h)
    return velocity, (dq_plus - dq_minus) / (2 * h)


def test_paper_cubic_end_conditions():
    traj = cubic([0, 0], [2.5, 2.5], 3.0)
    q, dq, ddq = traj(0.0)
    np.testing.assert_allclose((q, dq), 0.0)
    np.testing.assert_allclose(ddq, 6 * 2.5 / 9)
    q, dq, _ = traj(3.0)
    np.testing.assert_allclose(q, 2.5)
    np.testing.assert_allclose(dq, 0.0, atol=1e-15)
    np.testing.assert_allclose(traj(1.5)[0], 1.25)
    np.testing.assert_allclose(traj(4.0)[0], 2.5)  # holds the goal


def test_quintic_has_zero_acceleration_at_both_ends():
    traj = quintic([0.0], [1.0], 2.0)
    np.testing.assert_allclose(traj(0.0)[2], 0.0)
    np.testing.assert_allclose(traj(2.0 - 1e-12)[2], 0.0, atol=1e-9)


@pytest.mark.parametrize("make", ["cubic", "quintic", "excitation"])
@pytest.mark.parametrize("robot_name", ["ur5", "double_pendulum_continuous"])
def test_derivatives_match_finite_differences(make, robot_name):
    robot = pinadapt.load_robot(robot_name)
    goal = robot.integrate(robot.q0, np.linspace(-1.0, 2.0, robot.nv))
    traj = {
        "cubic": lambda: cubic(robot.q0, goal, 2.0, robot=robot),
        "quintic": lambda: quintic(robot.q0, goal, 2.0, robot=robot),
        "excitation": lambda: SineExcitation(robot.q0, robot, amplitude=0.8, frequency=0.4),
    }[make]()
    for t in (0.3, 0.9, 1.7):
        velocity, acceleration = numeric_derivatives(traj, robot, t)
        _, dq, ddq = traj(t)
        np.testing.assert_allclose(velocity, dq, atol=1e-6)
        np.testing.assert_allclose(acceleration, ddq, atol=1e-5)


def test_continuous_goal_beyond_pi_is_reached_through_the_tangent_space():
    robot = pinadapt.load_robot("double_pendulum_continuous")
    goal = robot.integrate(robot.q0, np.array([3.0, -3.0]))
    traj = cubic(robot.q0, goal, 1.0, robot=robot)
    np.testing.assert_allclose(traj(1.0)[0], goal, atol=1e-12)
    np.testing.assert_allclose(robot.difference(traj(0.5)[0], goal), [1.5, -1.5], atol=1e-12)


def test_excitation_starts_at_rest_within_its_amplitude(ur5):
    traj = SineExcitation(ur5.q0, ur5, amplitude=0.5)
    q, dq, _ = traj(0.0)
    np.testing.assert_allclose(q, ur5.q0)
    np.testing.assert_allclose(dq, 0.0)
    excursion = np.array([ur5.difference(ur5.q0, traj(t)[0]) for t in np.linspace(0, 20, 801)])
    assert np.abs(excursion).max() <= 0.5 + 1e-12


def test_bad_trajectory_arguments(ur5):
    with pytest.raises(InputError, match="duration must be a positive number"):
        cubic([0, 0], [1, 1], 0.0)
    with pytest.raises(InputError, match=r"goal must have shape \(2,\)"):
        cubic([0, 0], [1, 1, 1], 1.0)
    with pytest.raises(InputError, match=r"start must have shape \(6,\)"):
        cubic([0, 0], [1, 1], 1.0, robot=ur5)
    with pytest.raises(InputError, match=r"amplitude must have shape \(6,\), got \(2,\)"):
        SineExcitation(ur5.q0, ur5, amplitude=[0.1, 0.2])
