"""The convergence diagnostics every run records (pinadapt.sim.convergence)."""

import json

import numpy as np
import pytest

import pinadapt
from pinadapt.cli import main
from pinadapt.laws import CompositeLaw
from pinadapt.model.filtered import FilteredRegressor, filtered_series
from pinadapt.studies.paper import TwoLinkPaperRegressor
from pinadapt.studies.scenario import Scenario, build_scenario, simulate_scenario


def _online(model, regressor, q, dq, tau, dt, bandwidth):
    """The filters of the controller, one update per sample."""
    filters = FilteredRegressor(model, regressor, bandwidth)
    W, tau_f, previous = [], [], np.zeros(regressor.nv)
    for k in range(len(q)):
        Wk, tk = filters.update(q[k], dq[k], previous, dt)
        W.append(Wk.copy())
        tau_f.append(tk.copy())
        previous = tau[k]
    return np.array(W), np.array(tau_f)


@pytest.mark.parametrize("which", ["standard", "base", "paper"])
def test_batch_filters_equal_the_online_filters(two_link, ur5, rng, which):
    """Any chunk size: the same W, tau_f as FilteredRegressor.update at every sample."""
    robot = two_link if which == "paper" else ur5
    regressor = {
        "standard": robot.dynamics_regressor,
        "base": robot.base_parameters().regressor_of(),
        "paper": TwoLinkPaperRegressor(),
    }[which]
    n = 230
    q = np.array([robot.integrate(robot.q0, 0.5 * rng.standard_normal(robot.nv)) for _ in range(n)])
    dq, tau = rng.standard_normal((2, n, robot.nv))
    dq[7] = 0.0  # at rest: no difference along dq
    expected = _online(robot.model, regressor, q, dq, tau, 2e-3, 15.0)
    for chunk in (n, 61):
        blocks = list(filtered_series(robot.model, regressor, q, dq, tau, 2e-3, 15.0, chunk))
        W = np.concatenate([b[0] for b in blocks])
        tau_f = np.concatenate([b[1] for b in blocks])
        np.testing.assert_allclose(W, expected[0], rtol=0, atol=1e-12 * np.abs(W).max())
        np.testing.assert_allclose(tau_f, expected[1], rtol=0, atol=1e-14)


def test_run_diagnostics_agree_with_an_independent_computation(two_link):
    """Relative error from the estimates, the base map and the true robot built by hand (mass
    scale, then the payload from its time); excitation from the online filters' regressor
    stacked over each window."""
    robot = two_link
    scenario = Scenario(duration=1.0, mass_scale=1.5, payload_mass=0.7, payload_time=0.4)
    results, settings = simulate_scenario(robot, ["slotine-li"], scenario)
    result = results["slotine-li"]
    base = robot.base_parameters()
    before = robot.with_scaled_inertia(1.5)
    after = before.with_payload(0.7, settings["payload_link"])
    t = result.t
    truth = np.where(
        (t >= 0.4 - 1e-12)[:, None],
        base.base(after.parameters()),
        base.base(before.parameters()),
    )
    estimate = result.parameter_estimate @ base.to_base.T
    expected = np.linalg.norm(estimate - truth, axis=1) / np.linalg.norm(truth, axis=1)
    np.testing.assert_allclose(result.relative_error_base, expected, rtol=1e-12)
    assert result.relative_error_base[0] == pytest.approx(0.5 / 1.5, rel=1e-12)  # pi vs 1.5 pi

    W, tau_f = _online(
        robot.model, base.regressor_of(), result.q, result.dq, result.tau_applied, 1e-3, 20.0
    )
    Wb = W[:, :, : base.rank].reshape(len(t), -1)
    rms = np.sqrt((W[:, :, : base.rank] ** 2).sum(axis=(0, 1)) / len(t))
    per_window = 100  # duration / 10 windows, dt = 1 ms
    levels = []
    for w in range(10):
        rows = W[w * per_window : (w + 1) * per_window, :, : base.rank].reshape(-1, base.rank)
        rows = rows / rms
        levels.append(np.linalg.eigvalsh(rows.T @ rows * 1e-3)[0])
    assert Wb.shape[0] == 1001 and len(result.excitation) == 10
    # Round-off of an eigenvalue is eps times the largest (<= r x the window length).
    np.testing.assert_allclose(result.excitation, levels, rtol=1e-8, atol=1e-14)
    np.testing.assert_allclose(result.excitation_time, 0.1 * np.arange(1, 11) - 1e-3, atol=1e-12)
    theta = np.hstack((estimate, result.friction_estimate))
    prediction = np.linalg.norm(tau_f - np.einsum("kij,kj->ki", W, theta), axis=1)
    np.testing.assert_allclose(result.prediction_error, prediction, rtol=1e-8, atol=1e-12)
    metrics = result.metrics()
    assert metrics["final_relative_error_base"] == pytest.approx(expected[-1], rel=1e-12)
    assert metrics["min_excitation"] == pytest.approx(min(levels), rel=1e-8)
    rms_last = np.sqrt(np.mean(prediction[-100:] ** 2))
    assert metrics["final_prediction_error"] == pytest.approx(rms_last, rel=1e-8)


