"""The natural law: every body stays physically consistent, whatever the input or step."""

import numpy as np
import pinocchio as pin
import pytest

from pinadapt import InputError, SimulationError
from pinadapt.cli import main
from pinadapt.laws import AdaptationScaling, NaturalLaw, ParameterLayout, describe_laws
from pinadapt.laws import pseudo_inertia as pseudo
from pinadapt.studies.scenario import Scenario, simulate_scenario


def random_bodies(rng, n):
    """n random physically consistent bodies, (n, 10): solid boxes of random mass and
    sides, moved by a random rigid motion (Pinocchio's se3Action), so J > 0.
    """
    bodies = []
    for _ in range(n):
        box = pin.Inertia.FromBox(rng.uniform(0.05, 20), *rng.uniform(0.02, 0.6, 3))
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.4, 0.4, 3))
        bodies.append(placement.act(box).toDynamicParameters())
    return np.array(bodies)


def scaling_for(parameters, nv):
    """Own-unit scales as the regressor makes them (mass, m r, m r^2), friction scale 1."""
    bodies = parameters.reshape(-1, 10)
    mass = bodies[:, 0]
    traces = bodies[:, 4] + bodies[:, 6] + bodies[:, 9]
    r = np.maximum(np.sqrt(traces / (2 * mass)), 0.01)
    per = np.column_stack((mass, *(3 * [mass * r]), *(6 * [mass * r**2]))).reshape(-1)
    scales = np.concatenate((per, np.ones(2 * nv)))
    layout = ParameterLayout(bodies=len(bodies), friction=2 * nv)
    return AdaptationScaling(scales, 1.0, None, layout)


def consistent_by_pinocchio(pi):
    """Independent check: Pinocchio's pseudo-inertia of each body is positive definite."""
    for body in pi.reshape(-1, 10):
        J = pin.PseudoInertia.FromDynamicParameters(body).toMatrix()
        if np.linalg.eigvalsh(J)[0] <= 0:
            return False
    return True


def test_pseudo_inertia_agrees_with_pinocchio():
    rng = np.random.default_rng(0)
    for body in random_bodies(rng, 20):
        J = pin.PseudoInertia.FromDynamicParameters(body).toMatrix()
        np.testing.assert_allclose(pseudo.pseudo_inertia(body), J, atol=1e-12)
        np.testing.assert_allclose(pseudo.parameters(J), body, atol=1e-12)
        u, d = rng.normal(size=(2, 10))
        assert np.trace(pseudo.dual(u) @ pseudo.pseudo_inertia(d)) == pytest.approx(u @ d)


def input_for(law, step, rng):
    """An input u whose step exponent gamma_b dt F' U F is a random symmetric matrix of norm
    ``step`` for each body (any direction, any size relative to the current estimate).
    """
    F = law._factor
    S = rng.normal(size=(len(F), 4, 4))
    S = S + np.swapaxes(S, -1, -2)
    S *= step / np.linalg.norm(S, axis=(1, 2), keepdims=True)
    inverse = np.linalg.inv(F)
    U = np.swapaxes(inverse, -1, -2) @ S @ inverse / law._rates[:, None, None]
    basis = pseudo.pseudo_inertia(np.eye(10))  # J(e_i), (10, 4, 4)
    return np.einsum("bij,kji->bk", U, basis).reshape(-1)  # u_i = tr(U J(e_i))


@pytest.mark.parametrize("seed", range(4))
def test_every_body_stays_consistent_for_any_input_and_step(seed):
    rng = np.random.default_rng(seed)
    nb, nv = int(rng.integers(1, 6)), 3
    pi = random_bodies(rng, nb).reshape(-1)
    law = NaturalLaw(gamma=float(rng.uniform(0.1, 3)), rate=float(rng.uniform(0, 1)))
    scaling = scaling_for(pi, nv)
    law.reset(np.concatenate((pi, np.zeros(2 * nv))), scaling)
    for _ in range(300):
        dt = float(10.0 ** rng.uniform(-4, -2))  # steps of up to 10 periods at 1 kHz
        step = 10.0 ** rng.uniform(-3, 0.5)  # up to a factor e^3 per step
        u = np.concatenate((input_for(law, step / dt, rng), rng.normal(size=2 * nv) / dt))
        law.update(u, dt)
        assert consistent_by_pinocchio(law.estimate[: pi.size])
        assert np.all(law.estimate[pi.size :] >= 0)  # friction
    assert np.isfinite(law.estimate).all()


