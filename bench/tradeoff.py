"""The speed-accuracy trade of every model, measured against a converged 3D reference ensemble.

For the Fig. 2 and Fig. 3 Breakage sets this runs

* the 3D solver (sphere coupling, default integrator etd2) on a 200 um box at the finest grid
  spacing for a few seeds: the reference (n, mean cavitated radius R, polydispersity, mean R(t));
* the 3D solver on coarser grids, with a looser error tolerance, and with the paper's method (point
  coupling with forward Euler -- ``SolverConfig(coupling="point")`` picks explicit Euler) on the
  same seeds (``--point-seeds``: fewer seeds for the costly forward-Euler rows);
* the reduced cell model at several radial resolutions (the runner's fast path,
  :func:`elastocav.reduced.density_fast`);
* the analytic theory;

and writes, for each model setting, its wall time, its seed-to-seed scatter (3D: the statistical
error of one run in that box) and its systematic relative error in n, R, polydispersity and
the growth curve (rms relative deviation of R(t) from the reference mean over the second half of the
quench), averaged over the two parameter sets (the larger of the two errors is kept, so the table
is conservative). Outputs: ``elastocav/data/tradeoff.json`` (the table the scene runner reads) and
``bench/tradeoff.md`` (the tables).

It then compares the fast models with the 3D reference ensemble (``elastocav/data/
reference_ensemble.json``, ``bench/reference_ensemble.py``) region by region, with the error map's
hyperparameters and the leave-one-out check of its uncertainty (:mod:`elastocav.app.error_map`), and plots each model's n and R
against the 3D ones (``bench/tradeoff.png``, log-log with the 1:1 line).

Run: ``python bench/tradeoff.py [--seeds 3] [--box 200] [--point-seeds K] [--quick]``; with
``--ensemble-only`` the 3D rows are kept, the theory and cell-model rows recomputed against the
stored 3D references, and the ensemble part redone; with ``--markdown-only`` the table file is
read as it is (nothing recomputed or re-timed) and only ``bench/tradeoff.md`` and the plot are
redone.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from elastocav import get_preset
from elastocav.storage import dumps_json, git_commit, write_json_atomic, write_text_atomic

ROOT = Path(__file__).resolve().parents[1]
SETS = ("fig2_breakage", "fig3_breakage")


def _run_3d(params, box_length, spacing, seed, coupling="sphere", error_tolerance=1e-2):
    from elastocav.validation import Box, sample_droplets, simulate_droplets
    from elastocav.validation.analysis import DropletStatistics

    box = Box(length=box_length, spacing=spacing)
    droplets = sample_droplets(params, box_length, rng=seed)
    t_end = params.t_final
    start = time.perf_counter()
    res = simulate_droplets(
        params,
        box,
        droplets,
        t_end=t_end,
        config=_config(coupling, error_tolerance),
        save_times=np.linspace(0, t_end, 41),
    )
    wall = time.perf_counter() - start
    stats = DropletStatistics(params.R_cav, box_length**3).compute(res.radii[-1])
    big = res.radii[-1] > params.R_cav
    mean_R_t = res.radii[:, big].mean(axis=1) if big.any() else np.full(len(res.times), math.nan)
    return {
        "n": stats.density,
        "R": stats.mean_radius,
        "poly": stats.polydispersity,
        "times": res.times,
        "R_t": mean_R_t,
        "wall": wall,
    }


def _config(coupling, error_tolerance):
    """The solver settings of a row: the paper's method (point coupling, whose default integrator
    is forward Euler) or etd2 with sphere coupling at ``error_tolerance``."""
    from elastocav.validation import SolverConfig

    if coupling == "point":
        return SolverConfig(coupling=coupling)
    return SolverConfig(coupling=coupling, error_tolerance=error_tolerance)


#: ``--cache DIR``: finished 3D runs (one JSON file each, elastocav.app.sweep.ResultCache), so
#: that an interrupted or split benchmark recomputes only what is missing. The key is the run's
#: parameters, box, grid, seed and every SolverConfig field (defaults included) and the package
#: version -- not the solver's source: each run records the commit it ran on, and the table
#: lists them. Empty the folder after a change of the solver.
CACHE: list[Path] = []


def _run_3d_cached(params, box_length, spacing, seed, coupling="sphere", error_tolerance=1e-2):
    """:func:`_run_3d` through the ``--cache`` folder (if any); adds the run's solver commit."""
    if not CACHE:
        return {
            **_run_3d(params, box_length, spacing, seed, coupling, error_tolerance),
            "git_commit": git_commit(ROOT),
        }
    import dataclasses

    from elastocav.app.sweep import Job, ResultCache

    config = dataclasses.asdict(_config(coupling, error_tolerance))
    job = Job(
        "bench/tradeoff.py:_run_3d",
        params,
        seed=int(seed),
        options={"box": float(box_length), "grid_spacing": float(spacing), "config": config},
    )
    cache = ResultCache(CACHE[0])
    stored = cache.get(job.key())
    if stored is None:
        run = _run_3d(params, box_length, spacing, seed, coupling, error_tolerance)
        stored = {
            **run,
            "git_commit": git_commit(ROOT),
            "finished": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "load": os.getloadavg()[0],
        }
        cache.put(job, stored)
        stored = json.loads(dumps_json(stored))  # as a later read gives it back
    # JSON null (a NaN of the growth curve: no droplet cavitated yet) -> NaN
    for key in ("times", "R_t"):
        stored[key] = np.array(stored[key], dtype=float)
    for key in ("n", "R", "poly"):
        stored[key] = math.nan if stored[key] is None else stored[key]
    return stored


