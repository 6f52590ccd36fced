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