def test_the_true_parameters_predict_the_filtered_torque(two_link):
    """Estimates held at the plant's own parameters and friction: relative error 0, and the
    prediction error only the filters' O(dt^2) trapezoid (below 1e-4 of the torque)."""
    robot = two_link
    scenario = Scenario(duration=1.0, payload_mass=0.0, viscous=[0.4, 0.3], coulomb=[0.2, 0.1])
    parts = build_scenario(robot, scenario)
    truth = parts.plant.friction.parameters
    results, _ = simulate_scenario(robot, ["none"], scenario, initial_friction=truth)
    result = results["none"]
    assert np.abs(result.relative_error_base).max() < 1e-14
    torque = np.abs(result.tau_applied).max()
    assert result.prediction_error.max() < 1e-4 * torque
    assert result.metrics()["final_relative_error_friction"] < 1e-14


def test_composite_error_falls_at_least_as_fast_as_one_over_t(two_link):
    """Least-squares composite law in base coordinates, noise-free, mass scale 1.5: from
    1/3 at t = 0 the recorded error falls below 5 % by 2 s, and from 2 s to 6 s at least
    as fast as the 1/t of a least-squares gain on a persistently excited regressor
    (measured: 0.040 at 2 s, 0.0022 at 4 s, then level near 0.25 %: 0.0025 at 6 s)."""
    base = two_link.base_parameters()
    results, _ = simulate_scenario(
        two_link,
        {"composite": CompositeLaw(gamma=100.0, least_squares=True)},
        Scenario(duration=6.0, mass_scale=1.5, payload_mass=0.0),
        regressor=base.regressor_of(),
        scaling=None,
    )
    error = results["composite"].relative_error_base
    assert error[0] == pytest.approx(1 / 3, rel=1e-12)
    e2, e6 = error[2000], error[6000]
    assert e2 < 0.05
    assert e6 <= e2 * 2.0 / 6.0


def test_metrics_are_strict_json_and_the_figure_is_written(tmp_path):
    """pinadapt run: every law's metrics carry the convergence scalars, no NaN anywhere, the
    series in the .npz, the figure among the PNGs."""
    out = tmp_path / "run"
    status = main(
        ["run", "--robot", "two_link", "--law", "composite", "--law", "none"]
        + ["--duration", "0.5", "--out", str(out)]
    )
    assert status == 0

    def refuse(constant):
        raise AssertionError(f"{constant} in metrics.json")

    document = json.loads((out / "metrics.json").read_text(), parse_constant=refuse)
    for law in ("composite", "none"):
        case = document["cases"][law]
        for key in (
            "initial_relative_error_base",
            "final_relative_error_base",
            "final_relative_error_friction",
            "min_excitation",
            "final_excitation",
            "final_prediction_error",
        ):
            assert isinstance(case[key], float), (law, key)
        with np.load(out / f"timeseries-{law}.npz") as data:
            assert data["relative_error_base"].shape == data["t"].shape
            assert data["excitation"].shape == (10,)
        loaded = pinadapt.Result.from_npz(out / f"timeseries-{law}.npz")
        assert loaded.metrics()["min_excitation"] == case["min_excitation"]
    assert (out / "convergence.png").exists()


