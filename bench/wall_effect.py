"""What the no-flux walls do to a 3D run: density, mean radius and spread of the cavitated
droplets by their distance to the nearest wall, and the sub-box scatter of the count (the
tables of bench/bench_validation.md, "The first full 1 mm run").

    python bench/wall_effect.py RUN.h5 [--sub-box 200]

RUN.h5: a result of ``elastocav simulate --out`` (positions and final radii of every droplet).
"""

from __future__ import annotations

import argparse
import itertools
import sys

import numpy as np

from elastocav.results import load
from elastocav.validation.analysis import cavitated_mask

#: Shells of distance to the nearest wall (um): the first two are about one and two final radii
#: on the Fig. 3 set (R ~ 9 um).
SHELLS = (0.0, 15.0, 30.0, 60.0, np.inf)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="HDF5 result of elastocav simulate --out")
    parser.add_argument("--sub-box", type=float, default=200.0, help="side of the sub-boxes (um)")
    args = parser.parse_args(argv)
    result = load(args.run)
    L = result.box.length
    R = result.final_radii
    big = cavitated_mask(R, result.params.R_cav)
    X = np.asarray(result.positions)[big]
    R = R[big]
    n_all = len(R) / L**3
    to_wall = np.minimum(X, L - X).min(axis=1)
    print(f"L = {L} um, {len(R)} cavitated, n = {n_all:.4e} 1/um^3")
    print("| distance to a wall (um) | cavitated | n / n(all) - 1 | <R> (um) | std R/<R> |")
    print("|---|---|---|---|---|")
    for a, b in itertools.pairwise(SHELLS):
        inner = max(L - 2 * min(b, L / 2), 0.0)
        volume = (L - 2 * a) ** 3 - inner**3
        r = R[(to_wall >= a) & (to_wall < b)]
        print(
            f"| {a:g}-{b:g} | {len(r)} | {len(r) / volume / n_all - 1:+.1%} +- "
            f"{1 / np.sqrt(max(len(r), 1)):.1%} | {r.mean():.3f} | {r.std() / r.mean():.4f} |"
        )
    k = round(L / args.sub_box)
    cells = np.minimum((X // (L / k)).astype(int), k - 1)
    counts = np.bincount(np.ravel_multi_index(cells.T, (k, k, k)), minlength=k**3)
    rel = counts.std(ddof=1) / counts.mean()
    print(
        f"{k**3} sub-boxes of {L / k:g} um: {counts.mean():.1f} +- {counts.std(ddof=1):.1f} "
        f"cavitated each (Poisson {np.sqrt(counts.mean()):.1f}); se of n of the whole box "
        f"{rel / np.sqrt(k**3):.1%}"
    )


if __name__ == "__main__":
    sys.exit(main())
