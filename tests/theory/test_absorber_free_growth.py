"""The free-growth absorber (Eq. [A2g], density model ``"free_growth"``): its pieces against
independent computations, its limits, and its out-of-sample score on the reference ensemble.

Out-of-sample: no constant of Eq. [A2g] is fitted (the growth law and the cavitation window are
the paper's Eq. [radial_dynamics] and the SI's Eq. [bar_t]); [A5]'s polydispersity and [A7]'s phi
are the absorber model's, fitted on batch 1's fit points. The form was chosen after the 3D time
series of batch 1's and batch 2's large-gap test points (br17, br42) had been looked at
(docs/beyond_si_theory.md), so the test points are out of sample for its constants, not for its
form. Tolerances as in tests/theory/test_absorber_batch2.py: the issue's targets plus the
reference's sampling error (worst point target + 2.5 se; median target + 0.674 median(se); se of R:
hypot(se(R), se(n)/3)); and a chi-square check that needs no target: for a model without a
systematic error the test points' (log error / se)^2 sum to a chi-square variable of N degrees of
freedom (its 99 % quantile; the se are conservative, Poisson floors, so the sum sits below N).
"""

import math

import numpy as np
import pytest
from scipy import integrate, stats

import elastocav.theory.absorber as absorber_module
from elastocav import get_preset
from elastocav.ensemble import load_reference_ensemble
from elastocav.geometry import sphere_volume
from elastocav.theory import DENSITY_MODELS, predict_density
from elastocav.theory.absorber import (
    POLYDISPERSITY,
    final_mean_volume,
    free_growth_residual,
    free_growth_volume,
    generation_densities,
    generation_radii,
    mean_radius,
    solve_density_absorber,
    solve_density_absorber_many,
)
from elastocav.theory.density import _Arrays, _residual, first_cavitation_time, t_bar

ENSEMBLE = load_reference_ensemble()
TEST = ENSEMBLE.select(split="test")
BREAKAGE = ENSEMBLE.select(kind="breakage")


def _free_growth_volume_by_ode(params, n):
    """Eq. [A2g] from scratch: R dR/dt = D (c0 - p_inf c_sat(t)) / c_in integrated by solve_ivp
    from each cavitation time t_c in [t_cav, t_bar] to t_bar, its volume averaged over t_c by quad."""
    t0, t1 = first_cavitation_time(params), float(t_bar(n, params))
    p_inf = math.exp(params.P_inf / params.c_in_kT)

    def volume(t_c):
        def rhs(t, y):
            return [
                params.D
                * (params.c0 - p_inf * (params.c0 - params.alpha * t))
                / (y[0] * params.c_in)
            ]

        sol = integrate.solve_ivp(rhs, (t_c, t1), [params.R_cav], rtol=1e-11, atol=1e-12)
        return float(sphere_volume(sol.y[0, -1]))

    mean, _ = integrate.quad(volume, t0, t1, epsabs=0.0, epsrel=1e-10, limit=200)
    return mean / (t1 - t0)


@pytest.mark.parametrize("point_id", ["br17", "br42", "br10", "br12"])
def test_the_volume_is_the_mean_of_freely_grown_droplets(point_id):
    params = ENSEMBLE.point(point_id).params
    n = predict_density(params, model="free_growth").n
    expected = _free_growth_volume_by_ode(params, n)
    got = float(free_growth_volume(n, _Arrays.of(params), params.c_in))
    # solve_ivp at rtol 1e-11 and quad at 1e-10; the 32-node quadrature is below 1e-11
    assert got == pytest.approx(expected, rel=1e-8)


def test_scalar_and_vectorised_paths_agree():
    params = get_preset("fig3_breakage")
    a = _Arrays.of(params)
    n = np.geomspace(1e-7, 1e-4, 7)
    together = free_growth_volume(n, a, params.c_in)
    one_by_one = [float(free_growth_volume(x, a, params.c_in)) for x in n]
    np.testing.assert_allclose(together, one_by_one, rtol=1e-13)
    sweep = solve_density_absorber_many(
        params, absorber="free_growth", alpha=params.alpha * np.array([0.5, 1.0, 2.0])
    )
    single = [
        solve_density_absorber(params.replace(alpha=params.alpha * f), absorber="free_growth")
        for f in (0.5, 1.0, 2.0)
    ]
    np.testing.assert_allclose(sweep, single, rtol=1e-10)  # the root tolerance 1e-12


def test_no_growth_in_the_window_is_the_si_theory():
    # the grown volume scales with 1/c_in: an absorber that cannot grow is the SI's R_cav
    params = get_preset("fig2_breakage")
    a = _Arrays.of(params)
    n = np.geomspace(1e-7, 1e-4, 9)
    np.testing.assert_allclose(
        free_growth_volume(n, a, c_in=1e30), sphere_volume(params.R_cav), rtol=1e-12
    )
    np.testing.assert_allclose(
        free_growth_residual(n, a, c_in=1e30), _residual(n, a), rtol=1e-12, atol=1e-12
    )