def test_a_parametrisation_without_base_coordinates_has_null_errors(two_link):
    """The paper's 6 parameters: relative and prediction errors undefined (None, JSON null),
    the excitation (the motion's) still there."""
    results, _ = simulate_scenario(
        two_link,
        ["none"],
        Scenario(duration=0.3, payload_mass=0.0),
        regressor=TwoLinkPaperRegressor(),
        scaling=None,
    )
    result = results["none"]
    assert result.relative_error_base is None and result.prediction_error is None
    metrics = result.metrics()
    assert metrics["final_relative_error_base"] is None
    assert metrics["final_prediction_error"] is None
    assert metrics["min_excitation"] > 0
    json.dumps(metrics, allow_nan=False)


def test_relative_error_of_huge_parameters_does_not_overflow():
    # squares of 1e200 overflow: the norms are scaled (RuntimeWarnings are errors here)
    from pinadapt.sim.convergence import relative_error

    truth = np.array([[3e200, 4e200], [0.0, 1.0]])
    estimate = np.array([[0.0, 4e200], [0.0, 3.0]])
    np.testing.assert_allclose(relative_error(estimate, truth), [0.6, 2.0], rtol=1e-15)
    assert relative_error(np.array([1.7e308]), np.array([-1.7e308])) == [np.inf]


def test_convergence_of_synthetic_chunks_against_a_direct_computation(rng):
    """Any chunking gives the same diagnostics; each against its definition: windows of
    `window` s from a run that starts at t = 1 s, a parameter never excited (zero column,
    scaled by 1), a 1-D truth, tiny parameters (no underflow in the norms)."""
    from pinadapt.sim.convergence import convergence

    n, nv, r, dt = 23, 2, 3, 0.01
    t = 1.0 + dt * np.arange(n)
    W = rng.normal(size=(n, nv, r + 2 * nv)) * np.array([3.0, 0.05, 1.0, 0, 0, 0, 0])
    tau_f = rng.normal(size=(n, nv))
    estimates = rng.normal(size=(n, r + 2 * nv)) * 1e-200
    truth = np.array([1e-200, -2e-200, 3e-200])
    whole = convergence([(W, tau_f)], t, estimates, truth, window=0.05)
    pieces = [(W[i : i + 7], tau_f[i : i + 7]) for i in range(0, n, 7)]
    chunked = convergence(pieces, t, estimates, truth, window=0.05)
    for key in whole:
        np.testing.assert_allclose(chunked[key], whole[key], rtol=1e-12, atol=0)
    per_window, count = 5, n // 5
    Wb = W[:, :, :r]
    rms = np.sqrt((Wb**2).sum(axis=(0, 1)) / n)
    levels = []
    for w in range(count):
        rows = Wb[w * per_window : (w + 1) * per_window].reshape(-1, r) / rms
        levels.append(np.linalg.eigvalsh(rows.T @ rows * dt)[0])
    np.testing.assert_allclose(whole["excitation"], levels, rtol=1e-10)
    # a parameter never excited: its column is scaled by 1, its level is 0 (not NaN)
    W0 = W.copy()
    W0[:, :, 1] = 0.0
    zero = convergence([(W0, tau_f)], t, estimates, truth, window=0.05)["excitation"]
    np.testing.assert_allclose(zero, 0.0, atol=1e-14)
    np.testing.assert_allclose(whole["excitation_time"], t[per_window - 1 :: per_window][:count])
    expected = np.linalg.norm(estimates[:, :r] * 1e200 - truth * 1e200, axis=1) / np.linalg.norm(
        truth * 1e200
    )
    np.testing.assert_allclose(whole["relative_error_base"], expected, rtol=1e-12)
    residual = tau_f - np.einsum("kij,kj->ki", W, estimates)
    np.testing.assert_allclose(whole["prediction_error"], np.linalg.norm(residual, axis=1))
    # a window shorter than a period is one sample; estimates without truth: no error
    single = convergence([(W, tau_f)], t, estimates, None, window=dt / 3)
    assert len(single["excitation"]) == n and single["relative_error_base"] is None
    with pytest.raises(pinadapt.InputError, match="cover 14 samples, the run 23"):
        convergence(pieces[:2], t, estimates, truth, window=0.05)


