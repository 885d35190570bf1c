"""Provisional 3D runs on the reference ensemble's design points (one seed per point, its settings).

Used to develop and check the absorber density model (:mod:`elastocav.theory.absorber`) before the
reference ensemble (``bench/reference_ensemble.py``) was generated: each listed design point is
simulated once with the ensemble's box, grid spacing and solver settings of the design file
(``bench/reference_ensemble_design.json`` of the ensemble branch, commit 778c6f3: etd2, error
tolerance 1e-2, float32 transforms, dt_max = 2 s t_final / 853 s -- a step rule later found to make
intact droplets lag their ramp for slow quenches, alpha ~ 1e-6, see docs/beyond_si_theory.md).

Run::

    python bench/absorber_runs.py DESIGN.json RUNS.jsonl br00,br02,... [SEED]

One JSON object per run is appended to RUNS.jsonl (id, split, seed, count, n, R_mean, std_R, box,
h, dt_max, sites, wall time, cavitation times, radii of the cavitated droplets); runs already in
the file are skipped (rerun to resume).
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np

from elastocav.parameters import Parameters
from elastocav.storage import dumps_json
from elastocav.validation.analysis import DropletStatistics
from elastocav.validation.config import SolverConfig
from elastocav.validation.droplets import sample_droplets
from elastocav.validation.grid import Box
from elastocav.validation.simulate import simulate_droplets


def run_point(point: dict, seed: int) -> dict:
    """One 3D run of a design point with its settings; the record appended to the runs file."""
    settings = point["settings"]
    params = Parameters.from_dict(point["params"])
    cfg = settings["config"]
    config = SolverConfig(
        integrator=cfg["integrator"],
        error_tolerance=cfg["error_tolerance"],
        field_dtype=cfg["field_dtype"],
        fft_workers=cfg["fft_workers"],
        dt_max=cfg["dt_max"],
    )
    box = Box(length=settings["box"], spacing=settings["grid_spacing"])
    droplets = sample_droplets(params, settings["box"], rng=seed)
    start = time.time()
    result = simulate_droplets(
        params,
        box,
        droplets,
        t_end=params.t_final,
        config=config,
        save_times=np.linspace(0.0, params.t_final, 41),
    )
    R = result.final_radii
    stats = DropletStatistics(params.R_cav, box.volume).compute(R)
    big = R > params.R_cav
    return {
        "id": point["id"],
        "split": point["split"],
        "seed": seed,
        "count": int(stats.count),
        "n": stats.density,
        "R_mean": stats.mean_radius,
        "std_R": stats.std_radius,
        "box": settings["box"],
        "h": settings["grid_spacing"],
        "dt_max": cfg["dt_max"],
        "sites": len(droplets),
        "wall": time.time() - start,
        "cav_times": result.cavitation_times[big].tolist(),
        "radii": R[big].tolist(),
        "stop": result.diagnostics["stop_reason"],
    }


def main(argv: list[str]) -> int:
    design_path, runs_path, ids = argv[0], argv[1], argv[2].split(",")
    seed = int(argv[3]) if len(argv) > 3 else 1001
    design = {p["id"]: p for p in json.load(open(design_path))["points"]}
    done = set()
    if os.path.exists(runs_path):
        with open(runs_path) as f:
            done = {(r["id"], r["seed"]) for r in map(json.loads, f)}
    for pid in ids:
        if (pid, seed) in done:
            continue
        record = run_point(design[pid], seed)
        with open(runs_path, "a") as f:
            f.write(dumps_json(record) + "\n")
        print(pid, record["split"], record["count"], f"{record['n']:.3g}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
