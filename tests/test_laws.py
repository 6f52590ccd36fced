"""The estimation laws against their closed forms, derivatives and bounds."""

import numpy as np
import pytest

from pinadapt import EstimatorOverflowError, InputError
from pinadapt.laws import (
    AdaptationScaling,
    ExponentialLaw,
    FixedLaw,
    SlotineLiLaw,
    StackedLaw,
    make_law,
    stack,
)


def probe_law(name: str) -> type:
    """A new minimal law class called ``Probe`` (its estimate stays where reset put it)."""
    from pinadapt.laws.law import EstimationLaw

    class Probe(EstimationLaw):
        def reset(self, initial, scaling=None):
            self._publish(np.array(initial, dtype=float))

        def update(self, u, dt):
            pass

    Probe.name = name
    return Probe


def run(law, initial, inputs, dt):
    law.reset(initial)
    history = [law.estimate.copy()]
    for u in inputs:
        law.update(u, dt)
        history.append(law.estimate.copy())
    return np.array(history)


def test_exponential_estimate_is_its_closed_form(rng):
    initial = rng.standard_normal(4)
    inputs = rng.standard_normal((200, 4)) * 3
    dt = 1e-2
    history = run(ExponentialLaw(), initial, inputs, dt)
    s = np.vstack([np.zeros(4), np.cumsum(inputs * dt, axis=0)])
    np.testing.assert_allclose(history, initial + 2 * (np.exp(-s / 2) - np.exp(-s)), rtol=1e-12)


def test_exponential_derivative_is_gamma_times_u():
    s = np.linspace(-3, 8, 45)
    h = 1e-6
    increment = ExponentialLaw.closed_form_increment
    slope = (increment(s + h) - increment(s - h)) / (2 * h)
    np.testing.assert_allclose(slope, 2 * np.exp(-s) - np.exp(-s / 2), atol=1e-7)
    np.testing.assert_allclose(ExponentialLaw.gain(s), 2 * np.exp(-s) - np.exp(-s / 2))
    assert ExponentialLaw.gain(np.array(0.0)) == 1.0
    assert np.all(ExponentialLaw.gain(s[s > 2 * np.log(2) + 1e-9]) < 0)


def test_exponential_small_signal_matches_slotine_li_with_gain_one():
    inputs = np.full((10, 3), 1e-3)
    exp = run(ExponentialLaw(), np.zeros(3), inputs, 1e-3)
    sl = run(SlotineLiLaw(1.0), np.zeros(3), inputs, 1e-3)
    np.testing.assert_allclose(exp, sl, atol=1e-9)


def test_exponential_never_exceeds_initial_plus_half(rng):
    s = np.linspace(-2, 60, 20001)
    increment = ExponentialLaw.closed_form_increment(s)
    assert increment.max() <= 0.5
    assert increment.max() == pytest.approx(0.5, abs=1e-6)
    assert s[np.argmax(increment)] == pytest.approx(2 * np.log(2), abs=1e-2)
    walk = run(ExponentialLaw(), np.ones(5), rng.standard_normal((2000, 5)) * 5, 1e-2)
    assert np.all(walk <= 1.5 + 1e-15)


def test_scaled_exponential_keeps_slope_one_and_bound_c_over_two():
    for c in (0.1, 3.0, 10.0):
        s = np.linspace(-1, 80, 4001) * c
        increment = ExponentialLaw.closed_form_increment(s, c)
        assert increment.max() == pytest.approx(c / 2, rel=1e-5)
        h = 1e-6
        slope0 = (
            ExponentialLaw.closed_form_increment(h, c) - ExponentialLaw.closed_form_increment(-h, c)
        ) / (2 * h)
        assert slope0 == pytest.approx(1.0, rel=1e-6)


def test_exponential_overflow_raises_and_keeps_the_last_finite_state():
    law = ExponentialLaw()
    law.reset(np.zeros(3))
    law.update(np.array([0.0, -700.0, 0.0]), 1.0)
    before = law.estimate.copy()
    assert np.all(np.isfinite(before))
    with pytest.raises(EstimatorOverflowError) as info:
        law.update(np.array([0.0, -20.0, 0.0]), 1.0)
    assert info.value.parameter == 1
    assert info.value.integral == pytest.approx(-720.0)
    assert info.value.limit == pytest.approx(-708.4, abs=0.05)  # c = g = 1, the docstring's
    assert "s < -708.396" in str(info.value)
    np.testing.assert_array_equal(law.estimate, before)


@pytest.mark.parametrize("scale", [1e300, 1e306, 4e307])
def test_exponential_overflow_names_the_limit_its_scale_sets(scale):
    """The limit moves with c: at c = 1e306 the estimate leaves double precision near s = 0,
    not at the -709 of c = 1, and the message says so."""
    law = ExponentialLaw(scale=scale, units="si")
    law.reset(np.zeros(1))
    limit = 2 * 0.5 * (np.log(np.finfo(float).max) - np.log(4.0) - np.log(scale)) * -scale
    with pytest.raises(EstimatorOverflowError) as info:
        law.update(np.array([1.001 * limit]), 1.0)
    assert info.value.limit == pytest.approx(limit, rel=1e-12)
    assert f"s < {limit:.6g}" in str(info.value)
    law.update(np.array([0.999 * limit]), 1.0)  # just inside: finite
    assert np.isfinite(law.estimate).all()


