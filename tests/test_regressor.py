"""The Slotine-Li regressor against Pinocchio's own M, C, g, and the friction regressor."""

import numpy as np
import pinocchio as pin
import pytest

import pinadapt
from helpers import chain_urdf, full_mass_matrix, random_state
from pinadapt.model.friction import friction_regressor, sign
from pinadapt.model.regressor import INERTIAL_FIELDS

ROBOTS_BY_KIND = {
    "two_link": "two_link",
    "ur5": "ur5",
    "continuous (nq != nv)": "double_pendulum_continuous",
    "continuous and revolute (bravo7)": "bravo7_no_ee",
    "prismatic fingers (panda)": "panda",
    "armature (talos_arm)": "talos_arm",
}


@pytest.fixture(scope="module", params=list(ROBOTS_BY_KIND), ids=list(ROBOTS_BY_KIND))
def robot(request):
    return pinadapt.load_robot(ROBOTS_BY_KIND[request.param])


def slotine_li_reference(robot, q, dq, dq_r, ddq_r, model=None):
    """M ddq_r + C(q, dq) dq_r + g from crba, computeCoriolisMatrix, computeGeneralizedGravity."""
    model = model or robot.model
    data = model.createData()
    M = full_mass_matrix(model, data, q)
    C = pin.computeCoriolisMatrix(model, data, q, dq)
    g = pin.computeGeneralizedGravity(model, data, q)
    return M @ ddq_r + C @ dq_r + g


def test_regressor_identity_at_random_states(robot, rng):
    for _ in range(5):
        q, dq, dq_r, ddq_r = random_state(robot, rng)
        Y = robot.regressor(q, dq, dq_r, ddq_r)
        assert Y.shape == (robot.nv, robot.n_parameters)
        expected = slotine_li_reference(robot, q, dq, dq_r, ddq_r)
        scale = 1.0 + np.abs(expected).max()
        np.testing.assert_allclose(Y @ robot.parameters(), expected, atol=1e-11 * scale)


def test_regressor_is_linear_in_parameters_of_another_model(robot, rng):
    """Y depends only on kinematics: with random inertias, Y @ new parameters == new M, C, g."""
    model = robot.model.copy()
    for j in range(1, model.njoints):
        model.inertias[j] = pin.Inertia.Random()
    armature = robot.dynamics_regressor.with_armature
    model.armature = np.abs(rng.standard_normal(model.nv)) if armature else model.armature
    other = pinadapt.Robot(robot.name, model, robot.files, robot.q0)
    q, dq, dq_r, ddq_r = random_state(robot, rng)
    Y = robot.regressor(q, dq, dq_r, ddq_r)
    expected = slotine_li_reference(robot, q, dq, dq_r, ddq_r, model=model)
    np.testing.assert_allclose(
        Y @ other.parameters(), expected, atol=1e-10 * (1 + abs(expected).max())
    )


def test_regressor_with_dq_r_equal_dq_gives_rnea(robot, rng):
    q, dq, _, ddq = random_state(robot, rng)
    Y = robot.regressor(q, dq, dq, ddq)
    tau = pin.rnea(robot.model, robot.model.createData(), q, dq, ddq)
    np.testing.assert_allclose(Y @ robot.parameters(), tau, atol=1e-10 * (1 + abs(tau).max()))


def test_armature_enters_the_parameters_and_the_mass_matrix():
    robot = pinadapt.load_robot("talos_arm")
    assert robot.dynamics_regressor.with_armature
    np.testing.assert_allclose(robot.parameters()[-robot.nv :], robot.model.armature)
    names = robot.parameter_names()
    assert names[-robot.nv] == f"{robot.joint_names[0]}.armature"
    assert len(names) == len(set(names)) == robot.n_parameters == 10 * robot.nv + robot.nv
    assert names[:10] == [f"{robot.joint_names[0]}.{field}" for field in INERTIAL_FIELDS]
    q = robot.q0
    without = robot.model.copy()
    without.armature = np.zeros(robot.nv)
    difference = robot.mass_matrix(q) - full_mass_matrix(without, without.createData(), q)
    np.testing.assert_allclose(difference, np.diag(robot.model.armature), atol=1e-12)


def test_prismatic_chain_from_a_user_urdf(write_urdf, rng):
    robot = pinadapt.load_robot(write_urdf(chain_urdf(["revolute", "prismatic", "continuous"])))
    assert (robot.nq, robot.nv) == (4, 3)
    q, dq, dq_r, ddq_r = random_state(robot, rng)
    expected = slotine_li_reference(robot, q, dq, dq_r, ddq_r)
    np.testing.assert_allclose(
        robot.regressor(q, dq, dq_r, ddq_r) @ robot.parameters(),
        expected,
        atol=1e-11 * (1 + abs(expected).max()),
    )


