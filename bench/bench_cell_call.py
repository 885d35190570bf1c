"""The density model ``"cell"``'s call time over the reference ensemble, versions side by side.

Issue 11's target is <= 10 ms per call of ``predict_density(params, model="cell")``. For every
single-rate point of the shipped ensemble (Breakage and Neo-Hookean; the multi-rate points add
[A7]'s split) each version's interpreter times the call ``--best-of`` times (after one call per
process that loads numba's kernels, which the runner counts apart: the trade-off table's
``load_time``) and keeps the best; a version's score is the median over the points. The
versions run in ``--rounds`` interleaved rounds (A B A B ...), each in a fresh process, so that
their ratio is taken at the same load. A version is an interpreter with that version's
``elastocav`` installed (a venv of another checkout, as for bench_versions.py).

    python bench/bench_cell_call.py before=/tmp/old/venv/bin/python after=python --rounds 3

Printed: per round and version the median and largest best-of time (ms) and the density-only
part (``density_fast`` with the model's root tolerance, where the version has one), then each
version's best median over the rounds and the ratio to the first version.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

#: Run in each version's interpreter: prints one JSON line {"call": [...], "density": [...]} (s).
_SCRIPT = """
import json, sys, time
from elastocav.ensemble import load_reference_ensemble
from elastocav.reduced import density_fast
from elastocav.theory.models import predict_density
import elastocav.reduced.calibrated as calibrated
best_of = int(sys.argv[1])
xtol = {"xtol": calibrated.CELL_ROOT_XTOL} if hasattr(calibrated, "CELL_ROOT_XTOL") else {}
points = [p for p in load_reference_ensemble() if p.kind != "multi_rate"]
predict_density(points[0].params, "cell")  # loads numba's kernels
call, density = [], []
for p in points:
    times = {"call": [], "density": []}
    for _ in range(best_of):
        start = time.perf_counter()
        predict_density(p.params, "cell")
        times["call"].append(time.perf_counter() - start)
        if p.params.material.cell_uptake:
            start = time.perf_counter()
            density_fast(p.params, uptake=True, **xtol)
            times["density"].append(time.perf_counter() - start)
    call.append(min(times["call"]))
    if times["density"]:
        density.append(min(times["density"]))
print(json.dumps({"call": call, "density": density}))
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("versions", nargs="+", help="NAME=PYTHON (the interpreter of that version)")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds (default 3)")
    ap.add_argument("--best-of", type=int, default=5, help="calls per point, best kept")
    args = ap.parse_args(argv)
    versions = []
    for spec in args.versions:
        name, sep, python = spec.partition("=")
        if not sep or not name or not python:
            raise SystemExit(f"version {spec!r}: expected NAME=PYTHON")
        versions.append((name, python))
    print("| round | version | call median (ms) | call max (ms) | density median (ms) | points |")
    print("|---|---|---|---|---|---|")
    best: dict[str, float] = {}
    for k in range(1, args.rounds + 1):
        for name, python in versions:
            out = subprocess.run(
                [python, "-c", _SCRIPT, str(args.best_of)],
                capture_output=True,
                text=True,
                check=True,
            ).stdout
            times = json.loads(out.strip().splitlines()[-1])
            med = statistics.median(times["call"]) * 1e3
            best[name] = min(best.get(name, float("inf")), med)
            print(
                f"| {k} | {name} | {med:.2f} | {max(times['call']) * 1e3:.2f} | "
                f"{statistics.median(times['density']) * 1e3:.2f} | {len(times['call'])} |",
                flush=True,
            )
    first = versions[0][0]
    print()
    for name, _ in versions:
        print(f"{name}: best median {best[name]:.2f} ms, {best[name] / best[first]:.2f}x {first}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
