"""Gains in each parameter's own unit: the same law whatever unit a parameter is written in;
the printed law stays as printed."""

import numpy as np
import pytest

from pinadapt.laws import (
    AdaptationScaling,
    ExponentialLaw,
    PrintedExponentialLaw,
    SlotineLiLaw,
    StackedLaw,
)

N = 6


def run(law, initial, inputs, dt, scaling=None):
    law.reset(initial, scaling)
    history = []
    for u in inputs:
        law.update(u, dt)
        history.append(law.estimate.copy())
    return np.array(history)


def random_case(rng, steps=300):
    initial = rng.uniform(0.1, 2.0, N)
    scales = rng.uniform(0.05, 3.0, N)
    extents = scales * rng.uniform(1.0, 10.0, N)
    inputs = rng.standard_normal((steps, N)) * 3.0
    return initial, AdaptationScaling(scales, 0.7, extents), inputs


@pytest.mark.parametrize(
    "make", [lambda: SlotineLiLaw(1.3), lambda: ExponentialLaw(scale=2.0, gamma=0.8)]
)
def test_a_change_of_unit_changes_nothing(make, rng):
    """theta_i written in a unit c_i times smaller: theta' = c theta, Y' = Y / c, so
    u' = u / c, and the scales and extents are c times larger. The estimates must follow,
    theta'(t) = c theta(t), for any c: the law is invariant to units."""
    for _ in range(5):
        initial, scaling, inputs = random_case(rng)
        c = np.exp(rng.uniform(-5, 5, N))
        rescaled = AdaptationScaling(c * scaling.scales, scaling.reference, c * scaling.extents)
        first = run(make(), initial, inputs, 1e-3, scaling)
        second = run(make(), c * initial, inputs / c, 1e-3, rescaled)
        np.testing.assert_allclose(second, c * first, rtol=1e-9, atol=1e-12)


def test_the_printed_law_is_not_invariant_to_units(rng):
    initial, scaling, inputs = random_case(rng)
    c = np.full(N, 1e3)
    first = run(PrintedExponentialLaw(), initial, inputs, 1e-3, scaling)
    second = run(PrintedExponentialLaw(), c * initial, inputs / c, 1e-3, scaling)
    assert not np.allclose(second, c * first, rtol=1e-3)


def test_the_printed_law_ignores_any_scaling(rng):
    initial, scaling, inputs = random_case(rng)
    printed = run(PrintedExponentialLaw(), initial, inputs, 1e-3, scaling)
    plain = run(ExponentialLaw(), initial, inputs, 1e-3)
    np.testing.assert_array_equal(printed, plain)
    si = run(ExponentialLaw(units="si"), initial, inputs, 1e-3, scaling)
    np.testing.assert_array_equal(si, plain)


def test_own_units_exponential_is_its_closed_form(rng):
    initial, scaling, inputs = random_case(rng)
    dt = 1e-3
    history = run(ExponentialLaw(scale=1.5, gamma=2.0), initial, inputs, dt, scaling)
    s = np.cumsum(inputs, axis=0) * dt
    g = 2.0 * scaling.reference * scaling.scales**2
    c = 1.5 * scaling.extents
    expected = initial + ExponentialLaw.closed_form_increment(s, c, g)
    np.testing.assert_allclose(history, expected, rtol=1e-10, atol=1e-12)
    assert np.all(history - initial <= c / 2 + 1e-12)


def test_own_units_slotine_li_is_gamma_ref_l_gamma_l(rng):
    initial, scaling, inputs = random_case(rng, steps=50)
    matrix = np.eye(N) + 0.3 * np.ones((N, N))
    history = run(SlotineLiLaw(matrix), initial, inputs, 0.01, scaling)
    L = np.diag(scaling.scales)
    gain = scaling.reference * L @ matrix @ L
    expected = initial + np.cumsum(inputs @ gain.T, axis=0) * 0.01
    np.testing.assert_allclose(history, expected, rtol=1e-10)


@pytest.mark.parametrize("law", [SlotineLiLaw(0.5), ExponentialLaw(scale=3.0, gamma=0.5)])
def test_small_signal_gain_is_the_derivative_of_one_step(law, rng):
    initial, scaling, inputs = random_case(rng, steps=40)
    run(law, initial, inputs, 1e-3, scaling)
    gain = law.small_signal_gain()
    state = law.estimate.copy()
    saved = dict(vars(law))
    h, dt = 1e-6, 1e-3
    for i in range(N):
        vars(law).update(saved)
        u = np.zeros(N)
        u[i] = h
        law.update(u, dt)
        column = (law.estimate - state) / (h * dt)
        expected = gain[i] * np.eye(N)[i] if gain.ndim == 1 else gain[:, i]
        np.testing.assert_allclose(column, expected, rtol=1e-4, atol=1e-8)


def test_a_stacked_law_passes_each_slice_its_scaling(rng):
    initial, scaling, inputs = random_case(rng, steps=30)
    stacked = run(
        StackedLaw([SlotineLiLaw(2.0), ExponentialLaw()], [4, 2]), initial, inputs, 1e-3, scaling
    )
    first = run(SlotineLiLaw(2.0), initial[:4], inputs[:, :4], 1e-3, scaling.part(slice(0, 4)))
    second = run(ExponentialLaw(), initial[4:], inputs[:, 4:], 1e-3, scaling.part(slice(4, 6)))
    np.testing.assert_allclose(stacked, np.hstack((first, second)))


def test_one_gain_vector_covers_parameters_and_friction(two_link):
    """A Gamma sized for [pi; beta] (p + 2 nv) runs as one law: no splitting by hand."""
    import pinadapt

    n = two_link.n_parameters + 2 * two_link.nv
    gains = np.linspace(0.5, 2.0, n)
    ctrl = pinadapt.AdaptiveController(two_link, SlotineLiLaw(gains), K=10, Lambda=5)
    np.testing.assert_array_equal(ctrl.estimator.small_signal_gain(), gains)
    q, dq = np.array([0.3, -0.2]), np.array([0.1, 0.4])
    ctrl.step(q, dq, q + 0.1, dq, np.zeros(2), 1e-3)
    dq_r, ddq_r = dq + 5 * 0.1, np.zeros(2)  # dq_des + Lambda e, ddq_des + Lambda de
    Y = two_link.regressor(q, dq, dq_r, ddq_r)
    Yx = np.hstack((Y, np.diag(dq_r), np.diag(np.sign(dq_r))))
    start = np.concatenate((two_link.parameters(), np.zeros(4)))
    expected = start + 1e-3 * gains * (Yx.T @ (dq_r - dq))
    np.testing.assert_allclose(
        np.concatenate((ctrl.parameter_estimate, ctrl.friction_estimate)), expected
    )
