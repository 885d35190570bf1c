"""The absorber model (density model ``"absorber"``) against 3D runs it was NOT fitted to: the
30 test points of the shipped reference ensemble (elastocav/data/reference_ensemble.json; batch 1's
ten test points of the fixed split, batch 2's ten fresh ones and batch 5's ten fresh ones, each
batch frozen before any of its runs).
Only the fit points entered the fit of ABSORBED_FRACTION (theory/absorber.py).

Tolerances come from the reference's statistical error: each point's relative standard error se
(the seed scatter, but not below Poisson 1/sqrt(N) of its N cavitated droplets; 5.1-7.9 % at the
test points of batch 4). Worst point: the issue's 10 % plus 2.5 se (a point further off than that
is a model error at the 1 % level of a normal scatter, not a sampling accident). Median over the
test points: the issue's 5 % plus the median of |e| for pure sampling noise, 0.674 median(se)
(half-normal median). For R the reference's standard error combines the scatter of the radii with
n's, se_R = hypot(se(R), se(n)/3): at fixed material a box that happened to cavitate fewer
droplets has larger ones (R ~ n^(-1/3)). Points where the model fails beyond that are listed in
KNOWN_FAILURES with the reason and checked by a strict xfail, one per failure, so that a model that
fixes one turns it red.

(Until 2026-12-22 this module read a stored copy of batch 1's four-seed no-flux references,
tests/theory/data/absorber_reference_3d.json, and batch 2 had its own module; both now read the
shipped file, whose references are periodic boxes since batch 4.)
"""

import numpy as np
import pytest

from elastocav.ensemble import load_reference_ensemble
from elastocav.theory import predict_density

TEST = load_reference_ensemble().select(split="test")

#: The absorber model's misses beyond target + 2.5 se on the periodic references (batch 4's, phi
#: 0.241 refitted on their fit points; checked again on batch 6's, phi 0.210: br42 n -34 %, R +14 %;
#: docs/beyond_si_theory.md, "What the models still miss").
#: Before batch 4 the list also held br17's R (batch 1) and br39's R (batch 2); on the periodic
#: references they are within tolerance (+9.5 %, +7.2 %).
KNOWN_FAILURES: dict[tuple[str, str], str] = {
    ("br42", "n"): "large P_cav_min - P_inf gap (s_gap/s_ramp = 21): absorber too large, n -35 %",
    ("br42", "R_mean"): "the radius of br42's n error (R ~ n^(-1/3)): +14 %",
    # fresh batch 5 (2026-12-22 evening): its gap point of the low eta/m half, gap ratio 14.5
    ("br44", "n"): "large gap (gap ratio 14.5, batch 5): absorber too large, n -49 %",
    ("br44", "R_mean"): "the radius of br44's n error: +13 %",
    # fresh batch 7 (2026-12-22 evening): its largest-gap point (gap ratio 44)
    ("br54", "n"): "large gap (gap ratio 44, batch 7): absorber too large, n -62 %",
    ("br54", "R_mean"): "the radius of br54's n error: +38 %",
    ("br57", "R_mean"): "large gap (gap ratio 6.4, batch 7): R +14 %",
    ("br61", "R_mean"): "large gap (gap ratio 14, batch 7): R +18 %",
}


def _errors(observable, points=TEST):
    e, se = [], []
    for p in points:
        pred = predict_density(p.params, model="absorber")
        value = pred.n if observable == "n" else pred.R_final
        e.append(value / getattr(p, observable) - 1.0)
        se.append(p.n_se if observable == "n" else np.hypot(p.R_mean_se, p.n_se / 3.0))
    return np.array(e), np.array(se)


def test_the_test_points_are_complete_and_not_fitted():
    assert len(TEST) == 40 and all(p.split == "test" and p.complete for p in TEST)
    assert {p.batch for p in TEST} == {1, 2, 5, 7}


@pytest.mark.parametrize("observable", ["n", "R_mean"])
def test_out_of_sample_errors_within_target_plus_sampling_error(observable):
    e, se = _errors(observable)
    worst_target, median_target = (0.10, 0.05) if observable == "n" else (0.04, 0.02)
    bad = [
        (p.id, f"{x:+.1%}")
        for p, x, s in zip(TEST, e, se, strict=True)
        if abs(x) > worst_target + 2.5 * s and (p.id, observable) not in KNOWN_FAILURES
    ]
    assert not bad, f"{observable}: points beyond target + 2.5 se: {bad}"
    assert np.median(np.abs(e)) <= median_target + 0.674 * np.median(se)


def test_the_absorber_model_beats_the_si_theory_out_of_sample():
    e_abs, _ = _errors("n")
    e_si = np.array([predict_density(p.params).n / p.n - 1.0 for p in TEST])
    assert np.median(np.abs(e_abs)) < 0.5 * np.median(np.abs(e_si))


@pytest.mark.parametrize("key", list(KNOWN_FAILURES), ids="-".join)
@pytest.mark.xfail(strict=True, reason="a known failure of the absorber model (KNOWN_FAILURES)")
def test_known_failure_is_still_a_failure(key):
    """Strict, one per failure: a model change that brings one of them within target + 2.5 se
    turns its case red."""
    point_id, observable = key
    e, se = _errors(observable, [p for p in TEST if p.id == point_id])
    worst_target = 0.10 if observable == "n" else 0.04
    assert np.all(np.abs(e) <= worst_target + 2.5 * se), KNOWN_FAILURES[key]
