"""Benchmark of :func:`elastocav.reduced.solve_density_dynamic`: runtime and error vs resolution.

For radial resolutions from coarse to fine (cells of the geometric grid, local time-error tolerance)
it times the dynamic density on the paper's Fig. 2 and Fig. 3 Breakage sets and compares it with the
finest setting. Target: under 1 s for a result within 1% of the converged one.

    python bench/bench_reduced.py            # full table (a minute or two)
    python bench/bench_reduced.py --quick    # three resolutions
    python bench/bench_reduced.py --cost     # where a density's time goes (bench/bench_reduced.md)

``--cost`` (issue 11: a path of <= 50 ms per density if the cell model stays in the runner's menu)
splits the time of one density into cell runs per root search, time steps per run and time per
run, at the default and at the coarsest allowed resolution, and times the runner's path
(:func:`~elastocav.reduced.density_dynamic_details`: the root, a second root at half the resolution
for the error estimate, and the runs at the root), side by side in one process.
"""

from __future__ import annotations

import argparse
import time

from elastocav import get_preset
from elastocav.reduced import (
    InnerBoundary,
    density,
    density_dynamic_details,
    simulate_cell,
    solve_density_dynamic,
)
from elastocav.reduced.density import DEFAULT_N_CELLS, DEFAULT_RTOL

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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="three resolutions, reference 96 cells"
    )
    parser.add_argument("--repeat", type=int, default=1, help="timings: best of this many runs")
    parser.add_argument("--cost", action="store_true", help="where a density's time goes")
    args = parser.parse_args(argv)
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
