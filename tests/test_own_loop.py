"""The controller in someone else's loop: its state saved and restored, frozen and reset,
a torque limit without windup, a guard against measurements that cannot be right."""

import contextlib
import warnings

import numpy as np
import pytest

import pinadapt
import pinadapt.errors
from pinadapt.compiled import load
from pinadapt.controller import AdaptiveController
from pinadapt.controller.safety import MeasurementGuard
from pinadapt.errors import MeasurementError, MeasurementWarning

COMPILED = [False] + ([True] if load() is not None else [])


def _quiet():
    """A block that must not warn."""
    stack = contextlib.ExitStack()
    stack.enter_context(warnings.catch_warnings())
    warnings.simplefilter("error")
    return stack


def inputs(robot, k, rng=None):
    """The state and desired motion of period k of a slow sine on every joint."""
    t = 1e-3 * k
    x = 0.3 * np.sin(2 * np.pi * 0.5 * t + np.arange(robot.nv))
    dx = 0.3 * 2 * np.pi * 0.5 * np.cos(2 * np.pi * 0.5 * t + np.arange(robot.nv))
    q_des = robot.integrate(robot.q0, x)
    q = robot.integrate(q_des, 0.01 * np.cos(3 * t + np.arange(robot.nv)))
    return q, dx + 0.05 * np.sin(5 * t), q_des, dx, -x


def run(controller, robot, start, stop):
    return np.array([controller.step(*inputs(robot, k), 1e-3) for k in range(start, stop)])


# Laws with each kind of state (the exponential law's integrals, the barrier parts, the
# composite law's filters), on both periods.
RESTORED = [
    (law, c)
    for law in ("exponential", "slotine-li", "composite", "natural", "barrier-natural")
    for c in COMPILED
]


@pytest.mark.parametrize(
    "law, compiled", RESTORED, ids=[f"{law}-{'compiled' if c else 'python'}" for law, c in RESTORED]
)
def test_a_restored_controller_gives_the_same_torques(ur5, tmp_path, law, compiled):
    original = AdaptiveController(ur5, law, compiled=compiled)
    run(original, ur5, 0, 300)
    original.save(tmp_path / "state.npz")
    restored = AdaptiveController.load(tmp_path / "state.npz", pinadapt.load_robot("ur5"))
    assert restored.compiled == original.compiled
    assert restored.time == pytest.approx(original.time, abs=1e-15)
    np.testing.assert_array_equal(restored.parameter_estimate, original.parameter_estimate)
    went_on = run(original, ur5, 300, 500)
    again = run(restored, ur5, 300, 500)
    np.testing.assert_allclose(again, went_on, rtol=0, atol=1e-12 * np.abs(went_on).max())
    assert np.abs(went_on).max() > 1.0


def test_a_state_is_refused_for_another_robot_by_name(ur5, tmp_path, two_link):
    controller = AdaptiveController(ur5, "slotine-li", compiled=False)
    controller.save(tmp_path / "state.npz")
    with pytest.raises(pinadapt.InputError, match=r"saved for 'ur5' with other joints"):
        AdaptiveController.load(tmp_path / "state.npz", two_link)
    ur10 = pinadapt.load_robot("ur10")
    with pytest.raises(
        pinadapt.InputError,
        match=r"other kinematics \(joint placements and axes\) than 'ur10': the digests differ$",
    ):
        AdaptiveController.load(tmp_path / "state.npz", ur10)
    (tmp_path / "other.npz").write_bytes(b"not a state")
    with pytest.raises(pinadapt.InputError, match="not a pinadapt controller state"):
        AdaptiveController.load(tmp_path / "other.npz", ur5)
    with pytest.raises(pinadapt.InputError, match=r"\.npz"):
        controller.save(tmp_path / "state.pkl")


