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
        ("Breakage", base, True, 170e3, 1.3),
    ]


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
        meta[f"g_{label}_Pa"] = g
        R = np.geomspace(R_max / 400, R_max, 200 if quick else 2000)
        columns[f"R_{label}_um"] = R
        P = params.material.pressure(R) if with_mesh else laplace_pressure(R, params.gamma)
        F = free_energy(R, g, params, include_elastic=with_mesh)
        ax_p, ax_f = axes[0, k], axes[1, k]
        ax_p.plot(R, P / 1e3, "k-")
        ax_p.axhline(g / 1e3, color="C3", ls="--", label="driving g")
        ax_p.set(title=f"{'ABC'[k]}: {label}", ylabel="pressure P [kPa]", ylim=(0, 1.6 * g / 1e3))
        ax_f.plot(R, F, "k-")
        ax_f.set(
            xlabel="droplet radius R [µm]",
            ylabel="free energy F [Pa µm³]",
            title="DEF"[k],
            xscale="log",
        )
        states = stationary_states(g, params, R_max=R_max) if with_mesh else []
        for s in states:
            ax_p.plot(s.R, g / 1e3, "o" if s.stable else "x", color="C0")
        columns[f"P_{label}_Pa"] = P
        columns[f"F_{label}_Pa_um3"] = F
        if with_mesh:
            meta[f"cavitation_barrier_{label}_Pa_um3"] = cavitation_barrier(g, params, R_max=R_max)
            meta[f"stationary_{label}_um"] = [[s.R, s.stable] for s in states]
        meta[f"parameters_{label}"] = params.to_dict()
    axes[0, 0].legend(fontsize=8)
    png = save_figure(fig, out, "fig1", dpi=110)
    plt.close(fig)
    write_csv(out / "fig1.csv", columns)
    write_json(out / "fig1.json", meta)
    return png


if __name__ == "__main__":  # pragma: no cover
    print(main())
