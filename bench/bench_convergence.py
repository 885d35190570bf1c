"""Convergence of the 3D solver's observables in every numerical knob (issue 10, item 1).

One Fig. 3 Breakage scene (preset ``fig3_breakage``, cube of ``--box`` um with no-flux walls, the
droplet sites of ``--seed``, the whole quench t_end = delta_c/alpha) is run once per row, and
each row prints the observables of the cavitated droplets (R > R_cav):

* n (cavitated count per volume), <R>, std R, the polydispersity std R / <R>;
* d_nn: the mean nearest-neighbour distance of the cavitated droplets (the g(r) summary: it
  moves when the competition between neighbours changes);

against each knob, one at a time from the default ``SolverConfig()`` at h = 4 um:

* ``kernel_width_radii`` s_R = 1.2 / 1.5 / 2 / 3 (coupling ``sphere``, the default);
* the grid spacing h = 2.5 / 3.33 / 4 / 5 / 8 um;
* the time step: ``error_tolerance`` 1e-2 / 3e-3 / 1e-3 and ``dt_max`` 2 s / unbounded;
* the same kernel-width and grid rows with ``sphere_self`` (no overlap correction) and the grid
  rows h >= 4 um with ``point`` + forward Euler (the paper's method; its stable step shrinks like
  h^3, so finer grids cost hours), so the effect of the correction shows.

The summary lines give, per coupling, the spread (max - min) / mean of the polydispersity over
s_R 1.2-3 and over h 2.5-5 um: issue 10's target is < 3 % for the default coupling. Every
finished row is kept in ``--cache`` (JSON, atomic), so an interrupted run resumes.

    nice python bench/bench_convergence.py                # all rows, writes bench/bench_convergence.md
    nice python bench/bench_convergence.py --quick        # 60 um box, a few rows: a smoke test
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import scipy.spatial

from elastocav import get_preset
from elastocav.storage import write_json_atomic, write_text_atomic
from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets
from elastocav.validation.analysis import DropletStatistics

ROOT = Path(__file__).resolve().parents[1]
PARAMS = get_preset("fig3_breakage")
H_DEFAULT = 4.0
KAVG = "sphere, kernel-average read"  # far_field_correction=False: sphere before the correction


def rows(quick: bool) -> list[tuple[str, str, float, dict]]:
    """``(group, label, h, SolverConfig kwargs)`` of every row; the first is the reference."""
    out = [("default", "sphere, s_R 1.5, h 4, tol 1e-2, dt_max 2", H_DEFAULT, {})]
    widths = (1.2, 2.0) if quick else (1.2, 2.0, 3.0)
    spacings = (5.0,) if quick else (2.5, 10.0 / 3.0, 5.0, 8.0)
    for w in widths:
        out.append(("sphere: s_R", f"s_R {w:g}", H_DEFAULT, {"kernel_width_radii": w}))
    for h in spacings:
        out.append(("sphere: h", f"h {h:.3g}", h, {}))
    old = {"far_field_correction": False}  # sphere before the far-field correction
    for w in (1.5, *widths):
        width = {} if w == 1.5 else {"kernel_width_radii": w}  # s_R 1.5 is an h row too
        out.append((f"{KAVG}: s_R", f"s_R {w:g}", H_DEFAULT, {**old, **width}))
    for h in spacings:
        out.append((f"{KAVG}: h", f"h {h:.3g}", h, old))
    if not quick:
        for tol in (3e-3, 1e-3):
            out.append(("sphere: step", f"tol {tol:g}", H_DEFAULT, {"error_tolerance": tol}))
        out.append(("sphere: step", "dt_max unbounded", H_DEFAULT, {"dt_max": 1e9}))
        out.append(
            (
                "sphere: step",
                "tol 3e-3, dt_max unbounded",
                H_DEFAULT,
                {"error_tolerance": 3e-3, "dt_max": 1e9},
            )
        )
    for w in (1.5, *widths):
        out.append(
            (
                "sphere_self: s_R",
                f"s_R {w:g}",
                H_DEFAULT,
                {"coupling": "sphere_self", **({} if w == 1.5 else {"kernel_width_radii": w})},
            )
        )
    for h in spacings:
        out.append(("sphere_self: h", f"h {h:.3g}", h, {"coupling": "sphere_self"}))
    # the point sink's explicit step shrinks like h^3 (its exchange-rate limit): h >= 4 only
    for h in (H_DEFAULT, *(h for h in spacings if h >= H_DEFAULT)):
        out.append(("point (explicit): h", f"h {h:.3g}", h, {"coupling": "point"}))
    return out


def observables(radii, positions, box: Box) -> dict:
    stats = DropletStatistics(PARAMS.R_cav, box.volume).compute(radii)
    big = np.asarray(radii) > PARAMS.R_cav
    pts = np.asarray(positions)[big]
    d_nn = math.nan
    if len(pts) >= 2:
        d, _ = scipy.spatial.cKDTree(pts).query(pts, k=2)
        d_nn = float(d[:, 1].mean())
    return {
        "cavitated": stats.count,
        "n_per_um3": stats.density,
        "mean_R": stats.mean_radius,
        "std_R": stats.std_radius,
        "polydispersity": stats.polydispersity,
        "d_nn": d_nn,
    }


def run_row(L, seed, h, kwargs) -> dict:
    box = Box(length=L, spacing=h)
    droplets = sample_droplets(PARAMS, L, rng=seed)
    t_end = PARAMS.t_final
    config = SolverConfig(**kwargs)
    start = time.perf_counter()
    res = simulate_droplets(PARAMS, box, droplets, t_end=t_end, save_times=[t_end], config=config)
    wall = time.perf_counter() - start
    d = res.diagnostics
    return {
        **observables(res.final_radii, droplets.positions, box),
        "steps": d["steps"],
        "wall_s": wall,
        "integrator": d["integrator"],
        "coupling": d["coupling"],
    }


def spread(values) -> float:
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    return float((v.max() - v.min()) / v.mean()) if len(v) > 1 else math.nan


def table(results, order) -> list[str]:
    ref = results[label_key(order[0][0], order[0][1])]
    head = "| knob | row | steps | cav. | <R> (um) | std R (um) | std/<R> | d_nn (um) | d poly. vs default | wall (s) |"
    lines = [head, "|" + "---|" * 10]
    for group, label, _, _ in order:
        r = results.get(label_key(group, label))
        if r is None:
            continue
        p0 = ref["polydispersity"]
        rel = r["polydispersity"] / p0 - 1.0 if p0 > 0 else math.nan
        lines.append(
            f"| {group} | {label} | {r['steps']} | {r['cavitated']} | {r['mean_R']:.4f} | "
            f"{r['std_R']:.4f} | {r['polydispersity']:.4f} | {r['d_nn']:.2f} | {rel:+.2%} | "
            f"{r['wall_s']:.1f}{' (c)' if r.get('carried') else ''} |"
        )
    return lines


def carried_note(results) -> list[str]:
    """Rows taken over from an earlier table (key ``carried``: where from, why still valid)."""
    notes = sorted({r["carried"] for r in results.values() if r.get("carried")})
    return ["", *(f"(c): row carried over, not rerun: {n}" for n in notes)] if notes else []


def label_key(group, label) -> str:
    return f"{group} / {label}"


def variant(kw) -> str:
    coupling = kw.get("coupling", "sphere")
    return KAVG if coupling == "sphere" and not kw.get("far_field_correction", True) else coupling


def summary(results, order) -> list[str]:
    out = []
    for coupling in ("sphere", KAVG, "sphere_self"):

        def pick(pred, coupling=coupling):
            return [
                results[label_key(g, lab)]["polydispersity"]
                for g, lab, h, kw in order
                if label_key(g, lab) in results and variant(kw) == coupling and pred(h, kw)
            ]

        w = pick(
            lambda h, kw: h == H_DEFAULT and "error_tolerance" not in kw and "dt_max" not in kw
        )
        g = pick(
            lambda h, kw: (
                2.5 <= h <= 5.0
                and "kernel_width_radii" not in kw
                and "error_tolerance" not in kw
                and "dt_max" not in kw
            )
        )
        out.append(
            f"- {coupling}: polydispersity spread (max - min)/mean over s_R 1.2-3 (h 4): "
            f"{spread(w):.2%} ({len(w)} rows); over h 2.5-5 um (s_R 1.5): {spread(g):.2%} "
            f"({len(g)} rows). Target (issue 10, default coupling): < 3 %."
        )
    pts = [
        results[label_key(g, lab)]["polydispersity"]
        for g, lab, h, kw in order
        if g.startswith("point") and 4 <= h <= 5 and label_key(g, lab) in results
    ]
    out.append(
        f"- point (explicit): polydispersity spread over h 4-5 um: {spread(pts):.1%} ({len(pts)} rows)."
    )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--box", type=float, default=160.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--quick", action="store_true", help="60 um box, a few rows (smoke test)")
    ap.add_argument("--cache", type=Path, default=None, help="JSON of finished rows (resume)")
    ap.add_argument(
        "--out", type=Path, default=None, help="markdown table (default bench/bench_convergence.md)"
    )
    args = ap.parse_args(argv)
    if args.quick:
        args.box = 60.0
    order = rows(args.quick)
    cache = args.cache or Path(f"/tmp/bench_convergence_{args.box:g}_{args.seed}.json")
    results = json.loads(cache.read_text()) if cache.exists() else {}
    # the cache writes NaN as null
    results = {
        k: {f: math.nan if v is None else v for f, v in r.items()} for k, r in results.items()
    }
    load_before = os.getloadavg()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    for group, label, h, kwargs in order:
        key = label_key(group, label)
        if key not in results:
            results[key] = run_row(args.box, args.seed, h, kwargs)
            write_json_atomic(cache, results)
        r = results[key]
        print(
            f"{key:45s} steps {r['steps']:6d} cav {r['cavitated']:3d} <R> {r['mean_R']:.4f} "
            f"std {r['std_R']:.4f} poly {r['polydispersity']:.4f} d_nn {r['d_nn']:.2f} "
            f"({r['wall_s']:.1f} s)",
            flush=True,
        )
    lines = [
        "# 3D solver convergence table (bench/bench_convergence.py)",
        "",
        f"Run {started} (finished {time.strftime('%H:%M UTC', time.gmtime())}) on {platform.node()} "
        f"({os.cpu_count()} cores, shared; load average at start {load_before[0]:.1f}, at end "
        f"{os.getloadavg()[0]:.1f}: wall times are indicative only).",
        f"Command: `nice python bench/bench_convergence.py{' --quick' if args.quick else ''} "
        f"--box {args.box:g} --seed {args.seed}` (python {sys.version.split()[0]}).",
        "",
        f"Scene: preset fig3_breakage, {args.box:g} um cube (no-flux walls), sites of seed "
        f"{args.seed}, t_end = delta_c/alpha = {PARAMS.t_final:.0f} s. Observables of the cavitated "
        "droplets (R > R_cav); d_nn = mean nearest-neighbour distance between them. Each row "
        "changes one knob from the default (first row).",
        "",
        *table(results, order),
        *carried_note(results),
        "",
        "Summary:",
        "",
        *summary(results, order),
        "",
    ]
    out = args.out or (
        ROOT / "bench" / ("bench_convergence_quick.md" if args.quick else "bench_convergence.md")
    )
    # sections written by hand below the generated table ("## ..." headings) are kept
    if out.exists():
        old = out.read_text()
        if "\n## " in old:
            lines += ["", *old[old.index("\n## ") + 1 :].rstrip("\n").split("\n"), ""]
    write_text_atomic(out, "\n".join(lines))
    print("\n".join(lines[-len(summary(results, order)) - 1 :]))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
