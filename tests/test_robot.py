"""Loading robots, their parameters, URDF friction, payload and scaled copies."""

import numpy as np
import pinocchio as pin
import pytest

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


def _tree_urdf(bodies):
    """A URDF of a tree: bodies = [(link, parent, joint type, mass [kg])], revolute about z."""
    parts = ['<?xml version="1.0"?>\n<robot name="tree">\n  <link name="base"/>\n']
    for link, parent, kind, mass in bodies:
        limit = '<limit lower="-1" upper="1" effort="10" velocity="1"/>'
        parts.append(
            f'  <joint name="{link}_joint" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{link}"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>{limit}</joint>\n'
            f'  <link name="{link}"><inertial><origin xyz="0.05 0 0"/><mass value="{mass}"/>'
            f'<inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>'
            "</link>\n"
        )
    return "".join(parts) + "</robot>\n"


@pytest.mark.parametrize(
    ("bodies", "tool"),
    [
        # an arm whose hand has two light fingers: the hand, not a finger
        (
            [
                ("a1", "base", "revolute", 3.0),
                ("a2", "a1", "revolute", 2.0),
                ("hand", "a2", "revolute", 1.0),
                ("f1", "hand", "prismatic", 0.05),
                ("f2", "hand", "revolute", 0.06),
            ],
            "hand",
        ),
        # a torso carrying a head and an arm: the arm's end (the old rule took the head)
        (
            [
                ("torso", "base", "prismatic", 10.0),
                ("arm1", "torso", "revolute", 4.0),
                ("arm2", "arm1", "revolute", 3.0),
                ("head", "torso", "revolute", 1.0),
            ],
            "arm2",
        ),
        # a torso with two arms as heavy as it: one arm's end
        (
            [
                ("torso", "base", "revolute", 5.0),
                ("l1", "torso", "revolute", 3.0),
                ("l2", "l1", "revolute", 2.0),
                ("r1", "torso", "revolute", 3.5),
                ("r2", "r1", "revolute", 2.0),
            ],
            "r2",
        ),
        # a hand on a fixed palm: its heaviest finger's tip
        (
            [
                ("i1", "base", "revolute", 0.1),
                ("i2", "i1", "revolute", 0.05),
                ("t1", "base", "revolute", 0.2),
                ("t2", "t1", "revolute", 0.1),
            ],
            "t2",
        ),
        # a serial arm ending in a massless frame: the last link that carries mass
        (
            [
                ("a1", "base", "revolute", 3.0),
                ("a2", "a1", "revolute", 2.0),
                ("a3", "a2", "revolute", 1.0),
            ],
            "a3",
        ),
    ],
    ids=["gripper", "arm-and-head", "two-arms", "hand-alone", "serial"],
)
def test_the_payload_goes_where_a_tool_goes(write_urdf, bodies, tool):
    robot = pinadapt.load_robot(write_urdf(_tree_urdf(bodies)))
    assert robot.tool_link() == tool


@pytest.mark.parametrize(
    ("name", "tool"),
    [
        ("ur5", "wrist_3_link"),
        ("panda", "panda_link7"),
        ("tiago", "arm_7_link"),
        ("bravo7_gripper", "link7"),
    ],
)
def test_the_default_payload_of_shipped_robots_is_on_the_arm(name, tool):
    # tiago's last revolute joint in model order is a wheel; bravo7's a finger
    assert pinadapt.load_robot(name).tool_link() == tool