@pytest.mark.parametrize("compiled", COMPILED, ids=lambda c: "compiled" if c else "python")
def test_frozen_adaptation_holds_the_estimate_and_resumes(ur5, compiled):
    controller = AdaptiveController(ur5, "exponential", compiled=compiled)
    reference = AdaptiveController(ur5, "exponential", compiled=False)
    run(controller, ur5, 0, 200)
    run(reference, ur5, 0, 200)
    controller.adapting = False
    held = controller.parameter_estimate.copy()
    frozen = run(controller, ur5, 200, 300)
    np.testing.assert_array_equal(controller.parameter_estimate, held)
    # While frozen, the torque is the held estimate's: a 'none' law from that estimate.
    fixed = AdaptiveController(
        ur5,
        "none",
        initial_parameters=held,
        initial_friction=controller.friction_estimate,
        compiled=False,
    )
    np.testing.assert_allclose(frozen, run(fixed, ur5, 200, 300), atol=1e-12)
    assert controller.time == pytest.approx(0.3)
    controller.adapting = True
    run(controller, ur5, 300, 350)
    assert not np.array_equal(controller.parameter_estimate, held)
    assert controller.time == pytest.approx(0.35)


@pytest.mark.parametrize("compiled", COMPILED, ids=lambda c: "compiled" if c else "python")
def test_reset_estimate_returns_to_the_prior_mid_run(ur5, compiled):
    controller = AdaptiveController(ur5, "exponential", compiled=compiled)
    fresh = AdaptiveController(ur5, "exponential", compiled=compiled)
    prior = controller.parameter_estimate.copy()
    run(controller, ur5, 0, 200)
    assert not np.array_equal(controller.parameter_estimate, prior)
    controller.reset_estimate()
    np.testing.assert_array_equal(controller.parameter_estimate, prior)
    assert controller.time == pytest.approx(0.2)  # time goes on
    # From the prior, the next periods are those of a fresh controller at the same states.
    np.testing.assert_allclose(
        run(controller, ur5, 200, 260), run(fresh, ur5, 200, 260), atol=1e-12
    )


def test_a_torque_limit_clips_and_does_not_wind_up(ur5):
    prior = ur5.parameters()
    free = AdaptiveController(ur5, "slotine-li", compiled=False)
    free_taus = run(free, ur5, 0, 200)
    # Below what every joint needs in every period: all clipped, so nothing adapts at all.
    tiny = np.full(ur5.nv, 1e-6)
    stuck = AdaptiveController(ur5, "slotine-li", torque_limit=tiny)
    assert not stuck.compiled
    taus = run(stuck, ur5, 0, 200)
    held = run(AdaptiveController(ur5, "none", compiled=False), ur5, 0, 200)  # its torques
    np.testing.assert_array_equal(taus, np.clip(held, -tiny, tiny))  # each sign kept
    assert np.any(taus < 0) and np.any(taus > 0)
    np.testing.assert_array_equal(stuck.parameter_estimate, prior)
    # A torque exactly at the limit is not clipped: it adapts as without a limit.
    exact = AdaptiveController(ur5, "slotine-li", torque_limit=np.abs(free_taus[0]))
    np.testing.assert_array_equal(run(exact, ur5, 0, 1), free_taus[:1])
    again = AdaptiveController(ur5, "slotine-li", compiled=False)
    run(again, ur5, 0, 1)
    np.testing.assert_array_equal(exact.parameter_estimate, again.parameter_estimate)
    assert not np.array_equal(exact.parameter_estimate, prior)
    # Where only some joints are clipped, the others adapt: the estimate moves, less far.
    some = AdaptiveController(ur5, "slotine-li", torque_limit=np.full(ur5.nv, 5.0))
    taus = run(some, ur5, 0, 200)
    assert np.all(np.abs(taus) <= 5.0) and np.any(np.abs(free_taus) > 5.0)
    moved = np.linalg.norm(some.parameter_estimate - prior)
    assert 0 < moved < np.linalg.norm(free.parameter_estimate - prior)
    with pytest.raises(pinadapt.errors.CompiledUnavailableError, match="torque limit"):
        AdaptiveController(ur5, "slotine-li", torque_limit="urdf", compiled=True)
    urdf = AdaptiveController(ur5, "slotine-li", torque_limit="urdf")
    np.testing.assert_array_equal(urdf._limit, ur5.effort_limit)
    for bad in (0.0, -1.0, "max"):
        with pytest.raises(pinadapt.InputError, match="torque_limit"):
            AdaptiveController(ur5, "slotine-li", torque_limit=bad)
    with pytest.raises(
        pinadapt.InputError, match=r"^torque_limit must have shape \(6,\), got \(3,\)$"
    ):
        AdaptiveController(ur5, "slotine-li", torque_limit=[1.0, 2.0, 3.0])


