"""Fig. 5: the double quench (alpha = 7.77e-6 until 960 s, then 3.11e-5; E = 80 kPa) gives a
bidisperse emulsion.

A: R_i(t) of one 3D run (cavitated droplets coloured by the protocol segment in which they
cavitated, droplets held at mesh size in grey), with the rate switch and t_final dotted; the
generations predicted by the reduced cell model (:func:`elastocav.reduced.solve_generations`) are
marked by their onset times (triangles) and final radii (diamonds at t_final).
B: the size distribution of the cavitated droplets at t_final
(:class:`~elastocav.validation.analysis.RadiusHistogram`) with the reduced model's final radii.
Parameters: preset ``fig5_double_quench``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from elastocav import get_preset
from elastocav.paper_figures._common import (
    pyplot,
    save_figure,
    show_progress,
    write_csv,
    write_json,
)
from elastocav.reduced import solve_generations
from elastocav.validation import Box, sample_droplets, simulate_droplets
from elastocav.validation.analysis import RadiusHistogram

__all__ = ["draw_quench", "main"]

_SEED = 5


def draw_quench(preset: str, name: str, quick: bool, out: Path, seed: int = _SEED) -> Path:
    """R_i(t) and the radius distribution of a multi-rate protocol (Fig. 5, SI triple quench)."""
    plt = pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    params = get_preset(preset)
    L, h = (150.0, 5.0) if quick else (250.0, 4.0)
    t_final = params.t_final
    switches = [t for t, _ in params.rate_changes]
    droplets = sample_droplets(params, L, rng=seed)
    res = simulate_droplets(
        params,
        Box(length=L, spacing=h),
        droplets,
        t_end=t_final,
        save_times=np.linspace(0, t_final, 80 if quick else 250),
        progress=show_progress(),
    )
    gen = solve_generations(params)
    big = res.final_radii > params.R_cav
    edges = np.concatenate([[0.0], switches, [np.inf]])
    segment = np.searchsorted(edges, res.cavitation_times, side="right") - 1
    fig, (ax, ax_h) = plt.subplots(
        1, 2, figsize=(10, 4), constrained_layout=True, gridspec_kw={"width_ratios": [1.6, 1]}
    )
    ax.plot(res.times, res.radii[:, ~big], color="0.75", lw=0.4)
    ax.plot([], [], color="0.75", label=f"held at mesh size: {(~big).sum()}")
    rates = [params.alpha] + [a for _, a in params.rate_changes]
    for k in range(len(edges) - 1):
        sel = big & (segment == k)
        if sel.any():
            ax.plot(res.times, res.radii[:, sel], color=f"C{k}", lw=0.8)
            ax.plot(
                [],
                [],
                color=f"C{k}",
                label=rf"cavitated at rate {k + 1} ($\alpha$ = {rates[k]:.3g} s⁻¹ ν⁻¹): {sel.sum()}",
            )
    for t in [*switches, t_final]:
        ax.axvline(t, color="k", ls=":", lw=1)
    ax.plot([], [], "k:", lw=1, label=r"rate switch; end of quench $t_\mathrm{final}$")
    for g in range(gen.n_generations):
        k = int(gen.segments[g])
        ax.plot(gen.onset_times[g], params.R_cav, "v", color=f"C{k}", ms=8, mec="k")
        ax.plot(t_final, gen.final_radii[g], "D", color=f"C{k}", ms=8, mec="k")
    ax.plot([], [], "kv", label="reduced model: onset")
    ax.plot([], [], "kD", label="reduced model: final R")
    # headroom above the largest droplets (log axis) keeps the legend off the curves
    ax.set(
        xlabel="time $t$ [s]",
        ylabel="droplet radius $R$ [µm]",
        yscale="log",
        title="A: droplet radii",
        ylim=(None, 12 * np.nanmax(res.radii)),
    )
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    R_big = res.final_radii[big]
    r_hi = 1.2 * max(R_big.max(initial=1.0), gen.final_radii.max(initial=1.0))
    hist = RadiusHistogram(12 if quick else 25, (params.R_cav, r_hi)).compute(R_big)
    ax_h.bar(
        hist.bin_centers,
        hist.counts,
        width=np.diff(hist.bin_edges),
        color="0.4",
        label="3D simulation",
    )
    for g in range(gen.n_generations):
        k = int(gen.segments[g])
        ax_h.axvline(
            gen.final_radii[g],
            ymax=0.6,  # below the legend
            color=f"C{k}",
            ls="--",
            label=f"reduced model, rate {k + 1}: final $R$",
        )
    ax_h.set(
        xlabel=r"radius $R$ at $t_\mathrm{final}$ [µm]",
        ylabel="count of cavitated droplets",
        title="B: size distribution",
        ylim=(0, 1.7 * max(hist.counts.max(initial=1), 1)),
    )
    ax_h.legend(fontsize=7, loc="upper left")
    png = save_figure(fig, out, name)
    plt.close(fig)
    write_csv(out / f"{name}.csv", {"R_center_um": hist.bin_centers, "count": hist.counts})
    by_segment = {}
    for k in range(len(edges) - 1):
        sel = big & (segment == k)
        by_segment[str(k)] = {
            "count": int(sel.sum()),
            "density": float(sel.sum() / L**3),
            "R_mean": float(res.final_radii[sel].mean()) if sel.any() else None,
            "R_std": float(res.final_radii[sel].std()) if sel.any() else None,
        }
    write_json(
        out / f"{name}.json",
        {
            "parameters": params.to_dict(),
            "box_um": L,
            "grid_spacing_um": h,
            "seed": droplets.seed,
            "nucleated": len(droplets),
            "simulation_by_segment": by_segment,
            "reduced_generations": {
                "segments": gen.segments,
                "densities": gen.densities,
                "onset_times": gen.onset_times,
                "final_radii": gen.final_radii,
            },
            "conservation_error": res.diagnostics["conservation_error"],
        },
    )
    return png


def main(quick: bool = False, out: Path = Path("figures")) -> Path:
    """Draw Fig. 5 into ``out`` (PNG, PDF, CSV of the histogram, JSON); returns the PNG path."""
    return draw_quench("fig5_double_quench", "fig5", quick, out)


if __name__ == "__main__":  # pragma: no cover
    print(main())
