"""SI Fig. [Double_quench]: R_i(t) of the double quench and x-y projections of the droplets at
three times (first cavitations, the grown first generation just before the second, final state).

Cavitated droplets are disks of their radius coloured by the protocol segment in which they
cavitated (blue: before the rate switch, orange: after it); droplets held at mesh size are black
dots (enlarged for visibility, as in the SI). Left: dotted lines mark the rate switch and the end
of the quench, thin red lines the times of the three snapshots; the legend says so.
Parameters: preset ``si_double_quench`` (= ``fig5_double_quench``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from elastocav import get_preset
from elastocav.paper_figures._common import pyplot, save_figure, show_progress, write_json
from elastocav.validation import Box, sample_droplets, simulate_droplets

__all__ = ["main"]

_SEED = 5


def main(quick: bool = False, out: Path = Path("figures")) -> Path:
    """Draw the figure into ``out`` (PNG, PDF, JSON); returns the PNG path."""
    plt = pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    params = get_preset("si_double_quench")
    L, h = (120.0, 5.0) if quick else (250.0, 4.0)
    t_switch, t_final = params.rate_changes[0][0], params.t_final
    droplets = sample_droplets(params, L, rng=_SEED)
    times = np.linspace(0, t_final, 80 if quick else 250)
    res = simulate_droplets(
        params,
        Box(length=L, spacing=h),
        droplets,
        t_end=t_final,
        save_times=times,
        progress=show_progress(),
    )
    big = res.final_radii > params.R_cav
    first = np.nanmin(res.cavitation_times) if big.any() else 0.5 * t_switch
    snaps = [float(first + 30.0), float(t_switch - 5.0), float(t_final)]
    gen2 = res.cavitation_times > t_switch
    fig, axes = plt.subplots(
        1,
        4,
        figsize=(13, 3.4),
        constrained_layout=True,
        gridspec_kw={"width_ratios": [1.4, 1, 1, 1]},
    )
    ax = axes[0]
    ax.plot(res.times, res.radii[:, ~big], color="0.75", lw=0.4)
    ax.plot(res.times, res.radii[:, big & ~gen2], color="C0", lw=0.8)
    ax.plot(res.times, res.radii[:, big & gen2], color="C1", lw=0.8)
    for t in (t_switch, t_final):
        ax.axvline(t, color="k", ls=":")
    for t in snaps:
        ax.axvline(t, color="C3", lw=0.6)
    # the legend says what the colours and marker lines mean (empty handles: no extra data)
    ax.plot([], [], color="C0", label=f"cavitated before the rate switch: {(big & ~gen2).sum()}")
    ax.plot([], [], color="C1", label=f"cavitated after the rate switch: {(big & gen2).sum()}")
    ax.plot([], [], color="0.75", label=f"held at mesh size: {(~big).sum()}")
    ax.plot([], [], "k:", label="rate switch; end of quench")
    ax.plot([], [], color="C3", lw=0.6, label="times of the snapshots (right)")
    ax.set(
        xlabel="time $t$ [s]",
        ylabel="droplet radius $R$ [µm]",
        yscale="log",
        title="droplet radii",
        ylim=(None, 40 * np.nanmax(res.radii)),
    )
    ax.legend(fontsize=7, loc="upper left")
    counts = []
    for ax, t in zip(axes[1:], snaps, strict=True):
        i = int(np.argmin(abs(res.times - t)))
        R = res.radii[i]
        cav = R > params.R_cav
        counts.append(int(cav.sum()))
        ax.plot(res.positions[~cav, 0], res.positions[~cav, 1], "k.", ms=1.5)
        for (x, y), r, g in zip(res.positions[cav, :2], R[cav], gen2[cav], strict=True):
            ax.add_patch(plt.Circle((x, y), r, color="C1" if g else "C0", alpha=0.8, lw=0))
        ax.set(
            xlim=(0, L),
            ylim=(0, L),
            aspect="equal",
            title=f"$t$ = {res.times[i]:.0f} s: {int(cav.sum())} cavitated",
            xlabel="$x$ [µm]",
            ylabel="$y$ [µm]",
        )
    png = save_figure(fig, out, "si_double_quench")
    plt.close(fig)
    write_json(
        out / "si_double_quench.json",
        {
            "parameters": params.to_dict(),
            "box_um": L,
            "grid_spacing_um": h,
            "seed": droplets.seed,
            "snapshot_times": snaps,
            "cavitated_at_snapshots": counts,
            "first_generation": int((big & ~gen2).sum()),
            "second_generation": int((big & gen2).sum()),
        },
    )
    return png


if __name__ == "__main__":  # pragma: no cover
    print(main())