def test_the_urdf_torque_limit_takes_a_zero_effort_as_unlimited(two_link):
    """A URDF effort of 0 (no limit given) is no limit; a small one (0.5 N m) is kept."""
    model = two_link.model.copy()
    model.effortLimit[:] = [0.5, 0.0]
    robot = pinadapt.Robot("two_link", model, two_link.files, two_link.q0)
    ctrl = AdaptiveController(robot, "slotine-li", torque_limit="urdf")
    np.testing.assert_array_equal(ctrl._limit, [0.5, np.inf])
    tau = ctrl.step(
        robot.q0,
        np.zeros(2),
        robot.integrate(robot.q0, np.full(2, 0.5)),
        np.zeros(2),
        np.zeros(2),
        1e-3,
    )
    assert abs(tau[0]) == 0.5 and abs(tau[1]) > 0.5  # clipped, and not


@pytest.mark.parametrize("policy", ["hold", "damp", "raise"])
def test_the_guard_answers_bad_measurements_and_keeps_the_estimate(ur5, policy):
    guard = MeasurementGuard(dt=1e-3, max_jump=0.05, policy=policy)
    controller = AdaptiveController(ur5, "exponential", guard=guard)
    run(controller, ur5, 0, 50)
    last = controller.step(*inputs(ur5, 50), 1e-3)
    estimate = controller.parameter_estimate.copy()
    q, dq, q_des, dq_des, ddq_des = inputs(ur5, 51)
    jumped = ur5.integrate(q, np.full(ur5.nv, 0.2))
    first = True  # the first refusal warns, the next ones (before the 1000th) do not
    bad_dq = dq.copy()
    bad_dq[2] = np.nan
    for case in (
        (q, dq, q_des, dq_des, ddq_des, 0.0),  # a period that is not positive
        (q, dq, q_des, dq_des, ddq_des, 5e-3),  # 5x the nominal
        (q, bad_dq, q_des, dq_des, ddq_des, 1e-3),  # a NaN velocity
        (jumped, dq, q_des, dq_des, ddq_des, 1e-3),  # a jump of 0.2 rad
    ):
        if policy == "raise":
            with pytest.raises(MeasurementError, match="measurement refused"):
                controller.step(*case)
            continue
        with pytest.warns(MeasurementWarning) if case is not None and first else _quiet():
            tau = controller.step(*case)
        first = False
        if policy == "hold":
            np.testing.assert_array_equal(tau, last)
        else:
            damped = -np.diag(controller.K) * np.where(np.isfinite(case[1]), case[1], 0.0)
            np.testing.assert_allclose(tau, damped)
        np.testing.assert_array_equal(controller.parameter_estimate, estimate)
    # After the jump, the first good sample jumps back: refused too; the next one runs,
    # from where the estimate was.
    if policy == "raise":
        with pytest.raises(MeasurementError, match="jumped"):
            controller.step(q, dq, q_des, dq_des, ddq_des, 1e-3)
    else:
        controller.step(q, dq, q_des, dq_des, ddq_des, 1e-3)
        np.testing.assert_array_equal(controller.parameter_estimate, estimate)
    tau = controller.step(*inputs(ur5, 52), 1e-3)
    assert np.isfinite(tau).all()
    assert not np.array_equal(controller.parameter_estimate, estimate)
    for bad, message in (
        (dict(dt=0.0), "guard dt must be a positive number, got 0.0"),
        (dict(dt=1e-3, dt_tolerance=-1), "guard dt_tolerance must be a positive number, got -1"),
        (
            dict(dt=1e-3, policy="ignore"),
            "guard policy must be one of ('hold', 'damp', 'raise'), got 'ignore'",
        ),  # fmt: skip
        (dict(dt=1e-3, max_jump=0.0), "guard max_jump must be > 0, got 0.0"),
    ):
        with pytest.raises(pinadapt.InputError) as caught:
            MeasurementGuard(**bad)
        assert str(caught.value) == message


