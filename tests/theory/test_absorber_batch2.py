"""The absorber model on the reference ensemble's fresh test points (batch 2, 2026-12-17).

The ten Breakage points of batch 2 were designed and frozen (bench/reference_ensemble_design.json,
commit 9e17aa4, BOARD 22:42 UTC) before any of them ran and before any change to the model, and
no constant of the model was fitted to them or chosen after seeing them: this is the model's
honest out-of-sample score. The 3D answers are the shipped ensemble's (4 seeds per point).

Tolerance, as in tests/theory/test_absorber_ensemble.py: the issue's targets plus the reference's
sampling error, worst point target + 2.5 se, median target + 0.674 median(se) (se of R:
hypot(se(R), se(n)/3), fewer droplets in a box of fixed material are larger). Points where the
model fails beyond that are listed in KNOWN_FAILURES with the reason and checked by a strict
xfail, so that a model that fixes one turns it red.
"""

import numpy as np
import pytest

from elastocav.ensemble import load_reference_ensemble
from elastocav.theory import predict_density

POINTS = load_reference_ensemble().select(batch=2)

#: Filled from the evaluations of the frozen points (docs/beyond_si_theory.md): empty on the
#: four-seed references (se of n 5-18 %); with batch 3's seeds (2026-12-22, se 5.0-7.4 %) the
#: absorber model's large-gap and fast-quench misses stand out of the sampling error. The
#: `free_growth` model passes these points (tests/theory/test_absorber_free_growth.py).
KNOWN_FAILURES: dict[tuple[str, str], str] = {
    ("br42", "n"): "large P_cav_min - P_inf gap (s_gap/s_ramp = 21): absorber too large, n -43 %",
    ("br42", "R_mean"): "the radius of br42's n error (R ~ n^(-1/3)): +21 %",
    ("br39", "R_mean"): "fast quench, slow diffusion: [A4]'s screened uptake too fast, +11 %",
}


def _errors(observable, points=POINTS):
    e, se = [], []
    for p in points:
        pred = predict_density(p.params, model="absorber")
        value = pred.n if observable == "n" else pred.R_final
        e.append(value / getattr(p, observable) - 1.0)
        se.append(p.n_se if observable == "n" else np.hypot(p.R_mean_se, p.n_se / 3.0))
    return np.array(e), np.array(se)


def test_the_fresh_points_are_test_points():
    assert len(POINTS) == 10 and all(p.split == "test" and p.complete for p in POINTS)


@pytest.mark.parametrize("observable", ["n", "R_mean"])
def test_out_of_sample_errors_within_target_plus_sampling_error(observable):
    e, se = _errors(observable)
    worst_target, median_target = (0.10, 0.05) if observable == "n" else (0.04, 0.02)
    bad = [
        (p.id, f"{x:+.1%}")
        for p, x, s in zip(POINTS, e, se, strict=True)
        if abs(x) > worst_target + 2.5 * s and (p.id, observable) not in KNOWN_FAILURES
    ]
    assert not bad, f"{observable}: points beyond target + 2.5 se: {bad}"
    assert np.median(np.abs(e)) <= median_target + 0.674 * np.median(se)


@pytest.mark.parametrize("key", list(KNOWN_FAILURES), ids="-".join)
@pytest.mark.xfail(strict=True, reason="a known failure of the absorber model (KNOWN_FAILURES)")
def test_known_failure_is_still_a_failure(key):
    """Strict, one per failure: a model change that brings one of them within target + 2.5 se
    turns its case red."""
    point_id, observable = key
    e, se = _errors(observable, [p for p in POINTS if p.id == point_id])
    worst_target = 0.10 if observable == "n" else 0.04
    assert np.all(np.abs(e) <= worst_target + 2.5 * se), KNOWN_FAILURES[key]
