"""Benchmark of :func:`elastocav.reduced.solve_density_dynamic`: runtime and error vs resolution.

For radial resolutions from coarse to fine (cells of the geometric grid, local time-error tolerance)
it times the dynamic density on the paper's Fig. 2 and Fig. 3 Breakage sets and compares it with the
finest setting. Target: under 1 s for a result within 1% of the converged one.

    python bench/bench_reduced.py            # full table (a minute or two)
    python bench/bench_reduced.py --quick    # three resolutions
    python bench/bench_reduced.py --cost     # where a density's time goes (bench/bench_reduced.md)
    python bench/bench_reduced.py --fast [--write]     # fast path vs standard path, every point
    python bench/bench_reduced.py --fast --predictions-only --write    # only the data file
    python bench/bench_reduced.py --generations   # multi-rate generations: fast vs standard

``--generations``: :func:`~elastocav.reduced.solve_generations` with the standard cell runs and
with the fast path's (``fast=True``), side by side in one process (per protocol one standard call,
seconds, then the best of ``--repeat`` fast calls), on the multi-rate protocols of the reference ensemble and the paper's
presets with rate changes, at the runner's setting (24 cells, rtol 1e-3): the generations found,
the largest differences of their densities, final radii and times, and the times.

``--cost`` (issue 11: a path of <= 50 ms per density if the cell model stays in the runner's menu)
splits the time of one density into cell runs per root search, time steps per run and time per
run, at the default and at the coarsest allowed resolution, and times the runner's path
(:func:`~elastocav.reduced.density_dynamic_details`: the root, a second root at half the resolution
for the error estimate, and the runs at the root), side by side in one process.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import time
import warnings
from pathlib import Path

import numpy as np

from elastocav import get_preset
from elastocav.reduced import (
    InnerBoundary,
    density,
    density_dynamic_details,
    simulate_cell,
    solve_density_dynamic,
)
from elastocav.reduced.density import DEFAULT_N_CELLS, DEFAULT_RTOL

ROOT = Path(__file__).resolve().parents[1]

RESOLUTIONS = [(8, 3e-2), (12, 1e-2), (16, 1e-2), (16, 3e-3), (24, 1e-3), (32, 1e-3), (48, 1e-4)]
REFERENCE = (128, 1e-6)
QUICK = [(12, 1e-2), (DEFAULT_N_CELLS, DEFAULT_RTOL), (48, 1e-4)]


def _timed(params, n_cells, rtol, repeat, uptake=False):
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        n = solve_density_dynamic(params, n_cells=n_cells, rtol=rtol, uptake=uptake)
        best = min(best, time.perf_counter() - start)
    return n, best


def cost(presets=("fig2_breakage", "fig3_breakage"), coarsest=(8, 5e-2)) -> None:
    """Print the --cost table (markdown)."""
    print(
        "| set | path | n (1/um^3) | n vs default | cell runs | steps per run | time per run (s) | time (s) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for preset in presets:
        params = get_preset(preset)
        start = time.perf_counter()
        details = density_dynamic_details(params)
        t_details = time.perf_counter() - start
        print(
            f"| {preset} | runner: density_dynamic_details ({DEFAULT_N_CELLS} cells, rtol "
            f"{DEFAULT_RTOL:g}) | {details.n:.5g} | 0 | - | - | - | {t_details:.2f} |"
        )
        for n_cells, rtol in ((DEFAULT_N_CELLS, DEFAULT_RTOL), coarsest):
            start = time.perf_counter()
            # the root search itself, to count its cell runs (solve_density_dynamic's body)
            n, runs = density._root(params, n_cells, rtol, InnerBoundary.MOVING, False, False)
            t_root = time.perf_counter() - start
            start = time.perf_counter()
            run = simulate_cell(params, n, n_cells=n_cells, rtol=rtol)
            t_run = time.perf_counter() - start
            print(
                f"| {preset} | root only ({n_cells} cells, rtol {rtol:g}) | {n:.5g} | "
                f"{n / details.n - 1:+.1%} | {runs} | {len(run.times)} | "
                f"{t_run:.3f} | {t_root:.2f} |"
            )


#: Timed calls of the fast path per point (the best is kept: one call is tens of milliseconds,
#: and on the shared machine a single call can catch a scheduler slice).
FAST_REPEATS = 3


def _fast_points():
    """(label, params, 3D n, 3D R, ensemble point or None) of every ensemble point and the Fig.
    2/3 sets."""
    from elastocav.ensemble import load_reference_ensemble

    out = [(p.id, p.params, p.n, p.R_mean, p) for p in load_reference_ensemble()]
    table = json.loads((ROOT / "elastocav" / "data" / "tradeoff.json").read_text())
    for ref in table["reference"]:
        out.append(
            (ref["set"], get_preset(ref["set"]), ref["reference"]["n"], ref["reference"]["R"], None)
        )
    return out


def _time_fast(params, repeats, **kwargs):
    """(result, best wall time, best CPU time of the process) of ``repeats`` calls."""
    from elastocav.reduced import density_fast

    best, cpu, result = math.inf, math.inf, None
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = density_fast(params, **kwargs)
        best = min(best, time.perf_counter() - start)
        cpu = min(cpu, time.process_time() - start_cpu)
    return result, best, cpu


def fast_comparison(predictions_only: bool = False) -> tuple[str, dict]:
    """The --fast tables (markdown) and the predictions file's payload."""
    from elastocav.app.error_map import params_key
    from elastocav.reduced import density_fast

    density_fast(get_preset("fig2_breakage"))  # compile / load the kernels outside the timings
    load = [os.getloadavg()[0]]
    rows, predictions = [], {}
    for label, params, n3, R3, point in _fast_points():
        row = {"label": label, "n3": n3, "R3": R3}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                fast, t_fast, cpu_fast = _time_fast(params, FAST_REPEATS)
                fast_est, t_est, _ = _time_fast(params, FAST_REPEATS, error_estimate=True)
            except Exception as err:  # recorded: the table shows it
                row["error"] = f"{type(err).__name__}: {err}"
                if point is not None:
                    predictions[point.id] = {"params": params_key(params), "error": row["error"]}
                rows.append(row)
                continue
            row.update(
                n_fast=fast.n, R_fast=fast.R_final, t_fast=t_fast, cpu_fast=cpu_fast,
                runs=fast.evaluations, t_est=t_est,
            )  # fmt: skip
            if point is not None:
                predictions[point.id] = {
                    "params": params_key(params),
                    "n": fast.n,
                    "R_mean": fast.R_final,
                    "error_estimate": fast_est.error_estimate,
                    "evaluations": fast.evaluations,
                    "wall_time": t_fast,
                }
            if not predictions_only:
                start, start_cpu = time.perf_counter(), time.process_time()
                n_std, calls = density._root(
                    params, DEFAULT_N_CELLS, DEFAULT_RTOL, InnerBoundary.MOVING, False, False
                )
                run = simulate_cell(params, n_std, n_cells=DEFAULT_N_CELLS, rtol=DEFAULT_RTOL)
                row.update(
                    n_std=n_std, R_std=float(run.R[-1]), t_std=time.perf_counter() - start,
                    cpu_std=time.process_time() - start_cpu, runs_std=calls + 1,
                )  # fmt: skip
        load.append(os.getloadavg()[0])
        rows.append(row)
    payload = {
        "kind": "elastocav.cell_fast_predictions",
        "generated_by": "python bench/bench_reduced.py --fast"
        + (" --predictions-only" if predictions_only else "")
        + " --write",
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "package_version": __import__("elastocav").__version__,
        "setting": {"n_cells": DEFAULT_N_CELLS, "rtol": DEFAULT_RTOL},
        "note": "the cell model's density n (1/um^3) and final radius R_mean (um, at the end of "
        "the quench) by elastocav.reduced.density_fast at every point of the reference ensemble; "
        "'params' is the hash of the point's parameters (elastocav.app.error_map.params_key), so "
        "that a replaced ensemble is not matched with stale predictions",
        "points": predictions,
    }
    return _fast_tables(rows, load, predictions_only), payload