def test_the_guard_refuses_beyond_its_bounds_and_accepts_them_exactly():
    """A period exactly at the tolerance and a jump exactly at max_jump pass; a period that
    is not a positive number is named as such (not as one too far from dt)."""
    guard = MeasurementGuard(dt=1.0, dt_tolerance=0.5, max_jump=0.5)
    q = np.zeros(2)
    assert guard.problem(q, q, 1.5, None) is None and guard.problem(q, q, 0.5, None) is None
    assert guard.problem(q, q, 1.5000001, None) == "dt = 1.5 s is more than 50% from 1 s"
    for dt in (0.0, -1.0, np.inf, np.nan):
        assert guard.problem(q, q, dt, None) == f"dt = {dt!r} s is not a positive period"
    assert guard.problem(np.array([0.5, -0.5]), q, 1.0, q) is None
    jumped = guard.problem(np.array([0.5, -0.50001]), q, 1.0, q)
    assert jumped == "q jumped by 0.5 (more than 0.5) since the last period"
    assert guard.problem(np.zeros(0), np.zeros(0), 1.0, np.zeros(0)) is None  # no joint


def test_the_guard_judges_a_jump_from_the_last_finite_q_and_warns_once_per_1000():
    """On a robot with (cos, sin) joints (nq != nv): a NaN q or one with a missing entry
    (None) is refused, a q of another shape raises, and neither is remembered: a jump after
    it is judged from the last finite q; a dq with a missing entry is damped as 0. The
    warning names the count, at the caller's line, at the 1st, 1001st, ... refusal."""
    robot = pinadapt.load_robot("double_pendulum_continuous")
    assert robot.nq != robot.nv
    guard = MeasurementGuard(dt=1e-3, max_jump=0.05, policy="damp")
    controller = AdaptiveController(robot, "exponential", guard=guard)
    q, dq, q_des, dq_des, ddq_des = inputs(robot, 0)
    jumped = robot.integrate(q, np.full(robot.nv, 0.2))
    damped = -np.diag(controller.K) * dq
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for bad in (np.full(robot.nq, np.nan), q[:-1], [None] + q[1:].tolist()):
            controller.step(q, dq, q_des, dq_des, ddq_des, 1e-3)  # (a jump back: refused)
            assert not np.allclose(controller.step(q, dq, q_des, dq_des, ddq_des, 1e-3), damped)
            if len(bad) == robot.nq:
                np.testing.assert_allclose(
                    controller.step(bad, dq, q_des, dq_des, ddq_des, 1e-3), damped
                )
            else:  # not a measurement: the step refuses it
                with pytest.raises(pinadapt.InputError, match="q must have shape"):
                    controller.step(bad, dq, q_des, dq_des, ddq_des, 1e-3)
            tau = controller.step(jumped, dq, q_des, dq_des, ddq_des, 1e-3)  # from q: refused
            np.testing.assert_allclose(tau, damped)
        tau = controller.step(jumped, [None, dq[1]], q_des, dq_des, ddq_des, 1e-3)
        np.testing.assert_allclose(tau, -np.diag(controller.K) * [0.0, dq[1]])
        # step_unchecked is guarded too: a good measurement runs, a bad one is refused
        controller.step(q, dq, q_des, dq_des, ddq_des, 1e-3)  # (from jumped: refused)
        tau = controller.step_unchecked(q, dq, q_des, dq_des, ddq_des, 1e-3)
        assert not np.allclose(tau, damped)
        np.testing.assert_allclose(
            controller.step_unchecked(jumped, dq, q_des, dq_des, ddq_des, 1e-3), damped
        )
    assert len(caught) == 1
    holding = AdaptiveController(
        robot, "exponential", guard=MeasurementGuard(dt=1e-3, max_jump=0.05, policy="hold")
    )
    last = holding.step_unchecked(q, dq, q_des, dq_des, ddq_des, 1e-3)
    with pytest.warns(MeasurementWarning):
        held = holding.step_unchecked(jumped, dq, q_des, dq_des, ddq_des, 1e-3)
    np.testing.assert_array_equal(held, last)  # the last torque of step_unchecked, held

    counting = AdaptiveController(robot, "exponential", guard=guard)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(1001):
            counting.step(q, [np.nan, 0.0], q_des, dq_des, ddq_des, 1e-3)
    assert [issubclass(w.category, MeasurementWarning) for w in caught] == [True, True]
    assert (
        "measurement refused (the measured q or dq is not finite); the controller answers "
        "with damp (1 refused so far)" in str(caught[0].message)
    )
    assert "(1001 refused so far)" in str(caught[1].message)
    if "mutmut" not in caught[0].filename:  # mutmut's trampolines add frames to the stack
        assert caught[0].filename == __file__ == caught[1].filename


