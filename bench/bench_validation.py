"""Benchmark of the 3D solver: explicit (the paper's method) vs fast on the Fig. 3 scene.

Scene: preset ``fig3_breakage``, cube of 200 um with no-flux walls, h = 4 um, t_end = delta_c/alpha
(~1500 droplets, of which some tens cavitate). Both integrators run on the same droplets in the same
process; the table lists wall time, steps, peak traced memory, and the cavitated statistics.

The paper's own tool is py-pde: ``--pypde-steps K`` adds the same scene with the paper's model
(point sinks, forward Euler, the explicit integrator's dt rule) written on a py-pde grid with
py-pde's compiled Laplacian, timed for K steps and extrapolated to the whole run with the step count
of our explicit point run when the same invocation has one (``--coupling point``), else with
t_end / (mean dt of the K steps), a lower bound since dt shrinks as droplets grow. The row says
which (``extrapolated_from``); the numba compile time is reported apart and not counted.

    python bench/bench_validation.py            # the benchmark scene (explicit takes minutes)
    python bench/bench_validation.py --quick    # 100 um box, for a smoke test
    python bench/bench_validation.py --coupling point --pypde-steps 1000   # against py-pde
    python bench/bench_validation.py --box 400 --integrators fast         # 8x the droplets

Measured 2026-12-13 on a shared 2-core machine (load 1-6 from other jobs, so walls are +-2x), seed 1:
fast + sphere, 200 um: 18.1 s, 1323 steps, 37 cavitated, mean R 9.02 um; 400 um box (12004
droplets, 100^3 cells): 95.3 s wall (109.5 s CPU), 1552 steps, 314 cavitated (n = 4.91e-6 um^-3),
mean R 8.85 um, material conserved to 5.7e-13 (282 s wall when the load was about 5). Point model,
200 um, load about 1: our explicit 141.7 s (46692 steps, 3.0 ms/step; 73 cavitated), our fast
68.0 s (62 cavitated: the point sink does not converge, see coupling.py), py-pde (numba) 3.98
ms/step -> 186 s extrapolated (compile 11.6 s): our explicit 1.3x, fast 2.7x, and fast + sphere
(18.1 s) 10x faster than the paper's tool on the paper's model; after the same 1000 steps py-pde and
our explicit agree to 5e-15 um in R. (At load about 5: 347.7 s, 102.7 s, 562 s.)
"""

from __future__ import annotations

import argparse
import math
import time
import tracemalloc

import numpy as np

from elastocav import CoolingProtocol, get_preset
from elastocav.storage import write_json_atomic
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


