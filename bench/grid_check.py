"""Grid check of reference-ensemble points: the same seed, box and droplets at h and h/2.

    python bench/grid_check.py br31 br17 br05 br13 [--seeds 2] [--out grid_check.json]

Each point of elastocav/data/reference_ensemble.json is rerun in its periodic box with its own
settings (solver config with the drift term of batch 4's runs, ``equilibrium_drift="c_sat"``, so
that the h run repeats the shipped one), once at its grid spacing h and once at h/2, for its first
``--seeds`` seeds. Prints one JSON line per run (count of cavitated droplets, n, <R>, std R, wall
time, the shipped run's count and <R>) and keeps them in ``--out`` (written atomically after every
run; a rerun skips what is there). Used for docs/beyond_si_theory.md ("The buffered cell").
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from elastocav.ensemble import load_reference_ensemble
from elastocav.paper_figures._tasks import simulate_density
from elastocav.storage import dumps_json, write_json_atomic


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("points", nargs="+", help="point ids of the ensemble")
    parser.add_argument("--seeds", type=int, default=2, help="first K seeds of each point")
    parser.add_argument("--out", type=Path, default=Path("grid_check.json"))
    args = parser.parse_args(argv)
    by_id = {p.id: p for p in load_reference_ensemble().points}
    results = json.loads(args.out.read_text()) if args.out.exists() else []
    done = {(r["point"], r["seed"], r["variant"]) for r in results}
    for k in range(args.seeds):
        for pid in args.points:
            point = by_id[pid]
            record = point.record
            s = record["settings"]
            seed = record["seeds"][k]
            shipped = next(r for r in record["runs"] if r["seed"] == seed)
            for variant, h in (("base", s["grid_spacing"]), ("h/2", s["grid_spacing"] / 2)):
                if (pid, seed, variant) in done:
                    continue
                start = time.time()
                run = simulate_density(point.params, seed, **point.rerun_settings(h))
                row = {
                    "point": pid,
                    "seed": seed,
                    "variant": variant,
                    "h": h,
                    "box": s["box"],
                    "count": run["count"],
                    "n": run["n"],
                    "R_mean": run.get("mean_radius"),
                    "std_R": run.get("std_radius"),
                    "wall": time.time() - start,
                    "load": os.getloadavg()[0],
                    "shipped_count": shipped["count"],
                    "shipped_R": shipped["mean_radius"],
                }
                results.append(row)
                print(dumps_json(row, indent=None), flush=True)
                write_json_atomic(args.out, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
