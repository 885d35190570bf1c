"""Fig. 1: pressure P(R) on a growing droplet and its free energy F(R), without a mesh, Neo-Hookean, Breakage.

Panels A-C show P = P_gamma + P_E for no mesh, Neo-Hookean (Eq. [NeoHookean_model]) and Breakage
(Eq. [Breakage_model]) with a horizontal line at the driving strength g; panels D-F show F(R) of
Eq. [Free_energy_noP] with the nucleation barrier (D), the mesh-held minimum (E) and the cavitation
barrier (F). The figure is illustrative, as in the paper: surface tension and g are chosen so that
all features are visible on one axis (values in the JSON written beside the figure).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from elastocav import Parameters, PressureLaw
from elastocav.materials import laplace_pressure
from elastocav.paper_figures._common import save_figure, write_csv, write_json
from elastocav.theory.free_energy import cavitation_barrier, free_energy, stationary_states

__all__ = ["main"]


def _scenes() -> list[tuple[str, Parameters, bool, float, float]]:
    """(label, parameters, with mesh, driving g in Pa, largest radius shown in um) per column.

    Illustrative: gamma such that the Laplace pressure at R = ell/5 is comparable to E; g below
    5E/6 for Neo-Hookean (a held state), between P_inf and P_cav for Breakage (held state + barrier).
    """
    base = Parameters(gamma=0.02 * 186e3 * 0.1, ell=0.1, R_cav=1.0)
    return [
        ("no mesh", base, False, 170e3, 0.02),
        ("Neo-Hookean", base.replace(pressure_law=PressureLaw.NEO_HOOKEAN), True, 120e3, 1.5),
        ("Breakage", base, True, 170e3, 2.2),
    ]


def _zoom(ax, R, F, R_s, F_s, stable) -> None:
    """Inset of ``ax`` around the stationary states (R_s, F_s), marked as in the main panel."""
    lo, hi = 0.85 * min(R_s), 1.1 * max(R_s)
    sel = (R >= lo) & (R <= hi)
    inset = ax.inset_axes([0.2, 0.15, 0.42, 0.33])
    inset.plot(R[sel], F[sel] / 1e3, "k-")
    for r, f, st in zip(R_s, F_s, stable[0], strict=True):
        inset.plot(r, f / 1e3, "o" if st else "x", color="C0", ms=6)
    span = max(F_s) - min(F_s)
    inset.set_ylim((min(F_s) - 1.5 * span) / 1e3, (max(F_s) + 1.5 * span) / 1e3)
    inset.set_xlabel("$R$ [µm]", fontsize=7, labelpad=1)
    inset.set_ylabel("$F$ [$10^3$ Pa µm³]", fontsize=7, labelpad=1)
    inset.tick_params(labelsize=6)


def main(quick: bool = False, out: Path = Path("figures")) -> Path:
    """Draw Fig. 1 into ``out`` (PNG, PDF, CSV of the curves, JSON of the parameters); returns the PNG path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, 3, figsize=(11, 6), sharex="col", constrained_layout=True)
    columns = {}
    meta: dict[str, object] = {}
    for k, (label, params, with_mesh, g, R_max) in enumerate(_scenes()):
        key = label.replace(" ", "_")  # file keys carry no spaces
        meta[f"g_{key}_Pa"] = g
        R = np.geomspace(R_max / 400, R_max, 200 if quick else 2000)
        columns[f"R_{key}_um"] = R
        P = params.material.pressure(R) if with_mesh else laplace_pressure(R, params.gamma)
        F = free_energy(R, g, params, include_elastic=with_mesh)
        ax_p, ax_f = axes[0, k], axes[1, k]
        ax_p.plot(R, P / 1e3, "k-")
        ax_p.axhline(g / 1e3, color="C3", ls="--", label="driving strength $g$")
        ax_p.set(
            title=f"{'ABC'[k]}: {label}",
            ylabel="pressure $P$ [kPa]",
            ylim=(0, 1.6 * g / 1e3),
            xlim=(R[0], R[-1]),
        )
        ax_f.plot(R, F, "k-")
        ax_f.set(
            xlabel="droplet radius $R$ [µm]",
            ylabel="free energy $F$ [Pa µm³]",
            title="DEF"[k],
            xscale="log",
        )
        states = stationary_states(g, params, R_max=R_max) if with_mesh else []
        # without a mesh the only stationary state is the nucleation barrier at 2 gamma / g
        R_s = [s.R for s in states] if with_mesh else [2 * params.gamma / g]
        stable = [s.stable for s in states] if with_mesh else [False]
        F_s = free_energy(np.array(R_s), g, params, include_elastic=with_mesh)
        for r, f, st in zip(R_s, F_s, stable, strict=True):
            style = {"marker": "o" if st else "x", "color": "C0", "ls": "none", "ms": 7}
            ax_p.plot(r, g / 1e3, **style)
            ax_f.plot(r, f, **style)
        # zoom F on its stationary states: the barrier and the held minimum are small against the
        # elastic energy of a large droplet (Neo-Hookean) or the bulk gain after cavitation
        scale = max(abs(F_s).max(), 1e-12)
        F_min = min(F_s.min(), 0.0)
        ax_f.set_ylim(F_min - 1.5 * scale, max(F_s.max(), 0.0) + 1.5 * scale)
        if with_mesh and len(states) >= 3:
            # Breakage: the held minimum and the cavitation barrier lie close together near R_cav
            _zoom(ax_f, R, F, R_s[1:], F_s[1:], [stable[1:]])
        columns[f"P_{key}_Pa"] = P
        columns[f"F_{key}_Pa_um3"] = F
        if with_mesh:
            meta[f"cavitation_barrier_{key}_Pa_um3"] = cavitation_barrier(g, params, R_max=R_max)
            meta[f"stationary_{key}_um"] = [[s.R, s.stable] for s in states]
        meta[f"parameters_{key}"] = params.to_dict()
    axes[0, 0].legend(fontsize=8, loc="lower left")
    axes[0, 1].plot([], [], "o", color="C0", label="stable state (held)")
    axes[0, 1].plot([], [], "x", color="C0", label="unstable state (barrier)")
    axes[0, 1].legend(fontsize=8, loc="upper center")
    png = save_figure(fig, out, "fig1", dpi=110)
    plt.close(fig)
    write_csv(out / "fig1.csv", columns)
    write_json(out / "fig1.json", meta)
    return png


if __name__ == "__main__":  # pragma: no cover
    print(main())
