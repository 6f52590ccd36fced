"""The barrier law: mirror descent on Slotine-Li's quadratic plus a log-det barrier."""

import copy
import dataclasses
import math
import pickle
import warnings

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

from pinadapt import InputError, SimulationError
from pinadapt.laws import REGISTRY, BarrierLaw, SlotineLiLaw, describe_laws, make_law
from pinadapt.laws import barrier as barrier_law
from pinadapt.studies.scenario import Scenario, simulate_scenario
from test_law_consistent import consistent_by_pinocchio, random_bodies, scaling_for


def log_det(pi):
    """sum_b log det J_b by Pinocchio's pseudo-inertia (independent of the law's own)."""
    total = 0.0
    for body in pi.reshape(-1, 10):
        sign, value = np.linalg.slogdet(pin.PseudoInertia.FromDynamicParameters(body).toMatrix())
        assert sign > 0
        total += value
    return total


def potential(law, pi):
    """psi(pi) = pi' Gamma^-1 pi / 2 - beta log det J(pi), for the bodies (no friction)."""
    n = pi.size
    return 0.5 * np.sum(pi**2 / law._gain[:n]) - law._beta * log_det(pi)


def gradient(law, pi, h=1e-7):
    """grad psi by central differences, each entry stepped by h times its scale."""
    out = np.zeros_like(pi)
    for i in range(pi.size):
        e = np.zeros_like(pi)
        e[i] = h * max(abs(pi[i]), 1e-3)
        out[i] = (potential(law, pi + e) - potential(law, pi - e)) / (2 * e[i])
    return out


def closed_form_gradient(law, pi):
    """grad psi(pi) = Gamma^-1 pi - beta tr(J^-1 J(e_k)), by Pinocchio's pseudo-inertia (J
    is linear in pi: Pinocchio's J of the unit vectors).
    """
    grad = pi / law._gain[: pi.size]
    for k, body in enumerate(pi.reshape(-1, 10)):
        Jinv = np.linalg.inv(pin.PseudoInertia.FromDynamicParameters(body).toMatrix())
        for i in range(10):
            unit = pin.PseudoInertia.FromDynamicParameters(np.eye(10)[i]).toMatrix()
            grad[10 * k + i] -= law._beta * np.trace(Jinv @ unit)
    return grad


def bregman(law, a, b):
    """D(a || b) = psi(a) - psi(b) - grad psi(b)' (a - b), the gradient in closed form."""
    return potential(law, a) - potential(law, b) - closed_form_gradient(law, b) @ (a - b)


def barrier_on(rng, nb, barrier=1e-3, nv=0):
    pi = random_bodies(rng, nb).reshape(-1)
    law = BarrierLaw(gamma=1.0, barrier=barrier)
    law.reset(np.concatenate((pi, np.zeros(2 * nv))), scaling_for(pi, nv))
    return law


@pytest.mark.parametrize("seed", range(3))
def test_every_body_stays_consistent_for_inputs_of_any_size(seed):
    rng = np.random.default_rng(seed)
    law = barrier_on(rng, int(rng.integers(1, 5)))
    n = law.estimate.size
    for size in (1e-2, 1.0, 1e2, 1e4, 1e6):  # own-unit steps from tiny to absurd
        for _ in range(5):
            u = rng.normal(size=n) * size * law._gain.size / law._gain / n
            law.update(u, 1e-3)
            assert consistent_by_pinocchio(law.estimate)


def settle(law, periods=40):
    """Periods without input: the estimate converges to the exact law's, grad psi^-1(z)."""
    for _ in range(periods):
        law.update(np.zeros(law.estimate.size), 1e-3)
    return law.estimate.copy()


def dual_norm(law, v):
    """sqrt(v' H^-1 v / beta) at the law's estimate (H^-1: its small-signal gain)."""
    return math.sqrt(v @ law.small_signal_gain()[: v.size, : v.size] @ v / law._beta)


def test_the_step_solves_the_mirror_equation_and_dissipates_the_bregman_divergence():
    rng = np.random.default_rng(4)
    law = barrier_on(rng, 2, barrier=1e-2)
    pi = law.estimate.copy()
    truth = random_bodies(rng, 2).reshape(-1)
    u = rng.normal(size=pi.size) * 5.0 / np.sqrt(law._gain)
    dt = 1e-3
    length = dual_norm(law, dt * u)
    assert 0.01 < length < barrier_law.RADIUS  # a chord step
    law.update(u, dt)
    # one period leaves less than (1 - RADIUS)^-2 - 1 of its step to the next ones
    lag = gradient(law, law.estimate) - gradient(law, pi) - dt * u
    assert dual_norm(law, lag) < ((1 - barrier_law.RADIUS) ** -2 - 1) * length
    assert dual_norm(law, lag) > 1e-6 * length  # not the exact step: a chord step
    after = settle(law)
    # grad psi(pi+) - grad psi(pi) = dt u, with psi's gradient by finite differences
    np.testing.assert_allclose(gradient(law, after) - gradient(law, pi), dt * u, rtol=1e-4)
    # the discrete Lyapunov identity of mirror descent:
    # D(pi*||pi+) - D(pi*||pi) = dt u' (pi+ - pi*) - D(pi+||pi), the last term <= 0
    change = bregman(law, truth, after) - bregman(law, truth, pi)
    expected = dt * u @ (after - truth) - bregman(law, after, pi)
    assert bregman(law, after, pi) > 0
    assert change == pytest.approx(expected, rel=1e-5, abs=1e-12 * abs(dt * u @ truth))