def _growth_error(times, R_t, ref_times, ref_R_t, t_final):
    late = ref_times >= 0.5 * t_final
    model = np.interp(ref_times[late], times, R_t)
    return float(np.sqrt(np.mean((model / ref_R_t[late] - 1) ** 2)))


def measure(name, seeds, box_length, spacings, quick, point_seeds=None):
    """Rows of (model, setting, errors, wall time) for one parameter set."""
    from elastocav.theory import DENSITY_MODELS

    params = get_preset(name)
    finest, coarser = spacings[-1], spacings[:-1]
    ref_runs = [_run_3d_cached(params, box_length, finest, s) for s in seeds]
    ref = {k: float(np.mean([r[k] for r in ref_runs])) for k in ("n", "R", "poly")}
    ref_times = ref_runs[0]["times"]
    ref_R_t = np.nanmean([r["R_t"] for r in ref_runs], axis=0)
    scatter = float(np.std([r["n"] for r in ref_runs]) / ref["n"] / math.sqrt(len(seeds)))
    commits = set()
    t_final = params.t_final
    rows = []

    def row(model, setting, n, R, poly, growth, wall, scatter=None):
        errors = {"density": n / ref["n"] - 1, "final_radius": R / ref["R"] - 1}
        if poly is not None:
            errors["polydispersity"] = poly / ref["poly"] - 1
            errors["size_distribution"] = errors["polydispersity"]
        if growth is not None:
            errors["growth_curve"] = growth
        rows.append(
            {
                "set": name,
                "model": model,
                "setting": setting,
                "errors": errors,
                "scatter": scatter or {},
                "wall_time": wall,
            }
        )

    for density_model in DENSITY_MODELS:
        pred, wall = _timed_prediction(params, density_model)
        setting = {"density_model": density_model}
        row("theory", setting, pred.n, pred.R_final, None, None, wall)
    for n_cells, rtol in REDUCED_SETTINGS:
        d, wall = _timed_cell_model(params, n_cells, rtol)
        growth = _growth_error(d.times, d.R, ref_times, ref_R_t, t_final)
        row("reduced", {"n_cells": n_cells, "rtol": rtol}, d.n, d.R_final, None, growth, wall)
    # the knobs: grid spacing, coupling, and etd2's step control (error tolerance)
    knobs = [("sphere", h, 1e-2) for h in (*coarser, finest)]
    knobs += [("sphere", coarser[0], 5e-2), *(("point", h, None) for h in coarser)]
    for coupling, h, tol in knobs:
        some = seeds if coupling == "sphere" or point_seeds is None else seeds[:point_seeds]
        runs = (
            ref_runs
            if (coupling == "sphere" and h == finest and tol == 1e-2)
            else [_run_3d_cached(params, box_length, h, s, coupling, tol) for s in some]
        )
        means = {k: float(np.mean([r[k] for r in runs])) for k in ("n", "R", "poly")}
        R_t = np.nanmean([r["R_t"] for r in runs], axis=0)
        growth = _growth_error(runs[0]["times"], R_t, ref_times, ref_R_t, t_final)
        wall = float(np.mean([r["wall"] for r in runs]))
        # seed-to-seed scatter of one run (one box): the statistical error of a single 3D run
        spread = {
            obs: float(np.std([r[k] for r in runs], ddof=1) / means[k]) if len(runs) > 1 else None
            for obs, k in (("density", "n"), ("final_radius", "R"), ("polydispersity", "poly"))
        }
        spread["size_distribution"] = spread["polydispersity"]
        setting = {
            "grid_spacing": h,
            "coupling": coupling,
            "box": box_length,
            "integrator": "explicit" if coupling == "point" else "etd2",
        }
        if tol is not None:
            setting["error_tolerance"] = tol
        row("3d", setting, means["n"], means["R"], means["poly"], growth, wall, spread)
        commits.update(r["git_commit"] for r in runs)
    return rows, {
        "set": name,
        "reference": ref,
        "seeds": list(seeds),
        "box": box_length,
        "grid_spacing": finest,
        "density_standard_error": scatter,
        "runs_git_commit": sorted(commits),
    }


