"""Benchmark of the SI theory: one solve_density call and a sweep of 10^4 parameter points.

Run: ``python bench/bench_density.py``. Targets (issue 2): < 5 ms per call, < 10 s for the sweep.
The scalar calls bypass the cache (each uses a different alpha); the sweep uses solve_density_many.
"""

from __future__ import annotations

import time

import numpy as np

from elastocav import Parameters
from elastocav.theory.density import solve_density, solve_density_many


def main() -> None:
    p = Parameters()
    alphas = 1.864e-5 * (1 + np.arange(200) / 1000)
    start = time.perf_counter()
    scalar = [solve_density(p.replace(alpha=float(a))) for a in alphas]
    per_call = (time.perf_counter() - start) / len(alphas)
    grid_alpha, grid_eta = np.meshgrid(
        np.geomspace(1e-7, 1e-3, 100), np.geomspace(1e3, 1e7, 100) * p.E
    )
    start = time.perf_counter()
    swept = solve_density_many(p, alpha=grid_alpha, eta_over_m=grid_eta)
    sweep_time = time.perf_counter() - start
    check = solve_density_many(p, alpha=alphas)
    agreement = np.max(np.abs(check / np.array(scalar) - 1))
    print(f"{'what':<40s}{'time':>12s}{'target':>10s}{'ratio':>8s}")
    print(
        f"{'solve_density, one call':<40s}{per_call * 1e3:>9.2f} ms{'5 ms':>10s}{per_call / 5e-3:>8.2f}"
    )
    print(
        f"{'solve_density_many, 10^4 points':<40s}{sweep_time:>10.2f} s{'10 s':>10s}{sweep_time / 10:>8.2f}"
    )
    print(
        f"sweep vs scalar max relative difference: {agreement:.1e}; n range {swept.min():.3g}..{swept.max():.3g} 1/um^3"
    )


if __name__ == "__main__":
    main()