def test_the_estimate_lags_the_exact_law_by_a_fraction_of_a_step_and_never_drifts():
    """200 periods of random input: z stays grad psi(pi_0) + the sum of dt u (Pinocchio's
    gradient at the start), every estimate is within (1 - RADIUS)^-2 - 1 of one period's
    step of the exact law's (solved to 1e-8 by damped Newton from it), and without input
    the estimate reaches the exact one geometrically."""
    rng = np.random.default_rng(21)
    law = barrier_on(rng, 3, barrier=1e-2)
    dual = law._dual
    total = closed_form_gradient(law, law.estimate)
    bound = (1 - barrier_law.RADIUS) ** -2 - 1
    kept = 0
    for _ in range(200):
        u = rng.normal(size=law.estimate.size) * 3.0 / np.sqrt(law._gain)
        reference = dual.reference.copy()
        law.update(u, 1e-3)
        kept += not np.array_equal(reference, dual.reference)
        total += 1e-3 * u
        exact = barrier_law.mirror_step(law.estimate, dual.z, law._weights, law._inverse_gain, "")
        lag = closed_form_gradient(law, law.estimate) - dual.z
        assert dual_norm(law, lag) <= bound * dual_norm(law, 1e-3 * u)
        assert np.abs(law.estimate - exact).max() < 0.1 * np.abs(1e-3 * law._gain * u).max()
    np.testing.assert_allclose(dual.z, total, rtol=1e-9, atol=1e-12 * np.abs(total).max())
    assert 2 <= kept < 100  # the Hessian is kept across periods, and computed again
    for _ in range(30):
        law.update(np.zeros(law.estimate.size), 1e-3)
    lag = closed_form_gradient(law, law.estimate) - dual.z
    assert dual_norm(law, lag) < 1e-9


def test_the_dual_state_put_back_continues_the_run_exactly():
    """state() into another law at the same estimate (as the compiled period's write-back
    does): the next periods are the same, the kept Hessian computed again at its point."""
    rng = np.random.default_rng(24)
    law = barrier_on(rng, 2, barrier=1e-2)
    inputs = rng.normal(size=(6, law.estimate.size)) / np.sqrt(law._gain)
    for u in inputs[:3]:
        law.update(u, 1e-3)
    assert 0.0 < law._dual.squared_distance < math.inf  # a kept Hessian, moved from
    other = copy.deepcopy(law)
    other._dual = barrier_law.DualMirror(law.estimate[:20], law._weights, law._inverse_gain)
    other._dual.set_state(law._dual.state())
    for u in inputs[3:]:
        law.update(u, 1e-3)
        other.update(u, 1e-3)
        np.testing.assert_array_equal(other.estimate, law.estimate)


def test_a_step_exactly_at_the_radius_is_a_chord_step(monkeypatch):
    rng = np.random.default_rng(25)
    law = barrier_on(rng, 2, barrier=1e-2)
    u = rng.normal(size=law.estimate.size) / np.sqrt(law._gain)
    probe = copy.deepcopy(law)
    probe.update(u, 1e-3)  # its first step from a fresh Hessian: the distance is its length
    monkeypatch.setattr(barrier_law, "RADIUS", math.sqrt(probe._dual.squared_distance))
    law.update(u, 1e-3)
    assert law._dual.squared_distance == probe._dual.squared_distance  # kept, not exact


def test_a_law_pickled_before_its_dual_point_starts_it_from_its_estimate():
    """A state saved by pinadapt before the dual form has no ``_dual``: unpickled, the law
    goes on as one reset at that estimate (z = grad psi of it)."""
    rng = np.random.default_rng(23)
    law = barrier_on(rng, 2, barrier=1e-2)
    u = rng.normal(size=law.estimate.size) / np.sqrt(law._gain)
    law.update(u, 1e-3)
    old = law.__dict__.copy()
    del old["_dual"]
    restored = pickle.loads(pickle.dumps(law))
    restored.__dict__.clear()
    restored.__setstate__(old)
    np.testing.assert_allclose(
        restored._dual.z, closed_form_gradient(law, law.estimate), rtol=1e-9, atol=1e-12
    )
    assert math.isinf(restored._dual.squared_distance)
    restored.update(u, 1e-3)
    assert consistent_by_pinocchio(restored.estimate)


