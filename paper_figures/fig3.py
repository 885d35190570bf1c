"""Fig. 3: radius of cavitated droplets vs the rate alpha (A: Neo-Hookean, B: Breakage) and the
scaled pair correlation g(r) for three rates (C: NH, D: BR; inset of D: R vs Voronoi radius).

Black symbols: 3D simulations (default solver), mean radius of the cavitated droplets (R > R_cav)
at t_final, mean and standard error over seeds. Red lines: the theory, R_final of
:func:`elastocav.theory.predict_density` for the law: Breakage, the SI self-consistency;
Neo-Hookean, every nucleated droplet grows once the driving strength passes 5E/6, so n = m and the
growth law (Eq. [Droplet_long_term_growth]) from t_cav = the time c_eq(5E/6) reaches c0 gives
R_final (:mod:`elastocav.theory.neo_hookean`). No experimental data are shipped, so the figure shows no blue dots.

g(r) is the SI estimator with the wall correction (:class:`~elastocav.validation.analysis.PairCorrelation`),
averaged over seeds, with r scaled by the mean distance 2 [3/(4 pi n)]^(1/3) of the simulated n.
The inset plots R/<R> against R_voro/<R_voro> of the Breakage droplets at the middle rate (Voronoi
cells clipped to the box, :class:`~elastocav.validation.analysis.VoronoiVolumes`), pooled over
seeds, with their Pearson correlation in the JSON.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from elastocav import Parameters, get_preset
from elastocav.geometry import mean_distance, sphere_radius
from elastocav.paper_figures._common import (
    box_for_density,
    mean_and_error,
    pyplot,
    run_simulations,
    save_figure,
    write_csv,
    write_json,
)
from elastocav.theory import growth_law_volume, predict_density
from elastocav.validation.analysis import PairCorrelation, VoronoiVolumes

__all__ = ["main"]


def _settings(quick: bool) -> dict:
    if quick:
        return {
            "alpha_factor": [0.25, 1.0, 4.0],
            "seeds": [1, 2],
            "count": 8.0,
            "box_range": (60.0, 110.0),
            "spacing": 5.0,
            "g_bins": 6,
        }
    return {
        "alpha_factor": [0.25, 0.5, 1.0, 2.0, 4.0],
        "seeds": list(range(1, 9)),
        "count": 30.0,
        "box_range": (80.0, 200.0),
        "spacing": 4.0,
        "g_bins": 12,
    }


def _growth_law_radius(params: Parameters, n: float) -> float:
    """R at t_final by the growth law at density n from the law's first cavitation (um)."""
    return float(sphere_radius(growth_law_volume(params.t_final, n, params)))


def _pair_correlation(runs: list[dict], L: float, bins: int) -> tuple[np.ndarray, np.ndarray]:
    """Seed-averaged g on bins up to min(L, 2.5 d), x scaled by d of the mean simulated n."""
    n = np.mean([r["count"] for r in runs]) / L**3
    d = mean_distance(n)
    r_max = min(L, 2.5 * d) if math.isfinite(d) else L
    gs = []
    for r in runs:
        pc = PairCorrelation(bins, r_max, L).compute(np.asarray(r["positions"]).reshape(-1, 3))
        gs.append(pc.g)
    g = np.nanmean(np.array(gs), axis=0) if gs else np.full(bins, np.nan)
    return pc.bin_centers / d, g


