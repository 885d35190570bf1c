"""What the cavitation times leave of the 3D spread of radii: the droplets' cells (diagnostic).

The shipped ensemble keeps radii and cavitation times but not positions, so the environment of a
droplet cannot be read from it. This script re-runs ONE seed of the given design points (the
ensemble's first seed and frozen settings, today's solver: the counts reproduce, the radii to
about 1 %), keeps the positions of the cavitated droplets and regresses R_i^2 per run on

- t_i (the cavitation time, as ``bench/polydispersity.py`` does on the shipped runs),
- v_i, the volume of the droplet's Voronoi cell among the cavitated droplets, clipped at the
  no-flux walls (the points mirrored across the six faces: a no-flux wall is a mirror), and
- both, and t_i, v_i plus the nearest-neighbour distance and the distance to the nearest wall,

printing the fraction of the variance of R_i^2 each explains, the relative std of R about each
fit, the coefficient of variation of the cell volumes and the slope d ln V / d ln v of the
droplet volume on the cell volume (1: each droplet holds the material of its own cell; 0: the
mean field of [A4u]). Not part of any fit; tiny runs (3-20 s each), run with ``nice``::

    nice -n 19 python bench/polydispersity_environment.py nh_soft_dense_fast br04 br12 br18
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy.spatial import cKDTree

from elastocav.ensemble import load_reference_ensemble
from elastocav.paper_figures._tasks import simulate_density
from elastocav.validation.analysis import VoronoiVolumes


def explained(R: np.ndarray, columns: list) -> tuple[float, float]:
    """(fraction of var R^2 explained by a linear fit on ``columns``, rel. std of R about it)."""
    y = R**2
    A = np.column_stack([np.ones_like(y), *columns])
    fit = A @ np.linalg.lstsq(A, y, rcond=None)[0]
    frac = 1.0 - float(np.sum((y - fit) ** 2) / np.sum((y - y.mean()) ** 2))
    return frac, float(np.std(R - np.sqrt(np.maximum(fit, 0.0))) / R.mean())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("points", nargs="+", help="design point ids")
    args = ap.parse_args(argv)
    ens = load_reference_ensemble()
    print(
        "| point | split | N | std R/<R> | t | v | t + v | t + v + nn + wall | CV of v "
        "| d ln V / d ln v | wall time |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for pid in args.points:
        p = next(q for q in ens if q.id == pid)
        s = p.record["settings"]
        t0 = time.time()
        run = simulate_density(
            p.params,
            p.record["seeds"][0],
            box=s["box"],
            grid_spacing=s["grid_spacing"],
            config=s["config"],
        )
        wall = time.time() - t0
        X, R = np.asarray(run["positions"]), np.asarray(run["radii"])
        t = np.asarray(run["cavitation_times"])
        v = VoronoiVolumes(run["box"]).compute(X).volumes  # mirror walls, as the run's box
        nn = cKDTree(X).query(X, k=2)[0][:, 1]
        to_wall = np.minimum(X, run["box"] - X).min(axis=1)
        cols = {
            "t": [t],
            "v": [v],
            "t + v": [t, v],
            "all": [t, v, nn, to_wall],
        }
        cells = " | ".join("{:.2f} ({:.3f})".format(*explained(R, c)) for c in cols.values())
        V = R**3
        slope = np.polyfit(v / v.mean(), V / V.mean(), 1)[0]
        print(
            f"| {pid} | {p.split} | {len(R)} (shipped {p.record['runs'][0]['count']}) "
            f"| {R.std() / R.mean():.3f} | {cells} | {v.std() / v.mean():.2f} | {slope:.2f} "
            f"| {wall:.1f} s |",
            flush=True,
        )
    print(
        "(cells: fraction of var R_i^2 explained, and in brackets the rel. std of R about the fit)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