def run_pypde_point(params, box, droplets, t_end, steps, backend="numba"):
    """The paper's model on a py-pde grid: point sinks and forward Euler, timed over ``steps``."""
    import pde  # optional: the paper's tool

    grid = pde.CartesianGrid([[0.0, box.length]] * 3, box.cells)
    start = time.perf_counter()
    lap = grid.make_operator("laplace", bc={"derivative": 0}, backend=backend)
    c = np.full(box.shape, params.c0)
    lap(c)  # compile (numba) outside the timing
    compile_s = time.perf_counter() - start
    h, h3, D, c_in = box.spacing, box.cell_volume, params.D, params.c_in
    cell = np.minimum((droplets.positions / h).astype(int), box.cells - 1)
    flat = np.ravel_multi_index(cell.T, box.shape)
    material, thresholds = params.material, droplets.thresholds

    def pressure(R):
        return material.pressure(R, thresholds)

    def derivative(R):
        return material.pressure_derivative(R, thresholds)

    protocol = CoolingProtocol.from_parameters(params)
    V = np.full(len(droplets), 4 * math.pi / 3 * params.ell**3)
    V_min = 4 * math.pi / 3 * (1e-3 * params.ell) ** 3
    t, dt_diff = 0.0, 0.9 * h**2 / (6 * D)
    start = time.perf_counter()
    for _ in range(steps):
        R = np.cbrt(3 * V / (4 * math.pi))
        c_eq = protocol.c_sat(t) * np.exp(pressure(R) / params.c_in_kT)
        dc_dV = c_eq * derivative(R) / (params.c_in_kT * 4 * math.pi * R**2)
        conductance = 4 * math.pi * D * R
        dt = min(dt_diff, 0.9 / float((conductance * (1 / h3 + dc_dV / c_in)).max()))
        dt = min(dt, t_end - t)
        q = np.maximum(conductance * (c.flat[flat] - c_eq), -c_in * (V - V_min) / dt)
        removed = np.bincount(flat, weights=q * dt, minlength=c.size).reshape(c.shape) / h3
        c = c + (D * dt) * lap(c) - removed
        V = V + q * dt / c_in
        t += dt
        if t >= t_end:
            break
    wall = time.perf_counter() - start
    return {
        "compile_s": compile_s,
        "wall_s": wall,
        "steps": steps,
        "t": t,
        "radii": np.cbrt(3 * V / (4 * math.pi)),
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
    ap.add_argument(
        "--pypde-steps",
        type=int,
        default=0,
        help="also time this many steps of the point model on py-pde (0: skip)",
    )
    ap.add_argument("--pypde-backend", default="numba", choices=["numba", "scipy"])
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
    if args.pypde_steps > 0:
        pp = run_pypde_point(params, box, droplets, t_end, args.pypde_steps, args.pypde_backend)
        # the same model and dt rule: our explicit point run to the time py-pde reached in K
        # steps takes the same steps and must give the same radii (rounding)
        ours = simulate_droplets(
            params,
            box,
            droplets,
            t_end=pp["t"],
            save_times=[pp["t"]],
            config=SolverConfig(integrator="explicit", coupling="point"),
        )
        agreement = float(np.abs(ours.final_radii - pp["radii"]).max())
        per_step = pp["wall_s"] / pp["steps"]
        if "explicit" in by and args.coupling == "point":
            total, source = by["explicit"]["steps"], "steps of our explicit point run"
        else:
            total, source = round(t_end / (pp["t"] / pp["steps"])), "t_end / mean dt (lower bound)"
        row = {
            "integrator": f"py-pde-{args.pypde_backend}",
            "wall_s": per_step * total,
            "steps": total,
            "measured_steps": pp["steps"],
            "s_per_step": per_step,
            "compile_s": pp["compile_s"],
            "max_dR_vs_ours_after_K_steps": agreement,
            "ours_steps_to_same_t": ours.diagnostics["steps"],
            "extrapolated_from": source,
        }
        print(
            f"py-pde ({args.pypde_backend}, point, Euler): {pp['steps']} steps in "
            f"{pp['wall_s']:.2f} s ({per_step * 1e3:.2f} ms/step; compile {pp['compile_s']:.1f} s, "
            f"not counted), extrapolated to {total} steps ({source}): {row['wall_s']:.0f} s; "
            f"max |R - R_ours| at t = {pp['t']:.3g} s: {agreement:.2e} um "
            f"(ours: {ours.diagnostics['steps']} steps)",
            flush=True,
        )
        for r in rows:
            print(
                f"  speed-up {r['integrator']} ({args.coupling}) vs py-pde: "
                f"{row['wall_s'] / r['wall_s']:.1f}x"
            )
        rows.append(row)
    if "explicit" in by and "fast" in by:
        e, f = by["explicit"], by["fast"]
        print(
            f"speed-up fast/explicit: {e['wall_s'] / f['wall_s']:.1f}x; fast vs explicit: "
            f"n {_rel(f['n_per_um3'], e['n_per_um3']):+.2%}, "
            f"mean R {_rel(f['mean_R'], e['mean_R']):+.2%}, "
            f"polydispersity {_rel(f['polydispersity'], e['polydispersity']):+.2%}"
        )
    if args.json:
        write_json_atomic(args.json, rows)  # standard JSON (NaN -> null)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
