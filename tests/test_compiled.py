"""The compiled control period against the Python one (the reference), and the fallback."""

import os

import numpy as np
import pytest

import pinadapt
from helpers import random_state
from pinadapt import compiled
from pinadapt.controller import AdaptiveController, InertiaScaledGain
from pinadapt.errors import (
    CompiledUnavailableError,
    EstimatorOverflowError,
    InputError,
)
from pinadapt.laws import AdaptationScaling, ExponentialLaw, SlotineLiLaw, StackedLaw
from pinadapt.studies import paper
from pinadapt.studies.scenario import Scenario, build_controllers, build_scenario, simulate_scenario
from test_python_period import BEYOND_DOUBLE, MADE_NAN, stop_message

# CI sets PINADAPT_REQUIRE_COMPILED=1: there a missing extension fails instead of skipping.
if compiled.unavailable_reason() is not None and os.environ.get("PINADAPT_REQUIRE_COMPILED") != "1":
    pytest.skip(f"no compiled period: {compiled.unavailable_reason()}", allow_module_level=True)

ROBOTS = ["two_link", "ur5", "panda", "double_pendulum_continuous", "talos_arm"]
LAWS = ["exponential", "slotine-li"]
#: The barrier family: a coupled G (the unidentifiable directions), a diagonal one (delta =
#: 1), and the two parts of barrier-natural (the capped natural part's G is diagonal).
MIRROR = ["barrier", "barrier:unidentifiable=1", "barrier-natural"]


def test_the_extension_loads():
    assert compiled.unavailable_reason() is None
    assert compiled.load().pinocchio_version == pinadapt.model.regressor.pin.__version__


def pair(robot, law, **options):
    """The same controller with the compiled and with the Python period."""
    fast = AdaptiveController(robot, law, compiled=True, **options)
    slow = AdaptiveController(robot, law, compiled=False, **options)
    assert fast.compiled and not slow.compiled
    return fast, slow


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    robot = pinadapt.load_robot(request.param)
    assert (robot.mimic is not None) == (robot.name == "panda")  # its fingers: mimic joints
    return robot


@pytest.mark.parametrize("calls", [2, 3])
def test_the_compiled_regressor_is_the_python_one(robot, calls, rng):
    nv, n = robot.nv, robot.n_parameters + 2 * robot.nv
    period = compiled.load().Period(
        robot.model,
        calls,
        robot.dynamics_regressor.with_armature,
        np.eye(nv),
        0.0,
        np.eye(nv),
        0.0,
        np.zeros(n),
        [str(i) for i in range(n)],
    )
    if robot.mimic is not None:
        mimic = robot.mimic
        period.set_mimic(mimic.free, mimic.Q, mimic.c, mimic.G)
    python = pinadapt.SlotineLiRegressor(robot.model, calls=calls, mimic=robot.mimic)
    # the same sums in another order; G' adds a follower's row into its leader's (measured:
    # 12 ulps on Panda)
    relative = 1e-15 if robot.mimic is None else 4e-15
    for _ in range(10):
        q, dq, dq_r, ddq_r = random_state(robot, rng)
        Y = python(q, dq, dq_r, ddq_r)[:, : python.n_inertial]
        np.testing.assert_allclose(
            period.dynamics_regressor(q, dq, dq_r, ddq_r),
            Y,
            rtol=0,
            atol=relative * (1 + np.abs(Y).max()),
        )


@pytest.mark.parametrize("law", LAWS + MIRROR)
def test_random_states_give_the_python_torque(robot, law, rng):
    """Random moderate states, three periods each (of random dt) from the initial
    estimates: the torques agree to 1e-12 N m (measured: at most 5e-14 N m), the estimates
    to 1e-13.

    The barrier family solves a Newton system per iteration whose condition number reaches
    2e9 on double_pendulum_continuous (bodies whose J spans 1e-5 to 0.3, and the free
    unidentifiable directions), where these states drive steps of up to 40 times the
    estimate in a period, through many damped iterations: there the two solves' rounding
    parts the estimates by up to 6e-7 along directions no torque sees, and the torques by
    up to 1.1e-9 N m of 71 N m (measured); tested to 1e-10 relative, estimates to 1e-5. On
    the other robots the family's torques agree to 1e-12 N m plus 1e-12 of the torque's
    size (measured: at most 1.3e-13 of it, two_link and Panda): its chord step takes the
    difference of two gradients of the size of grad psi, solved by LU in Python and by a
    Cholesky of the Schur complement in C++.
    """
    nv = robot.nv
    A = rng.standard_normal((nv, nv))
    K = 10.0 * (A @ A.T / nv + np.eye(nv))
    fast, slow = pair(robot, law, K=K, Lambda=rng.uniform(1, 5, nv), sign_width=None)
    loose = law in MIRROR and robot.name == "double_pendulum_continuous"
    rtol, estimates = (1e-10, 1e-5) if loose else (0.0, 1e-13)
    for _ in range(30):
        fast.reset()
        slow.reset()
        q, dq, _, _ = random_state(robot, rng)
        q_des = robot.integrate(q, 0.1 * rng.standard_normal(nv))
        dq_des, ddq_des = 0.3 * rng.standard_normal((2, nv))
        for dt in rng.uniform(0.5e-3, 2e-3, 3):  # a real loop's period jitters
            tau = fast.step(q, 0.3 * dq, q_des, dq_des, ddq_des, dt)
            expected = slow.step(q, 0.3 * dq, q_des, dq_des, ddq_des, dt)
            size = 1e-12 * np.abs(expected).max() if law in MIRROR else 0.0
            np.testing.assert_allclose(tau, expected, rtol=rtol, atol=1e-12 + size)
        np.testing.assert_allclose(fast.estimator.estimate, slow.estimator.estimate, atol=estimates)
    assert fast.time == slow.time


