"""Uptake by the sub-cavitation droplets: closed-form held material, conservation, its effect."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from elastocav import get_preset
from elastocav.reduced import simulate_cell, solve_density_dynamic
from elastocav.reduced.dynamics import compute_held_material


def _held_by_quadrature(c, c_sat, params):
    """h(c) by adaptive quadrature of R(P)^3 over the uniform thresholds (reference)."""
    P_star = max(params.c_in_kT * math.log(c / c_sat), 0.0)
    P1, P2 = params.P_cav_min, params.P_cav_min + params.eta

    def R3(P):
        return (params.ell + (params.R_cav - params.ell) * min(P_star / P, 1.0)) ** 3

    kink = [P_star] if P1 < P_star < P2 else None
    mean = quad(R3, P1, P2, points=kink, limit=200, epsabs=0.0, epsrel=1e-13)[0] / params.eta
    return params.m * params.c_in * 4 * math.pi / 3 * (mean - params.ell**3)


@pytest.mark.parametrize("c", [0.06, 0.0685, 0.069, 0.0695, 0.07, 0.08, 0.5])
def test_held_material_matches_quadrature_and_its_derivative_matches_differences(c):
    params = get_preset("fig2_breakage")
    c_sat = 0.068  # c = 0.0685 ... 0.08 cover P* below, inside and above [P_cav_min, +eta]
    h, dh = compute_held_material(np.array([c]), c_sat, params)
    reference = _held_by_quadrature(c, c_sat, params)
    # closed form vs quadrature at relative 1e-13: both are exact up to round-off
    assert h[0] == pytest.approx(reference, rel=1e-12, abs=1e-20)
    e = 1e-7 * c
    hp = compute_held_material(np.array([c + e]), c_sat, params)[0][0]
    hm = compute_held_material(np.array([c - e]), c_sat, params)[0][0]
    # central differences: error ~ e^2 h''' / 6 plus round-off h / e * 1e-16, both < 1e-6 relative
    assert dh[0] == pytest.approx((hp - hm) / (2 * e), rel=1e-6, abs=1e-12)


@pytest.mark.parametrize("preset", ["fig2_breakage", "fig5_double_quench"])
def test_material_with_uptake_is_conserved_to_round_off(preset):
    res = simulate_cell(get_preset(preset), 5e-6, n_cells=16, rtol=1e-2, uptake=True)
    assert res.uptake and res.stop_reason == "t_end reached"
    # Newton iterations stop at |dc| < 1e-15 |c|; the rest is round-off as without uptake
    assert res.balance_error < 1e-10


def test_uptake_delays_cavitation_and_lowers_the_density_slightly():
    params = get_preset("fig2_breakage")
    plain = simulate_cell(params, 5e-6, n_cells=24, rtol=1e-3)
    taking = simulate_cell(params, 5e-6, n_cells=24, rtol=1e-3, uptake=True)
    # the small droplets grow with the central one and take ~4% of the excess it needs to reach
    # R_cav: measured t_cav 73.9 s -> 75.6 s, max crossings 1.98 -> 1.95
    assert taking.t_cav > plain.t_cav
    assert taking.N_max[-1] < plain.N_max[-1]
    n_plain = solve_density_dynamic(params)
    n_taking = solve_density_dynamic(params, uptake=True)
    # measured -1.0% (Fig. 2 set); the bound asks for a decrease well below the factor-2 gap to
    # the SI theory
    assert 0.9 * n_plain < n_taking < n_plain
