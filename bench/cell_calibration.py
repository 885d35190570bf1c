"""Density model ``"cell"`` (elastocav.reduced.calibrated): its constant, its errors out of sample.

    python bench/cell_calibration.py [--standard] [--write] [--md bench/cell_calibration.md]

At every point of the shipped reference ensemble (elastocav/data/reference_ensemble.json) the
buffered cell's density n_cell ([C1]: the cell model with the sub-cavitation droplets' uptake, fast
path, 24 cells, rtol 1e-3). Then:

* the geometric constant G of [C2] = n_cell / n_3D, fitted as the absorber model's phi
  (least squares of log n_cell/n_3D weighted by 1/se^2) on the 16 single-rate Breakage FIT points
  only, with its standard error and chi^2/dof;
* every point's error of the model (n = n_cell / G, R and the polydispersity of [C3]) against the
  3D answer, with z = error / se, and the summary per split (fit / test), beside the models
  ``free_growth``, ``absorber`` and the SI theory on the same points;
* ``--standard``: the standard path (solve_density_dynamic(uptake=True)) at every point too, in
  the same process, side by side: its n against the fast path's and both times;
* ``--write``: elastocav/data/cell_uptake_predictions.json, the error map's stored n_cell (hash of
  each point's parameters, as cell_fast_predictions.json).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _load():
    from elastocav.ensemble import load_reference_ensemble

    return load_reference_ensemble()


def cell_densities(points, standard: bool) -> dict:
    """Point id -> {"n_cell", "wall_time"[, "n_standard", "wall_time_standard"]}."""
    from elastocav.reduced import cell_density, solve_density_dynamic

    out = {}
    for p in points:
        row = {}
        start = time.perf_counter()
        row["n_cell"] = cell_density(p.params)
        row["wall_time"] = time.perf_counter() - start
        if standard and p.params.material.cell_uptake:
            start = time.perf_counter()
            row["n_standard"] = solve_density_dynamic(p.params, uptake=True)
            row["wall_time_standard"] = time.perf_counter() - start
        out[p.id] = row
        print(f"  {p.id}: n_cell {row['n_cell']:.6g} ({row['wall_time'] * 1e3:.0f} ms)", flush=True)
    return out


def fit_geometry_factor(points, cells) -> tuple[float, float, float, int]:
    """G, its 1-sigma, chi^2/dof and the number of points: weighted mean of log(n_cell/n_3D)
    over the single-rate Breakage fit points (the closed form of the least squares)."""
    fit = [p for p in points if p.split == "fit" and p.kind == "breakage"]
    y = np.array([math.log(cells[p.id]["n_cell"] / p.n) for p in fit])
    w = np.array([1.0 / p.n_se**2 for p in fit])
    mean = float(np.sum(w * y) / np.sum(w))
    se = math.sqrt(1.0 / float(np.sum(w)))
    chi2 = float(np.sum(w * (y - mean) ** 2)) / (len(fit) - 1)
    G = math.exp(mean)
    return G, G * se, chi2, len(fit)


def errors(points, cells, G) -> list[dict]:
    """Per point: the model's prediction at G and the other models', against the 3D answer."""
    from elastocav.theory import predict_density
    from elastocav.theory.cell import prediction_from_cell

    rows = []
    for p in points:
        pred = prediction_from_cell(p.params, cells[p.id]["n_cell"], G)
        se_R = math.hypot(p.R_mean_se / p.R_mean, p.n_se / 3.0)
        row = {
            "id": p.id,
            "split": p.split,
            "batch": p.batch,
            "kind": p.kind,
            "n_3d": p.n,
            "se": p.n_se,
            "err_n": pred.n / p.n - 1.0,
            "z_n": (pred.n / p.n - 1.0) / p.n_se,
            "R_3d": p.R_mean,
            "err_R": pred.R_final / p.R_mean - 1.0,
            "z_R": (pred.R_final / p.R_mean - 1.0) / se_R,
            "err_poly": pred.polydispersity / p.record["result"]["polydispersity"] - 1.0,
        }
        for model in ("free_growth", "absorber", "si"):
            other = predict_density(p.params, model=model)
            row[f"{model}_n"] = other.n / p.n - 1.0
            row[f"{model}_R"] = other.R_final / p.R_mean - 1.0
        rows.append(row)
    return rows


def summary(rows) -> str:
    from scipy.stats import chi2

    lines = [
        "| points | model | n median | n worst | n within 10 % | R median | R worst | R within 4 % "
        "| chi^2 of n (dof; 95 % quantile) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    # batch 5's test points are fresh: no model's form was chosen while they were looked at
    groups = (
        ("fit", lambda r: r["split"] == "fit"),
        ("test, batches 1-4", lambda r: r["split"] == "test" and r["batch"] < 5),
        ("test, fresh (batch 5)", lambda r: r["batch"] == 5),
        ("test, all", lambda r: r["split"] == "test"),
    )
    for split, member in groups:
        sel = [r for r in rows if member(r)]
        if not sel:
            continue
        for model, key_n, key_R in (
            ("**cell**", "err_n", "err_R"),
            ("free_growth", "free_growth_n", "free_growth_R"),
            ("absorber", "absorber_n", "absorber_R"),
            ("SI theory", "si_n", "si_R"),
        ):
            en = np.array([abs(r[key_n]) for r in sel])
            eR = np.array([abs(r[key_R]) for r in sel])
            worst_n = max(sel, key=lambda r, k=key_n: abs(r[k]))["id"]
            worst_R = max(sel, key=lambda r, k=key_R: abs(r[k]))["id"]
            z2 = sum((r[key_n] / r["se"]) ** 2 for r in sel)
            lines.append(
                f"| {split} ({len(sel)}) | {model} | {np.median(en):.1%} | {en.max():.1%} "
                f"({worst_n}) | {int(np.sum(en <= 0.10))}/{len(sel)} | {np.median(eR):.1%} | "
                f"{eR.max():.1%} ({worst_R}) | {int(np.sum(eR <= 0.04))}/{len(sel)} | "
                f"{z2:.1f} ({len(sel)}; {chi2.ppf(0.95, len(sel)):.1f}) |"
            )
    return "\n".join(lines).replace("%", " %").replace("  %", " %")


def per_point(rows) -> str:
    lines = [
        "| point | split | batch | kind | n 3D (1/um^3) | se | cell err n (z) | R 3D (um) | cell err R (z) "
        "| cell err poly | free_growth n | absorber n | SI n |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in sorted(rows, key=lambda r: (r["split"] != "test", r["id"])):
        lines.append(
            f"| {r['id']} | {r['split']} | {r['batch']} | {r['kind']} | {r['n_3d']:.3e} | {r['se']:.1%} | "
            f"{r['err_n']:+.1%} ({r['z_n']:+.1f}) | {r['R_3d']:.2f} | {r['err_R']:+.1%} "
            f"({r['z_R']:+.1f}) | {r['err_poly']:+.0%} | {r['free_growth_n']:+.1%} | "
            f"{r['absorber_n']:+.1%} | {r['si_n']:+.0%} |"
        )
    return "\n".join(lines)


def standard_table(points, cells) -> str:
    rows = [(p, cells[p.id]) for p in points if "n_standard" in cells[p.id]]
    if not rows:
        return ""
    dn = [abs(c["n_cell"] / c["n_standard"] - 1.0) for _, c in rows]
    fast = np.array([c["wall_time"] for _, c in rows])
    std = np.array([c["wall_time_standard"] for _, c in rows])
    return (
        f"Fast against standard path (uptake, 24 cells, rtol 1e-3), {len(rows)} points, one "
        f"process: max |dn|/n {max(dn):.1e}; time per density fast median {np.median(fast):.3f} s "
        f"(max {fast.max():.3f} s), standard median {np.median(std):.2f} s (max {std.max():.2f} s),"
        f" speed-up median {np.median(std / fast):.0f}x."
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--standard", action="store_true", help="the standard path too")
    parser.add_argument("--write", action="store_true", help="write the stored predictions")
    parser.add_argument("--md", type=Path, help="write the tables to this markdown file")
    args = parser.parse_args(argv)
    import elastocav
    from elastocav.app.error_map import params_key
    from elastocav.reduced import CELL_GEOMETRY_FACTOR
    from elastocav.storage import write_json_atomic

    ensemble = _load()
    points = list(ensemble.points)
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    load = " / ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"buffered cell at {len(points)} points (load {load})", flush=True)
    cells = cell_densities(points, args.standard)
    G, G_se, chi2_dof, used = fit_geometry_factor(points, cells)
    fit_line = (
        f"G = n_cell / n_3D fitted on the {used} single-rate Breakage fit points: {G:.4f} +- "
        f"{G_se:.4f} (chi^2/dof {chi2_dof:.2f}); the module constant is {CELL_GEOMETRY_FACTOR}"
    )
    print(fit_line)
    if abs(G - CELL_GEOMETRY_FACTOR) > 2.0 * G_se:
        print("  the constant is more than 2 fit se from the refit: refit it", file=sys.stderr)
    rows = errors(points, cells, CELL_GEOMETRY_FACTOR)
    text = "\n\n".join(
        s
        for s in (
            f"Measured {stamp} (load {load}); command `python bench/cell_calibration.py "
            f"{' '.join(argv if argv is not None else sys.argv[1:])}`.".replace(f"{ROOT}/", ""),
            fit_line + ". The tables use the module constant.",
            standard_table(points, cells),
            summary(rows),
            per_point(rows),
        )
        if s
    )
    print(text)
    if args.md:
        args.md.write_text("# Density model `cell`: calibration and errors\n\n" + text + "\n")
    if args.write:
        payload = {
            "kind": "elastocav.cell_uptake_predictions",
            "generated_by": "python bench/cell_calibration.py --write",
            "date": stamp,
            "package_version": elastocav.__version__,
            "setting": {"n_cells": 24, "rtol": 1e-3, "uptake": True},
            "note": (
                "n_cell (1/um^3) of the buffered cell (elastocav.reduced.cell_density) at every "
                "point of the reference ensemble; the model 'cell' is n_cell / "
                "CELL_GEOMETRY_FACTOR; 'params' is the hash of the point's parameters "
                "(elastocav.app.error_map.params_key)"
            ),
            "points": {
                p.id: {
                    "params": params_key(p.params),
                    "n_cell": cells[p.id]["n_cell"],
                    "wall_time": cells[p.id]["wall_time"],
                }
                for p in points
            },
        }
        write_json_atomic(ROOT / "elastocav" / "data" / "cell_uptake_predictions.json", payload)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
