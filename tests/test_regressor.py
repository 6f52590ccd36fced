"""The Slotine-Li regressor against Pinocchio's own M, C, g, and the friction regressor."""

import numpy as np
import pinocchio as pin
import pytest

import pinadapt
from helpers import chain_urdf, full_mass_matrix, random_state
from pinadapt.model.friction import friction_regressor, sign
from pinadapt.model.regressor import INERTIAL_FIELDS, SlotineLiRegressor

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
    """M ddq_r + C(q, dq) dq_r + g from crba, computeCoriolisMatrix, computeGeneralizedGravity.

    For mimic joints, on the model without them through G (Pinocchio 4.1's Coriolis matrix
    of a mimic model is not the Christoffel form: Mdot - 2C is not skew there).
    """
    model = model or (robot.model if robot.mimic is None else robot.mimic.free)
    if robot.mimic is not None:
        G = robot.mimic.G
        q, dq, dq_r, ddq_r = robot.mimic.configuration(q), G @ dq, G @ dq_r, G @ ddq_r
    data = model.createData()
    M = full_mass_matrix(model, data, q)
    C = pin.computeCoriolisMatrix(model, data, q, dq)
    g = pin.computeGeneralizedGravity(model, data, q)
    tau = M @ ddq_r + C @ dq_r + g
    return tau if robot.mimic is None else robot.mimic.G.T @ tau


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
    free, q0 = robot.uncoupled()
    model = free.copy()
    for j in range(1, model.njoints):
        model.inertias[j] = pin.Inertia.Random()
    armature = robot.dynamics_regressor.with_armature
    model.armature = np.abs(rng.standard_normal(model.nv)) if armature else model.armature
    other = pinadapt.Robot(robot.name, model, robot.files, q0, robot.couplings)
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
    """Y = Yt(q, (dq + dq_r)/2, ddq_r) - Yt0(q, (dq - dq_r)/2, 0) (Yt0 without gravity) is
    the three-call polarisation up to rounding, and both give M ddq_r + C dq_r + g.
    """
    three = pinadapt.model.regressor.SlotineLiRegressor(robot.model, calls=3, mimic=robot.mimic)
    worst = 0.0
    for _ in range(20):
        q, dq, dq_r, ddq_r = random_state(robot, rng)
        Y2 = robot.dynamics_regressor(q, dq, dq_r, ddq_r)
        Y3 = three(q, dq, dq_r, ddq_r)
        worst = max(worst, np.abs(Y2 - Y3).max() / np.abs(Y3).max())
        expected = slotine_li_reference(robot, q, dq, dq_r, ddq_r)
        scale = 1.0 + np.abs(expected).max()
        np.testing.assert_allclose(Y3 @ robot.parameters(), expected, atol=1e-11 * scale)
    assert worst < 1e-13, worst  # measured: at most 1.1e-15 (talos_arm) over 200 states


def test_regressor_calls_must_be_two_or_three(two_link):
    with pytest.raises(pinadapt.InputError, match="calls must be 2 or 3"):
        pinadapt.model.regressor.SlotineLiRegressor(two_link.model, calls=4)


def _scales_from_parameters(pi, n_bodies):
    """l per body from its dynamic parameters alone: m, m r (x3), m r^2 (x6) with
    r^2 = (I_xx + I_yy + I_zz) / (2 m) about the joint origin, m >= 1e-3 mean mass, r >= 1 cm."""
    body = pi[: 10 * n_bodies].reshape(n_bodies, 10)
    mass = np.maximum(body[:, 0], 1e-3 * body[:, 0].mean())
    radius = np.maximum(np.sqrt((body[:, 4] + body[:, 6] + body[:, 9]) / (2 * mass)), 0.01)
    return np.column_stack([mass] + 3 * [mass * radius] + 6 * [mass * radius**2]).reshape(-1)


def _centred_chain(masses, inertias):
    """A chain whose centres of mass sit at the joint origins (I_o = I_c)."""
    urdf = chain_urdf(["revolute", "prismatic", "revolute"], masses=masses, inertias=inertias)
    return urdf.replace('xyz="0.1 0.05 0.2"', 'xyz="0 0 0"')


def test_parameter_scales_are_mass_and_radius_of_gyration(write_urdf):
    """Centres of mass at the joint origins, so that r^2 = tr(I) / (2 m) has one reading."""
    inertias = [(0.02, 0.03, 0.04), (0.5, 0.6, 0.7), (0.001, 0.002, 0.002)]
    robot = pinadapt.load_robot(write_urdf(_centred_chain([2.0, 7.0, 0.5], inertias)))
    scales = robot.dynamics_regressor.parameter_scales()
    np.testing.assert_allclose(scales, _scales_from_parameters(robot.parameters(), 3), rtol=1e-12)
    assert scales[10:20] == pytest.approx([7.0] + 3 * [7.0 * (1.8 / 14) ** 0.5] + 6 * [0.9])


