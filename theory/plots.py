"""Plot of the SI theory's prediction for one parameter set (the README's main job)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from elastocav.geometry import cell_radius
from elastocav.kinetics import equilibrium_concentration
from elastocav.parameters import Parameters
from elastocav.storage import savefig_atomic
from elastocav.theory.density import predict_density, solve_density_many, steady_profile

__all__ = ["plot_density_prediction"]


def plot_density_prediction(params: Parameters, path: str | os.PathLike) -> Path:
    """Save a two-panel figure: the depletion profile at t_bar with the cavitation window, and n(alpha).

    Left: c(r, t_bar) of SI Eq. [phi_of_r] in the cell and the concentrations above which droplets
    with the lowest threshold (P_cav^min) and the n-th lowest (P_cav^min + eta n/m) cavitate.
    Right: n as a function of alpha (other parameters fixed) with this parameter set marked.
    The file is written atomically (temporary file, then rename).
    """
    import matplotlib  # lazy: matplotlib takes a while to import and only plots need it

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pred = predict_density(params)
    L = float(cell_radius(pred.n))
    r = np.linspace(params.R_cav, L, 300)
    c = steady_profile(r, pred.t_bar, pred.n, params)
    c_sat = params.c0 - params.alpha * pred.t_bar
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    ax1.plot(r, c, "k-", label=r"steady depletion profile $c(r,\bar t)$")
    ax1.axhline(
        equilibrium_concentration(params.P_cav_min, c_sat, params.c_in_kT),
        color="C3",
        ls="--",
        label=r"$c_\mathrm{eq}(P_\mathrm{cav}^\mathrm{min})$",
    )
    ax1.axhline(
        equilibrium_concentration(
            params.P_cav_min + params.eta_over_m * pred.n, c_sat, params.c_in_kT
        ),
        color="C0",
        ls=":",
        label=r"$c_\mathrm{eq}(P_\mathrm{cav}^\mathrm{min}+\eta n/m)=c_0$",
    )
    ax1.set(
        xlabel=r"distance from cavitated droplet $r$ [µm]",
        ylabel=r"concentration $c$ [$\nu^{-1}$]",
        title=f"cell of radius L = {L:.1f} µm at t̄ = {pred.t_bar:.0f} s",
    )
    ax1.legend(fontsize=8)
    alphas = np.geomspace(params.alpha / 30, params.alpha * 30, 60)
    ax2.loglog(alphas, solve_density_many(params, alpha=alphas), "C3-", label="SI theory")
    ax2.loglog([params.alpha], [pred.n], "ko", label=f"n = {pred.n:.3g} µm$^{{-3}}$")
    ax2.set(
        xlabel=r"rate $\alpha$ [s$^{-1}\nu^{-1}$]",
        ylabel=r"density $n$ [µm$^{-3}$]",
        title=rf"$R_\mathrm{{final}}$ = {pred.R_final:.2f} µm",
    )
    ax2.legend(fontsize=8)
    try:
        return savefig_atomic(fig, path, dpi=120)
    finally:
        plt.close(fig)
