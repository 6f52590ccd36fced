"""Base parameters: the identity Y_b pi_b == Y pi, stable counts, the paper's 2-link set."""

import numpy as np
import pytest

import pinadapt
from helpers import random_state
from pinadapt.model.base_parameters import stacked_regressor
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
    assert values["joint1.mcz"] == values["joint2.mcz"] == 0.0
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