@pytest.mark.parametrize("step", [0.03, 0.5, 40.0])
def test_a_long_step_is_shortened_along_its_geodesic(step):
    """J+ = F exp(A) F' with every eigenvalue of A at most STEP_LIMIT in size: a step below
    it is the exact geodesic step, a longer one the same direction scaled down to it."""
    from pinadapt.laws.natural import STEP_LIMIT

    rng = np.random.default_rng(int(step * 10))
    pi = random_bodies(rng, 3).reshape(-1)
    law = NaturalLaw(rate=0.0)
    law.reset(pi, scaling_for(pi, 0))
    F = law._factor.copy()
    dt = 1e-3
    u = input_for(law, step / dt, rng)
    U = pseudo.dual(u.reshape(-1, 10))
    A = (law._rates * dt)[:, None, None] * (np.swapaxes(F, -1, -2) @ U @ F)
    law.update(u, dt)
    J_new = pseudo.pseudo_inertia(law.estimate.reshape(-1, 10))
    inverse = np.linalg.inv(F)
    exponent = inverse @ J_new @ np.swapaxes(inverse, -1, -2)  # exp(A shortened)
    for b in range(3):
        w, V = np.linalg.eigh(A[b])
        expected = w * min(1.0, STEP_LIMIT / np.abs(w).max())
        np.testing.assert_allclose(exponent[b], (V * np.exp(expected)) @ V.T, rtol=1e-9, atol=1e-12)
    assert consistent_by_pinocchio(law.estimate)


def test_small_steps_follow_the_continuous_law_and_its_gain():
    rng = np.random.default_rng(1)
    pi = random_bodies(rng, 2).reshape(-1)
    law = NaturalLaw(gamma=1.0, rate=0.0)
    law.reset(np.concatenate((pi, np.ones(4))), scaling_for(pi, 2))
    G = law.small_signal_gain()
    u = rng.normal(size=24)
    dt = 1e-7
    start = law.estimate.copy()
    law.update(u, dt)
    np.testing.assert_allclose((law.estimate - start) / dt, G @ u, rtol=1e-5, atol=1e-9)
    # the gain block of a body is gamma_b P^-1(J U J), as the docstring says
    J = pseudo.pseudo_inertia(start[:10])
    block = pseudo.parameters(J @ pseudo.dual(u[:10]) @ J)
    assert block @ (G[:10, :10] @ u[:10]) > 0  # same direction up to the body's rate
    np.testing.assert_allclose(G[:10, :10] @ u[:10] / block, law._rates[0], rtol=1e-9)


def test_bregman_divergence_moves_as_the_lyapunov_argument_says():
    """d/dt D(J*||J) = gamma_b u' (pi_hat - pi*) along the law (rate 0)."""
    rng = np.random.default_rng(2)
    pi, true = random_bodies(rng, 2)
    law = NaturalLaw(rate=0.0)
    law.reset(pi, scaling_for(pi, 0))

    def divergence(p):
        J, Js = pseudo.pseudo_inertia(p), pseudo.pseudo_inertia(true)
        return np.linalg.slogdet(J)[1] - np.linalg.slogdet(Js)[1] + np.trace(np.linalg.solve(J, Js))

    u, dt = rng.normal(size=10), 1e-7
    before = divergence(law.estimate)
    law.update(u, dt)
    rate = (divergence(law.estimate) - before) / dt
    assert rate == pytest.approx(law._rates[0] * u @ (pi - true), rel=1e-4)


