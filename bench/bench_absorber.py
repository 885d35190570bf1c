"""Benchmark of the absorber density model against the SI theory, side by side in one process.

Run: ``python bench/bench_absorber.py``. Target (issue 11): <= 10 ms per prediction (n and R) and a
vectorised sweep of n. Every scalar call uses a different alpha, so neither model's cache helps.
"""

from __future__ import annotations

import time

import numpy as np

from elastocav import Parameters
from elastocav.theory import predict_density, solve_density_absorber_many, solve_density_many


def _per_call(fn, params_list) -> float:
    start = time.perf_counter()
    for p in params_list:
        fn(p)
    return (time.perf_counter() - start) / len(params_list)


def main() -> None:
    p = Parameters()
    alphas = 1.864e-5 * (1 + np.arange(100) / 1000)
    points = [p.replace(alpha=float(a)) for a in alphas]
    rows = [
        ("predict_density(model='si')", _per_call(lambda q: predict_density(q), points)),
        (
            "predict_density(model='absorber')",
            _per_call(lambda q: predict_density(q, model="absorber"), points),
        ),
    ]
    grid_alpha, grid_eta = np.meshgrid(
        np.geomspace(1e-6, 1e-4, 100), np.geomspace(1e4, 1e6, 100) * p.E
    )
    start = time.perf_counter()
    solve_density_many(p, alpha=grid_alpha, eta_over_m=grid_eta)
    si_sweep = time.perf_counter() - start
    start = time.perf_counter()
    solve_density_absorber_many(p, alpha=grid_alpha, eta_over_m=grid_eta)
    abs_sweep = time.perf_counter() - start
    print(f"{'what':<44s}{'time':>12s}{'target':>10s}{'ratio':>8s}")
    for label, t in rows:
        print(f"{label + ', one call':<44s}{t * 1e3:>9.2f} ms{'10 ms':>10s}{t / 1e-2:>8.2f}")
    print(f"{'solve_density_many (SI), 10^4 points':<44s}{si_sweep:>10.2f} s")
    print(f"{'solve_density_absorber_many, 10^4 points':<44s}{abs_sweep:>10.2f} s")
    print(
        f"absorber / SI per call: {rows[1][1] / rows[0][1]:.2f}; sweep: {abs_sweep / si_sweep:.2f}"
    )


if __name__ == "__main__":
    main()
