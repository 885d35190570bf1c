"""Fig. 4: density n of cavitated droplets vs the mesh heterogeneity eta/m (A) and the rate alpha (B).

Black symbols: 3D simulations (:mod:`elastocav.validation`, default solver: sphere coupling with
the overlap correction, etd2 integrator, no-flux cube), mean over seeds; the error bar is the larger of the seed-to-seed standard
error and the Poisson error of the pooled count (:func:`~elastocav.paper_figures._common.density_and_error`). Red line: the SI theory
(:func:`elastocav.theory.solve_density_many`). Blue dashed line: the dynamic reduced cell model
(:func:`elastocav.reduced.solve_density_dynamic`, absorber moving with R(t)). Panel A varies eta/m
around the Fig. 2 set (m fixed), panel B alpha around the Fig. 3 set (eta/m = 3e5 E um^3), as in
the caption.

The JSON beside the figure holds every simulated point, its seeds and box, and the ratio
theory/simulation of n per point (the paper: the theory "overestimates n by roughly a factor of 2").
Boxes are sized to hold about ``count`` cavitated droplets at the theory's density (clipped), so
the relative Poisson error per seed is about 1/sqrt(count/2).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from elastocav import get_preset
from elastocav.app.sweep import Job, run_sweep
from elastocav.paper_figures._common import (
    box_for_density,
    density_and_error,
    pyplot,
    run_simulations,
    save_figure,
    show_progress,
    write_csv,
    write_json,
)
from elastocav.theory import solve_density_many

__all__ = ["main"]


def _settings(quick: bool) -> dict:
    if quick:
        return {
            "eta_over_m_E": [1e4, 1e5, 1e6],
            "alpha_factor": [0.25, 1.0, 8.0],
            "seeds": [1, 2],
            "count": 8.0,
            "box_range": (60.0, 115.0),
            "spacing": 5.0,
        }
    return {
        "eta_over_m_E": [1e4, 3e4, 1e5, 3e5, 1e6],
        "alpha_factor": [0.25, 0.5, 1.0, 2.0, 4.0, 8.0],
        "seeds": list(range(1, 9)),
        "count": 30.0,
        "box_range": (80.0, 200.0),
        "spacing": 4.0,
    }


def compute_ensembles(quick: bool, out: Path) -> list[dict]:
    """The 3D ensembles of both panels (cached in ``out/cache``; SI polydispersity reuses them).

    Per panel: ``label``, ``base`` parameters, varied ``name`` and values ``xs``, the theory's
    ``n_theory``, the (parameters, box) ``points`` and per point the ``runs`` (one dict per seed).
    """
    s = _settings(quick)
    base_a, base_b = get_preset("fig4a_breakage"), get_preset("fig4b_breakage")
    E = base_a.E
    panels = {
        "A": (base_a, "eta_over_m", np.array(s["eta_over_m_E"]) * E),
        # panel B varies the rate around its preset's alpha (the paper's Fig. 3 rate)
        "B": (base_b, "alpha", np.array(s["alpha_factor"]) * base_b.alpha),
    }
    out_panels = []
    for label, (base, name, xs) in panels.items():
        n_th = solve_density_many(base, **{name: xs})
        points = [
            (
                base.replace(**{name: float(x)}),
                box_for_density(nt, s["count"], s["spacing"], *s["box_range"]),
            )
            for x, nt in zip(xs, n_th, strict=True)
        ]
        runs = run_simulations(points, s["seeds"], spacing=s["spacing"], cache_dir=out / "cache")
        out_panels.append(
            {
                "label": label,
                "base": base,
                "name": name,
                "xs": xs,
                "E": E,
                "n_theory": n_th,
                "points": points,
                "runs": runs,
            }
        )
    return out_panels


def main(quick: bool = False, out: Path = Path("figures")) -> Path:
    """Draw Fig. 4 into ``out`` (PNG, PDF, CSV of the points, JSON); returns the PNG path."""
    plt = pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = _settings(quick)
    meta: dict[str, object] = {"settings": s}
    columns: dict[str, list[float]] = {
        k: [] for k in ("panel", "x", "n_sim", "n_sim_err", "n_theory", "n_dynamic", "box_um")
    }
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), constrained_layout=True)
    for ax, panel in zip(axes, compute_ensembles(quick, out), strict=True):
        label, base, name, xs = panel["label"], panel["base"], panel["name"], panel["xs"]
        n_th, points, runs, E = panel["n_theory"], panel["points"], panel["runs"], panel["E"]
        dyn_jobs = [Job("elastocav.reduced.tasks:density_dynamic", p) for p, _ in points]
        dyn = run_sweep(dyn_jobs, cache_dir=out / "cache", max_workers=2, progress=show_progress())
        n_dyn = np.array([o.result["n"] if o.ok else np.nan for o in dyn])
        stats = [density_and_error(rs) for rs in runs]
        n_sim = np.array([m for m, _, _ in stats])
        n_sem = np.array([e for _, e, _ in stats])
        n_err = np.array([b for _, _, b in stats])
        x_line = np.geomspace(xs[0] / 1.5, xs[-1] * 1.5, 40 if quick else 120)
        scale = E if name == "eta_over_m" else 1.0
        ax.plot(
            x_line / scale, solve_density_many(base, **{name: x_line}), "C3-", label="SI theory"
        )
        ax.plot(xs / scale, n_dyn, "C0s--", mfc="none", label="reduced cell model (dynamic)")
        ax.errorbar(
            xs / scale,
            n_sim,
            yerr=n_err,
            fmt="ko",
            capsize=3,
            label="3D simulation (statistical error)",
        )
        symbol = r"$\eta/m$" if name == "eta_over_m" else r"$\alpha$"
        ax.set(
            xscale="log",
            yscale="log",
            ylabel="density $n$ of cavitated droplets [µm⁻³]",
            xlabel=r"mesh heterogeneity $\eta/m$ [$E$ µm³]"
            if name == "eta_over_m"
            else r"rate $\alpha$ [s⁻¹ ν⁻¹]",
            title=f"{label}: $n$ vs {symbol}",
        )
        meta[label] = {
            "varied": name,
            "x": xs,
            "n_theory": n_th,
            "n_dynamic": n_dyn,
            "n_sim_mean": n_sim,
            "n_sim_sem": n_sem,
            "n_sim_error_bar": n_err,
            "ratio_theory_over_sim": n_th / n_sim,
            "ratio_dynamic_over_sim": n_dyn / n_sim,
            "boxes_um": [L for _, L in points],
            "counts_per_seed": [[r["count"] for r in rs] for rs in runs],
            "conservation_error_max": max(r["conservation_error"] for rs in runs for r in rs),
            "base_parameters": base.to_dict(),
        }
        for x, a, b, c, d, (_, L) in zip(xs, n_sim, n_err, n_th, n_dyn, points, strict=True):
            for key, v in zip(columns, ("AB".index(label), x, a, b, c, d, L), strict=True):
                columns[key].append(v)
    axes[0].legend(fontsize=8)
    # the solver settings the runs report (each run records its SolverConfig)
    meta["solver_config"] = panel["runs"][0][0]["config"]
    meta["solver"] = (
        f"{meta['solver_config']['integrator']} integrator, "
        f"{meta['solver_config']['coupling']} coupling"
    )
    ratios = np.concatenate([meta[k]["ratio_theory_over_sim"] for k in "AB"])
    meta["ratio_theory_over_sim_median"] = float(np.nanmedian(ratios))
    png = save_figure(fig, out, "fig4")
    plt.close(fig)
    write_csv(out / "fig4.csv", columns)
    write_json(out / "fig4.json", meta)
    return png


if __name__ == "__main__":  # pragma: no cover
    print(main())