def test_quadrature_has_converged(monkeypatch):
    before = [solve_density_absorber(p.params, absorber="free_growth") for p in BREAKAGE]
    x, w = np.polynomial.legendre.leggauss(128)
    monkeypatch.setattr(absorber_module, "_GROWTH_X", 0.5 * (x + 1.0))
    monkeypatch.setattr(absorber_module, "_GROWTH_W", 0.5 * w)
    monkeypatch.setattr(absorber_module, "_GROWTH_X_LIST", (0.5 * (x + 1.0)).tolist())
    monkeypatch.setattr(absorber_module, "_GROWTH_W_LIST", (0.5 * w).tolist())
    after = [solve_density_absorber(p.params, absorber="free_growth") for p in BREAKAGE]
    np.testing.assert_allclose(before, after, rtol=1e-10)


def test_common_threshold_gives_m_and_unknown_closure_is_refused():
    params = get_preset("fig2_neo_hookean")
    assert predict_density(params, model="free_growth").n == params.m
    assert "free_growth" in DENSITY_MODELS
    with pytest.raises(ValueError, match="parameter absorber='nope' outside the allowed range"):
        solve_density_absorber(get_preset("fig2_breakage"), absorber="nope")


def _grown_over_fraction(p) -> tuple[float, float]:
    """(free growth's grown volume / the fraction closure's, gap share) at the absorber's n."""
    from elastocav.theory.absorber import absorber_radius, excess_at_t_bar

    params = p.params
    a = _Arrays.of(params)
    n = predict_density(params, model="absorber").n
    v_cav = sphere_volume(params.R_cav)
    grown = float(free_growth_volume(n, a, params.c_in)) - v_cav
    fraction = float(sphere_volume(absorber_radius(n, a, params.c_in))) - v_cav
    s_gap = -params.c0 * math.expm1(-(params.P_cav_min - params.P_inf) / params.c_in_kT)
    return grown / fraction, s_gap / (float(excess_at_t_bar(n, a)) - s_gap)


#: Where the ramp-dominated bound below fails: found on batch 5's fresh points (2026-12-22).
RAMP_BOUND_EXCEPTIONS = {"br38": "dense, fast quench (n 5.6e-5): grown / fraction 0.36"}


def test_the_absorber_grows_less_than_the_fraction_closure_where_the_gap_dominates():
    # the mechanism (docs/beyond_si_theory.md): where the excess at the first cavitation (the gap
    # part) dominates the ramp's, the free growth over the short window is a fraction of phi s/n;
    # where the ramp dominates the two closures were within 50 % (at the absorber model's n) on
    # batches 1-4, the points the bound was read from; batch 5 found an exception
    for p in BREAKAGE:
        if p.id in RAMP_BOUND_EXCEPTIONS:
            continue
        ratio, gap_share = _grown_over_fraction(p)
        # the fraction closure's grown volume is linear in phi, so the bounds, read at phi 0.182
        # (0.8 and 0.8-1.6), scale with 0.182 / phi (0.60 and 0.60-1.21 at 0.241, 0.69 and
        # 0.69-1.39 at 0.210)
        scale = 0.182 / absorber_module.ABSORBED_FRACTION
        if gap_share > 2.0:  # br06 br10 br13 br17 br32 br39 br42: 0.05-0.42 at phi 0.241
            assert ratio < 0.8 * scale, p.id
        elif gap_share < 0.25:  # 0.65-1.06 at phi 0.241 (0.86-1.52 at phi 0.182)
            assert 0.8 * scale < ratio < 1.6 * scale, p.id


@pytest.mark.parametrize("point_id", list(RAMP_BOUND_EXCEPTIONS))
@pytest.mark.xfail(strict=True, reason="the ramp-dominated bound fails there (batch 5)")
def test_ramp_bound_exception_is_still_one(point_id):
    ratio, gap_share = _grown_over_fraction(ENSEMBLE.point(point_id))
    scale = 0.182 / absorber_module.ABSORBED_FRACTION
    assert gap_share < 0.25
    assert 0.8 * scale < ratio < 1.6 * scale


def _errors(model, observable, points=TEST):
    e, se = [], []
    for p in points:
        pred = predict_density(p.params, model=model)
        value = pred.n if observable == "n" else pred.R_final
        e.append(value / getattr(p, observable) - 1.0)
        se.append(p.n_se if observable == "n" else np.hypot(p.R_mean_se, p.n_se / 3.0))
    return np.array(e), np.array(se)


