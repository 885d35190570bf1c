"""SI Fig. [Polydispersity]: std/mean of the cavitated radii vs eta/m (A) and alpha (B).

The points are the 3D ensembles of Fig. 4 (same jobs, so a shared output folder reuses its sweep
cache): per seed the polydispersity of the cavitated droplets at t_final, then mean and standard
error over seeds. No experimental data are shipped. The paper's title: polydispersity increases at
higher droplet densities (small eta/m, large alpha).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from elastocav import get_preset
from elastocav.paper_figures import fig4
from elastocav.paper_figures._common import (
    box_for_density,
    mean_and_error,
    pyplot,
    run_simulations,
    save_figure,
    write_csv,
    write_json,
)
from elastocav.theory import solve_density_many

__all__ = ["main"]


def main(quick: bool = False, out: Path = Path("figures")) -> Path:
    """Draw the figure into ``out`` (PNG, PDF, CSV, JSON); returns the PNG path."""
    plt = pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = fig4._settings(quick)
    base_a, base_b = get_preset("fig4a_breakage"), get_preset("fig4b_breakage")
    E = base_a.E
    panels = {
        "A": (base_a, "eta_over_m", np.array(s["eta_over_m_E"]) * E),
        "B": (base_b, "alpha", np.array(s["alpha_factor"]) * fig4._ALPHA_FIG3),
    }
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5), constrained_layout=True)
    meta: dict[str, object] = {"settings": s}
    columns: dict[str, list[float]] = {"panel": [], "x": [], "n_sim": [], "pd": [], "pd_err": []}
    for ax, (label, (base, name, xs)) in zip(axes, panels.items(), strict=True):
        n_th = solve_density_many(base, **{name: xs})
        points = [
            (
                base.replace(**{name: float(x)}),
                box_for_density(nt, s["count"], s["spacing"], *s["box_range"]),
            )
            for x, nt in zip(xs, n_th, strict=True)
        ]
        runs = run_simulations(points, s["seeds"], spacing=s["spacing"], cache_dir=out / "cache")
        pd = [mean_and_error([r["polydispersity"] for r in rs if r["count"] >= 2]) for rs in runs]
        n_sim = [float(np.mean([r["n"] for r in rs])) for rs in runs]
        scale = E if name == "eta_over_m" else 1.0
        ax.errorbar(xs / scale, [a for a, _ in pd], yerr=[b for _, b in pd], fmt="ko-", capsize=3)
        ax.set(
            xscale="log",
            xlabel="η/m [E µm³]" if name == "eta_over_m" else "rate α [s⁻¹ ν⁻¹]",
            ylabel="polydispersity std(R)/⟨R⟩",
            title=label,
            ylim=(0, None),
        )
        meta[label] = {
            "varied": name,
            "x": xs,
            "polydispersity_mean": [a for a, _ in pd],
            "polydispersity_sem": [b for _, b in pd],
            "n_sim": n_sim,
        }
        for x, n, (a, b) in zip(xs, n_sim, pd, strict=True):
            for key, v in zip(columns, ("AB".index(label), x, n, a, b), strict=True):
                columns[key].append(v)
    png = save_figure(fig, out, "si_polydispersity")
    plt.close(fig)
    write_csv(out / "si_polydispersity.csv", columns)
    write_json(out / "si_polydispersity.json", meta)
    return png


if __name__ == "__main__":  # pragma: no cover
    print(main())