def test_massless_and_inconsistent_bodies_start_lifted_and_stay_consistent():
    rng = np.random.default_rng(3)
    good = random_bodies(rng, 1)[0]
    massless = np.zeros(10)
    bad = good.copy()
    bad[4] = 10 * (good[6] + good[9])  # Ixx > Iyy + Izz: triangle inequality broken
    pi = np.concatenate((good, massless, bad))
    scales = scaling_for(np.concatenate((good, good, good)), 0)
    law = NaturalLaw()
    law.reset(pi, scales)
    np.testing.assert_array_equal(law.estimate[:10], good)  # consistent bodies untouched
    assert consistent_by_pinocchio(law.estimate)
    assert law.estimate[10] == pytest.approx(1e-4 * good[0], rel=1e-6)  # lifted, tiny
    # J = 1e-4 diag(m r^2, m r^2, m r^2, m) in the body's scales: I = 2e-4 m r^2 on the diagonal
    lifted, moment = law.estimate[10:20], 2e-4 * scales.scales[14]
    np.testing.assert_allclose(lifted[1:], [0, 0, 0, moment, 0, moment, 0, 0, moment], atol=1e-15)
    # the inconsistent body: lifted until D J D, D = diag(1 / sqrt(m r^2) x3, 1 / sqrt(m)),
    # has smallest eigenvalue 1e-4 exactly
    d = 1 / np.sqrt(np.r_[3 * [scales.scales[24]], scales.scales[20]])
    J = pseudo.pseudo_inertia(law.estimate[20:30])
    assert np.linalg.eigvalsh(d[:, None] * J * d[None, :])[0] == pytest.approx(1e-4, rel=1e-6)
    for _ in range(200):
        law.update(input_for(law, 0.05 / 1e-3, rng), 1e-3)
        assert consistent_by_pinocchio(law.estimate)


def test_natural_law_needs_the_layout_and_is_marked_consistent():
    with pytest.raises(InputError, match="layout"):
        NaturalLaw().reset(np.ones(10))
    with pytest.raises(InputError, match="rate"):
        NaturalLaw(rate=-1)
    marks = {law["name"]: law["physically_consistent"] for law in describe_laws()}
    assert marks["natural"] is True
    assert not any(marks[n] for n in ("slotine-li", "exponential", "leak", "projection"))


def test_closed_loop_diagnostics_natural_against_slotine_li(two_link):
    results, _ = simulate_scenario(
        two_link, ["slotine-li", "natural"], Scenario(duration=1.0, mass_scale=1.3)
    )
    natural, plain = (results[n] for n in ("natural", "slotine-li"))
    assert natural.completed and plain.completed
    assert natural.metrics()["consistent_fraction"] == 1.0
    assert np.all(natural.pseudo_inertia_eigenvalue > 0)
    # the diagnostics are Pinocchio's pseudo-inertia eigenvalues of the recorded estimates
    k = len(plain.t) // 2
    for b, body in enumerate(plain.parameter_estimate[k].reshape(-1, 10)):
        J = pin.PseudoInertia.FromDynamicParameters(body).toMatrix()
        expected = np.linalg.eigvalsh(J)[0]
        assert plain.pseudo_inertia_eigenvalue[k, b] == pytest.approx(expected, abs=1e-12)
    change = plain.relative_parameter_change
    assert change[0] == 0 and change.max() == plain.metrics()["max_relative_parameter_change"]
    e_nat = sum(natural.metrics()["error_norm_sampled"])
    assert e_nat <= 1.2 * sum(plain.metrics()["error_norm_sampled"])


def test_natural_law_from_the_command_line(tmp_path, capsys):
    code = main(
        [
            "run",
            "--robot",
            "two_link",
            "--law",
            "natural:gamma=2",
            "--duration",
            "0.2",
            "--out",
            str(tmp_path),
            "--no-figures",
        ]
    )
    assert code == 0
    import json

    cases = json.loads((tmp_path / "metrics.json").read_text())["cases"]
    assert cases["natural:gamma=2"]["consistent_fraction"] == 1.0
    assert "max_relative_parameter_change" in cases["natural:gamma=2"]


def test_layout_of_a_slice_and_natural_law_without_friction_adaptation(two_link):
    layout = ParameterLayout(bodies=2, armature=2, friction=4)
    assert layout.part(slice(0, 22)) == ParameterLayout(bodies=2, armature=2)
    assert layout.part(slice(22, 26)) == ParameterLayout(friction=4)
    with pytest.raises(ValueError, match="cuts"):
        layout.part(slice(0, 5))
    results, _ = simulate_scenario(
        two_link, ["natural"], Scenario(duration=0.3), adapt_friction=False
    )
    assert results["natural"].completed
    assert results["natural"].metrics()["consistent_fraction"] == 1.0
    np.testing.assert_array_equal(results["natural"].friction_estimate, 0.0)


