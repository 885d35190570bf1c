"""Paired check of the far-field correction on the reference ensemble (issue 10).

``elastocav/data/reference_ensemble.json`` was built before the far-field correction of the
sphere coupling (validation/coupling.py, "Far-field correction"). Regenerating it takes hours;
instead this reruns a few points with ONE of their seeds (the first) at the ensemble's frozen
settings (box, grid spacing, SolverConfig of the point), twice: with the correction (the new
default) and with ``far_field_correction=False`` (the old read, which must reproduce the stored
run: same droplets, same code path). The shift per observable (count, <R>, std R,
polydispersity) is compared with the ensemble's standard error of the point (n_se, R_mean_se;
for the polydispersity the seed-to-seed standard error of the stored runs).

    nice python bench/far_field_paired.py [--points br00,br08,...]   # writes bench/far_field_paired.{md,json}
    nice python bench/far_field_paired.py --tradeoff   # the trade-off table's 3D reference instead

``--tradeoff``: the same pairing for the 3D reference of ``bench/tradeoff.py`` (Fig. 2 and Fig. 3
Breakage sets, 200 um box, h = 2.5 um, etd2 at tol 1e-2), seed 1 of its three, against the
reference's seed-to-seed standard error (``elastocav/data/tradeoff.json``); writes
``bench/far_field_paired_tradeoff.{md,json}``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path

import numpy as np

from elastocav.paper_figures._tasks import simulate_density
from elastocav.parameters import Parameters
from elastocav.storage import dumps_json, git_commit, write_json_atomic, write_text_atomic

ROOT = Path(__file__).resolve().parents[1]
ENSEMBLE = ROOT / "elastocav" / "data" / "reference_ensemble.json"
#: Breakage fit / test points of both pressure modes, a Neo-Hookean and a multi-rate point
DEFAULT_POINTS = ("br00", "br04", "br08", "br20", "nh_fig2", "multi_fig5_double")


def run(point: dict, far: bool) -> dict:
    s = point["settings"]
    config = {**s["config"], "far_field_correction": far}
    seed = point["runs"][0]["seed"]
    start = time.process_time()
    r = simulate_density(
        Parameters.from_dict(point["params"]),
        seed,
        box=s["box"],
        grid_spacing=s["grid_spacing"],
        config=config,
    )
    keep = ("count", "n", "mean_radius", "std_radius", "polydispersity", "steps")
    return {**{k: r.get(k) for k in keep}, "cpu_s": time.process_time() - start}


def tradeoff_reference(out: Path) -> int:
    """The ``--tradeoff`` check (module docstring)."""
    from elastocav import get_preset

    data = json.loads((ROOT / "elastocav" / "data" / "tradeoff.json").read_text())
    per_set = {r["set"]: r for r in data["per_set"]}
    load = os.getloadavg()[0]
    rows = []
    for ref in data["reference"]:
        name, box, h = ref["set"], ref["box"], ref["grid_spacing"]
        seed = ref["seeds"][0]
        params = get_preset(name)
        pair = {}
        for far in (False, True):
            start = time.process_time()
            r = simulate_density(
                params, seed, box=box, grid_spacing=h, config={"far_field_correction": far}
            )
            pair[far] = {
                **{k: r[k] for k in ("count", "n", "mean_radius", "std_radius", "polydispersity")},
                "cpu_s": time.process_time() - start,
            }
        scatter = next(
            row["scatter"]
            for row in data["per_set"]
            if row["set"] == name
            and row["model"] == "3d"
            and row["setting"].get("grid_spacing") == h
            and row["setting"].get("coupling") == "sphere"
        )
        rows.append(
            {"set": name, "seed": seed, "old": pair[False], "new": pair[True], "scatter": scatter}
        )
        print(dumps_json(rows[-1]))
    assert per_set  # the table exists
    lines = [
        "# Far-field correction: paired check of the trade-off table's 3D reference "
        "(bench/far_field_paired.py --tradeoff)",
        "",
        f"Run {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on git {git_commit(ROOT)} "
        f"(load {load:.1f}, one process, nice). The reference of bench/tradeoff.py (200 um box, "
        "h = 2.5 um, default etd2), seed 1 of its 3, with and without the correction (same "
        "droplets). 'scatter' = the reference's seed-to-seed standard error of one run "
        "(elastocav/data/tradeoff.json, relative).",
        "",
        "| set | count old -> new | <R> shift | (in scatter) | poly old -> new | shift | "
        "(in scatter) | CPU s old / new |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        o, n, sc = r["old"], r["new"], r["scatter"]
        dR = n["mean_radius"] / o["mean_radius"] - 1.0
        dP = n["polydispersity"] / o["polydispersity"] - 1.0
        lines.append(
            f"| {r['set']} | {o['count']} -> {n['count']} | {dR:+.3%} | "
            f"{dR / sc['final_radius']:+.2f} | {o['polydispersity']:.4f} -> "
            f"{n['polydispersity']:.4f} | {dP:+.2%} | {dP / sc['polydispersity']:+.2f} | "
            f"{o['cpu_s']:.0f} / {n['cpu_s']:.0f} |"
        )
    lines.append("")
    write_json_atomic(Path(str(out) + ".json"), {"git_commit": git_commit(ROOT), "rows": rows})
    write_text_atomic(Path(str(out) + ".md"), "\n".join(lines))
    print("\n".join(lines))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--points", default=",".join(DEFAULT_POINTS))
    ap.add_argument("--tradeoff", action="store_true", help="the trade-off table's 3D reference")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    if args.tradeoff:
        return tradeoff_reference(args.out or ROOT / "bench" / "far_field_paired_tradeoff")
    args.out = args.out or ROOT / "bench" / "far_field_paired"
    ensemble = json.loads(ENSEMBLE.read_text())
    by_id = {p["id"]: p for p in ensemble["points"]}
    rows = []
    load = os.getloadavg()[0]
    for pid in args.points.split(","):
        point = by_id[pid]
        stored = point["runs"][0]
        old, new = run(point, False), run(point, True)
        polys = [r["std_radius"] / r["mean_radius"] for r in point["runs"] if r.get("mean_radius")]
        poly_se = float(np.std(polys, ddof=1) / math.sqrt(len(polys))) if len(polys) > 1 else None
        res = point["result"]
        row = {
            "id": pid,
            "kind": point["kind"],
            "split": point["split"],
            "seed": stored["seed"],
            "stored": {k: stored[k] for k in ("count", "n", "mean_radius", "std_radius")},
            "old": old,
            "new": new,
            # the ensemble ran on an older commit (runs_git_commit): the old read today differs
            # from the stored run by the solver changes since (rounding, etd2 fixes)
            "old_vs_stored": {
                "count": old["count"] - stored["count"],
                "mean_radius_rel": old["mean_radius"] / stored["mean_radius"] - 1.0,
                "std_radius_rel": old["std_radius"] / stored["std_radius"] - 1.0,
            },
            "se": {
                "n_rel": res["n_se"],
                "R_mean_rel": res["R_mean_se"],
                "polydispersity_abs": poly_se,
            },
        }
        rows.append(row)
        print(dumps_json({k: row[k] for k in ("id", "old", "new", "old_vs_stored")}))
    lines = [
        "# Far-field correction: paired check on the reference ensemble (bench/far_field_paired.py)",
        "",
        f"Run {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on git {git_commit(ROOT)} "
        f"(load {load:.1f}, one process, nice). Each point: its first seed at the ensemble's "
        "frozen settings, with the correction (new default) and without (old read); 'old vs "
        "stored': the old read today against the ensemble's stored run of that seed (count "
        "difference, <R> relative; the ensemble ran on an older commit). Shifts new - old of the same droplets; SE = the point's standard error in "
        "the ensemble (n and <R>: its n_se / R_mean_se; polydispersity: seed-to-seed SE of the "
        "stored runs).",
        "",
        "| point | kind | old vs stored | count old -> new | <R> shift | (in SE) | std R shift | "
        "poly old -> new | (in SE) | CPU s new |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        o, n, se = r["old"], r["new"], r["se"]
        dR = n["mean_radius"] / o["mean_radius"] - 1.0
        dS = n["std_radius"] / o["std_radius"] - 1.0
        dP = n["polydispersity"] - o["polydispersity"]
        in_se_R = dR / se["R_mean_rel"] if se["R_mean_rel"] else math.nan
        in_se_P = dP / se["polydispersity_abs"] if se["polydispersity_abs"] else math.nan
        lines.append(
            f"| {r['id']} | {r['kind']} ({r['split']}) | {r['old_vs_stored']['count']:+d}, "
            f"{r['old_vs_stored']['mean_radius_rel']:+.1e} "
            f"| {o['count']} -> {n['count']} | {dR:+.3%} | {in_se_R:+.2f} | {dS:+.2%} | "
            f"{o['polydispersity']:.4f} -> {n['polydispersity']:.4f} ({dP / o['polydispersity']:+.2%}) "
            f"| {in_se_P:+.2f} | {n['cpu_s']:.0f} |"
        )
    lines.append("")
    write_json_atomic(Path(str(args.out) + ".json"), {"git_commit": git_commit(ROOT), "rows": rows})
    write_text_atomic(Path(str(args.out) + ".md"), "\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