def test_filtered_series_refuses_a_dq_shorter_than_q(two_link, rng):
    """Another parametrisation (per-sample terms): rows of q without their dq are refused,
    not dropped (which would shift every later sample's filters)."""
    q = np.array([two_link.q0 + 0.1 * k for k in range(6)])
    dq, tau = rng.standard_normal((5, 2)), rng.standard_normal((6, 2))
    with pytest.raises(ValueError, match="zip"):
        list(filtered_series(two_link.model, TwoLinkPaperRegressor(), q, dq, tau, 1e-3, 20.0))


def test_batch_filters_of_an_armature_robot_equal_the_online_filters(rng):
    """talos_arm (armature columns diag(dq) in A): the batch terms as the online filters."""
    robot = pinadapt.load_robot("talos_arm")
    assert robot.dynamics_regressor.with_armature
    n = 40
    q = np.array([robot.integrate(robot.q0, 0.5 * rng.standard_normal(robot.nv)) for _ in range(n)])
    dq, tau = rng.standard_normal((2, n, robot.nv))
    regressor = robot.dynamics_regressor
    expected = _online(robot.model, regressor, q, dq, tau, 2e-3, 15.0)
    blocks = filtered_series(robot.model, regressor, q, dq, tau, 2e-3, 15.0)
    W = np.concatenate([b[0] for b in blocks])
    np.testing.assert_allclose(W, expected[0], rtol=0, atol=1e-12 * np.abs(W).max())
    # the armature of joint j acts on joint j only
    armature = W[:, :, regressor.n_inertial : regressor.n_parameters].copy()
    diagonal = np.arange(robot.nv)
    assert np.abs(armature[:, diagonal, diagonal]).max() > 0
    armature[:, diagonal, diagonal] = 0.0
    np.testing.assert_array_equal(armature, 0.0)


def test_filtered_chunks_need_two_samples_of_each_series(two_link, rng):
    from pinadapt.sim.convergence import filtered_chunks

    base = two_link.base_parameters()
    q = np.array([two_link.q0, two_link.q0 + 0.1, two_link.q0 + 0.2])
    dq, tau = rng.standard_normal((2, 3, 2))
    blocks = list(filtered_chunks(two_link, base, q[:2], dq[:2], tau[:2], 1e-3))  # two: enough
    assert blocks[0][0].shape == (2, 2, base.rank + 4)
    for bad in ((q[:1], dq[:1], tau[:1]), (q, dq[:2], tau), (q, dq, tau[:2])):
        with pytest.raises(pinadapt.InputError, match="same number"):
            list(filtered_chunks(two_link, base, *bad, 1e-3))


def test_relative_error_of_undefined_ratios_is_nan_without_a_warning():
    """0 / 0 and inf - inf (RuntimeWarnings are errors here) give NaN."""
    from pinadapt.sim.convergence import relative_error

    zero, inf = np.zeros((1, 2)), np.full((1, 2), np.inf)
    assert np.isnan(relative_error(zero, zero)).all()
    assert np.isnan(relative_error(inf, inf)).all()