def combine(rows):
    """One row per (model, setting): the larger |error| of the parameter sets, the mean time (and
    the larger load time, where the rows have one)."""
    out = {}
    for r in rows:
        key = _setting_key(r)
        entry = out.setdefault(
            key,
            {
                "model": r["model"],
                "setting": r["setting"],
                "errors": {},
                "times": [],
                "scatter": {},
            },
        )
        entry["times"].append(r["wall_time"])
        if "load_time" in r:
            entry["load_time"] = max(r["load_time"], entry.get("load_time", 0.0))
        for obs, e in r["scatter"].items():
            if e is not None:  # None: one seed only, no scatter
                entry["scatter"][obs] = max(e, entry["scatter"].get(obs, 0.0))
        for obs, e in r["errors"].items():
            if obs not in entry["errors"] or abs(e) > abs(entry["errors"][obs]):
                entry["errors"][obs] = e
    return [
        {
            "model": e["model"],
            "setting": e["setting"],
            "errors": e["errors"],
            "scatter": e["scatter"],
            "wall_time": float(np.mean(e["times"])),
            **({"load_time": e["load_time"]} if "load_time" in e else {}),
        }
        for e in out.values()
    ]


#: The fast models of the ensemble comparison: key in the error map -> label.
FAST_MODELS = {
    "theory:si": "SI theory",
    "theory:absorber": "absorber",
    "theory:free_growth": "free growth (new)",
    "theory:cell": "cell + uptake / G",
    "reduced": "cell model",
}


def _regions(point) -> list[str]:
    """The regions of the per-region table a design point belongs to."""
    p = point.params
    if point.kind == "neo_hookean":
        return ["Neo-Hookean"]
    if point.kind == "multi_rate":
        return ["multi-rate protocols"]
    alpha = p.alpha
    speed = "slow" if alpha < 4.64e-6 else ("medium" if alpha < 2.15e-5 else "fast")
    spread = "eta/m < 1e5 E" if p.eta_over_m / p.E < 1e5 else "eta/m >= 1e5 E"
    pressures = point.record.get("pressures", "scaled")
    return [
        "Breakage, all linear quenches",
        f"Breakage, {speed} quench (alpha {'< 4.6e-6' if speed == 'slow' else ('4.6e-6..2.2e-5' if speed == 'medium' else '>= 2.2e-5')} 1/s)",
        f"Breakage, {spread}",
        f"Breakage, pressures {'scaled with E' if pressures == 'scaled' else 'independent of E'}",
    ]


def _fmt_pair(values) -> str:
    v = [abs(x) for x in values if math.isfinite(x)]
    if not v:
        return "-"
    return f"{np.median(v):.0%} / {max(v):.0%}"