def test_the_hessian_is_computed_again_exactly_when_the_step_would_leave_its_radius():
    rng = np.random.default_rng(22)
    law = barrier_on(rng, 2, barrier=1e-2)
    dual = law._dual
    direction = rng.normal(size=law.estimate.size) / np.sqrt(law._gain)
    # the first step's length in the norm of the barrier's Hessian B at the start
    step = law.small_signal_gain() @ (1e-3 * direction)
    B = barrier_law._barrier_hessians(barrier_law._inverse_terms(law.estimate), law._weights)
    unit = math.sqrt(step @ scipy.linalg.block_diag(*B) @ step / law._weights.min())
    assert unit < dual_norm(law, 1e-3 * direction)  # B < H = G + B
    law.update(0.3 * barrier_law.RADIUS / unit * direction, 1e-3)  # the first: computed
    reference, moved = dual.reference.copy(), math.sqrt(dual.squared_distance)
    # the distance kept is the step's length in that norm
    assert moved == pytest.approx(0.3 * barrier_law.RADIUS, rel=1e-6)
    law.update(0.3 * barrier_law.RADIUS / unit * direction, 1e-3)
    np.testing.assert_array_equal(dual.reference, reference)  # 0.6 RADIUS: kept
    law.update(0.6 * barrier_law.RADIUS / unit * direction, 1e-3)  # 1.2 RADIUS: anew
    assert not np.array_equal(dual.reference, reference)
    assert math.sqrt(dual.squared_distance) == pytest.approx(0.6 * barrier_law.RADIUS, rel=0.05)


@pytest.mark.parametrize("mass", [1.0, 1e-6])
def test_a_long_damped_step_solves_the_mirror_equation_for_heavy_and_light_bodies(mass):
    """Bodies scaled to mass (kg scale 1 or 1e-6, the same shapes): a step long enough to be
    damped still ends on the solution of grad psi(pi+) = grad psi(pi) + dt u, whatever the
    bodies' scale (the Newton iteration's stopping tests are relative)."""
    rng = np.random.default_rng(9)
    pi = random_bodies(rng, 2).reshape(-1) * mass
    law = BarrierLaw(barrier=1e-2)
    law.reset(pi, scaling_for(pi, 0))
    u = rng.normal(size=20) * 300.0 / np.sqrt(law._gain)
    drive = 1e-3 * u  # the Newton decrement of the first iterate: damped beyond 1/4
    assert math.sqrt(drive @ law.small_signal_gain() @ drive / law._beta) > 1.0
    before = law.estimate.copy()
    law.update(u, 1e-3)
    after = law.estimate.copy()
    assert consistent_by_pinocchio(after)
    change = closed_form_gradient(law, after) - closed_form_gradient(law, before)
    np.testing.assert_allclose(change, 1e-3 * u, rtol=1e-6, atol=1e-9 * np.abs(1e-3 * u).max())


def test_the_gain_is_below_slotine_li_and_reaches_it_as_the_barrier_vanishes():
    rng = np.random.default_rng(5)
    pi = random_bodies(rng, 3).reshape(-1)
    scaling = scaling_for(pi, 0)
    plain = SlotineLiLaw()
    plain.reset(pi, scaling)
    Gamma = np.diag(plain.small_signal_gain())
    for barrier in (1e-1, 1e-3):
        law = BarrierLaw(barrier=barrier)
        law.reset(pi, scaling)
        G = law.small_signal_gain()
        np.testing.assert_allclose(G, G.T, atol=1e-12 * np.abs(G).max())
        scale = np.sqrt(np.diag(Gamma))
        # Gamma - G >= 0 (Loewner), checked in own units
        gap = (Gamma - G) / np.outer(scale, scale)
        assert np.linalg.eigvalsh(gap)[0] > -1e-12
        assert np.linalg.eigvalsh(gap)[-1] > 1e-6  # the barrier slows some direction
    # thin boxes: the barrier's curvature is up to ~1e6 times the quadratic's in own units
    law = BarrierLaw(barrier=1e-13)
    law.reset(pi, scaling)
    own = (law.small_signal_gain() - Gamma) / np.outer(scale, scale)
    np.testing.assert_allclose(own, 0.0, atol=1e-5)
    # a small step is the small-signal gain times u dt
    u = rng.normal(size=pi.size) / np.sqrt(np.diag(Gamma))
    law = BarrierLaw(barrier=1e-2)
    law.reset(pi, scaling)
    G = law.small_signal_gain()
    law.update(u, 1e-7)
    np.testing.assert_allclose(law.estimate - pi, 1e-7 * G @ u, rtol=1e-5, atol=1e-20)


def coupled_quadratic(gain, N, delta):
    """G = Gamma^-1 - (1 - delta) Gamma^-1 N (N' Gamma^-1 N)^-1 N' Gamma^-1, written out."""
    GN = N / gain[:, None]
    return np.diag(1.0 / gain) - (1.0 - delta) * GN @ np.linalg.solve(N.T @ GN, GN.T)


