"""Fig. 2: Neo-Hookean (A, C) vs Breakage (B, D) under the linear quench.

A, B: 2D projections of one 3D run at two times: the heat map is the dilute concentration c
averaged along z, droplets are disks of their radius (small droplets as dots) whose colour
saturation encodes the depth z. C, D: R_i(t) of all droplets, with the growth law of
Eq. [Droplet_long_term_growth] (:func:`elastocav.theory.growth_law_volume`, red dashed) at the
density n the run produced and from the theory's first cavitation time, and the end of the quench
t_final = delta_c/alpha (dotted). Parameters: presets ``fig2_neo_hookean`` and ``fig2_breakage``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from elastocav import get_preset
from elastocav.geometry import sphere_radius
from elastocav.paper_figures._common import (
    pyplot,
    save_figure,
    show_progress,
    write_csv,
    write_json,
)
from elastocav.theory import first_cavitation_time, growth_law_volume, predict_density
from elastocav.validation import Box, sample_droplets, simulate_droplets
from elastocav.validation.analysis import DropletStatistics

__all__ = ["main"]

_SEED = 3


def _growth_law_radius(t, n, params) -> np.ndarray:
    """Growth-law radius at density n from the law's first cavitation (NaN before it); for
    Neo-Hookean all droplets pass 5E/6 together (:mod:`elastocav.theory.neo_hookean`)."""
    t_cav = first_cavitation_time(params)
    V = growth_law_volume(t, n, params, t_cav=t_cav)
    return np.where(np.asarray(t) >= t_cav, sphere_radius(V), np.nan)


def main(quick: bool = False, out: Path = Path("figures")) -> Path:
    """Draw Fig. 2 into ``out`` (PNG, PDF, CSV of R_i(t), JSON); returns the PNG path."""
    plt = pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    L, h = (120.0, 5.0) if quick else (200.0, 4.0)
    models = {"NH": get_preset("fig2_neo_hookean"), "BR": get_preset("fig2_breakage")}
    meta: dict[str, object] = {"box_um": L, "grid_spacing_um": h, "seed": _SEED}
    columns: dict[str, list[float]] = {}
    fig = plt.figure(figsize=(10, 8), constrained_layout=True)
    grid = fig.add_gridspec(3, 4, height_ratios=[1, 1, 1.1])
    for col, (model, params) in enumerate(models.items()):
        t_final = params.t_final
        snap_times = [round(0.15 * t_final), t_final]
        droplets = sample_droplets(params, L, rng=_SEED)
        res = simulate_droplets(
            params,
            Box(length=L, spacing=h),
            droplets,
            t_end=t_final * 1.15,
            save_times=np.linspace(0, 1.15 * t_final, 70 if quick else 200),
            field_times=snap_times,
            progress=show_progress(),
        )
        stats = DropletStatistics(params.R_cav, L**3).compute(res.final_radii)
        i_final = int(np.argmin(abs(res.times - t_final)))
        big_final = res.radii[i_final] > params.R_cav
        R_law_final = float(_growth_law_radius(t_final, stats.density, params))
        for k, (tf, field) in enumerate(zip(res.field_times, res.fields, strict=True)):
            ax = fig.add_subplot(grid[k, 2 * col : 2 * col + 2])
            proj = field.mean(axis=2)
            im = ax.imshow(
                proj.T, origin="lower", extent=(0, L, 0, L), cmap="viridis", interpolation="nearest"
            )
            i_t = int(np.argmin(abs(res.times - tf)))
            R = res.radii[i_t]
            depth = res.positions[:, 2] / L
            for (x, y), r, z in zip(res.positions[:, :2], R, depth, strict=True):
                big = r > params.R_cav
                ax.add_patch(
                    plt.Circle(
                        (x, y),
                        r if big else 0.6,
                        color=(1.0, 1.0 - 0.8 * (1 - z), 1.0 - 0.8 * (1 - z)) if big else "k",
                        alpha=0.9 if big else 0.5,
                        lw=0,
                    )
                )
            ax.set(
                title=f"{'AB'[col]}: {model}, t = {tf:.0f} s",
                xlabel="$x$ [µm]",
                ylabel="$y$ [µm]",
                xlim=(0, L),
                ylim=(0, L),
            )
            fig.colorbar(im, ax=ax, label=r"$\langle c\rangle_z$ [ν⁻¹]", shrink=0.8)
        ax = fig.add_subplot(grid[2, 2 * col : 2 * col + 2])
        ax.plot(res.times, res.radii, color="0.3", lw=0.5)
        ax.plot(
            res.times,
            _growth_law_radius(res.times, stats.density, params),
            "C3--",
            lw=2,
            label="growth law at simulated $n$",
        )
        ax.axvline(t_final, color="k", ls=":", label=r"$t_\mathrm{final} = \Delta c/\alpha$")
        ax.set(
            xlabel="time $t$ [s]",
            ylabel="droplet radius $R$ [µm]",
            yscale="log",
            title=f"{'CD'[col]}: {model}",
        )
        # NH: below the grown droplets; BR: in the gap between the held and the grown droplets
        # headroom above the largest droplets (log axis) keeps the legend off the curves
        ax.set_ylim(top=6 * np.nanmax(res.radii))
        ax.legend(fontsize=8, loc="upper left")
        columns["t_s"] = list(res.times)
        for j in np.flatnonzero(res.final_radii > params.R_cav):
            columns[f"{model}_R{j}_um"] = list(res.radii[:, j])
        meta[model] = {
            "parameters": params.to_dict(),
            "nucleated": len(droplets),
            "cavitated": stats.count,
            "n_sim": stats.density,
            "R_mean_at_t_final": float(res.radii[i_final][big_final].mean()),
            "R_std_at_t_final": float(res.radii[i_final][big_final].std()),
            "R_growth_law_at_t_final": R_law_final,
            "R_max_small": float(res.radii[i_final][~big_final].max(initial=0.0)),
            "snapshot_times": list(res.field_times),
            "conservation_error": res.diagnostics["conservation_error"],
            "wall_time_s": res.diagnostics["wall_time"],
        }
        if model == "NH":
            meta[model]["R_theory_n_equals_m"] = predict_density(params).R_final
    png = save_figure(fig, out, "fig2", dpi=80)
    plt.close(fig)
    write_csv(out / "fig2.csv", columns)
    write_json(out / "fig2.json", meta)
    return png


if __name__ == "__main__":  # pragma: no cover
    print(main())
