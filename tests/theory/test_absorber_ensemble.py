"""The absorber model against 3D runs it was NOT fitted to (the test split of the design).

Reference: tests/theory/data/absorber_reference_3d.json, written by
``python bench/absorber_fit.py --ensemble ENSEMBLE.json --runs RUNS.jsonl --phi 0.182 --export ...``:
the 3D reference ensemble of issue 11 (bench/reference_ensemble.py; its final file of 21:47 UTC,
4 seeds per point, dt_max 2 s) pooled with our runs of the same settings (bench/absorber_runs.py,
dt_max <= 2 s only); provenance in the file. Only the fit points entered the fit of
ABSORBED_FRACTION; the test points (the ensemble's fixed split) are used here and in the docs table.

Tolerances come from the reference's statistical error: each point's relative standard error se
(the seed scatter, but not below Poisson 1/sqrt(N) of its N cavitated droplets: 4-16 %). Worst point: the issue's
10 % plus 2.5 se (a point further off than that is a model error at the 1 % level of a normal
scatter, not a sampling accident). Median over the test points: the issue's 5 % plus the median of
|e| for pure sampling noise, 0.674 median(se) (half-normal median). For R the reference's standard
error combines the scatter of the radii with n's, se_R = hypot(se(R), se(n)/3): at fixed material
a box that happened to cavitate fewer droplets has larger ones (R ~ n^(-1/3)).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from elastocav.parameters import Parameters
from elastocav.theory import predict_density

DATA = Path(__file__).parent / "data" / "absorber_reference_3d.json"


def _points(split):
    records = json.loads(DATA.read_text())["points"]
    return [r for r in records if r["split"] == split]


TEST = _points("test")

#: Test points where the model is known to fail beyond the tolerance (docs/beyond_si_theory.md,
#: "What the model still misses"): a large gap P_cav_min - P_inf relative to the threshold spread
#: reached (br17: n -35 %, R +17 % on the final 4-seed ensemble). Checked by a strict xfail below,
#: so that a model that fixes it turns that test red and this list must shrink.
KNOWN_FAILURES = {
    ("br17", "R_mean"): "large P_cav_min - P_inf gap (Pi_gap/Pi_eta > 1): absorber too large"
}


def _errors(observable, points=None):
    e, se = [], []
    for r in TEST if points is None else points:
        pred = predict_density(Parameters.from_dict(r["params"]), model="absorber")
        value = pred.n if observable == "n" else pred.R_final
        e.append(value / r[observable] - 1.0)
        # the reference's R carries its n's sampling error too: in a box of fixed material, fewer
        # cavitated droplets are larger, R ~ n^(-1/3) (material balance), on top of the scatter
        # of the radii themselves
        se.append(r["n_se"] if observable == "n" else np.hypot(r["R_mean_se"], r["n_se"] / 3.0))
    return np.array(e), np.array(se)


def test_the_reference_has_test_points_the_model_was_not_fitted_to():
    fit_ids = {r["id"] for r in _points("fit")}
    assert len(TEST) >= 6 and not fit_ids & {r["id"] for r in TEST}


@pytest.mark.parametrize("observable", ["n", "R_mean"])
def test_out_of_sample_errors_within_target_plus_sampling_error(observable):
    e, se = _errors(observable)
    worst_target, median_target = (0.10, 0.05) if observable == "n" else (0.04, 0.02)
    bad = [
        (r["id"], f"{x:+.1%}")
        for r, x, s in zip(TEST, e, se, strict=True)
        if abs(x) > worst_target + 2.5 * s and (r["id"], observable) not in KNOWN_FAILURES
    ]
    assert not bad, f"{observable}: points beyond target + 2.5 se: {bad}"
    assert np.median(np.abs(e)) <= median_target + 0.674 * np.median(se)


def test_the_absorber_model_beats_the_si_theory_out_of_sample():
    e_abs, _ = _errors("n")
    e_si = np.array(
        [predict_density(Parameters.from_dict(r["params"])).n / r["n"] - 1.0 for r in TEST]
    )
    assert np.median(np.abs(e_abs)) < 0.5 * np.median(np.abs(e_si))


@pytest.mark.xfail(strict=True, reason="; ".join(f"{k}: {v}" for k, v in KNOWN_FAILURES.items()))
def test_known_failures_are_still_failures():
    for point_id, observable in KNOWN_FAILURES:
        known = [r for r in TEST if r["id"] == point_id]
        e, se = _errors(observable, known)
        worst_target = 0.10 if observable == "n" else 0.04
        assert np.all(np.abs(e) <= worst_target + 2.5 * se)