def test_entries_outside_the_bodies_follow_the_projected_gradient(rng):
    """other (2), one body, friction (2): x+ = x + dt (gamma gamma_ref l^2 u - rho (x - x0)),
    friction clipped at 0, the others not; the body stays consistent."""
    body = random_bodies(rng, 1)[0]
    x0 = np.concatenate(([0.5, -0.3], body, [0.1, 0.02]))
    scales = np.concatenate(([2.0, 0.5], scaling_for(body, 1).scales[:10], [3.0, 0.7]))
    layout = ParameterLayout(bodies=1, friction=2, other=2)
    gamma, reference, rho, dt = 1.5, 0.4, 0.3, 0.01
    law = NaturalLaw(gamma=gamma, rate=rho)
    with pytest.raises(InputError, match="layout for 14"):
        law.reset(x0[:-1], AdaptationScaling(scales[:-1], reference, None, layout))
    law.reset(x0, AdaptationScaling(scales, reference, None, layout))
    gain = gamma * reference * scales**2
    outside = np.r_[0:2, 12:14]
    x = x0.copy()
    for u in (rng.normal(size=14), np.r_[-3.0, 2.0, np.zeros(10), -40.0, 1.0]):
        law.update(u, dt)
        expected = x + dt * (gain * u - rho * (x - x0))
        expected[12:] = np.maximum(expected[12:], 0.0)
        np.testing.assert_allclose(law.estimate[outside], expected[outside], rtol=1e-13)
        x = law.estimate.copy()
    assert law.estimate[12] == 0.0 and law.estimate[1] < 0  # friction clipped, other not
    assert consistent_by_pinocchio(law.estimate[2:12])


def test_natural_law_rate_zero_is_allowed_nan_is_not_and_integer_starts_are_read_as_floats(rng):
    body = random_bodies(rng, 1)[0]
    scaling = AdaptationScaling(scaling_for(body, 0).scales[:10], 1.0, None, ParameterLayout(1))
    with pytest.raises(InputError, match="rate"):
        NaturalLaw(rate=float("nan"))
    pure, floats = NaturalLaw(rate=0.0), NaturalLaw(rate=0.0)
    rounded = np.round(body * 1000)  # in grams and g m^2 (lifted if rounding broke it)
    pure.reset(rounded.astype(int), scaling)
    floats.reset(rounded, scaling)
    np.testing.assert_array_equal(pure.estimate, floats.estimate)
    assert pure.estimate.dtype == float
    assert pure.describe() == "natural (gamma 1, leakage 0/s, own units)"
    assert pure.can_share(NaturalLaw(rate=0.0))
    assert not pure.can_share(NaturalLaw()) and not pure.can_share(NaturalLaw(2.0, 0.0))


def test_each_body_gain_has_mean_own_unit_diagonal_gamma_gamma_ref(rng):
    """The rate of each body is set so that mean(diag(L^-1 G_b L^-1)) = gamma gamma_ref."""
    bodies = random_bodies(rng, 3).reshape(-1)
    scaling = scaling_for(bodies, 1)
    scaling = AdaptationScaling(scaling.scales, 0.7, None, scaling.layout)
    law = NaturalLaw(gamma=2.5)
    law.reset(np.concatenate((bodies, [0.1, 0.2])), scaling)
    gain = law.small_signal_gain()
    for b in range(3):
        rows = slice(10 * b, 10 * b + 10)
        own = np.diag(gain[rows, rows]) / scaling.scales[rows] ** 2
        assert own.mean() == pytest.approx(2.5 * 0.7, rel=1e-12)
    np.testing.assert_allclose(np.diag(gain)[30:], 2.5 * 0.7 * scaling.scales[30:] ** 2)


