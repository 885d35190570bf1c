"""The polydispersity of model ``free_growth`` against the 3D reference ensemble (issue 11).

1. **3D analysis** (stored radii and cavitation times of every run, no new run): per point the pooled
   std R/<R> and its standard error (:attr:`elastocav.ensemble.EnsemblePoint.polydispersity_se`),
   and within each run the least-squares line of R_i^2 on the cavitation time t_i: the fraction of
   the variance of R_i^2 it explains (mean over seeds), and the relative std of R_i about the
   radius of that line (what the cavitation times leave unexplained: the environment).
2. **Fit** of the one constant s_env of Eq. [A5e] (the relative spread of the growth of R^2,
   :data:`elastocav.theory.absorber.ENVIRONMENTAL_SPREAD`) on the FIT points only: least squares
   of log(sigma_model / sigma_3D), each point weighted by its relative 3D standard error.
3. **Out of sample**: the per-point table (3D, the constant POLYDISPERSITY of [A5], the new [A5e]-[A5p])
   and median / worst |relative error| on the test points (batch 1 and fresh batch 2 apart), and the
   mean radius R of [A5] with the constant sigma against the predicted one.

Everything is read from the ensemble file, so the script re-runs unchanged on a new one::

    python bench/polydispersity.py                       # the shipped ensemble, prints the tables
    python bench/polydispersity.py --ensemble FILE.json --markdown bench/polydispersity.md
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from elastocav.ensemble import load_reference_ensemble
from elastocav.geometry import sphere_radius
from elastocav.theory.absorber import (
    ENVIRONMENTAL_SPREAD,
    POLYDISPERSITY,
    generation_densities,
    generation_radii,
    predict_density_free_growth,
    predicted_polydispersity,
)


def time_regression(runs) -> tuple[float, float]:
    """(explained fraction of var R^2, relative std of R about the line), means over the runs.

    Per run: R_i^2 = a + b t_i by least squares; the residual in R is R_i - sqrt(a + b t_i),
    relative to the run's mean R. Runs with fewer than 4 droplets are skipped.
    """
    explained, residual = [], []
    for run in runs:
        R, t = np.asarray(run["radii"], float), np.asarray(run["cavitation_times"], float)
        if len(R) < 4:
            continue
        y = R**2
        A = np.vstack([np.ones_like(t), t]).T
        fit = A @ np.linalg.lstsq(A, y, rcond=None)[0]
        ss = float(np.sum((y - y.mean()) ** 2))
        explained.append(1.0 - float(np.sum((y - fit) ** 2)) / ss if ss > 0 else 0.0)
        residual.append(float(np.std(R - np.sqrt(np.maximum(fit, 0.0))) / R.mean()))
    if not explained:
        return math.nan, math.nan
    return float(np.mean(explained)), float(np.mean(residual))


def fit_spread(rows) -> tuple[float, float, float]:
    """(s_env, its standard error, chi^2 per degree of freedom) on ``rows`` (the fit points)."""
    s_3d = np.array([r["poly_3d"] for r in rows])
    w = 1.0 / np.array([r["poly_se"] for r in rows]) ** 2

    def log_err(s):
        return np.log(
            [
                predicted_polydispersity(r["point"].params, r["densities"], growth_spread=s)
                for r in rows
            ]
        ) - np.log(s_3d)

    def cost(s):
        return float(np.sum(w * log_err(s) ** 2))

    best = minimize_scalar(cost, bounds=(0.0, 0.6), method="bounded", options={"xatol": 1e-6})
    s = float(best.x)
    # Gauss-Newton standard error (numerical derivative of the log errors), scaled by the
    # reduced chi^2 where the points scatter beyond their standard errors
    h = 1e-4
    dlog = (log_err(s + h) - log_err(s - h)) / (2.0 * h)
    chi2 = cost(s) / max(len(rows) - 1, 1)
    se = math.sqrt(max(chi2, 1.0) / float(np.sum(w * dlog**2)))
    return s, se, chi2


SI_FIGURE = Path(__file__).resolve().parents[1] / "docs" / "figures" / "si_polydispersity_full.json"


def si_figure_check() -> str:
    """A further 3D check outside the ensemble: the SI polydispersity figure's full-mode runs
    (docs/figures.md; Fig. 2 Breakage set over eta/m (A) and, at eta/m = 3e5 E, over alpha (B);
    8 seeds, other boxes and spacing than the ensemble) against [A5e]-[A5p]."""
    import json

    from elastocav import get_preset
    from elastocav.theory import predict_density

    data = json.loads(SI_FIGURE.read_text())
    base = get_preset("fig2_breakage")
    lines = [
        "SI polydispersity figure (full mode, 8 seeds; not in the ensemble, never fitted):",
        "",
        "| panel | varied | value | 3D std R/<R> | sem | constant err | [A5e]-[A5p] | err |",
        "|---|---|---|---|---|---|---|---|",
    ]
    errors, constant = [], []
    for panel in ("A", "B"):
        d = data[panel]
        for x, mean, sem in zip(
            d["x"], d["polydispersity_mean"], d["polydispersity_sem"], strict=True
        ):
            if panel == "A":
                params = base.replace(eta_over_m=x)
            else:
                params = base.replace(alpha=x, eta_over_m=3e5 * base.E)
            sigma = predict_density(params, model="free_growth").polydispersity
            errors.append(sigma / mean - 1.0)
            constant.append(POLYDISPERSITY / mean - 1.0)
            lines.append(
                f"| {panel} | {d['varied']} | {x:.3g} | {mean:.3f} | {sem:.3f} "
                f"| {100 * constant[-1]:+.1f}% | {sigma:.3f} "
                f"| {100 * errors[-1]:+.1f}% |"
            )
    med, worst, _ = _stats(errors)
    c_med, c_worst, _ = _stats(constant)
    lines += [
        "",
        f"[A5e]-[A5p]: median abs err {100 * med:.1f}%, worst {100 * worst:.1f}%; "
        f"constant {POLYDISPERSITY}: {100 * c_med:.1f}%, {100 * c_worst:.1f}%",
    ]
    return "\n".join(lines)


def _stats(values) -> tuple[float, float, int]:
    a = np.abs(np.asarray(values, float))
    i = int(np.argmax(a))
    return float(np.median(a)), float(a[i]), i


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ensemble", default=None, help="ensemble JSON (default: the shipped one)")
    ap.add_argument("--markdown", default=None, help="also write the tables to this file")
    args = ap.parse_args(argv)
    ens = load_reference_ensemble(args.ensemble)
    t0 = time.process_time()
    rows = []
    for p in ens:
        explained, residual = time_regression(p.record["runs"])
        densities = generation_densities(p.params, absorber="free_growth", screened=False)
        pred = predict_density_free_growth(p.params)
        rows.append(
            dict(
                point=p,
                id=p.id,
                split=p.split,
                batch=p.batch,
                kind=p.kind,
                N=int(sum(len(r["radii"]) for r in p.record["runs"])),
                seeds=len(p.record["runs"]),
                poly_3d=p.polydispersity,
                poly_se=p.polydispersity_se,
                explained=explained,
                residual=residual,
                sigma_t=predicted_polydispersity(p.params, densities, growth_spread=0.0),
                densities=densities,
                pred=pred,
            )
        )
    cpu = time.process_time() - t0
    fit_rows = [r for r in rows if r["split"] == "fit"]
    s_env, s_env_se, chi2 = fit_spread(fit_rows)
    out = []
    say = out.append
    say(
        f"ensemble: {ens.source} ({ens.meta.get('date', '?')}, {len(rows)} points); "
        f"model evaluations {cpu:.2f} s CPU for {len(rows)} points"
    )
    say("")
    say(
        f"s_env fitted on the {len(fit_rows)} fit points: {s_env:.4f} +- {s_env_se:.4f} "
        f"(chi^2/dof {chi2:.2f}); the module's ENVIRONMENTAL_SPREAD = {ENVIRONMENTAL_SPREAD} "
        "(used below)"
    )
    off = abs(s_env - ENVIRONMENTAL_SPREAD) / s_env_se
    say(
        f"refit - module constant = {off:.1f} fit se: "
        + ("consistent" if off <= 1.0 else "REFIT: set ENVIRONMENTAL_SPREAD to the value above")
    )
    say("")
    say(
        "| point | split, batch | kind | N cav (seeds) | 3D std R/<R> | se | var R^2 explained by t_i "
        "| 3D rel. std about the R^2(t) line | constant err | window only (s_env = 0) | new sigma [A5e]-[A5p] "
        "| new err |"
    )
    say("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in sorted(rows, key=lambda r: (r["split"] != "test", r["batch"], r["id"])):
        sigma = predicted_polydispersity(r["point"].params, r["densities"])
        r["sigma"] = sigma
        r["err_const"] = POLYDISPERSITY / r["poly_3d"] - 1.0
        r["err_new"] = sigma / r["poly_3d"] - 1.0
        name = f"**{r['id']}**" if r["split"] == "test" else r["id"]
        say(
            f"| {name} | {r['split']}, {r['batch']} | {r['kind']} | {r['N']} ({r['seeds']}) "
            f"| {r['poly_3d']:.3f} | {100 * r['poly_se']:.1f}% | {r['explained']:.2f} "
            f"| {r['residual']:.3f} | {100 * r['err_const']:+.1f}% | {r['sigma_t']:.3f} "
            f"| {sigma:.3f} | {100 * r['err_new']:+.1f}% |"
        )
    say("")
    groups = [
        ("batch 1 test", lambda r: r["split"] == "test" and r["batch"] == 1),
        ("batch 2 test (fresh)", lambda r: r["split"] == "test" and r["batch"] == 2),
        ("all test", lambda r: r["split"] == "test"),
        ("fit (in sample)", lambda r: r["split"] == "fit"),
    ]
    say("| points | model | median abs err | worst abs err |")
    say("|---|---|---|---|")
    for label, keep in groups:
        sel = [r for r in rows if keep(r)]
        if not sel:
            continue
        for model, key in ((f"constant {POLYDISPERSITY}", "err_const"), ("[A5e]-[A5p]", "err_new")):
            med, worst, i = _stats([r[key] for r in sel])
            say(
                f"| {label} ({len(sel)}) | {model} | {100 * med:.1f}% "
                f"| {100 * worst:.1f}% ({sel[i]['id']}) |"
            )
    # [A5]'s mean radius with the constant against the predicted spread
    say("")
    say(
        "Mean radius R of [A5] (single generation: V^(1/3) (1 - sigma^2); several: the "
        "generations' mean of [A5g] times 1 - sigma_const^2 in both), constant sigma against predicted:"
    )
    say("")
    say("| points | R with | median abs err R | worst abs err R |")
    say("|---|---|---|---|")
    for r in rows:
        p, pred = r["point"], r["pred"]
        dens = r["densities"]
        if len(dens) > 1 and dens[-1] > dens[0]:
            weights = np.diff(np.r_[0.0, dens]) / dens[-1]
            mean = float(np.sum(weights * np.asarray(generation_radii(p.params, dens))))
            before = after = mean * (1.0 - POLYDISPERSITY**2)
        else:
            v13 = float(sphere_radius(pred.V_final))
            before = v13 * (1.0 - POLYDISPERSITY**2)
            after = v13 * (1.0 - r["sigma"] ** 2)
        r["R_before"], r["R_after"] = before / p.R_mean - 1.0, after / p.R_mean - 1.0
    for label, keep in groups:
        sel = [r for r in rows if keep(r)]
        for model, key in (
            (f"constant {POLYDISPERSITY}", "R_before"),
            ("predicted sigma", "R_after"),
        ):
            med, worst, i = _stats([r[key] for r in sel])
            say(
                f"| {label} ({len(sel)}) | {model} | {100 * med:.2f}% "
                f"| {100 * worst:.2f}% ({sel[i]['id']}) |"
            )
    moved = sorted(rows, key=lambda r: -abs(r["R_after"] - r["R_before"]))[:6]
    say("")
    say(
        "largest changes of R: "
        + ", ".join(
            f"{r['id']} ({r['split']}) {100 * r['R_before']:+.1f} -> {100 * r['R_after']:+.1f}%"
            for r in moved
        )
    )
    say("")
    say(si_figure_check())
    text = "\n".join(out)
    print(text)
    if args.markdown:
        Path(args.markdown).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
