"""Dynamic density of cavitated droplets: root condition, comparison with the SI theory, trends, extremes."""

import math

import pytest

from elastocav import Parameters, get_preset
from elastocav.reduced import (
    InnerBoundary,
    density_dynamic_details,
    simulate_cell,
    solve_density_dynamic,
)
from elastocav.theory import solve_density

# Coarse settings for trend and extreme tests: 16 cells and rtol 1e-2 are within 1% of the converged
# density on the paper's presets (bench/bench_reduced.py), far below the factor-1.4 steps of the trends.
COARSE = {"n_cells": 16, "rtol": 1e-2}


def _theory_density(params: Parameters) -> float:
    return solve_density(params)


def test_root_gives_one_expected_crossing_and_details_are_consistent():
    params = get_preset("fig2_breakage")
    d = density_dynamic_details(params)
    res = simulate_cell(params, d.n, n_cells=d.n_cells, rtol=d.rtol)
    # brentq stops at 1e-4 in log n; N_max changes by ~3 times that per unit log n
    assert res.N_max[-1] == pytest.approx(1.0, abs=2e-3)
    assert d.t_cav < d.t_bind <= res.times[-1]
    assert d.r.shape == d.c.shape == (d.n_cells,)
    assert (d.r[0] >= d.R_bind * (1 - 1e-12)) and (d.r[-1] < d.L)
    assert d.c.min() > 0.0
    # the half-resolution root differs by < 2% (measured 0.7%): the fine one is well inside 1%
    assert d.error_estimate < 0.02
    assert d.n == pytest.approx(solve_density_dynamic(params), rel=1e-12)


@pytest.mark.parametrize("preset", ["fig2_breakage", "fig3_breakage"])
def test_dynamic_density_against_the_si_theory(preset):
    params = get_preset(preset)
    n_theory = _theory_density(params)
    n_fixed = solve_density_dynamic(params, inner=InnerBoundary.FIXED_AT_R_CAV)
    n_moving = solve_density_dynamic(params)
    ratio_fixed, ratio_moving = n_fixed / n_theory, n_moving / n_theory
    print(
        f"{preset}: n_theory={n_theory:.4g}, fixed absorber {n_fixed:.4g} (ratio {ratio_fixed:.3f}),"
        f" moving {n_moving:.4g} (ratio {ratio_moving:.3f})"
    )
    # With the absorber held at R_cav the cell is the SI's, except that its profile is the simulated
    # one at the worst time instead of the steady one at t_bar: same condition, same F, same n up to
    # transient vs steady and t_bar vs the maximum over time. A growing droplet depletes its cell
    # faster than one held at R_cav: fewer crossings at a given n, a smaller root. These ratios are
    # model differences, deterministic; measured at the default resolution (24 cells, rtol 1e-3) and,
    # in brackets, at 48 cells and rtol 1e-4: fixed 1.1235 (1.1195) fig2, 1.1069 (1.1027) fig3;
    # moving 0.5210 (0.5194) fig2, 0.4391 (0.4379) fig3. The resolution moves them by <= 0.4 %; 2 %
    # (5x that) bounds the discretisation error, so a larger change is a change of the model.
    fixed, moving = MEASURED_RATIOS[preset]
    assert ratio_fixed == pytest.approx(fixed, rel=0.02)
    assert ratio_moving == pytest.approx(moving, rel=0.02)
    assert n_moving < n_fixed


#: n_dynamic / n_theory (fixed absorber, moving absorber) at the default resolution; see above.
MEASURED_RATIOS = {"fig2_breakage": (1.1235, 0.5210), "fig3_breakage": (1.1069, 0.4391)}


def test_density_increases_with_the_quench_rate():
    params = get_preset("fig3_breakage")
    n = [
        solve_density_dynamic(params.replace(alpha=f * params.alpha), **COARSE) for f in (0.5, 1, 2)
    ]
    # measured 2.64e-6, 3.86e-6, 5.58e-6: each doubling of alpha raises n by ~45%
    assert n[0] < n[1] < n[2]


def test_density_decreases_with_heterogeneity():
    params = get_preset("fig3_breakage")
    n = [
        solve_density_dynamic(params.replace(eta_over_m=f * params.eta_over_m), **COARSE)
        for f in (0.5, 1, 2)
    ]
    # measured 5.96e-6, 3.86e-6, 2.48e-6
    assert n[0] > n[1] > n[2]


@pytest.mark.parametrize(
    "change",
    [
        {"alpha": 1.864e-7},  # 100 times slower quench (t_final ~ 8.5e4 s)
        {"alpha": 1.864e-3},  # 100 times faster (t_final ~ 8.5 s)
        {"eta_over_m": 3e5 * 186e3 * 1e-3},  # nearly homogeneous mesh: n close to m
        {"eta_over_m": 3e5 * 186e3 * 1e3},  # very heterogeneous: very few cavitate
    ],
)
def test_extreme_parameters_give_finite_densities(change):
    params = get_preset("fig3_breakage").replace(**change)
    n = solve_density_dynamic(params, **COARSE)
    # the root always lies in (0, m]: a cell of volume 1/m holds one nucleated droplet on average
    assert math.isfinite(n) and 0.0 < n <= params.m


@pytest.mark.parametrize("L_over_R_cav", [1.5, 3.0, 5.0])
@pytest.mark.parametrize("inner", list(InnerBoundary))
def test_small_cells_give_finite_results(L_over_R_cav, inner):
    params = get_preset("fig3_breakage")
    n = 3.0 / (4.0 * math.pi * (L_over_R_cav * params.R_cav) ** 3)
    res = simulate_cell(params, n, inner=inner, **COARSE)
    assert res.stop_reason == "t_end reached"
    assert res.balance_error < 1e-10
    assert math.isfinite(res.N_max[-1]) and math.isfinite(res.R[-1])
    # The held droplet can only take what the field gives while c stays >= c_final = c0 - delta_c:
    # at most delta_c (V_cell - V_cav). Reaching R_cav needs c_in (V_cav - V_ell), so cells with
    # delta_c (V_cell - V_cav) < c_in V_cav cannot cavitate (L = 1.5 and 3 R_cav); the central
    # droplet then caps c below c_eq(P_cav_min) and nothing else crosses either.
    V_cav = 4 * math.pi / 3 * params.R_cav**3
    if params.delta_c * (1 / n - V_cav) < params.c_in * V_cav:
        assert math.isnan(res.t_cav)
        assert res.N_max[-1] == 0.0
    else:  # L = 5 R_cav: material suffices (measured: cavitation at ~460-490 s)
        assert res.t_cav < res.times[-1]


@pytest.mark.parametrize(
    ("kwargs", "name"), [({"n_cells": 4}, "n_cells="), ({"rtol": 1.0}, "rtol=")]
)
def test_bad_resolution_is_refused(kwargs, name):
    with pytest.raises(ValueError, match=name):
        solve_density_dynamic(Parameters(), **kwargs)


def test_mesh_size_barely_matters():
    """SI: results do not depend on ell. In the cell model ell enters through the mesh-held radius
    before cavitation only; measured: n = 3.863e-6 ... 3.838e-6 um^-3 for ell = 0.05 ... 0.6 um
    (0.64 %). Same grid for every ell, so discretisation errors cancel; 2 % is three times that."""
    from elastocav import get_preset
    from elastocav.reduced import solve_density_dynamic

    p = get_preset("fig3_breakage")
    values = [
        solve_density_dynamic(p.replace(ell=e, ell_max=e), n_cells=16, rtol=1e-2)
        for e in (0.05, 0.6)
    ]
    assert abs(values[1] / values[0] - 1) < 0.02