def test_a_streamed_log_reads_back_and_survives_a_stop(tmp_path, ur5):
    from pinadapt.logs import LogWriter, read_log

    path = tmp_path / "loop.csv"
    rows = []
    with LogWriter(path, ur5, desired=True, flush_rows=64) as log:
        for k in range(150):
            q, dq, q_des, dq_des, _ = inputs(ur5, k)
            tau = np.sin(k + np.arange(6))
            log.add(1e-3 * k, q, dq, tau, q_des, dq_des)
            rows.append((q, dq, tau))
            if k == 100:  # on disk: the header and the rows of the flushes so far
                assert log.rows_written == 64 and read_log(path).samples == 64
    back = read_log(path)
    assert back.joints == tuple(ur5.joint_names) and back.samples == 150
    np.testing.assert_array_equal(back.q, np.array([r[0] for r in rows]))
    np.testing.assert_array_equal(back.tau, np.array([r[2] for r in rows]))
    np.testing.assert_array_equal(back.desired["q_des"][5], inputs(ur5, 5)[2])
    # A log cut short inside its last line (the process killed as it wrote): that line
    # is left out, with a warning; the rows before it are whole.
    text = path.read_text()
    path.write_text(text[: len(text) - 40])
    with pytest.warns(pinadapt.logs.LogWarning, match="cut short"):
        cut = read_log(path)
    assert cut.samples == 149
    with pytest.raises(pinadapt.InputError, match="csv"):
        LogWriter(tmp_path / "loop.npz", ur5)
    with pytest.raises(pinadapt.InputError, match="q_des"):
        with LogWriter(tmp_path / "other.csv", ur5, desired=True) as other:
            other.add(0.0, *inputs(ur5, 0)[:2], np.zeros(6))


@pytest.mark.parametrize("name, seconds", [("ur5", 8.0), ("panda", 5.0)])
def test_run_log_identify_run_again_tracks_better(tmp_path, name, seconds):
    """The chain a lab runs: a controller on a wrong model (every link 50 % lighter than
    the robot) runs, logs, is identified from its log, and runs again on the identified
    URDF, against the same true robot: its error falls."""
    from pinadapt.cli import main
    from pinadapt.sim import simulate
    from pinadapt.studies.scenario import Scenario, build_scenario

    args = ["--duration", str(seconds), "--payload-mass", "0", "--mass-scale", "1.5"]
    log = tmp_path / "run.csv"
    assert main(["run", "--robot", name, "--law", "none", *args, "--log", str(log)]) == 0
    out = tmp_path / "ident"
    assert main(["identify", "--robot", name, "--log", str(log), "--out", str(out)]) == 0
    robot = pinadapt.load_robot(name)
    scenario = Scenario(duration=seconds, payload_mass=0.0, mass_scale=1.5)
    parts = build_scenario(robot, scenario)
    first = pinadapt.read_log(log)
    identified = pinadapt.load_robot(out / "identified.urdf")
    friction = np.concatenate((identified.damping, identified.coulomb_friction))
    controller = AdaptiveController(
        identified, "none", K=parts.K, Lambda=parts.Lambda, initial_friction=friction
    )
    second = simulate(parts.plant, controller, parts.trajectory, seconds, scenario.dt)
    before = np.sqrt(np.mean((first.desired["q_des"] - first.q) ** 2))
    after = np.sqrt(np.mean(second.error**2))
    assert after < 0.2 * before, (before, after)


def own_units(robot, law, compiled, **options):
    """A controller whose law runs in the parameters' own units (a scaling), as the
    scenario's designed ones do."""
    from pinadapt.laws import AdaptationScaling

    probe = AdaptiveController(robot, law, compiled=False)
    scales = np.concatenate((probe.regressor.parameter_scales(), robot.friction_scales()))
    scaling = AdaptationScaling(scales, reference=50.0)
    return AdaptiveController(robot, law, compiled=compiled, scaling=scaling, **options)