def test_the_test_points_were_not_fitted():
    assert len(TEST) == 40 and {p.batch for p in TEST} == {1, 2, 5, 7}
    assert all(p.split == "test" for p in TEST)


@pytest.mark.parametrize("observable", ["n", "R_mean"])
def test_out_of_sample_errors_within_target_plus_sampling_error(observable):
    e, se = _errors("free_growth", observable)
    worst_target, median_target = (0.10, 0.05) if observable == "n" else (0.04, 0.02)
    bad = [
        (p.id, f"{x:+.1%}")
        for p, x, s in zip(TEST, e, se, strict=True)
        if abs(x) > worst_target + 2.5 * s
    ]
    assert not bad, f"{observable}: points beyond target + 2.5 se: {bad}"
    assert np.median(np.abs(e)) <= median_target + 0.674 * np.median(se)


#: The chi-square check's level: for a model without systematic error the sum exceeds this
#: quantile in 1 % of draws of the references.
CHI2_LEVEL = 0.99


def _chi2(model, observable):
    e, se = _errors(model, observable)
    return float(np.sum((np.log1p(e) / se) ** 2)), stats.chi2.ppf(CHI2_LEVEL, len(TEST))


@pytest.mark.parametrize(
    "observable",
    [
        # batch 5's fresh points took n's sum from 35.4 (20 points, of 37.6) to 56.5 (30, of
        # 50.9): free_growth is high at 9 of the 10 (-3.5 .. +16.6 %, median +7.4 %); with batch
        # 6's seeds (se 5 % everywhere) 84.8
        pytest.param(
            "n",
            marks=pytest.mark.xfail(strict=True, reason="free_growth's n is high on batch 5"),
        ),
        # against batch 4's periodic references (2026-12-22) free_growth's R is low by a median
        # 3 % (its n high by 7 %): a systematic error that the no-flux references hid (their walls
        # raised n and lowered R by the same order, docs/reference_ensemble.md)
        pytest.param(
            "R_mean",
            marks=pytest.mark.xfail(strict=True, reason="free_growth's R is systematically low"),
        ),
    ],
)
def test_no_systematic_error_beyond_the_sampling_error(observable):
    chi2, limit = _chi2("free_growth", observable)  # batch 6's file: 84.8 (n), 100.5 (R) of 50.9
    assert chi2 <= limit, (observable, chi2)


def test_the_chi_square_check_can_fail():
    # the SI theory fails it by far; the absorber model's R (br17 +17 %, br39 +10 %, br42 +20 %,
    # br11 +6 %) fails it too (44.6 of 37.6 when written; 56.4 on batch 4's periodic file)
    assert _chi2("si", "n")[0] > 10 * _chi2("si", "n")[1]
    chi2, limit = _chi2("absorber", "R_mean")
    assert chi2 > limit


def _uptake_errors(screened):
    """R of Eqs. [A4]-[A5] at the 3D n (n's error removed) against the 3D R, every Breakage point."""
    e, se = [], []
    for p in BREAKAGE:
        V = final_mean_volume(p.n, p.params, screened=screened)
        e.append(float(mean_radius(V)) / p.R_mean - 1.0)
        se.append(p.R_mean_se)
    return np.array(e), np.array(se)


#: Where [A4u] at the 3D n misses the R target: found on batch 5's fresh points (2026-12-22).
UPTAKE_EXCEPTIONS = {"br44": "the gap point of gap ratio 14.5: -4.5 % (se 0.4 %)"}


def test_the_unscreened_uptake_gives_the_final_radius_at_the_3d_density():
    # [A4u] at the 3D n: within the R target (4 %) at every Breakage point of batches
    # 1-4 (-3.1 % at most, median -0.5 %, on batch 4's periodic references) and at 9 of batch
    # 5's 10 (UPTAKE_EXCEPTIONS). It is slightly low where the 3D R
    # is sharpest (br03, br11, br39: -2.6 to -3.1 % at se 0.4-1.1 %; within 2.5 se everywhere on
    # the no-flux references). The cell-screened uptake of [A4] is 7 % too large at br03 (fit;
    # D t_final / L^2 of 2-10), where the unscreened one is -2.8 %.
    e, _ = _uptake_errors(screened=False)
    bad = [
        (p.id, f"{x:+.1%}")
        for p, x in zip(BREAKAGE, e, strict=True)
        if abs(x) > 0.04 and p.id not in UPTAKE_EXCEPTIONS
    ]
    assert not bad
    assert {p.id for p, x in zip(BREAKAGE, e, strict=True) if abs(x) > 0.04} == set(
        UPTAKE_EXCEPTIONS
    )
    screened, _ = _uptake_errors(screened=True)
    br03 = [p.id for p in BREAKAGE].index("br03")
    assert screened[br03] > 0.04 and abs(e[br03]) < screened[br03]