def main(quick: bool = False, out: Path = Path("figures")) -> Path:
    """Draw Fig. 3 into ``out`` (PNG, PDF, CSV, JSON); returns the PNG path."""
    plt = pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = _settings(quick)
    models = {"NH": get_preset("fig3_neo_hookean"), "BR": get_preset("fig3_breakage")}
    alphas = np.array(s["alpha_factor"]) * models["BR"].alpha  # the paper's rates, both laws
    meta: dict[str, object] = {"settings": s}
    columns: dict[str, list[float]] = {}
    fig = plt.figure(figsize=(11, 7), constrained_layout=True)
    grid = fig.add_gridspec(2, 6)
    # top: A, B; bottom: C, D and the inset of D drawn as its own panel (an inset inside D would
    # cover g(r) or its legend)
    axes = np.array(
        [
            [fig.add_subplot(grid[0, 0:3]), fig.add_subplot(grid[0, 3:6])],
            [fig.add_subplot(grid[1, 0:2]), fig.add_subplot(grid[1, 2:4])],
        ]
    )
    ax_voronoi = fig.add_subplot(grid[1, 4:6])
    a_line = np.geomspace(alphas[0] / 1.5, alphas[-1] * 1.5, 30 if quick else 80)
    for col, (model, base) in enumerate(models.items()):
        # the theory of the law: SI self-consistency (BR), n = m (NH, theory.neo_hookean)
        n_th = np.array([predict_density(base.replace(alpha=a)).n for a in alphas])
        R_line = [predict_density(base.replace(alpha=a)).R_final for a in a_line]
        points = [
            (
                base.replace(alpha=float(a)),
                box_for_density(nt, s["count"], s["spacing"], *s["box_range"]),
            )
            for a, nt in zip(alphas, n_th, strict=True)
        ]
        runs = run_simulations(points, s["seeds"], spacing=s["spacing"], cache_dir=out / "cache")
        R_stats = [mean_and_error([r["mean_radius"] for r in rs]) for rs in runs]
        R_sim = np.array([m for m, _ in R_stats])
        R_err = np.array([e for _, e in R_stats])
        ax = axes[0, col]
        ax.plot(a_line, R_line, "C3-", label="SI theory")
        ax.errorbar(
            alphas, R_sim, yerr=R_err, fmt="ko", capsize=3, label="3D simulation (seed SEM)"
        )
        ax.set(
            xscale="log",
            xlabel=r"rate $\alpha$ [s⁻¹ ν⁻¹]",
            ylabel="radius $R$ of cavitated droplets [µm]",
            title=f"{'AB'[col]}: {'Neo-Hookean' if model == 'NH' else 'Breakage'}",
            ylim=(0, 1.3 * max(np.nanmax(R_sim), max(R_line))),
        )
        ax.legend(fontsize=8)
        R_theory = [predict_density(p).R_final for p, _ in points]
        # the growth law at the simulated density: material balance only, no cavitation theory
        n_sim = np.array([np.mean([r["n"] for r in rs]) for rs in runs])
        R_balance = [_growth_law_radius(p, ns) for (p, _), ns in zip(points, n_sim, strict=True)]
        ax_g = axes[1, col]
        g_data = {}
        curves = [
            _pair_correlation(rs, L, s["g_bins"]) for (_, L), rs in zip(points, runs, strict=True)
        ]
        # Neo-Hookean: n = m, and the same seeds place the same droplets at every rate, so the
        # curves coincide; draw them once and say so instead of overplotting three colours
        identical = all(
            np.array_equal(g, curves[0][1], equal_nan=True) and np.array_equal(x, curves[0][0])
            for x, g in curves
        )
        for k, ((p, _), (x, g)) in enumerate(zip(points, curves, strict=True)):
            g_data[f"{p.alpha:.4g}"] = {"r_scaled": x, "g": g}
            columns[f"{model}_alpha{k}_r_scaled"] = list(x)
            columns[f"{model}_alpha{k}_g"] = list(g)
            if identical and k > 0:
                continue
            label = (
                f"all {len(curves)} α (identical: same droplets)"
                if identical
                else rf"$\alpha$ = {p.alpha:.3g} s⁻¹ ν⁻¹"
            )
            ax_g.plot(x, g, "o-", color="k" if identical else f"C{k}", label=label)
        ax_g.axhline(1, color="0.6", lw=0.8)
        counts = [np.sum([r["count"] for r in rs]) for rs in runs]
        title = f"{'CD'[col]}: {'Neo-Hookean' if model == 'NH' else 'Breakage'}"
        if quick:
            spread = (
                f"{min(counts)}" if min(counts) == max(counts) else f"{min(counts)}-{max(counts)}"
            )
            title += f"\nquick: {spread} droplets/rate, g(r) is noise"
        top = np.nanmax([np.nanmax(g) for _, g in curves] + [1.0])
        ax_g.set(
            xlabel=r"scaled distance $r\,/\,2[3/(4\pi n)]^{1/3}$",
            ylabel="pair correlation $g(r)$",
            title=title,
            ylim=(0, 1.6 * top),
        )
        ax_g.legend(fontsize=8, loc="upper left")
        meta[model] = {
            "alpha": alphas,
            "R_sim_mean": R_sim,
            "R_sim_sem": R_err,
            "R_theory": R_theory,
            "R_growth_law_at_sim_density": R_balance,
            "n_sim": n_sim,
            "n_theory": n_th,
            "boxes_um": [L for _, L in points],
            "counts_per_seed": [[r["count"] for r in rs] for rs in runs],
            "pair_correlation": g_data,
            "base_parameters": base.to_dict(),
        }
        if model == "BR":
            mid = len(points) // 2
            L_mid = points[mid][1]
            xs, ys = [], []
            for r in runs[mid]:
                if r["count"] < 2:
                    continue
                vor = VoronoiVolumes(L_mid).compute(np.asarray(r["positions"]), r["radii"])
                xs.extend(vor.voronoi_radii / vor.voronoi_radii.mean())
                ys.extend(np.asarray(r["radii"]) / np.mean(r["radii"]))
            corr = float(np.corrcoef(xs, ys)[0, 1]) if len(xs) > 2 else math.nan
            ax_voronoi.plot(xs, ys, "k.", ms=4)
            ax_voronoi.set(
                xlabel=r"Voronoi radius $R_\mathrm{voro}/\langle R_\mathrm{voro}\rangle$",
                ylabel=r"radius $R/\langle R\rangle$",
                title=f"inset of D: $R$ vs Voronoi radius\nBR, $\\alpha$ = "
                f"{points[mid][0].alpha:.3g} s⁻¹ ν⁻¹, corr. {corr:.2f}",
            )
            meta["BR"]["voronoi_correlation"] = corr
            meta["BR"]["voronoi_alpha"] = float(points[mid][0].alpha)
    png = save_figure(fig, out, "fig3")
    plt.close(fig)
    width = max(len(v) for v in columns.values())
    write_csv(
        out / "fig3.csv",
        {k: list(v) + [math.nan] * (width - len(v)) for k, v in columns.items()},
    )
    write_json(out / "fig3.json", meta)
    return png


if __name__ == "__main__":  # pragma: no cover
    print(main())