def ensemble_section(ensemble, error_map) -> str:
    """Markdown: per-region errors of the fast models against the 3D reference ensemble, the
    error map's kriging with its leave-one-out coverage, and the per-point table."""
    from elastocav.app.error_map import OBSERVABLES, predicts

    models = [m for m in FAST_MODELS if m in error_map.models]
    errors = {
        (m, obs): error_map.design_errors.get((m, obs), {})
        for m in models
        for obs in OBSERVABLES
        if predicts(m, obs)
    }
    poly_models = [m for m in models if predicts(m, "polydispersity")]
    regions: dict[str, list] = {}
    for point in ensemble:
        if math.isfinite(point.n):
            for region in _regions(point):
                regions.setdefault(region, []).append(point)
    head = "| region | points | " + " | ".join(
        f"{FAST_MODELS[m]} n | {FAST_MODELS[m]} R" for m in models
    )
    lines = [
        "## Fast models against the 3D reference ensemble",
        "",
        f"Source: `{ensemble.source}` ({len(ensemble)} points, generated by "
        f"`{ensemble.meta.get('generated_by')}`, commit {ensemble.meta.get('git_commit', '?')[:8]}"
        f"{'' if ensemble.meta.get('complete') else '; PARTIAL: not every seed finished'}). "
        "Entries: median / largest |relative error| of the model against the 3D answer over the "
        "region's points (fit and test points together; the 3D answer's own standard error is in "
        "the per-point table).",
        "",
        head + " |",
        "|---|---|" + "---|---|" * len(models),
    ]
    for region, points in regions.items():
        cells = []
        for m in models:
            for obs in ("density", "final_radius"):
                cells.append(_fmt_pair([errors[m, obs].get(p.id, math.nan) for p in points]))
        lines.append(f"| {region} | {len(points)} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "The rows 'eta/m < 1e5 E' and 'pressures scaled with E' (and their complements) hold the "
        "same points: the design confounds the two (bench/reference_ensemble.py, KNOWN FLAW).",
        "",
        "The polydispersity std R/<R>, per region (the models that predict it: "
        + ", ".join(FAST_MODELS[m] for m in poly_models)
        + "; the SI theory and the cell model predict none). Entries as above: median / largest "
        "|relative error| over fit and test points together, then over the points the model was "
        "not fitted on (the points of its error map):",
        "",
        "| region | points | "
        + " | ".join(f"{FAST_MODELS[m]} all | {FAST_MODELS[m]} not fitted" for m in poly_models)
        + " |",
        "|---|---|" + "---|---|" * len(poly_models),
    ]
    mapped = {
        m: {
            i
            for g in error_map.groups(m, "polydispersity")
            for i in error_map.point_ids(m, "polydispersity", g)
        }
        for m in poly_models
    }
    for region, points in regions.items():
        cells = []
        for m in poly_models:
            e = errors[m, "polydispersity"]
            cells.append(_fmt_pair([e.get(p.id, math.nan) for p in points]))
            cells.append(_fmt_pair([e.get(p.id, math.nan) for p in points if p.id in mapped[m]]))
        lines.append(f"| {region} | {len(points)} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Error map (elastocav.app.error_map; what the scene runner uses): kriging of the log "
        "error per group; s, length: its signal standard deviation and correlation length (scaled "
        "coordinates; 'Breakage's': too few points, borrowed); at the default scene (Fig. 2 "
        "Breakage): the map's relative error +- its 1-sigma uncertainty; far: the uncertainty far "
        "from every point; LOO: how often a point's residual, predicted from the others with the "
        "hyperparameters refitted, lies within 1 / 2 predicted standard deviations (Gaussian: "
        "68 % / 95 %).",
        "",
        "| model | observable | group | points | s | length | default scene | far | LOO 1 / 2 sigma |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    from elastocav.app.scene import parse_scene

    default = parse_scene({}).params  # the scene `elastocav run` runs without a file
    pooled = []
    for m in models:
        for obs in (o for o in OBSERVABLES if predicts(m, o)):
            for group in error_map.groups(m, obs):
                kriging = error_map.kriging(m, obs, group)
                loo = error_map.leave_one_out_check(m, obs, group)
                if group == "breakage" and obs != "polydispersity":
                    pooled.append(loo.z)
                coverage = f"{loo.coverage(1):.0%} / {loo.coverage(2):.0%}" if len(loo.z) else "-"
                at = "-"
                if group == "breakage":
                    est = error_map.estimate(default, m, obs)
                    at = f"{est.error:+.1%} +- {est.uncertainty:.1%}"
                hyper = "Breakage's" if kriging.borrowed else f"{kriging.signal:.3f}"
                length = "Breakage's" if kriging.borrowed else f"{kriging.length:.3g}"
                lines.append(
                    f"| {FAST_MODELS[m]} | {obs} | {group} | {len(kriging.y)} | {hyper} | "
                    f"{length} | {at} | {math.expm1(kriging.prior_std):.0%} | {coverage} |"
                )
    z = np.abs(np.concatenate(pooled)) if pooled else np.zeros(0)
    if z.size:
        lines += [
            "",
            f"Pooled over the Breakage maps of n and R: {z.size} leave-one-out residuals, "
            f"{np.mean(z <= 1):.0%} within 1 sigma, {np.mean(z <= 2):.0%} within 2 sigma "
            "(the residuals of one model share their points, so they are not independent).",
        ]
    lines += [
        "",
        "Per point (3D: n in 1/um^3 with its relative standard error SE (seed scatter, at least "
        "Poisson), R in um, the polydispersity sigma = std R/<R> with its relative SE (seed "
        "scatter of the per-seed sigma, at least 1/sqrt(2(N-1)) of N pooled radii); models: "
        "relative error):",
        "",
        "| point | split | 3D n | SE n | 3D R | 3D sigma | SE sigma | "
        + " | ".join(f"{FAST_MODELS[m]} n | {FAST_MODELS[m]} R" for m in models)
        + "".join(f" | {FAST_MODELS[m]} sigma" for m in poly_models)
        + " |",
        "|---|---|---|---|---|---|---|" + "---|---|" * len(models) + "---|" * len(poly_models),
    ]
    for p in ensemble:
        cells = []
        for m in models:
            for obs in ("density", "final_radius"):
                e = errors[m, obs].get(p.id, math.nan)
                cells.append(f"{e:+.0%}" if math.isfinite(e) else "-")
        for m in poly_models:
            e = errors[m, "polydispersity"].get(p.id, math.nan)
            cells.append(f"{e:+.0%}" if math.isfinite(e) else "-")
        se = "-" if p.n_se is None else f"{p.n_se:.1%}"
        flag = "" if p.record["result"]["n_se_below_5pc"] else " (>5 %)"
        sigma_se = p.polydispersity_se
        sigma_se = f"{sigma_se:.1%}" if math.isfinite(sigma_se) else "-"
        lines.append(
            f"| {p.id} | {p.split} | {p.n:.3g} | {se}{flag} | {p.R_mean:.3g} | "
            f"{p.polydispersity:.3f} | {sigma_se} | " + " | ".join(cells) + " |"
        )
    return "\n".join(lines)


def plot_predicted_vs_3d(ensemble, error_map, path) -> None:
    """Log-log predicted vs 3D n and R with the 1:1 line (filled: fit points, open: test)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6), constrained_layout=True)
    markers = {
        "theory:si": "o",
        "theory:absorber": "D",
        "theory:free_growth": "^",
        "theory:cell": "v",
        "reduced": "s",
    }
    colors = {
        "theory:si": "C0",
        "theory:absorber": "C2",
        "theory:free_growth": "C3",
        "theory:cell": "C4",
        "reduced": "C1",
    }
    for ax, obs, name, unit in (
        (axes[0], "density", "n", "1/um^3"),
        (axes[1], "final_radius", "R_mean", "um"),
    ):
        ref_all = []
        for m in FAST_MODELS:
            if m not in error_map.models:
                continue
            e = error_map.design_errors.get((m, obs), {})
            for split, fill in (("fit", True), ("test", False)):
                pts = [p for p in ensemble if p.split == split and p.id in e]
                x = np.array([getattr(p, name) for p in pts])
                y = x * (1 + np.array([e[p.id] for p in pts]))
                ref_all += list(x) + list(y)
                ax.loglog(
                    x,
                    y,
                    markers[m],
                    color=colors[m],
                    mfc=colors[m] if fill else "none",
                    ls="none",
                    label=f"{FAST_MODELS[m]} ({split})",
                )
        # the 3D answer's standard error (seed scatter, at least Poisson) as a horizontal bar
        done = [p for p in ensemble if math.isfinite(getattr(p, name))]
        se = "n_se" if name == "n" else "R_mean_se"
        x = np.array([getattr(p, name) for p in done])
        xerr = x * np.array([p.record["result"][se] or 0.0 for p in done])
        ax.errorbar(x, x, xerr=xerr, fmt="none", ecolor="0.6", elinewidth=0.8, zorder=0)
        if ref_all:
            lo, hi = min(ref_all) / 1.3, max(ref_all) * 1.3
            ax.loglog([lo, hi], [lo, hi], "k-", lw=0.8, label="1:1")
            for f in (0.9, 1.1):
                ax.loglog([lo, hi], [lo * f, hi * f], "k:", lw=0.6)
        ax.set(xlabel=f"3D {name} [{unit}]", ylabel=f"model {name} [{unit}]")
        if name == "R_mean":  # a decade only: plain numbers instead of overlapping 10^x labels
            from matplotlib.ticker import NullFormatter, ScalarFormatter

            for axis in (ax.xaxis, ax.yaxis):
                axis.set_major_formatter(ScalarFormatter())
                axis.set_minor_formatter(NullFormatter())
            ax.set_xticks([2, 3, 5, 10, 20, 30])
            ax.set_yticks([2, 3, 5, 10, 20, 30])
    axes[0].set_title("density of cavitated droplets (dotted: +-10 %; grey: 3D SE)")
    axes[1].set_title("mean final radius (dotted: +-10 %)")
    axes[1].legend(fontsize=7, ncol=2)
    from elastocav.storage import savefig_atomic

    savefig_atomic(fig, path, dpi=110)
    plt.close(fig)


def _knob_table(payload) -> str:
    table = payload["rows"]
    lines = [
        "## Model settings on the Fig. 2 / Fig. 3 Breakage sets",
        "",
        f"Generated by `{payload['generated_by']}` on {payload['date']}: errors against the 3D "
        "sphere-coupling runs at the finest grid spacing (same seeds), the larger |error| of the two "
        "sets; the scatter is that of one run in the benchmark's box. The scene runner takes the "
        "fast models' errors of n and R, and of the polydispersity of the density models that "
        "predict one, from the error map below instead (at the scene's parameters); it uses these "
        "rows for the 3D solver and for the other observables.",
        "",
        "3D runs on solver commit(s) "
        + ", ".join(
            sorted({c[:8] for ref in payload["reference"] for c in ref.get("runs_git_commit", [])})
            or ["not recorded"]
        )
        + "; times: single-core wall time of one run on the shared benchmark machine (load in "
        "the commit message); load (s): the fast rows' one-off cost in a fresh process (first "
        "call less a warm one: imports, the cell model's compiled kernels), which the runner adds "
        "to the time.",
        "",
        "| model | setting | err n | err R | err poly | err R(t) | scatter n (one run) | time (s) "
        "| load (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    if any(r["model"] == "3d" and "integrator" not in r["setting"] for r in table):
        lines[3:3] = [
            "**Stale:** the 3D and cell-model rows (and the 3D references) were measured on "
            f"{payload['date']} with the first-order `fast` integrator, before issue 10's "
            "corrections; the point rows are NOT the paper's method (point + forward Euler). The "
            f"theory rows are current ({payload.get('theory_rows_updated', 'not updated')}). "
            "Regenerate with `python bench/tradeoff.py` (not done: in the session of 2026-12-15 "
            "the machine's CPU went to the reference ensemble).",
            "",
        ]
    for r in table:
        e = r["errors"]

        def fmt(k, e=e):
            return f"{e[k]:+.1%}" if k in e else "-"

        setting = ", ".join(f"{k}={v}" for k, v in r["setting"].items()) or "-"
        lines.append(
            f"| {r['model']} | {setting} | {fmt('density')} | {fmt('final_radius')} | "
            f"{fmt('polydispersity')} | {fmt('growth_curve')} | "
            f"{r['scatter'].get('density') or 0.0:.1%} | {r['wall_time']:.3g} | "
            + (f"{r['load_time']:.2g} |" if "load_time" in r else "- |")
        )
    for ref in payload["reference"]:
        lines.append(
            f"\nreference {ref['set']}: n = {ref['reference']['n']:.4g} um^-3 "
            f"(standard error {ref['density_standard_error']:.1%}), R = {ref['reference']['R']:.3f} um, "
            f"polydispersity {ref['reference']['poly']:.3f}; box {ref['box']} um, h = {ref['grid_spacing']} um, "
            f"seeds {ref['seeds']}"
        )
    return "\n".join(lines)


#: Timed calls per theory row (after one warm-up call); the row records their median.
THEORY_TIMING_CALLS = 7


def _timed_prediction(params, density_model: str):
    """(prediction, median wall time in s) of ``predict_density(params, model=density_model)``:
    one warm-up call (first-call costs: numpy paths, the cavitation-time caches), then the median
    of :data:`THEORY_TIMING_CALLS` calls, each with alpha moved by 1e-9 relative so that no cache
    answers it. A single first call on a loaded machine varied 2-15 ms, which decided the runner's
    choice between millisecond models."""
    from elastocav.theory import predict_density

    pred = predict_density(params, model=density_model)
    times = []
    for k in range(THEORY_TIMING_CALLS):
        q = params.replace(alpha=params.alpha * (1.0 + 1e-9 * (k + 1)))
        start = time.perf_counter()
        predict_density(q, model=density_model)
        times.append(time.perf_counter() - start)
    return pred, float(np.median(times))


#: The cell model's settings (radial cells, rtol) of the table.
REDUCED_SETTINGS = ((8, 3e-2), (16, 1e-2), (24, 1e-3), (48, 1e-4))
#: Timed calls per cell-model row (after one warm-up call that compiles or loads the kernels).
CELL_TIMING_CALLS = 3


def _timed_cell_model(params, n_cells: int, rtol: float):
    """(result, median wall time in s) of the runner's cell-model path,
    :func:`elastocav.reduced.density_fast` with its error estimate (density, final radius,
    growth curve; bench/bench_reduced.md), after one warm-up call."""
    from elastocav.reduced import density_fast

    def call():
        return density_fast(params, n_cells=n_cells, rtol=rtol, error_estimate=True)

    result = call()
    times = []
    for _ in range(CELL_TIMING_CALLS):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return result, float(np.median(times))


#: Fresh interpreters per load-time measurement (their median).
LOAD_TIMING_PROCESSES = 3

#: What a fresh process of ``elastocav run`` holds before it calls its model, then the model's
#: first and second call (``{call}``) at the Fig. 3 set: prints first - second.
_LOAD_SCRIPT = """
import time
import elastocav.app.runner
from elastocav import get_preset
params = get_preset("fig3_breakage")
def call():
    {call}
start = time.perf_counter(); call(); first = time.perf_counter() - start
start = time.perf_counter(); call(); warm = time.perf_counter() - start
print(max(first - warm, 0.0))
"""


def _load_time(model: str, setting: dict) -> float:
    """One-off cost (s) of a fast row's model in a fresh process: its first call less a warm
    one (the imports it brings, numba's kernels loaded from their cache for the cell model),
    median of :data:`LOAD_TIMING_PROCESSES` interpreters. ``elastocav run`` answers one scene
    per process, so the runner counts it (runner.INDISTINGUISHABLE_COST)."""
    if model == "theory":
        call = (
            "from elastocav.theory.models import predict_density; "
            f"predict_density(params, model={setting['density_model']!r})"
        )
    else:
        call = (
            "from elastocav.reduced import density_fast; density_fast(params, n_cells="
            f"{setting['n_cells']}, rtol={setting['rtol']!r}, error_estimate=True)"
        )
    script = _LOAD_SCRIPT.format(call=call)
    times = [
        float(
            subprocess.run(
                [sys.executable, "-c", script], capture_output=True, text=True, check=True
            ).stdout.split()[-1]
        )
        for _ in range(LOAD_TIMING_PROCESSES)
    ]
    return float(np.median(times))


def _setting_key(row: dict) -> tuple[str, str]:
    """(model, setting as canonical JSON): a table row's identity across the parameter sets."""
    return row["model"], dumps_json(row["setting"], sort_keys=True)


def _attach_load_times(rows: list[dict], stored: dict | None = None) -> None:
    """Give every theory and cell-model row its setting's :func:`_load_time`, measured once per
    setting (the load does not depend on the parameter set); ``stored``: setting key -> a load
    time to keep instead of measuring."""
    loads = dict(stored or {})
    for r in rows:
        if r["model"] in ("theory", "reduced"):
            key = _setting_key(r)
            if key not in loads:
                loads[key] = _load_time(r["model"], r["setting"])
            r["load_time"] = loads[key]


def _refresh_reduced_rows(payload: dict, retime: bool = True) -> list[dict]:
    """The cell-model rows recomputed with the runner's fast path against the stored 3D
    references (density and final radius; milliseconds); with ``retime`` re-timed, else a stored
    row keeps its time (the fast path's since 2026-12-22, measured on a quiet core; a refresh on
    a loaded one would move the runner's choice between the cell model and the theory by load). The growth-curve error needs the 3D runs' mean R(t), which the file does not
    keep: it stays the stored one, whose curve the fast path reproduces (the same method at a
    density within 1e-4, bench/bench_reduced.md)."""
    stored = {
        (r["set"], dumps_json(r["setting"], sort_keys=True)): r
        for r in payload["per_set"]
        if r["model"] == "reduced"
    }
    rows = []
    for ref in payload["reference"]:
        params = get_preset(ref["set"])
        for n_cells, rtol in REDUCED_SETTINGS:
            setting = {"n_cells": n_cells, "rtol": rtol}
            d, wall = _timed_cell_model(params, n_cells, rtol)
            errors = {
                "density": d.n / ref["reference"]["n"] - 1,
                "final_radius": d.R_final / ref["reference"]["R"] - 1,
            }
            old = stored.get((ref["set"], dumps_json(setting, sort_keys=True)))
            if old is not None and "growth_curve" in old["errors"]:
                errors["growth_curve"] = old["errors"]["growth_curve"]
            if old is not None and not retime:  # as the theory rows: the stored time stays
                wall = old["wall_time"]
            rows.append(
                {
                    "set": ref["set"],
                    "model": "reduced",
                    "setting": setting,
                    "errors": errors,
                    "scatter": {},
                    "wall_time": wall,
                }
            )
    return rows


def _refresh_theory_rows(payload: dict, retime: bool = False) -> dict:
    """The theory rows of every density model recomputed against the stored 3D references (the
    same arithmetic as :func:`measure`; milliseconds), the cell-model rows too
    (:func:`_refresh_reduced_rows`), the 3D rows kept. The errors
    are deterministic and always recomputed; a row's stored wall time is kept unless ``retime``
    (a model without a stored row is timed): the file's times should come from one run on an
    idle machine, and this refresh is often run on a loaded one (at load 3 it timed the theory
    10x slower, 2026-12-22)."""
    from elastocav.theory import DENSITY_MODELS

    stored = {
        (r["set"], r["setting"]["density_model"]): r["wall_time"]
        for r in payload["per_set"]
        if r["model"] == "theory"
    }
    per_set = [r for r in payload["per_set"] if r["model"] not in ("theory", "reduced")]
    per_set += _refresh_reduced_rows(payload, retime=retime)
    for ref in payload["reference"]:
        params = get_preset(ref["set"])
        for density_model in DENSITY_MODELS:
            pred, wall = _timed_prediction(params, density_model)
            if not retime and (ref["set"], density_model) in stored:
                wall = stored[ref["set"], density_model]
            per_set.append(
                {
                    "set": ref["set"],
                    "model": "theory",
                    "setting": {"density_model": density_model},
                    "errors": {
                        "density": pred.n / ref["reference"]["n"] - 1,
                        "final_radius": pred.R_final / ref["reference"]["R"] - 1,
                    },
                    "scatter": {},
                    "wall_time": wall,
                }
            )
    # the fast rows' one-off cost in a fresh process: the stored one kept unless retime, as the times
    stored = {_setting_key(r): r["load_time"] for r in payload["per_set"] if "load_time" in r}
    _attach_load_times(per_set, None if retime else stored)
    order = {"theory": 0, "reduced": 1, "3d": 2}
    per_set.sort(key=lambda r: order[r["model"]])
    return {
        **payload,
        "units": {**payload.get("units", {}), "load_time": "s"},
        "per_set": per_set,
        "rows": combine(per_set),
        "theory_rows_updated": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
        + " by python bench/tradeoff.py --ensemble-only"
        + (" --retime" if retime else "")
        + " (the cell-model rows' errors too, fast path; rows without a stored time"
        + (", and with --retime every row," if retime else "")
        + f" timed at load {os.getloadavg()[0]:.1f})",
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--box", type=float, default=200.0)
    parser.add_argument("--quick", action="store_true", help="100 um box, 2 seeds, h = 5 and 4 um")
    parser.add_argument(
        "--point-seeds", type=int, default=None, help="seeds of the forward-Euler point rows"
    )
    parser.add_argument(
        "--ensemble-only",
        action="store_true",
        help="keep the 3D rows of --out; recompute the theory and cell-model rows and redo the "
        "ensemble table and the plot",
    )
    parser.add_argument(
        "--markdown-only",
        action="store_true",
        help="keep --out as it is (no row recomputed or re-timed); redo bench/tradeoff.md and the "
        "plot from it and the ensemble",
    )
    parser.add_argument(
        "--retime",
        action="store_true",
        help="with --ensemble-only: also re-time the theory rows (else their stored times stay)",
    )
    parser.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="folder of finished 3D runs (reused; not part of the recorded command: the numbers "
        "are those of an uncached run)",
    )
    parser.add_argument("--out", type=Path, default=ROOT / "elastocav" / "data" / "tradeoff.json")
    args = parser.parse_args(argv)
    CACHE[:] = [] if args.cache is None else [args.cache]
    if args.markdown_only:
        payload = json.loads(args.out.read_text())
    elif args.ensemble_only:
        payload = json.loads(args.out.read_text())
        payload = _refresh_theory_rows(payload, retime=args.retime)
        write_json_atomic(args.out, payload)
    else:
        if args.quick:
            seeds, box, spacings = (1, 2), 100.0, (5.0, 4.0)
        else:
            seeds, box, spacings = tuple(range(1, args.seeds + 1)), args.box, (5.0, 4.0, 2.5)
        rows, refs = [], []
        for name in SETS:
            r, ref = measure(name, seeds, box, spacings, args.quick, args.point_seeds)
            rows += r
            refs.append(ref)
        _attach_load_times(rows)
        given = list(argv if argv is not None else sys.argv[1:])
        if "--cache" in given:  # the cache does not change a number: not part of the command
            i = given.index("--cache")
            del given[i : i + 2]
        given = [a for a in given if not a.startswith("--cache=")]
        command = "python bench/tradeoff.py" + "".join(f" {a}" for a in given)
        payload = {
            "generated_by": command,
            "date": time.strftime("%Y-%m-%d"),
            "reference": refs,
            "note": "errors relative to the 3D sphere-coupling ensemble at the finest grid (same "
            "seeds); the larger |error| of the Fig. 2 and Fig. 3 sets; wall times on the benchmark "
            "machine",
            "rows": combine(rows),
            "per_set": rows,
            "units": {
                "errors": "1 (relative)",
                "scatter": "1 (relative)",
                "wall_time": "s",
                "load_time": "s",
                "setting.grid_spacing": "um",
                "setting.box": "um",
                "setting.n_cells": "1",
                "setting.rtol": "1",
                "setting.error_tolerance": "1",
                "setting.growth_tolerance": "1",
            },
        }
        if not args.quick:
            write_json_atomic(args.out, payload)  # standard JSON: an unmeasured value is null
    text = _knob_table(payload)
    if not args.quick:
        from elastocav.app.error_map import ErrorMap
        from elastocav.ensemble import load_reference_ensemble

        ensemble = load_reference_ensemble()
        error_map = ErrorMap(ensemble)
        text += "\n\n" + ensemble_section(ensemble, error_map)
        text += (
            "\n\n![predicted vs 3D](tradeoff.png)\n\n"
            "`tradeoff.png`: each fast model's n and R against the 3D ensemble's, log-log, with the "
            "1:1 line (filled markers: fit points, open: test points)."
        )
        write_text_atomic(
            ROOT / "bench" / "tradeoff.md", "# Speed-accuracy trade\n\n" + text + "\n"
        )
        plot_predicted_vs_3d(ensemble, error_map, ROOT / "bench" / "tradeoff.png")
    print(text)


if __name__ == "__main__":
    main()
