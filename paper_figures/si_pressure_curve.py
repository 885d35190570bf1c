"""SI Fig. [Supp_pressure_curve]: the Breakage pressure law with the range of cavitation pressures.

P(R) of Eq. [Breakage_model] for P_cav = P_cav_min, with the band of thresholds P_cav in
[P_cav_min, P_cav_min + eta_window] shaded; the figure marks ell, R_cav, P_cav and P_inf. The
band shows the lowest 5 % of the uniform threshold distribution (eta itself is 19 E for Fig. 2).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from elastocav import Parameters
from elastocav.materials.breakage import breakage_pressure
from elastocav.paper_figures._common import save_figure, write_csv, write_json

__all__ = ["main"]


def main(quick: bool = False, out: Path = Path("figures")) -> Path:
    """Draw the figure into ``out`` (PNG, PDF, CSV, JSON); returns the PNG path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = Parameters()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    R = np.linspace(0, 2 * p.R_cav, 200 if quick else 2000)
    window = 0.05 * p.eta
    low = breakage_pressure(R, p.ell, p.R_cav, p.P_cav_min, p.P_inf)
    high = breakage_pressure(R, p.ell, p.R_cav, p.P_cav_min + window, p.P_inf)
    fig, ax = plt.subplots(figsize=(5, 3.5), constrained_layout=True)
    ax.fill_between(
        R, low / p.E, high / p.E, color="C0", alpha=0.3, label="range of $P_\\mathrm{cav}$"
    )
    ax.plot(R, low / p.E, "k-", label="$P_\\mathrm{cav}=P_\\mathrm{cav}^\\mathrm{min}$")
    ax.axvline(p.ell, color="0.5", ls=":")
    ax.axvline(p.R_cav, color="0.5", ls=":")
    ax.axhline(p.P_inf / p.E, color="C3", ls="--", label="$P_\\infty$")
    top = 1.1 * (p.P_cav_min + window) / p.E
    ax.set(xlabel="droplet radius $R$ [µm]", ylabel="scaled pressure $P/E$", ylim=(0, top))
    # the marks sit at the top, where neither the curve nor the band reaches (at R = ell, P = 0)
    ax.text(p.ell, 0.93 * top, r" mesh size $\ell$", color="0.2", fontsize=9, va="center")
    ax.text(p.R_cav, 0.93 * top, r" $R_\mathrm{cav}$", color="0.2", fontsize=9, va="center")
    ax.legend(fontsize=8, loc="lower right")
    png = save_figure(fig, out, "si_pressure_curve", dpi=110)
    plt.close(fig)
    write_csv(out / "si_pressure_curve.csv", {"R_um": R, "P_low_Pa": low, "P_high_Pa": high})
    write_json(out / "si_pressure_curve.json", {"parameters": p.to_dict(), "window_Pa": window})
    return png