@pytest.mark.parametrize("law", LAWS)
def test_closed_loop_runs_of_3000_periods_agree(robot, law, monkeypatch):
    """3 s at 1 ms of the default scenario (K(q) = k M(q), gains in each parameter's own
    unit, payload, friction, excitation), compiled controller and plant against the Python
    ones.

    Replayed along the Python run's states (no feedback), the compiled controller gives
    the Python torques to 1e-12 N m in every period (measured: at most 1.3e-13 N m). In the
    closed loop the two runs' states part by a few ulps (the Python side sums with OpenBLAS:
    the torque, the adaptation input, the RK4 stage combination; the C++ side with Eigen, in
    another order), which the gain K(q) = k M(q) [N m s/rad] turns into torque: measured at
    most 2.8e-12 N m (two_link, Slotine-Li, on 186 N m), below 1e-12 N m on the other
    robots and laws (``benchmarks/agreement.py``); tested to 1e-11 N m, states and
    estimates to 1e-12.
    """
    results = []
    for choice in (True, False):
        monkeypatch.setattr(compiled, "default", choice)
        results.append(simulate_scenario(robot, [law], Scenario(duration=3.0))[0][law])
    fast, slow = results
    assert fast.completed and slow.completed and len(fast.t) == 3001
    np.testing.assert_allclose(fast.tau, slow.tau, rtol=0, atol=1e-11)
    np.testing.assert_allclose(fast.q, slow.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.parameter_estimate, slow.parameter_estimate, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.friction_estimate, slow.friction_estimate, rtol=0, atol=1e-12)

    parts = build_scenario(robot, Scenario(duration=3.0))
    replay = [build_controllers([law], parts, compiled=choice)[law] for choice in (True, False)]
    ddq_des = parts.trajectory.sample(slow.t)[2]
    torques = np.empty((2, *slow.tau.shape))
    for k, state in enumerate(zip(slow.q, slow.dq, slow.q_des, slow.dq_des, ddq_des, strict=True)):
        for which, controller in enumerate(replay):
            torques[which, k] = controller.step_unchecked(*state, 1e-3)
    np.testing.assert_array_equal(torques[1], slow.tau)  # the Python run itself, again
    np.testing.assert_allclose(torques[0], torques[1], rtol=0, atol=1e-12)


@pytest.mark.parametrize("sign_width", [None, 0.05])
def test_compiled_plant_integrates_as_the_python_one(robot, sign_width, rng):
    """Payload events, sine disturbance, Coulomb friction (exact or tanh), torque limits and
    several RK4 sub-steps: the same states to 1e-12 over 1500 periods of random torques.
    """
    nv = robot.nv
    link = robot.tool_link()
    friction = pinadapt.JointFriction(
        rng.uniform(0.1, 1.0, nv), rng.uniform(0.1, 1.0, nv), sign_width
    )
    options = dict(
        friction=friction,
        disturbance=pinadapt.SineDisturbance(0.5, 200.0),
        payloads=[pinadapt.Payload(0.3, 1.0, link), pinadapt.Payload(0.9, 0.5, link)],
        torque_limit=np.full(nv, 20.0),
        substeps=2,
    )
    fast = pinadapt.Plant(robot, compiled=True, **options)
    slow = pinadapt.Plant(robot, compiled=False, **options)
    assert fast.compiled and not slow.compiled
    torques = 5.0 * rng.standard_normal((1500, nv))
    for tau in torques:
        tau = tau - 2.0 * slow.dq  # some damping keeps the state moderate
        fast.advance(tau, 1e-3)
        slow.advance(tau, 1e-3)
    assert fast.t == slow.t and slow.stage(slow.t) == 2
    np.testing.assert_allclose(fast.q, slow.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.dq, slow.dq, rtol=0, atol=1e-12)


def test_plant_with_another_disturbance_runs_in_python(two_link):
    plant = pinadapt.Plant(two_link, disturbance=lambda t: 0.1)
    assert not plant.compiled
    with pytest.raises(CompiledUnavailableError, match="not a sine"):
        pinadapt.Plant(two_link, disturbance=lambda t: 0.1, compiled=True)


def test_gains_and_options_of_both_laws(ur5, rng):
    """Full K and Lambda, tanh sign, stacked laws (exponential with scale, Slotine-Li with
    a full Gamma on friction; full and diagonal Gamma), no friction adaptation.
    """
    nv, p = ur5.nv, ur5.n_parameters
    A = rng.standard_normal((nv, nv))
    B = rng.standard_normal((p, p))
    G = rng.standard_normal((2 * nv, 2 * nv))
    full = {"K": 10 * (A @ A.T / nv + np.eye(nv)), "Lambda": 3 * (A.T @ A / nv + np.eye(nv))}
    cases = [
        dict(law=ExponentialLaw(scale=0.5), sign_width=0.05, **full),
        dict(
            law=ExponentialLaw(scale=2.0),
            friction_law=SlotineLiLaw(0.1 * (G @ G.T / nv + np.eye(2 * nv))),
            **full,
        ),
        dict(law="slotine-li", adapt_friction=False, K=20.0, Lambda=4.0),
        dict(
            law=SlotineLiLaw(0.01 * (B @ B.T / p + np.eye(p))),
            friction_law=SlotineLiLaw(0.5),
            K=20.0,
            Lambda=4.0,
        ),
        dict(
            law=SlotineLiLaw(rng.uniform(0.1, 2, p)),
            friction_law="exponential",
            K=rng.uniform(5, 20, nv),
            Lambda=4.0,
        ),
    ]
    for case in cases:
        law = case.pop("law")
        fast, slow = pair(ur5, law, **case)
        for _ in range(20):
            q, dq, _, _ = random_state(ur5, rng)
            q_des = ur5.integrate(q, 0.1 * rng.standard_normal(nv))
            dq_des, ddq_des = 0.3 * rng.standard_normal((2, nv))
            tau = fast.step(q, 0.3 * dq, q_des, dq_des, ddq_des, 1e-3)
            np.testing.assert_allclose(
                tau, slow.step(q, 0.3 * dq, q_des, dq_des, ddq_des, 1e-3), rtol=0, atol=1e-12
            )
        estimator = fast.estimator  # brought up to date from the compiled state
        np.testing.assert_allclose(estimator.estimate, slow.estimator.estimate, atol=1e-13)
        if isinstance(slow.estimator, StackedLaw):
            for mine, theirs in zip(estimator.laws, slow.estimator.laws, strict=True):
                if isinstance(theirs, ExponentialLaw):
                    np.testing.assert_allclose(mine.integral, theirs.integral, atol=1e-13)


