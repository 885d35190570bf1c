"""Pressure laws: limits, continuity, derivatives, per-droplet vectorisation."""

import numpy as np
import pytest

from elastocav import Parameters, get_preset
from elastocav.materials import laplace_pressure
from elastocav.materials.breakage import breakage_pressure, breakage_pressure_derivative
from elastocav.materials.neo_hookean import neo_hookean_pressure, neo_hookean_pressure_derivative


def test_neo_hookean_limits():
    E, ell = 186e3, 0.1
    assert neo_hookean_pressure(ell, E, ell) == pytest.approx(0.0, abs=1e-9)
    assert neo_hookean_pressure(1e6 * ell, E, ell) == pytest.approx(5 * E / 6, rel=1e-5)
    assert neo_hookean_pressure(0.5 * ell, E, ell) == 0.0
    R = np.geomspace(ell, 100 * ell, 200)
    assert np.all(np.diff(neo_hookean_pressure(R, E, ell)) > 0)  # monotone (main text)


def test_breakage_pieces():
    ell, R_cav, P_cav, P_inf = 0.1, 1.0, 186e3, 155e3
    R = np.array([0.05, 0.1, 0.55, 1.0, 1.0001, 10.0])
    expected = [0.0, 0.0, P_cav * 0.45 / 0.9, P_cav, P_inf, P_inf]
    assert breakage_pressure(R, ell, R_cav, P_cav, P_inf) == pytest.approx(expected, rel=1e-14)
    assert breakage_pressure_derivative(R, ell, R_cav, P_cav, P_inf) == pytest.approx(
        [0.0, P_cav / 0.9, P_cav / 0.9, P_cav / 0.9, 0.0, 0.0], rel=1e-14
    )


@pytest.mark.parametrize("R", [0.15, 0.37, 0.8, 2.5, 40.0])
def test_derivatives_match_finite_differences(R):
    h = (
        1e-6 * R
    )  # central differences: error O(h^2 P''') ~ 1e-12 relative, far below the 1e-6 asked
    E, ell = 186e3, 0.1
    fd = (neo_hookean_pressure(R + h, E, ell) - neo_hookean_pressure(R - h, E, ell)) / (2 * h)
    assert neo_hookean_pressure_derivative(R, E, ell) == pytest.approx(fd, rel=1e-6)
    p = Parameters(gamma=4.4)
    pressure, derivative = p.material.pressure, p.material.pressure_derivative
    if abs(R - p.R_cav) > 2 * h:
        # plus round-off of the difference quotient: ~eps P / h
        roundoff = 10 * np.finfo(float).eps * float(pressure(R)) / h
        fd_total = (pressure(R + h) - pressure(R - h)) / (2 * h)
        assert derivative(R) == pytest.approx(fd_total, rel=1e-6, abs=roundoff)


def test_per_droplet_parameters_broadcast(rng):
    p = Parameters()
    thresholds = p.P_cav_min + p.eta * rng.random(50)
    R = np.full(50, 0.5)
    assert p.material.pressure(R, thresholds) == pytest.approx(thresholds * 0.4 / 0.9, rel=1e-14)
    nh = get_preset("fig2_neo_hookean")
    ells = rng.uniform(nh.ell, nh.ell_max, 50)
    assert nh.material.pressure(np.full(50, 0.2), ells) == pytest.approx(
        neo_hookean_pressure(0.2, nh.E, ells), rel=1e-14
    )


def test_laplace_is_added_when_gamma_is_set():
    p = Parameters(gamma=4.4e3)
    assert p.material.pressure(0.5) == pytest.approx(
        breakage_pressure(0.5, 0.1, 1.0, 186e3, 155e3) + laplace_pressure(0.5, 4.4e3)
    )
