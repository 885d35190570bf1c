"""SI Fig. [Polydispersity]: std/mean of the cavitated radii vs eta/m (A) and alpha (B).

The points are the 3D ensembles of Fig. 4 (same jobs, so a shared output folder reuses its sweep
cache): per seed the polydispersity of the cavitated droplets at t_final, then mean and standard
error over seeds. No experimental data are shipped. The paper's title: polydispersity increases at
higher droplet densities (small eta/m, large alpha).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from elastocav.paper_figures import fig4
from elastocav.paper_figures._common import (
    mean_and_error,
    pyplot,
    save_figure,
    write_csv,
    write_json,
)

__all__ = ["main"]


def main(quick: bool = False, out: Path = Path("figures")) -> Path:
    """Draw the figure into ``out`` (PNG, PDF, CSV, JSON); returns the PNG path."""
    plt = pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = fig4._settings(quick)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5), constrained_layout=True)
    meta: dict[str, object] = {"settings": s}
    columns: dict[str, list[float]] = {"panel": [], "x": [], "n_sim": [], "pd": [], "pd_err": []}
    for ax, panel in zip(axes, fig4.compute_ensembles(quick, out), strict=True):
        label, name, xs, runs, E = (
            panel["label"],
            panel["name"],
            panel["xs"],
            panel["runs"],
            panel["E"],
        )
        pd = [mean_and_error([r["polydispersity"] for r in rs if r["count"] >= 2]) for rs in runs]
        n_sim = [float(np.mean([r["n"] for r in rs])) for rs in runs]
        scale = E if name == "eta_over_m" else 1.0
        ax.errorbar(xs / scale, [a for a, _ in pd], yerr=[b for _, b in pd], fmt="ko-", capsize=3)
        ax.set(
            xscale="log",
            xlabel=r"mesh heterogeneity $\eta/m$ [$E$ µm³]"
            if name == "eta_over_m"
            else r"rate $\alpha$ [s⁻¹ ν⁻¹]",
            ylabel=r"polydispersity std$(R)/\langle R\rangle$",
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