def test_vector_scale_and_gain_follow_the_closed_form(ur5, rng):
    """Vector c and g over all of theta: the compiled and the Python law agree, and both are
    theta0 + 2 c (exp(-g s / (2 c)) - exp(-g s / c)), s the forward-Euler integral of u,
    which a Slotine-Li period with Gamma = 1 gives exactly (u depends on the state only).
    """
    nv, n = ur5.nv, ur5.n_parameters + 2 * ur5.nv
    c, g = rng.uniform(0.2, 3.0, n), rng.uniform(0.5, 2.0, n)
    law = ExponentialLaw(scale=c, gamma=g, units="si")
    fast, slow = pair(ur5, law, K=20.0, Lambda=4.0)
    integral = AdaptiveController(ur5, SlotineLiLaw(1.0, units="si"), K=20.0, Lambda=4.0)
    theta0 = np.array(integral.estimator.estimate)
    for _ in range(50):
        q, dq, _, _ = random_state(ur5, rng)
        q_des = ur5.integrate(q, 0.1 * rng.standard_normal(nv))
        state = (q, 0.3 * dq, q_des, *(0.3 * rng.standard_normal((2, nv))), 1e-3)
        tau = fast.step(*state)
        np.testing.assert_allclose(tau, slow.step(*state), rtol=0, atol=1e-12)
        integral.step(*state)
    s = integral.estimator.estimate - theta0
    expected = theta0 + 2 * c * (np.exp(-g * s / (2 * c)) - np.exp(-g * s / c))
    np.testing.assert_allclose(fast.estimator.estimate, expected, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(fast.estimator.estimate, slow.estimator.estimate, atol=1e-14)
    np.testing.assert_allclose(fast.estimator.integral, s, rtol=1e-9, atol=1e-14)


def test_scheduled_gain_and_own_units(ur5, rng):
    """K(q) = k M(q) and gains in each parameter's own unit (an AdaptationScaling)."""
    nv = ur5.nv
    designer = AdaptiveController(ur5, "none", K=1.0, Lambda=1.0, compiled=False)
    scales = designer.parameter_scales()
    scaling = AdaptationScaling(scales, 0.3, designer.parameter_extents())
    for law in LAWS:
        fast, slow = pair(
            ur5, law, K=InertiaScaledGain(50.0), Lambda=4.0, scaling=scaling, sign_width=0.1
        )
        for _ in range(20):
            q, dq, _, _ = random_state(ur5, rng)
            q_des = ur5.integrate(q, 0.1 * rng.standard_normal(nv))
            state = (q, 0.3 * dq, q_des, *(0.3 * rng.standard_normal((2, nv))), 1e-3)
            np.testing.assert_allclose(fast.step(*state), slow.step(*state), rtol=0, atol=1e-12)
        np.testing.assert_allclose(fast.estimator.estimate, slow.estimator.estimate, atol=1e-14)


def test_overflow_is_raised_at_the_same_period_for_the_same_parameter(ur5):
    errors, estimates = [], []
    for flag in (True, False):
        ctrl = AdaptiveController(
            ur5, ExponentialLaw(scale=1e-3), K=20.0, Lambda=4.0, compiled=flag
        )
        q, dq = ur5.q0, np.full(ur5.nv, 0.5)
        with pytest.raises(EstimatorOverflowError) as info:
            for _ in range(10_000):
                ctrl.step_unchecked(q, dq, ur5.integrate(q, np.full(ur5.nv, 0.3)), dq, dq, 1e-3)
        errors.append(info.value)
        estimates.append(np.array(ctrl.parameter_estimate))
        assert np.isfinite(estimates[-1]).all()
    fast, slow = errors
    assert (fast.parameter, fast.time) == (slow.parameter, slow.time)
    assert fast.integral == pytest.approx(slow.integral, rel=1e-12)
    assert str(fast) == str(slow)
    np.testing.assert_allclose(estimates[0], estimates[1], rtol=1e-9, atol=1e-12)


def test_checked_step_raises_the_python_messages(ur5):
    fast, slow = pair(ur5, "exponential", K=20.0, Lambda=4.0)
    q, v = ur5.q0, np.zeros(ur5.nv)
    bad = [
        ((q[:3], v, q, v, v, 1e-3), "q must have shape"),
        ((q, v, q, np.full(ur5.nv, np.nan), v, 1e-3), r"dq_des has non-finite entries at \[0"),
        ((q, v, q, v, v, -1e-3), "dt must be a positive number"),
        ((q, v, q, v, v, 0.0), "dt must be a positive number"),
        ((list(q), [0] * 5, q, v, v, 1e-3), r"dq must have shape \(6,\), got \(5,\)"),
    ]
    for args, message in bad:
        for ctrl in (fast, slow):
            with pytest.raises(InputError, match=message):
                ctrl.step(*args)
    # Lists and integers are accepted as by the Python checks.
    np.testing.assert_allclose(
        fast.step(list(q), [0] * 6, q, v, v, 1e-3), slow.step(q, v, q, v, v, 1e-3), atol=1e-12
    )


def test_continuous_joints_are_checked_and_normalised():
    robot = pinadapt.load_robot("double_pendulum_continuous")
    fast, slow = pair(robot, "exponential", K=5.0, Lambda=2.0)
    q = np.array([2.0, 0.0, 0.0, 3.0])  # (cos, sin) pairs of norm 2 and 3
    v = np.array([0.1, -0.2])
    np.testing.assert_allclose(
        fast.step(q, v, robot.q0, v, v, 1e-3), slow.step(q, v, robot.q0, v, v, 1e-3), atol=1e-12
    )
    with pytest.raises(InputError, match="has norm zero"):
        fast.step(np.zeros(4), v, robot.q0, v, v, 1e-3)


def test_paper_regressor_and_own_laws_run_in_python():
    robot = pinadapt.load_robot("two_link")
    ctrl = AdaptiveController(robot, K=105, Lambda=110, regressor=paper.TwoLinkPaperRegressor())
    assert not ctrl.compiled
    with pytest.raises(CompiledUnavailableError, match="TwoLinkPaperRegressor"):
        AdaptiveController(
            robot, K=105, Lambda=110, regressor=paper.TwoLinkPaperRegressor(), compiled=True
        )


@pytest.mark.parametrize("options, state, named", BEYOND_DOUBLE)
def test_a_torque_leaving_double_precision_is_diagnosed_alike(two_link, options, state, named):
    """The compiled period's non-finite torque names the term and its inputs, word for word
    as the Python period does (not a generic "estimates or state too large")."""
    messages = _stop_messages(two_link, options, state)
    assert messages[0] == messages[1]
    assert named in messages[0] and "joint 'joint1'" in messages[0]


@pytest.mark.parametrize("options, state, named", BEYOND_DOUBLE)
def test_an_unchecked_step_beyond_double_precision_is_diagnosed_alike(
    two_link, options, state, named
):
    """The same through step_unchecked, whose compiled call has its own diagnosis."""
    messages = [
        stop_message(two_link, options, state, compiled_period=flag, unchecked=True)
        for flag in (False, True)
    ]
    assert messages[0] == messages[1]
    assert named in messages[0]


def _stop_messages(two_link, options, state, match=None) -> list[str]:
    """The SimulationError message (matching ``match``) of one step of the Python and of
    the compiled period (see :func:`stop_message`)."""
    return [stop_message(two_link, options, state, match, choice) for choice in (False, True)]


def test_estimates_of_both_periods_are_read_only(two_link):
    """parameter_estimate and friction_estimate cannot be written into, in either period
    (writing would not reach, or would corrupt, the period's own state)."""
    for controller in pair(two_link, "exponential", K=10.0, Lambda=5.0):
        controller.step(two_link.q0, np.zeros(2), two_link.q0 + 0.1, np.ones(2), np.ones(2), 1e-3)
        for estimate in (controller.parameter_estimate, controller.friction_estimate):
            with pytest.raises(ValueError, match="read-only"):
                estimate[0] = 1.0


@pytest.mark.parametrize("options, state", MADE_NAN)
def test_a_torque_made_nan_is_diagnosed_alike_without_a_warning(two_link, options, state):
    """NaN (not only inf) in the torque: both periods name the model term, and no
    RuntimeWarning (errors here) escapes the diagnosis."""
    messages = _stop_messages(two_link, options, state, match="the model term")
    assert messages[0] == messages[1]


@pytest.mark.parametrize("name", ["baxter", "tiago_pro"])
def test_more_robots_with_mimic_joints_run_compiled_as_in_python(name, rng):
    """Baxter's and TIAGo Pro's grippers (mimic joints; TIAGo Pro also has continuous
    wheels): the default controller's torque from random states, the estimates after two
    periods, and 300 plant periods of random torques, compiled against Python. Torques to
    4e-15 of their size, a few ulps (measured: at most 1.1e-15, on up to 1e4 N m), states to
    1e-12.
    """
    robot = pinadapt.load_robot(name)
    assert robot.mimic is not None
    for law in LAWS:
        fast, slow = pair(robot, law)
        for _ in range(5):
            fast.reset()
            slow.reset()
            q = robot.integrate(robot.q0, 0.3 * rng.standard_normal(robot.nv))
            q_des = robot.integrate(q, 0.1 * rng.standard_normal(robot.nv))
            dq, dq_des, ddq_des = 0.3 * rng.standard_normal((3, robot.nv))
            for dt in (1e-3, 1.3e-3):
                tau = fast.step(q, dq, q_des, dq_des, ddq_des, dt)
                expected = slow.step(q, dq, q_des, dq_des, ddq_des, dt)
                tol = 4e-15 * (1 + np.abs(expected).max())
                np.testing.assert_allclose(tau, expected, rtol=0, atol=tol)
            np.testing.assert_allclose(fast.estimator.estimate, slow.estimator.estimate, atol=1e-13)
    friction = pinadapt.JointFriction(rng.uniform(0.1, 1, robot.nv), rng.uniform(0.1, 1, robot.nv))
    link = robot.tool_link()
    options = dict(friction=friction, payloads=[pinadapt.Payload(0.1, 0.5, link)], substeps=2)
    fast_plant = pinadapt.Plant(robot, compiled=True, **options)
    slow_plant = pinadapt.Plant(robot, compiled=False, **options)
    assert fast_plant.compiled and not slow_plant.compiled
    inertia = np.diag(robot.mass_matrix(robot.q0))  # torques each joint can take
    for a in rng.standard_normal((300, robot.nv)):
        tau = inertia * (a - 20.0 * slow_plant.dq)
        fast_plant.advance(tau, 1e-3)
        slow_plant.advance(tau, 1e-3)
    np.testing.assert_allclose(fast_plant.q, slow_plant.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast_plant.dq, slow_plant.dq, rtol=0, atol=1e-12)


class CountingPeriod:
    """A compiled period that counts the calls of each method and passes them on."""

    def __init__(self, period):
        self.period, self.calls = period, {}

    def __getattr__(self, name):
        method = getattr(self.period, name)

        def counted(*args, **kwargs):
            self.calls[name] = self.calls.get(name, 0) + 1
            return method(*args, **kwargs)

        return counted if callable(method) else method


def test_a_checked_step_of_float_arrays_is_one_compiled_call_and_lists_are_converted(ur5, rng):
    """The checked step hands float arrays to one C++ call that checks and runs them;
    lists go through the Python checks, then one unchecked C++ call: the same torque.
    """
    fast, slow = pair(ur5, "exponential", K=10.0, Lambda=5.0)
    counting = CountingPeriod(fast._period)
    fast._period = counting
    q, dq, _, _ = random_state(ur5, rng)
    q_des, dq_des, ddq_des = ur5.integrate(q, 0.01 * rng.standard_normal(6)), dq, 0 * dq
    tau = fast.step(q, dq, q_des, dq_des, ddq_des, 1e-3)
    assert counting.calls == {"step_checked": 1}
    np.testing.assert_allclose(tau, slow.step(q, dq, q_des, dq_des, ddq_des, 1e-3), atol=1e-12)
    as_lists = [x.tolist() for x in (q, dq, q_des, dq_des, ddq_des)]
    tau = fast.step(*as_lists, 1e-3)
    assert counting.calls == {"step_checked": 2, "step": 1}
    np.testing.assert_allclose(tau, slow.step(*as_lists, 1e-3), atol=1e-12)
    np.testing.assert_allclose(fast.estimator.estimate, slow.estimator.estimate, atol=1e-13)


#: Robust modifiers over the compiled laws, sized to act within a few periods: a fast leak,
#: a dead zone about the states' RMS sigma, boxes of 1e-4 extents.
MODIFIED = [
    "leak:base=exponential:rate=50",
    "leak:base=slotine-li:rate=50",
    "dead-zone:base=exponential:width=0.5",
    "projection:base=exponential:bound=1e-4",
    "projection:base=slotine-li:bound=1e-4",
    "leak:base=projection:bound=1e-4:rate=50",
]


@pytest.mark.parametrize("law", MODIFIED)
def test_the_robust_modifiers_run_compiled_as_in_python(robot, law, rng):
    """The modifier changes the estimates (against its base law alone) and the compiled
    period follows the Python one: torques to 1e-12 N m, estimates to 1e-13, over 20
    periods of jittering dt from each of 10 random states; a projection keeps its box."""
    nv = robot.nv
    fast, slow = pair(robot, law, K=10.0, Lambda=3.0)
    base = AdaptiveController(
        robot, "exponential" if "exponential" in law else "slotine-li", K=10.0, Lambda=3.0
    )
    apart = 0.0
    for _ in range(10):
        for ctrl in (fast, slow, base):
            ctrl.reset()
        q, dq, _, _ = random_state(robot, rng)
        q_des = robot.integrate(q, 0.1 * rng.standard_normal(nv))
        dq_des, ddq_des = 0.3 * rng.standard_normal((2, nv))
        for dt in rng.uniform(0.5e-3, 2e-3, 20):
            state = (q, 0.3 * dq, q_des, dq_des, ddq_des, dt)
            np.testing.assert_allclose(fast.step(*state), slow.step(*state), rtol=0, atol=1e-12)
            base.step(*state)
        estimate = slow.estimator.estimate
        np.testing.assert_allclose(fast.estimator.estimate, estimate, rtol=0, atol=1e-13)
        apart = max(apart, np.abs(estimate - base.estimator.estimate).max())
        for part in _projections(slow.estimator):
            assert np.all((part.lower <= part.estimate) & (part.estimate <= part.upper))
    assert apart > 1e-6  # the modifier acted
    assert fast.time == slow.time


def _projections(law):
    """The ProjectionLaw parts of a controller's estimator."""
    from pinadapt.laws.robust import Modifier, ProjectionLaw

    found = [law] if isinstance(law, ProjectionLaw) else []
    inner = [law.base] if isinstance(law, Modifier) else list(getattr(law, "laws", []))
    return found + [p for sub in inner for p in _projections(sub)]


def test_a_projection_freezes_what_would_overflow_as_in_python(ur5):
    """The exponential law that overflows (as in the test above), inside a box too wide to
    be reached: each overflowing entry is frozen instead, in both periods alike, and the
    run goes on past the period where the law alone stops."""
    from pinadapt.laws.robust import ProjectionLaw

    q, dq = ur5.q0, np.full(ur5.nv, 0.5)
    state = (q, dq, ur5.integrate(q, np.full(ur5.nv, 0.3)), dq, dq, 1e-3)
    alone = AdaptiveController(ur5, ExponentialLaw(scale=1e-3), K=20.0, Lambda=4.0)
    stop = 0  # the periods the law alone runs
    with pytest.raises(EstimatorOverflowError):
        for _ in range(10_000):
            alone.step_unchecked(*state)
            stop += 1
    runs = []
    for flag in (True, False):
        law = ProjectionLaw(base=ExponentialLaw(scale=1e-3), bound=1e300)
        ctrl = AdaptiveController(ur5, law, K=20.0, Lambda=4.0, compiled=flag)
        assert ctrl.compiled == flag
        torques = [ctrl.step_unchecked(*state) for _ in range(stop + 100)]
        runs.append((np.array(torques), np.array(ctrl.estimator.estimate)))
    (fast_tau, fast), (slow_tau, slow) = runs
    # the estimates reach 1e300: relative agreement, as in the test above
    np.testing.assert_allclose(fast_tau, slow_tau, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(fast, slow, rtol=1e-9, atol=1e-12)


def test_stacked_modifiers_and_a_projection_in_a_projection(ur5, rng):
    """A leak on the parameters and a projection on the friction run compiled as in Python;
    a projection nested in another one, or a modifier of a user's own, has no compiled
    form."""
    from pinadapt.laws.robust import LeakLaw, ProjectionLaw

    options = dict(K=10.0, Lambda=3.0, friction_law="projection:base=slotine-li:bound=1e-4")
    fast, slow = pair(ur5, "leak:base=exponential:rate=50", **options)
    q, dq, _, _ = random_state(ur5, rng)
    for dt in rng.uniform(0.5e-3, 2e-3, 30):
        state = (q, dq, ur5.integrate(q, np.full(ur5.nv, 0.1)), dq, dq, dt)
        np.testing.assert_allclose(fast.step(*state), slow.step(*state), rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.estimator.estimate, slow.estimator.estimate, atol=1e-13)
    # a leak over a coupled Gamma: G0^-1 is a full matrix
    p = ur5.n_parameters
    A = rng.standard_normal((p, p))
    coupled = LeakLaw(base=SlotineLiLaw(A @ A.T / p + np.eye(p)), rate=50.0)
    fast, slow = pair(ur5, coupled, K=10.0, Lambda=3.0, friction_law="slotine-li")
    for dt in rng.uniform(0.5e-3, 2e-3, 30):
        state = (q, dq, ur5.integrate(q, np.full(ur5.nv, 0.1)), dq, dq, dt)
        np.testing.assert_allclose(fast.step(*state), slow.step(*state), rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.estimator.estimate, slow.estimator.estimate, atol=1e-13)
    nested = ProjectionLaw(base=LeakLaw(base=ProjectionLaw(base="slotine-li")))

    class HalfLeak(LeakLaw):  # a user's own modifier: its change is not the leak's
        def modified(self, u, dt):
            return 0.5 * super().modified(u, dt)

    for law in (nested, HalfLeak()):
        assert not AdaptiveController(ur5, law, compiled=None).compiled
        with pytest.raises(CompiledUnavailableError, match="has no compiled form"):
            AdaptiveController(ur5, law, compiled=True)


def _frozen_for(periods: int, run, *controllers) -> None:
    """Freeze ``controllers`` (the Python period runs), ``run(periods)``, resume them."""
    for ctrl in controllers:
        ctrl.adapting = False
    run(periods)
    for ctrl in controllers:
        ctrl.adapting = True


def test_barrier_natural_keeps_its_parts_through_freeze_reset_and_pickle(ur5, rng):
    """The compiled period keeps each part's estimate (their sum is theta): frozen and
    resumed, its prior put back mid-run, pickled and loaded, it goes on as the Python
    controller does through the same sequence (torques to 1e-12 N m, each part's estimate
    to 1e-12 relative: measured 8e-14 after 85 periods)."""
    import pickle

    fast, slow = pair(ur5, "barrier-natural", K=10.0, Lambda=3.0)
    q, dq, _, _ = random_state(ur5, rng)
    q_des = ur5.integrate(q, np.full(ur5.nv, 0.1))

    def run(periods):
        for dt in rng.uniform(0.5e-3, 2e-3, periods):
            state = (q, dq, q_des, dq, dq, dt)
            np.testing.assert_allclose(fast.step(*state), slow.step(*state), rtol=0, atol=1e-12)

    def parts(ctrl):
        return [part.estimate for part in ctrl.estimator._parts]

    run(20)
    _frozen_for(5, run, fast, slow)
    run(20)
    moved = parts(slow)
    for ctrl in (fast, slow):
        ctrl.reset_estimate()
    for ours, theirs in zip(parts(fast), parts(slow), strict=True):
        np.testing.assert_array_equal(ours, theirs)
    run(20)
    fast = pickle.loads(pickle.dumps(fast))
    assert fast.compiled
    run(20)
    for ours, theirs, before in zip(parts(fast), parts(slow), moved, strict=True):
        np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-13)
        assert np.abs(theirs - before).max() > 1e-6  # each part moves
    np.testing.assert_allclose(
        fast.estimator.estimate, slow.estimator.estimate, rtol=1e-12, atol=1e-13
    )
    assert fast.time == pytest.approx(slow.time)


def test_a_barrier_step_beyond_double_precision_is_named_alike(two_link):
    """An input whose step leaves double precision stops both periods with the law and the
    body named: a period of 1e308 s makes dt u infinite (its parameters named too), one of
    1e300 s a finite dt u whose Newton step overflows."""
    q = two_link.q0
    state = (q, np.full(2, 0.5), two_link.integrate(q, np.full(2, 0.1)), np.zeros(2))
    why = "is not finite: the input u = Y' sigma left double precision"
    prior = AdaptiveController(two_link, "barrier", K=10.0, Lambda=3.0).estimator.estimate
    for dt, expected in (
        (1e308, f"barrier law: the step of body 0 (parameters 0..) {why}"),
        (1e300, f"barrier law: the step of body 0 {why}"),
    ):
        for flag in (True, False):
            ctrl = AdaptiveController(two_link, "barrier", K=10.0, Lambda=3.0, compiled=flag)
            with pytest.raises(pinadapt.SimulationError) as err:
                ctrl.step(*state, np.zeros(2), dt)
            assert err.value.reason == expected
            assert ctrl.time == 0.0  # the estimate and time are as before the period
            np.testing.assert_array_equal(ctrl.estimator.estimate, prior)


def test_modifiers_over_the_barrier_family_and_a_projection_beside_it(ur5, rng):
    """The modifiers that change u run over the barrier family as over the other laws, and
    a projection of the friction beside a barrier law on the parameters (its second trial
    leaves the barrier law's step alone): torques to 1e-12 N m, estimates to 1e-12."""
    cases = [
        ("leak:base=barrier-natural:rate=50", {}),
        ("dead-zone:base=barrier:width=0.5", {}),
        ("barrier", {"friction_law": "projection:base=slotine-li:bound=1e-4"}),
    ]
    for law, options in cases:
        fast, slow = pair(ur5, law, K=10.0, Lambda=3.0, **options)
        base = AdaptiveController(ur5, law.split("base=")[-1].split(":")[0], K=10.0, Lambda=3.0)
        q, dq, _, _ = random_state(ur5, rng)
        for dt in rng.uniform(0.5e-3, 2e-3, 20):
            state = (q, dq, ur5.integrate(q, np.full(ur5.nv, 0.1)), dq, dq, dt)
            np.testing.assert_allclose(fast.step(*state), slow.step(*state), rtol=0, atol=1e-12)
            base.step(*state)
        estimate = slow.estimator.estimate
        np.testing.assert_allclose(fast.estimator.estimate, estimate, rtol=1e-12, atol=1e-13)
        assert np.abs(estimate - base.estimator.estimate).max() > 1e-6  # the modifier acted


#: The composite law: the gradient gain (implicit step), least squares with forgetting, the
#: prediction term off (the tracking term alone), a tanh sign in the friction columns, a
#: stack with another friction law, and a leak over it.
COMPOSITE = [
    ("composite", {}),
    ("composite:least_squares=1:forgetting=0.5", {}),
    ("composite:prediction_gain=0", {}),
    ("composite:prediction_gain=5:bandwidth=50", {"sign_width": 0.05}),
    ("composite", {"friction_law": "slotine-li"}),
    ("leak:base=composite:rate=50", {}),
]


def _moving(robot, rng, periods):
    """A state that moves as a robot's does, and its desired motion, for ``periods``
    periods of jittering dt: (q, dq, q_des, dq_des, ddq_des, dt) each.
    """
    nv = robot.nv
    q, dq, _, _ = random_state(robot, rng)
    q_des = robot.integrate(q, 0.1 * rng.standard_normal(nv))
    for dt in rng.uniform(0.5e-3, 2e-3, periods):
        q = robot.integrate(q, dt * dq)
        dq = dq + 0.05 * rng.standard_normal(nv)
        yield q, dq, q_des, dq, -dq, dt


@pytest.mark.parametrize("law, options", COMPOSITE, ids=[f"{a}-{b}" for a, b in COMPOSITE])
def test_the_composite_law_and_its_filters_run_compiled_as_in_python(robot, law, options, rng):
    """40 periods from a moving state: the torques agree to 1e-12 N m (measured: at most
    6e-14), and so do what the filters and the law hold (W, tau_f, the prediction error
    tau_f - W theta, P, the estimate) to 1e-12 of their size; the prediction term acts
    (the estimate parts from the plain gradient law's by far more)."""
    fast, slow = pair(robot, law, K=10.0, Lambda=3.0, **options)
    gradient = AdaptiveController(robot, "slotine-li", K=10.0, Lambda=3.0, **options)
    for state in _moving(robot, rng, 40):
        np.testing.assert_allclose(fast.step(*state), slow.step(*state), rtol=0, atol=1e-12)
        gradient.step(*state)
    for ours, theirs in [
        (fast.prediction.W, slow.prediction.W),
        (fast.prediction.torque, slow.prediction.torque),
        (fast.estimator.estimate, slow.estimator.estimate),
        (fast.estimator.small_signal_gain(), slow.estimator.small_signal_gain()),
        *zip(_composite_errors(fast.estimator), _composite_errors(slow.estimator), strict=True),
    ]:
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12 * (1 + np.abs(theirs).max()))
    assert np.abs(slow.prediction.W).max() > 1.0  # the filters ran
    apart = np.abs(slow.estimator.estimate - gradient.estimator.estimate).max()
    assert apart > (1e-6 if "prediction_gain=0" not in law else -1)
    assert fast.time == slow.time


