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