def test_along_unidentifiable_directions_the_step_solves_the_coupled_mirror_equation():
    rng = np.random.default_rng(11)
    pi = random_bodies(rng, 3).reshape(-1)
    scaling = scaling_for(pi, 1)
    N = rng.normal(size=(30, 4)) * scaling.scales[:30, None]  # directions across bodies
    law = BarrierLaw(barrier=1e-2, unidentifiable=1e-3)
    law.reset(
        np.concatenate((pi, np.zeros(2))),
        dataclasses.replace(scaling, unidentifiable=np.vstack((N, np.zeros((2, 4))))),
    )
    G = coupled_quadratic(law._gain[:30], N, law.unidentifiable)

    def gradient(x):  # grad psi = G x - beta grad log det J, by Pinocchio's J
        return G @ x + (closed_form_gradient(law, x) - x / law._gain[:30])

    for size in (1.0, 1e2):  # a short step and a long, damped one
        before = law.estimate[:30].copy()
        u = np.concatenate((rng.normal(size=30) * size / np.sqrt(law._gain[:30]), [0, 0]))
        law.update(u, 1e-3)
        after = settle(law)[:30]
        assert consistent_by_pinocchio(after)
        change = gradient(after) - gradient(before)
        np.testing.assert_allclose(change, 1e-3 * u[:30], rtol=1e-6, atol=1e-8 * size)
    # the small-signal gain is H^-1 with H = G + the barrier's curvature: along Gamma^-1 N
    # (what u never contains) it is about 1 / delta times Slotine-Li's, whatever the size of
    # Gamma (gamma 1e16: the whitened N = Gamma^-1/2 N has singular values below 1e-5)
    for gamma in (1.0, 1e16):
        law = BarrierLaw(gamma=gamma, barrier=1e-18)  # its curvature far below delta's
        law.reset(pi, dataclasses.replace(scaling_for(pi, 0), unidentifiable=N))
        whitened = np.linalg.svd(N / np.sqrt(law._gain)[:, None], compute_uv=False)
        assert (whitened.max() > 1) if gamma == 1.0 else (whitened.max() < 1e-5)
        gain = law.small_signal_gain()
        direction = N[:, 0] / law._gain
        np.testing.assert_allclose(
            gain @ direction, N[:, 0] / law.unidentifiable, rtol=1e-4, atol=1e-6 * np.abs(N).max()
        )
        # and Slotine-Li's own gain on every u orthogonal to N
        u = rng.normal(size=30) / np.sqrt(law._gain)
        u -= N @ np.linalg.lstsq(N, u, rcond=None)[0]
        np.testing.assert_allclose(
            gain @ u, law._gain * u, rtol=1e-5, atol=1e-8 * np.abs(law._gain * u).max()
        )


def test_a_body_at_its_edge_moves_along_what_no_torque_sees_and_tracks_as_slotine_li(
    write_urdf,
):
    import pinadapt
    from helpers import chain_urdf
    from pinadapt.controller import AdaptiveController
    from pinadapt.laws import AdaptationScaling

    # one joint about the vertical z: no gravity torque, so of its body only the inertia
    # about the axis is seen; a thin disc whose Izz is 0.5 % below Ixx + Iyy (its edge)
    robot = pinadapt.load_robot(write_urdf(chain_urdf(["revolute"], [2.0], [(0.01, 0.01, 0.0199)])))
    controller = AdaptiveController(robot, "slotine-li", K=1.0, Lambda=1.0)
    scales, layout = controller.parameter_scales(), controller.parameter_layout()
    base, p = robot.base_parameters(), robot.parameters().size
    initial = np.concatenate((robot.parameters(), np.zeros(2)))
    start = base.base(robot.parameters())[0]
    unidentifiable = controller.unidentifiable()
    assert unidentifiable.shape[1] == 9  # all of the body but its inertia about the axis
    # (barrier weight, largest lag of the law with N, least lag of the law without), the lag
    # as a fraction of Slotine-Li's change; measured 3.2 % / 27 % and 0.07 % / 6.6 %
    for weight, lag_with, lag_without in ((1e-2, 0.05, 0.2), (1e-4, 0.002, 0.05)):
        laws = {
            "slotine-li": SlotineLiLaw(),
            "with N": BarrierLaw(barrier=weight),
            "without": BarrierLaw(barrier=weight),
        }
        for label, law in laws.items():
            directions = unidentifiable if label == "with N" else None
            law.reset(initial, AdaptationScaling(scales, 1.0, None, layout, None, directions))
        zero = np.zeros(1)
        for _ in range(200):  # sigma = 1, ddq_r = 1: u pushes the inertia about the axis up
            u = np.concatenate((robot.regressor(zero, zero, zero, np.ones(1))[0], [0.0, 0.0]))
            for law in laws.values():
                law.update(u, 1e-2)
        seen = {label: base.base(law.estimate[:p])[0] for label, law in laws.items()}
        change = seen["slotine-li"] - start
        assert not consistent_by_pinocchio(laws["slotine-li"].estimate[:10])  # it left the set
        for label in ("with N", "without"):
            assert consistent_by_pinocchio(laws[label].estimate[:10])
        # with N the torque model is Slotine-Li's up to the barrier's weight (the disc
        # thickened: Ixx and Iyy grew); without, the inertia about the axis is held back
        assert seen["slotine-li"] - seen["with N"] < lag_with * change
        assert seen["slotine-li"] - seen["without"] > lag_without * change


