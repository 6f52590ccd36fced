"""Mimic joints: a URDF <mimic> joint moves with its leader.

The coupled robot is checked against references that do not use pinadapt's coupling map:
Pinocchio's own model of the file without mimic joints, at a configuration solved by hand
from the file's relations (kinematics, kinetic and potential energy), the Christoffel
symbols of Pinocchio's mimic CRBA by finite differences (the Slotine-Li regressor), and
Pinocchio's mimic RNEA (the plant's forward dynamics). Pinocchio 4.1's mimic CRBA is right
only on a fresh Data (its repeated calls drift: the test below shows it), so the mass
matrix is Pinocchio's CRBA of the model without mimic joints, through G.
"""

import re
import warnings

import numpy as np
import pinocchio as pin
import pytest

import pinadapt
from helpers import chain_urdf
from pinadapt.controller import InertiaScaledGain
from pinadapt.errors import InputError, URDFError, URDFWarning
from pinadapt.model.building import captured_output
from pinadapt.model.mimic import Coupling
from pinadapt.model.regressor import SlotineLiRegressor
from pinadapt.model.urdf import read_urdf


def with_mimics(text, mimics):
    """``text`` with ``<mimic>`` elements: (follower, leader, multiplier, offset) each."""
    for follower, leader, a, b in mimics:
        element = f'<mimic joint="{leader}" multiplier="{a!r}" offset="{b!r}"/>'
        text, count = re.subn(
            rf'(<joint name="{follower}" .*?)(</joint>)', rf"\1{element}\2", text, flags=re.S
        )
        assert count == 1
    return text


def random_coupled_urdf(rng):
    """A chain of 4-6 revolute / prismatic joints, 1-3 of them mimic joints of random
    multiplier and offset, then a continuous joint (two coordinates): a leader may come
    before or after its follower, and chains of mimic joints occur (a leader is earlier in
    a random order, so there is no loop).
    """
    n = int(rng.integers(4, 7))
    kinds = [*rng.choice(["revolute", "prismatic"], n), "continuous"]
    masses = list(rng.uniform(0.5, 3.0, n + 1))
    inertias = [tuple(rng.uniform(0.01, 0.05, 3)) for _ in range(n + 1)]
    text = chain_urdf(kinds, masses, inertias)
    order = rng.permutation(n)
    followers = rng.choice(np.arange(1, n), int(rng.integers(1, 4)), replace=False)
    mimics = []
    for position in followers:
        follower, leader = order[position], order[rng.integers(0, position)]
        a = float(rng.choice([-1, 1]) * rng.uniform(0.5, 2.0))
        mimics.append(
            (f"joint{follower + 1}", f"joint{leader + 1}", a, float(rng.uniform(-0.3, 0.3)))
        )
    return with_mimics(text, mimics), mimics


def load(write_urdf, text):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        return pinadapt.load_robot(write_urdf(text))


def by_hand(robot, mimics, q, v):
    """Every joint's position and speed {name: (q, v)} from the robot's own coordinates and
    the file's relations q_f = a q_l + b, solved forwards or backwards as they come.
    """
    model = robot.model
    known = {
        model.names[j]: (q[model.idx_qs[j] : model.idx_qs[j] + model.nqs[j]], v[model.idx_vs[j]])
        for j in range(1, model.njoints)
        if model.nvs[j]
    }
    while len(known) < robot.nv + len(mimics):
        for follower, leader, a, b in mimics:
            if leader in known and follower not in known:
                ql, vl = known[leader]
                known[follower] = (a * ql + b, a * vl)
            elif follower in known and leader not in known:
                qf, vf = known[follower]
                known[leader] = ((qf - b) / a, vf / a)
    return known


def free_state(free, known):
    """(q, v) of Pinocchio's model without mimic joints from {joint: (its q, its v)}."""
    q, v = np.empty(free.nq), np.empty(free.nv)
    for j in range(1, free.njoints):
        q[free.idx_qs[j] : free.idx_qs[j] + free.nqs[j]], v[free.idx_vs[j]] = known[free.names[j]]
    return q, v


