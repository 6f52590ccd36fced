"""The controller step against equation (2.5) computed independently."""

import numpy as np
import pinocchio as pin
import pytest

import pinadapt
from helpers import random_state
from pinadapt import EstimatorOverflowError, InputError
from pinadapt.controller import AdaptiveController, InertiaScaledGain
from pinadapt.laws import ExponentialLaw, SlotineLiLaw
from pinadapt.studies import paper


def reference_torque(robot, q, dq, q_des, dq_des, ddq_des, K, Lambda, pi, beta):
    e = robot.difference(q, q_des)
    de = dq_des - dq
    dq_r = dq_des + Lambda @ e
    ddq_r = ddq_des + Lambda @ de
    sigma = dq_r - dq
    Y = robot.regressor(q, dq, dq_r, ddq_r)
    Yf = robot.friction_regressor(dq_r)
    return Y @ pi + Yf @ beta + K @ sigma, Y, Yf, sigma


@pytest.mark.parametrize("compiled", [False, None], ids=["python", "default"])
@pytest.mark.parametrize("name", ["ur5", "double_pendulum_continuous"])
def test_step_is_equation_2_5_then_the_estimates_advance(name, compiled, rng):
    """A full K and a full Lambda (the Python period forms dq_r, ddq_r, sigma, the
    regressor's velocities and K sigma in one product of them)."""
    robot = pinadapt.load_robot(name)
    nv = robot.nv
    A = rng.standard_normal((nv, nv))
    K, Lambda = A @ A.T + nv * np.eye(nv), np.diag(rng.uniform(1, 5, nv))
    Lambda[0, -1] = Lambda[-1, 0] = 0.3  # not diagonal (still positive definite)
    beta0 = rng.uniform(0, 1, 2 * nv)
    ctrl = AdaptiveController(
        robot, SlotineLiLaw(2.0), K=K, Lambda=Lambda, initial_friction=beta0, compiled=compiled
    )
    q, dq, _, _ = random_state(robot, rng)
    q_des = robot.integrate(q, 0.1 * rng.standard_normal(nv))
    dq_des, ddq_des = rng.standard_normal((2, nv))
    tau = ctrl.step(q, dq, q_des, dq_des, ddq_des, 1e-3)
    expected, Y, Yf, sigma = reference_torque(
        robot, q, dq, q_des, dq_des, ddq_des, K, Lambda, robot.parameters(), beta0
    )
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(
        ctrl.parameter_estimate,
        robot.parameters() + 2.0 * Y.T @ sigma * 1e-3,
        rtol=1e-12,
        atol=1e-14,
    )
    np.testing.assert_allclose(
        ctrl.friction_estimate, beta0 + 2.0 * Yf.T @ sigma * 1e-3, rtol=1e-12
    )
    assert ctrl.time == pytest.approx(1e-3)


def test_paper_and_generic_regressors_give_the_same_torque_at_nominal(two_link, rng):
    generic = AdaptiveController(two_link, "exponential", K=105, Lambda=110)
    closed = AdaptiveController(
        two_link, "exponential", K=105, Lambda=110, regressor=paper.TwoLinkPaperRegressor()
    )
    assert closed.parameter_names == list(paper.PARAMETER_NAMES)
    q, dq, q_des, dq_des = rng.standard_normal((4, 2))
    ddq = rng.standard_normal(2)
    np.testing.assert_allclose(
        generic.step(q, dq, q_des, dq_des, ddq, 1e-3),
        closed.step(q, dq, q_des, dq_des, ddq, 1e-3),
        atol=1e-9,
    )


def test_no_friction_adaptation_keeps_beta(two_link):
    """At a state where Yf' sigma is not zero: beta moves with adaptation, not without."""
    state = ([0.1, 0.3], [0.3, -0.4], [0, 0], [1, 1], [0, 0], 1e-3)
    beta0 = np.array([1.0, 2.0, 0.5, 0.25])
    fixed = AdaptiveController(
        two_link, "slotine-li", K=10, Lambda=5, adapt_friction=False, initial_friction=beta0
    )
    moving = AdaptiveController(two_link, "slotine-li", K=10, Lambda=5, initial_friction=beta0)
    tau_fixed, tau_moving = fixed.step(*state), moving.step(*state)
    assert np.abs(moving.friction_estimate - beta0).min() > 1e-6
    np.testing.assert_array_equal(fixed.friction_estimate, beta0)
    np.testing.assert_allclose(tau_fixed, tau_moving, rtol=1e-12)  # beta0 used by both
    np.testing.assert_allclose(fixed.parameter_estimate, moving.parameter_estimate, rtol=1e-12)
    assert np.any(fixed.parameter_estimate != two_link.parameters())


