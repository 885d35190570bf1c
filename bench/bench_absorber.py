"""Benchmark of the absorber density model: every preset, today's code against a baseline commit,
side by side in one run, and the vectorised sweeps.

Run: ``python bench/bench_absorber.py [--baseline COMMIT] [--rounds 3] [--calls 20]``. Target
(issue 11): <= 10 ms per prediction (n and R) and a vectorised sweep of n.

The baseline is the code of ``--baseline`` (default :data:`BASELINE`, the absorber model before its
speed-up), extracted with ``git archive`` into a temporary folder and laid out as the installed
package (``pyproject.toml``'s package-dir); each round times the baseline and today's code in two
fresh worker processes, one after the other, so that both see the same load. A worker calls
``predict_density(params, model)`` ``--calls`` times per preset, every call with a slightly
different alpha so that no cache answers it (after one warm-up call), and reports the median CPU
time of the process (``time.process_time``: on a loaded machine the wall time also counts the
other processes' turns; on an idle one the two agree); the table gives the median over the rounds
and the load average before and after. Even CPU times are inflated by a loaded machine's shared
caches: the ratios are what a loaded run measures.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: The absorber model before the speed-up (main at the start of the session of 2026-12-17).
BASELINE = "a5ca044"
TARGET_MS = 10.0
SWEEP_SHAPE = (100, 100)


def _worker(calls: int) -> dict:
    """Timings (s) of this process's elastocav: per preset and model, and the sweeps."""
    from elastocav import Parameters
    from elastocav.presets import PRESETS
    from elastocav.theory import (
        DENSITY_MODELS,
        predict_density,
        solve_density_absorber_many,
        solve_density_many,
    )

    warnings.simplefilter("ignore")
    out: dict = {"presets": {}}
    count = 0
    # (the baseline predates the model "free_growth")
    models = [m for m in ("si", "absorber", "free_growth") if m in DENSITY_MODELS]
    for name, p in PRESETS.items():
        out["presets"][name] = {}
        for model in models:
            predict_density(p, model=model)  # warm-up (first calls of numpy paths)
            times = []
            for _ in range(calls):
                count += 1  # a new alpha for every call: no cache answers it
                q = p.replace(alpha=p.alpha * (1.0 + 1e-6 * count))
                start = time.process_time()
                predict_density(q, model=model)
                times.append(time.process_time() - start)
            out["presets"][name][model] = statistics.median(times)
    p = Parameters()
    alpha, eta = np.meshgrid(
        np.geomspace(1e-6, 1e-4, SWEEP_SHAPE[0]), np.geomspace(1e4, 1e6, SWEEP_SHAPE[1]) * p.E
    )
    sweeps = [("si", solve_density_many, {}), ("absorber", solve_density_absorber_many, {})]
    if "free_growth" in models:
        sweeps.append(("free_growth", solve_density_absorber_many, {"absorber": "free_growth"}))
    for label, fn, options in sweeps:
        start = time.process_time()
        fn(p, alpha=alpha, eta_over_m=eta, **options)
        out[f"sweep_{label}"] = time.process_time() - start
    return out


def _snapshot(commit: str, folder: Path) -> Path:
    """The package of ``commit`` laid out as installed, under ``folder``; returns the path root."""
    src = folder / "src"
    src.mkdir()
    archive = subprocess.run(
        ["git", "archive", commit], cwd=ROOT, capture_output=True, check=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(src)], input=archive, check=True)
    package_dir = tomllib.loads((src / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-dir"
    ]
    site = folder / "site"
    # parents first: elastocav, then its sub-packages that live elsewhere in the tree
    for name, path in sorted(package_dir.items(), key=lambda item: item[0].count(".")):
        target = site.joinpath(*name.split("."))
        if name.count("."):
            shutil.rmtree(target, ignore_errors=True)
        shutil.copytree(src / path, target)
    return site


def _run_worker(calls: int, pythonpath: Path | None) -> dict:
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    cwd = pythonpath.parent if pythonpath is not None else ROOT
    done = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--worker", "--calls", str(calls)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=BASELINE, help="git commit to compare with")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--calls", type=int, default=20)
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        from elastocav.storage import dumps_json

        print(dumps_json(_worker(args.calls)))
        return
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="bench_absorber_") as tmp:
        site = _snapshot(args.baseline, Path(tmp))
        runs = {"baseline": [], "today": []}
        for _ in range(args.rounds):
            runs["baseline"].append(_run_worker(args.calls, site))
            runs["today"].append(_run_worker(args.calls, None))
    load_after = os.getloadavg()

    def med(which, *keys):
        values = []
        for r in runs[which]:
            for k in keys:
                r = r[k]
            values.append(r)
        return statistics.median(values)

    presets = runs["today"][0]["presets"]
    print(
        f"absorber model, {args.rounds} rounds x {args.calls} calls per preset, median; "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
        f"load average {load_before[0]:.1f} before, {load_after[0]:.1f} after "
        f"({os.cpu_count()} cores); baseline = {args.baseline}"
    )
    print()
    print(
        "| preset | absorber, baseline (ms CPU) | absorber, today (ms CPU) | speed-up | "
        "free growth, today (ms CPU) | SI today (ms CPU) |"
    )
    print("|---|---|---|---|---|---|")
    worst = {"absorber": 0.0, "free_growth": 0.0}
    for name in presets:
        old = med("baseline", "presets", name, "absorber") * 1e3
        new = med("today", "presets", name, "absorber") * 1e3
        free = med("today", "presets", name, "free_growth") * 1e3
        si = med("today", "presets", name, "si") * 1e3
        worst = {
            "absorber": max(worst["absorber"], new),
            "free_growth": max(worst["free_growth"], free),
        }
        print(f"| {name} | {old:.2f} | {new:.2f} | {old / new:.1f}x | {free:.2f} | {si:.2f} |")
    print()
    for model, ms in worst.items():
        print(f"slowest preset today ({model}): {ms:.2f} ms (target {TARGET_MS:g} ms)")
    n_points = SWEEP_SHAPE[0] * SWEEP_SHAPE[1]
    for label in ("si", "absorber", "free_growth"):
        new = med("today", f"sweep_{label}")
        old = (
            f"baseline {med('baseline', f'sweep_{label}'):.2f} s, "
            if f"sweep_{label}" in runs["baseline"][0]
            else ""
        )
        print(
            f"vectorised n sweep ({label}), {n_points} points: {old}today "
            f"{new:.2f} s ({new / n_points * 1e6:.0f} us per point)"
        )


if __name__ == "__main__":
    main()