def christoffel_torque(robot, q, dq, dq_r, ddq_r, h=1e-6):
    """M ddq_r + C(q, dq) dq_r + g with C from the Christoffel symbols of M (central
    differences of Pinocchio's mimic CRBA) and g from the regressor at rest.
    """
    n = robot.nv
    dM = np.empty((n, n, n))  # dM[k] = dM/dq_k
    for k in range(n):
        step = np.zeros(n)
        step[k] = h
        dM[k] = (
            robot.mass_matrix(robot.integrate(q, step))
            - robot.mass_matrix(robot.integrate(q, -step))
        ) / (2 * h)
    # C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) dq_k
    C = 0.5 * (
        np.einsum("kij,k->ij", dM, dq)
        + np.einsum("jik,k->ij", dM, dq)
        - np.einsum("ijk,k->ij", dM, dq)
    )
    return robot.mass_matrix(q) @ ddq_r + C @ dq_r


@pytest.mark.parametrize("seed", range(6))
def test_a_coupled_chain_moves_as_its_file_says(write_urdf, seed):
    rng = np.random.default_rng(seed)
    text, mimics = random_coupled_urdf(rng)
    robot = load(write_urdf, text)
    with captured_output():
        free = pin.buildModelFromXML(text)  # Pinocchio's own reading, mimic joints free
    assert robot.nv == free.nv - len(mimics)
    data, free_data = robot.model.createData(), free.createData()
    theta = robot.parameters()
    for _ in range(3):
        q = robot.integrate(robot.q0, rng.uniform(-1, 1, robot.nv))
        dq, dq_r, ddq_r = rng.normal(size=(3, robot.nv))
        qf, vf = free_state(free, by_hand(robot, mimics, q, dq))
        # kinematics: every frame where the free model puts it
        pin.framesForwardKinematics(robot.model, data, q)
        pin.framesForwardKinematics(free, free_data, qf)
        for i in range(len(free.frames)):
            np.testing.assert_allclose(
                data.oMf[i].homogeneous, free_data.oMf[i].homogeneous, atol=1e-12
            )
        # kinetic energy 1/2 dq' M dq, and g = dV/dq
        kinetic = pin.computeKineticEnergy(free, free_data, qf, vf)
        assert 0.5 * dq @ robot.mass_matrix(q) @ dq == pytest.approx(kinetic, rel=1e-12)
        gravity = np.empty(robot.nv)
        for k in range(robot.nv):
            step = np.zeros(robot.nv)
            step[k] = 1e-6
            up, down = (
                free_state(free, by_hand(robot, mimics, robot.integrate(q, s), dq))[0]
                for s in (step, -step)
            )
            gravity[k] = (
                pin.computePotentialEnergy(free, free_data, up)
                - pin.computePotentialEnergy(free, free_data, down)
            ) / 2e-6
        zero = np.zeros(robot.nv)
        scale = 1 + np.abs(gravity).max()
        np.testing.assert_allclose(
            robot.regressor(q, zero, zero, zero) @ theta, gravity, atol=1e-7 * scale
        )
        # the Slotine-Li regressor: M ddq_r + C(q, dq) dq_r + g, C of the coupled metric
        expected = christoffel_torque(robot, q, dq, dq_r, ddq_r) + gravity
        Y = robot.regressor(q, dq, dq_r, ddq_r)
        np.testing.assert_allclose(Y @ theta, expected, atol=1e-6 * (1 + np.abs(expected).max()))
        # the plant's acceleration is Pinocchio's mimic inverse dynamics inverted
        tau = rng.normal(size=robot.nv)
        a = robot.mimic.acceleration(q, dq, tau)
        fresh = robot.model.createData()  # Pinocchio's mimic algorithms keep state in Data
        np.testing.assert_allclose(pin.rnea(robot.model, fresh, q, dq, a), tau, atol=1e-9)


def test_chains_are_resolved_to_the_leader_that_follows_none(tmp_path):
    text = with_mimics(
        chain_urdf(["revolute"] * 4),
        [("joint3", "joint2", 2.0, 0.1), ("joint2", "joint1", -0.5, 0.2)],
    )
    couplings = read_urdf(tmp_path / "a.urdf", text).couplings
    # q3 = 2 (-0.5 q1 + 0.2) + 0.1 = -q1 + 0.5
    assert {(c.follower, c.leader) for c in couplings} == {
        ("joint3", "joint1"),
        ("joint2", "joint1"),
    }
    (third,) = [c for c in couplings if c.follower == "joint3"]
    assert third.multiplier == pytest.approx(-1.0) and third.offset == pytest.approx(0.5)


