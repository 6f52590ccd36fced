import numpy as np
import pinocchio as pin


def random_state(robot, rng, spread=1.5):
    """A seeded random configuration (nq,) and three random velocity-like vectors (nv,)."""
    q = pin.integrate(robot.model, pin.neutral(robot.model), rng.uniform(-spread, spread, robot.nv))
    dq, dq_r, ddq_r = rng.standard_normal((3, robot.nv))
    return q, dq, dq_r, ddq_r


def full_mass_matrix(model, data, q):
    M = pin.crba(model, data, q)
    return np.triu(M) + np.triu(M, 1).T


URDF_HEAD = '<?xml version="1.0"?>\n<robot name="test_arm">\n'
URDF_LINK = """  <link name="{name}">
    <inertial>
      <origin xyz="{com}" rpy="0 0 0"/>
      <mass value="{mass}"/>
      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>
    </inertial>
  </link>
"""
URDF_JOINT = """  <joint name="{name}" type="{type}">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{xyz}" rpy="0 0 0"/>
    <axis xyz="{axis}"/>
    {limit}
    <dynamics damping="{damping}" friction="{friction}"/>
  </joint>
"""


def chain_urdf(joint_types, masses=None, inertias=None, damping=0.0, friction=0.0):
    """A serial chain base -> link1 -> ... with the given joint types (one per link)."""
    n = len(joint_types)
    masses = masses or [2.0] * n
    inertias = inertias or [(0.02, 0.03, 0.04)] * n
    parts = [URDF_HEAD, '  <link name="base"/>\n']
    axes = ["0 0 1", "0 1 0", "1 0 0"]
    for i, kind in enumerate(joint_types):
        ixx, iyy, izz = inertias[i]
        parts.append(
            URDF_LINK.format(
                name=f"link{i + 1}", com="0.1 0.05 0.2", mass=masses[i], ixx=ixx, iyy=iyy, izz=izz
            )
        )
        limit = (
            '<limit lower="-2" upper="2" effort="100" velocity="5"/>'
            if kind in ("revolute", "prismatic")
            else ""
        )
        parts.append(
            URDF_JOINT.format(
                name=f"joint{i + 1}",
                type=kind,
                parent="base" if i == 0 else f"link{i}",
                child=f"link{i + 1}",
                xyz="0 0 0.3" if i else "0 0 0",
                axis=axes[i % 3],
                limit=limit,
                damping=damping,
                friction=friction,
            )
        )
    parts.append("</robot>\n")
    return "".join(parts)
