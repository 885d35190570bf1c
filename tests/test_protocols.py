"""Cooling protocols: Eq. [quench] and its multi-rate forms, exact values and integrals."""

import numpy as np
import pytest
from scipy.integrate import quad

from elastocav import CoolingProtocol, get_preset


def test_linear_quench_is_eq_quench():
    pr = CoolingProtocol.linear(c0=0.07, alpha=1e-5, delta_c=0.016)
    t = np.array([-5.0, 0.0, 100.0, 1600.0, 5000.0])
    expected = np.where(t < 0.016 / 1e-5, 0.07 - 1e-5 * np.maximum(t, 0), 0.07 - 0.016)
    assert pr.c_sat(t) == pytest.approx(expected, rel=1e-14)
    assert pr.t_final == pytest.approx(1600.0, rel=1e-14)
    assert pr.rate([10.0, 2000.0]) == pytest.approx([1e-5, 0.0])


@pytest.mark.parametrize("name", ["fig2_breakage", "fig5_double_quench", "si_triple_quench"])
def test_integral_is_exact(name):
    pr = CoolingProtocol.from_parameters(get_preset(name))
    times, _ = pr.breakpoints
    for t in [1.0, 500.0, 959.0, 1000.0, 1150.0, 3000.0]:
        ref, _ = quad(
            lambda s: float(pr.c_sat(s)), 0.0, t, points=[x for x in times if x < t], limit=200
        )
        # quad is exact to its own tolerance on piecewise-linear integrands split at the kinks
        assert float(pr.integral(t)) == pytest.approx(ref, rel=1e-12)


def test_double_quench_breakpoints_and_inverse():
    p = get_preset("fig5_double_quench")
    pr = CoolingProtocol.from_parameters(p)
    times, values = pr.breakpoints
    assert times[1] == 960.0
    assert values[1] == pytest.approx(p.c0 - 7.77e-6 * 960.0, rel=1e-14)
    assert values[-1] == pytest.approx(p.c0 - p.delta_c, rel=1e-14)
    assert pr.t_final == pytest.approx(960.0 + (values[1] - values[-1]) / 3.11e-5, rel=1e-14)
    t = np.linspace(0, pr.t_final, 37)
    assert pr.time_of(pr.c_sat(t)) == pytest.approx(t, abs=1e-9)
    with pytest.raises(ValueError, match="parameter c="):
        pr.time_of(p.c0 + 0.01)


def test_switch_after_the_end_is_never_reached():
    pr = CoolingProtocol(c0=0.07, delta_c=0.01, rates=(1e-4, 1e-3), switch_times=(500.0,))
    assert pr.t_final == pytest.approx(100.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"rates": ()},
        {"rates": (1e-5, 2e-5)},
        {"rates": (1e-5, 2e-5), "switch_times": (-1.0,)},
        {"rates": (0.0,)},
        {"rates": (1e-5,), "delta_c": 0.1},
    ],
)
def test_bad_protocols_raise(kwargs):
    args = {"c0": 0.07, "delta_c": 0.016, **kwargs}
    with pytest.raises(ValueError, match="parameter"):
        CoolingProtocol(**args)
