"""Robust modifiers over any law: leakage bounds, dead zone, projection stays in its box."""

import json

import numpy as np
import pytest

from pinadapt import EstimatorOverflowError, InputError
from pinadapt.cli import main
from pinadapt.laws import (
    AdaptationScaling,
    DeadZoneLaw,
    ExponentialLaw,
    LeakLaw,
    NaturalLaw,
    ParameterLayout,
    ProjectionLaw,
    SlotineLiLaw,
    make_law,
)
from pinadapt.studies.drift import DRIFT, simulate_drift


def random_scaling(rng, n):
    scales = 10.0 ** rng.uniform(-3, 1, n)
    return AdaptationScaling(scales, float(10.0 ** rng.uniform(-1, 2)), 3 * scales)


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("base", ["slotine-li", "exponential"])
def test_projection_never_leaves_its_box(seed, base):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 12))
    scaling = random_scaling(rng, n)
    initial = rng.normal(size=n) * scaling.scales
    law = ProjectionLaw(base=base, bound=float(rng.uniform(0.05, 2)))
    law.reset(initial, scaling)
    np.testing.assert_allclose(law.upper - law.lower, 2 * law.value * scaling.extents)
    reference = make_law(base)
    reference.reset(initial, scaling)
    hit = False
    for _ in range(400):
        u = rng.normal(size=n) / scaling.scales * 10.0 ** rng.uniform(0, 4)
        dt = float(10.0 ** rng.uniform(-4, -1))
        law.update(u, dt)
        estimate = law.estimate
        assert np.all(estimate >= law.lower) and np.all(estimate <= law.upper)
        try:
            reference.update(u, dt)
        except EstimatorOverflowError:  # the exponential law without the box may overflow
            hit = True
            continue
        free = reference.estimate
        hit |= bool(np.any((free < law.lower) | (free > law.upper)))
    assert hit  # the same law without the box would have left it


def test_projection_is_the_base_law_inside_the_box_and_refuses_coupled_laws():
    rng = np.random.default_rng(5)
    scaling = random_scaling(rng, 6)
    law, plain = ProjectionLaw(bound=1e6), SlotineLiLaw()
    initial = np.ones(6)
    law.reset(initial, scaling)
    plain.reset(initial, scaling)
    for _ in range(50):
        u = rng.normal(size=6)
        law.update(u, 1e-3)
        plain.update(u, 1e-3)
    np.testing.assert_array_equal(law.estimate, plain.estimate)
    with pytest.raises(InputError, match="elementwise"):
        ProjectionLaw(base=SlotineLiLaw(gamma=np.ones((6, 6)) + np.eye(6))).reset(initial)
    with pytest.raises(InputError, match="outside"):
        ProjectionLaw(lower=2.0).reset(initial)


@pytest.mark.parametrize("seed", range(3))
def test_leakage_bounds_slotine_li_whatever_the_input(seed):
    """|theta - theta0| <= Gamma b / rate for |u| <= b (Ioannou & Sun, sec. 8.4.1)."""
    rng = np.random.default_rng(seed)
    n = 5
    scaling = random_scaling(rng, n)
    rate = float(rng.uniform(0.05, 2))
    law = LeakLaw(rate=rate)
    law.reset(np.zeros(n), scaling)
    gain = scaling.reference * scaling.scales**2
    b = 1.0 / scaling.scales
    for _ in range(3000):
        u = b * rng.choice([-1.0, 1.0], n) if rng.random() < 0.5 else b * np.sign(rng.normal())
        law.update(u, 1e-2)
        assert np.all(np.abs(law.estimate) <= gain * b / rate * (1 + 1e-9))


def test_leakage_pulls_every_base_law_back_to_the_prior():
    rng = np.random.default_rng(1)
    scaling = random_scaling(rng, 4)
    for base in ("slotine-li", "exponential"):
        law = LeakLaw(base=base, rate=1.0)
        law.reset(np.ones(4), scaling)
        for _ in range(200):
            law.update(rng.normal(size=4) / scaling.scales, 1e-3)
        moved = np.abs(law.estimate - 1).max()
        for _ in range(20000):
            law.update(np.zeros(4), 1e-3)
        assert np.abs(law.estimate - 1).max() < 1e-6 * max(moved, 1e-300) + 1e-15