def test_exponential_scale_leaving_double_precision_is_refused_naming_the_scale():
    cases = [
        (ExponentialLaw(1e308), None),
        (ExponentialLaw(1e300), AdaptationScaling(np.full(2, 1e8), 1.0)),
    ]
    for law, scaling in cases:
        with pytest.raises(InputError, match="scale .* too large"):
            law.reset(np.zeros(2), scaling)
    ExponentialLaw(4e307).reset(np.zeros(2))  # just below c = max / 4: accepted
    edge = np.finfo(float).max / 4  # c = max / 4 exactly: no room at s = 0, refused
    with pytest.raises(InputError) as info:
        ExponentialLaw(edge).reset(np.zeros(2))
    assert str(info.value) == (
        "exponential law scale 4.49423e+307 is too large: it makes c = 4.49423e+307 (the "
        "scale x the scaling's extents, SI units), and the estimate initial + 2c "
        "(exp(-g s/2c) - exp(-g s/c)) leaves double precision at once for c at or above "
        "4.49423e+307"
    )


def test_exponential_gains_must_be_positive_and_so_must_the_extents_of_its_scaling():
    for options, message in (
        (dict(gamma=0), "exponential law gamma must be a positive number, got 0"),
        (dict(scale=-1), "exponential law scale must be a positive number, got -1"),
        (
            dict(gamma=[1, 0]),
            "exponential law gamma must be finite and > 0 everywhere, got [1.0, 0.0]",
        ),
    ):
        with pytest.raises(InputError) as info:
            ExponentialLaw(**options)
        assert str(info.value) == message
    for extents, message in (
        (
            [1.0, 0.0, 1.0],
            "the exponential law needs a scaling whose extents (or scales) are > 0: "
            "1 of its 3 entries are not",
        ),
        (
            [-1.0, 2.0, -1.0],
            "the exponential law needs a scaling whose extents (or scales) are > 0: "
            "2 of its 3 entries are not",
        ),
        (
            [1.0, np.nan, 1.0],
            "exponential law scale or gamma, in the parameters' own units, leaves double "
            "precision (scale 1, gamma 1)",
        ),
    ):
        with pytest.raises(InputError) as info:
            ExponentialLaw().reset(
                np.zeros(3), AdaptationScaling(np.ones(3), extents=np.array(extents))
            )
        assert str(info.value) == message


@pytest.mark.parametrize("scale", [1e-3, 1.0, 1e10, 1e300, 4e307])
def test_exponential_estimates_are_finite_when_it_says_so(scale, rng):
    """finite_estimates (|initial| <= max / 4): whatever the input, update raises
    EstimatorOverflowError or publishes finite estimates; the controller then skips its own
    check. Above max / 4 it makes no promise."""
    big = np.finfo(float).max / 4
    law = ExponentialLaw(scale=scale, units="si")
    initial = np.array([big, -big, 0.0, 1.0])
    law.reset(initial)
    assert law.finite_estimates
    for _ in range(300):
        u = rng.choice([-1.0, 1.0], 4) * 10.0 ** rng.uniform(-3, 308, 4)
        try:
            with np.errstate(over="ignore", invalid="ignore"):  # as in the controller
                law.update(u, 1.0)
        except EstimatorOverflowError:
            law.reset(initial)
        assert np.isfinite(law.estimate).all()
    law.reset(np.array([1.01 * big]))
    assert not law.finite_estimates


def test_exponential_estimate_overflowing_before_exp_itself_is_caught():
    """At s = -709.5, exp(-s) = 1.35e308 is finite but 2 (exp(-s/2) - exp(-s)) is not."""
    law = ExponentialLaw()
    law.reset(np.zeros(1))
    with pytest.raises(EstimatorOverflowError):
        law.update(np.array([-709.5]), 1.0)
    assert np.isfinite(np.exp(709.5))


def test_slotine_li_integrates_constant_input_exactly(rng):
    u = rng.standard_normal(3)
    A = rng.standard_normal((3, 3))
    for gamma in (2.5, np.array([1.0, 2.0, 3.0]), A @ A.T + 3 * np.eye(3)):
        law = SlotineLiLaw(gamma)
        history = run(law, np.ones(3), [u] * 50, 1e-3)
        G = (
            gamma * np.eye(3)
            if np.ndim(gamma) == 0
            else (np.diag(gamma) if np.ndim(gamma) == 1 else gamma)
        )
        np.testing.assert_allclose(history[-1], 1.0 + G @ u * 50 * 1e-3, rtol=1e-12)