def _fast_tables(rows, load, predictions_only) -> str:
    lines = [
        f"load average {min(load):.1f}-{max(load):.1f} during the run (`uptime`; the shared "
        "2-core machine, pinned to core 1)",
        "",
    ]
    head = "| point | n 3D | n fast | runs | t fast (ms) | CPU fast (ms) | t fast + error estimate (ms) |"
    sep = "|---|---|---|---|---|---|---|"
    if not predictions_only:
        head += " n std | t std (s) | std / fast | dn/n | dR/R | n err std | n err fast | R err std | R err fast |"
        sep += "---|---|---|---|---|---|---|---|---|"
    lines += [head, sep]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['label']} | {r['n3']:.3g} | {r['error']} |")
            continue
        text = (
            f"| {r['label']} | {r['n3']:.3g} | {r['n_fast']:.5g} | {r['runs']} | "
            f"{1e3 * r['t_fast']:.1f} | {1e3 * r['cpu_fast']:.1f} | {1e3 * r['t_est']:.1f} |"
        )
        if not predictions_only:
            r["dn"] = r["n_fast"] / r["n_std"] - 1
            r["dR"] = r["R_fast"] / r["R_std"] - 1
            r["en_std"], r["en_fast"] = r["n_std"] / r["n3"] - 1, r["n_fast"] / r["n3"] - 1
            r["eR_std"], r["eR_fast"] = r["R_std"] / r["R3"] - 1, r["R_fast"] / r["R3"] - 1
            text += (
                f" {r['n_std']:.5g} | {r['t_std']:.2f} | {r['t_std'] / r['t_fast']:.0f} | "
                f"{r['dn']:+.1e} | {r['dR']:+.1e} | {r['en_std']:+.1%} | {r['en_fast']:+.1%} | "
                f"{r['eR_std']:+.1%} | {r['eR_fast']:+.1%} |"
            )
        lines.append(text)
    ok = [r for r in rows if "error" not in r]
    t_fast = np.array([r["t_fast"] for r in ok])
    t_est = np.array([r["t_est"] for r in ok])
    cpu = np.array([r["cpu_fast"] for r in ok])
    lines += [
        "",
        f"Fast path over {len(ok)} points ({len(rows) - len(ok)} without an answer): time per "
        f"density median {1e3 * np.median(t_fast):.1f} ms, max {1e3 * t_fast.max():.1f} ms "
        f"(CPU time median {1e3 * np.median(cpu):.1f} ms, max {1e3 * cpu.max():.1f} ms); "
        f"with the error estimate median {1e3 * np.median(t_est):.1f} ms, max "
        f"{1e3 * t_est.max():.1f} ms; cell runs per density median "
        f"{np.median([r['runs'] for r in ok]):.0f}, max {max(r['runs'] for r in ok)}.",
    ]
    if not predictions_only:
        both = [r for r in ok if "n_std" in r]
        ratio = np.array([r["t_std"] / r["t_fast"] for r in both])

        def worst(key):
            return max(abs(r[key]) for r in both)

        def med(key):
            return float(np.median([abs(r[key]) for r in both]))

        lines += [
            f"Standard path: time per density median {np.median([r['t_std'] for r in both]):.2f} s "
            f"(CPU {np.median([r['cpu_std'] for r in both]):.2f} s); ratio standard / fast "
            f"median {np.median(ratio):.0f}, min {ratio.min():.0f}.",
            f"Fast vs standard: max |dn|/n = {worst('dn'):.1e}, max |dR|/R = {worst('dR'):.1e}.",
            f"Against 3D: |n error| median {med('en_std'):.1%} (standard) / {med('en_fast'):.1%} "
            f"(fast), worst {worst('en_std'):.1%} / {worst('en_fast'):.1%}; |R error| median "
            f"{med('eR_std'):.1%} / {med('eR_fast'):.1%}, worst {worst('eR_std'):.1%} / "
            f"{worst('eR_fast'):.1%}.",
        ]
    return "\n".join(lines)