def test_parameter_scales_floor_a_light_body_and_a_point_mass(write_urdf):
    """A 1 ug link beside 10 kg ones takes 1e-3 x the mean mass; a near point mass takes
    r = 1 cm."""
    inertias = [(0.02, 0.03, 0.04), (1e-12, 1e-12, 1e-12), (1e-9, 1e-9, 1e-9)]
    robot = pinadapt.load_robot(write_urdf(_centred_chain([10.0, 1e-6, 10.0], inertias)))
    scales = robot.dynamics_regressor.parameter_scales()
    floor = 1e-3 * (10.0 + 1e-6 + 10.0) / 3
    assert scales[10:20] == pytest.approx([floor] + 3 * [floor * 0.01] + 6 * [floor * 1e-4])
    assert scales[20:30] == pytest.approx([10.0] + 3 * [0.1] + 6 * [1e-3])
    np.testing.assert_allclose(scales, _scales_from_parameters(robot.parameters(), 3), rtol=1e-12)


def test_armature_scale_is_its_own_value_or_the_smallest_other(ur5):
    model = ur5.model.copy()
    model.armature = np.array([0.2, 0.5, 2.0, 0.0, 0.0, 3.0])
    scales = SlotineLiRegressor(model).parameter_scales()[-6:]
    np.testing.assert_array_equal(scales, [0.2, 0.5, 2.0, 0.2, 0.2, 3.0])


@pytest.mark.parametrize("name", ["ur5", "talos_arm"])
def test_parameter_extents_are_the_robots_totals_per_field(name):
    """Each body's entry is the sum over bodies of that field's scale; armature: the sum."""
    regressor = pinadapt.load_robot(name).dynamics_regressor
    scales, extents = regressor.parameter_scales(), regressor.parameter_extents()
    n = regressor.n_inertial
    for body in range(n // 10):
        for field in range(10):
            assert extents[10 * body + field] == pytest.approx(scales[field:n:10].sum())
    np.testing.assert_allclose(extents[n:], scales[n:].sum())
    assert extents.shape == scales.shape


def test_joint_friction_from_the_urdf_and_into_a_given_array(write_urdf):
    robot = pinadapt.load_robot(
        write_urdf(chain_urdf(["revolute", "prismatic"], damping=0.3, friction=0.2))
    )
    friction = pinadapt.JointFriction.from_robot(robot, sign_width=0.1)
    np.testing.assert_allclose(friction.parameters, [0.3, 0.3, 0.2, 0.2])
    dq = np.array([0.05, -2.0])
    out = np.full(2, np.nan)
    assert friction.torque(dq, out=out) is out
    np.testing.assert_allclose(out, 0.3 * dq + 0.2 * np.tanh(dq / 0.1), rtol=1e-14)
    for width, expected in ((None, np.sign(dq)), (0.1, np.tanh(dq / 0.1))):
        into = np.full(2, np.nan)
        assert sign(dq, width, out=into) is into
        np.testing.assert_allclose(into, expected, rtol=1e-15)
    frictionless = pinadapt.JointFriction([0.0, 0.0], [0.0, 0.0])  # zero is allowed
    np.testing.assert_array_equal(frictionless.torque(dq), [0.0, 0.0])


def test_parameter_scales_of_an_offset_body_count_half_the_parallel_axis_shift(ur5):
    """r^2 = tr(I_c) / (2 m) + |c|^2 / 2, as the docstring says, on UR5's off-centre bodies."""
    scales = ur5.dynamics_regressor.parameter_scales()
    for j in range(1, ur5.model.njoints):
        body = ur5.model.inertias[j]
        m, c = body.mass, body.lever
        r2 = max(np.trace(body.inertia) / (2 * m) + c @ c / 2, 0.01**2)
        block = scales[10 * (j - 1) : 10 * j]
        assert block[0] == pytest.approx(m)
        assert block[1] == pytest.approx(m * np.sqrt(r2), rel=1e-12)
        assert block[4] == pytest.approx(m * r2, rel=1e-12)
    assert any(np.linalg.norm(ur5.model.inertias[j].lever) > 0.05 for j in range(1, 7))


def test_smooth_sign_is_computed_in_double_precision_for_any_input_type():
    """float32 (or integer) velocities give tanh(x / width) in double precision, as float64
    ones do, not a float32 approximation (error 1e-8)."""
    x32 = np.array([0.3, -0.1, 0.0, 2.0, -1e-3], dtype=np.float32)
    got = sign(x32, 0.7)
    assert got.dtype == np.float64
    np.testing.assert_allclose(got, np.tanh(x32.astype(float) / 0.7), rtol=1e-15, atol=0)
    np.testing.assert_array_equal(sign([1, -2, 0], 0.5), np.tanh([2.0, -4.0, 0.0]))