@pytest.mark.parametrize(
    "gamma, message",
    [
        (-1.0, "Gamma must be a positive number, got -1.0"),
        (
            np.array([1.0, -2.0, 1.0]),
            "Gamma must be positive definite: finite diagonal entries > 0, got [-2.0]",
        ),
        (
            np.diag([1.0, -1.0, 1.0]),
            "Gamma must be positive definite, its smallest eigenvalue is -1",
        ),
        (np.ones(4), "Gamma must be a scalar, shape (3,) or (3, 3), got (4,)"),
        (np.ones((4, 4)), "Gamma must be a scalar, shape (3,) or (3, 3), got (4, 4)"),
        (np.array([[1.0, 2.0, 0], [0, 1.0, 0], [0, 0, 1.0]]), "Gamma must be symmetric"),
    ],
)
def test_slotine_li_rejects_bad_gamma(gamma, message):
    with pytest.raises(InputError) as info:
        SlotineLiLaw(gamma).reset(np.zeros(3))
    assert str(info.value) == message


def test_a_diagonal_gamma_given_as_a_matrix_runs_as_its_diagonal():
    """Its small-signal gain is the (n,) diagonal and its steps those of the vector Gamma;
    a coupled matrix stays (n, n)."""
    u = np.array([1.0, -2.0, 0.5])
    matrix, vector = SlotineLiLaw(np.diag([1.0, 2.0, 3.0])), SlotineLiLaw(np.array([1.0, 2.0, 3.0]))
    for law in (matrix, vector):
        law.reset(np.zeros(3))
        law.update(u, 1e-3)
    np.testing.assert_array_equal(matrix.small_signal_gain(), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(matrix.estimate, vector.estimate)
    coupled = SlotineLiLaw(np.array([[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 1.0]]))
    coupled.reset(np.zeros(3))
    assert coupled.small_signal_gain().shape == (3, 3)


def test_slotine_li_says_its_gains_and_shares_only_a_scalar_equal_one():
    assert SlotineLiLaw(2.5).describe() == "slotine-li (Gamma 2.5, own units)"
    assert SlotineLiLaw(np.ones(3), "si").describe() == "slotine-li (Gamma shape (3,), SI units)"
    assert SlotineLiLaw(np.eye(3)).describe() == "slotine-li (Gamma shape (3, 3), own units)"
    law = SlotineLiLaw(2.0)
    assert law.can_share(SlotineLiLaw(2.0)) and law.can_share(SlotineLiLaw(np.float64(2.0)))
    for other in (SlotineLiLaw(3.0), SlotineLiLaw(2.0, "si"), SlotineLiLaw(np.full(3, 2.0))):
        assert not law.can_share(other) and not other.can_share(law)
    assert not SlotineLiLaw(np.full(3, 2.0)).can_share(SlotineLiLaw(np.full(3, 2.0)))
    assert not law.can_share(ExponentialLaw())
    with pytest.raises(InputError) as info:
        SlotineLiLaw(1e300).reset(np.zeros(2), AdaptationScaling(np.full(2, 1e8), 1.0))
    assert str(info.value) == (
        "Gamma 1e+300 in the parameters' own units leaves double precision in SI units "
        "(Gamma x their scales l^2 x gamma_ref): give a smaller Gamma"
    )


def test_fixed_law_does_not_move():
    history = run(FixedLaw(), np.array([1.0, 2.0]), [np.array([5.0, -5.0])] * 5, 0.1)
    np.testing.assert_array_equal(history, [[1.0, 2.0]] * 6)


def test_estimates_are_read_only():
    law = make_law("exponential")
    law.reset(np.zeros(2))
    with pytest.raises(ValueError):
        law.estimate[0] = 1.0


def test_make_law_names_the_choices():
    assert isinstance(make_law("slotine-li"), SlotineLiLaw)
    with pytest.raises(InputError, match="unknown law 'gradient'.*exponential"):
        make_law("gradient")


def test_stack_makes_one_law_when_the_laws_are_the_same():
    assert isinstance(stack([ExponentialLaw(), ExponentialLaw()], [3, 2]), ExponentialLaw)
    assert isinstance(stack([SlotineLiLaw(2.0), SlotineLiLaw(2.0)], [3, 2]), SlotineLiLaw)
    assert isinstance(stack([ExponentialLaw(), ExponentialLaw(scale=2.0)], [3, 2]), StackedLaw)
    assert isinstance(stack([SlotineLiLaw(np.ones(3)), SlotineLiLaw(1.0)], [3, 2]), StackedLaw)
    assert isinstance(stack([ExponentialLaw(), FixedLaw()], [3, 2]), StackedLaw)


def test_stacked_law_runs_each_law_on_its_slice(rng):
    initial, inputs = rng.standard_normal(5), rng.standard_normal((20, 5))
    stacked = run(StackedLaw([ExponentialLaw(), SlotineLiLaw(3.0)], [3, 2]), initial, inputs, 0.01)
    first = run(ExponentialLaw(), initial[:3], inputs[:, :3], 0.01)
    second = run(SlotineLiLaw(3.0), initial[3:], inputs[:, 3:], 0.01)
    np.testing.assert_allclose(stacked, np.hstack((first, second)), rtol=1e-14)


def test_stacked_law_overflow_names_the_whole_index_and_rolls_back():
    law = StackedLaw([SlotineLiLaw(1.0), ExponentialLaw()], [2, 2])
    law.reset(np.zeros(4))
    law.update(np.array([1.0, 1.0, 0.0, 0.0]), 1.0)
    before = law.estimate.copy()
    with pytest.raises(EstimatorOverflowError) as info:
        law.update(np.array([1.0, 1.0, 0.0, -800.0]), 1.0)
    assert info.value.parameter == 3
    assert info.value.limit == pytest.approx(-708.4, abs=0.05) and info.value.dt == 1.0
    np.testing.assert_array_equal(law.estimate, before)
    np.testing.assert_array_equal(law.laws[0].estimate, before[:2])


def reset_run(law, initial, inputs, dt, scaling=None):
    law.reset(initial, scaling)
    history = [law.estimate.copy()]
    for u in inputs:
        law.update(u, dt)
        history.append(law.estimate.copy())
    return np.array(history)


@pytest.mark.parametrize("units", ["si", "own"])
def test_exponential_with_per_parameter_scale_and_gamma_is_its_closed_form(rng, units):
    """initial + 2 c (exp(-g s / 2c) - exp(-g s / c)) with c, g per parameter; in own units
    g = gamma gamma_ref l^2 and c = scale L (L the extents)."""
    from pinadapt.laws.law import AdaptationScaling

    n, dt = 3, 1e-2
    scale, gamma = np.array([0.5, 2.0, 4.0]), np.array([3.0, 0.5, 1.5])
    scaling = AdaptationScaling(np.array([0.2, 1.0, 3.0]), 7.0, np.array([1.0, 2.5, 5.0]))
    initial = rng.standard_normal(n)
    inputs = rng.standard_normal((150, n))
    law = ExponentialLaw(scale=scale, gamma=gamma, units=units)
    history = reset_run(law, initial, inputs, dt, scaling)
    if units == "own":
        c, g = scale * scaling.extents, gamma * 7.0 * scaling.scales**2
    else:
        c, g = scale, gamma
    s = np.vstack([np.zeros(n), np.cumsum(inputs * dt, axis=0)])
    expected = initial + 2 * c * (np.exp(-g * s / (2 * c)) - np.exp(-g * s / c))
    np.testing.assert_allclose(history, expected, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(law.integral, s[-1], rtol=1e-10)
    np.testing.assert_allclose(
        law.small_signal_gain(), g * (2 * np.exp(-g * s[-1] / c) - np.exp(-g * s[-1] / (2 * c)))
    )
    assert law.gain_size() == n


def test_exponential_scalar_scale_update_is_its_closed_form(rng):
    """scale != 1 in SI units: 2 c (e^(-g s/2c) - e^(-g s/c)) with c = 3, g = 2."""
    inputs = rng.standard_normal((100, 2))
    history = reset_run(ExponentialLaw(scale=3.0, gamma=2.0, units="si"), np.zeros(2), inputs, 0.02)
    s = np.vstack([np.zeros(2), np.cumsum(inputs * 0.02, axis=0)])
    expected = ExponentialLaw.closed_form_increment(s, 3.0, 2.0)
    np.testing.assert_allclose(history, 6.0 * (np.exp(-s / 3) - np.exp(-2 * s / 3)), rtol=1e-12)
    np.testing.assert_allclose(history, expected, rtol=1e-12)
    np.testing.assert_allclose(
        ExponentialLaw.gain(s, 3.0, 2.0), 2.0 * (2 * np.exp(-2 * s / 3) - np.exp(-s / 3))
    )


def test_exponential_follows_its_closed_form_when_the_period_varies(rng):
    """A real loop's period jitters: each update integrates u over its own dt, so the
    estimate stays the closed form at s = sum u dt."""
    law = ExponentialLaw(scale=3.0, gamma=2.0, units="si")
    law.reset(np.zeros(2))
    dts = rng.uniform(0.5e-3, 2e-3, 300)
    inputs = 20.0 * rng.standard_normal((300, 2))
    for u, dt in zip(inputs, dts, strict=True):
        law.update(u, dt)
    s = (inputs * dts[:, None]).sum(axis=0)
    np.testing.assert_allclose(law.integral, s, rtol=1e-12)
    np.testing.assert_allclose(
        law.estimate, ExponentialLaw.closed_form_increment(s, 3.0, 2.0), rtol=1e-12
    )


def test_exponential_gains_and_extents_of_another_size_are_refused_by_name():
    for options, named in ((dict(gamma=np.ones(3)), "gamma"), (dict(scale=np.ones(3)), "scale")):
        with pytest.raises(
            InputError,
            match=rf"^exponential law {named} has shape \(3,\), the law has 5 parameters$",
        ):
            ExponentialLaw(**options).reset(np.zeros(5))
    scaling = AdaptationScaling(np.ones(5), extents=np.ones(4))
    with pytest.raises(
        InputError, match=r"^scaling extents has shape \(4,\), the law has 5 parameters$"
    ):
        ExponentialLaw().reset(np.zeros(5), scaling)


def test_exponential_laws_share_only_scalar_equal_gains_and_units():
    """One law can stand for the parameters and the friction only when both are the same
    scalar law: a vector gain or scale is sized for one of them."""
    law = ExponentialLaw(gamma=2.0, scale=0.5)
    assert law.can_share(ExponentialLaw(gamma=2.0, scale=0.5))
    for other in (
        ExponentialLaw(gamma=2.0, scale=0.5, units="si"),
        ExponentialLaw(gamma=3.0, scale=0.5),
        ExponentialLaw(gamma=2.0, scale=0.25),
        SlotineLiLaw(gamma=2.0),
    ):
        assert not law.can_share(other) and not other.can_share(law)
    for vector in (dict(gamma=np.full(3, 2.0), scale=0.5), dict(gamma=2.0, scale=np.full(3, 0.5))):
        assert not ExponentialLaw(**vector).can_share(ExponentialLaw(**vector))
        assert not law.can_share(ExponentialLaw(**vector))
        assert not ExponentialLaw(**vector).can_share(law)


def test_describe_names_each_law_and_its_non_default_gains():
    assert ExponentialLaw().describe() == "exponential (own units)"
    assert ExponentialLaw(scale=2.0, gamma=0.5, units="si").describe() == (
        "exponential (gamma 0.5, scale 2, SI units)"
    )
    assert (
        ExponentialLaw(gamma=np.ones(3)).describe() == "exponential (gamma shape (3,), own units)"
    )
    for scale in (np.ones(3), np.full(3, 2.0)):  # a vector, even of ones, is said by shape
        assert ExponentialLaw(scale=scale).describe() == "exponential (scale shape (3,), own units)"
    assert make_law("exponential-printed").describe() == "exponential-printed"
    for name in ("slotine-li", "none"):
        assert make_law(name).describe().startswith(name)


def test_can_share_only_same_scalar_gains():
    assert ExponentialLaw(2.0).can_share(ExponentialLaw(2.0))
    assert not ExponentialLaw(2.0).can_share(ExponentialLaw(3.0))
    assert not ExponentialLaw(2.0).can_share(ExponentialLaw(2.0, units="si"))
    assert not ExponentialLaw(np.ones(2)).can_share(ExponentialLaw(np.ones(2)))
    assert not ExponentialLaw().can_share(SlotineLiLaw())


@pytest.mark.parametrize(
    "law",
    [
        SlotineLiLaw(1e308),
        SlotineLiLaw(np.full(2, 1e308)),
        SlotineLiLaw(np.diag([1e308, 1.0])),
        ExponentialLaw(gamma=1e308),
    ],
)
def test_gain_leaving_double_precision_in_own_units_is_refused_without_warnings(law):
    """gamma x l^2 overflows: an InputError naming the gain at reset (RuntimeWarnings are
    errors in this suite), not an infinite estimate later."""
    with pytest.raises(InputError, match="(?i)gamma.*double precision"):
        law.reset(np.zeros(2), AdaptationScaling(np.full(2, 10.0), 1.0))
    law.reset(np.zeros(2))  # in SI units the same gain is finite: accepted


def test_non_finite_gain_matrix_is_named_on_one_line_with_its_entry():
    gamma = np.diag([1.0] * 9 + [np.nan])
    with pytest.raises(InputError) as info:
        SlotineLiLaw(gamma).reset(np.zeros(10))
    assert str(info.value) == "Gamma has non-finite entries (shape (10, 10); at [9, 9]: nan)"


def test_fixed_laws_share_and_hold_a_float_copy():
    assert FixedLaw().can_share(FixedLaw())
    assert not FixedLaw().can_share(SlotineLiLaw())
    assert isinstance(stack([FixedLaw(), FixedLaw()], [3, 2]), FixedLaw)
    law, initial = FixedLaw(), np.array([1, 2])
    law.reset(initial)
    initial[0] = 7
    assert law.estimate.dtype == float and law.estimate.tolist() == [1.0, 2.0]
    gain = law.small_signal_gain()  # (n,): a diagonal of zeros
    assert gain.shape == (2,) and gain.dtype == np.float64 and not gain.any()


def test_per_parameter_gives_floats_and_a_scaling_part_slices_every_field():
    from pinadapt.laws.law import AdaptationScaling, per_parameter

    assert per_parameter(np.array([1, 2]), 2, "g").dtype == np.float64
    scaling = AdaptationScaling(
        np.arange(1.0, 7.0), 2.0, np.arange(10.0, 16.0), weights=np.linspace(0.1, 0.6, 6)
    )
    part = scaling.part(slice(2, 5))
    np.testing.assert_array_equal(part.scales, [3.0, 4.0, 5.0])
    np.testing.assert_array_equal(part.extents, [12.0, 13.0, 14.0])
    np.testing.assert_allclose(part.weights, [0.3, 0.4, 0.5])
    np.testing.assert_allclose(part.unit_gain(3), 2.0 * np.array([0.3, 0.4, 0.5]) * [9, 16, 25])
    assert AdaptationScaling(np.ones(4)).part(slice(0, 2)).weights is None


def test_register_refuses_an_empty_or_taken_name_and_returns_the_class():
    from pinadapt.laws.law import REGISTRY, register

    Probe = probe_law("probe-law")
    try:
        assert register(Probe) is Probe and REGISTRY["probe-law"] is Probe
        with pytest.raises(ValueError, match="already registered"):
            register(Probe)
        Probe.name = ""
        with pytest.raises(ValueError, match="empty"):
            register(Probe)
        assert Probe().can_share(Probe()) is False  # the base class shares nothing
    finally:
        REGISTRY.pop("probe-law", None)


def test_vector_gains_are_checked_entrywise_and_size_the_law():
    from pinadapt.laws.exponential import positive_gain

    np.testing.assert_array_equal(positive_gain([1, 2], "g"), [1.0, 2.0])
    assert positive_gain(np.array([1, 2]), "g").dtype == np.float64
    for bad in ([1.0, 0.0], [1.0, np.nan], [1.0, -2.0], [np.inf, 1.0]):
        with pytest.raises(InputError, match="finite and > 0 everywhere"):
            positive_gain(bad, "g")
    assert ExponentialLaw(gamma=2.0, scale=3.0).gain_size() is None
    assert ExponentialLaw(gamma=np.ones(4)).gain_size() == 4
    assert ExponentialLaw(scale=np.ones(5)).gain_size() == 5


def test_a_stack_runs_each_law_on_its_slice_and_reports_their_gains():
    from pinadapt.laws.stacked import StackedLaw

    a, b = SlotineLiLaw(2.0, units="si"), SlotineLiLaw(np.array([3.0, 4.0, 5.0]), units="si")
    law = StackedLaw([a, b], [2, 3])
    law.reset(np.array([1, 2, 3, 4, 5]))  # integers: the stack works in floats
    assert law.estimate.dtype == np.float64
    np.testing.assert_allclose(law.small_signal_gain(), np.diag([2.0, 2.0, 3.0, 4.0, 5.0]))
    u = np.array([1.0, -1.0, 2.0, 0.5, -0.5])
    law.update(u, 0.1)
    # Slotine-Li: d estimate = Gamma u dt, each slice with its own Gamma
    expected = np.array([1, 2, 3, 4, 5]) + 0.1 * np.array([2, 2, 3, 4, 5]) * u
    np.testing.assert_allclose(law.estimate, expected)
    assert law.describe() == f"{a.describe()} + {b.describe()}"
    assert law.design_multiple() is None
    natural_first = StackedLaw([make_law("natural", gamma=3.0), SlotineLiLaw()], [10, 2])
    assert natural_first.design_multiple() == 3.0
    with pytest.raises(InputError, match="2 laws for 1 slices"):
        StackedLaw([a, b], [5])
    with pytest.raises(InputError, match="initial has 4 entries, the slices 5"):
        law.reset(np.zeros(4))


@pytest.mark.parametrize("composite_first", [True, False])
def test_a_stack_gives_a_prediction_law_its_columns_and_the_others_share_removed(
    rng, composite_first
):
    """observe(W, tau) on [composite; gradient]: the composite law sees W's own columns and
    tau - W_other theta_other, so its prediction error is the whole tau - W theta; then each
    slice steps as its own law would."""
    from pinadapt.laws import CompositeLaw

    sizes = [3, 2] if composite_first else [2, 3]
    laws = [CompositeLaw(gamma=2.0, prediction_gain=0.5), SlotineLiLaw(3.0, units="si")]
    laws = laws if composite_first else laws[::-1]
    law = StackedLaw(laws, sizes)
    assert law.prediction_bandwidth == 20.0
    composite = law.laws[0 if composite_first else 1]
    own = slice(0, 3) if composite_first else slice(2, 5)
    theta = rng.standard_normal(5)
    law.reset(theta)
    reference = CompositeLaw(gamma=2.0, prediction_gain=0.5)
    reference.reset(theta[own])
    W, tau, u = rng.standard_normal((2, 5)), rng.standard_normal(2), rng.standard_normal(5)
    law.observe(W, tau)
    np.testing.assert_allclose(composite.prediction_error, tau - W @ theta, atol=1e-12)
    np.testing.assert_array_equal(composite._W, W[:, own])
    other = np.ones(5, dtype=bool)
    other[own] = False
    reference.observe(W[:, own], tau - W[:, other] @ theta[other])
    law.update(u, 0.01)
    reference.update(u[own], 0.01)
    np.testing.assert_allclose(law.estimate[own], reference.estimate, rtol=1e-12)
    np.testing.assert_allclose(law.estimate[other], theta[other] + 0.03 * u[other], rtol=1e-12)


def test_a_stack_needs_one_prediction_bandwidth():
    from pinadapt.laws import CompositeLaw

    with pytest.raises(InputError, match=r"one prediction bandwidth, got \[10.0, 20.0\]"):
        StackedLaw([CompositeLaw(bandwidth=20.0), CompositeLaw(bandwidth=10.0)], [2, 2])
    same = StackedLaw(
        [CompositeLaw(bandwidth=10.0), CompositeLaw(gamma=2.0, bandwidth=10.0)], [1, 1]
    )
    assert same.prediction_bandwidth == 10.0
    assert StackedLaw([SlotineLiLaw(), ExponentialLaw()], [1, 1]).prediction_bandwidth is None


def test_a_stack_of_three_checks_the_last_slice_and_publishes_all_three(rng):
    law = StackedLaw([SlotineLiLaw(1.0), SlotineLiLaw(2.0), SlotineLiLaw(3.0)], [1, 2, 3])
    with pytest.raises(InputError, match="initial has 3 entries, the slices 6"):
        law.reset(np.zeros(3))
    theta, u = rng.standard_normal(6), rng.standard_normal(6)
    law.reset(theta)
    law.update(u, 0.1)
    np.testing.assert_allclose(law.estimate, theta + 0.1 * np.array([1, 2, 2, 3, 3, 3]) * u)
    np.testing.assert_allclose(np.diag(law.small_signal_gain()), [1, 2, 2, 3, 3, 3])


def test_a_stack_of_one_law_is_a_copy_of_it():
    law = SlotineLiLaw(2.0)
    alone = stack([law], [3])
    assert isinstance(alone, SlotineLiLaw) and alone is not law
    assert alone.describe() == law.describe()


def test_exponential_limit_is_reached_not_passed_and_the_error_names_the_period():
    """c = g = 1: z = -s / 2 and the limit is z = log_half exactly. An integral landing on
    the limit is still finite and accepted; a step past it is refused, naming its dt."""
    import math

    log_half = 0.5 * (math.log(np.finfo(float).max) - math.log(4.0))
    law = ExponentialLaw()
    law.reset(np.zeros(2))
    # s = -2 log_half: z on the limit, for both (their sum passes it: the entries are checked)
    law.update(np.full(2, -2.0 * log_half), 1.0)
    assert np.isfinite(law.estimate).all()
    with pytest.raises(EstimatorOverflowError) as info:
        law.update(np.array([0.0, -1e-3]), 0.5)
    assert info.value.parameter == 1 and info.value.dt == 0.5


def test_exponential_law_works_in_floats_and_refuses_a_degenerate_scaling_without_warnings():
    law = ExponentialLaw()
    law.reset(np.array([1, 2]))  # integers
    assert law.estimate.dtype == np.float64
    law.update(np.array([1.0, 1.0]), 0.1)
    np.testing.assert_allclose(
        law.estimate, [1, 2] + ExponentialLaw.closed_form_increment(np.full(2, 0.1))
    )
    # A zero extent makes c = 0 (a division by zero) and 0 / 0 with a zero scale: refused
    # with pinadapt's error, no RuntimeWarning (pytest turns those into errors).
    for scaling in (
        AdaptationScaling(np.ones(2), 1.0, np.array([1.0, 0.0])),
        AdaptationScaling(np.array([1.0, 0.0]), 1.0, np.array([1.0, 0.0])),
    ):
        with pytest.raises(InputError, match=r"extents \(or scales\) are > 0: 1 of its 2"):
            ExponentialLaw().reset(np.zeros(2), scaling)
    with pytest.raises(InputError, match=r"for c at or above 4.49423e\+307"):
        ExponentialLaw(1e308).reset(np.zeros(1))


def test_slotine_li_works_in_floats_and_refuses_inf_times_zero_without_warnings():
    """Integer initial parameters are read as floats (the estimate is float before any
    update); a full Gamma whose first own-unit row overflows (scale 1e10, Gamma 2e300) meets
    a zero scale, inf x 0: refused with pinadapt's error, no RuntimeWarning (errors here)."""
    law = SlotineLiLaw(2.0, units="si")
    law.reset(np.array([1, 2]))  # integers
    assert law.estimate.dtype == np.float64
    law.update(np.array([0.25, -0.5]), 0.1)
    np.testing.assert_allclose(law.estimate, [1.05, 1.9], rtol=1e-15)
    gamma = np.array([[2e300, 1e300], [1e300, 2e300]])
    with pytest.raises(InputError, match="leaves double precision"):
        SlotineLiLaw(gamma).reset(np.zeros(2), AdaptationScaling(np.array([1e10, 0.0]), 1.0))


def test_a_stack_says_what_its_laws_need_and_promise():
    """finite_estimates holds when every law promises it; needs_scaling and
    uses_unidentifiable when one law does."""
    promising = StackedLaw([ExponentialLaw(), FixedLaw()], [2, 2])
    promising.reset(np.ones(4))
    assert promising.finite_estimates is True
    unbounded = StackedLaw([ExponentialLaw(), SlotineLiLaw()], [2, 2])
    unbounded.reset(np.ones(4))
    assert unbounded.finite_estimates is False
    assert StackedLaw([make_law("barrier"), SlotineLiLaw()], [10, 2]).needs_scaling() is True
    assert StackedLaw([SlotineLiLaw(), FixedLaw()], [1, 1]).needs_scaling() is False
    assert StackedLaw([SlotineLiLaw(), make_law("barrier")], [2, 10]).uses_unidentifiable()
    assert not StackedLaw([SlotineLiLaw(), FixedLaw()], [1, 1]).uses_unidentifiable()


def test_a_stack_places_a_full_gain_matrix_as_its_block(rng):
    """A law whose gain is a full (n, n) matrix keeps it as its block (not its diagonal)."""
    A = rng.standard_normal((3, 3))
    full = A @ A.T + np.eye(3)
    law = StackedLaw([SlotineLiLaw(full, units="si"), SlotineLiLaw(2.0, units="si")], [3, 2])
    law.reset(np.zeros(5))
    expected = np.zeros((5, 5))
    expected[:3, :3], expected[3:, 3:] = full, 2.0 * np.eye(2)
    np.testing.assert_allclose(law.small_signal_gain(), expected, rtol=1e-15)


def test_a_stack_tells_each_law_sigma():
    """A dead zone in the stack scales its input by max(0, 1 - width / rms(sigma)): the sigma
    the stack was told."""
    law = StackedLaw([make_law("dead-zone", width=0.5), SlotineLiLaw(1.0, units="si")], [2, 2])
    law.reset(np.zeros(4))
    law.observe_sigma(np.array([2.0, 0.0]))  # rms sqrt(2): the dead zone passes 1 - 0.5/sqrt 2
    law.update(np.ones(4), 0.1)
    share = 1 - 0.5 / np.sqrt(2.0)
    np.testing.assert_allclose(law.estimate[2:], [0.1, 0.1])
    np.testing.assert_allclose(law.estimate[:2] / law.laws[0].base.small_signal_gain(), 0.1 * share)


def test_a_layout_part_counts_each_kind_other_entries_first():
    from pinadapt.laws.law import ParameterLayout

    layout = ParameterLayout(bodies=2, armature=3, friction=4, other=5)
    assert layout.size == 32
    assert layout.part(slice(0, 25)) == ParameterLayout(2, 0, 0, 5)
    assert layout.part(slice(2, 15)) == ParameterLayout(1, 0, 0, 3)
    assert layout.part(slice(25, 32)) == ParameterLayout(0, 3, 4, 0)
    with pytest.raises(ValueError, match="cuts an inertial body in two"):
        layout.part(slice(0, 10))


def test_a_scaling_part_keeps_the_directions_that_move_only_its_entries():
    directions = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 2.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]])
    scaling = AdaptationScaling(np.ones(4), unidentifiable=directions)
    np.testing.assert_array_equal(scaling.part(slice(0, 2)).unidentifiable, [[1.0], [0.0]])
    np.testing.assert_array_equal(
        scaling.part(slice(0, 3)).unidentifiable, [[1, 1], [0, 0], [0, 1]]
    )
    assert scaling.part(slice(2, 4)).unidentifiable.shape == (2, 0)


def test_what_a_law_cannot_do_is_said_with_its_name():
    from pinadapt.laws.law import checked_layout

    Probe = probe_law("probe")
    with pytest.raises(NotImplementedError, match="^Probe has no small-signal gain$"):
        Probe().small_signal_gain()
    with pytest.raises(NotImplementedError, match="^SlotineLiLaw has no parts to design$"):
        SlotineLiLaw().designed([1.0])
    with pytest.raises(InputError, match=r"the barrier law needs the parameter layout .*: give "
                       r"the controller a scaling \(pinadapt.design\(robot, law, motion\) "
                       r"designs one\)$"):  # fmt: skip
        checked_layout("barrier", np.zeros(10), None)


def test_a_scaling_of_another_size_is_named():
    with pytest.raises(InputError, match=r"^scaling has shape \(3,\), the law has 4 parameters$"):
        AdaptationScaling(np.ones(3)).unit_gain(4)
    with pytest.raises(InputError, match=r"^weights has shape \(2,\), the law has 3 parameters$"):
        AdaptationScaling(np.ones(3), weights=np.ones(2)).unit_gain(3)