@pytest.mark.parametrize("off", [dict(friction_law="none"), dict(adapt_friction=False)])
def test_a_gain_sized_for_the_friction_too_is_refused_when_it_is_not_adapted(two_link, off):
    """A Gamma of p + 2 nv entries asks for the friction to adapt: with the friction fixed
    it is refused (it once adapted the friction anyway)."""
    p, nv = two_link.n_parameters, two_link.nv
    law = SlotineLiLaw(np.ones(p + 2 * nv))
    with pytest.raises(InputError) as info:
        AdaptiveController(two_link, law, K=10, Lambda=5, **off)
    assert str(info.value) == (
        f"Gamma must be a scalar, shape ({p},) or ({p}, {p}), got ({p + 2 * nv},)"
    )
    whole = AdaptiveController(two_link, law, K=10, Lambda=5)  # friction adapted: one law
    assert whole.estimator.estimate.size == p + 2 * nv


def test_law_objects_are_copied_not_shared(two_link):
    law = ExponentialLaw()
    a = AdaptiveController(two_link, law, K=10, Lambda=5)
    b = AdaptiveController(two_link, law, K=10, Lambda=5)
    a.step([0.1, 0.2], [0.5, 0.5], [0, 0], [1, 1], [0, 0], 1e-3)
    np.testing.assert_array_equal(b.parameter_estimate, two_link.parameters())
    assert a.estimator is not law and a.estimator is not b.estimator


def test_caller_arrays_are_not_aliased(two_link):
    pi0 = two_link.parameters()
    ctrl = AdaptiveController(two_link, "slotine-li", K=10, Lambda=5, initial_parameters=pi0)
    pi0[:] = 0
    assert ctrl.parameter_estimate[0] == 10.0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"K": -1, "Lambda": 1}, "K must be positive definite"),
        ({"K": [1, 2, 3], "Lambda": 1}, r"K must be a scalar, shape \(2,\)"),
        ({"K": 1, "Lambda": [[1, 0], [0, -1]]}, "Lambda must be positive definite"),
        (
            {"K": 1, "Lambda": 1, "initial_parameters": np.zeros(3)},
            r"initial_parameters must have shape \(20,\)",
        ),
        (
            {"K": 1, "Lambda": 1, "initial_friction": [0, 0, np.inf, 0]},
            "initial_friction has non-finite",
        ),
        ({"K": 1, "Lambda": 1, "law": "fast"}, "unknown law 'fast'"),
    ],
)
def test_construction_is_checked(two_link, kwargs, match):
    with pytest.raises(InputError, match=match):
        AdaptiveController(two_link, **kwargs)


def test_step_rejects_bad_input(two_link):
    ctrl = AdaptiveController(two_link, "exponential", K=10, Lambda=5)
    z = np.zeros(2)
    with pytest.raises(InputError, match=r"q_des must have shape \(2,\), got \(3,\)"):
        ctrl.step(z, z, np.zeros(3), z, z, 1e-3)
    with pytest.raises(InputError, match="dq has non-finite entries at \\[1\\]"):
        ctrl.step(z, [0, np.nan], z, z, z, 1e-3)
    with pytest.raises(InputError, match="dt must be a positive number"):
        ctrl.step(z, z, z, z, z, 0.0)
    np.testing.assert_array_equal(ctrl.parameter_estimate, two_link.parameters())


