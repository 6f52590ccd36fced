"""The measures on signals whose values are known in closed form."""

import numpy as np
import pytest

from pinadapt.sim import metrics


def test_sampled_norms_and_max():
    e = np.array([[3.0, -1.0], [4.0, 0.0], [0.0, -2.0]])
    np.testing.assert_allclose(metrics.error_norm_sampled(e), [5.0, np.sqrt(5.0)])
    np.testing.assert_allclose(metrics.max_abs_error(e), [4.0, 2.0])
    np.testing.assert_allclose(metrics.effort_norm_sampled(e), [5.0, np.sqrt(5.0)])


def test_rms_of_a_sine_and_the_sampled_norm_ratio():
    t = np.linspace(0, 3.0, 3001)
    e = 0.01 * np.sin(2 * np.pi * t)[:, None]
    assert metrics.error_rms(t, e)[0] == pytest.approx(0.01 / np.sqrt(2), rel=1e-5)
    # Over 3001 samples the paper's sampled norm is sqrt(3001) times the RMS (about 55).
    ratio = metrics.error_norm_sampled(e)[0] / metrics.error_rms(t, e)[0]
    assert ratio == pytest.approx(np.sqrt(3001), rel=1e-3)


def test_effort_integral_of_a_constant():
    t = np.linspace(0, 2.0, 201)
    tau = np.tile([3.0, 4.0], (201, 1))
    assert metrics.effort_integral(t, tau) == pytest.approx(25.0 * 2.0)
    series = metrics.effort_integral_series(t, tau)
    np.testing.assert_allclose(series, 25.0 * t)


def test_rms_of_a_window_that_does_not_start_at_zero():
    t = np.linspace(1.0, 4.0, 3001)
    e = np.column_stack((np.full(t.size, 2.0), 0.01 * np.sin(2 * np.pi * t)))
    np.testing.assert_allclose(metrics.error_rms(t, e), [2.0, 0.01 / np.sqrt(2)], rtol=1e-5)


def test_effort_integral_series_of_a_varying_torque_against_scipy(rng):
    from scipy.integrate import cumulative_trapezoid

    t = np.sort(rng.uniform(0, 2.0, 50))
    tau = rng.standard_normal((50, 3))
    expected = cumulative_trapezoid(np.sum(tau**2, axis=1), t, initial=0.0)
    np.testing.assert_allclose(metrics.effort_integral_series(t, tau), expected, rtol=1e-12)
    assert metrics.effort_integral(t, tau) == pytest.approx(expected[-1], rel=1e-12)


def test_summary_reads_every_measure_and_the_effort_integral(rng):
    from types import SimpleNamespace

    t = np.linspace(0.0, 1.0, 11)
    error, tau = rng.standard_normal((2, 11, 2))
    result = SimpleNamespace(t=t, error=error, tau=tau)
    summary = metrics.summary(result)  # type: ignore[arg-type]
    assert list(summary) == [*metrics.MEASURES, "effort_integral"]
    np.testing.assert_allclose(summary["max_abs_error"], np.abs(error).max(axis=0))
    np.testing.assert_allclose(summary["error_norm_sampled"], np.linalg.norm(error, axis=0))
    np.testing.assert_allclose(summary["error_rms"], metrics.error_rms(t, error))
    np.testing.assert_allclose(summary["effort_norm_sampled"], np.linalg.norm(tau, axis=0))
    assert summary["effort_integral"] == metrics.effort_integral(t, tau)


def _run(t, error, tau, **extra):
    """A stand-in for a Result with only what summary() reads."""
    from types import SimpleNamespace

    return SimpleNamespace(t=np.asarray(t, float), error=error, tau=tau, info={}, **extra)


