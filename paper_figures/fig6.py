"""Fig. 6: density n vs Young's modulus E with pressures scaling with E (A), and the nucleation
density m(E) that would reproduce a linear n(E) (B).

A: red line, the SI theory (:func:`elastocav.theory.solve_density_many`) for
``get_preset("fig6_breakage").with_stiffness(E)`` (P_cav^min, P_inf and eta scale with E, m fixed);
black symbols, 3D simulations (mean over seeds; error bar: the larger of the standard error and the
pooled Poisson error); blue dashed, the target n(E), labelled "illustrative" unless measured
data are given.

B: for each E, m(E) solves n_theory(m; E) = n_target(E) by :func:`scipy.optimize.brentq` on log m
with the threshold width eta(E) = eta_over_m m of the scaled Fig. 6 set held (eta = 18.75 E), i.e.
m and eta/m = eta(E)/m vary together. The capped threshold distribution of the package is used, so
n <= m; the bracket is [n_target, 10 um^-3]; where even m = 10 um^-3 gives less than the target
(depletion caps n for a given alpha and E), m(E) is NaN and the JSON says so. In full mode the
inset checks the solution with 3D runs at m(E).

Target n(E): the package does not ship Style et al.'s data. ``experiment`` is a CSV with the columns
``E_Pa,n_per_um3`` (header line, comma separated); a straight line fitted to it is the target. By
default the target is the illustrative line n = n0 E/E0 through the theory at E0 = 186 kPa
(n0 = solve_density(fig6_breakage)), recorded as such in the JSON.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from elastocav import get_preset
from elastocav.paper_figures._common import (
    box_for_density,
    density_and_error,
    plain_log_ticks,
    pyplot,
    run_simulations,
    save_figure,
    write_csv,
    write_json,
)
from elastocav.theory import solve_density, solve_density_many

__all__ = ["main", "solve_nucleation_density"]

_M_MAX = 10.0


def solve_nucleation_density(params, n_target: float) -> float:
    """m (1/um^3) at which the theory gives ``n_target`` with eta = params.eta held; NaN if none."""
    eta = params.eta

    def f(log_m: float) -> float:
        m = math.exp(log_m)
        return math.log(solve_density(params.replace(m=m, eta_over_m=eta / m)) / n_target)

    lo, hi = math.log(n_target * (1 + 1e-9)), math.log(_M_MAX)
    if f(hi) < 0:
        return math.nan
    if f(lo) >= 0:
        return n_target
    return math.exp(brentq(f, lo, hi, xtol=1e-10, rtol=1e-10))


def read_experiment(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(E in Pa, n in 1/um^3) of a CSV with the columns ``E_Pa,n_per_um3``; ValueError if unusable.

    Needs at least two rows (the target is a straight line fitted to them), finite values, E > 0
    and n >= 0.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"experiment file {str(path)!r} does not exist (allowed: a CSV file)")
    try:
        data = np.genfromtxt(path, delimiter=",", names=True, invalid_raise=True)
        E = np.atleast_1d(np.asarray(data["E_Pa"], float))
        n = np.atleast_1d(np.asarray(data["n_per_um3"], float))
    except (ValueError, TypeError, KeyError, IndexError, UnicodeDecodeError) as err:
        raise ValueError(
            f"experiment file {str(path)!r}: not a CSV with the columns E_Pa,n_per_um3 ({err})"
        ) from None
    if len(E) < 2 or not (np.all(np.isfinite(E)) and np.all(np.isfinite(n))):
        raise ValueError(
            f"experiment file {str(path)!r}: allowed are at least two rows of finite numbers "
            "E_Pa,n_per_um3"
        )
    if np.any(E <= 0) or np.any(n < 0):
        raise ValueError(f"experiment file {str(path)!r}: allowed are E_Pa > 0 and n_per_um3 >= 0")
    return E, n


def _target(experiment: Path | None, n0: float, E0: float):
    """(callable n_target(E), description, data points or None)."""
    if experiment is None:
        return (
            lambda E: n0 * np.asarray(E) / E0,
            f"illustrative line n = n0 E/E0, n0 = {n0:.4g} um^-3 (theory at E0 = {E0:.0f} Pa)",
            None,
        )
    E, n = read_experiment(experiment)
    slope, offset = np.polyfit(E, n, 1)
    return (
        lambda x: slope * np.asarray(x) + offset,
        f"line fitted to {experiment}: n = {slope:.4g} E + {offset:.4g}",
        (E, n),
    )


def main(quick: bool = False, out: Path = Path("figures"), experiment: Path | None = None) -> Path:
    """Draw Fig. 6 into ``out`` (PNG, PDF, CSV, JSON); returns the PNG path.

    Args:
        quick: small ensembles, no 3D check of panel B.
        out: output folder.
        experiment: CSV with columns ``E_Pa,n_per_um3`` for the target n(E) (default: illustrative).
    """
    plt = pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    base = get_preset("fig6_breakage")
    E_sim = (
        np.array([60e3, 186e3, 500e3]) if quick else np.array([60e3, 100e3, 186e3, 300e3, 500e3])
    )
    seeds = [1, 2] if quick else list(range(1, 7))
    spacing, count, box_range = (5.0, 10.0, (60.0, 120.0)) if quick else (4.0, 30.0, (80.0, 200.0))
    E_line = np.geomspace(40e3, 700e3, 30 if quick else 80)
    scaled = [base.with_stiffness(float(E)) for E in E_line]
    n_line = solve_density_many(
        base,
        P_cav_min=[p.P_cav_min for p in scaled],
        P_inf=[p.P_inf for p in scaled],
        eta_over_m=[p.eta_over_m for p in scaled],
    )
    target, target_text, data = _target(experiment, solve_density(base), base.E)
    points = []
    for E in E_sim:
        p = base.with_stiffness(float(E))
        points.append((p, box_for_density(solve_density(p), count, spacing, *box_range)))
    runs = run_simulations(points, seeds, spacing=spacing, cache_dir=out / "cache")
    stats = [density_and_error(rs) for rs in runs]
    n_sim = np.array([m for m, _, _ in stats])
    n_sem = np.array([e for _, e, _ in stats])
    n_err = np.array([b for _, _, b in stats])
    E_inv = np.geomspace(40e3, 700e3, 12 if quick else 30)
    m_inv = np.array(
        [solve_nucleation_density(base.with_stiffness(float(E)), float(target(E))) for E in E_inv]
    )
    fig, (ax, ax_m) = plt.subplots(1, 2, figsize=(9, 3.8), constrained_layout=True)
    target_label = (
        "illustrative target $n \\propto E$ (not measured)"
        if data is None
        else "target: line fitted to the experiment"
    )
    ax.plot(E_line / 1e3, n_line, "C3-", label="SI theory, pressures $\\propto E$")
    ax.errorbar(
        E_sim / 1e3,
        n_sim,
        yerr=n_err,
        fmt="ko",
        capsize=3,
        label="3D simulation (statistical error)",
    )
    ax.plot(E_line / 1e3, target(E_line), "C0--", label=target_label)
    if data is not None:
        ax.plot(data[0] / 1e3, data[1], "C0o", label="experiment")
    ax.set(
        xlabel="Young's modulus $E$ [kPa]",
        ylabel="density $n$ of cavitated droplets [µm⁻³]",
        xscale="log",
        yscale="log",
        title="A: $n$ vs $E$",
    )
    # headroom above the curves (log axis) for the legend
    low, high = ax.get_ylim()
    ax.set_ylim(low, high * (high / low) ** 0.45)
    ax.legend(fontsize=8, loc="upper left")
    ax_m.plot(E_inv / 1e3, m_inv, "C3o-", label="$m(E)$ with SI theory $n$ = target $n$")
    ax_m.axhline(base.m, color="0.5", ls=":", label="$m$ of Fig. 2")
    ax_m.set(
        xlabel="Young's modulus $E$ [kPa]",
        ylabel="nucleation density $m$ [µm⁻³]",
        xscale="log",
        yscale="log",
        title="B: inverse problem",
    )
    ax_m.legend(fontsize=8, loc="lower right")
    meta: dict[str, object] = {
        "target": target_text,
        "E_sim_Pa": E_sim,
        "n_sim_mean": n_sim,
        "n_sim_sem": n_sem,
        "n_sim_error_bar": n_err,
        "n_theory_at_E_sim": [solve_density(p) for p, _ in points],
        "boxes_um": [L for _, L in points],
        "seeds": seeds,
        "E_inverse_Pa": E_inv,
        "m_inverse_per_um3": m_inv,
        "n_target_at_E_inverse": target(E_inv),
        "unreachable_E_Pa": E_inv[~np.isfinite(m_inv)],
        "eta_held": "eta = eta_over_m * m of fig6_breakage.with_stiffness(E), i.e. 18.75 E (Pa)",
        "base_parameters": base.to_dict(),
    }
    if not quick:
        ok = np.isfinite(m_inv)
        pick = np.flatnonzero(ok)[:: max(1, ok.sum() // 3)][:3]
        check_points = []
        for i in pick:
            p = base.with_stiffness(float(E_inv[i]))
            p = p.replace(m=float(m_inv[i]), eta_over_m=p.eta / float(m_inv[i]))
            check_points.append((p, box_for_density(target(E_inv[i]), 20, 4.0, 60.0, 160.0)))
        check = run_simulations(check_points, [1, 2, 3], spacing=4.0, cache_dir=out / "cache")
        n_check = [density_and_error(rs) for rs in check]
        # upper left is empty: m(E) rises from the lower left; n in 1e-5 um^-3 (no offset text)
        inset = ax_m.inset_axes([0.12, 0.56, 0.34, 0.33])
        inset.plot(E_inv / 1e3, target(E_inv) / 1e-5, "C0--")
        inset.errorbar(
            E_inv[pick] / 1e3,
            [a / 1e-5 for a, _, _ in n_check],
            yerr=[b / 1e-5 for _, _, b in n_check],
            fmt="ko",
            ms=4,
        )
        inset.set_xlabel("$E$ [kPa]", fontsize=7, labelpad=1)
        inset.set_ylabel("$n$ [$10^{-5}$ µm⁻³]", fontsize=7, labelpad=1)
        inset.set_title("3D $n$ at $m(E)$ vs target", fontsize=7)
        inset.tick_params(labelsize=6)
        meta["check_3d"] = {
            "E_Pa": E_inv[pick],
            "n_sim": [a for a, _, _ in n_check],
            "n_sim_error_bar": [b for _, _, b in n_check],
        }
    for a in (ax, ax_m):
        plain_log_ticks(a.xaxis, [50, 100, 200, 500])
    png = save_figure(fig, out, "fig6")
    plt.close(fig)
    write_csv(
        out / "fig6.csv",
        {"E_Pa": E_inv, "m_per_um3": m_inv, "n_target": target(E_inv)},
    )
    write_json(out / "fig6.json", meta)
    return png


if __name__ == "__main__":  # pragma: no cover
    print(main())