def test_its_worst_case_beats_the_fraction_closure_out_of_sample():
    # batch 4 (periodic references), 20 test points: worst |error| n 24.8 % (br31) against the
    # absorber model's 34.8 % (br42), R 7.5 % against 15.2 %
    for observable in ("n", "R_mean"):
        new, _ = _errors("free_growth", observable)
        old, _ = _errors("absorber", observable)
        assert np.max(np.abs(new)) < np.max(np.abs(old))


@pytest.mark.xfail(strict=True, reason="free_growth's median n error exceeds the absorber model's")
def test_its_median_beats_the_fraction_closure_out_of_sample():
    # true on the no-flux references; on batch 4's periodic ones the median |error| of n is
    # 6.3 % for free_growth against 4.9 % for the absorber model (refitted phi 0.241); R 2.8
    # against 1.5 %; on batch 6's (30 test points, phi 0.210) 6.9 % against 5.5 %, R 2.7 / 1.8 %
    for observable in ("n", "R_mean"):
        new, _ = _errors("free_growth", observable)
        old, _ = _errors("absorber", observable)
        assert np.median(np.abs(new)) <= np.median(np.abs(old))


def test_neo_hookean_differs_only_in_the_uptake():
    # one growth threshold: n = m for both models; the final radius differs by the uptake only
    nh = ENSEMBLE.point("nh_fig2").params
    free, fraction = (predict_density(nh, model=m) for m in ("free_growth", "absorber"))
    assert free.n == fraction.n == nh.m
    assert free.V_final == final_mean_volume(nh.m, nh, screened=False)
    assert fraction.V_final == final_mean_volume(nh.m, nh, screened=True)


def test_one_generation_keeps_the_mean_volume_radius():
    # [A5g] applies only where a rate increase started a generation; elsewhere R is [A5]'s
    for point_id in ("br00", "br17", "multi_fast_slow"):
        params = ENSEMBLE.point(point_id).params
        pred = predict_density(params, model="free_growth")
        assert pred.R_final == float(mean_radius(final_mean_volume(pred.n, params, screened=False)))


def test_generations_mean_radius_against_3d():
    # the two protocols with a second generation are fit points (no test point has one): no
    # constant of [A5g] was fitted on them; tolerance as for the test points, target 4 % + 2.5 se.
    # The mean-volume radius of [A5] (+36 % for the triple quench) fails it.
    for point_id in ("multi_fig5_double", "multi_si_triple"):
        p = ENSEMBLE.point(point_id)
        pred = predict_density(p.params, model="free_growth")
        se = np.hypot(p.R_mean_se, p.n_se / 3.0)
        assert abs(pred.R_final / p.R_mean - 1.0) <= 0.04 + 2.5 * se, point_id
        assert len(generation_densities(p.params, absorber="free_growth", screened=False)) > 1
    p = ENSEMBLE.point("multi_si_triple")
    mean_volume = float(mean_radius(final_mean_volume(p.n, p.params, screened=False)))
    assert abs(mean_volume / p.R_mean - 1.0) > 0.04 + 2.5 * np.hypot(p.R_mean_se, p.n_se / 3.0)


@pytest.mark.xfail(strict=True, reason="generation 1 is 5.3 % below the periodic 3D boxes' radius")
def test_generation_radii_follow_the_3d_generations():
    # the 3D droplets of each generation (cavitation time before / after the rate increase at
    # 960 s), all seeds of the shipped point, against generation_radii: Fig. 5's two generations
    # within 5 %. Why 5 %: ~2.5 seed-to-seed standard errors of the 3D generation means (1.8 %
    # each, 4 seeds; 197 and 66 droplets), as the other ensemble checks here use 2.5 se. A fit
    # point: an in-sample check of [A5g]'s form, not out of sample. Passed on the no-flux
    # references (3D 8.41 and 4.85 um); fails on batch 4's periodic ones (3D 8.66 and 4.79 um,
    # model 8.20 and 5.00 um: -5.3 % and +4.6 %), the first generation sharing free_growth's
    # systematic R deficit (test_no_systematic_error_beyond_the_sampling_error).
    p = ENSEMBLE.point("multi_fig5_double")
    times = np.concatenate([r["cavitation_times"] for r in p.record["runs"]])
    radii = np.concatenate([r["radii"] for r in p.record["runs"]])
    measured = [radii[times < 960.0].mean(), radii[times >= 960.0].mean()]
    densities = generation_densities(p.params, absorber="free_growth", screened=False)
    model = np.asarray(generation_radii(p.params, densities)) * (1.0 - POLYDISPERSITY**2)
    np.testing.assert_allclose(model, measured, rtol=0.05)