@pytest.mark.parametrize("compiled", COMPILED, ids=lambda c: "compiled" if c else "python")
def test_reset_estimate_keeps_the_own_unit_gains(ur5, compiled):
    controller, fresh = (
        own_units(ur5, "exponential", compiled),
        own_units(ur5, "exponential", compiled),
    )
    plain = AdaptiveController(ur5, "exponential", compiled=compiled)  # SI gains
    run(controller, ur5, 0, 100)
    controller.reset_estimate()
    went_on = run(controller, ur5, 100, 160)
    np.testing.assert_allclose(went_on, run(fresh, ur5, 100, 160), atol=1e-12)
    assert np.abs(went_on - run(plain, ur5, 100, 160)).max() > 1e-6  # the units matter


@pytest.mark.skipif(load() is None, reason="no compiled period")
@pytest.mark.parametrize("extension", ["there", "gone"])
@pytest.mark.parametrize("friction_law", [None, "slotine-li"], ids=["one law", "stacked"])
def test_a_pickled_compiled_controller_goes_on_as_the_original(
    ur5, monkeypatch, extension, friction_law
):
    """Mid-run, in own units, one law over theta or a law on the parameters and another on
    the friction: the copy's compiled period starts from the original's state (its gains
    those of the law's reset in the same units); where the extension is gone at load, the
    copy goes on in Python from the same state and time."""
    import pickle

    from pinadapt import compiled as compiled_module

    original = own_units(ur5, "exponential", True, friction_law=friction_law)
    python = own_units(ur5, "exponential", False, friction_law=friction_law)
    np.testing.assert_allclose(run(original, ur5, 0, 200), run(python, ur5, 0, 200), atol=1e-11)
    payload = pickle.dumps(original)
    if extension == "gone":
        monkeypatch.setattr(compiled_module, "load", lambda: None)
    copy = pickle.loads(payload)
    assert copy.compiled == (extension == "there")
    assert copy.time == original.time == pytest.approx(0.2)
    went_on = run(copy, ur5, 200, 300)
    np.testing.assert_allclose(went_on, run(original, ur5, 200, 300), atol=1e-11)
    np.testing.assert_allclose(went_on, run(python, ur5, 200, 300), atol=1e-11)
    np.testing.assert_allclose(copy.estimator.estimate, python.estimator.estimate, atol=1e-12)
    assert copy.time == pytest.approx(0.3)


def test_a_state_without_the_compiled_time_loads_on_the_python_period(ur5):
    """As a controller pickled before the compiled period kept its time: it goes on in
    Python from its state."""
    original = AdaptiveController(ur5, "exponential", compiled=False)
    run(original, ur5, 0, 50)
    import pickle

    state = pickle.loads(pickle.dumps(original.__getstate__()))  # its own copy
    del state["_compiled_time"]
    copy = AdaptiveController.__new__(AdaptiveController)
    copy.__setstate__(state)
    assert not copy.compiled and copy.time == pytest.approx(0.05)
    np.testing.assert_array_equal(run(copy, ur5, 50, 60), run(original, ur5, 50, 60))


def test_a_state_saved_with_the_filters_under_their_old_name_loads(ur5):
    """As a composite controller pickled when its filters were ``prediction`` (before they
    could run compiled): it goes on with them, as the original does."""
    import pickle

    original = AdaptiveController(ur5, "composite", compiled=False)
    run(original, ur5, 0, 50)
    state = pickle.loads(pickle.dumps(original.__getstate__()))
    state["prediction"] = state.pop("_prediction")
    copy = AdaptiveController.__new__(AdaptiveController)
    copy.__setstate__(state)
    np.testing.assert_array_equal(copy.prediction.W, original.prediction.W)
    assert np.abs(copy.prediction.W).max() > 0.1  # the filters had run
    np.testing.assert_array_equal(run(copy, ur5, 50, 60), run(original, ur5, 50, 60))


