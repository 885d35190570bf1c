"""Density model ``"cell"`` (elastocav.reduced.calibrated) against the 3D runs it was NOT fitted
to: the 30 test points of the shipped reference ensemble (periodic boxes): the 20 of batches 1-4
and the 10 fresh ones of batch 5, which no model's form was chosen on (the buffered cell's form
was chosen after its errors at six of the first 20 had been seen). Only the 16 single-rate
Breakage fit points entered the fit of CELL_GEOMETRY_FACTOR.

Tolerances as tests/theory/test_absorber_ensemble.py argues them: each point within the issue's
target plus 2.5 of its relative standard error se (5.1-7.9 % at the test points), the median
within the target plus the median |e| of pure sampling noise (0.674 median(se)); for R the
standard error hypot(se(R), se(n)/3). Beyond that, the claim the model makes: its scatter about
the 3D answers is the references' own sampling, so the chi-square of z = e/se over the test
points stays below its 99 % quantile (20 dof: 37.6; on batches 1-4's 19 threshold-law test
points and the Neo-Hookean one, where every model gives n = m, measured 16.8 against the
references of batch 4 and 34.7 against batch 6's, whose standard errors are 5 % instead of
5-8 %). On the fresh batch 5 that claim fails (chi^2 32.7 for 10 dof, 99 % quantile 23.2; br44
-19.4 % at se 4.7 %, br47 -11.3 %, the two gap points): a strict xfail records it.
"""

import functools
import math

import numpy as np
import pytest
from scipy.stats import chi2

from elastocav import get_preset
from elastocav.app.error_map import params_key
from elastocav.ensemble import load_reference_ensemble
from elastocav.reduced import CELL_GEOMETRY_FACTOR, cell_density, density_fast
from elastocav.reduced.calibrated import predict_density_cell
from elastocav.theory import predict_density

ENSEMBLE = load_reference_ensemble()
TEST = ENSEMBLE.select(split="test")
EARLIER_TEST = [p for p in TEST if p.batch < 5]
FRESH_TEST = ENSEMBLE.select(batch=5)
FIT = [p for p in ENSEMBLE.select(split="fit") if p.kind == "breakage"]


@functools.cache
def _n_cell(point_id: str) -> float:
    return cell_density(next(p for p in ENSEMBLE.points if p.id == point_id).params)


def _errors(observable, points=TEST):
    e, se = [], []
    for p in points:
        pred = predict_density_cell(p.params)
        value = pred.n if observable == "n" else pred.R_final
        e.append(value / getattr(p, observable) - 1.0)
        se.append(p.n_se if observable == "n" else np.hypot(p.R_mean_se / p.R_mean, p.n_se / 3.0))
    return np.array(e), np.array(se)


def test_the_constant_is_the_fit_on_the_fit_points_only():
    """G is the weighted least squares of log n_cell/n_3D over the 16 single-rate Breakage fit
    points (bench/cell_calibration.py), fitted on batch 4's file (0.843 +- 0.014). Refitted here
    from live cell densities on the shipped file, it stays within the adoption rule the ensemble's
    batches follow (a refit more than 2 fit se from the constant replaces it): batch 6's seeds
    moved it to 0.832 +- 0.010, 1.1 se (docs/beyond_si_theory.md, "Batch 6")."""
    assert len(FIT) == 16 and all(p.split == "fit" for p in FIT)
    y = np.array([math.log(_n_cell(p.id) / p.n) for p in FIT])
    w = np.array([1.0 / p.n_se**2 for p in FIT])
    log_G, se_log_G = float(np.sum(w * y) / np.sum(w)), 1.0 / math.sqrt(float(np.sum(w)))
    assert abs(log_G - math.log(CELL_GEOMETRY_FACTOR)) <= 2.0 * se_log_G
    # one constant over the fit points: chi^2 within its 99 % quantile for 15 dof (30.6); with
    # batch 4's four-seed references 8.3 (chi^2/dof 0.55), with batch 6's 30.2 (2.01): the gap
    # points br06, br10, br13 (-13, -9, -15 %) now stand out of the sampling, as on the test points
    chi2_fit = float(np.sum(w * (y - log_G) ** 2))
    assert chi2_fit <= chi2.ppf(0.99, len(FIT) - 1)