def test_friction_stays_non_negative_and_other_entries_follow_the_gradient():
    from pinadapt.laws import AdaptationScaling, ParameterLayout

    rng = np.random.default_rng(6)
    body = random_bodies(rng, 1)[0]
    plain = scaling_for(body, 0)
    # two entries of a regressor of their own, one body, two joints' friction, scales != 1
    scales = np.concatenate(([3.0, 0.5], plain.scales, [2.0, 4.0, 0.25, 8.0]))
    layout = ParameterLayout(bodies=1, friction=4, other=2)
    law = BarrierLaw(gamma=1.5)
    law.reset(
        np.concatenate(([-1.0, 2.0], body, np.zeros(4))),
        AdaptationScaling(scales, 7.0, None, layout),
    )
    gain = 1.5 * 7.0 * scales**2
    u = np.zeros(16)
    u[:2] = [-4.0, 5.0]
    u[12:] = [-1e9, 2.0, -1e9, 3.0]
    law.update(u, 1e-3)
    # other entries: the plain gradient, negative allowed; friction: projected at 0
    np.testing.assert_allclose(law.estimate[:2], [-1.0 - 4e-3 * gain[0], 2.0 + 5e-3 * gain[1]])
    np.testing.assert_allclose(law.estimate[12:], [0.0, 2e-3 * gain[13], 0.0, 3e-3 * gain[15]])
    np.testing.assert_array_equal(law.estimate[2:12], body)  # no input to the body


def test_the_mirror_equation_holds_for_long_damped_steps_too():
    rng = np.random.default_rng(9)
    law = barrier_on(rng, 3, barrier=1e-2)
    for size in (1e1, 1e2, 1e3):  # long steps: the first Newton steps are damped
        pi = law.estimate.copy()
        u = rng.normal(size=pi.size) * size / np.sqrt(law._gain)
        law.update(u, 1e-3)
        assert consistent_by_pinocchio(law.estimate)
        after = settle(law)
        change = closed_form_gradient(law, after) - closed_form_gradient(law, pi)
        np.testing.assert_allclose(change, 1e-3 * u, rtol=1e-6, atol=1e-8 * np.abs(1e-3 * u).max())


def test_a_non_finite_step_names_its_body_and_parameters():
    rng = np.random.default_rng(10)
    law = barrier_on(rng, 2)
    u = np.zeros(20)
    u[13] = np.nan
    with pytest.raises(SimulationError, match=r"step of body 1 \(parameters 10\.\.\)"):
        law.update(u, 1e-3)
    u[13] = 1e300  # dt u is finite, the Newton step overflows
    with pytest.raises(SimulationError, match="step of body 1 is not finite"):
        law.update(u, 1e-3)


def test_the_consistency_test_refuses_rounding_level_and_indefinite_bodies():
    from pinadapt.laws.barrier import _positive_definite

    V = np.linalg.qr(np.random.default_rng(11).normal(size=(4, 4)))[0]

    def J(*eigenvalues):
        return V @ np.diag(eigenvalues) @ V.T

    stack = np.array(
        [
            J(1e-11, 1.0, 2.0, 3.0),
            J(1e-13, 1.0, 2.0, 3.0),
            J(-1e-3, 1.0, 2.0, 3.0),
            J(3e-3, 1e-3, 2.0, 3.0),
            J(1e-2, 1.0, 2.0, 1e3),
        ]
    )
    np.testing.assert_array_equal(_positive_definite(stack), [True, False, False, True, True])
    # relative to the largest eigenvalue: 1e-10 passes beside 1, not beside 1e3
    np.testing.assert_array_equal(
        _positive_definite(np.array([J(1e-10, 1, 1, 1), J(1e-10, 1, 1, 1e3)])), [True, False]
    )


