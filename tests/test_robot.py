"""Loading robots, their parameters, URDF friction, payload and scaled copies."""

import numpy as np
import pinocchio as pin

import pinadapt
from helpers import chain_urdf
from pinadapt.model.files import TWO_LINK, robot_names


def test_names_include_the_arms_and_exclude_floating_bases():
    names = robot_names()
    assert names[0] == TWO_LINK
    assert {"ur5", "panda", "talos_arm", "double_pendulum_continuous"} <= set(names)
    assert "solo12" not in names and "talos" not in names


def test_load_by_name_path_and_two_link(ur5, two_link):
    assert (ur5.nq, ur5.nv, ur5.n_parameters) == (6, 6, 60)
    assert (two_link.nq, two_link.nv) == (2, 2)
    same = pinadapt.load_robot(str(two_link.files.urdf))
    np.testing.assert_array_equal(same.parameters(), two_link.parameters())
    assert ur5.joint_names[0] == "shoulder_pan_joint"


def test_two_link_urdf_lives_in_robots_folder(two_link):
    assert two_link.files.urdf.name == "two_link.urdf"
    assert two_link.files.urdf.parent.name == "robots"


def test_continuous_joints_have_two_coordinates():
    robot = pinadapt.load_robot("double_pendulum_continuous")
    assert (robot.nq, robot.nv) == (4, 2)
    q = robot.integrate(robot.q0, np.array([0.3, -3.0]))
    np.testing.assert_allclose(robot.difference(robot.q0, q), [0.3, -3.0])
    # Each joint is stored as (cos, sin) of its angle, so q - q0 is not the tangent vector,
    # and a full turn more is the same configuration.
    np.testing.assert_allclose(q, [np.cos(0.3), np.sin(0.3), np.cos(-3.0), np.sin(-3.0)])
    again = robot.integrate(robot.q0, np.array([0.3 + 2 * np.pi, -3.0]))
    np.testing.assert_allclose(robot.difference(q, again), [0.0, 0.0], atol=1e-12)


def test_urdf_dynamics_give_damping_and_coulomb(write_urdf):
    robot = pinadapt.load_robot(
        write_urdf(chain_urdf(["revolute", "revolute"], damping=0.7, friction=1.5))
    )
    np.testing.assert_allclose(robot.damping, [0.7, 0.7])
    np.testing.assert_allclose(robot.coulomb_friction, [1.5, 1.5])
    np.testing.assert_allclose(robot.effort_limit, [100, 100])


def test_payload_at_link2_com_adds_its_gravity_torque(two_link):
    heavy = two_link.with_payload(5.0, "link2", offset=(0.0, 0.5, 0.0))
    q = np.array([0.3, 0.4])
    g = lambda r: pin.computeGeneralizedGravity(r.model, r.model.createData(), q)  # noqa: E731
    # A point mass at link 2's COM adds 5 kg to m2 and nothing to I2 about its COM.
    extra = (
        9.81 * 5.0 * np.array([np.cos(q[0]) + 0.5 * np.cos(q[0] + q[1]), 0.5 * np.cos(q[0] + q[1])])
    )
    np.testing.assert_allclose(g(heavy) - g(two_link), extra, atol=1e-12)
    assert heavy.parameters()[10] == 10.0
    assert two_link.parameters()[10] == 5.0  # the original is unchanged
    M_delta = heavy.mass_matrix(q) - two_link.mass_matrix(q)
    c2 = np.cos(q[1])
    np.testing.assert_allclose(
        M_delta,
        5.0 * np.array([[1 + 0.25 + c2, 0.25 + 0.5 * c2], [0.25 + 0.5 * c2, 0.25]]),
        atol=1e-12,
    )


def test_payload_at_a_frame_uses_the_frame_placement(two_link):
    at_tip = two_link.with_payload(2.0, "tip")
    at_offset = two_link.with_payload(2.0, "link2", offset=(0.0, 1.0, 0.0))
    np.testing.assert_allclose(at_tip.parameters(), at_offset.parameters(), atol=1e-12)


def test_scaled_inertia_scales_every_parameter(ur5):
    np.testing.assert_allclose(ur5.with_scaled_inertia(1.3).parameters(), 1.3 * ur5.parameters())


def test_srdf_reference_pose_and_armature():
    arm = pinadapt.load_robot("talos_arm")
    assert np.any(arm.q0 != 0)
    np.testing.assert_allclose(arm.model.armature[:6], 0.1)
