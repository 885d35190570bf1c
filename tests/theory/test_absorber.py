"""The grown-absorber density model (elastocav.theory.absorber): its limits and its consistency.

The comparison with the 3D reference ensemble (out-of-sample points) is in
tests/theory/test_absorber_ensemble.py.
"""

import itertools

import numpy as np
import pytest

from elastocav.geometry import sphere_volume
from elastocav.parameters import Parameters
from elastocav.presets import get_preset
from elastocav.theory import (
    DENSITY_MODELS,
    NoCavitationError,
    predict_density,
    solve_density,
    solve_density_absorber,
    solve_density_absorber_many,
)
from elastocav.theory.absorber import (
    ABSORBED_FRACTION,
    final_mean_volume,
    generation_densities,
    kinetic_cavitation_time,
)
from elastocav.theory.density import density_upper_bound, first_cavitation_time


@pytest.mark.parametrize("name", ["fig2_breakage", "fig3_breakage", "fig5_double_quench"])
def test_no_absorbed_excess_is_the_si_theory(name):
    # phi = 0 in Eq. [A2] leaves R_abs = R_cav: the SI relation itself, to the root tolerance 1e-12
    p = get_preset(name)
    assert solve_density_absorber(p, phi=0.0) == pytest.approx(solve_density(p), rel=1e-10)


def test_a_grown_absorber_suppresses_cavitation():
    # a larger absorber depletes the far wall of the cell more: n falls monotonically with phi
    p = get_preset("fig3_breakage")
    n = [solve_density_absorber(p, phi=phi) for phi in (0.0, 0.1, 0.2, 0.4)]
    assert all(b < a for a, b in itertools.pairwise(n))
    # the cell model (absorber moving with R(t)) halves the SI n; the calibrated phi lies between
    assert 0.4 < n[2] / n[0] < 0.8


def test_neo_hookean_every_nucleated_droplet_grows():
    p = get_preset("fig2_neo_hookean")
    assert predict_density(p, model="absorber").n == p.m


def test_no_depletion_limit_is_the_threshold_bound():
    # D -> 0: the profile cannot deplete anything before the quench ends, every droplet whose
    # threshold the quench reaches cavitates (the bound of the SI theory, unchanged by the absorber)
    p = get_preset("fig2_breakage").replace(D=1e-12)
    assert solve_density_absorber(p) == pytest.approx(density_upper_bound(p), rel=1e-12)


def test_no_cavitation_raises():
    with pytest.raises(NoCavitationError):
        solve_density_absorber(Parameters().with_stiffness(1e7))


def test_faster_cooling_gives_more_droplets():
    p = get_preset("fig3_breakage")
    alphas = np.geomspace(1e-6, 1e-4, 6)
    n = solve_density_absorber_many(p, alpha=alphas)
    assert np.all(np.diff(n) > 0)


def test_sweep_matches_single_points():
    p = get_preset("fig2_breakage")
    eta = np.array([1e4, 1e5, 1e6]) * p.E
    n = solve_density_absorber_many(p, eta_over_m=eta)
    single = [solve_density_absorber(p.replace(eta_over_m=e)) for e in eta]
    np.testing.assert_allclose(n, single, rtol=1e-12)


def test_final_volume_is_the_material_balance():
    # Neo-Hookean (no small droplets left) with fast diffusion (<Delta> -> 0): all material above
    # c_eq(5E/6) at the end of the quench is in the n = m droplets
    p = get_preset("fig2_neo_hookean").replace(D=1e12)
    p_eq = np.exp(5.0 / 6.0 * p.E / p.c_in_kT)
    expected = (p.c0 - p_eq * (p.c0 - p.delta_c)) / (p.m * p.c_in)
    assert final_mean_volume(p.m, p) == pytest.approx(expected, rel=1e-9)


def test_final_volume_below_the_paper_estimate():
    # the dilute phase keeps c_eq(P_inf) > c0 - delta_c plus the profile, the small droplets hold
    # a little: the final volume is below delta_c/(n c_in) and above V_cav
    p = get_preset("fig2_breakage")
    pred = predict_density(p, model="absorber")
    assert sphere_volume(p.R_cav) < pred.V_final < p.delta_c / (pred.n * p.c_in)
    assert 0.85 < pred.V_final * pred.n * p.c_in / p.delta_c < 0.97


def test_unknown_model_names_the_allowed_ones():
    with pytest.raises(ValueError, match=r"model='lattice'.*si, absorber"):
        predict_density(Parameters(), model="lattice")
    assert DENSITY_MODELS[0] == "si" and "absorber" in DENSITY_MODELS


def test_default_model_is_the_si_theory():
    p = get_preset("fig3_breakage")
    assert predict_density(p).n == solve_density(p)


def test_absorbed_fraction_is_a_fraction():
    assert 0.0 < ABSORBED_FRACTION < 1.0


def test_a_rate_increase_cavitates_a_new_generation():
    # Fig. 5: the fourfold rate at 960 s steepens the profile around the grown droplets enough to
    # exceed thresholds again (the 3D solver finds a second generation there, BOARD/ensemble);
    # the first generation is the single-rate density of the first rate
    p = get_preset("fig5_double_quench")
    n1, n2 = generation_densities(p)
    assert n1 == pytest.approx(solve_density_absorber(p.replace(rate_changes=())), rel=1e-12)
    assert n2 > 1.1 * n1
    assert predict_density(p, model="absorber").n == n2


def test_a_rate_decrease_adds_no_generation():
    p = get_preset("fig3_breakage")
    slower = p.replace(rate_changes=((0.5 * p.t_final, 0.5 * p.alpha),))
    assert generation_densities(slower) == (solve_density_absorber(slower),)


def test_kinetic_cavitation_is_later_than_the_quasi_static_one():
    # diffusion-limited growth lags the ramp; with fast diffusion it follows it (the SI's t_cav)
    p = get_preset("fig2_breakage")
    t_si = first_cavitation_time(p)
    assert kinetic_cavitation_time(p) > t_si
    assert kinetic_cavitation_time(p.replace(D=1e6)) == pytest.approx(t_si, rel=2e-2)
