"""Default motions stay inside the joint position and velocity limits."""

import numpy as np
import pytest

import pinadapt
from helpers import chain_urdf
from pinadapt.studies.scenario import Scenario, build_scenario


def check_inside(robot, trajectory, duration):
    t = np.linspace(0, duration, 2001)
    q, dq, _ = trajectory.sample(t)
    lower, upper = robot.position_limits()
    model = robot.model
    for j in range(1, model.njoints):
        if model.nqs[j] != 1:
            continue
        v, i = model.idx_vs[j], model.idx_qs[j]
        assert np.all(q[:, i] >= lower[v] - 1e-12) and np.all(q[:, i] <= upper[v] + 1e-12), (
            model.names[j]
        )
    assert np.all(np.abs(dq) <= robot.velocity_limit + 1e-12)


@pytest.mark.parametrize("name", ["panda", "kinova", "z1", "baxter"])
@pytest.mark.parametrize("kind", ["excitation", "quintic"])
def test_the_default_motions_of_real_arms_stay_inside_their_limits(name, kind):
    robot = pinadapt.load_robot(name)
    scenario = Scenario(duration=3.0, trajectory=kind, amplitude=0.8)
    parts = build_scenario(robot, scenario)
    check_inside(robot, parts.trajectory, 3.0)


def test_tight_limits_start_outside_and_no_limits(write_urdf):
    """A prismatic joint with 4 cm of travel, a revolute joint whose home (0) is outside its
    range, and a continuous joint (no limits: it keeps the asked excursion)."""
    text = chain_urdf(["prismatic", "revolute", "continuous"])
    text = text.replace('lower="-2" upper="2"', 'lower="0" upper="0.04"', 1)
    text = text.replace('lower="-2" upper="2"', 'lower="0.5" upper="2.5"', 1)
    robot = pinadapt.load_robot(write_urdf(text))
    parts = build_scenario(robot, Scenario(duration=2.0, amplitude=0.5))
    check_inside(robot, parts.trajectory, 2.0)
    excursion = np.array(parts.settings["excursion"])
    assert excursion[0] == pytest.approx(0.9 * 0.04)  # its range, 5 % kept free at each end
    assert parts.trajectory.start[1] == pytest.approx(0.6)  # moved inside
    assert excursion[2] == pytest.approx(0.5)  # continuous: as asked
    notes = " ".join(parts.settings["limits"])
    assert "joint1: moves" in notes and "joint2: starts at 0.6" in notes and "joint3" not in notes


def test_joints_that_move_no_mass_are_held_for_the_run(write_urdf):
    """A finger without <inertial> makes M(q) singular: the scenario holds it at q0 (a
    warning says so), the others run."""
    import warnings

    from pinadapt.studies.scenario import simulate_scenario

    text = chain_urdf(["revolute", "revolute", "prismatic"])
    start = text.index('<link name="link3">')
    end = text.index("</link>", start) + len("</link>")
    text = text[:start] + '<link name="link3"/>' + text[end:]
    robot = pinadapt.load_robot(write_urdf(text))
    assert robot.massless_joints() == ["joint3"]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        results, settings = simulate_scenario(robot, ["slotine-li"], Scenario(duration=0.3))
    assert any(
        "joint3" in str(w.message) and issubclass(w.category, pinadapt.SimulationWarning)
        for w in caught
    )
    assert settings["locked_joints"] == ["joint3"]
    assert results["slotine-li"].completed and results["slotine-li"].q.shape[1] == 2


def test_a_joint_is_held_when_a_link_and_a_fixed_joint_share_a_name(write_urdf):
    """URDF lets a link and a joint share a name (two Pinocchio frames of one name, which
    buildReducedModel cannot look up): the held model is the full one at q0 for that joint,
    and both frames keep their names."""
    import pinocchio as pin

    text = chain_urdf(["revolute", "revolute", "revolute"])
    start = text.index('<link name="link3">')
    end = text.index("</link>", start) + len("</link>")
    tip = (
        '<link name="link3"/>\n  <joint name="link3" type="fixed"><parent link="link3"/>'
        '<child link="tip"/><origin xyz="0 0 0.3"/></joint>\n  <link name="tip"/>'
    )
    text = text[:start] + tip + text[end:]
    robot = pinadapt.load_robot(write_urdf(text))
    names = [frame.name for frame in robot.model.frames]
    assert names.count("link3") == 2
    held = robot.with_locked_joints(["joint3"])
    assert [frame.name for frame in held.model.frames].count("link3") == 2
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = rng.uniform(-1, 1, 2)
        full = np.concatenate((q, robot.q0[2:]))
        M_full = pin.crba(robot.model, robot.model.createData(), full)[:2, :2]
        M_held = pin.crba(held.model, held.model.createData(), q)
        np.testing.assert_allclose(np.triu(M_held), np.triu(M_full), rtol=1e-12, atol=1e-15)
        g_full = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), full)
        g_held = pin.computeGeneralizedGravity(held.model, held.model.createData(), q)
        np.testing.assert_allclose(g_held, g_full[:2], rtol=1e-12, atol=1e-12)