def test_dead_zone_stops_adaptation_inside_and_scales_it_outside():
    scaling = AdaptationScaling(np.ones(3))
    law, plain = DeadZoneLaw(width=0.1), SlotineLiLaw()
    law.reset(np.zeros(3), scaling)
    plain.reset(np.zeros(3), scaling)
    u = np.array([1.0, -2.0, 3.0])
    law.observe_sigma(np.full(2, 0.099))
    law.update(u, 1e-3)
    np.testing.assert_array_equal(law.estimate, 0.0)
    law.observe_sigma(np.array([0.4, 0.0]))  # RMS 0.4 / sqrt(2); factor 1 - 0.1 / that
    law.update(u, 1e-3)
    plain.update(u * (1 - 0.1 / (0.4 / np.sqrt(2))), 1e-3)
    np.testing.assert_allclose(law.estimate, plain.estimate)


def test_modifiers_over_the_natural_law_stay_consistent():
    from pinadapt.laws.pseudo_inertia import smallest_eigenvalue
    from pinadapt.sim.consistency import consistent_fraction

    rng = np.random.default_rng(2)
    body = np.array([2.0, 0.1, 0.0, 0.2, 0.05, 0.0, 0.06, 0.0, 0.0, 0.03])
    scaling = AdaptationScaling(
        np.concatenate(
            (np.tile([2.0, 0.3, 0.3, 0.3, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05], 2), np.ones(2))
        ),
        1.0,
        None,
        ParameterLayout(bodies=2, friction=2),
    )
    for law in (LeakLaw(base=NaturalLaw()), DeadZoneLaw(base=NaturalLaw(), width=1e-3)):
        law.reset(np.concatenate((body, body, np.zeros(2))), scaling)
        eigen = []
        for _ in range(300):
            law.observe_sigma(rng.normal(size=2))
            law.update(rng.normal(size=22) * 3 / scaling.scales, 1e-3)
            eigen.append(smallest_eigenvalue(law.estimate[:20].reshape(2, 10)))
        assert consistent_fraction(np.array(eigen)) == 1.0 and np.min(eigen) > 0


def test_make_law_and_the_command_line_forward_options_to_the_base():
    law = make_law("leak", base="exponential", rate=0.5, scale=2.0)
    assert isinstance(law.base, ExponentialLaw) and law.base.scale == 2.0 and law.value == 0.5
    with pytest.raises(InputError, match="no option"):
        make_law("leak", base="slotine-li", scale=2.0)
    with pytest.raises(InputError, match="positive"):
        make_law("dead-zone", width=-1)
    a, b = make_law("leak", rate=0.3), make_law("leak", rate=0.3)
    assert a.can_share(b) and not a.can_share(make_law("leak", rate=0.4))


def test_drift_study_plain_law_drifts_more_than_robust_ones(two_link):
    from dataclasses import replace

    results, settings = simulate_drift(
        two_link, ["slotine-li", "leak", "dead-zone"], replace(DRIFT, duration=3.0)
    )
    change = {k: r.metrics()["max_relative_parameter_change"] for k, r in results.items()}
    assert all(r.completed for r in results.values())
    assert change["dead-zone"] < change["slotine-li"] and change["leak"] < change["slotine-li"]
    assert settings["gains_designed_on"] == "the default scenario's motion"


