"""The far-field rate estimate of the sphere coupling's far-field correction (validation/far_field.py)."""

import numpy as np
import pytest

from elastocav.validation import SolverConfig
from elastocav.validation.far_field import FILTER_TIMES, FarFieldRate

D = 50.0


def feed(est, times, b_of_t, m2):
    for t in times:
        est.update(t, b_of_t(t), m2, D)


def test_a_linear_trend_is_read_exactly_at_any_step_sequence():
    """b = b0 + k t: the filter, integrated exactly for b linear between samples, settles on k
    with no lag (module docstring); the start (rate 0) decays like e^(-t/T): ~6e-8 after the
    ~400 s here for T = 24 s, hence rtol 1e-6."""
    m2 = np.array([50.0, 400.0])  # T = 3 s and 24 s
    k = np.array([-2e-5, 3e-4])
    rng = np.random.default_rng(0)
    times = np.cumsum(rng.uniform(0.01, 2.0, 400))  # irregular steps, up to 800 s
    est = FarFieldRate()
    feed(est, times, lambda t: 0.05 + k * t, m2)
    np.testing.assert_allclose(est.at(times[-1]), k, rtol=1e-6)
    np.testing.assert_allclose(est.at(times[-1] + 1.0), k, rtol=1e-6)  # the slope is ~0


def test_a_quadratic_trend_lags_by_T_and_extrapolates():
    """b = a t^2: rate 2 a (t - T) in the settled filter (lag T = 3 m2/D, independent of the
    steps); the extrapolation carries the slope 2 a ahead, capped at twice the last interval.
    Tolerance: b linear between samples misses ~a dt^2 of the curve, a rate error of order
    dt^2 / (12 T t) = 2e-5 relative here; bound 1e-3."""
    m2 = np.array([100.0])
    T = FILTER_TIMES * 100.0 / D  # 6 s
    a = 1e-6
    times = np.arange(0.0, 200.0, 0.5)
    est = FarFieldRate()
    feed(est, times, lambda t: np.array([a * t * t]), m2)
    t = times[-1]
    np.testing.assert_allclose(est.at(t), 2 * a * (t - T), rtol=1e-3)
    np.testing.assert_allclose(est.at(t + 0.5), 2 * a * (t + 0.5 - T), rtol=1e-3)
    np.testing.assert_allclose(est.at(t + 5.0), 2 * a * (t + 1.0 - T), rtol=1e-3)  # capped


def test_padding_and_nucleation():
    """NaN (padding) has rate 0; a droplet that appears gets 0 until it has two samples; a
    restart holds the rates and restarts the filter."""
    m2 = np.array([50.0, 50.0])
    est = FarFieldRate()
    est.update(0.0, np.array([1.0, np.nan]), m2, D)
    est.update(1.0, np.array([1.0 - 1e-3, np.nan]), m2, D)
    assert est.at(1.0)[1] == 0.0 and est.at(1.0)[0] < 0.0
    est.update(2.0, np.array([1.0 - 2e-3, 0.5]), m2, D)  # droplet 1 appears
    assert est.at(2.0)[1] == 0.0
    held = est.at(2.0).copy()
    est.restart()
    np.testing.assert_array_equal(est.at(5.0), held)
    est.update(3.0, np.array([1.0 - 3e-3, 0.5]), m2, D)
    np.testing.assert_array_equal(est.at(3.0), held)  # held until the next sample


def test_memory_round_trip():
    est = FarFieldRate()
    feed(est, [0.0, 0.5, 1.25], lambda t: np.array([1.0 - 1e-3 * t, 2.0]), np.array([50.0, 80.0]))
    other = FarFieldRate()
    other.restore(est.memory())
    np.testing.assert_array_equal(other.at(2.0), est.at(2.0))


@pytest.mark.parametrize("value", [1, "yes", None])
def test_far_field_correction_must_be_a_bool(value):
    with pytest.raises(ValueError, match="far_field_correction"):
        SolverConfig(far_field_correction=value)