def test_pseudo_inertia_works_on_stacks_symmetrises_and_gives_the_smallest_eigenvalue():
    rng = np.random.default_rng(5)
    bodies = random_bodies(rng, 6).reshape(2, 3, 10)
    J = pseudo.pseudo_inertia(bodies)
    assert J.shape == (2, 3, 4, 4)
    reference = [pin.PseudoInertia.FromDynamicParameters(b).toMatrix() for b in bodies[1]]
    np.testing.assert_allclose(J[1], reference, atol=1e-12)
    skew = rng.normal(size=(2, 3, 4, 4))
    skew -= np.swapaxes(skew, -1, -2)
    np.testing.assert_allclose(pseudo.parameters(J + skew), bodies, atol=1e-12)
    U = pseudo.dual(rng.normal(size=(2, 3, 10)))
    np.testing.assert_array_equal(U, np.swapaxes(U, -1, -2))
    smallest = pseudo.smallest_eigenvalue(bodies)
    np.testing.assert_allclose(smallest, np.linalg.eigvalsh(J)[..., 0], rtol=1e-12)
    assert (smallest > 0).all()
    point = pin.Inertia(2.0, np.array([0.1, -0.2, 0.3]), np.zeros((3, 3))).toDynamicParameters()
    assert pseudo.smallest_eigenvalue(point) == pytest.approx(0.0, abs=1e-12)
    assert pseudo.smallest_eigenvalue(point + np.r_[np.zeros(4), 1e-3, 0, 1e-3, 0, 0, 1e-3]) > 0


def test_body_leakage_holds_the_prior_and_pulls_back_at_its_rate(rng):
    """u = 0: J = J0 stays; away from it, one step moves J by -rho dt (J - J0) to first order."""
    body = random_bodies(rng, 1)[0]
    scaling = AdaptationScaling(scaling_for(body, 0).scales[:10], 1.0, None, ParameterLayout(1))
    law, rho, dt = NaturalLaw(rate=0.5), 0.5, 1e-3
    law.reset(body, scaling)
    for _ in range(20):
        law.update(np.zeros(10), dt)
    np.testing.assert_allclose(law.estimate, body, rtol=1e-12, atol=1e-14)
    law.update(input_for(law, 0.3, rng), 1.0)  # far from the prior
    J = pseudo.pseudo_inertia(law.estimate)
    law.update(np.zeros(10), dt)
    step = pseudo.pseudo_inertia(law.estimate) - J
    expected = -rho * dt * (J - pseudo.pseudo_inertia(body))
    np.testing.assert_allclose(step, expected, atol=1e-3 * np.abs(expected).max())


@pytest.mark.parametrize("route", ["input", "step"])
def test_a_step_leaving_double_precision_names_its_body_and_first_parameter(route):
    """Two entries before two bodies; only body 1's step leaves double precision: either its
    input is infinite (the exponent F' U F is not finite, which eigh would refuse with a
    LinAlgError) or a finite exponent, all of whose entries are 0.5e308, has the eigenvalue
    2e308. Over and invalid are ignored, as the controller runs the law. The error names body
    1 and its first parameter, 2 + 10 = 12, and the estimate is unchanged."""
    rng = np.random.default_rng(3)
    bodies = random_bodies(rng, 2)
    own = scaling_for(bodies.reshape(-1), 0)
    layout = ParameterLayout(bodies=2, other=2)
    law = NaturalLaw(rate=0.0)
    law.reset(
        np.concatenate(([0.5, -0.5], bodies.reshape(-1))),
        AdaptationScaling(np.concatenate((np.ones(2), own.scales)), 1.0, None, layout),
    )
    before = law.estimate.copy()
    u, dt = np.zeros(22), 1e-3
    if route == "input":
        u[12] = np.inf
    else:  # U with F' U F = ones (4, 4) for body 1's factor F, and rate dt = 0.5e308
        F = law._factor[1]
        F_inv = np.linalg.inv(F)
        duals = pseudo.dual(np.eye(10)).reshape(10, 16).T
        u[12:] = np.linalg.lstsq(duals, (F_inv.T @ np.ones((4, 4)) @ F_inv).ravel())[0]
        dt = 0.5e308 / law._rates[1]
    with np.errstate(over="ignore", invalid="ignore"):
        with pytest.raises(SimulationError) as info:
            law.update(u, dt)
    assert str(info.value) == (
        "natural law: the step of body 1 (parameters 12..) is not finite: the input "
        "u = Y' sigma left double precision"
    )
    np.testing.assert_array_equal(law.estimate, before)
