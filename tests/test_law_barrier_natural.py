"""The barrier and natural laws in parallel: the sum of a barrier-law estimate and a capped
natural one, consistent at every period, designed part by part."""

import numpy as np
import pinocchio as pin
import pytest

from pinadapt import InputError, SimulationError
from pinadapt.laws import BarrierLaw, BarrierNaturalLaw, NaturalLaw, describe_laws, make_law
from pinadapt.studies.scenario import Scenario, build_controllers, build_scenario, simulate_scenario
from test_law_consistent import consistent_by_pinocchio, random_bodies, scaling_for


def law_on(rng, nb, nv=1, **options):
    pi = random_bodies(rng, nb).reshape(-1)
    start = np.concatenate((pi, rng.uniform(0.0, 1.0, 2 * nv)))
    law = BarrierNaturalLaw(**options)
    law.reset(start, scaling_for(pi, nv))
    return law, start, scaling_for(pi, nv)


def natural_potential_gradient(pi, weights, quadratic):
    """grad of sum_b -w_b log det J_b(pi) + pi' diag(quadratic) pi / 2, J by Pinocchio."""
    grad = quadratic * pi
    for b, body in enumerate(pi.reshape(-1, 10)):
        Jinv = np.linalg.inv(pin.PseudoInertia.FromDynamicParameters(body).toMatrix())
        for i in range(10):
            unit = pin.PseudoInertia.FromDynamicParameters(np.eye(10)[i]).toMatrix()
            grad[10 * b + i] -= weights[b] * np.trace(Jinv @ unit)
    return grad


@pytest.mark.parametrize("seed", range(3))
def test_every_body_stays_consistent_and_friction_non_negative_for_any_input(seed):
    rng = np.random.default_rng(seed)
    law, _, _ = law_on(rng, 3, nv=2)
    gain = np.diag(law.small_signal_gain())
    for size in (1e-2, 1.0, 1e2, 1e5):
        for dt in (1e-3, 0.1):
            law.update(size * rng.normal(size=gain.size) / np.sqrt(gain), dt)
            assert consistent_by_pinocchio(law.estimate[:30]), (size, dt)
            assert np.all(law.estimate[30:] >= 0.0)


def test_the_estimate_is_the_sum_of_a_barrier_law_and_a_natural_part_on_their_shares():
    rng = np.random.default_rng(4)
    law, start, scaling = law_on(rng, 2, share=0.3, barrier=1e-2)
    barrier = BarrierLaw(gamma=0.7, barrier=1e-2)
    barrier.reset(0.7 * start, scaling)
    np.testing.assert_allclose(law.estimate, start, rtol=1e-12)
    second = law._parts[1]
    natural_start = start - barrier.estimate  # the natural part
    total = np.zeros(start.size)
    for _ in range(5):
        u = 30.0 * rng.normal(size=start.size) / np.sqrt(np.diag(law.small_signal_gain()))
        before = law.estimate - barrier.estimate
        law.update(u, 1e-3)
        barrier.update(u, 1e-3)
        total += 1e-3 * u
        after = law.estimate - barrier.estimate
        # its friction follows the projected gradient at 0.3 of Slotine-Li's gain
        expected = np.maximum(before[20:] + 1e-3 * 0.3 * scaling.unit_gain(22)[20:] * u[20:], 0)
        np.testing.assert_allclose(after[20:], expected, rtol=1e-12)
    for _ in range(40):  # no input: each part reaches its exact estimate
        law.update(np.zeros(start.size), 1e-3)
        barrier.update(np.zeros(start.size), 1e-3)
    settled = law.estimate - barrier.estimate
    # the natural part solves its own mirror equation for the same inputs
    change = natural_potential_gradient(
        settled[:20], second._weights, second._inverse_gain
    ) - natural_potential_gradient(natural_start[:20], second._weights, second._inverse_gain)
    np.testing.assert_allclose(change, total[:20], rtol=1e-6, atol=1e-9 * abs(total).max())


@pytest.mark.parametrize(("gamma", "factors"), [(1.0, (1.0, 1.0)), (2.0, (1.5, 0.4))])
def test_the_gain_at_the_start_is_the_barrier_laws_plus_the_natural_laws_on_their_shares(
    gamma, factors
):
    """With a cap far away the natural part's gain is the natural law's (its rates, at
    share a of gamma times its design factor, on its share of the prior: the natural gain
    does not depend on J's scale); the whole gain is the sum."""
    rng = np.random.default_rng(5)
    pi = random_bodies(rng, 2).reshape(-1)
    start, scaling = np.concatenate((pi, [0.3, 0.7])), scaling_for(pi, 1)
    law = BarrierNaturalLaw(gamma=gamma, share=0.25, cap=1e12).designed(factors)
    law.reset(start, scaling)
    barrier = BarrierLaw(gamma=0.75 * gamma * factors[0])
    natural = NaturalLaw(gamma=0.25 * gamma * factors[1])
    barrier.reset(0.75 * start, scaling)
    natural.reset(start, scaling)
    expected = barrier.small_signal_gain() + natural.small_signal_gain()
    np.testing.assert_allclose(law.small_signal_gain(), expected, rtol=1e-6, atol=1e-12)
    assert f"x{factors[0]:.3g} / x{factors[1]:.3g}" in law.describe()


