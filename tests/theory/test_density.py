"""solve_density: the physical root of the SI self-consistency condition, to 1e-10."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import brentq

from elastocav import Parameters, get_preset
from elastocav.geometry import cell_radius
from elastocav.kinetics import equilibrium_concentration
from elastocav.theory import density as dens
from elastocav.theory.density import (
    NoCavitationError,
    cumulative_threshold_distribution,
    density_residual,
    density_upper_bound,
    predict_density,
    solve_density,
    solve_density_many,
)
from elastocav.theory.estimates import nucleation_driving_strength

BREAKAGE_PRESETS = ["fig2_breakage", "fig3_breakage", "fig5_double_quench", "fig6_breakage"]


def _paper_F(n, p: Parameters):
    """The SI's F(c(r), t_bar) as a scalar function of r, uncapped (the paper's linear form)."""
    L = float(cell_radius(n))
    c_sat = p.c0 * math.exp(-(p.P_cav_min + p.eta_over_m * n) / p.c_in_kT)
    p_inf = math.exp(p.P_inf / p.c_in_kT)

    def F(r):
        c = p_inf * (
            c_sat
            + p.alpha / (6 * p.D) * (p.R_cav**2 - r**2)
            + p.alpha * L**3 / (3 * p.D) * (1 / p.R_cav - 1 / r)
        )
        return (p.c_in_kT * math.log(c / c_sat) - p.P_cav_min) / p.eta

    return F, L


def reference_residual(n, p: Parameters, cap: bool = True) -> float:
    """Independent implementation: scipy brentq for the kinks of F, scipy.quad between them."""
    F, L = _paper_F(n, p)
    if F(L) <= 0:
        return -1.0
    r0 = brentq(F, p.R_cav, L, xtol=1e-15)
    r1 = brentq(lambda r: F(r) - 1, r0, L, xtol=1e-15) if (cap and F(L) > 1) else L
    value, _ = quad(lambda r: F(r) * r**2, r0, r1, epsabs=0, epsrel=1e-13, limit=500)
    return 4 * math.pi * p.m * (value + (L**3 - r1**3) / 3) - 1


@pytest.mark.parametrize("name", BREAKAGE_PRESETS)
def test_residual_matches_independent_quadrature(name):
    p = get_preset(name)
    for n in [2e-6, 8e-6, 1.5e-5, 6e-5]:
        # both integrate smooth pieces to ~1e-13 (quad's epsrel); allow 1e-11
        assert float(density_residual(n, p)) + 1 == pytest.approx(
            reference_residual(n, p) + 1, rel=1e-11
        )


@pytest.mark.parametrize("name", BREAKAGE_PRESETS)
def test_root_matches_independent_brentq(name):
    p = get_preset(name)
    ref = brentq(lambda n: reference_residual(n, p), 1e-7, p.m, rtol=1e-13)
    # both residuals agree to ~1e-13 and |dG/dlog n| ~ 1-10 near the root, so n agrees to ~1e-12
    assert solve_density(p) == pytest.approx(ref, rel=1e-10)


@pytest.mark.parametrize("name", BREAKAGE_PRESETS)
def test_root_converged_to_requested_tolerance(name):
    p = get_preset(name)
    n = solve_density(p)
    # G changes sign within a relative distance 1e-10 of n: the tolerance the issue asks for
    assert density_residual(n * (1 - 1e-10), p) > 0 > density_residual(n * (1 + 1e-10), p)


def test_quadrature_order_is_converged(monkeypatch):
    p = get_preset("fig2_breakage")
    ns = np.array([3e-6, 1.47e-5, 9e-5])
    coarse = density_residual(ns, p)
    fine_x, fine_w = np.polynomial.legendre.leggauss(2 * dens.QUADRATURE_NODES)
    monkeypatch.setattr(dens, "_GL_X", fine_x)
    monkeypatch.setattr(dens, "_GL_W", fine_w)
    # Gauss-Legendre on a smooth integrand converges exponentially: doubling the nodes changes
    # the integral by round-off only
    assert coarse + 1 == pytest.approx(density_residual(ns, p) + 1, rel=1e-13)


def test_physical_root_is_the_smallest():
    p = get_preset("fig2_breakage")
    n = solve_density(p)
    below = np.geomspace(n * 1e-8, n * (1 - 1e-6), 400)
    assert np.all(density_residual(below, p) > 0)


def test_uncapped_paper_relation_has_spurious_roots_near_small_cells():
    """With the paper's linear F (no cap) the residual turns positive again as L -> R_cav.

    t_bar grows with n (Eq. [bar_t]) and c_sat(t_bar) -> 0, so log(c/c_sat) and the uncapped F blow
    up in small cells. solve_density must not return that root.
    """
    p = get_preset("fig3_breakage")
    n_max = 3 / (4 * math.pi * p.R_cav**3)  # L = R_cav
    n_phys = solve_density(p)
    assert reference_residual(10 * n_phys, p, cap=False) < 0
    assert reference_residual(0.3 * n_max, p, cap=False) < 0
    assert reference_residual(0.6 * n_max, p, cap=False) > 0  # spurious sign change
    assert n_phys < p.m < 0.3 * n_max


def test_independent_of_mesh_size():
    """SI: results do not depend on ell. In the theory ell does not enter at all: this guards that;
    the cell model, where it does enter, is checked in tests/reduced/test_density_dynamic.py."""
    p = get_preset("fig3_breakage")
    values = [solve_density(p.replace(ell=ell, ell_max=ell)) for ell in (0.01, 0.1, 0.5, 0.9)]
    assert values == [values[0]] * 4


def test_constraint_time_and_threshold():
    p = Parameters()
    pred = predict_density(p)
    c_sat = p.c0 - p.alpha * pred.t_bar
    # Eq. [bar_t]: the n-th droplet's equilibrium concentration equals c0 at t_bar
    c_eq = equilibrium_concentration(p.P_cav_min + p.eta_over_m * pred.n, c_sat, p.c_in_kT)
    assert c_eq == pytest.approx(p.c0, rel=1e-12)
    assert pred.t_cav < pred.t_bar < pred.t_final
    # final volume: growth law evaluated at t_final, larger than the paper's dc/(n c_in) minus the
    # material taken before t_cav
    v_approx = p.delta_c / (pred.n * p.c_in)
    assert pred.V_final == pytest.approx(
        v_approx + 4 / 3 * math.pi - p.alpha * pred.t_cav / pred.n, rel=1e-12
    )
    # the paper's approximation puts all the excess material delta_c into the n droplets per volume
    # (conservation: n c_in V = delta_c), and differs from the growth law by V_cav - alpha t_cav/n
    v_paper = 4 / 3 * math.pi * pred.R_final_approx**3
    assert pred.n * p.c_in * v_paper == pytest.approx(p.delta_c, rel=1e-13)
    assert pred.V_final - v_paper == pytest.approx(
        4 / 3 * math.pi * p.R_cav**3 - p.alpha * pred.t_cav / pred.n, rel=1e-9
    )


def test_threshold_distribution_is_the_uniform_cdf_used_by_the_residual():
    """cumulative_threshold_distribution is the CDF of thresholds uniform in [P_cav_min, P_cav_min +
    eta] (Eq. [Cummulative_distribution_SI], capped at 1) in terms of c = c_eq(P), and the residual is
    4 pi m int F(c(r), t_bar) r^2 dr - 1 with exactly this F (scipy quad over the steady profile)."""
    p = get_preset("fig3_breakage")
    c_sat = 0.06
    P = p.P_cav_min + p.eta * np.array([-0.5, 0.0, 0.25, 0.5, 1.0, 2.0])
    F = cumulative_threshold_distribution(c_sat * np.exp(P / p.c_in_kT), c_sat, p)
    assert F == pytest.approx([0.0, 0.0, 0.25, 0.5, 1.0, 1.0], abs=1e-12)
    n = 1e-5
    L = float(cell_radius(n))
    tb = float(dens.t_bar(n, p))
    c_sat_bar = p.c0 - p.alpha * tb

    def integrand(r):
        c = dens.steady_profile(r, tb, n, p)
        return float(cumulative_threshold_distribution(c, c_sat_bar, p)) * r**2

    F_L = cumulative_threshold_distribution(dens.steady_profile(L, tb, n, p), c_sat_bar, p)
    assert 0 < F_L < 1  # the integrand is smooth: quad converges to its tolerance
    value, _ = quad(integrand, p.R_cav, L, epsabs=0, epsrel=1e-12, limit=200)
    assert 4 * math.pi * p.m * value - 1 == pytest.approx(float(density_residual(n, p)), rel=1e-9)


def test_sweep_agrees_with_scalar_calls():
    p = get_preset("fig3_breakage")
    alphas = np.geomspace(1e-7, 1e-3, 9)
    etas = np.array([1e4, 3e5, 1e6]) * p.E
    grid = solve_density_many(p, alpha=alphas[:, None], eta_over_m=etas[None, :])
    assert grid.shape == (9, 3)
    for i, a in enumerate(alphas):
        for j, e in enumerate(etas):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                # same algorithm on a batch: identical up to the root tolerance
                assert grid[i, j] == pytest.approx(
                    solve_density(p.replace(alpha=a, eta_over_m=e)), rel=1e-11
                )
    with pytest.raises(ValueError, match="unknown sweep parameter"):
        solve_density_many(p, alpah=[1.0])
    with pytest.raises(ValueError, match="P_inf"):
        solve_density_many(p, P_inf=[3e5])


@settings(max_examples=25, deadline=None)
@given(log_alpha=st.floats(-8, -2.5), factor=st.floats(1.05, 10.0))
def test_density_increases_with_alpha(log_alpha, factor):
    """n grows with the rate until it reaches the bound n_hi (no depletion: fast quenches), then stays."""
    p = get_preset("fig3_breakage")
    a = 10.0**log_alpha
    n1, n2 = solve_density_many(p, alpha=[a, a * factor])
    bound = density_upper_bound(p)  # independent of alpha
    assert n1 <= n2 <= bound
    assert n2 > n1 or n1 == bound


@settings(max_examples=40, deadline=None)
@given(log_eta=st.floats(2, 12), factor=st.floats(1.05, 10.0))
def test_density_decreases_with_heterogeneity_up_to_1e12_E(log_eta, factor):
    """Monotone in eta/m over 10 decades, and never above the physical bound m (g_max - P_cav_min)/eta
    (issue 12: before the bound, 3e10 E gave 4.2e-7 and 1e11 E gave 1.87e-4 ~ m)."""
    p = get_preset("fig2_breakage")
    e = 10.0**log_eta * p.E
    n1, n2 = solve_density_many(p, eta_over_m=[e, e * factor])
    assert n2 < n1
    for eta_over_m, n in ((e, n1), (e * factor, n2)):
        q = p.replace(eta_over_m=eta_over_m)
        g_max = nucleation_driving_strength(q.c0, q.delta_c, q.c_in_kT)
        assert n <= min(q.m, q.m * (g_max - q.P_cav_min) / q.eta) * (1 + 1e-12)


def test_bound_is_the_no_depletion_limit():
    """A quench too fast (or diffusion too slow) for any depletion: every droplet whose threshold the
    quench reaches cavitates, n = m (g_max - P_cav_min)/eta exactly (analytic limit)."""
    p = Parameters()
    g_max = nucleation_driving_strength(p.c0, p.delta_c, p.c_in_kT)
    n_thr = p.m * (g_max - p.P_cav_min) / p.eta
    for q in (p.replace(alpha=1e308), p.replace(D=1e-300), p.replace(alpha=1e10)):
        assert solve_density(q) == pytest.approx(n_thr, rel=1e-14)
        assert predict_density(q).threshold_limited
    assert not predict_density(p).threshold_limited


def test_dynamic_cell_model_approaches_the_bound_from_below():
    """Peer computation: the dynamic cell model (reduced/) at very heterogeneous meshes, where cells
    are wider than the diffusion length, obeys the same bound and tends to it. Its deficit 1 - n/n_thr
    is the depleted volume fraction, proportional to n: measured 0.064, 0.0070, 0.0007 at eta/m = 1e9,
    1e10, 1e11 E (12 cells, rtol 1e-2; 24 cells, 1e-3 give the same to 3e-4), so it falls tenfold
    per decade; allowed: a factor 8-12 per decade."""
    from elastocav.reduced import solve_density_dynamic

    p = Parameters()
    deficits = []
    for factor in (1e10, 1e11):
        q = p.replace(eta_over_m=factor * p.E)
        bound = density_upper_bound(q)
        assert solve_density(q) == bound  # the theory is at its bound there
        n_dyn = solve_density_dynamic(q, n_cells=12, rtol=1e-2)
        assert n_dyn <= bound
        deficits.append(1 - n_dyn / bound)
    assert 8 < deficits[0] / deficits[1] < 12


def test_homogeneous_limit_matches_the_step_distribution():
    """eta -> 0: all thresholds equal P_cav_min and F is a step at the radius r0 where the profile
    reaches the threshold, so G = 4 pi m (L^3 - r0^3)/3 - 1 (analytic limit, solved here by brentq)."""
    p = Parameters(eta_over_m=1e-300)

    def G(n):
        F, L = _paper_F(n, p)  # huge where positive (eta ~ 1e-304 Pa), but its sign is all we use
        r0 = brentq(F, p.R_cav, L, xtol=1e-15) if F(L) > 0 else L
        return 4 * math.pi * p.m * (L**3 - r0**3) / 3 - 1

    ref = brentq(G, 1e-9, p.m * (1 - 1e-12), rtol=1e-13)
    assert solve_density(p) == pytest.approx(ref, rel=1e-9)


def test_floating_point_range_is_named():
    """Parameters the float format cannot carry through the theory give the parameter and its range
    (issue 12: 'no sign change' RuntimeError before)."""
    p = Parameters()
    with pytest.raises(ValueError, match=r"parameter R_cav=1e\+300 .*allowed range"):
        solve_density(p.replace(R_cav=1e300))
    with pytest.raises(ValueError, match=r"parameter alpha=1e-300 .*allowed range"):
        solve_density(p.replace(alpha=1e-300))
    # slow quenches far below the paper's rates still solve: n ~ alpha/D
    n_slow = [solve_density(p.replace(alpha=a)) for a in (1e-30, 1e-20)]
    assert n_slow[1] / n_slow[0] == pytest.approx(1e10, rel=0.02)


def test_empty_sweep_gives_empty_result():
    assert solve_density_many(Parameters(), alpha=[]).shape == (0,)
    assert solve_density_many(Parameters(), alpha=np.zeros((0, 3))).shape == (0, 3)


def _finite_or_documented(p: Parameters):
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        try:
            pred = predict_density(p)
        except NoCavitationError:
            return None
    assert 0 < pred.n <= density_upper_bound(p) and math.isfinite(pred.R_final) and pred.L > p.R_cav
    return pred


@pytest.mark.parametrize("alpha", [1e-8, 1e-6, 1e-4, 1e-2])
@pytest.mark.parametrize("eta_factor", [1e2, 1e5, 1e9])
def test_extremes_alpha_eta(alpha, eta_factor):
    p = Parameters()
    assert _finite_or_documented(p.replace(alpha=alpha, eta_over_m=eta_factor * p.E)) is not None


@pytest.mark.parametrize("E", [1e3, 3e4, 1e6, 2e6])
def test_extremes_stiffness_cavitate(E):
    assert _finite_or_documented(Parameters().with_stiffness(E)) is not None


def test_too_stiff_matrix_never_cavitates():
    p = Parameters().with_stiffness(10e6)  # P_cav_min = 10 MPa > c_in kT log(c0/(c0-dc)) = 2.85 MPa
    with pytest.raises(NoCavitationError, match="no droplet cavitates"):
        solve_density(p)
    assert solve_density_many(Parameters(), P_cav_min=[10e6], P_inf=[1e6])[0] == 0.0


@pytest.mark.parametrize("ratio", [0.0, 0.5, 0.99, 0.999999])
def test_P_inf_up_to_P_cav_min(ratio):
    p = Parameters()
    pred = _finite_or_documented(p.replace(P_inf=ratio * p.P_cav_min))
    assert pred is not None


def test_no_nan_for_invalid_n():
    with pytest.raises(ValueError, match="parameter n="):
        density_residual([-1.0], Parameters())


def test_paper_relation_without_the_bound_is_kept_for_comparison():
    """bounded=False: the relation as printed. Its root at eta/m = 3e10 E puts t_bar after the end
    of the quench (the n-th threshold is never reached), 900x above the bound; where the bound does
    not bind (the paper's sets) both agree to the root tolerance (their scans differ)."""
    p = Parameters().replace(eta_over_m=3e10 * 186e3)
    n_paper = solve_density(p, bounded=False)
    assert abs(float(density_residual(n_paper, p))) < 1e-9
    assert float(dens.t_bar(n_paper, p)) > p.t_final
    assert n_paper > 100 * solve_density(p) == 100 * density_upper_bound(p)
    for name in BREAKAGE_PRESETS:
        q = get_preset(name)
        assert solve_density(q, bounded=False) == pytest.approx(solve_density(q), rel=1e-11)
