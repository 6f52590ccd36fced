"""Base parameters: the identity Y_b pi_b == Y pi, stable counts, the paper's 2-link set."""

import numpy as np
import pinocchio as pin
import pytest

import pinadapt
from helpers import random_state
from pinadapt.model.base_parameters import random_states, stacked_regressor
from pinadapt.studies import paper
from test_regressor import ROBOTS_BY_KIND


@pytest.fixture(scope="module", params=list(ROBOTS_BY_KIND), ids=list(ROBOTS_BY_KIND))
def robot(request):
    return pinadapt.load_robot(ROBOTS_BY_KIND[request.param])


def test_base_regressor_reproduces_the_torque_at_fresh_states(robot, rng):
    base = robot.base_parameters()
    Yb = base.regressor_of()
    pi = robot.parameters()
    # Another parameter vector too: the identity holds for every pi, not only the nominal.
    other = pi * rng.uniform(0.5, 1.5, pi.size)
    for _ in range(5):
        state = random_state(robot, rng, spread=3.0)
        Y = robot.regressor(*state)
        scale = 1 + np.abs(Y @ pi).max()
        np.testing.assert_allclose(Yb(*state) @ base.base(pi), Y @ pi, atol=1e-9 * scale)
        np.testing.assert_allclose(Yb(*state) @ base.base(other), Y @ other, atol=1e-9 * scale)
        # Back to standard coordinates: the same torque.
        np.testing.assert_allclose(
            Y @ base.standard(base.base(other), pi), Y @ other, atol=1e-9 * scale
        )
    # The base columns are independent: full column rank on fresh states.
    W = stacked_regressor(Yb, robot.model, 50, rng)
    assert np.linalg.matrix_rank(W / np.linalg.norm(W, axis=0)) == base.rank


def test_the_null_space_is_what_no_torque_sees_at_fresh_states(robot, rng):
    base = robot.base_parameters()
    p, n_inertial = base.n_standard, robot.dynamics_regressor.n_inertial
    W = stacked_regressor(robot.dynamics_regressor, robot.model, 60, rng)  # fresh states
    norms = np.linalg.norm(W, axis=0)
    raw = W.copy()
    W[:, norms <= 1e-12 * norms.max()] = 0.0  # round-off columns (Panda's fingers) are zero
    norms[norms <= 1e-12 * norms.max()] = 1.0
    for within, N in ((p, base.null_space()), (n_inertial, base.null_space(n_inertial))):
        # the directions of the first `within` parameters that W never sees, by SVD
        inside = W[:, :within] / norms[:within]
        dimension = within - np.linalg.matrix_rank(inside, tol=1e-9 * np.abs(inside).max())
        assert N.shape == (p, dimension)
        assert np.linalg.matrix_rank(N / np.linalg.norm(N, axis=0)) == dimension
        np.testing.assert_array_equal(N[within:], 0.0)
        np.testing.assert_allclose(raw @ N, 0.0, atol=1e-9 * np.abs(raw).max() * np.abs(N).max())
    assert base.null_space().shape[1] == p - base.rank


def test_counts_are_stable_under_seed_and_samples(robot):
    counts = {
        robot.base_parameters(samples=s, seed=k).rank for s, k in ((40, 1), (200, 0), (300, 7))
    }
    assert len(counts) == 1
    assert robot.base_parameters().rank < robot.n_parameters


def test_known_counts(ur5, two_link):
    assert (ur5.n_parameters, ur5.base_parameters().rank) == (60, 36)
    assert two_link.base_parameters().rank == 6


def test_names_read_as_combinations(ur5):
    names = ur5.base_parameters().names()
    assert len(names) == 36
    # The shoulder's lift moment carries every distal mass at the upper arm's length 0.425 m.
    assert any("0.425 elbow_joint.m" in name for name in names)


def test_two_link_base_set_relates_to_the_papers_six_parameters(two_link, rng):
    """Ours are 6: pi1, pi2, pi4 + pi5 (one column in the paper too), pi6 (with pi3 = l1 pi6:
    the paper's Y3 and Y6 are one base column, l1 Y3 + Y6) and the two first moments
    across the links, which the paper sets to zero (its centres of mass lie on the links).
    """
    base = two_link.base_parameters()
    Yb, Yp = base.regressor_of(), paper.TwoLinkPaperRegressor()
    states = [random_state(two_link, rng, spread=3.0) for _ in range(40)]
    Wb = np.vstack([Yb(*s) for s in states])
    Wp = np.vstack([Yp(*s) for s in states])
    l1 = paper.TABLE1["l1"]
    columns = np.column_stack([Wp[:, 0], Wp[:, 1], Wp[:, 3], l1 * Wp[:, 2] + Wp[:, 5]])
    T = np.linalg.lstsq(Wb, columns, rcond=None)[0]
    np.testing.assert_allclose(Wb @ T, columns, atol=1e-10 * np.abs(Wp).max())
    pi = Yp.parameters()
    values = dict(zip(base.names(), base.base(two_link.parameters()), strict=True))
    np.testing.assert_allclose(values["joint1.Ixx + joint2.m"], pi[0], rtol=1e-3)  # pi1
    np.testing.assert_allclose(values["joint2.Ixx"], pi[1], rtol=1e-3)  # pi2
    np.testing.assert_allclose(values["joint1.mcy + joint2.m"], pi[3] + pi[4], rtol=1e-9)
    np.testing.assert_allclose(values["joint2.mcy"], pi[5], rtol=1e-9)  # = pi3 / l1
    assert abs(values["joint1.mcz"]) < 1e-12 and abs(values["joint2.mcz"]) < 1e-12  # none
    # The paper's pi4 and pi5 share a column: it has 5 identifiable combinations, ours 6.
    assert np.linalg.matrix_rank(Wp) == 5 and base.rank == 6


