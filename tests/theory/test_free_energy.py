"""Free energy, stationary states, stability and barriers (Fig. 1)."""

import numpy as np
import pytest
from scipy.integrate import quad

from elastocav import Parameters, get_preset
from elastocav.theory.estimates import nucleation_barrier, nucleation_radius
from elastocav.theory.free_energy import (
    cavitation_barrier,
    elastic_energy,
    free_energy,
    is_stable,
    stationary_states,
)


@pytest.mark.parametrize("name", ["fig2_breakage", "fig2_neo_hookean"])
def test_elastic_energy_is_the_integral_of_pressure(name):
    p = get_preset(name)
    pressure = p.material.pressure
    for R in [0.05, 0.3, 0.99, 1.7, 12.0]:
        ref, _ = quad(
            lambda x: float(pressure(x)) * 4 * np.pi * x**2,
            0,
            R,
            points=[p.ell, p.R_cav],
            limit=200,
        )
        # quad resolves these piecewise-polynomial integrands to ~1e-13 relative
        assert float(elastic_energy(R, p)) == pytest.approx(ref, rel=1e-10, abs=1e-12)


def test_breakage_stationary_state_on_the_ramp_is_stable():
    p = Parameters()
    g = 0.5 * (p.P_inf + p.P_cav_min)  # between P_inf and P_cav: mesh-held state plus barrier
    states = stationary_states(g, p, R_max=20.0)
    held = p.ell + g / p.P_cav_min * (p.R_cav - p.ell)  # g = P(R*) on the linear ramp
    assert states[0].R == pytest.approx(held, rel=1e-12) and states[0].stable
    assert states[1].R == pytest.approx(p.R_cav, rel=1e-12) and not states[1].stable
    assert is_stable(states[0].R, p)


def test_cavitation_barrier_breakage_analytic():
    p = Parameters()
    g = 170e3
    R_star = p.ell + g / p.P_cav_min * (p.R_cav - p.ell)
    # barrier = int_{R*}^{R_cav} (P - g) dV on the ramp
    ref, _ = quad(
        lambda R: (p.P_cav_min * (R - p.ell) / (p.R_cav - p.ell) - g) * 4 * np.pi * R**2,
        R_star,
        p.R_cav,
    )
    assert cavitation_barrier(g, p) == pytest.approx(ref, rel=1e-10)
    assert cavitation_barrier(200e3, p) == 0.0  # above P_cav: cavitates freely
    assert cavitation_barrier(150e3, p) == np.inf  # below P_inf: held forever


def test_nucleation_barrier_without_mesh():
    p = Parameters(gamma=4.4e3)
    g = 2.85e6
    R = np.geomspace(1e-4, 1e-2, 20001)
    F = free_energy(R, g, p, include_elastic=False)
    k = np.argmax(F)
    # grid spacing 2.3e-4 relative: the maximum is located to that accuracy
    assert R[k] == pytest.approx(nucleation_radius(g, p.gamma), rel=5e-4)
    assert F[k] * 1e-18 == pytest.approx(nucleation_barrier(g, p.gamma), rel=1e-6)


def test_neo_hookean_holds_droplets_below_five_sixth_E():
    p = get_preset("fig2_neo_hookean")
    held = stationary_states(0.5 * p.E, p, R_max=1e3)
    assert len(held) == 1 and held[0].stable
    pressure = p.material.pressure
    assert float(pressure(held[0].R)) == pytest.approx(0.5 * p.E, rel=1e-10)
    assert stationary_states(0.9 * p.E, p, R_max=1e3) == []  # above 5E/6: grows without bound
