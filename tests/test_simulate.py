"""Closed-loop runs: the paper's case, UR5 with a payload, clean stops, files."""

import numpy as np
import pytest

import pinadapt
from pinadapt import InputError, SimulationError
from pinadapt.controller import AdaptiveController
from pinadapt.laws import ExponentialLaw
from pinadapt.sim import MeasurementNoise, Plant, simulate
from pinadapt.sim.result import DIAGNOSTICS, SERIES, Result
from pinadapt.sim.trajectory import cubic
from pinadapt.studies import paper
from pinadapt.studies.paper import build_paper_case, simulate_paper_case
from pinadapt.studies.scenario import Scenario, simulate_scenario


@pytest.fixture(scope="module")
def paper_runs():
    return {law: simulate_paper_case(law) for law in ("exponential", "slotine-li", "none")}


def test_paper_run_has_3001_samples_and_completes(paper_runs):
    for law in ("exponential", "slotine-li"):
        result = paper_runs[law]
        assert result.completed and result.status == "completed"
        assert result.t.shape == (3001,) and result.t[-1] == pytest.approx(3.0)
        assert result.tau.shape == (3001, 2) and result.parameter_estimate.shape == (3001, 6)
        np.testing.assert_allclose(result.q_des[-1], [2.5, 2.5])


def test_both_laws_track_the_paper_trajectory_better_than_no_adaptation(paper_runs):
    # Measured (sum over joints of the sampled error norm): exponential 0.78, Slotine-Li
    # 0.58 of no adaptation's; the largest error 0.84 and 0.77 of its 3.8 mrad.
    def total(law):
        return sum(paper_runs[law].metrics()["error_norm_sampled"])

    def largest(law):
        return max(paper_runs[law].metrics()["max_abs_error"])

    assert total("exponential") < 0.85 * total("none")
    assert total("slotine-li") < 0.65 * total("none")
    for law in ("exponential", "slotine-li"):
        assert largest(law) < 0.9 * largest("none") < 0.0035  # rad, on a 2.5 rad move
        assert np.all(np.isfinite(paper_runs[law].tau))


def test_estimates_recorded_are_those_used(paper_runs, two_link):
    result = paper_runs["slotine-li"]
    np.testing.assert_allclose(result.parameter_estimate[0], paper.six_parameters(**paper.TABLE1))
    np.testing.assert_array_equal(result.friction_estimate[0], np.zeros(4))
    assert np.any(result.parameter_estimate[-1] != result.parameter_estimate[0])
    # Sample k's torque is the one a controller holding sample k's estimates computes from
    # sample k's state (not the estimates of the period before or after).
    _, _, trajectory = build_paper_case("slotine-li")
    ddq_des = trajectory.sample(result.t)[2]
    for k in (1, 700, 1500, 2999):
        fixed = AdaptiveController(
            two_link,
            "none",
            K=paper.PaperProtocol().K,
            Lambda=paper.PaperProtocol().Lambda,
            regressor=paper.TwoLinkPaperRegressor(),
            initial_parameters=result.parameter_estimate[k],
            initial_friction=result.friction_estimate[k],
        )
        state = (result.q[k], result.dq[k], result.q_des[k], result.dq_des[k], ddq_des[k])
        tau = fixed.step(*state, 1e-3)
        np.testing.assert_allclose(tau, result.tau[k], rtol=0, atol=1e-9)
        step = np.abs(np.diff(result.parameter_estimate[k - 1 : k + 2], axis=0)).max()
        assert step > 0  # the estimates move there: a record a period off would differ


def test_exponential_friction_estimates_stay_below_half(paper_runs):
    """From beta_hat(0) = 0, (3.24) cannot exceed 0.5: the paper's Fig. 11 (Fc1 -> 5) cannot be."""
    assert paper_runs["exponential"].friction_estimate.max() <= 0.5


def test_adaptation_lowers_the_error_on_ur5_with_a_payload(ur5):
    scenario = Scenario(duration=2.0, payload_mass=4.0, payload_time=0.3, K_bandwidth=40.0)
    results, settings = simulate_scenario(ur5, ["exponential", "slotine-li", "none"], scenario)
    total = {law: sum(r.metrics()["error_norm_sampled"]) for law, r in results.items()}
    assert settings["payload_link"] == "wrist_3_link"
    assert all(r.completed for r in results.values())
    assert total["exponential"] < 0.8 * total["none"]
    assert total["slotine-li"] < 0.8 * total["none"]


def test_overflow_stops_cleanly_with_partial_results(two_link):
    plant, _, trajectory = build_paper_case("exponential")
    ctrl = AdaptiveController(
        two_link,
        ExponentialLaw(scale=1e-3),
        K=105,
        Lambda=110,
        regressor=paper.TwoLinkPaperRegressor(),
    )
    result = simulate(plant, ctrl, trajectory, 3.0, 1e-3)
    assert not result.completed
    assert "exponential law overflow for parameter 'pi" in result.message
    assert 0 < result.stopped_at < 3.0
    n = result.t.size
    assert 1 < n < 3001 and result.t[-1] < result.stopped_at
    for name in SERIES:
        assert getattr(result, name).shape[0] == n
        assert np.all(np.isfinite(getattr(result, name)))
    assert result.status.startswith("stopped at t = ")