def test_controller_in_base_coordinates_gives_the_same_first_torque(ur5):
    state = dict(q_des=ur5.q0 + 0.1, dq_des=np.ones(6), ddq_des=np.ones(6), dt=1e-3)
    torques = [
        pinadapt.AdaptiveController(ur5, "slotine-li", K=10, Lambda=5, regressor=reg).step(
            ur5.q0, np.zeros(6), **state
        )
        for reg in (None, ur5.base_parameters().regressor_of())
    ]
    np.testing.assert_allclose(torques[0], torques[1], atol=1e-10)


def test_bad_arguments_are_input_errors(ur5):
    with pytest.raises(pinadapt.InputError, match="tolerance"):
        ur5.base_parameters(tolerance=2.0)
    with pytest.raises(pinadapt.InputError, match="shape"):
        ur5.base_parameters().base(np.zeros(3))


class _ScaledColumns:
    """A regressor whose columns are the standard ones times fixed factors (other units)."""

    def __init__(self, regressor, factors):
        self.inner, self.factors = regressor, factors
        self.nv, self.n_parameters = regressor.nv, regressor.n_parameters

    def parameter_names(self):
        return self.inner.parameter_names()

    def __call__(self, q, dq, dq_r, ddq_r, out=None):
        Y = self.inner(q, dq, dq_r, ddq_r) * self.factors
        if out is None:
            return Y
        out[:] = Y
        return out


class _NoEffect(_ScaledColumns):
    """A regressor that is zero at every state: parameters with no effect at all."""

    def __call__(self, q, dq, dq_r, ddq_r, out=None):
        return np.zeros((self.nv, self.n_parameters))


def test_samples_and_tolerance_bounds(two_link):
    """samples >= 1 and 0 < tolerance < 1, each bound itself included or excluded."""
    assert two_link.base_parameters(samples=1).rank <= 2  # one state: at most nv rows
    for samples, tolerance in ((0, 1e-10), (1, 0.0), (1, 1.0)):
        with pytest.raises(pinadapt.InputError, match="samples"):
            two_link.base_parameters(samples=samples, tolerance=tolerance)


def test_rank_decision_does_not_depend_on_the_columns_units(ur5, rng):
    """Columns multiplied by 1e-4..1e4 (other units, pi' = pi / factors): the same rank,
    pivots normalised to the first, and Y_b' pi_b' == Y pi at fresh states."""
    factors = 10.0 ** rng.uniform(-4, 4, ur5.n_parameters)
    scaled = pinadapt.model.base_parameters.BaseParameters(
        _ScaledColumns(ur5.dynamics_regressor, factors), ur5.model, samples=60
    )
    assert scaled.rank == ur5.base_parameters().rank == 36
    assert scaled.pivots[0] == pytest.approx(1.0, abs=1e-12)
    assert np.all(scaled.pivots <= 1.0 + 1e-12)
    pi = ur5.parameters()
    pi_b, Yb = scaled.base(pi / factors), scaled.regressor_of()
    for _ in range(3):
        state = random_state(ur5, rng, spread=3.0)
        tau = ur5.regressor(*state) @ pi
        np.testing.assert_allclose(Yb(*state) @ pi_b, tau, atol=1e-8 * (1 + np.abs(tau).max()))


def test_a_regressor_with_no_effect_has_no_base_parameters(ur5):
    base = pinadapt.model.base_parameters.BaseParameters(
        _NoEffect(ur5.dynamics_regressor, None), ur5.model, samples=3
    )
    assert base.rank == 0 and base.to_base.shape == (0, ur5.n_parameters)
    np.testing.assert_array_equal(base.pivots, 0.0)
    np.testing.assert_array_equal(base.dependent, np.arange(ur5.n_parameters))