#: The presets with rate changes (the ensemble's multi-rate points come with them).
GENERATION_PRESETS = ("fig5_double_quench", "si_double_quench", "si_triple_quench")


def _generation_cases():
    from elastocav.ensemble import load_reference_ensemble

    cases = [(p.id, p.params) for p in load_reference_ensemble().select(kind="multi_rate")]
    for name in GENERATION_PRESETS:
        params = get_preset(name)
        same = [label for label, other in cases if other == params]
        if same:  # the same protocol under another name: once
            cases = [(f"{label} = {name}" if label == same[0] else label, q) for label, q in cases]
        else:
            cases.append((name, params))
    return cases


def _max_rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        return math.nan
    if a.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b) / np.abs(b)))


def generations_comparison(repeat: int = 3) -> str:
    """The --generations table (markdown)."""
    from elastocav.reduced import solve_generations

    solve_generations(get_preset("fig5_double_quench"), n_cells=8, rtol=3e-2, fast=True)  # kernels
    load = [os.getloadavg()[0]]
    lines = [
        "| protocol | generations std / fast | n_g std (1/um^3) | max dn_g/n_g | max dR_g/R_g | "
        "max d(onset, completion)/t_final | cell runs std / fast | t std (s) | CPU std (s) | "
        "t fast (s) | CPU fast (s) | std / fast (CPU) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    ratios = []
    worst = {"n": 0.0, "R": 0.0, "t": 0.0}
    for label, params in _generation_cases():
        best = {False: math.inf, True: math.inf}
        cpu = {False: math.inf, True: math.inf}
        result = {}
        for fast in (False, *(True,) * repeat):
            start, start_cpu = time.perf_counter(), time.process_time()
            result[fast] = solve_generations(params, fast=fast)
            best[fast] = min(best[fast], time.perf_counter() - start)
            cpu[fast] = min(cpu[fast], time.process_time() - start_cpu)
        load.append(os.getloadavg()[0])
        std, fast = result[False], result[True]
        same = std.n_generations == fast.n_generations
        dn = _max_rel(fast.densities, std.densities)
        dR = _max_rel(fast.final_radii, std.final_radii)
        dt = math.nan
        if same:
            times_f = np.r_[fast.onset_times, fast.completion_times]
            times_s = np.r_[std.onset_times, std.completion_times]
            dt = float(np.max(np.abs(times_f - times_s), initial=0.0)) / std.t_final
            worst = {
                "n": max(worst["n"], dn),
                "R": max(worst["R"], dR),
                "t": max(worst["t"], dt),
            }
        ratio = cpu[False] / cpu[True]  # CPU: the core is shared, wall time counts the others
        ratios.append(ratio)
        lines.append(
            f"| {label} | {std.n_generations} / {fast.n_generations} | "
            + ", ".join(f"{v:.4g}" for v in std.densities)
            + f" | {dn:.1e} | {dR:.1e} | {dt:.1e} | {std.evaluations} / {fast.evaluations} | "
            f"{best[False]:.2f} | {cpu[False]:.2f} | {best[True]:.3f} | {cpu[True]:.3f} | "
            f"{ratio:.0f} |"
        )
    lines = [
        f"load average {min(load):.1f}-{max(load):.1f} during the run (`os.getloadavg`); both "
        f"paths in one process, per protocol one standard call then the best of {repeat} fast "
        "calls; 24 cells, rtol 1e-3 (the runner's mapped setting)",
        "",
        *lines,
        "",
        f"Over {len(ratios)} protocols: CPU std / fast median {np.median(ratios):.0f}x, min "
        f"{min(ratios):.0f}x; fast vs standard: max |dn_g|/n_g = {worst['n']:.1e}, "
        f"max |dR_g|/R_g = {worst['R']:.1e}, max |d t|/t_final = {worst['t']:.1e}.",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="three resolutions, reference 96 cells"
    )
    parser.add_argument("--repeat", type=int, default=1, help="timings: best of this many runs")
    parser.add_argument("--cost", action="store_true", help="where a density's time goes")
    parser.add_argument("--fast", action="store_true", help="fast vs standard path, every point")
    parser.add_argument(
        "--predictions-only", action="store_true", help="with --fast: the fast path only"
    )
    parser.add_argument(
        "--write",
        action="store_true",
        help="with --fast: write elastocav/data/cell_fast_predictions.json",
    )
    parser.add_argument(
        "--generations", action="store_true", help="multi-rate generations: fast vs standard"
    )
    args = parser.parse_args(argv)
    if args.generations:
        print(generations_comparison(max(args.repeat, 1)))
        return 0
    if args.fast:
        from elastocav.storage import write_json_atomic

        text, payload = fast_comparison(args.predictions_only)
        print(text)
        if args.write:
            write_json_atomic(ROOT / "elastocav" / "data" / "cell_fast_predictions.json", payload)
        return 0
    if args.cost:
        cost()
        return 0
    resolutions = QUICK if args.quick else RESOLUTIONS
    reference = (96, 1e-5) if args.quick else REFERENCE
    for preset in ("fig2_breakage", "fig3_breakage"):
        params = get_preset(preset)
        n_ref, t_ref = _timed(params, *reference, 1)
        print(
            f"\n{preset}: reference n = {n_ref:.6g} 1/um^3 ({reference[0]} cells, rtol "
            f"{reference[1]:g}, {t_ref:.1f} s)"
        )
        print(f"{'cells':>6} {'rtol':>8} {'n (1/um^3)':>12} {'rel. error':>11} {'time (s)':>9}")
        for n_cells, rtol in resolutions:
            n, t = _timed(params, n_cells, rtol, args.repeat)
            mark = "  <- default" if (n_cells, rtol) == (DEFAULT_N_CELLS, DEFAULT_RTOL) else ""
            print(f"{n_cells:>6} {rtol:>8.0e} {n:>12.5g} {n / n_ref - 1:>+11.2e} {t:>9.3f}{mark}")
        n, t = _timed(params, DEFAULT_N_CELLS, DEFAULT_RTOL, args.repeat, uptake=True)
        print(
            f"{'uptake by small droplets (default resolution):':<40} {n:>12.5g} "
            f"{n / n_ref - 1:>+11.2e} {t:>9.3f}  (a model change, not an error)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