def test_a_singular_or_inconsistent_start_is_lifted_and_stays_consistent():
    rng = np.random.default_rng(7)
    good = random_bodies(rng, 1)[0]
    bad = good.copy()
    bad[4] = 10 * (good[6] + good[9])  # triangle inequality broken
    pi = np.concatenate((good, np.zeros(10), bad))
    law = BarrierLaw()
    law.reset(pi, scaling_for(np.concatenate((good, good, good)), 0))
    np.testing.assert_array_equal(law.estimate[:10], good)
    assert consistent_by_pinocchio(law.estimate)
    # as the natural law: a massless frame gets J = 1e-4 diag(m r^2 x3, m) in its scales
    scales = scaling_for(np.concatenate((good, good, good)), 0).scales
    moment = 2e-4 * scales[14]
    np.testing.assert_allclose(law.estimate[10], 1e-4 * scales[10], rtol=1e-9)
    np.testing.assert_allclose(
        law.estimate[11:20], [0, 0, 0, moment, 0, moment, 0, 0, moment], atol=1e-15
    )
    for _ in range(50):
        law.update(rng.normal(size=30) * 1e3 / np.sqrt(law._gain), 1e-3)
        assert consistent_by_pinocchio(law.estimate)


def test_options_layout_registry_and_non_finite_inputs():
    with pytest.raises(InputError, match="layout"):
        BarrierLaw().reset(np.ones(10))
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(InputError, match="barrier law weight"):
            BarrierLaw(barrier=bad)
    with pytest.raises(InputError, match="barrier law gamma"):
        BarrierLaw(gamma=0.0)
    rng = np.random.default_rng(12)
    pi = random_bodies(rng, 1).reshape(-1)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # refused, with no overflow warning on the way
        with pytest.raises(InputError, match="leaves double precision"):
            BarrierLaw(gamma=1e306).reset(pi, scaling_for(pi * 1e3, 0))
    law = make_law("barrier", barrier=1e-3)
    assert isinstance(law, BarrierLaw) and law.barrier == 1e-3
    assert law.describe() == "barrier (gamma 1, barrier 0.001, unidentifiable 0.0001, own units)"
    assert law.can_share(BarrierLaw(barrier=1e-3)) and not law.can_share(BarrierLaw())
    assert not law.can_share(BarrierLaw(gamma=2.0, barrier=1e-3))
    assert law.design_multiple() == 1.0 and BarrierLaw(gamma=3.0).design_multiple() == 3.0
    marks = {entry["name"]: entry["physically_consistent"] for entry in describe_laws()}
    assert marks["barrier"] is True
    rng = np.random.default_rng(8)
    law = barrier_on(rng, 1)
    with pytest.raises(SimulationError, match="not finite"):
        law.update(np.full(10, np.nan), 1e-3)
    # unidentifiable directions of the wrong shape or not finite are refused by shape
    scaling = scaling_for(pi, 0)
    for bad in (np.ones(10), np.ones((9, 2)), np.full((10, 1), np.nan)):
        with pytest.raises(InputError, match=r"finite \(10, k\) array, got shape"):
            BarrierLaw().reset(pi, dataclasses.replace(scaling, unidentifiable=bad))
    assert BarrierLaw().uses_unidentifiable() and not SlotineLiLaw().uses_unidentifiable()
    # a bool from every law of the registry, True for the laws with a barrier part (default)
    for name in REGISTRY:
        answer = make_law(name).uses_unidentifiable()
        assert type(answer) is bool and answer == (name in ("barrier", "barrier-natural")), name
    assert make_law("leak", base="barrier").uses_unidentifiable() is True
    for bad in (0.0, 1.5, np.nan):
        with pytest.raises(InputError, match="unidentifiable weight"):
            BarrierLaw(unidentifiable=bad)
    assert not law.can_share(BarrierLaw(barrier=1e-3, unidentifiable=1e-2))
    # delta = 1: no direction is free, the law is the per-body one with or without N
    free = np.ones((10, 1))
    one = BarrierLaw(unidentifiable=1.0)
    assert not one.uses_unidentifiable()
    per_body = BarrierLaw(unidentifiable=1.0)
    one.reset(pi, dataclasses.replace(scaling, unidentifiable=free))
    per_body.reset(pi, scaling)
    u = rng.normal(size=10) / np.sqrt(one._gain)
    one.update(u, 1e-3)
    per_body.update(u, 1e-3)
    np.testing.assert_allclose(one.estimate, per_body.estimate, rtol=1e-12)
    # directions that are all zero free nothing: the law is the one without them
    zero, none = BarrierLaw(), BarrierLaw()
    zero.reset(pi, dataclasses.replace(scaling, unidentifiable=np.zeros((10, 1))))
    none.reset(pi, scaling)
    zero.update(u, 1e-3)
    none.update(u, 1e-3)
    np.testing.assert_array_equal(zero.estimate, none.estimate)


def test_a_step_beyond_double_precision_names_its_body_without_a_numpy_warning():
    """A finite drive whose Newton step overflows: refused by name (SimulationError), with
    no RuntimeWarning on the way. Huge random entries on body 1 alone make products of both
    signs overflow (the sum is inf - inf): body 1 is named; entries whose products are each
    finite (0.9e308) but whose sum overflows name body 0, the first."""
    rng = np.random.default_rng(3)
    law = barrier_on(rng, 2, barrier=1e-2)
    u = np.zeros(20)
    u[10:] = rng.normal(size=10) * 1e200 / np.sqrt(law._gain[10:])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(SimulationError, match=r"the step of body 1 is not finite"):
            law.update(u, 1e-3)
        law = barrier_on(np.random.default_rng(3), 2, barrier=1e-2)
        u = np.zeros(20)
        u[:10] = np.sqrt(0.9e308) / np.sqrt(law._gain[:10]) / 1e-3  # drive dt u: finite
        with pytest.raises(SimulationError, match=r"the step of body 0 is not finite"):
            law.update(u, 1e-3)