@pytest.mark.filterwarnings("error::RuntimeWarning")
@pytest.mark.parametrize(
    "name, options",
    [
        ("two_link", {"K": 10, "Lambda": 5}),
        ("two_link", {"K": 10, "Lambda": 5, "regressor": paper.TwoLinkPaperRegressor()}),
        ("ur5", {"K": InertiaScaledGain(50.0), "Lambda": 5}),
        ("panda", {"K": np.eye(8) + 0.1, "Lambda": np.eye(8) + 0.1, "sign_width": 0.1}),
        ("double_pendulum_continuous", {"K": 10, "Lambda": 5}),
        ("talos_arm", {"K": 10, "Lambda": 5, "law": "slotine-li"}),
        ("ur5", {"K": 10, "Lambda": 5, "law": "composite"}),
    ],
)
def test_every_non_finite_input_is_named_and_changes_nothing(name, options, rng):
    """The Python step leaves the inputs' finiteness to the torque: each input, each entry,
    NaN or +-inf, must still give the InputError naming it, with the estimates, the
    prediction and the time unchanged, and the next step as if it had not been tried.
    """
    robot = pinadapt.load_robot(name)
    options = dict(options)
    law = options.pop("law", "exponential")
    ctrl = AdaptiveController(robot, law, compiled=False, **options)
    twin = AdaptiveController(robot, law, compiled=False, **options)
    q, dq, _, _ = random_state(robot, rng)
    good = [q, 0.3 * dq, robot.integrate(q, 0.1 * rng.standard_normal(robot.nv))]
    good += list(0.3 * rng.standard_normal((2, robot.nv)))
    names = ["q", "dq", "q_des", "dq_des", "ddq_des"]
    for _ in range(2):
        np.testing.assert_array_equal(ctrl.step(*good, 1e-3), twin.step(*good, 1e-3))
    for which, name in enumerate(names):
        for entry in range(good[which].size):
            for bad in (np.nan, np.inf, -np.inf):
                inputs = [x.copy() for x in good]
                inputs[which][entry] = bad
                message = rf"^{name} has non-finite entries at \[{entry}\]"
                with pytest.raises(InputError, match=message):
                    ctrl.step(*inputs, 1e-3)
    assert ctrl.time == twin.time
    np.testing.assert_array_equal(ctrl.estimator.estimate, twin.estimator.estimate)
    np.testing.assert_array_equal(ctrl.step(*good, 1e-3), twin.step(*good, 1e-3))
    np.testing.assert_array_equal(ctrl.estimator.estimate, twin.estimator.estimate)


@pytest.mark.filterwarnings("error")
def test_overflow_in_a_step_names_time_and_parameter(two_link):
    """With c = 1e-6 the first step jumps s far past the limit: the law stops with its own
    error, and no numpy overflow warning escapes."""
    ctrl = AdaptiveController(
        two_link,
        ExponentialLaw(scale=1e-6),
        K=10,
        Lambda=5,
        regressor=paper.TwoLinkPaperRegressor(),
    )
    with pytest.raises(EstimatorOverflowError) as info:
        for _ in range(10):
            ctrl.step([0.0, 0.0], [0.0, 0.0], [-0.5, -0.5], [0.0, 0.0], [0.0, 0.0], 1e-3)
    assert info.value.parameter in paper.PARAMETER_NAMES
    assert info.value.time == pytest.approx(1e-3)
    assert "t = 0.001 s" in str(info.value)
    assert np.all(np.isfinite(ctrl.parameter_estimate))


def test_a_different_friction_law_runs_beside_the_parameter_law(two_link):
    ctrl = AdaptiveController(
        two_link, "exponential", friction_law=SlotineLiLaw(5.0), K=10, Lambda=5
    )
    assert ctrl.estimator.name == "exponential + slotine-li"
    q, dq, q_des, dq_des, ddq = [0.1, 0.3], [0.3, -0.4], [0.0, 0.0], [1.0, 1.0], [0.0, 0.0]
    ctrl.step(q, dq, q_des, dq_des, ddq, 1e-3)
    _, _, Yf, sigma = reference_torque(
        two_link,
        np.array(q),
        np.array(dq),
        np.array(q_des),
        np.array(dq_des),
        np.array(ddq),
        ctrl.K,
        ctrl.Lambda,
        two_link.parameters(),
        np.zeros(4),
    )
    expected = 5.0 * Yf.T @ sigma * 1e-3
    assert np.abs(expected).min() > 1e-6  # every friction entry moves at this state
    np.testing.assert_allclose(ctrl.friction_estimate, expected, rtol=1e-12)
    assert np.any(ctrl.parameter_estimate != two_link.parameters())