def test_the_cap_is_in_units_of_the_whole_gain():
    """cap x gamma x Slotine-Li's own-unit gain, whatever the share and design factors."""
    rng = np.random.default_rng(8)
    pi = random_bodies(rng, 1).reshape(-1)
    law = BarrierNaturalLaw(gamma=3.0, share=0.2, cap=4.0).designed((0.5, 2.0))
    law.reset(pi, scaling_for(pi, 0))
    np.testing.assert_allclose(
        law._parts[1]._inverse_gain, 1.0 / (4.0 * 3.0 * scaling_for(pi, 0).unit_gain(10))
    )


def test_friction_stays_non_negative_and_other_entries_follow_the_gradient():
    from pinadapt.laws import AdaptationScaling, ParameterLayout

    rng = np.random.default_rng(6)
    body = random_bodies(rng, 1)[0]
    scales = np.concatenate(([3.0, 0.5], scaling_for(body, 0).scales, [2.0, 4.0, 0.25, 8.0]))
    layout = ParameterLayout(bodies=1, friction=4, other=2)
    law = BarrierNaturalLaw(gamma=1.5, share=0.2)
    start = np.concatenate(([-1.0, 2.0], body, [0.5, 0.0, 0.0, 1.0]))
    law.reset(start, AdaptationScaling(scales, 7.0, None, layout))
    gain = 1.5 * 7.0 * scales**2  # the two parts' gains add up to the whole
    u = np.zeros(16)
    u[:2] = [-4.0, 5.0]
    u[12:] = [-1e9, 2.0, -1e9, 3.0]
    law.update(u, 1e-3)
    np.testing.assert_allclose(law.estimate[:2], [-1.0 - 4e-3 * gain[0], 2.0 + 5e-3 * gain[1]])
    np.testing.assert_allclose(
        law.estimate[12:], [0.0, 2e-3 * gain[13], 0.0, 1.0 + 3e-3 * gain[15]]
    )
    np.testing.assert_allclose(law.estimate[2:12], body, rtol=1e-12)  # no input to the body


@pytest.mark.parametrize("growth", [1.0, 30.0, 1e3])
def test_the_natural_part_gain_stays_below_its_cap_and_reaches_it_as_bodies_grow(growth):
    rng = np.random.default_rng(6)
    law, start, scaling = law_on(rng, 2, share=0.5, cap=3.0)
    second = law._parts[1]
    weights = second._weights.copy()
    grown = start.copy()
    grown[:20] *= growth
    second.reset(grown, scaling)  # the part with its bodies grown, at the start's rates
    second._weights = weights
    cap = 3.0 * scaling.unit_gain(start.size)[:20]
    whitened = second.small_signal_gain()[:20, :20] / np.sqrt(np.outer(cap, cap))
    top = np.linalg.eigvalsh(whitened)[-1]
    assert top < 1.0
    if growth >= 1e3:
        assert top > 0.99  # the gain has grown to the cap


def test_the_scenario_designs_each_part_then_the_sum_at_the_margin(two_link):
    parts = build_scenario(two_link, Scenario(duration=1.0))
    options = {"barrier": 1.0, "unidentifiable": 0.5}  # the barrier part's own, not defaults
    controllers = build_controllers(
        {
            "sum": BarrierNaturalLaw(**options),
            "barrier": BarrierLaw(**options),
            "natural": NaturalLaw(),
        },
        parts,
    )
    reference = parts.scaling.reference
    law = controllers["sum"].estimator
    # the parts' factors are the ones the scenario gives each part as a law of its own
    np.testing.assert_allclose(
        law.factors,
        [controllers[k].scaling.reference / reference for k in ("barrier", "natural")],
        rtol=1e-12,
    )
    assert law.factors[1] != pytest.approx(1.0, abs=0.05)  # the design moved it
    # a modifier over it designs its parts the same way
    leak = build_controllers({"leak": make_law("leak", base=BarrierNaturalLaw(**options))}, parts)
    leak = leak["leak"].estimator
    assert leak.base.factors == law.factors and leak.value == 0.2
    results, settings = simulate_scenario(two_link, ["barrier-natural"], Scenario(duration=1.0))
    assert settings["margins"]["barrier-natural"]["rho_K"] == pytest.approx(
        settings["adaptation_margin"], rel=1e-9
    )
    assert results["barrier-natural"].metrics()["consistent_fraction"] == 1.0