@pytest.mark.parametrize(
    "kinds, mimics, pattern",
    [
        (
            ["revolute"] * 2,
            [("joint2", "nope", 1.0, 0.0)],
            "joint2.*ignored: joint 'nope' is not in the file",
        ),
        (
            ["revolute"] * 2,
            [("joint2", "joint2", 1.0, 0.0)],
            "joint2.*ignored: it names the joint itself",
        ),
        (
            ["revolute", "fixed", "revolute"],
            [("joint3", "joint2", 1.0, 0.0)],
            "'joint2' is a fixed joint",
        ),
        (["continuous", "revolute"], [("joint2", "joint1", 1.0, 0.0)], "not continuous ones"),
        (
            ["revolute"] * 3,
            [("joint2", "joint3", 1.0, 0.0), ("joint3", "joint2", 1.0, 0.0)],
            "form a loop",
        ),
    ],
)
def test_a_mimic_that_cannot_be_modelled_warns_and_leaves_the_joint_free(
    write_urdf, kinds, mimics, pattern
):
    text = with_mimics(chain_urdf(kinds), mimics)
    with pytest.warns(URDFWarning, match=pattern):
        robot = pinadapt.load_robot(write_urdf(text))
    moving = [k for k in kinds if k != "fixed"]
    assert robot.nv == len(moving) and robot.couplings == ()


def test_a_mimic_without_joint_warns_and_a_bad_multiplier_is_refused(write_urdf):
    text = chain_urdf(["revolute"] * 2).replace("</joint>", "<mimic/></joint>", 2)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert pinadapt.load_robot(write_urdf(text)).nv == 2
    said = [str(w.message) for w in caught if w.category is URDFWarning]
    for joint in ("joint1", "joint2"):
        assert (
            sum(f"joint '{joint}' has a <mimic> without a joint attribute" in m for m in said) == 1
        )
    bad = with_mimics(chain_urdf(["revolute"] * 2), [("joint2", "joint1", 1.0, 0.0)]).replace(
        'multiplier="1.0"', 'multiplier="inf"'
    )
    with pytest.raises(URDFError, match="joint 'joint2'.*multiplier"):
        pinadapt.load_robot(write_urdf(bad))


def test_a_follower_before_its_leader_coordinates_the_group(write_urdf):
    text = with_mimics(chain_urdf(["revolute"] * 3), [("joint1", "joint3", -2.0, 0.4)])
    with pytest.warns(URDFWarning, match="coordinated by 'joint1', the first of them"):
        robot = pinadapt.load_robot(write_urdf(text))
    assert robot.joint_names == ["joint1", "joint2"]
    # q1 = -2 q3 + 0.4, so q3 = -0.5 q1 + 0.2
    (coupling,) = robot.mimic.couplings
    assert (coupling.follower, coupling.leader) == ("joint3", "joint1")
    assert (coupling.multiplier, coupling.offset) == pytest.approx((-0.5, 0.2))


def test_a_followers_friction_armature_and_limits_act_on_its_leader(write_urdf):
    text = with_mimics(
        chain_urdf(["revolute", "revolute", "prismatic"], damping=0.1, friction=0.3),
        [("joint3", "joint2", -2.0, 0.5)],
    )
    # joint3 in [-2, 2] m and 5 m/s: q2 = (q3 - 0.5) / -2 in [-0.75, 1.25], |dq2| <= 2.5
    robot = load(write_urdf, text)
    np.testing.assert_allclose(robot.damping, [0.1, 0.1 + 4 * 0.1])
    np.testing.assert_allclose(robot.coulomb_friction, [0.3, 0.3 + 2 * 0.3])
    lower, upper = robot.position_limits()
    np.testing.assert_allclose(lower, [-2, -0.75])
    np.testing.assert_allclose(upper, [2, 1.25])
    np.testing.assert_allclose(robot.velocity_limit, [5, 2.5])
    free, q0 = robot.uncoupled()
    free.armature = np.array([0.0, 0.01, 0.02])
    heavy = pinadapt.Robot("x", free, robot.files, q0, robot.couplings)
    np.testing.assert_allclose(heavy.model.armature, [0.0, 0.01 + 4 * 0.02])
    # and M includes it: the coupled M's (1, 1) entry grows by exactly 0.01 + 4 x 0.02
    assert heavy.mass_matrix(heavy.q0)[1, 1] - robot.mass_matrix(robot.q0)[1, 1] == pytest.approx(
        0.09
    )