def test_full_gains_and_smooth_sign_over_several_steps(rng):
    """Non-diagonal K and Lambda, a tanh sign in Yf: every step is equation (2.5) with
    the estimates of the step before (no stale work array carried over)."""
    robot = pinadapt.load_robot("ur5")
    nv, width, gain, dt = robot.nv, 0.3, 2.0, 1e-3
    A, B = rng.standard_normal((2, nv, nv))
    K, Lambda = A @ A.T + nv * np.eye(nv), B @ B.T + np.eye(nv)
    beta = rng.uniform(0, 1, 2 * nv)
    pi = robot.parameters()
    ctrl = AdaptiveController(
        robot,
        SlotineLiLaw(gain, units="si"),
        K=K,
        Lambda=Lambda,
        initial_friction=beta,
        sign_width=width,
    )
    for _ in range(3):
        q, dq, _, _ = random_state(robot, rng)
        q_des = robot.integrate(q, 0.1 * rng.standard_normal(nv))
        dq_des, ddq_des = rng.standard_normal((2, nv))
        e = robot.difference(q, q_des)
        dq_r, ddq_r = dq_des + Lambda @ e, ddq_des + Lambda @ (dq_des - dq)
        sigma = dq_r - dq
        Y = robot.regressor(q, dq, dq_r, ddq_r)
        Yf = np.hstack((np.diag(dq_r), np.diag(np.tanh(dq_r / width))))
        np.testing.assert_allclose(Yf, robot.friction_regressor(dq_r, sign_width=width))
        tau = ctrl.step(q, dq, q_des, dq_des, ddq_des, dt)
        np.testing.assert_allclose(tau, Y @ pi + Yf @ beta + K @ sigma, rtol=1e-10, atol=1e-9)
        pi, beta = pi + gain * Y.T @ sigma * dt, beta + gain * Yf.T @ sigma * dt
        np.testing.assert_allclose(ctrl.parameter_estimate, pi, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(ctrl.friction_estimate, beta, rtol=1e-12, atol=1e-14)
    assert ctrl.describe() == (
        "law slotine-li (Gamma 2, SI units), friction slotine-li (Gamma 2, SI units), "
        "K = full matrix, Lambda = full matrix"
    )


def test_default_law_describe_and_regressor_size_check(two_link, ur5):
    ctrl = AdaptiveController(two_link, K=[10, 20], Lambda=5, adapt_friction=False)
    assert ctrl.law_name == "exponential"
    assert ctrl.describe() == (
        "law exponential (own units), friction not adapted, K = diag(10, 20), Lambda = 5 "
        "(no scaling: own units are SI units)"
    )
    designed = AdaptiveController(ur5, "barrier", K=10.0, Lambda=5.0)  # it designs one
    assert designed.scaling is not None and designed.describe().endswith("Lambda = 5")
    with pytest.raises(InputError, match="regressor has nv = 6, the robot has nv = 2"):
        AdaptiveController(two_link, K=1, Lambda=1, regressor=ur5.dynamics_regressor)
    with pytest.raises(InputError, match="regressor must be a pinadapt Regressor .*, got object$"):
        AdaptiveController(two_link, K=1, Lambda=1, regressor=object())
    with pytest.raises(InputError, match=r"^sign_width must be a positive number, got -0.1$"):
        AdaptiveController(two_link, K=1, Lambda=1, sign_width=-0.1)


def test_inertia_scaled_gain_is_bandwidth_times_the_mass_matrix(rng):
    """K(q) = k M(q), recomputed at every step's q; diagonal K given as a vector."""
    from pinadapt.controller import InertiaScaledGain

    robot = pinadapt.load_robot("ur5")
    nv, k = robot.nv, 40.0
    ctrl = AdaptiveController(robot, "none", K=InertiaScaledGain(k), Lambda=np.arange(1, 7))
    np.testing.assert_allclose(ctrl.K, k * robot.mass_matrix(robot.q0))
    for _ in range(2):
        q, dq, _, _ = random_state(robot, rng)
        q_des = robot.integrate(q, 0.1 * rng.standard_normal(nv))
        dq_des, ddq_des = rng.standard_normal((2, nv))
        M = robot.mass_matrix(q)
        np.testing.assert_allclose(ctrl.gain_at(q), k * M, rtol=1e-12)
        expected, *_ = reference_torque(
            robot,
            q,
            dq,
            q_des,
            dq_des,
            ddq_des,
            k * M,
            np.diag(np.arange(1.0, 7.0)),
            robot.parameters(),
            np.zeros(2 * nv),
        )
        np.testing.assert_allclose(
            ctrl.step(q, dq, q_des, dq_des, ddq_des, 1e-3), expected, rtol=1e-10, atol=1e-9
        )
    assert ctrl.describe().endswith("K = 40 M(q), Lambda = diag(1, 2, 3, 4, 5, 6)")


def test_scaling_must_cover_the_parameters_and_the_friction(two_link):
    from pinadapt.laws import AdaptationScaling

    with pytest.raises(InputError) as caught:
        AdaptiveController(two_link, K=1, Lambda=1, scaling=AdaptationScaling(np.ones(5)))
    assert str(caught.value) == (
        "scaling has (5,) scales, the controller 24 parameters (the regressor's, then 2 nv "
        "friction)"
    )
    with pytest.raises(InputError, match="^guard must be a MeasurementGuard, got dict$"):
        AdaptiveController(two_link, K=1, Lambda=1, guard={"dt": 1e-3})
    AdaptiveController(two_link, K=1, Lambda=1, scaling=AdaptationScaling(np.ones(24)))


def test_a_torque_limit_runs_in_python_and_says_so_when_compiled_is_asked(two_link):
    from pinadapt.errors import CompiledUnavailableError

    limited = AdaptiveController(two_link, K=1, Lambda=1, torque_limit="urdf")
    assert not limited.compiled and limited.time == 0.0
    with pytest.raises(CompiledUnavailableError) as caught:
        AdaptiveController(two_link, K=1, Lambda=1, torque_limit="urdf", compiled=True)
    assert str(caught.value) == (
        "the compiled control period cannot be used: a torque limit runs in the Python period"
    )


def test_the_python_period_says_it_is_not_compiled(two_link):
    ctrl = AdaptiveController(two_link, "exponential", K=105, Lambda=110, compiled=False)
    assert ctrl.compiled is False


@pytest.mark.parametrize("continuous", [False, True], ids=["euclidean", "continuous"])
def test_a_python_step_of_float_arrays_skips_the_input_checks(monkeypatch, continuous):
    """Float arrays of the right shapes and a float dt go to the period as they are (the
    torque then names a non-finite one); anything else (a list) is checked and converted
    first, to the same torque."""
    import pinadapt.controller.adaptive as adaptive

    robot = pinadapt.load_robot("double_pendulum_continuous" if continuous else "two_link")
    calls = []
    real = adaptive.checked_inputs
    monkeypatch.setattr(adaptive, "checked_inputs", lambda *a: calls.append(1) or real(*a))
    ctrl = AdaptiveController(robot, "exponential", K=10.0, Lambda=5.0, compiled=False)
    q, v = robot.q0, np.full(robot.nv, 0.1)
    inputs = (q, v, robot.integrate(q, v), v, v)
    fast = [ctrl.step(*inputs, 1e-3) for _ in range(3)]
    assert calls == []
    for position in range(5):  # each input in turn a list
        listed = [x.tolist() if i == position else x for i, x in enumerate(inputs)]
        ctrl.reset()
        np.testing.assert_array_equal(ctrl.step(*listed, 1e-3), fast[0])
    assert len(calls) == 5
    ctrl.reset()
    reference = AdaptiveController(robot, "exponential", K=10.0, Lambda=5.0, compiled=False)
    np.testing.assert_array_equal(ctrl.step(*inputs, 1), reference.step(*inputs, 1.0))
    assert len(calls) == 6  # an integer dt too


def test_parameter_layout_of_pinocchios_and_of_an_own_regressor(two_link):
    from pinadapt.laws import ParameterLayout

    talos = pinadapt.load_robot("talos_arm")  # 7 joints, armature, 8 bodies
    layout = AdaptiveController(talos, "exponential", K=1.0, Lambda=1.0).parameter_layout()
    assert layout == ParameterLayout(bodies=talos.model.njoints - 1, armature=7, friction=14)
    own = AdaptiveController(
        two_link, "exponential", K=1.0, Lambda=1.0, regressor=paper.TwoLinkPaperRegressor()
    )
    assert own.parameter_layout() == ParameterLayout(friction=4, other=len(paper.PARAMETER_NAMES))


def test_parameter_extents_end_with_the_robots_total_friction_scales(ur5):
    ctrl = AdaptiveController(ur5, "exponential", K=1.0, Lambda=1.0)
    extents, friction = ctrl.parameter_extents(), ur5.friction_scales()
    p = len(ctrl.parameter_names)
    np.testing.assert_array_equal(extents[:p], ur5.dynamics_regressor.parameter_extents())
    np.testing.assert_allclose(extents[p : p + 6], friction[:6].sum())
    np.testing.assert_allclose(extents[p + 6 :], friction[6:].sum())


def test_a_torque_that_is_not_finite_says_which_term_overflowed(two_link):
    """Estimates of 1e300 against ddq_des 1e10: the model term; K = 1e308 times sigma = 10:
    the feedback. Each message names the joint and the sizes (Python period)."""
    p = two_link.n_parameters
    q0, zero = two_link.q0, np.zeros(2)
    huge = AdaptiveController(
        two_link,
        "exponential",
        K=1.0,
        Lambda=1.0,
        initial_parameters=np.full(p, 1e300),
        compiled=False,
    )
    with pytest.raises(
        pinadapt.SimulationError,
        match=r"joint 'joint1' is not finite: the model "
        r"term .* ddq_r = ddq_des \+ Lambda de up to 1e\+10, .* up to 1e\+300\)",
    ):
        huge.step(q0, np.ones(2), q0, zero, np.full(2, 1e10), 1e-3)
    stiff = AdaptiveController(
        two_link,
        "exponential",
        K=1e308,
        Lambda=1.0,
        initial_parameters=np.zeros(p),
        compiled=False,
    )
    with pytest.raises(
        pinadapt.SimulationError,
        match=r"joint 'joint1' is not finite: the "
        r"feedback K sigma overflows \(K up to 1e\+308, sigma = dq_r - dq up to 10\)",
    ):
        stiff.step(q0, zero, q0 + 10, zero, zero, 1e-3)


def test_a_huge_gain_on_huge_equal_velocities_is_no_overflow(two_link):
    """K = 1e300 and dq = dq_des = 1e10: K sigma = 0 although K dq leaves double precision
    (the Python period forms K sigma in one product with the other signals)."""
    K, Lambda = 1e300, 1.0
    ctrl = AdaptiveController(two_link, "slotine-li", K=K, Lambda=Lambda, compiled=False)
    q0, zero, fast = two_link.q0, np.zeros(2), np.full(2, 1e10)
    tau = ctrl.step(q0, fast, q0, fast, zero, 1e-3)
    expected, *_ = reference_torque(
        two_link,
        q0,
        fast,
        q0,
        fast,
        zero,
        K * np.eye(2),
        Lambda * np.eye(2),
        two_link.parameters(),
        np.zeros(4),
    )
    np.testing.assert_allclose(tau, expected, rtol=1e-12)


def test_an_estimate_leaving_double_precision_is_named_with_the_time(two_link):
    """Gamma = 1e308 and dt = 1 s: the first estimate that is no longer finite is named, at
    the end of the period."""
    ctrl = AdaptiveController(two_link, SlotineLiLaw(1e308), K=1.0, Lambda=1.0, compiled=False)
    q0, zero = two_link.q0, np.zeros(2)
    with pytest.raises(pinadapt.SimulationError) as info:
        ctrl.step(q0, zero, q0 + 1, zero, zero, 1.0)
    theta = np.concatenate((ctrl.parameter_estimate, ctrl.friction_estimate))
    first = (ctrl.parameter_names + ctrl.friction_names)[np.flatnonzero(~np.isfinite(theta))[0]]
    assert str(info.value) == (
        f"t = 1 s: the estimate of {first!r} left double precision (the adaptation gain is too "
        "large)"
    )
    assert np.isfinite(theta).sum() > 0  # not every entry: the first is named


def test_describe_a_one_joint_robot(write_urdf):
    from helpers import chain_urdf

    robot = pinadapt.load_robot(write_urdf(chain_urdf(["revolute"])))
    ctrl = AdaptiveController(robot, "slotine-li", K=5.0, Lambda=[7.0], adapt_friction=False)
    assert ctrl.describe().endswith(
        "friction not adapted, K = 5, Lambda = 7 (no scaling: own units are SI units)"
    )


def test_a_scaling_without_layout_gets_the_controllers(two_link):
    from pinadapt.laws import AdaptationScaling, ParameterLayout

    n = two_link.n_parameters + 4
    ctrl = AdaptiveController(two_link, K=1.0, Lambda=1.0, scaling=AdaptationScaling(np.ones(n)))
    assert ctrl.scaling.layout == ctrl.parameter_layout() == ParameterLayout(2, 0, 4)
    given = ParameterLayout(other=n)
    kept = AdaptiveController(
        two_link, K=1.0, Lambda=1.0, scaling=AdaptationScaling(np.ones(n), layout=given)
    )
    assert kept.scaling.layout is given


def test_float_arrays_of_the_wrong_shape_and_bad_periods_are_named_not_broadcast(two_link):
    """The fast path takes float arrays of the right shapes only: a (1,) array that numpy
    would broadcast, or a (3,) one, is named; so are dt = 0, < 0 and inf (floats); integer
    arrays give the float arrays' torque."""
    args = {
        "q": np.array([0.1, 0.2]),
        "dq": np.array([0.3, -0.1]),
        "q_des": np.array([0.2, 0.1]),
        "dq_des": np.array([0.0, 0.4]),
        "ddq_des": np.array([1.0, -1.0]),
    }
    ctrl = pinadapt.AdaptiveController(two_link, "slotine-li", K=10.0, Lambda=5.0, compiled=False)
    before = ctrl.parameter_estimate.copy()
    for name in args:
        for shape in ((1,), (3,)):
            bad = {**args, name: np.full(shape, 0.5)}
            with pytest.raises(pinadapt.InputError, match=rf"^{name} "):
                ctrl.step(**bad, dt=1e-3)
    for dt in (0.0, -1e-3, float("inf")):
        with pytest.raises(pinadapt.InputError, match="dt"):
            ctrl.step(**args, dt=dt)
    np.testing.assert_array_equal(ctrl.parameter_estimate, before)
    assert np.isfinite(ctrl.step(**args, dt=1e-3)).all()
    integers = {name: np.round(10 * value).astype(int) for name, value in args.items()}
    torques = []
    for values in (integers, {name: value.astype(float) for name, value in integers.items()}):
        fresh = pinadapt.AdaptiveController(
            two_link, "slotine-li", K=10.0, Lambda=5.0, compiled=False
        )
        torques.append(fresh.step(**values, dt=1e-3))
    np.testing.assert_array_equal(torques[0], torques[1])


@pytest.mark.parametrize("copy_of", ["deepcopy", "pickle"])
def test_a_copied_controller_runs_as_the_original(ur5, copy_of, rng):
    """Its work arrays are made again (views of each other), not copied one by one."""
    import copy
    import pickle

    ctrl = AdaptiveController(ur5, "exponential", K=10.0, Lambda=5.0, compiled=False)
    q0, zero = ur5.q0, np.zeros(6)
    ctrl.step(q0, zero, q0 + 0.01, zero, zero, 1e-3)
    twin = copy.deepcopy(ctrl) if copy_of == "deepcopy" else pickle.loads(pickle.dumps(ctrl))
    for _ in range(5):
        q, dq = q0 + 0.1 * rng.standard_normal(6), rng.standard_normal(6)
        q_des, dq_des, ddq_des = q + 0.01, dq + 0.1, rng.standard_normal(6)
        tau = ctrl.step(q, dq, q_des, dq_des, ddq_des, 1e-3)
        np.testing.assert_array_equal(twin.step(q, dq, q_des, dq_des, ddq_des, 1e-3), tau)
    np.testing.assert_array_equal(twin.estimator.estimate, ctrl.estimator.estimate)


def test_a_torque_whose_sum_overflows_but_whose_entries_do_not_is_returned(two_link):
    """K sigma = 1.5e308 at each joint: tau is finite though sum(tau) is not (the quick
    check), and the step goes on (Python period)."""
    ctrl = AdaptiveController(two_link, "slotine-li", K=1e308, Lambda=1.0, compiled=False)
    q, zero = two_link.q0, np.zeros(2)
    tau = ctrl.step(q, zero, q + 1.5, zero, zero, 1e-3)
    assert np.all(np.isfinite(tau)) and float(tau[0]) + float(tau[1]) == np.inf
    np.testing.assert_allclose(tau, 1.5e308, rtol=1e-12)
    assert ctrl.time == 1e-3


def test_full_gains_whose_product_leaves_double_precision(two_link):
    """K Lambda overflows (inf - inf inside the product, no warning: RuntimeWarnings are
    errors here), so K sigma is made as K times sigma: tau = Y theta + K sigma."""
    K = 1e308 * np.array([[1.0, -0.9], [-0.9, 1.0]])
    Lambda = np.array([[10.0, 5.0], [5.0, 10.0]])
    ctrl = AdaptiveController(two_link, "slotine-li", K=K, Lambda=Lambda, compiled=False)
    q, zero = two_link.q0, np.zeros(2)
    e = np.array([1e-305, -3e-305])
    dq_r = Lambda @ e
    expected = two_link.regressor(q, zero, dq_r, zero) @ two_link.parameters() + K @ dq_r
    np.testing.assert_allclose(ctrl.step(q, zero, q + e, zero, zero, 1e-3), expected, rtol=1e-12)


#: Gains K of every path of the period: folded into the reference map (a constant K whose
#: K Lambda is finite: scalar, per joint, full), not folded (K Lambda beyond double
#: precision, with Lambda = 1e160: per joint, full), and the schedule K(q) = k M(q).
GAIN_PATHS = {
    "scalar": (30.0, 5.0),
    "per joint": (np.array([30.0, 12.0]), 5.0),
    "full": (np.array([[30.0, 4.0], [4.0, 12.0]]), 5.0),
    "per joint, unfolded": (np.array([3e160, 1e160]), 1e160),
    "full, unfolded": (np.array([[3e160, 1e159], [1e159, 1e160]]), 1e160),
    "schedule": (InertiaScaledGain(40.0), 5.0),
}


@pytest.mark.parametrize("compiled", [False, True])
@pytest.mark.parametrize("path", GAIN_PATHS)
def test_the_torque_is_the_model_plus_K_sigma_on_every_gain_path(two_link, path, compiled):
    """tau = M(q) ddq_r + C(q, dq) dq_r + g(q) + K sigma at the URDF's parameters (law
    none, no friction estimate), from Pinocchio's M, C and g."""
    if compiled and pinadapt.compiled.unavailable_reason() is not None:
        pytest.skip("no compiled period")
    K, Lambda = GAIN_PATHS[path]
    ctrl = AdaptiveController(two_link, "none", K=K, Lambda=Lambda, compiled=compiled)
    model, data = two_link.model, two_link.model.createData()
    q, dq = np.array([0.3, -0.5]), np.array([0.2, 0.1])
    q_des = q + (0.0 if Lambda > 1e100 else np.array([0.01, -0.02]))  # K Lambda e stays finite
    dq_des, ddq_des = np.array([0.4, -0.3]), np.array([1.0, 0.5])
    tau = ctrl.step(q, dq, q_des, dq_des, ddq_des, 1e-3)
    e = q_des - q
    dq_r, ddq_r = dq_des + Lambda * e, ddq_des + Lambda * (dq_des - dq)
    sigma = dq_r - dq
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    C = pin.computeCoriolisMatrix(model, data, q, dq)
    g = pin.computeGeneralizedGravity(model, data, q)
    if isinstance(K, InertiaScaledGain):
        gain = K.bandwidth * M
    elif np.ndim(K) == 2:
        gain = K
    else:
        gain = np.diag(np.broadcast_to(K, 2))
    expected = M @ ddq_r + C @ dq_r + g + gain @ sigma
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    assert np.abs(gain @ sigma).min() > 1e-6 * np.abs(expected).max()  # far above the tolerance


def test_an_estimate_leaving_double_precision_stops_the_python_period_by_name(two_link):
    """Slotine-Li over a period of 1e308 s: the torque of that period is finite, the new
    estimate is not, and the first entry that left double precision is named at the time
    the period ends. Finite entries whose sum overflows are not refused."""
    ctrl = AdaptiveController(two_link, "slotine-li", K=10.0, Lambda=3.0, compiled=False)
    q = two_link.q0
    state = (q, np.full(2, 0.5), two_link.integrate(q, np.full(2, 0.1)), np.zeros(2), np.zeros(2))
    with pytest.raises(pinadapt.SimulationError) as err:
        ctrl.step(*state, 1e308)
    assert err.value.reason == (
        "the estimate of 'joint1.mcy' left double precision (the adaptation gain is too large)"
    )
    assert err.value.time == 1e308
    large = np.full(ctrl.parameter_estimate.size + 4, 1e308)  # finite, their sum is not
    with np.errstate(over="ignore"):  # as in the period, which runs with it
        ctrl._check_estimate(large, 1e-3)
        large[-1] = np.inf
        with pytest.raises(pinadapt.SimulationError, match=r"estimate of 'joint2\.Fc' left"):
            ctrl._check_estimate(large, 1e-3)


def test_a_friction_law_that_needs_a_scaling_gets_one(two_link):
    """Slotine-Li alone starts without a scaling (SI gains); with the barrier law on the
    friction, which needs one, the controller designs it."""
    alone = AdaptiveController(two_link, "slotine-li", compiled=False)
    assert alone.scaling is None
    both = AdaptiveController(two_link, "slotine-li", friction_law="barrier", compiled=False)
    assert both.scaling is not None and both.scaling.layout is not None
    unadapted = AdaptiveController(
        two_link, "slotine-li", friction_law="barrier", adapt_friction=False, compiled=False
    )
    assert unadapted.scaling is None