def test_a_composite_law_with_a_full_gain_matrix_runs_compiled_as_in_python(ur5, rng):
    """A full Gamma over all of theta (the gradient gain's implicit step through its
    products, not its diagonal): torques to 1e-12 N m, estimates to 1e-12 of their size."""
    from pinadapt.laws import CompositeLaw

    n = ur5.n_parameters + 2 * ur5.nv
    A = rng.standard_normal((n, n))
    gain = 0.1 * (A @ A.T / n + np.eye(n))
    fast, slow = pair(ur5, CompositeLaw(gamma=gain, units="si"), K=10.0, Lambda=3.0)
    prior = slow.estimator.estimate.copy()
    for state in _moving(ur5, rng, 40):
        np.testing.assert_allclose(fast.step(*state), slow.step(*state), rtol=0, atol=1e-12)
    theirs = slow.estimator.estimate
    np.testing.assert_allclose(
        fast.estimator.estimate, theirs, rtol=0, atol=1e-12 * np.abs(theirs).max()
    )
    assert np.abs(theirs - prior).max() > 1e-6  # it adapted


def _composite_errors(law) -> list[np.ndarray]:
    """The prediction errors of the CompositeLaw parts of ``law``."""
    if isinstance(law, StackedLaw):
        return [e for part in law.laws for e in _composite_errors(part)]
    if hasattr(law, "base"):
        return _composite_errors(law.base)
    return [law.prediction_error] if law.name == "composite" else []