@pytest.mark.parametrize("observable", ["n", "R_mean"])
def test_out_of_sample_errors_within_target_plus_sampling_error(observable):
    e, se = _errors(observable)
    worst_target, median_target = (0.10, 0.05) if observable == "n" else (0.04, 0.02)
    bad = [
        (p.id, f"{x:+.1%}")
        for p, x, s in zip(TEST, e, se, strict=True)
        if abs(x) > worst_target + 2.5 * s
    ]
    assert not bad, f"{observable}: points beyond target + 2.5 se: {bad}"
    assert np.median(np.abs(e)) <= median_target + 0.674 * np.median(se)


def test_out_of_sample_scatter_is_the_references_sampling():
    e, se = _errors("n", EARLIER_TEST)
    assert len(e) == 20
    assert float(np.sum((e / se) ** 2)) <= chi2.ppf(0.99, len(e))


@pytest.mark.xfail(
    strict=True,
    reason="fresh batch 5: chi^2 of n 32.7 for 10 dof (99 % quantile 23.2) -- the buffered cell "
    "is low at the gap points br44 (-19.4 %, z -4.1) and br47 (-11.3 %, z -2.4); "
    "docs/beyond_si_theory.md, 'Batch 5'",
)
def test_out_of_sample_scatter_is_the_references_sampling_on_fresh_points():
    e, se = _errors("n", FRESH_TEST)
    assert len(e) == 10
    assert float(np.sum((e / se) ** 2)) <= chi2.ppf(0.99, len(e))


def test_the_cell_model_beats_free_growth_out_of_sample():
    """Measured: median |e_n| 3.7 % against free_growth's 7.2 % on the same points."""
    e_cell, _ = _errors("n")
    e_free = np.array([predict_density(p.params, model="free_growth").n / p.n - 1 for p in TEST])
    assert np.median(np.abs(e_cell)) < np.median(np.abs(e_free))


def test_the_uptake_is_what_moves_the_buffered_points():
    """[C1]: at br14 (buffer beta = 8.8) the cell without the uptake is +38 % off 3D, with it
    -16 % (the geometric constant's share); the uptake must move n by far more than the fast
    path's tolerance (CELL_ROOT_XTOL, 1e-3) -- here by a factor 1.65, asserted > 1.3."""
    point = next(p for p in TEST if p.id == "br14")
    plain = density_fast(point.params).n
    assert plain / _n_cell("br14") > 1.3


def test_no_more_droplets_than_the_thresholds_allow():
    """A handful of sites (the extremes matrix's corner m = 1e-7 1/um^3): the buffered cell is
    threshold-limited (n_cell = 0.9999 m), and n_cell / G would exceed m; the model returns the
    bound and says so."""
    from elastocav.app.extremes import CORNERS

    params = CORNERS["m=1e-7 (a handful)"]()
    pred = predict_density_cell(params)
    assert pred.n <= params.m and pred.threshold_limited


def test_neo_hookean_gives_n_equal_m_and_bad_input_is_refused():
    params = get_preset("fig2_neo_hookean")
    assert predict_density_cell(params).n == pytest.approx(params.m, rel=1e-12)
    with pytest.raises(ValueError, match="geometry_factor"):
        predict_density_cell(get_preset("fig3_breakage"), geometry_factor=1.5)


def test_stored_predictions_are_todays():
    """elastocav/data/cell_uptake_predictions.json (the error map's n_cell, written by
    ``bench/cell_calibration.py --write``) holds today's n_cell at every ensemble point, matched by
    the hash of its parameters; the same code on another machine may stop its root search one
    secant step elsewhere, each stop within CELL_ROOT_XTOL = 1e-3 of the root in log n:
    tolerance 2e-3."""
    import json
    from importlib import resources

    stored = json.loads(
        resources.files("elastocav").joinpath("data/cell_uptake_predictions.json").read_text()
    )["points"]
    assert set(stored) == {p.id for p in ENSEMBLE.points}
    for p in TEST:
        assert stored[p.id]["params"] == params_key(p.params)
        assert stored[p.id]["n_cell"] == pytest.approx(_n_cell(p.id), rel=2e-3)
