"""The pre-registered burst correction of density model ``"cell"`` (bench/cell_burst_candidate.py,
committed at eb00499 before batch 7 ran; docs/beyond_si_theory.md, "Batch 7"). Not a shipped model:
these tests pin what the docs claim of it.

* Its constants are the weighted least squares on the 16 single-rate Breakage fit points of the
  file (printed to 4 digits: tolerance 5e-5 each); fit points do not change with a test batch.
* On batch 7's ten fresh test points it meets issue 11's n targets within the references'
  sampling, the tolerance of tests/reduced/test_cell_calibrated.py: every point within 10 % plus
  2.5 of its se (se 4.9-12.8 % there), the median within 5 % plus the half-normal median of pure
  noise, 0.674 median(se); measured worst 5.6 %, median 3.7 %.
* The shipped model misses the issue's bare 10 % there (br54 -20.1 %), which the candidate meets:
  the comparison can fail.
"""

import importlib.util
import json
import math
from pathlib import Path

import numpy as np

from elastocav.ensemble import load_reference_ensemble
from elastocav.reduced.calibrated import CELL_GEOMETRY_FACTOR

ROOT = Path(__file__).resolve().parents[1]


def _candidate_module():
    path = ROOT / "bench" / "cell_burst_candidate.py"
    spec = importlib.util.spec_from_file_location("bench_cell_burst_candidate", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


BENCH = _candidate_module()
ENSEMBLE = load_reference_ensemble()
CELLS = json.loads((ROOT / "elastocav" / "data" / "cell_uptake_predictions.json").read_text())


def _rows(points):
    out = []
    for p in points:
        n_cell = CELLS["points"][p.id]["n_cell"]
        out.append((p, n_cell, *BENCH.groups(p, n_cell)))
    return out


def _candidate_error(row) -> float:
    p, n_cell, log_gap, log_window = row
    b0, b1, b2 = BENCH.CANDIDATE
    return min(n_cell * math.exp(-(b0 + b1 * log_gap + b2 * log_window)), p.params.m) / p.n - 1


def test_the_constants_are_the_fit_on_the_fit_points():
    fit = [p for p in ENSEMBLE.select(split="fit") if p.kind == "breakage"]
    rows = _rows(fit)
    y = np.array([math.log(n_cell / p.n) for p, n_cell, *_ in rows])
    w = np.array([1.0 / p.n_se**2 for p, *_ in rows])
    X = np.column_stack([np.ones(len(rows)), [r[2] for r in rows], [r[3] for r in rows]])
    b = np.linalg.solve((X * w[:, None]).T @ X, (X * w[:, None]).T @ y)
    assert len(fit) == 16
    np.testing.assert_allclose(b, BENCH.CANDIDATE, atol=5e-5)


def test_it_meets_the_n_targets_on_the_fresh_batch_within_sampling():
    rows = _rows(ENSEMBLE.select(batch=7))
    e = np.array([_candidate_error(r) for r in rows])
    se = np.array([r[0].n_se for r in rows])
    assert len(rows) == 10
    assert np.all(np.abs(e) <= 0.10 + 2.5 * se)
    assert np.median(np.abs(e)) <= 0.05 + 0.674 * np.median(se)
    # and against the bare targets, measured 5.6 % and 3.7 %
    assert np.max(np.abs(e)) <= 0.10 and np.median(np.abs(e)) <= 0.05


def test_the_shipped_model_misses_the_bare_target_there():
    rows = _rows(ENSEMBLE.select(batch=7))
    e = [min(n_cell / CELL_GEOMETRY_FACTOR, p.params.m) / p.n - 1 for p, n_cell, *_ in rows]
    assert max(abs(x) for x in e) > 0.10  # br54 -20.1 %
