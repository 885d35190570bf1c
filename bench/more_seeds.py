"""Diagnostic seeds for reference-ensemble points (not part of the shipped ensemble).

    python bench/more_seeds.py br39:16 br17:26 [--out more_seeds.json]

Runs K new seeds of each point (1000 * index + k for k after the point's shipped seeds), in its
periodic box with its own settings and the drift term of batch 4's runs
(``equilibrium_drift="c_sat"``), and reports the pooled density of the shipped and the new runs
with its Poisson standard error. Results are kept in ``--out`` (written atomically after every
run; a rerun skips what is there). The shipped references stay what they are: these runs only
say whether a model's miss at a point is larger than the reference's sampling error
(docs/beyond_si_theory.md).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from elastocav.ensemble import load_reference_ensemble
from elastocav.paper_figures._tasks import simulate_density
from elastocav.storage import write_json_atomic


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("plan", nargs="+", help="POINT:K, K new seeds of POINT")
    parser.add_argument("--out", type=Path, default=Path("more_seeds.json"))
    args = parser.parse_args(argv)
    by_id = {p.id: p for p in load_reference_ensemble().points}
    results = json.loads(args.out.read_text()) if args.out.exists() else []
    done = {(r["point"], r["seed"]) for r in results}
    for item in args.plan:
        pid, k = item.split(":")
        point = by_id[pid]
        record = point.record
        s = record["settings"]
        last = max(record["seeds"])
        for seed in range(last + 1, last + 1 + int(k)):
            if (pid, seed) in done:
                continue
            start = time.time()
            run = simulate_density(point.params, seed, **point.rerun_settings())
            results.append(
                {
                    "point": pid,
                    "seed": seed,
                    "count": run["count"],
                    "R_mean": run.get("mean_radius"),
                    "box": s["box"],
                    "wall": time.time() - start,
                }
            )
            write_json_atomic(args.out, results)
        new = [r for r in results if r["point"] == pid]
        shipped = record["runs"]
        count = sum(r["count"] for r in shipped) + sum(r["count"] for r in new)
        volume = (len(shipped) + len(new)) * s["box"] ** 3
        print(
            f"{pid}: shipped {sum(r['count'] for r in shipped)} in {len(shipped)} boxes, new "
            f"{sum(r['count'] for r in new)} in {len(new)}; pooled n {count / volume:.4g} 1/um^3 "
            f"+- {1 / math.sqrt(count):.1%} (shipped n {point.n:.4g})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
