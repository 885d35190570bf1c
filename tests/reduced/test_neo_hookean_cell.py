"""The cell model with the Neo-Hookean law: n = m from its own crossing count, and the growth of
one droplet in its share 1/m of the volume (theory: theory/neo_hookean.py)."""

import math

import pytest
from scipy.optimize import brentq

from elastocav import get_preset
from elastocav.reduced import density_dynamic_details, simulate_cell
from elastocav.theory import predict_density

NH = get_preset("fig3_neo_hookean")


def _cell_end_state_radius(p, n):
    """The cell's quasi-static end: its field (r > R, volume 1/n - V) at c_eq(P(R), c_final).

    Unlike the 3D solver's point droplets (theory.quasi_static_final_radius) the cell's droplet
    excludes its volume from the field, so the dilute material that it displaces is in the droplet.
    """
    V0 = 4 / 3 * math.pi * p.ell**3
    total = p.c0 * (1 / n - V0) + p.c_in * V0

    def balance(R):
        V = 4 / 3 * math.pi * R**3
        c_eq = p.c_final * math.exp(float(p.material.pressure(R)) / p.c_in_kT)
        return c_eq * (1 / n - V) + p.c_in * V - total

    return brentq(balance, p.R_cav, 20.0, xtol=1e-12)


def test_the_cell_counts_n_equal_m():
    """One crossing per cell happens at n = m less the cell's own droplet: every droplet grows."""
    details = density_dynamic_details(NH, n_cells=24, rtol=1e-3)
    # measured 1 - 5e-5 (the central droplet's volume at the binding time leaves m (1/n - V) = 1)
    assert details.n == pytest.approx(NH.m, rel=1e-4)
    assert details.n == pytest.approx(predict_density(NH).n, rel=1e-4)


@pytest.mark.parametrize(("alpha_factor", "rel"), [(1.0, 0.01), (0.25, 0.0025)])
def test_growth_approaches_the_cells_end_state_as_the_quench_slows(alpha_factor, rel):
    p = NH.replace(alpha=alpha_factor * NH.alpha)
    run = simulate_cell(p, p.m, n_cells=24, rtol=1e-4)
    R_end = _cell_end_state_radius(p, p.m)
    # measured: 0.67 % below at the Fig. 3 rate, 0.16 % at a quarter of it (the droplet lags behind
    # the quench by its diffusion time); the bounds are about 1.3-1.5 times the measurement
    assert run.R[-1] < R_end and run.R[-1] == pytest.approx(R_end, rel=rel)
    assert run.balance_error < 1e-12  # conservative scheme: round-off
    # 8.12 / 8.16 um against the growth law's 7.99 um: the cell's droplet displaces dilute
    # material (+1.8 % in R), more than the c_eq(P) > c_sat left dissolved takes away
    assert run.R[-1] > predict_density(p).R_final
