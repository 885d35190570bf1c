"""Two versions of the 3D solver side by side: the same scenes, alternately, at the same load.

Each version is an interpreter with that version's ``elastocav`` installed (a venv of another
checkout: ``git worktree add /tmp/old main && cd /tmp/old && python -m venv
--system-site-packages .venv && .venv/bin/pip install --no-deps -e .``), optionally with a
``SolverConfig`` field (``PYTHON:field_dtype=float32``, ``PYTHON:dt_max=1024,long_step_time=1``:
values that parse as JSON numbers are numbers). For every box of ``--sizes`` (Fig. 3
Breakage set, seed 1, h = 4 um at 200 um and 5 um above, as in bench_validation.py) each version
runs ``--reps`` times, the versions interleaved (A B A B ...), each run in a fresh process after a
warm-up that loads numba's compiled kernels; boxes in ``--steps`` stop after that many steps (the
time extrapolated by the caller). Printed: wall and CPU (process time) of each run, the best of
each version, steps, cavitated droplets, and the largest difference of the final radii between the
versions (the last run of each) -- so a change meant to be round-off only shows it is.

On a shared machine read the CPU times (wall includes other processes on the same core) and only
ratios within one run of this script.

    python bench/bench_versions.py main=/tmp/old/.venv/bin/python new=.venv/bin/python \
        --sizes 200 400 1000 --steps 400:300 1000:20 --reps 3
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from elastocav.storage import dumps_json

# the child: one run of the default solver (plus config overrides), its radii to a file
CHILD = r"""
import json, resource, sys, time
import numpy as np
from elastocav import get_preset
from elastocav.storage import dumps_json
from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets
L, h, steps, out, overrides = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), sys.argv[4], json.loads(sys.argv[5])
P = get_preset("fig3_breakage")
config = SolverConfig(**overrides)
warm = Box(length=10 * h, spacing=h)
simulate_droplets(P, warm, sample_droplets(P, warm.length, rng=1), t_end=20.0, config=config)
box = Box(length=L, spacing=h)
droplets = sample_droplets(P, L, rng=1)
t0, c0 = time.perf_counter(), time.process_time()
res = simulate_droplets(P, box, droplets, t_end=P.t_final, save_times=[P.t_final],
                        max_steps=steps if steps > 0 else None, config=config)
wall, cpu = time.perf_counter() - t0, time.process_time() - c0
np.save(out, res.final_radii)
d = res.diagnostics
print(dumps_json({"wall_s": wall, "cpu_s": cpu, "steps": d["steps"], "t": d["t"],
                  "cavitated": int((res.final_radii > P.R_cav).sum()),
                  "mean_R_cavitated": float(res.final_radii[res.final_radii > P.R_cav].mean()),
                  "conservation": d["conservation_error"],
                  "rss_GiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20}))
"""


def _version(spec: str):
    label, _, rest = spec.partition("=")
    python, _, config = rest.partition(":")
    overrides = {}
    for item in filter(None, config.split(",")):
        key, _, value = item.partition("=")
        try:  # numbers (dt_max=1024) as numbers, names (field_dtype=float32) as strings
            overrides[key] = json.loads(value)
        except json.JSONDecodeError:
            overrides[key] = value
    return label, python, overrides


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("versions", nargs="+", help="LABEL=PYTHON[:field=value,...]")
    ap.add_argument("--sizes", nargs="+", type=float, default=[200.0])
    ap.add_argument("--steps", nargs="*", default=[], help="L:STEPS, e.g. 1000:20")
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument(
        "--grid-spacing", type=float, default=None, help="h in um (default 4 up to 200 um, else 5)"
    )
    args = ap.parse_args(argv)
    versions = [_version(v) for v in args.versions]
    steps = {float(s.split(":")[0]): int(s.split(":")[1]) for s in args.steps}
    tmp = Path(tempfile.mkdtemp())
    rows = []
    for L in args.sizes:
        h = args.grid_spacing or (4.0 if L <= 200 else 5.0)
        n = steps.get(L, 0)
        runs = {label: [] for label, _, _ in versions}
        for _ in range(args.reps):
            for label, python, overrides in versions:
                load = Path("/proc/loadavg").read_text().split()[:3]
                cmd = [python, "-c", CHILD, str(L), str(h), str(n), str(tmp / f"{label}_{L}.npy")]
                done = subprocess.run(
                    [*cmd, dumps_json(overrides)], capture_output=True, text=True, check=True
                )
                r = json.loads(done.stdout.strip().splitlines()[-1])
                r["load"] = " ".join(load)
                runs[label].append(r)
                print(
                    f"L={L:g} {label}: wall {r['wall_s']:.2f} s, CPU {r['cpu_s']:.2f} s, "
                    f"{r['steps']} steps, load {r['load']}",
                    flush=True,
                )
        base = np.load(tmp / f"{versions[0][0]}_{L}.npy")
        for label, _, _ in versions:
            rs = runs[label]
            radii = np.load(tmp / f"{label}_{L}.npy")
            rows.append(
                {
                    "L_um": L,
                    "h_um": h,
                    "version": label,
                    "max_steps": n or None,
                    "wall_s": [r["wall_s"] for r in rs],
                    "cpu_s": [r["cpu_s"] for r in rs],
                    "best_cpu_s": min(r["cpu_s"] for r in rs),
                    "best_wall_s": min(r["wall_s"] for r in rs),
                    "steps": rs[-1]["steps"],
                    "cavitated": rs[-1]["cavitated"],
                    "mean_R_cavitated": rs[-1]["mean_R_cavitated"],
                    "conservation": rs[-1]["conservation"],
                    "rss_GiB": rs[-1]["rss_GiB"],
                    "loads": [r["load"] for r in rs],
                    "max_dR_vs_first_um": float(np.abs(radii - base).max()),
                }
            )
    print(
        "\n| L (um) | h | version | steps | CPU per run (s) | wall per run (s) | best CPU x first | ms/step (best CPU) | cavitated | <R> cavitated (um) | max abs dR vs first (um) | conservation | peak RSS (GiB) | load (1/5/15 min) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        first = next(x for x in rows if x["L_um"] == r["L_um"])
        cpu = " / ".join(f"{c:.2f}" for c in r["cpu_s"])
        wall = " / ".join(f"{c:.2f}" for c in r["wall_s"])
        print(
            f"| {r['L_um']:g} | {r['h_um']:g} | {r['version']} | {r['steps']} | {cpu} | {wall} | "
            f"{r['best_cpu_s'] / first['best_cpu_s']:.2f} | {1e3 * r['best_cpu_s'] / r['steps']:.1f} | "
            f"{r['cavitated']} | {r['mean_R_cavitated']:.5f} | {r['max_dR_vs_first_um']:.1e} | {r['conservation']:.1e} | "
            f"{r['rss_GiB']:.2f} | {r['loads'][0]} ... {r['loads'][-1]} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