def test_closed_loop_completes_consistent_and_tracks_within_1_2_of_slotine_li(two_link):
    results, _ = simulate_scenario(
        two_link, ["slotine-li", "barrier-natural"], Scenario(duration=1.0, mass_scale=1.3)
    )
    law, plain = results["barrier-natural"], results["slotine-li"]
    assert law.completed and plain.completed
    assert law.metrics()["consistent_fraction"] == 1.0
    assert plain.metrics()["consistent_fraction"] < 0.5
    assert sum(law.metrics()["error_norm_sampled"]) <= 1.2 * sum(
        plain.metrics()["error_norm_sampled"]
    )
    for estimate in law.parameter_estimate[:: len(law.t) // 20]:
        assert consistent_by_pinocchio(estimate)


def test_options_registry_and_errors():
    for bad, message in (
        ({"share": 0.0}, "barrier-natural law share must be in (0, 1), got 0.0"),
        ({"share": 1.0}, "barrier-natural law share must be in (0, 1), got 1.0"),
        ({"cap": 0.0}, "barrier-natural law cap must be a positive number, got 0.0"),
        ({"gamma": -1.0}, "barrier-natural law gamma must be a positive number, got -1.0"),
        ({"barrier": 0}, "barrier law weight must be a positive number, got 0"),
    ):
        with pytest.raises(InputError) as caught:
            BarrierNaturalLaw(**bad)
        assert str(caught.value) == message
    defaults = BarrierNaturalLaw()
    assert (defaults.gamma, defaults.share, defaults.cap) == (1.0, 0.1, 5.0)
    with pytest.raises(InputError, match="unidentifiable weight"):
        BarrierNaturalLaw(unidentifiable=2.0)
    with pytest.raises(InputError, match="two positive factors"):
        BarrierNaturalLaw().designed([1.0, 0.0])
    with pytest.raises(InputError, match="^barrier-natural law: reset it before use$"):
        BarrierNaturalLaw().update(np.zeros(10), 1e-3)
    with pytest.raises(InputError, match="^the barrier-natural law needs the parameter layout"):
        BarrierNaturalLaw().reset(np.zeros(10))
    rng = np.random.default_rng(8)
    reset, start, scaling = law_on(rng, 2, unidentifiable=0.5)
    # the barrier part has the law's options; a designed copy is reset before use
    assert reset._parts[0].unidentifiable == 0.5 and reset._parts[0].barrier == 1e-2
    with pytest.raises(InputError, match="reset it before use"):
        reset.designed([1.0, 2.0]).update(np.zeros(start.size), 1e-3)
    # a law without parts has nothing for the scenario to design part by part
    assert make_law("barrier").design_components() is None
    with pytest.raises(NotImplementedError, match="no parts"):
        make_law("barrier").designed([1.0, 1.0])
    entry = next(e for e in describe_laws() if e["name"] == "barrier-natural")
    assert entry["physically_consistent"] is True
    law = make_law("barrier-natural", share=0.2)
    assert (
        law.uses_unidentifiable()
        and not make_law("barrier-natural", unidentifiable=1.0).uses_unidentifiable()
    )
    assert law.can_share(make_law("barrier-natural", share=0.2))
    assert not law.can_share(make_law("barrier-natural", share=0.3))
    assert not law.can_share(law.designed([1.0, 2.0]))
    assert "share 0.2" in law.describe()
    rng = np.random.default_rng(7)
    law, start, _ = law_on(rng, 2)
    u = np.zeros(start.size)
    u[13] = np.inf
    with pytest.raises(SimulationError, match=r"body 1 \(parameters 10\.\.\) is not finite"):
        law.update(u, 1e-3)


@pytest.mark.parametrize("law", [BarrierLaw(), BarrierNaturalLaw()])
def test_a_law_over_friction_alone_has_no_body_to_step(law):
    """A layout without bodies (e.g. friction only): the projected gradient alone."""
    from pinadapt.laws import AdaptationScaling, ParameterLayout

    scaling = AdaptationScaling(np.array([1.0, 2.0]), 3.0, None, ParameterLayout(friction=2))
    law.reset(np.array([0.5, 0.0]), scaling)
    law.update(np.array([-1e9, 1.0]), 1e-3)
    np.testing.assert_allclose(law.estimate, [0.0, 1e-3 * 3.0 * 4.0])
    np.testing.assert_allclose(law.small_signal_gain(), np.diag([3.0, 12.0]))


def test_a_massless_frame_starts_lifted_in_each_part_at_the_plain_rate():
    """A body with J = 0 (a massless frame) is lifted in both parts; the natural part gives
    it gamma gamma_ref (as the natural law does: it barely moves), not a matched rate."""
    rng = np.random.default_rng(9)
    real = random_bodies(rng, 1).reshape(-1)
    pi = np.concatenate((real, np.zeros(10)))
    scaling = scaling_for(np.concatenate((real, real)), 0)  # the frame gets real scales
    law = BarrierNaturalLaw(gamma=2.0, share=0.25)
    law.reset(pi, scaling)
    assert consistent_by_pinocchio(law.estimate)
    weights = law._parts[1]._weights
    assert weights[1] == pytest.approx(1.0 / (0.25 * 2.0 * scaling.reference))
    assert weights[0] != pytest.approx(weights[1], rel=1e-3)
    for _ in range(3):
        law.update(rng.normal(size=20) / np.sqrt(np.diag(law.small_signal_gain())), 1e-2)
        assert consistent_by_pinocchio(law.estimate)