def test_standard_of_a_batch_is_row_by_row(ur5, rng):
    base = ur5.base_parameters()
    pi = ur5.parameters()
    batch = base.base(pi) * rng.uniform(0.5, 1.5, (4, base.rank))
    rows = np.array([base.standard(b, pi) for b in batch])
    np.testing.assert_allclose(base.standard(batch, pi), rows, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rows @ base.to_base.T, batch, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(rows[:, base.dependent], np.tile(pi[base.dependent], (4, 1)))


def test_base_scales_and_extents_add_what_each_base_parameter_absorbs(ur5):
    base = ur5.base_parameters()
    Yb, Y = base.regressor_of(), ur5.dynamics_regressor
    for combined, standard in (
        (Yb.parameter_scales(), Y.parameter_scales()),
        (Yb.parameter_extents(), Y.parameter_extents()),
    ):
        expected = [
            standard[column]
            + sum(abs(base.beta[row, k]) * standard[j] for k, j in enumerate(base.dependent))
            for row, column in enumerate(base.independent)
        ]
        np.testing.assert_allclose(combined, expected, rtol=1e-12)
        assert np.all(combined >= standard[base.independent])
        assert np.any(combined > standard[base.independent])


def test_base_regressor_writes_into_out(ur5, rng):
    Yb = ur5.base_parameters().regressor_of()
    state = random_state(ur5, rng)
    out = np.full((6, Yb.n_parameters), np.nan)
    assert Yb(*state, out=out) is out
    np.testing.assert_array_equal(out, Yb(*state))
    np.testing.assert_array_equal(out, ur5.regressor(*state)[:, Yb.base_parameters.independent])


def test_random_states_respect_finite_limits_only(ur5):
    """Narrow finite limits hold every sample; infinite or huge ranges give q within +-pi
    of the neutral configuration."""
    model = pin.Model(ur5.model)
    low, high = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    low[:3], high[:3] = [0.1, -0.3, 0.5], [0.2, -0.2, 0.6]  # the first joint among them
    low[3], high[3] = -np.inf, np.inf
    low[4], high[4] = -1e7, 1e7
    model.lowerPositionLimit, model.upperPositionLimit = low, high
    rng = np.random.default_rng(3)
    q = np.array([s[0] for s in random_states(model, 200, rng)])
    assert np.all((q[:, :3] >= low[:3]) & (q[:, :3] <= high[:3]))
    assert np.all(np.abs(q[:, 3:5]) <= np.pi) and np.abs(q[:, 3:5]).max() > 2.5
    # The last joint keeps its finite +-2 pi: sampled over all of it, beyond +-pi.
    assert np.all(np.abs(q[:, 5]) <= 2 * np.pi) and np.abs(q[:, 5]).max() > 4.0


def test_a_joint_declared_without_limits_is_sampled_over_a_turn():
    """double_pendulum's URDF gives its revolute joints lower == upper == 0 (no limits, as
    Robot.position_limits reads it): its base parameters are those of the same arm with
    continuous joints, not of an arm frozen at q = 0 (one gravity term fewer)."""
    revolute = pinadapt.load_robot("double_pendulum")
    continuous = pinadapt.load_robot("double_pendulum_continuous")
    assert np.all(revolute.model.lowerPositionLimit == revolute.model.upperPositionLimit)
    q = np.array([s[0] for s in random_states(revolute.model, 100, np.random.default_rng(4))])
    assert np.abs(q).max() > 2.5
    assert revolute.base_parameters().rank == continuous.base_parameters().rank == 6


def test_small_real_couplings_are_kept_iiwa_with_rpy_1_5708(rng):
    """pybullet's kuka_iiwa writes pi/2 as 1.5708: dependent columns couple to the others
    by 1e-15 to 1e-11 (scaled), which a cut at 1e-9 dropped (the base regressor then missed
    the full one by 5e-12 relative, and the names hid the couplings). Against an
    independent rank (SVD) and fresh states, to 1e-13."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = pinadapt.load_robot("tests/data/urdfs/pybullet/kuka_iiwa.urdf")
    base = robot.base_parameters()
    W = stacked_regressor(robot.dynamics_regressor, robot.model, 300, np.random.default_rng(9))
    norms = np.linalg.norm(W, axis=0)
    moving = norms > 1e-12 * norms.max()
    singular = np.linalg.svd(W[:, moving] / norms[moving], compute_uv=False)
    assert base.rank == int(np.sum(singular > 1e-10 * singular[0]))
    small = (np.abs(base.beta) > 0) & (np.abs(base.beta) < 1e-9)
    assert small.sum() > 50  # the couplings the old cut dropped are there
    pi = robot.parameters()
    worst = 0.0
    for state in random_states(robot.model, 40, rng):
        Y = robot.dynamics_regressor(*state)
        full = Y @ pi
        worst = max(worst, np.abs(Y[:, base.independent] @ base.base(pi) - full).max())
        scale = np.abs(full).max()
    assert worst < 1e-13 * scale