def test_mdot_minus_2c_is_skew_along_a_trajectory(ur5):
    """x' (Mdot - 2 C) x = 0 with pinadapt's own terms: C(q, dq) x from the regressor
    (Y(q, dq, x, 0) pi - g), Mdot by central differences of robot.mass_matrix along q(t)."""
    pi, h = ur5.parameters(), 1e-6
    zero = np.zeros(6)
    x = np.linspace(-1.0, 1.0, 6)
    for t in np.linspace(0.0, 2.0, 7):
        q_of = lambda s: ur5.q0 + np.sin(np.arange(1, 7) * s)  # noqa: E731
        q = q_of(t)
        dq = np.arange(1, 7) * np.cos(np.arange(1, 7) * t)
        Mdot = (ur5.mass_matrix(q_of(t + h)) - ur5.mass_matrix(q_of(t - h))) / (2 * h)
        gravity = ur5.regressor(q, zero, zero, zero) @ pi
        C_x = ur5.regressor(q, dq, x, zero) @ pi - gravity
        C_dq = ur5.regressor(q, dq, dq, zero) @ pi - gravity
        scale = 1 + abs(x @ Mdot @ x)
        assert abs(x @ Mdot @ x - 2 * x @ C_x) < 1e-6 * scale
        # dq' Mdot dq = 2 dq' C dq: the kinetic energy's rate without gravity or torque
        assert abs(dq @ Mdot @ dq - 2 * dq @ C_dq) < 1e-6 * (1 + abs(dq @ Mdot @ dq))
        assert abs(x @ C_x) > 1e-3  # not trivially zero


def test_friction_regressor_gives_viscous_plus_coulomb(two_link):
    dq_r = np.array([0.7, -0.2])
    beta = np.array([11.0, 1.0, 5.0, 1.0])
    Yf = two_link.friction_regressor(dq_r)
    assert Yf.shape == (2, 4)
    np.testing.assert_allclose(Yf @ beta, [11 * 0.7 + 5, 1 * -0.2 - 1])
    np.testing.assert_array_equal(friction_regressor(np.zeros(2)), np.zeros((2, 4)))


def test_smooth_sign_tends_to_sign_and_is_odd():
    x = np.array([-1.0, -1e-2, 0.0, 1e-2, 1.0])
    np.testing.assert_allclose(sign(x, width=1e-6), np.sign(x), atol=1e-12)
    np.testing.assert_allclose(sign(x, 0.5), -sign(-x, 0.5))
    assert sign(np.array([0.5]), 0.5)[0] == pytest.approx(np.tanh(1.0))


@pytest.mark.parametrize("width", [1e-320, 1e-300, 1e-3, 1.0, 1e308])
def test_smooth_sign_equals_tanh_without_overflow_for_any_width(width):
    """tanh(x / width), even where x / width overflows (a subnormal width): no warning."""
    x = np.array([-1e300, -2.5, -1e-310, 0.0, 3e-321, 0.7, 1e308])
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        got = sign(x, width)
    with np.errstate(over="ignore"):
        want = np.tanh(x / width)
    np.testing.assert_array_equal(got, want)


def test_parameters_follow_pinocchio_order(two_link):
    p = two_link.parameters()
    assert p.shape == (20,)
    np.testing.assert_allclose(p[:10], two_link.model.inertias[1].toDynamicParameters())
    assert p[0] == 10.0 and p[10] == 5.0
    assert p[2] == pytest.approx(10 * 0.5)  # m1 * c_y, the link lies along +y
    assert two_link.parameter_names()[:2] == ["joint1.m", "joint1.mcx"]


def test_two_call_form_equals_three_call_form_and_reference(robot, rng):
    """Y = 2 Yt(q, (dq + dq_r)/(2 sqrt 2), ddq_r) - Yt(q, (dq - dq_r)/2, ddq_r) is the
    three-call polarisation up to rounding, and both give M ddq_r + C dq_r + g.
    """
    three = pinadapt.model.regressor.SlotineLiRegressor(robot.model, calls=3)
    worst = 0.0
    for _ in range(20):
        q, dq, dq_r, ddq_r = random_state(robot, rng)
        Y2 = robot.dynamics_regressor(q, dq, dq_r, ddq_r)
        Y3 = three(q, dq, dq_r, ddq_r)
        worst = max(worst, np.abs(Y2 - Y3).max() / np.abs(Y3).max())
        expected = slotine_li_reference(robot, q, dq, dq_r, ddq_r)
        scale = 1.0 + np.abs(expected).max()
        np.testing.assert_allclose(Y3 @ robot.parameters(), expected, atol=1e-11 * scale)
    assert worst < 1e-13, worst  # measured: at most 1.9e-15 (panda) over 200 states


def test_regressor_calls_must_be_two_or_three(two_link):
    with pytest.raises(pinadapt.InputError, match="calls must be 2 or 3"):
        pinadapt.model.regressor.SlotineLiRegressor(two_link.model, calls=4)
