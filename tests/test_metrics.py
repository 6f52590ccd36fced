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
