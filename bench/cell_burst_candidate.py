"""A candidate correction of density model ``"cell"`` for the burst at large pressure gaps
(docs/beyond_si_theory.md, "Batch 6"): pre-registered before batch 7's runs, NOT a shipped model.

    python bench/cell_burst_candidate.py

The buffered cell is low where a large gap P_cav_min - P_inf sets off many cavitations within
less than a diffusion time across a droplet spacing (several droplets of a region cavitate before
the first one's depletion reaches them; its one central droplet cannot count them). Two groups
say where: the gap ratio gamma = (P_cav_min - P_inf) / (eta n / m) (at the absorber model's n,
as in the ensemble's design) and the predicted cavitation window in diffusion times across a
spacing, omega = (t_bar - t_cav) (1 + beta) D n^(2/3): the SI window (Eqs. [bar_t], [A6]) at the
cell's n, stretched by the sub-cavitation droplets' buffer beta ([C1]; 1 + beta is the measured
stretch of the 3D windows where beta is large), which tracks the 3D window (r = 0.86 in logs over
the 44 Breakage points before batch 7, 0.87 over the 54 with it; this script prints it). The candidate:

    log(n_cell / n_3D) = b0 + b1 log gamma + b2 log omega,   n = n_cell exp(-(b0 + b1 ... )),

capped at m (the model caps at min(m, n_thr)); b0 replaces log G. Fitted by weighted least squares on
the 16 single-rate Breakage FIT points only (2026-12-22 18:20 UTC, batch 6's file):
:data:`CANDIDATE` below. The form was chosen after the test points of batches 1-6 had been seen
(the window group after the gap group, br42 and the 1 + beta stretch after the SI window alone
had missed br42), so only batch 7's fresh points can judge it: this script prints its errors and
the shipped model's per batch.
"""

from __future__ import annotations

import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

#: (b0, b1, b2) fitted on the 16 Breakage fit points of batch 6's file (18:20 UTC): -0.2359 +-
#: 0.0184, -0.0199 +- 0.0089, +0.0641 +- 0.0211, chi^2 2.7 for 13 dof.
CANDIDATE = (-0.2359, -0.0199, 0.0641)


def groups(p, n_cell: float) -> tuple[float, float]:
    """(log gamma, log omega) of a point at the shipped cell's n (module docstring)."""
    import reference_ensemble  # lazy: the bench script next to this one

    from elastocav.reduced.calibrated import CELL_GEOMETRY_FACTOR
    from elastocav.reduced.dynamics import compute_held_material
    from elastocav.theory.density import first_cavitation_time, t_bar

    params = p.params
    n = min(n_cell / CELL_GEOMETRY_FACTOR, params.m)
    t_cav = first_cavitation_time(params)
    c_sat = params.c0 - params.alpha * t_cav
    c = c_sat * math.exp(params.P_cav_min / params.c_in_kT)
    beta = float(compute_held_material(np.array([c]), c_sat, params)[1][0])
    omega = (float(t_bar(n, params)) - t_cav) * (1.0 + beta) * params.D * n ** (2.0 / 3.0)
    return math.log(reference_ensemble.gap_ratio(params)), math.log(max(omega, 1e-6))


def main() -> int:
    from elastocav.ensemble import load_reference_ensemble
    from elastocav.reduced.calibrated import CELL_GEOMETRY_FACTOR

    warnings.simplefilter("ignore")
    ensemble = load_reference_ensemble()
    cells = json.loads((ROOT / "elastocav" / "data" / "cell_uptake_predictions.json").read_text())
    rows = []
    for p in ensemble.points:
        if p.kind != "breakage":
            continue
        n_cell = cells["points"][p.id]["n_cell"]
        lg, lw = groups(p, n_cell)
        rows.append((p, math.log(n_cell / p.n), lg, lw, n_cell))
    # the predicted window against the 3D one (5-95 % of the pooled cavitation times, in the same
    # units): the docstring's r
    window_3d = []
    for p, *_ in rows:
        times = np.concatenate([run["cavitation_times"] for run in p.record["runs"]])
        q5, q95 = np.percentile(times, [5, 95])
        window_3d.append(math.log((q95 - q5) * p.params.D * p.n ** (2.0 / 3.0)))
    r_window = np.corrcoef([r[3] for r in rows], window_3d)[0, 1]
    print(
        f"log omega against the log 3D window over {len(rows)} Breakage points: r = {r_window:.2f}"
    )
    fit = [r for r in rows if r[0].split == "fit"]
    y = np.array([r[1] for r in fit])
    w = np.array([1.0 / r[0].n_se ** 2 for r in fit])
    X = np.column_stack([np.ones(len(fit)), [r[2] for r in fit], [r[3] for r in fit]])
    A = (X * w[:, None]).T @ X
    b = np.linalg.solve(A, (X * w[:, None]).T @ y)
    print(
        f"refit on the {len(fit)} fit points: {np.round(b, 4)} +- "
        f"{np.round(np.sqrt(np.diag(np.linalg.inv(A))), 4)}; pre-registered {CANDIDATE}"
    )

    def shipped(r):
        return min(r[4] / CELL_GEOMETRY_FACTOR, r[0].params.m) / r[0].n - 1.0

    def candidate(r):
        b0, b1, b2 = CANDIDATE
        n = r[4] * math.exp(-(b0 + b1 * r[2] + b2 * r[3]))
        return min(n, r[0].params.m) / r[0].n - 1.0

    print("| points | model | n median | n worst | within 10 % | chi^2 (dof) |")
    print("|---|---|---|---|---|---|")
    for batch in sorted({r[0].batch for r in rows if r[0].split == "test"}):
        sel = [r for r in rows if r[0].split == "test" and r[0].batch == batch]
        for name, model in (("cell (shipped)", shipped), ("candidate", candidate)):
            e = np.array([model(r) for r in sel])
            se = np.array([r[0].n_se for r in sel])
            worst = sel[int(np.argmax(np.abs(e)))][0].id
            print(
                f"| test, batch {batch} ({len(sel)}) | {name} | {np.median(np.abs(e)):.1%} | "
                f"{np.abs(e).max():.1%} ({worst}) | {int(np.sum(np.abs(e) <= 0.1))}/{len(sel)} | "
                f"{float(np.sum((np.log1p(e) / se) ** 2)):.1f} ({len(sel)}) |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