def test_run_drift_from_the_command_line(tmp_path, capsys):
    code = main(
        [
            "run",
            "--robot",
            "two_link",
            "--drift",
            "--duration",
            "0.3",
            "--law",
            "leak:base=slotine-li:gamma=0.5",
            "--law",
            "projection",
            "--no-figures",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0
    document = json.loads((tmp_path / "metrics.json").read_text())
    leak = document["controllers"]["leak:base=slotine-li:gamma=0.5"]
    assert "leak (rate 0.2) over slotine-li (Gamma 0.5" in leak
    assert document["status"] == {law: "completed" for law in document["controllers"]}
    assert list(document["controllers"]) == ["leak:base=slotine-li:gamma=0.5", "projection", "none"]


def test_modifiers_report_their_base_laws_gains():
    gamma = np.array([1.0, 2.0, 3.0])
    for law in (LeakLaw(SlotineLiLaw(gamma)), DeadZoneLaw(SlotineLiLaw(gamma))):
        assert law.gain_size() == 3
        law.reset(np.zeros(3))
        np.testing.assert_array_equal(law.small_signal_gain(), gamma)
    assert LeakLaw().gain_size() is None  # a scalar gamma fits any size
    # and its design multiple: None over slotine-li (rho_K is gamma x the margin by
    # construction), gamma over the natural law (its gain follows its state: rescaled)
    assert LeakLaw().design_multiple() is None
    for law in (LeakLaw(NaturalLaw(gamma=2.5)), DeadZoneLaw(NaturalLaw(gamma=2.5))):
        assert law.design_multiple() == 2.5


def test_a_modifier_that_changes_nothing_is_its_base_law(rng):
    from pinadapt.laws.robust import Modifier

    class Same(Modifier):
        name = "same-for-test"

    law, base = Same(SlotineLiLaw(2.0)), SlotineLiLaw(2.0)
    law.reset(np.ones(3))
    base.reset(np.ones(3))
    for u in rng.normal(size=(5, 3)):
        law.update(u, 0.01)
        base.update(u, 0.01)
    np.testing.assert_array_equal(law.estimate, base.estimate)


def test_leakage_over_slotine_li_is_forward_euler_of_its_rate(rng):
    """theta+ = theta + dt (Gamma u - rate (theta - theta0)), Gamma per parameter."""
    gamma, rate, dt = np.array([0.5, 2.0, 4.0]), 3.0, 0.01
    law = LeakLaw(SlotineLiLaw(gamma), rate=rate)
    theta0 = np.array([1.0, -1.0, 0.5])
    law.reset(theta0)
    theta = theta0.copy()
    for u in rng.normal(size=(4, 3)):
        law.update(u, dt)
        theta = theta + dt * (gamma * u - rate * (theta - theta0))
        np.testing.assert_allclose(law.estimate, theta, rtol=1e-13)


def test_dead_zone_adapts_fully_until_told_sigma_and_not_at_all_at_zero_sigma():
    law, plain = DeadZoneLaw(width=0.1), SlotineLiLaw()
    law.reset(np.zeros(2))
    plain.reset(np.zeros(2))
    u = np.array([1.0, -2.0])
    law.update(u, 0.1)
    plain.update(u, 0.1)
    np.testing.assert_array_equal(law.estimate, plain.estimate)
    law.observe_sigma(np.zeros(2))
    law.update(u, 0.1)
    np.testing.assert_array_equal(law.estimate, plain.estimate)


def test_projection_box_without_scaling_and_over_a_stack():
    law = ProjectionLaw(bound=0.5)
    law.reset(np.array([0.2, -4.0]))  # half-width 0.5 max(|theta0|, 1)
    np.testing.assert_allclose(law.lower, [-0.3, -6.0])
    np.testing.assert_allclose(law.upper, [0.7, -2.0])
    from pinadapt.laws import StackedLaw

    stacked = ProjectionLaw(StackedLaw([SlotineLiLaw(2.0), ExponentialLaw()], [2, 2]))
    stacked.reset(np.zeros(4))  # its gain is an (n, n) diagonal matrix: elementwise
    stacked.update(np.full(4, 1e3), 1.0)
    assert np.all(stacked.estimate <= stacked.upper) and stacked.estimate[0] == 0.0


def test_projection_accepts_a_start_on_its_bounds():
    law = ProjectionLaw(lower=[0.0, -1.0], upper=[1.0, 0.0])
    law.reset(np.array([0.0, 0.0]))  # on the lower bound of one, the upper of the other
    law.update(np.array([-1.0, 1.0]), 0.1)  # pushed outward: stays on the bounds
    np.testing.assert_array_equal(law.estimate, [0.0, 0.0])
    law.update(np.array([2.0, -2.0]), 0.5)  # lands exactly on the other bounds: taken
    np.testing.assert_array_equal(law.estimate, [1.0, -1.0])
    with pytest.raises(InputError, match="outside the projection's box"):
        ProjectionLaw(lower=[0.0, -1.0], upper=[1.0, 0.0]).reset(np.array([0.0, 0.1]))


def test_projection_freezes_an_entry_whose_trial_step_overflows():
    """Over the exponential law, an input of -1e6 overflows its entry: that entry is frozen
    (kept), the others move as the base law alone moves them."""
    law, plain = ProjectionLaw(ExponentialLaw(), bound=1e3), ExponentialLaw()
    law.reset(np.zeros(3))
    plain.reset(np.zeros(3))
    law.update(np.array([1.0, -1e6, 2.0]), 1.0)
    plain.update(np.array([1.0, 0.0, 2.0]), 1.0)
    np.testing.assert_array_equal(law.estimate, plain.estimate)
    assert law.estimate[1] == 0.0