def test_prediction_error_of_a_diverged_run_is_inf_or_nan_without_a_warning(rng):
    """A filtered torque beyond 1e154 (its square overflows) and an infinite one against an
    infinite W theta (inf - inf): inf and NaN there, the direct norm elsewhere, no
    RuntimeWarning (errors here)."""
    from pinadapt.sim.convergence import convergence

    n, nv, r = 10, 2, 3
    t = 0.01 * np.arange(n)
    W = rng.normal(size=(n, nv, r + 2 * nv))
    tau_f = rng.normal(size=(n, nv))
    estimates = np.abs(rng.normal(size=(n, r + 2 * nv)))
    tau_f[2] = 1e200
    W[5], tau_f[5] = np.inf, np.inf
    prediction = convergence([(W, tau_f)], t, estimates, None, window=0.05)["prediction_error"]
    assert prediction[2] >= 1e200 and np.isnan(prediction[5])
    fine = np.r_[0:2, 3:5, 6:n]
    residual = tau_f[fine] - np.einsum("kij,kj->ki", W[fine], estimates[fine])
    np.testing.assert_allclose(prediction[fine], np.linalg.norm(residual, axis=1), rtol=1e-14)


def test_runs_of_one_and_two_samples(two_link):
    """Two samples are enough for the filters (two one-sample windows, a prediction error
    from filtered_chunks); one has no filtered data (empty excitation, no prediction), and
    attach_convergence still sets its relative error."""
    from dataclasses import replace

    from pinadapt.sim import Plant, simulate
    from pinadapt.sim.convergence import attach_convergence, filtered_chunks, run_convergence
    from pinadapt.sim.trajectory import cubic

    plant = Plant(two_link)
    controller = pinadapt.AdaptiveController(two_link, "slotine-li", K=10, Lambda=5)
    dt = 2.0**-10  # exact in binary: t + 1 s has the same differences
    result = simulate(plant, controller, cubic(two_link.q0, two_link.q0 + 1, 1.0), dt, dt)
    assert len(result.t) == 2
    two = run_convergence(result, plant, controller)
    assert len(two["excitation"]) == 2 and len(two["excitation_time"]) == 2
    base = two_link.base_parameters()
    W, tau_f = next(filtered_chunks(two_link, base, result.q, result.dq, result.tau_applied, dt))
    theta = np.hstack((result.parameter_estimate @ base.to_base.T, result.friction_estimate))
    expected = np.linalg.norm(tau_f - np.einsum("kij,kj->ki", W, theta), axis=1)
    np.testing.assert_allclose(two["prediction_error"], expected, rtol=1e-12)
    assert expected[1] > 0
    # the same run recorded from t = 1 s: the same diagnostics, at times 1 s later
    later = run_convergence(replace(result, t=result.t + 1.0), plant, controller)
    for key in ("prediction_error", "excitation", "relative_error_base"):
        np.testing.assert_array_equal(later[key], two[key])
    np.testing.assert_allclose(later["excitation_time"], two["excitation_time"] + 1.0)
    names = ("t", "q", "dq", "tau_applied", "parameter_estimate", "friction_estimate")
    one = replace(result, **{name: getattr(result, name)[:1] for name in names})
    attach_convergence(one, plant, controller)
    assert one.prediction_error is None
    assert one.excitation.shape == one.excitation_time.shape == (0,)
    np.testing.assert_allclose(one.relative_error_base, two["relative_error_base"][:1])
    none = replace(result, **{name: getattr(result, name)[:0] for name in names})
    assert run_convergence(none, plant, controller)["relative_error_base"] is None


def test_run_windows_are_a_tenth_of_the_recorded_duration(two_link):
    """15 periods: windows of 1.5 periods, rounded to 2 samples: 8 windows of 16 samples."""
    from pinadapt.sim import Plant, simulate
    from pinadapt.sim.convergence import run_convergence
    from pinadapt.sim.trajectory import cubic

    dt = 2.0**-10
    plant = Plant(two_link)
    controller = pinadapt.AdaptiveController(two_link, "slotine-li", K=10, Lambda=5)
    result = simulate(plant, controller, cubic(two_link.q0, two_link.q0 + 1, 1.0), 15 * dt, dt)
    diagnostics = run_convergence(result, plant, controller)
    np.testing.assert_array_equal(diagnostics["excitation_time"], result.t[1::2])
