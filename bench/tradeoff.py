"""The speed-accuracy trade of every model, measured against a converged 3D reference ensemble.

For the Fig. 2 and Fig. 3 Breakage sets this runs

* the 3D solver (sphere coupling, default integrator etd2) on a 200 um box at the finest grid
  spacing for a few seeds: the reference (n, mean cavitated radius R, polydispersity, mean R(t));
* the 3D solver on coarser grids, with a looser error tolerance, and with the paper's method (point
  coupling with forward Euler -- ``SolverConfig(coupling="point")`` picks explicit Euler) on the
  same seeds (``--point-seeds``: fewer seeds for the costly forward-Euler rows);
* the reduced cell model at several radial resolutions;
* the analytic theory;

and writes, for each model setting, its wall time, its seed-to-seed scatter (3D: the statistical
error of one run in that box) and its systematic relative error in n, R, polydispersity and
the growth curve (rms relative deviation of R(t) from the reference mean over the second half of the
quench), averaged over the two parameter sets (the larger of the two errors is kept, so the table
is conservative). Outputs: ``elastocav/data/tradeoff.json`` (the table the scene runner reads),
``bench/tradeoff.md`` (the table) and ``bench/tradeoff.png`` (Pareto plot of time vs error of n).

Run: ``python bench/tradeoff.py [--seeds 3] [--box 200] [--quick]``. Default: about 10 minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from elastocav import get_preset
from elastocav.storage import dumps_json, savefig_atomic, write_json_atomic, write_text_atomic

ROOT = Path(__file__).resolve().parents[1]
SETS = ("fig2_breakage", "fig3_breakage")


def _run_3d(params, box_length, spacing, seed, coupling="sphere", error_tolerance=1e-2):
    from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets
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
        config=(
            SolverConfig(coupling=coupling)
            if coupling == "point"
            else SolverConfig(coupling=coupling, error_tolerance=error_tolerance)
        ),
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


def _growth_error(times, R_t, ref_times, ref_R_t, t_final):
    late = ref_times >= 0.5 * t_final
    model = np.interp(ref_times[late], times, R_t)
    return float(np.sqrt(np.mean((model / ref_R_t[late] - 1) ** 2)))


def measure(name, seeds, box_length, spacings, quick, point_seeds=None):
    """Rows of (model, setting, errors, wall time) for one parameter set."""
    from elastocav.reduced import density_dynamic_details, simulate_cell
    from elastocav.theory import predict_density

    params = get_preset(name)
    finest, coarser = spacings[-1], spacings[:-1]
    ref_runs = [_run_3d(params, box_length, finest, s) for s in seeds]
    ref = {k: float(np.mean([r[k] for r in ref_runs])) for k in ("n", "R", "poly")}
    ref_times = ref_runs[0]["times"]
    ref_R_t = np.nanmean([r["R_t"] for r in ref_runs], axis=0)
    scatter = float(np.std([r["n"] for r in ref_runs]) / ref["n"] / math.sqrt(len(seeds)))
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

    start = time.perf_counter()
    pred = predict_density(params)
    row("theory", {}, pred.n, pred.R_final, None, None, time.perf_counter() - start)
    for n_cells, rtol in ((8, 3e-2), (16, 1e-2), (24, 1e-3), (48, 1e-4)):
        start = time.perf_counter()
        d = density_dynamic_details(params, n_cells=n_cells, rtol=rtol)
        run = simulate_cell(params, d.n, n_cells=n_cells, rtol=rtol)
        wall = time.perf_counter() - start
        growth = _growth_error(run.times, run.R, ref_times, ref_R_t, t_final)
        row(
            "reduced", {"n_cells": n_cells, "rtol": rtol}, d.n, float(run.R[-1]), None, growth, wall
        )
    # the knobs: grid spacing, coupling, and etd2's step control (error tolerance)
    knobs = [("sphere", h, 1e-2) for h in (*coarser, finest)]
    knobs += [("sphere", coarser[0], 5e-2), *(("point", h, None) for h in coarser)]
    for coupling, h, tol in knobs:
        some = seeds if coupling == "sphere" or point_seeds is None else seeds[:point_seeds]
        runs = (
            ref_runs
            if (coupling == "sphere" and h == finest and tol == 1e-2)
            else [_run_3d(params, box_length, h, s, coupling, tol) for s in some]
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
    return rows, {
        "set": name,
        "reference": ref,
        "seeds": list(seeds),
        "box": box_length,
        "grid_spacing": finest,
        "density_standard_error": scatter,
    }


def combine(rows):
    """One row per (model, setting): the larger |error| of the parameter sets, the mean time."""
    out = {}
    for r in rows:
        key = (r["model"], dumps_json(r["setting"], sort_keys=True))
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
        }
        for e in out.values()
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--box", type=float, default=200.0)
    parser.add_argument("--quick", action="store_true", help="100 um box, 2 seeds, h = 5 and 4 um")
    parser.add_argument(
        "--point-seeds", type=int, default=None, help="seeds of the forward-Euler point rows"
    )
    parser.add_argument("--out", type=Path, default=ROOT / "elastocav" / "data" / "tradeoff.json")
    args = parser.parse_args()
    if args.quick:
        seeds, box, spacings = (1, 2), 100.0, (5.0, 4.0)
    else:
        seeds, box, spacings = tuple(range(1, args.seeds + 1)), args.box, (5.0, 4.0, 2.5)
    rows, refs = [], []
    for name in SETS:
        r, ref = measure(name, seeds, box, spacings, args.quick, args.point_seeds)
        rows += r
        refs.append(ref)
    table = combine(rows)
    payload = {
        "generated_by": f"python bench/tradeoff.py{' --quick' if args.quick else ''}",
        "date": time.strftime("%Y-%m-%d"),
        "reference": refs,
        "note": "errors relative to the 3D sphere-coupling ensemble at the finest grid (same seeds); "
        "the larger |error| of the Fig. 2 and Fig. 3 sets; wall times on the benchmark machine",
        "rows": table,
        "per_set": rows,
        "units": {
            "errors": "1 (relative)",
            "scatter": "1 (relative)",
            "wall_time": "s",
            "setting.grid_spacing": "um",
            "setting.box": "um",
            "setting.n_cells": "1",
            "setting.rtol": "1",
            "setting.error_tolerance": "1",
            "setting.growth_tolerance": "1",
        },
    }
    write_json_atomic(args.out, payload)  # standard JSON: an unmeasured value is null
    lines = [
        "| model | setting | err n | err R | err poly | err R(t) | scatter n (one run) | time (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in table:
        e = r["errors"]

        def fmt(k, e=e):
            return f"{e[k]:+.1%}" if k in e else "-"

        setting = ", ".join(f"{k}={v}" for k, v in r["setting"].items()) or "-"
        lines.append(
            f"| {r['model']} | {setting} | {fmt('density')} | {fmt('final_radius')} | "
            f"{fmt('polydispersity')} | {fmt('growth_curve')} | "
            f"{r['scatter'].get('density') or 0.0:.1%} | {r['wall_time']:.3g} |"
        )
    for ref in refs:
        lines.append(
            f"\nreference {ref['set']}: n = {ref['reference']['n']:.4g} um^-3 "
            f"(standard error {ref['density_standard_error']:.1%}), R = {ref['reference']['R']:.3f} um, "
            f"polydispersity {ref['reference']['poly']:.3f}; box {ref['box']} um, h = {ref['grid_spacing']} um, "
            f"seeds {ref['seeds']}"
        )
    text = "\n".join(lines)
    print(text)
    if not args.quick:
        write_text_atomic(ROOT / "bench" / "tradeoff.md", text + "\n")
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 4), constrained_layout=True)
        for model, marker in (("theory", "o"), ("reduced", "s"), ("3d", "^")):
            pts = [
                (r["wall_time"], abs(r["errors"]["density"])) for r in table if r["model"] == model
            ]
            ax.loglog(*zip(*pts, strict=True), marker, label=model, ls="none")
        ax.set(
            xlabel="wall time [s]",
            ylabel="|relative error of n|",
            title="speed-accuracy trade (Fig. 2/3 sets)",
        )
        ax.legend()
        savefig_atomic(fig, ROOT / "bench" / "tradeoff.png", dpi=110)


if __name__ == "__main__":
    main()