def test_noise_is_seeded(two_link):
    def once(seed):
        plant, ctrl, traj = build_paper_case("slotine-li")
        return simulate(plant, ctrl, traj, 0.2, 1e-3, noise=MeasurementNoise(1e-3, 1e-2, seed))

    a, b, c = once(1), once(1), once(2)
    np.testing.assert_array_equal(a.tau, b.tau)
    assert np.abs(a.tau - c.tau).max() > 1e-3


def test_continuous_joint_robot_runs_closed_loop():
    robot = pinadapt.load_robot("double_pendulum_continuous")
    results, _ = simulate_scenario(
        robot,
        ["exponential", "none"],
        Scenario(duration=1.0, trajectory="quintic", amplitude=4.0),
    )
    result = results["exponential"]
    assert result.completed
    assert result.q.shape[1] == 4 and result.error.shape[1] == 2
    # the error of a (cos, sin) pair is an angle; adaptation lowers it
    worst = {law: np.abs(r.error).max() for law, r in results.items()}
    assert worst["exponential"] < 0.3 * worst["none"]  # measured 0.15


def test_result_round_trips_through_npz(paper_runs, tmp_path):
    result = paper_runs["exponential"]
    path = result.to_npz(tmp_path / "run.npz")
    again = Result.from_npz(path)
    for name in SERIES + DIAGNOSTICS:
        np.testing.assert_array_equal(getattr(again, name), getattr(result, name))
    assert again.info["parameter_names"] == list(paper.PARAMETER_NAMES)
    assert again.completed


def test_simulate_checks_its_arguments(two_link, ur5):
    plant, ctrl, traj = build_paper_case("exponential")
    with pytest.raises(InputError, match="whole number of periods"):
        simulate(plant, ctrl, traj, 0.0105, 1e-3)
    with pytest.raises(InputError, match=r"the plant has \(nq, nv\) = \(6, 6\)"):
        simulate(Plant(ur5), ctrl, traj, 1.0, 1e-3)
    with pytest.raises(InputError, match=r"the trajectory has"):
        simulate(plant, ctrl, cubic(np.zeros(3), np.ones(3), 1.0), 1.0, 1e-3)


@pytest.mark.parametrize("where", ["plant", "controller"])
@pytest.mark.parametrize("stop", ["divergence", "ctrl-c"])
def test_divergence_and_ctrl_c_keep_partial_results(monkeypatch, where, stop):
    """Stopping in period k (plant or controller) keeps the rows before it, states its
    time, and no partial row is left behind."""
    plant, ctrl, trajectory = build_paper_case("slotine-li")
    owner = plant if where == "plant" else ctrl
    name = "advance" if where == "plant" else "step_unchecked"
    original = getattr(owner, name)
    calls = []

    def failing(*args):
        calls.append(1)
        if len(calls) == 51:
            if stop == "ctrl-c":
                raise KeyboardInterrupt
            raise SimulationError("the plant diverged (test)", None)
        return original(*args)

    monkeypatch.setattr(owner, name, failing)
    result = simulate(plant, ctrl, trajectory, 0.2, 1e-3)
    assert not result.completed
    assert ("interrupted" if stop == "ctrl-c" else "diverged") in result.message
    assert result.interrupted == (stop == "ctrl-c") and result.info["robot"] == "two_link"
    rows = 51 if where == "plant" else 50
    assert result.t.size == rows
    assert result.stopped_at == pytest.approx(0.051 if where == "plant" else 0.050)
    for series in SERIES:
        assert np.all(np.isfinite(getattr(result, series)))
    assert result.status.startswith("stopped at t = ")


@pytest.mark.parametrize("stop", [None, "divergence"])
def test_ctrl_c_in_the_diagnostics_after_the_periods_keeps_every_sample(monkeypatch, stop):
    """Ctrl-C once the periods are done, while the consistency diagnostics are computed:
    every sample is kept, the run is interrupted and without those diagnostics; a completed
    run counts as stopped at its last sample, a diverged one keeps its reason and time."""
    import pinadapt.sim.closed_loop as closed_loop

    plant, ctrl, trajectory = build_paper_case("slotine-li")
    if stop:
        original = plant.advance
        calls = []

        def failing(*args):
            calls.append(1)
            if len(calls) == 51:
                raise SimulationError("the plant diverged (test)", None)
            return original(*args)

        monkeypatch.setattr(plant, "advance", failing)
    reference = simulate(*build_paper_case("slotine-li"), 0.2, 1e-3)

    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(closed_loop, "diagnostics", interrupted)
    try:
        result = simulate(plant, ctrl, trajectory, 0.2, 1e-3)
    except KeyboardInterrupt:
        pytest.fail("the Ctrl-C left simulate: the samples are lost")
    assert result.interrupted and not result.completed
    rows = 51 if stop else 201
    assert result.t.size == rows
    for name in SERIES:
        np.testing.assert_array_equal(getattr(result, name), getattr(reference, name)[:rows])
    for name in DIAGNOSTICS:
        assert getattr(result, name) is None
    if stop:
        assert result.message == "the plant diverged (test)"
        assert result.stopped_at == pytest.approx(0.051)
    else:
        assert result.message == "interrupted (Ctrl-C)" and result.stopped_at == 0.2


