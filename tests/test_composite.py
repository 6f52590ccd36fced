"""The filtered regressor (no ddq) and the composite law: identities and convergence rates."""

import numpy as np
import pinocchio as pin
import pytest

import pinadapt
from helpers import full_mass_matrix, random_state
from pinadapt.laws import CompositeLaw
from pinadapt.model.filtered import FilteredRegressor
from pinadapt.model.friction import JointFriction


@pytest.mark.parametrize("name", ["two_link", "ur5", "double_pendulum_continuous"])
def test_filter_terms_against_pinocchio(name, rng):
    """A = M dq + g and B = C dq + g - Mdot dq - dg/dt, Mdot = C + C' (computeCoriolisMatrix)."""
    robot = pinadapt.load_robot(name)
    model, data = robot.model, robot.model.createData()
    filters = FilteredRegressor(model, robot.dynamics_regressor, 20.0)
    pi = robot.parameters()
    q, dq, _, _ = random_state(robot, rng)
    A, B = filters.terms(q, dq)
    M = full_mass_matrix(model, data, q)
    C = pin.computeCoriolisMatrix(model, data, q, dq)
    g = pin.computeGeneralizedGravity(model, data, q)
    dg = pin.computeGeneralizedGravityDerivatives(model, data, q) @ dq
    np.testing.assert_allclose(A @ pi, M @ dq + g, atol=1e-10 * (1 + abs(g).max()))
    expected = C @ dq + g - (C + C.T) @ dq - dg
    np.testing.assert_allclose(B[:, : pi.size] @ pi, expected, atol=1e-7 * (1 + abs(g).max()))


@pytest.mark.parametrize("name", ["two_link", "ur5"])
def test_filtered_regressor_reproduces_the_filtered_torque(name):
    """Noise-free plant data: W theta == tau_f to the trapezoidal rule's O(dt^2) (1e-5)."""
    robot = pinadapt.load_robot(name)
    nv = robot.nv
    friction = JointFriction(0.5 * np.ones(nv), np.zeros(nv))
    plant = pinadapt.Plant(robot, friction=friction)
    plant.reset(robot.q0, 0.5 * np.ones(nv))
    filters = FilteredRegressor(robot.model, robot.dynamics_regressor, 20.0)
    theta = np.concatenate([robot.parameters(), friction.viscous, friction.coulomb])
    dt, torque, errors = 1e-3, np.zeros(nv), []
    zero = np.zeros(nv)
    for k in range(600):
        W, tau_f = filters.update(plant.q, plant.dq, torque, dt)
        if k > 0:
            errors.append(np.abs(W @ theta - tau_f).max() / np.abs(tau_f).max())
        gravity = robot.regressor(plant.q, zero, zero, zero) @ robot.parameters()
        torque = gravity + 3 * np.sin(3 * k * dt + np.arange(nv))
        plant.advance(torque, dt)
    assert max(errors) < 1e-5


def _synthetic(rng, n=5, m=3):
    W = rng.standard_normal((m, n))
    truth = rng.standard_normal(n)
    return W, truth, W @ truth


def test_gradient_composite_decays_as_backward_euler_of_its_rate(rng):
    """u = 0, constant W: e_k = (I + dt kappa Gamma W'W)^-k e_0 exactly, which is within
    1 % of exp(-kappa Gamma W'W t) for dt times the rate below 0.02."""
    W = np.vstack([rng.standard_normal((3, 4)) for _ in range(2)])  # rank 4 of 4
    truth = rng.standard_normal(4)
    law = CompositeLaw(gamma=0.5, prediction_gain=2.0)
    law.reset(np.zeros(4))
    dt, steps = 1e-3, 2000
    for _ in range(steps):
        law.observe(W, W @ truth)
        law.update(np.zeros(4), dt)
    H = 2.0 * 0.5 * W.T @ W
    exact = np.linalg.matrix_power(np.linalg.inv(np.eye(4) + dt * H), steps) @ -truth
    np.testing.assert_allclose(law.estimate - truth, exact, atol=1e-12)
    eigenvalues, vectors = np.linalg.eigh(H)
    assert dt * eigenvalues.max() < 0.02
    continuous = vectors @ (np.exp(-eigenvalues * dt * steps) * (vectors.T @ -truth))
    np.testing.assert_allclose(
        law.estimate - truth, continuous, rtol=0.01, atol=1e-3 * abs(truth).max()
    )