def test_the_composite_filters_go_on_through_freeze_reset_and_pickle(ur5, rng):
    """Frozen (the Python period runs the filters) and resumed, its prior put back mid-run
    (the filters kept), reset (the filters at rest) and pickled, the compiled controller
    goes on as the Python one through the same sequence: torques to 1e-12 N m, the least-
    squares P and the filters to 1e-12 of their size."""
    import pickle

    law = "composite:least_squares=1:forgetting=0.5"
    fast, slow = pair(ur5, law, K=10.0, Lambda=3.0)
    motion = _moving(ur5, rng, 120)

    def run(periods):
        for _ in range(periods):
            state = next(motion)
            np.testing.assert_allclose(fast.step(*state), slow.step(*state), rtol=0, atol=1e-12)

    def same_state():
        for ours, theirs in [
            (fast.prediction.W, slow.prediction.W),
            (fast.prediction.torque, slow.prediction.torque),
            (fast.estimator.gain, slow.estimator.gain),
        ]:
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12 * np.abs(theirs).max())

    run(20)
    _frozen_for(5, run, fast, slow)
    run(20)
    same_state()
    P = slow.estimator.gain.copy()
    for ctrl in (fast, slow):
        ctrl.reset_estimate()
    np.testing.assert_array_equal(fast.estimator.gain, slow.estimator.gain)
    assert np.abs(P - slow.estimator.gain).max() > 1e-3 * np.abs(P).max()  # P had moved
    run(20)
    fast = pickle.loads(pickle.dumps(fast))
    assert fast.compiled
    run(20)
    same_state()
    for ctrl in (fast, slow):
        ctrl.reset()
    assert not fast.prediction.W.any() and not fast.prediction.torque.any()
    run(20)
    same_state()
    assert fast.time == pytest.approx(slow.time)