def test_closed_loop_consistent_and_tracking_like_slotine_li(two_link):
    results, settings = simulate_scenario(
        two_link, ["slotine-li", "barrier"], Scenario(duration=1.0, mass_scale=1.3)
    )
    barrier, plain = results["barrier"], results["slotine-li"]
    # the scenario matched the barrier law's gamma_ref to the design margin, as Slotine-Li's
    margins = settings["margins"]
    assert margins["barrier"]["rho_K"] == pytest.approx(settings["adaptation_margin"], rel=1e-9)
    assert margins["slotine-li"]["rho_K"] == pytest.approx(settings["adaptation_margin"], rel=1e-9)
    assert barrier.completed and plain.completed
    assert barrier.metrics()["consistent_fraction"] == 1.0
    assert plain.metrics()["consistent_fraction"] < 0.5  # two_link's rods leave at once
    e_barrier = sum(barrier.metrics()["error_norm_sampled"])
    assert e_barrier <= 1.2 * sum(plain.metrics()["error_norm_sampled"])


@pytest.mark.parametrize("seed", range(3))
def test_closed_loop_on_random_chains_with_noise_stays_consistent(seed, write_urdf):
    import pinadapt
    from helpers import chain_urdf

    rng = np.random.default_rng(seed)
    kinds = list(rng.choice(["revolute", "prismatic", "continuous"], size=3))
    masses = list(rng.uniform(0.05, 5.0, 3))
    # principal moments near the triangle inequality's edge (thin rods) as well as inside
    inertias = [
        tuple(m * rng.uniform(1e-4, 1e-2) * np.r_[1.0, 1.0, rng.uniform(0.01, 1.9)]) for m in masses
    ]
    robot = pinadapt.load_robot(write_urdf(chain_urdf(kinds, masses, inertias)))
    scenario = Scenario(
        duration=0.5, mass_scale=1.4, noise_position=1e-3, noise_velocity=1e-2, seed=seed
    )
    results, _ = simulate_scenario(robot, ["barrier", "barrier-natural"], scenario)
    for result in results.values():
        assert result.t[-1] > 0.1
        assert np.all(result.pseudo_inertia_eigenvalue > 0)
        for estimate in result.parameter_estimate[:: max(1, len(result.t) // 20)]:
            assert consistent_by_pinocchio(estimate)


def test_the_controller_computes_the_unidentifiable_directions_for_the_laws_that_use_them(ur5):
    from pinadapt.controller import AdaptiveController
    from pinadapt.laws import AdaptationScaling

    n = ur5.parameters().size + 2 * ur5.nv
    scaling = AdaptationScaling(np.ones(n))
    cases = {
        "slotine-li": False,
        "barrier": True,
        "leak over barrier": True,
        "slotine-li, barrier friction": True,
    }
    for label, uses in cases.items():
        law = make_law("leak", base="barrier") if label.startswith("leak") else label.split(",")[0]
        friction = "barrier" if "friction" in label else None
        controller = AdaptiveController(
            ur5, law, K=1.0, Lambda=1.0, scaling=scaling, friction_law=friction
        )
        given = controller.scaling.unidentifiable
        assert (given is not None) == uses, label
    np.testing.assert_array_equal(given, controller.unidentifiable())
    p = ur5.dynamics_regressor.n_inertial
    assert given.shape == (n, ur5.base_parameters().null_space(p).shape[1])
    # a slice keeps the directions inside it: none reach the friction
    assert scaling.part(slice(0, n)).unidentifiable is None
    with_directions = controller.scaling
    assert with_directions.part(slice(p, n)).unidentifiable.shape == (n - p, 0)
    assert with_directions.part(slice(0, p)).unidentifiable.shape == (p, given.shape[1])
    # a direction across the slice's edge is left out, one inside kept
    across = np.zeros((n, 2))
    across[[0, p], 0] = 1.0
    across[1, 1] = 1.0
    part = AdaptationScaling(np.ones(n), unidentifiable=across).part(slice(0, p))
    np.testing.assert_array_equal(part.unidentifiable, across[:p, 1:])


def test_on_a_third_party_arm_it_tracks_within_1_2_of_slotine_li_every_sample_consistent():
    from pathlib import Path

    import pinadapt

    # koch's follower arm as mani-skill ships it: plain Slotine-Li leaves the consistent set
    # at once; the barrier law without the unidentifiable directions tracked 1.28x its error
    # (before them), with them 1.14x (measured)
    robot = pinadapt.load_robot(
        Path(__file__).parent / "data" / "urdfs" / "mani-skill" / "follower_arm_v1.1.urdf"
    )
    results, _ = simulate_scenario(robot, ["slotine-li", "barrier"], Scenario(duration=3.0))
    plain, barrier = results["slotine-li"].metrics(), results["barrier"].metrics()
    assert results["barrier"].completed and results["slotine-li"].completed
    assert barrier["consistent_fraction"] == 1.0 and plain["consistent_fraction"] < 0.05
    assert sum(barrier["error_norm_sampled"]) <= 1.2 * sum(plain["error_norm_sampled"])


def test_the_unidentifiable_directions_leave_armature_and_friction_alone(two_link):
    import pinadapt
    from pinadapt.controller import AdaptiveController
    from pinadapt.model.base_parameters import stacked_regressor
    from pinadapt.studies import paper

    # talos_arm has armature, whose columns repeat some bodies' (the inertia about the axis)
    robot = pinadapt.load_robot("talos_arm")
    controller = AdaptiveController(robot, "slotine-li", K=1.0, Lambda=1.0)
    N = controller.unidentifiable()
    bodies = 10 * controller.parameter_layout().bodies
    p = robot.parameters().size
    assert p > bodies and N.shape[0] == p + 2 * robot.nv
    np.testing.assert_array_equal(N[bodies:], 0.0)  # no armature, no friction
    W = stacked_regressor(robot.dynamics_regressor, robot.model, 20, np.random.default_rng(6))
    np.testing.assert_allclose(W @ N[:p], 0.0, atol=1e-9 * np.abs(W).max() * np.abs(N).max())
    # every body direction no torque sees is there: the null space of the body columns
    inside = W[:, :bodies] / np.maximum(np.linalg.norm(W[:, :bodies], axis=0), 1e-300)
    rank = np.linalg.matrix_rank(inside, tol=1e-9 * np.abs(inside).max())
    assert N.shape[1] == bodies - rank
    # a user's regressor of the same model (not the robot's own): the same directions,
    # found from it
    regressor = pinadapt.SlotineLiRegressor(robot.model)
    assert regressor is not robot.dynamics_regressor
    user = AdaptiveController(robot, "slotine-li", K=1.0, Lambda=1.0, regressor=regressor)
    N_user = user.unidentifiable()
    assert N_user.shape == N.shape
    np.testing.assert_array_equal(N_user[bodies:], 0.0)

    def projector(basis):
        Q, _ = np.linalg.qr(basis)
        return Q @ Q.T

    np.testing.assert_allclose(projector(N_user[:bodies]), projector(N[:bodies]), atol=1e-8)
    # a regressor of its own parameters (the paper's) has no bodies, hence no direction
    own = AdaptiveController(
        two_link, "slotine-li", K=1.0, Lambda=1.0, regressor=paper.TwoLinkPaperRegressor()
    )
    assert own.unidentifiable().shape == (own.parameter_layout().size, 0)


def test_leakage_over_the_coupled_law_pulls_every_direction_back_at_its_rate():
    rng = np.random.default_rng(13)
    pi = random_bodies(rng, 2).reshape(-1)
    N = rng.normal(size=(20, 3)) * scaling_for(pi, 0).scales[:, None]
    scaling = dataclasses.replace(scaling_for(pi, 0), unidentifiable=N)
    law = make_law("leak", base="barrier", rate=0.5)
    law.reset(pi, scaling)
    u = rng.normal(size=20) * 1e-3 / np.sqrt(law.base._gain)
    law.update(u, 1e-3)  # away from the prior, along N too
    settle(law.base)  # the barrier law reaches its exact estimate, without the leakage
    moved = law.base.estimate - pi
    law.update(np.zeros(20), 1e-3)  # then leakage alone: d theta = -rate (theta - theta0) dt
    step = law.estimate - (pi + moved)
    scale = np.abs(moved).max()
    np.testing.assert_allclose(step, -0.5 * 1e-3 * moved, rtol=1e-3, atol=1e-6 * 5e-4 * scale)


def test_the_robot_s_own_regressor_reuses_its_base_parameters(monkeypatch, two_link):
    """The null space of the robot's own regressor is the robot's cached one (a pivoted QR
    of 200 sampled regressors, made once per robot); a user's regressor gets its own."""
    import pinadapt
    from pinadapt.controller import AdaptiveController, adaptive

    made = []

    class Counting(adaptive.BaseParameters):
        def __init__(self, *args, **kwargs):
            made.append(args[0])
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(adaptive, "BaseParameters", Counting)
    own = AdaptiveController(two_link, "slotine-li", K=1.0, Lambda=1.0)
    own.unidentifiable()
    assert made == []
    regressor = pinadapt.SlotineLiRegressor(two_link.model)
    user = AdaptiveController(two_link, "slotine-li", K=1.0, Lambda=1.0, regressor=regressor)
    user.unidentifiable()
    assert made == [regressor]