def test_holding_a_leader_holds_its_followers_and_a_follower_alone_is_refused():
    robot = pinadapt.load_robot("panda")
    held = robot.with_locked_joints(["panda_finger_joint1"])
    assert held.nv == 7 and held.mimic is None
    with pytest.raises(InputError, match="'panda_finger_joint2' moves with 'panda_finger_joint1'"):
        robot.with_locked_joints(["panda_finger_joint2"])


def test_copies_keep_the_coupling(rng):
    robot = pinadapt.load_robot("panda")
    heavier = robot.with_payload(1.0, "panda_link7").with_scaled_inertia(2.0)
    assert heavier.nv == robot.nv == 8 and heavier.couplings == robot.couplings
    np.testing.assert_array_equal(heavier.q0, robot.q0)
    q = robot.integrate(robot.q0, rng.uniform(-1, 1, 8))
    assert np.all(np.diag(heavier.mass_matrix(q)) > np.diag(robot.mass_matrix(q)))


@pytest.mark.parametrize("seed", range(4))
def test_the_compiled_forms_run_random_coupled_robots_as_the_python_ones(write_urdf, seed):
    """Random chains with mimic joints (chains of them, a leader after its follower, a
    continuous joint), K(q) = k M(q): the compiled controller's torque and estimates and the
    compiled plant's state equal the Python ones to a few ulps.
    """
    pytest.importorskip("pinadapt_compiled")
    rng = np.random.default_rng(seed)
    robot = load(write_urdf, random_coupled_urdf(rng)[0])
    assert robot.mimic is not None
    gains = dict(K=InertiaScaledGain(10.0), Lambda=5.0)
    fast = pinadapt.AdaptiveController(robot, "exponential", compiled=True, **gains)
    slow = pinadapt.AdaptiveController(robot, "exponential", compiled=False, **gains)
    assert fast.compiled
    for _ in range(5):
        q = robot.integrate(robot.q0, rng.uniform(-1, 1, robot.nv))
        q_des = robot.integrate(q, 0.1 * rng.standard_normal(robot.nv))
        dq, dq_des, ddq_des = rng.standard_normal((3, robot.nv))
        tau = fast.step(q, dq, q_des, dq_des, ddq_des, 1e-3)
        expected = slow.step(q, dq, q_des, dq_des, ddq_des, 1e-3)
        np.testing.assert_allclose(tau, expected, rtol=0, atol=4e-15 * (1 + abs(expected).max()))
    np.testing.assert_allclose(fast.estimator.estimate, slow.estimator.estimate, atol=1e-13)
    plants = [pinadapt.Plant(robot, compiled=choice) for choice in (True, False)]
    assert plants[0].compiled and not plants[1].compiled
    for a in rng.standard_normal((100, robot.nv)):
        tau = a - 5.0 * plants[1].dq
        for plant in plants:
            plant.advance(tau, 1e-3)
    np.testing.assert_allclose(plants[0].q, plants[1].q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(plants[0].dq, plants[1].dq, rtol=0, atol=1e-12)


def test_the_regressor_without_the_map_refuses_mimic_joints():
    with pytest.raises(InputError, match="mimic joints"):
        SlotineLiRegressor(pinadapt.load_robot("panda").model)


def test_pinocchio_mimic_crba_drifts_on_a_reused_data(write_urdf):
    """Why pinadapt does not call Pinocchio's CRBA on a mimic model: a second call with the
    same Data gives another M (Pinocchio 4.1.0). When this fails, Pinocchio is fixed and the
    mimic model's own CRBA can be used again.
    """
    rng = np.random.default_rng(0)
    robot = load(write_urdf, random_coupled_urdf(rng)[0])
    data = robot.model.createData()
    q = robot.integrate(robot.q0, rng.uniform(-1, 1, robot.nv))
    fresh = pin.crba(robot.model, robot.model.createData(), q)
    pin.crba(robot.model, data, robot.integrate(q, np.ones(robot.nv)))
    assert np.abs(pin.crba(robot.model, data, q) - fresh).max() > 1e-3
    np.testing.assert_allclose(robot.mass_matrix(q), fresh, atol=1e-12)


@pytest.mark.parametrize(
    "coupling, pattern",
    [
        (Coupling("joint2", "nope"), "leader 'nope' is not a joint"),
        (Coupling("joint1", "joint2", float("nan")), "is not finite"),
    ],
)
def test_couplings_given_from_python_are_checked(write_urdf, coupling, pattern):
    free, q0 = load(write_urdf, chain_urdf(["revolute", "revolute", "continuous"])).uncoupled()
    with pytest.raises(InputError, match=pattern):
        pinadapt.Robot("x", free, None, q0, [coupling])
    with pytest.raises(InputError, match="'joint3' is not a joint of one coordinate"):
        pinadapt.Robot("x", free, None, q0, [Coupling("joint3", "joint1")])
    with pytest.raises(InputError, match="coupled twice"):
        pinadapt.Robot("x", free, None, q0, [Coupling("joint2", "joint1")] * 2)


def test_a_singular_mass_matrix_gives_nan_not_a_linear_algebra_error(write_urdf):
    """A coupled chain whose leader and follower move no mass: the acceleration is NaN (the
    plant then stops with its own message), as Pinocchio's ABA gives non-finite numbers.
    """
    text = with_mimics(
        chain_urdf(
            ["revolute"] * 3,
            masses=[2.0, 0.0, 0.0],
            inertias=[(0.02, 0.03, 0.04)] + [(0, 0, 0)] * 2,
        ),
        [("joint3", "joint2", 1.0, 0.0)],
    )
    robot = load(write_urdf, text)
    a = robot.mimic.acceleration(robot.q0, np.zeros(2), np.ones(2))
    assert np.isnan(a).all()
    # non-finite inputs give non-finite numbers too, not a linear-algebra error
    panda = pinadapt.load_robot("panda")
    zero, nan = np.zeros(8), np.full(8, np.nan)
    assert not np.isfinite(panda.mimic.acceleration(panda.q0, zero, nan)).any()
    assert not np.isfinite(panda.mimic.acceleration(nan, zero, zero)).all()


def limited(text, joint, limit):
    """``text`` with the <limit> of ``joint`` replaced by ``limit`` (its attributes)."""
    text, count = re.subn(
        rf'(<joint name="{joint}" .*?)<limit [^>]*/>', rf"\1<limit {limit}/>", text, flags=re.S
    )
    assert count == 1
    return text


def test_limits_carry_only_where_the_follower_declares_them(write_urdf):
    text = chain_urdf(["revolute"] * 8)
    # joint2 = joint1 (a = 1): a narrower range and a slower speed than its leader's
    text = limited(text, "joint2", 'lower="-1" upper="0.5" effort="100" velocity="0.5"')
    # joint4 = joint3: no speed limit (0) and no range (lower = upper): its leader keeps its own
    text = limited(text, "joint4", 'lower="0" upper="0" effort="100" velocity="0"')
    # joint6 = joint5: the leader is the slower one (0.5 against 2), the follower has no range
    text = limited(text, "joint5", 'lower="-2" upper="2" effort="100" velocity="0.5"')
    text = limited(text, "joint6", 'lower="0" upper="0" effort="100" velocity="2"')
    # joint8 = joint7: the leader has no speed limit (0), the follower's (3) becomes its
    text = limited(text, "joint7", 'lower="-2" upper="2" effort="100" velocity="0"')
    text = limited(text, "joint8", 'lower="-2" upper="2" effort="100" velocity="3"')
    # joint7 ... none: joint1's group and the others are led by their first joint (no note)
    text = with_mimics(
        text,
        [
            ("joint2", "joint1", 1.0, 0.0),
            ("joint4", "joint3", 1.0, 0.0),
            ("joint6", "joint5", 1.0, 0.0),
            ("joint8", "joint7", 1.0, 0.0),
        ],
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", URDFWarning)  # nothing unusual: no warning at all
        robot = pinadapt.load_robot(write_urdf(text))
    np.testing.assert_allclose(robot.velocity_limit, [0.5, 5, 0.5, 3])
    lower, upper = robot.position_limits()
    np.testing.assert_allclose(lower, [-1, -2, -2, -2])
    np.testing.assert_allclose(upper, [0.5, 2, 2, 2])


def test_a_group_is_led_by_its_first_joint_in_the_model_not_by_name(write_urdf):
    """The model's first joint is named 'z_first': it follows joint3 and coordinates both."""
    text = with_mimics(chain_urdf(["revolute"] * 3), [("joint1", "joint3", 2.0, 0.0)])
    text = text.replace('"joint1"', '"z_first"')
    with pytest.warns(URDFWarning, match="coordinated by 'z_first'"):
        robot = pinadapt.load_robot(write_urdf(text))
    assert robot.joint_names == ["z_first", "joint2"]


def test_a_held_follower_before_its_leader_stays_independent(write_urdf):
    """joint1 = 0 x joint3 + 0.3 comes first in the model: Pinocchio cannot make it follow
    a later joint, and no other joint of the group can lead it; it moves on its own.
    """
    text = with_mimics(
        chain_urdf(["revolute"] * 3),
        [("joint1", "joint3", 0.0, 0.3), ("joint2", "joint3", -1.0, 0.0)],
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = pinadapt.load_robot(write_urdf(text))
    said = " | ".join(str(w.message) for w in caught if w.category is URDFWarning)
    assert "joint 'joint1' ignored: it holds joint 'joint1' at 0.3 (multiplier 0)" in said
    assert "comes before its group's joint 'joint2' in the model" in said
    assert "follow 'joint3' by <mimic> are coordinated by 'joint2'" in said
    assert robot.joint_names == ["joint1", "joint2"]
    (coupling,) = robot.mimic.couplings
    assert (coupling.follower, coupling.leader, coupling.multiplier) == ("joint3", "joint2", -1.0)


def test_the_motion_notes_name_each_coordinate_once():
    """Panda's fingers: the motion is fitted to the first finger's coordinate, and the notes
    say so once, under its name (the second finger has no coordinate of its own).
    """
    from pinadapt.sim.limits import fit_excursion

    panda = pinadapt.load_robot("panda")
    excursion = fit_excursion(panda, panda.q0, 0.5, np.ones(panda.nv))
    said = " | ".join(excursion.notes)
    assert "panda_finger_joint1: moves" in said
    assert "panda_finger_joint2" not in said
    assert len(excursion.notes) == len(set(excursion.notes))


def test_the_plant_integrates_a_coupled_robot():
    """One 1 ms period of Panda's internal plant from rest: the speed it gains is the
    acceleration of Pinocchio's mimic inverse dynamics (a fresh Data) times dt, to O(dt^2).
    """
    panda = pinadapt.load_robot("panda")
    plant = pinadapt.Plant(panda, compiled=False)
    tau = np.linspace(1.0, 3.0, panda.nv)
    data = panda.model.createData()
    M = (
        np.column_stack(
            [
                pin.rnea(panda.model, panda.model.createData(), panda.q0, np.zeros(8), e)
                for e in np.eye(8)
            ]
        )
        - pin.rnea(panda.model, data, panda.q0, np.zeros(8), np.zeros(8))[:, None]
    )
    bias = pin.rnea(panda.model, panda.model.createData(), panda.q0, np.zeros(8), np.zeros(8))
    expected = np.linalg.solve(M, tau - bias)
    plant.advance(tau, 1e-3)
    np.testing.assert_allclose(plant.dq / 1e-3, expected, rtol=2e-2, atol=1e-2)


def test_an_inertia_scaled_gain_on_a_coupled_robot_is_k_times_its_coupled_mass_matrix(
    write_urdf,
):
    """K(q) = k M(q) with M of the coupled robot: with no model term (zero estimates, law
    'none') and e = 0 the torque is K(q) sigma, and sigma' K sigma / (2 k) is the kinetic
    energy of Pinocchio's model without mimic joints moving at sigma (solved by hand)."""
    from pinadapt.controller import InertiaScaledGain

    rng = np.random.default_rng(11)
    text, mimics = random_coupled_urdf(rng)
    robot = load(write_urdf, text)
    with captured_output():
        free = pin.buildModelFromXML(text)
    free_data = free.createData()
    k, nv = 30.0, robot.nv
    ctrl = pinadapt.AdaptiveController(
        robot,
        "none",
        K=InertiaScaledGain(k),
        Lambda=2.0,
        initial_parameters=np.zeros(robot.parameters().size),
    )
    for _ in range(2):
        q = robot.integrate(robot.q0, rng.uniform(-1, 1, nv))
        dq, sigma, ddq_des = rng.normal(size=(3, nv))
        tau = ctrl.step(q, dq, q, dq + sigma, ddq_des, 1e-3)
        np.testing.assert_allclose(tau, ctrl.gain_at(q) @ sigma, rtol=1e-12, atol=1e-12)
        qf, vf = free_state(free, by_hand(robot, mimics, q, sigma))
        kinetic = pin.computeKineticEnergy(free, free_data, qf, vf)
        assert sigma @ tau / (2 * k) == pytest.approx(kinetic, rel=1e-10)