def test_ctrl_c_in_the_convergence_diagnostics_keeps_the_run_and_stops_the_laws(monkeypatch):
    """Ctrl-C while the first law's convergence diagnostics are computed: its run is kept
    whole (with its consistency diagnostics), interrupted, and the next law does not run."""
    import pinadapt.sim.convergence as convergence

    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(convergence, "run_convergence", interrupted)
    try:
        results, _ = simulate_scenario(
            pinadapt.load_robot("two_link"), ["slotine-li", "none"], Scenario(duration=0.05)
        )
    except KeyboardInterrupt:
        pytest.fail("the Ctrl-C left simulate_scenario: the finished run is lost")
    assert list(results) == ["slotine-li"]
    (result,) = results.values()
    assert result.interrupted and result.t.size == 51 and result.stopped_at == 0.05
    assert result.pseudo_inertia_eigenvalue is not None
    assert result.relative_error_base is None and result.prediction_error is None
    assert result.metrics()["consistent_fraction"] is not None


def test_a_run_starts_on_the_trajectory_or_at_the_given_pair(two_link):
    """The plant starts at q(0), dq(0) of the trajectory (here moving at t = 0), or at
    initial_state, a (q, dq) tuple or list; anything else is refused by name."""
    from pinadapt.sim.trajectory import Trajectory

    class Ramp(Trajectory):  # x = v t + a t^2 / 2: dq(0) = v != 0, q and dq change at once
        def tangent(self, times):
            v, a, t = np.array([0.5, -0.3]), np.array([1.0, 2.0]), times[:, None]
            return v * t + 0.5 * a * t**2, v + a * t, np.tile(a, (len(times), 1))

    ramp = Ramp(two_link, two_link.q0 + 0.1, two_link.nv)
    plant = Plant(two_link)
    ctrl = AdaptiveController(two_link, "slotine-li", K=10.0, Lambda=5.0)
    result = simulate(plant, ctrl, ramp, 0.002)
    np.testing.assert_array_equal(result.q[0], two_link.q0 + 0.1)
    np.testing.assert_array_equal(result.dq[0], [0.5, -0.3])
    start = (two_link.q0, np.array([0.2, 0.0]))
    for given in (start, list(start)):
        result = simulate(plant, ctrl, ramp, 0.002, initial_state=given)
        np.testing.assert_array_equal(result.dq[0], [0.2, 0.0])
    for bad in (start[:1], (*start, start[1]), np.zeros((2, 2)), "q0"):
        with pytest.raises(InputError, match="initial_state must be a pair"):
            simulate(plant, ctrl, ramp, 0.002, initial_state=bad)


def test_a_noise_seed_is_a_whole_number_not_a_boolean():
    for seed in (True, 1.5, "1"):
        with pytest.raises(InputError, match="noise seed must be a whole number"):
            MeasurementNoise(0.1, 0.1, seed)
    with pytest.raises(InputError, match="noise seed must be >= 0, got -1"):
        MeasurementNoise(seed=-1)
    assert MeasurementNoise(seed=np.int64(3)).seed == 3


def test_the_applied_torque_is_the_commanded_one_clipped_to_the_limits(two_link):
    trajectory = pinadapt.SineExcitation(two_link.q0, two_link, 0.5, 1.0)
    ctrl = AdaptiveController(two_link, "slotine-li", K=50.0, Lambda=10.0)
    limit = np.array([2.0, 1.0])
    result = simulate(Plant(two_link, torque_limit=limit), ctrl, trajectory, 0.2)
    assert (np.abs(result.tau) > limit).any()  # the limits act
    np.testing.assert_array_equal(result.tau_applied, np.clip(result.tau, -limit, limit))
    free = simulate(Plant(two_link), ctrl, trajectory, 0.05)
    np.testing.assert_array_equal(free.tau_applied, free.tau)


def test_measurement_noise_is_uniform_on_both_sides(two_link):
    """q + U(-p, p), dq + U(-v, v): offsets of both signs, within the amplitudes."""
    from pinadapt.sim.closed_loop import _measure

    noise, rng = MeasurementNoise(0.01, 0.2, seed=3), np.random.default_rng(3)
    q, dq = two_link.q0, np.array([1.0, -1.0])
    draws = [_measure(two_link, q, dq, noise, rng) for _ in range(200)]
    dq_offsets = np.array([d - dq for _, d in draws])
    q_offsets = np.array([two_link.difference(q, m) for m, _ in draws])
    for offsets, amplitude in ((q_offsets, 0.01), (dq_offsets, 0.2)):
        assert np.abs(offsets).max() <= amplitude
        assert offsets.min() < -amplitude / 2 and offsets.max() > amplitude / 2