def test_summary_of_no_sample_one_sample_and_overflow_is_null_not_nan():
    from pinadapt.sim.metrics import MEASURES, summary

    empty = summary(_run([], np.zeros((0, 3)), np.zeros((0, 3))))
    assert all(empty[name] == [None] * 3 for name in MEASURES) and empty["effort_integral"] is None
    flat = summary(_run([], np.zeros(0), np.zeros(0)))  # no sample, no joint axis either
    assert all(flat[name] == [] for name in MEASURES)
    # A run that stopped before its first sample, with its (empty) diagnostics: None.
    physics = {
        "pseudo_inertia_eigenvalue": np.zeros((0, 2)),
        "relative_parameter_change": np.zeros(0),
    }
    stopped = summary(_run([], np.zeros((0, 2)), np.zeros((0, 2)), **physics))
    assert stopped["consistent_fraction"] is None
    assert stopped["max_relative_parameter_change"] is None
    physics = {"pseudo_inertia_eigenvalue": np.array([[0.1, -0.1], [0.2, 0.0]])}
    assert (
        summary(_run([0.0, 1.0], np.ones((2, 2)), np.ones((2, 2)), **physics))[
            "consistent_fraction"
        ]
        == 0.5
    )
    one = summary(_run([0.0], np.array([[0.1, -0.2]]), np.array([[1.0, 2.0]])))
    assert one["error_rms"] == [None, None] and one["max_abs_error"] == [0.1, 0.2]
    assert one["effort_integral"] == 0.0
    huge = summary(_run([0.0, 1.0], np.array([[1e200, 0.0], [1e200, 0.0]]), np.ones((2, 2))))
    assert huge["error_norm_sampled"] == [None, 0.0] and huge["error_rms"][0] is None
    assert huge["error_rms"][1] == 0.0  # two samples: an RMS over one period
    two = summary(_run([0.0, 0.5], np.array([[1.0], [3.0]]), np.ones((2, 1))))
    # trapezoid: (1 + 9) / 2 x 0.5 s, divided by 0.5 s
    assert two["error_rms"] == [pytest.approx(np.sqrt(5.0))]


def test_convergence_summary_against_hand_computations():
    from pinadapt.sim.metrics import convergence_summary

    t = np.linspace(0.0, 1.0, 101)
    truth = np.array([2.0, 4.0])
    estimates = np.array([[0.0, 0.0], [9.0, 9.0], [1.0, 5.0]])  # the last row counts
    prediction = np.arange(101.0)
    run = _run(
        t,
        np.zeros((101, 1)),
        np.zeros((101, 1)),
        excitation=np.array([3.0, 0.5, 2.0]),
        excitation_time=np.array([0.1, 0.2, 0.3]),
        relative_error_base=np.linspace(0.4, 0.1, 101),
        prediction_error=prediction,
        friction_estimate=estimates,
    )
    run.info["true_friction"] = truth.tolist()
    out = convergence_summary(run)
    assert out["initial_relative_error_base"] == pytest.approx(0.4)
    assert out["final_relative_error_base"] == pytest.approx(0.1)
    assert out["final_relative_error_friction"] == pytest.approx(
        np.linalg.norm(estimates[-1] - truth) / np.linalg.norm(truth), rel=1e-12
    )
    assert out["min_excitation"] == 0.5 and out["final_excitation"] == 2.0
    # the RMS over the last window: 0.1 s = 10 periods, 11 samples
    assert out["final_prediction_error"] == pytest.approx(np.sqrt(np.mean(prediction[-11:] ** 2)))
    run.info["true_friction"] = [0.0, 0.0]  # a plant without friction: no relative error
    assert convergence_summary(run)["final_relative_error_friction"] is None
    assert convergence_summary(_run(t, np.zeros((101, 1)), np.zeros((101, 1)))) == {}
    del run.info["true_friction"]  # a result that does not say the plant's friction
    assert convergence_summary(run)["final_relative_error_friction"] is None
    one = _run(
        [0.0],
        np.zeros((1, 1)),
        np.zeros((1, 1)),
        excitation=np.array([1.0]),
        excitation_time=np.array([0.1]),
        relative_error_base=np.array([0.3]),
        prediction_error=np.array([2.0]),
        friction_estimate=np.zeros((1, 2)),
    )
    out = convergence_summary(one)  # one sample: no period, no window
    assert out["final_prediction_error"] is None and out["final_relative_error_base"] == 0.3
    # A run that starts at t = 1 s: the window is counted from the first sample.
    late = _run(
        1.0 + t,
        np.zeros((101, 1)),
        np.zeros((101, 1)),
        excitation=np.array([1.0]),
        excitation_time=np.array([1.1]),
        relative_error_base=None,
        prediction_error=prediction,
        friction_estimate=np.zeros((0, 2)),
    )
    out = convergence_summary(late)
    assert out["final_prediction_error"] == pytest.approx(np.sqrt(np.mean(prediction[-11:] ** 2)))
    assert out["final_relative_error_base"] is None
    late.t, late.excitation_time, late.prediction_error = np.array([0.0, 0.5]), [0.5], [1.0, 3.0]
    assert convergence_summary(late)["final_prediction_error"] == pytest.approx(np.sqrt(5.0))
    late.excitation_time = [0.0]  # a window of no time: the last sample alone
    assert convergence_summary(late)["final_prediction_error"] == 3.0
    # Overflowing series give None, without a RuntimeWarning (pytest makes those errors).
    run.prediction_error = np.full(101, 1e200)
    run.friction_estimate = np.array([[0.0, 0.0], [1e308, -1e308]])
    run.info["true_friction"] = [-1e308, 1e308]
    out = convergence_summary(run)
    assert out["final_prediction_error"] is None and out["final_relative_error_friction"] is None