def test_a_law_that_needs_a_design_keeps_every_option_given(ur5):
    """barrier-natural designs its scaling on the way in; the controller it returns has the
    gains, regressor, start, sign width, torque limit, guard and friction choice asked for."""
    regressor = pinadapt.SlotineLiRegressor(ur5.model, calls=3)
    prior = 1.1 * ur5.parameters()
    friction = np.full(2 * ur5.nv, 0.2)
    guard = MeasurementGuard(dt=1e-3, max_jump=0.05, policy="hold")
    limit = np.full(ur5.nv, 50.0)
    ctrl = AdaptiveController(
        ur5,
        "barrier-natural",
        K=7.0,
        Lambda=2.0,
        regressor=regressor,
        initial_parameters=prior,
        initial_friction=friction,
        sign_width=0.05,
        torque_limit=limit,
        guard=guard,
        adapt_friction=False,
    )
    assert ctrl.scaling is not None
    np.testing.assert_array_equal(ctrl.K, 7.0 * np.eye(ur5.nv))
    np.testing.assert_array_equal(ctrl.Lambda, 2.0 * np.eye(ur5.nv))
    assert ctrl.regressor is regressor and ctrl.guard is guard and ctrl.sign_width == 0.05
    np.testing.assert_array_equal(ctrl._limit, limit)
    np.testing.assert_allclose(ctrl.parameter_estimate, prior, rtol=1e-12, atol=1e-15)
    run(ctrl, ur5, 0, 20)
    np.testing.assert_array_equal(ctrl.friction_estimate, friction)  # not adapted


def test_a_state_file_says_what_it_holds_and_what_differs(tmp_path, two_link, write_urdf):
    """Its meta says the law and the time; loading names the difference: a format, the joint
    count, a joint's name, a joint's type, the kinematics, the parameter layout."""
    import json

    from pinadapt.controller.state import FORMAT

    controller = AdaptiveController(two_link, "slotine-li", compiled=False)
    run(controller, two_link, 0, 10)
    path = controller.save(tmp_path / "state.npz")
    with np.load(path) as data:
        meta = json.loads(str(data["meta"]))
    assert meta["law"] == controller.describe() and meta["time"] == pytest.approx(0.01)
    text = two_link.files.urdf.read_text()
    renamed = pinadapt.load_robot(write_urdf(text.replace('"joint2"', '"elbow"'), "renamed.urdf"))
    sliding = text.replace('<joint name="joint2" type="revolute">',
                           '<joint name="joint2" type="prismatic">')  # fmt: skip
    prismatic = pinadapt.load_robot(write_urdf(sliding, "prismatic.urdf"))
    model = two_link.model.copy()
    model.armature = np.full(2, 0.01)
    armed = pinadapt.Robot(two_link.name, model, two_link.files, two_link.q0)
    other = tmp_path / "other.npz"
    np.savez(other, meta=np.array(json.dumps({"format": "x"})), state=np.zeros(1, np.uint8))
    cases = [
        (other, two_link, f"{other}: format 'x', pinadapt reads {FORMAT!r}"),
        (path, pinadapt.load_robot("ur5"), "with other joints than 'ur5': 2 saved, 6 here"),
        (path, renamed, "with other joints than 'renamed': entry 1: 'joint2' saved, 'elbow' here"),
        (
            path,
            prismatic,
            "with other joint types than 'prismatic': entry 1: 'JointModelRX' "
            "saved, 'JointModelPX' here",
        ),  # fmt: skip
        (path, armed, "saved with another parameter layout than 'two_link''s: 20 saved, 22 here"),
    ]
    for saved, robot, message in cases:
        with pytest.raises(pinadapt.InputError) as caught:
            AdaptiveController.load(saved, robot)
        assert str(caught.value).endswith(message), str(caught.value)


def test_the_kinematics_digest_sees_every_joint_beyond_rounding(two_link):
    """The digest covers every joint's placement (the first one's too), to 12 decimals:
    a move of 1e-9 m is another robot, one of 3e-13 m (a URDF printed with other digits)
    is not; the joint types are the joints' own, the universe left out."""
    from pinadapt.controller.state import fingerprint

    names = list(two_link.dynamics_regressor.parameter_names())
    digest = fingerprint(two_link, names)["kinematics"]
    assert fingerprint(two_link, names)["joint_types"] == ["JointModelRX", "JointModelRX"]

    def moved(joint, by):
        model = two_link.model.copy()
        placement = model.jointPlacements[joint].copy()
        placement.translation = placement.translation + np.array([by, 0.0, 0.0])
        model.jointPlacements[joint] = placement
        robot = pinadapt.Robot(two_link.name, model, two_link.files, two_link.q0)
        return fingerprint(robot, names)["kinematics"]

    assert moved(1, 1e-9) != digest and moved(2, 1e-9) != digest
    assert moved(1, 3e-13) == digest and moved(2, 3e-13) == digest
