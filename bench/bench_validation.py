"""Benchmark of the 3D solver: explicit (the paper's method) vs fast on the Fig. 3 scene.

Scene: preset ``fig3_breakage``, cube of 200 um with no-flux walls, h = 4 um, t_end = delta_c/alpha
(~1500 droplets, of which some tens cavitate). Both integrators run on the same droplets in the same
process; the table lists wall time, steps, peak traced memory, and the cavitated statistics.

    python bench/bench_validation.py            # the benchmark scene (explicit takes minutes)
    python bench/bench_validation.py --quick    # 100 um box, for a smoke test
"""

from __future__ import annotations

import argparse
import json
import math
import time
import tracemalloc

from elastocav import get_preset
from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets
from elastocav.validation.analysis import DropletStatistics


def _rel(a: float, b: float) -> float:
    """a/b - 1, NaN where b is 0 or NaN (e.g. nothing cavitated yet)."""
    return a / b - 1.0 if b and math.isfinite(b) else math.nan


def run_one(params, box, droplets, t_end, integrator, coupling):
    tracemalloc.start()
    start = time.perf_counter()
    res = simulate_droplets(
        params,
        box,
        droplets,
        t_end=t_end,
        save_times=[t_end],
        config=SolverConfig(integrator=integrator, coupling=coupling),
    )
    wall = time.perf_counter() - start
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    stats = DropletStatistics(params.R_cav, box.volume).compute(res.final_radii)
    return {
        "integrator": integrator,
        "wall_s": wall,
        "steps": res.diagnostics["steps"],
        "dt_min": res.diagnostics["dt_min"],
        "dt_max": res.diagnostics["dt_max"],
        "peak_MiB": peak / 2**20,
        "cavitated": stats.count,
        "n_per_um3": stats.density,
        "mean_R": stats.mean_radius,
        "std_R": stats.std_radius,
        "polydispersity": stats.polydispersity,
        "conservation_error": res.diagnostics["conservation_error"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--box", type=float, default=200.0, help="box side L in um")
    ap.add_argument("--grid-spacing", type=float, default=4.0, help="h in um")
    ap.add_argument("--t-end", type=float, default=None, help="end time in s (default t_final)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--coupling", default="sphere", choices=["sphere", "point"])
    ap.add_argument("--integrators", nargs="+", default=["explicit", "fast"])
    ap.add_argument("--quick", action="store_true", help="100 um box")
    ap.add_argument("--json", default=None, help="also write the rows to this JSON file")
    args = ap.parse_args(argv)
    params = get_preset("fig3_breakage")
    L = 100.0 if args.quick else args.box
    t_end = params.t_final if args.t_end is None else args.t_end
    box = Box(length=L, spacing=args.grid_spacing)
    droplets = sample_droplets(params, L, rng=args.seed)
    print(
        f"L = {L} um, h = {box.spacing} um ({box.cells}^3 cells), {len(droplets)} droplets, "
        f"t_end = {t_end:.1f} s, coupling = {args.coupling}, seed = {droplets.seed}"
    )
    rows = []
    for integrator in args.integrators:
        rows.append(run_one(params, box, droplets, t_end, integrator, args.coupling))
        r = rows[-1]
        print(f"  {integrator}: {r['wall_s']:.1f} s, {r['steps']} steps", flush=True)
    cols = [
        "integrator",
        "wall_s",
        "steps",
        "dt_min",
        "dt_max",
        "peak_MiB",
        "cavitated",
        "n_per_um3",
        "mean_R",
        "std_R",
        "polydispersity",
        "conservation_error",
    ]
    print(" | ".join(f"{c:>12}" for c in cols))
    for r in rows:
        print(
            " | ".join(
                f"{r[c]:>12.4g}" if isinstance(r[c], float) else f"{r[c]!s:>12}" for c in cols
            )
        )
    by = {r["integrator"]: r for r in rows}
    if "explicit" in by and "fast" in by:
        e, f = by["explicit"], by["fast"]
        print(
            f"speed-up fast/explicit: {e['wall_s'] / f['wall_s']:.1f}x; fast vs explicit: "
            f"n {_rel(f['n_per_um3'], e['n_per_um3']):+.2%}, "
            f"mean R {_rel(f['mean_R'], e['mean_R']):+.2%}, "
            f"polydispersity {_rel(f['polydispersity'], e['polydispersity']):+.2%}"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
