"""SI Fig. [Cavitation_dependency]: density n of cavitated droplets vs the cavitation radius R_cav.

Black symbols: 3D simulations of the Fig. 3 set (eta/m = 3e5 E um^3) with R_cav varied (mean over
seeds; error bar: the larger of the seed standard error and the pooled Poisson error; a droplet
counts as cavitated above its R_cav). Red line: the SI theory,
in which R_cav is the absorbing radius of the depletion profile, so the theory does depend on R_cav
(about n ~ R_cav^-0.55, docs/paper_discrepancies.md); the SI's claim of independence is about the
simulations, and the JSON reports both slopes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from elastocav import get_preset
from elastocav.paper_figures._common import (
    box_for_density,
    density_and_error,
    plain_log_ticks,
    pyplot,
    run_simulations,
    save_figure,
    write_csv,
    write_json,
)
from elastocav.theory import solve_density_many

__all__ = ["main"]


def _slope(x, y) -> float:
    """Least-squares slope of log y against log x."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(y) & (y > 0)
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0]) if ok.sum() >= 2 else np.nan


def main(quick: bool = False, out: Path = Path("figures")) -> Path:
    """Draw the figure into ``out`` (PNG, PDF, CSV, JSON); returns the PNG path."""
    plt = pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    base = get_preset("si_cavitation_radius")
    R_cav = np.array([0.5, 1.0, 3.0]) if quick else np.array([0.5, 1.0, 2.0, 3.0, 5.0])
    seeds = [1, 2, 3] if quick else list(range(1, 9))
    spacing, count, box_range = (5.0, 8.0, (60.0, 110.0)) if quick else (4.0, 30.0, (80.0, 200.0))
    n_th = solve_density_many(base, R_cav=R_cav)
    points = [
        (base.replace(R_cav=float(r)), box_for_density(nt, count, spacing, *box_range))
        for r, nt in zip(R_cav, n_th, strict=True)
    ]
    runs = run_simulations(points, seeds, spacing=spacing, cache_dir=out / "cache")
    stats = [density_and_error(rs) for rs in runs]
    n_sim = np.array([a for a, _, _ in stats])
    n_sem = np.array([b for _, b, _ in stats])
    n_err = np.array([c for _, _, c in stats])
    r_line = np.geomspace(0.4, R_cav[-1] * 1.3, 40)
    fig, ax = plt.subplots(figsize=(5, 3.6), constrained_layout=True)
    ax.plot(r_line, solve_density_many(base, R_cav=r_line), "C3-", label="SI theory")
    ax.errorbar(
        R_cav, n_sim, yerr=n_err, fmt="ko", capsize=3, label="3D simulation (statistical error)"
    )
    ax.set(
        xscale="log",
        yscale="log",
        xlabel=r"cavitation radius $R_\mathrm{cav}$ [µm]",
        ylabel="density $n$ of cavitated droplets [µm⁻³]",
    )
    # plain numbers at the simulated radii instead of crowded 3x10^0, 4x10^0 minor labels
    plain_log_ticks(ax.xaxis, [0.5, 1, 2, 3, 5])
    ax.legend(fontsize=8)
    png = save_figure(fig, out, "si_cavitation_radius")
    plt.close(fig)
    write_csv(
        out / "si_cavitation_radius.csv",
        {"R_cav_um": R_cav, "n_sim": n_sim, "n_sim_err": n_err, "n_theory": n_th},
    )
    write_json(
        out / "si_cavitation_radius.json",
        {
            "R_cav_um": R_cav,
            "n_sim_mean": n_sim,
            "n_sim_sem": n_sem,
            "n_sim_error_bar": n_err,
            "n_theory": n_th,
            "slope_log_n_log_Rcav_sim": _slope(R_cav, n_sim),
            "slope_log_n_log_Rcav_theory": _slope(R_cav, n_th),
            "boxes_um": [L for _, L in points],
            "counts_per_seed": [[r["count"] for r in rs] for rs in runs],
            "seeds": seeds,
            "base_parameters": base.to_dict(),
        },
    )
    return png


if __name__ == "__main__":  # pragma: no cover
    print(main())
