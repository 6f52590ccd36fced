"""The two_link URDF against the paper's closed form, and the corrected 6-parameter regressor."""

import numpy as np
import pinocchio as pin
import pytest

from helpers import full_mass_matrix, random_state
from pinadapt.studies import paper

PI = paper.six_parameters(**paper.TABLE1)


def test_table2_is_table1_rounded():
    np.testing.assert_allclose(PI, paper.TABLE2_PRINTED, atol=0.005)
    assert PI[0] == pytest.approx(10 * 0.25 + 5 * 1 + 0.833)


def test_urdf_dynamics_equal_the_closed_form(two_link, rng):
    model, data = two_link.model, two_link.model.createData()
    for _ in range(10):
        q, dq, _, _ = random_state(two_link, rng, spread=3.0)
        np.testing.assert_allclose(
            full_mass_matrix(model, data, q), paper.mass_matrix(q, PI), atol=1e-12
        )
        np.testing.assert_allclose(
            pin.computeCoriolisMatrix(model, data, q, dq),
            paper.coriolis_matrix(q, dq, PI),
            atol=1e-12,
        )
        np.testing.assert_allclose(
            pin.computeGeneralizedGravity(model, data, q), paper.gravity(q, PI), atol=1e-12
        )


def test_gravity_is_the_horizontal_angle_form(two_link):
    # q1 = 0: both links horizontal; q1 = pi/2, q2 = 0: pointing straight up, no torque.
    g0 = pin.computeGeneralizedGravity(two_link.model, two_link.model.createData(), np.zeros(2))
    np.testing.assert_allclose(g0, [9.81 * (10 * 0.5 + 5 * 1 + 5 * 0.5), 9.81 * 5 * 0.5])
    up = pin.computeGeneralizedGravity(
        two_link.model, two_link.model.createData(), np.array([np.pi / 2, 0.0])
    )
    np.testing.assert_allclose(up, 0.0, atol=1e-12)


def test_paper_regressor_identity_and_agreement_with_pinocchio(two_link, rng):
    Y6 = paper.TwoLinkPaperRegressor()
    np.testing.assert_allclose(Y6.parameters(), PI)
    for _ in range(10):
        q, dq, dq_r, ddq_r = random_state(two_link, rng, spread=3.0)
        closed = (
            paper.mass_matrix(q, PI) @ ddq_r
            + paper.coriolis_matrix(q, dq, PI) @ dq_r
            + paper.gravity(q, PI)
        )
        np.testing.assert_allclose(Y6(q, dq, dq_r, ddq_r) @ PI, closed, atol=1e-12)
        generic = two_link.regressor(q, dq, dq_r, ddq_r) @ two_link.parameters()
        np.testing.assert_allclose(Y6(q, dq, dq_r, ddq_r) @ PI, generic, atol=1e-11)


def test_closed_form_coriolis_is_skew_consistent_unlike_the_printed_one(rng):
    """Mdot - 2C is skew for our C; the printed Y13 factorisation has a nonzero diagonal."""
    q, dq = rng.uniform(-3, 3, 2), rng.standard_normal(2)
    h = 1e-6
    Mdot = (paper.mass_matrix(q + h * dq, PI) - paper.mass_matrix(q - h * dq, PI)) / (2 * h)
    N = Mdot - 2 * paper.coriolis_matrix(q, dq, PI)
    np.testing.assert_allclose(N + N.T, 0.0, atol=1e-7)
    # The printed row 1 coefficient of pi3: -s2 (2 dq1 dq_r2 + dq2 dq_r2), i.e. C11 = 0.
    s2 = np.sin(q[1])
    C_printed = PI[2] * s2 * np.array([[0.0, -(2 * dq[0] + dq[1])], [dq[0], 0.0]])
    np.testing.assert_allclose(C_printed @ dq, paper.coriolis_matrix(q, dq, PI) @ dq, atol=1e-12)
    N_printed = Mdot - 2 * C_printed
    assert abs(N_printed[0, 0]) > 1e-3


def test_pi4_and_pi5_are_not_separately_identifiable(two_link, rng):
    Y6 = paper.TwoLinkPaperRegressor()
    rows = np.vstack([Y6(*random_state(two_link, rng, spread=3.0)) for _ in range(20)])
    np.testing.assert_array_equal(rows[:, 3], rows[:, 4])
    assert np.linalg.matrix_rank(rows) == 5