def test_the_composite_law_under_a_projection_runs_in_python(ur5):
    """Its P couples the entries, so a projection of it is not compiled (the controller says
    why) and the Python period runs it."""
    with pytest.raises(CompiledUnavailableError, match="no compiled form"):
        AdaptiveController(ur5, "projection:base=composite:bound=1e-4", compiled=True)


NATURAL = ["natural", "natural:rate=0", "dead-zone:base=natural:width=0.01"]


@pytest.mark.parametrize("law", NATURAL)
def test_the_natural_law_runs_compiled_as_in_python(robot, law, rng):
    """20 periods of jittering dt from each of 10 random states: the torques agree to 1e-13
    of their size (measured: at most 6e-15), the estimates and each body's J = F F' to
    1e-12 (measured: 1e-13; the two eigensolvers give F in other bases, the same J)."""
    nv = robot.nv
    fast, slow = pair(robot, law, K=10.0, Lambda=3.0)
    for _ in range(10):
        fast.reset()
        slow.reset()
        q, dq, _, _ = random_state(robot, rng)
        q_des = robot.integrate(q, 0.1 * rng.standard_normal(nv))
        dq_des, ddq_des = 0.3 * rng.standard_normal((2, nv))
        for dt in rng.uniform(0.5e-3, 2e-3, 20):
            state = (q, 0.3 * dq, q_des, dq_des, ddq_des, dt)
            expected = slow.step(*state)
            np.testing.assert_allclose(
                fast.step(*state), expected, rtol=0, atol=1e-13 * (1 + np.abs(expected).max())
            )
    ours, theirs = _natural(fast.estimator), _natural(slow.estimator)
    np.testing.assert_allclose(ours.estimate, theirs.estimate, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(_J(ours), _J(theirs), rtol=1e-12, atol=1e-13)
    assert np.abs(theirs.estimate - theirs._initial).max() > 1e-3  # the estimate moved
    assert fast.time == slow.time


def _natural(law):
    """The NaturalLaw of a controller's estimator (under a modifier, the base)."""
    return law.base if hasattr(law, "base") else law


def _J(law) -> np.ndarray:
    """Each body's J = F F' of a natural law, (nb, 4, 4)."""
    return law._factor @ np.swapaxes(law._factor, -1, -2)


def test_the_natural_law_keeps_its_factors_through_freeze_reset_and_pickle(ur5, rng):
    """Frozen and resumed, its prior put back mid-run, pickled and loaded, the compiled
    natural law goes on as the Python one: torques to 1e-13 of their size, J to 1e-12."""
    import pickle

    fast, slow = pair(ur5, "natural", K=10.0, Lambda=3.0)
    q, dq, _, _ = random_state(ur5, rng)
    q_des = ur5.integrate(q, np.full(ur5.nv, 0.1))

    def run(periods):
        for dt in rng.uniform(0.5e-3, 2e-3, periods):
            state = (q, dq, q_des, dq, dq, dt)
            expected = slow.step(*state)
            tolerance = 1e-13 * (1 + np.abs(expected).max())
            np.testing.assert_allclose(fast.step(*state), expected, rtol=0, atol=tolerance)

    run(20)
    _frozen_for(5, run, fast, slow)
    run(20)
    moved = _J(slow.estimator).copy()
    for ctrl in (fast, slow):
        ctrl.reset_estimate()
    np.testing.assert_allclose(_J(fast.estimator), _J(slow.estimator), rtol=1e-15, atol=1e-15)
    run(20)
    fast = pickle.loads(pickle.dumps(fast))
    assert fast.compiled
    run(20)
    np.testing.assert_allclose(_J(fast.estimator), _J(slow.estimator), rtol=1e-12, atol=1e-13)
    assert np.abs(_J(slow.estimator) - moved).max() > 1e-6
    np.testing.assert_allclose(
        fast.estimator.estimate, slow.estimator.estimate, rtol=1e-12, atol=1e-13
    )


def test_a_natural_step_beyond_double_precision_is_named_alike(two_link):
    """A period of 1e308 s makes a body's exponent overflow: both periods stop naming the
    law, the body and its parameters, the estimate and time as before the period."""
    prior = AdaptiveController(two_link, "natural", K=10.0, Lambda=3.0).estimator.estimate
    for flag in (True, False):
        ctrl = AdaptiveController(two_link, "natural", K=10.0, Lambda=3.0, compiled=flag)
        with pytest.raises(pinadapt.SimulationError) as caught:
            ctrl.step(two_link.q0 + 0.1, np.ones(2), two_link.q0, np.zeros(2), np.zeros(2), 1e308)
        assert caught.value.reason == (
            "natural law: the step of body 0 (parameters 0..) is not finite: the input "
            "u = Y' sigma left double precision"
        )
        assert ctrl.time == 0.0
        np.testing.assert_array_equal(ctrl.estimator.estimate, prior)