def test_least_squares_composite_is_the_regularised_least_squares_solution(rng):
    """No forgetting: P_k^-1 = P_0^-1 + k kappa dt W'W and theta_k - theta* = P_k P_0^-1
    (theta_0 - theta*): the error falls as 1 / t along every excited direction."""
    W, truth, tau = _synthetic(rng, n=4, m=4)
    law = CompositeLaw(gamma=10.0, prediction_gain=1.0, least_squares=True)
    law.reset(np.zeros(4))
    dt, steps = 1e-3, 500
    for _ in range(steps):
        law.observe(W, tau)
        law.update(np.zeros(4), dt)
    P = np.linalg.inv(np.eye(4) / 10.0 + steps * dt * W.T @ W)
    np.testing.assert_allclose(law.gain, P, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(law.estimate - truth, P @ (np.eye(4) / 10.0) @ -truth, atol=1e-10)


def test_bounded_gain_forgetting_keeps_the_trace_below_the_bound(rng):
    W, truth, tau = _synthetic(rng, n=4, m=2)  # rank 2: two directions never excited
    law = CompositeLaw(gamma=1.0, least_squares=True, forgetting=5.0, gain_bound=4.0)
    law.reset(np.zeros(4))
    traces = []
    for _ in range(3000):
        law.observe(W, tau)
        law.update(np.zeros(4), 1e-3)
        traces.append(np.trace(law.gain))
    assert max(traces) <= 4.0 + 1e-9
    # With forgetting, the excited directions keep a gain: P does not go to zero.
    assert min(np.linalg.eigvalsh(law.gain)) > 1e-3


def test_composite_closed_loop_learns_the_two_link_arm():
    """Noise-free, mass scale 1.5, base coordinates, Fourier excitation: the least-squares
    composite law's base error < 1 % within 3 s; the gradient law stays above 10 %."""
    from pinadapt.sim.fourier import FourierTrajectory
    from pinadapt.studies.identification import relative_error
    from pinadapt.studies.scenario import Scenario, build_scenario

    robot = pinadapt.load_robot("two_link")
    setup = build_scenario(robot, Scenario(duration=3.0, mass_scale=1.5, payload_mass=0.0))
    base = robot.base_parameters()
    truth = base.base(setup.plant.robot.parameters())
    a = np.array([[1.0, 0.4, -0.3], [-0.8, 0.6, 0.5]])
    trajectory = FourierTrajectory(robot.q0, robot, a, -0.5 * a[::-1], frequency=0.3)
    errors = {}
    for law in (CompositeLaw(gamma=100.0, least_squares=True), pinadapt.SlotineLiLaw()):
        ctrl = pinadapt.AdaptiveController(
            robot, law, K=setup.K, Lambda=setup.Lambda, regressor=base.regressor_of()
        )
        result = pinadapt.simulate(setup.plant, ctrl, trajectory, 3.0)
        assert result.completed
        errors[law.name] = relative_error(result.parameter_estimate[-1], truth)
    assert errors["composite"] < 0.01 < 0.1 < errors["slotine-li"]


def test_composite_on_parameters_only_with_fixed_friction(two_link):
    """Stacked with the fixed law on friction: observe gets the other slice's share removed."""
    ctrl = pinadapt.AdaptiveController(
        two_link, CompositeLaw(), K=10, Lambda=5, adapt_friction=False
    )
    assert ctrl.prediction is not None and ctrl.estimator.prediction_bandwidth == 20.0
    tau = ctrl.step(two_link.q0, [0.1, 0.2], two_link.q0, [0.3, 0.0], [0.0, 0.0], 1e-3)
    tau = ctrl.step(two_link.q0, [0.1, 0.2], two_link.q0, [0.3, 0.0], [0.0, 0.0], 1e-3)
    assert np.isfinite(tau).all()
    np.testing.assert_array_equal(ctrl.friction_estimate, 0.0)


def test_composite_options_are_checked():
    with pytest.raises(pinadapt.InputError, match="prediction_gain"):
        CompositeLaw(prediction_gain=-1)
    with pytest.raises(pinadapt.InputError, match="bandwidth"):
        CompositeLaw(bandwidth=0)
    law = CompositeLaw(gamma=2.0, least_squares=True, gain_bound=1.0)
    with pytest.raises(pinadapt.InputError, match="gain_bound"):
        law.reset(np.zeros(3))


def _spd(rng, n):
    """A random symmetric positive definite (n, n) matrix."""
    A = rng.standard_normal((n, n))
    return A @ A.T + n * np.eye(n)


def _one_step(theta, P, u, W, tau, dt, kappa, least_squares, rate=0.0):
    """The composite step by explicit inverses (the module docstring), independent of the
    Woodbury form the law uses: (theta+, P+)."""
    n = theta.size
    drive = u + kappa * W.T @ (tau - W @ theta)
    if least_squares:
        P = np.linalg.inv((1 - rate * dt) * np.linalg.inv(P) + dt * kappa * W.T @ W)
        return theta + dt * P @ drive, P
    step = np.linalg.solve(np.eye(n) + dt * kappa * P @ W.T @ W, P @ drive)
    return theta + dt * step, P


@pytest.mark.parametrize("least_squares", [False, True])
def test_composite_steps_match_the_explicit_inverse_form(rng, least_squares):
    """A full Gamma, kappa 0.7, a tracking term u != 0 and W, tau changing every step: each
    step equals the explicit-inverse form (the prediction error read before the update)."""
    n, m, dt, kappa = 5, 3, 2e-3, 0.7
    gamma = _spd(rng, n)
    law = CompositeLaw(gamma=gamma, prediction_gain=kappa, least_squares=least_squares)
    theta = rng.standard_normal(n)
    law.reset(theta)
    P = gamma.copy()
    for _ in range(20):
        W, tau, u = rng.standard_normal((m, n)), rng.standard_normal(m), rng.standard_normal(n)
        law.observe(W, tau)
        np.testing.assert_allclose(law.prediction_error, tau - W @ theta, atol=1e-12)
        law.update(u, dt)
        theta, P = _one_step(theta, P, u, W, tau, dt, kappa, least_squares)
        np.testing.assert_allclose(law.estimate, theta, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(law.small_signal_gain(), P, rtol=1e-9, atol=1e-12)


def test_forgetting_rate_follows_the_trace_of_p(rng):
    """lambda = lambda_0 (1 - tr P / k_0): P^-1+ = (1 - lambda dt) P^-1 + dt kappa W'W, with
    tr P read before the step; above the bound (by forgetting) lambda is 0, not negative."""
    n, m, dt, kappa, lam0, bound = 4, 2, 1e-2, 2.0, 0.8, 10.0
    law = CompositeLaw(
        gamma=1.5, prediction_gain=kappa, least_squares=True, forgetting=lam0, gain_bound=bound
    )
    theta = np.zeros(n)
    law.reset(theta)
    P = 1.5 * np.eye(n)
    rates = []
    for _ in range(60):
        W, tau, u = rng.standard_normal((m, n)), rng.standard_normal(m), rng.standard_normal(n)
        rate = lam0 * max(0.0, 1 - np.trace(P) / bound)
        rates.append(rate)
        law.observe(W, tau)
        law.update(u, dt)
        theta, P = _one_step(theta, P, u, W, tau, dt, kappa, True, rate)
        np.testing.assert_allclose(law.gain, P, rtol=1e-9)
        np.testing.assert_allclose(law.estimate, theta, rtol=1e-9, atol=1e-12)
    assert 0.1 < min(rates) and max(rates) < 1  # forgetting acted at every step, lambda < 1


def test_forgetting_alone_grows_p_towards_the_bound():
    """kappa = 0: no data term, P grows by 1 / (1 - lambda dt) per step while tr P < k_0,
    and the estimate follows P u (the gradient law with the growing gain)."""
    law = CompositeLaw(
        gamma=1.0, prediction_gain=0.0, least_squares=True, forgetting=1.0, gain_bound=8.0
    )
    law.reset(np.zeros(2))
    law.observe(np.ones((1, 2)), np.ones(1))
    u = np.array([1.0, -2.0])
    law.update(u, 0.1)
    rate = 1.0 * (1 - 2.0 / 8.0)
    P = np.eye(2) / (1 - 0.1 * rate)
    np.testing.assert_allclose(law.gain, P)
    np.testing.assert_allclose(law.estimate, 0.1 * P @ u)


def test_no_prediction_data_is_the_gradient_law(rng):
    """Before the first observe (or with kappa = 0), a step is theta + dt Gamma u, P fixed."""
    gamma = _spd(rng, 3)
    u = rng.standard_normal(3)
    for options in ({}, {"least_squares": True, "forgetting": 1.0, "gain_bound": 1e3}):
        law = CompositeLaw(gamma=gamma, **options)
        law.reset(np.array([1, 1, 1]))  # integers: the law works in floats
        assert law.estimate.dtype == np.float64
        assert law.prediction_error.shape == (0,)  # nothing observed yet
        law.update(u, 0.01)
        np.testing.assert_allclose(law.estimate, 1 + 0.01 * gamma @ u, rtol=1e-12)
        np.testing.assert_allclose(law.gain, gamma)
    law = CompositeLaw(gamma=gamma, prediction_gain=0.0)
    law.reset(np.ones(3))
    law.observe(rng.standard_normal((2, 3)), rng.standard_normal(2))
    law.update(u, 0.01)
    np.testing.assert_allclose(law.estimate, 1 + 0.01 * gamma @ u, rtol=1e-12)


def test_composite_gain_in_own_units():
    """units "own": Gamma = l^(1/2) gamma l^(1/2) with l = reference * weights * scales^2;
    units "si" ignores the scaling."""
    from pinadapt.laws.law import AdaptationScaling

    scaling = AdaptationScaling(np.array([1.0, 2.0, 0.5]), reference=3.0)
    gamma = np.array([[2.0, 0.5, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 4.0]])
    law = CompositeLaw(gamma=gamma)
    law.reset(np.zeros(3), scaling)
    roots = np.sqrt(3.0) * np.array([1.0, 2.0, 0.5])
    np.testing.assert_allclose(law.gain, np.outer(roots, roots) * gamma)
    si = CompositeLaw(gamma=gamma, units="si")
    si.reset(np.zeros(3), scaling)
    np.testing.assert_allclose(si.gain, gamma)
    # Own units with least squares: the bound defaults to tr of the scaled gain, not tr gamma.
    law = CompositeLaw(gamma=gamma, least_squares=True)
    law.reset(np.zeros(3), scaling)
    assert law._bound == pytest.approx(np.trace(np.outer(roots, roots) * gamma))


def test_composite_reports_itself():
    law = CompositeLaw(gamma=2.5, prediction_gain=0.5, bandwidth=10.0)
    assert law.describe() == ("composite (Gamma 2.5, kappa 0.5, a 10 1/s, gradient, own units)")
    law = CompositeLaw(gamma=np.ones(3), least_squares=True, forgetting=0.25, units="si")
    assert law.describe() == (
        "composite (Gamma shape (3,), kappa 1, a 20 1/s, least squares, lambda_0 0.25 1/s, "
        "SI units)"
    )
    assert CompositeLaw(gamma=2.0).gain_size() is None
    assert CompositeLaw(gamma=np.ones(4)).gain_size() == 4
    assert CompositeLaw(gamma=np.eye(3)).gain_size() == 3
    law.reset(np.zeros(3))
    gain = law.small_signal_gain()
    gain[0, 0] = 99.0  # a copy: the law's P is unchanged
    np.testing.assert_array_equal(law.gain, np.eye(3))


def test_composite_can_share_only_with_the_same_options():
    base = {
        "gamma": 2.0,
        "prediction_gain": 0.5,
        "bandwidth": 10.0,
        "least_squares": True,
        "forgetting": 1.0,
        "gain_bound": 50.0,
        "units": "own",
    }
    law = CompositeLaw(**base)
    assert law.can_share(CompositeLaw(**base))
    changed = {
        "gamma": 3.0,
        "prediction_gain": 0.6,
        "bandwidth": 11.0,
        "least_squares": False,
        "forgetting": 2.0,
        "gain_bound": 60.0,
        "units": "si",
    }
    for key, value in changed.items():
        assert not law.can_share(CompositeLaw(**{**base, key: value})), key
    assert not law.can_share(pinadapt.SlotineLiLaw(gamma=2.0))
    vector_gain = {**base, "gamma": np.full(3, 2.0)}
    assert not CompositeLaw(**vector_gain).can_share(law)
    assert not law.can_share(CompositeLaw(**vector_gain))


def test_composite_option_messages():
    for name in ("prediction_gain", "forgetting"):
        CompositeLaw(**{name: 0.0})  # zero is allowed
        for bad in (-0.5, float("inf"), float("nan")):
            with pytest.raises(pinadapt.InputError, match=f"{name} must be a number >= 0, got"):
                CompositeLaw(**{name: bad})
    with pytest.raises(pinadapt.InputError, match="Gamma"):
        CompositeLaw(gamma=0.0)
    with pytest.raises(pinadapt.InputError, match="gain_bound"):
        CompositeLaw(gain_bound=0.0)
    with pytest.raises(pinadapt.InputError, match="units"):
        CompositeLaw(units="imperial")
    # The bound may equal tr Gamma; below it only least squares objects.
    CompositeLaw(gamma=2.0, least_squares=True, gain_bound=6.0).reset(np.zeros(3))
    CompositeLaw(gamma=2.0, gain_bound=1.0).reset(np.zeros(3))
    with pytest.raises(pinadapt.InputError, match=r"gain_bound 5.9 is below tr Gamma 6"):
        CompositeLaw(gamma=2.0, least_squares=True, gain_bound=5.9).reset(np.zeros(3))


def test_filters_follow_their_recursion_with_a_changing_period(two_link, rng):
    """Periods of 1 s, 0.5 s, 0.5 s, 1 s (alpha = exp(-a dt) made again when dt changes):
    W_k = alpha W_k-1 + (1 - alpha) (mean of B + [(A_k - A_k-1) / dt, 0]), tau_f alike."""
    a, nv, p = 3.0, two_link.nv, two_link.n_parameters
    filters = FilteredRegressor(two_link.model, two_link.dynamics_regressor, a)
    W, tau_f, before = np.zeros((nv, p + 2 * nv)), np.zeros(nv), None
    for dt in (1.0, 1.0, 0.5, 0.5, 1.0):
        q, dq, _, _ = random_state(two_link, rng)
        torque = rng.standard_normal(nv)
        A, B = filters.terms(q, dq)
        if before is not None:
            alpha = np.exp(-a * dt)
            mean = 0.5 * (B + before[1])
            mean[:, :p] += (A - before[0]) / dt
            W = alpha * W + (1 - alpha) * mean
            tau_f = alpha * tau_f + (1 - alpha) * torque
        before = (A, B)
        got = filters.update(q, dq, torque, dt)
        np.testing.assert_allclose(got[0], W, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(got[1], tau_f, rtol=1e-12, atol=1e-14)
    assert np.abs(tau_f).max() > 0.1


def test_the_prediction_filter_uses_the_controller_s_smooth_sign(two_link):
    """With sign_width w the Coulomb columns of the filtered regressor are tanh(dq / w)
    times those of the exact sign (the filter is linear): at dq = w / 5, tanh(0.2)."""
    nv = two_link.nv
    q, v = two_link.q0, np.full(nv, 0.01)
    columns = []
    for sign_width in (0.05, None):
        ctrl = pinadapt.AdaptiveController(
            two_link, "composite", K=10.0, Lambda=5.0, sign_width=sign_width
        )
        for _ in range(3):
            ctrl.step(q, v, two_link.integrate(q, v), v, v, 1e-3)
        columns.append(ctrl.prediction.W[:, -nv:])
    smooth, exact = columns
    assert np.diag(exact).min() > 0
    np.testing.assert_allclose(smooth, np.tanh(0.2) * exact, rtol=1e-12, atol=0)


def test_a_reset_composite_controller_goes_on_as_a_fresh_one(rng):
    """After a run and reset(), the prediction filter and the torque of the period that
    just ended start from zero again: the next periods are a fresh controller's."""
    robot = pinadapt.load_robot("two_link")
    used = pinadapt.AdaptiveController(robot, "composite", K=10.0, Lambda=3.0)
    fresh = pinadapt.AdaptiveController(robot, "composite", K=10.0, Lambda=3.0)
    states = [random_state(robot, rng) for _ in range(40)]

    def run(ctrl, part):
        return np.array(
            [ctrl.step(q, dq, q + 0.1, dq_r, ddq_r, 1e-3) for q, dq, dq_r, ddq_r in part]
        )

    run(used, states[:20])
    used.reset()
    np.testing.assert_array_equal(run(used, states[20:]), run(fresh, states[20:]))
