"""SI Fig. [Supp_nucleation]: droplets nucleating during the quench, Neo-Hookean vs Breakage.

No droplets at t = 0; droplets appear as a Poisson process of rate p_nuc in the whole box (the SI:
0.5 1/s "at each time step"; see docs/paper_discrepancies.md) with R = ell/2. Panels A, B: x-y
projection of the final state over the heat map of the z-averaged dilute concentration c (disks
scaled with R, grey scale = depth z, white rims on droplets above R_cav); C, D: R_i(t) of every
nucleated droplet. The SI states that with Neo-Hookean the new droplets grow to a wide range
of radii while with Breakage most stay at mesh size. The SI prints no box size; we use 40 um.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from elastocav import get_preset
from elastocav.paper_figures._common import pyplot, save_figure, show_progress, write_json
from elastocav.validation import Box, Droplets, SolverConfig, simulate_droplets
from elastocav.validation.nucleation import sample_nucleation

__all__ = ["main"]

BOX, SPACING, SEED = 40.0, 5.0, 7


def main(quick: bool = False, out: Path = Path("figures")) -> Path:
    """Draw the figure into ``out`` (PNG, PDF, JSON with counts, parameters and seeds)."""
    plt = pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rate = 0.1 if quick else 0.5
    config = SolverConfig(error_tolerance=5e-2 if quick else 1e-2)  # etd2 step control
    fig, axes = plt.subplots(2, 2, figsize=(9, 7.5), constrained_layout=True)
    meta: dict[str, object] = {"box_um": BOX, "grid_spacing_um": SPACING, "rate_per_s": rate}
    for k, (label, name) in enumerate(
        (("Neo-Hookean", "si_nucleation_neo_hookean"), ("Breakage", "si_nucleation_breakage"))
    ):
        p = get_preset(name)
        events = sample_nucleation(p, BOX, rate=rate, t_end=p.t_final, rng=SEED)
        none = Droplets(positions=np.zeros((0, 3)), thresholds=np.zeros(0))
        res = simulate_droplets(
            p,
            Box(length=BOX, spacing=SPACING),
            none,
            t_end=p.t_final,
            nucleation=events,
            save_times=np.linspace(0, p.t_final, 81),
            field_times=[p.t_final],
            config=config,
            progress=show_progress(),
        )
        R = res.final_radii
        big = R > p.R_cav
        ax = axes[0, k]
        # the caption's heat map: the dilute concentration c averaged along z at the end
        image = ax.imshow(
            res.fields[-1].mean(axis=2).T,
            origin="lower",
            extent=(0, BOX, 0, BOX),
            cmap="viridis",
            interpolation="nearest",
        )
        fig.colorbar(image, ax=ax, label=r"$\langle c\rangle_z$ [ν⁻¹]", shrink=0.85)
        # grey scale: depth z (dark = near, light = far), disks scaled with R
        depth = res.positions[:, 2] / BOX if len(R) else np.zeros(0)
        shade = [(0.15 + 0.7 * z,) * 3 for z in depth]
        ax.scatter(
            res.positions[:, 0],
            res.positions[:, 1],
            s=8 + 20 * R**2,
            c=shade,
            edgecolors=np.where(big, "w", "none"),
            linewidths=0.8,
        )
        ax.set(
            xlim=(0, BOX),
            ylim=(0, BOX),
            aspect="equal",
            xlabel="$x$ [µm]",
            ylabel="$y$ [µm]",
            title=f"{'AB'[k]}: {label}, {big.sum()} of {len(R)} cavitated",
        )
        ax = axes[1, k]
        ax.plot(res.times, res.radii, "k-", lw=0.4, alpha=0.5)
        ax.set(xlabel="time $t$ [s]", ylabel="droplet radius $R$ [µm]", title=f"{'CD'[k]}: {label}")
        meta[label] = {
            "nucleated": len(R),
            "cavitated": int(big.sum()),
            "grew_past_5_ell": int((R > 5 * p.ell).sum()),
            "median_radius_um": float(np.median(R)) if len(R) else None,
            "conservation_error": res.diagnostics["conservation_error"],
            "nucleation_seed": events.seed,
            "parameters": p.to_dict(),
        }
    png = save_figure(fig, out, "si_nucleation", dpi=100)
    plt.close(fig)
    write_json(out / "si_nucleation.json", meta)
    return png
