"""Fit the absorber model's one constant on the FIT points of a 3D ensemble; errors on the TEST points.

The absorbed fraction phi of Eq. [A2] (:data:`elastocav.theory.absorber.ABSORBED_FRACTION`) is the
least-squares value of log(n_model / n_3D) over the fit points, each weighted by its 3D standard
error (Poisson 1/sqrt(N) or the seed scatter, whichever is larger): the test points never enter.
Prints the per-point table (fit and test separately) of the SI theory and the absorber model
against 3D, for n and the mean radius R, and draws the predicted-vs-3D plot.

Input: either the shipped ensemble (``elastocav/data/reference_ensemble.json``, format of
``bench/reference_ensemble.py``) or a JSON-lines file of single 3D runs on the ensemble's design
points (``--runs``, one object per run with id, split, count, n, R_mean, box; several seeds per
point are pooled) together with the design file (``--design``).

``--closure free_growth`` evaluates the free-growth absorber of Eq. [A2g] instead (model
``"free_growth"``, no constant to fit) and, as a check of its form, fits a scale kappa of its grown
volume on the same fit points (V_abs = V_cav + kappa (V_free - V_cav); Eq. [A2g] is kappa = 1).

Run::

    python bench/absorber_fit.py --ensemble elastocav/data/reference_ensemble.json --plot docs/figures/beyond_si_theory.png
    python bench/absorber_fit.py --runs runs.jsonl --design reference_ensemble_design.json
    python bench/absorber_fit.py --ensemble elastocav/data/reference_ensemble.json --closure free_growth
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

import elastocav
from elastocav.geometry import sphere_radius, sphere_volume
from elastocav.parameters import Parameters
from elastocav.reduced import solve_density_dynamic
from elastocav.storage import write_json_atomic
from elastocav.theory import NoCavitationError, predict_density
from elastocav.theory.absorber import (
    ABSORBED_FRACTION,
    ABSORBER_CLOSURES,
    free_growth_volume,
    generation_densities,
    predict_density_absorber,
)
from elastocav.theory.density import _residual, _solve_one


@dataclass
class Point:
    id: str
    split: str
    kind: str
    params: Parameters
    n: float
    n_se: float  # relative
    R: float
    R_se: float  # relative
    count: int
    batch: int = 1
    cell: dict | None = None  # the cell model's stored prediction (ensemble file): n, R_mean

    @property
    def group(self) -> str:
        """The split, test points by design batch (batch 2: fresh test points, 2026-12-17)."""
        return self.split if self.split == "fit" else f"test (batch {self.batch})"


def _from_ensemble(path: Path) -> list[Point]:
    """Points of an ensemble file (final or partial: a missing seed-scatter error falls back to the
    Poisson error 1/sqrt(N), the pooled radius error likewise)."""
    data = json.loads(path.read_text())
    out = []
    for rec in data["points"]:
        res = rec["result"]
        if res.get("n") is None or not res.get("cavitated_total", 1):
            continue
        n_se = res.get("n_se") or res.get("n_se_poisson") or math.nan
        R_se = res.get("R_mean_se") or res.get("R_mean_se_pooled") or math.nan
        out.append(
            Point(
                rec["id"],
                rec["split"],
                rec["kind"],
                Parameters.from_dict(rec["params"]),
                float(res["n"]),
                float(n_se),
                float(res["R_mean"]),
                float(R_se),
                int(res.get("cavitated_total") or res.get("count") or 0),
                int(rec.get("batch", 1)),
                rec.get("predictions", {}).get("reduced"),
            )
        )
    return sorted(out, key=lambda p: (p.split, p.batch, p.id))


def _ensemble_meta(path: Path | None) -> dict | None:
    """Provenance of an ensemble file (its date, commit, command, completeness)."""
    if path is None:
        return None
    data = json.loads(path.read_text())
    keys = ("date", "git_commit", "generated_by", "package_version", "complete")
    return {"file": str(path), **{k: data.get(k) for k in keys}}


def _runs_from_ensemble(path: Path) -> tuple[list[dict], dict]:
    """The single runs of an ensemble file as run records, and its points by id (the design)."""
    data = json.loads(path.read_text())
    records = []
    for rec in data["points"]:
        for run in rec.get("runs", []):
            records.append(
                {
                    "id": rec["id"],
                    "seed": run["seed"],
                    "count": run["count"],
                    "n": run["n"],
                    "R_mean": run["mean_radius"],
                    "box": rec["settings"]["box"],
                    "dt_max": rec["settings"]["config"]["dt_max"],
                    "radii": run["radii"],
                }
            )
    return records, {p["id"]: p for p in data["points"]}


def _read_runs(runs: Path, max_dt: float | None = None) -> list[dict]:
    """Run records of a runs file (bench/absorber_runs.py), those with dt_max <= max_dt if given."""
    records = [json.loads(line) for line in runs.read_text().splitlines() if line.strip()]
    return [r for r in records if max_dt is None or r["dt_max"] <= max_dt]


def _from_runs(records: list[dict], points: dict) -> list[Point]:
    """Pool the runs of each design point: n = total count / total volume, R over all radii;
    standard errors: the seed scatter of the mean, but not below Poisson 1/sqrt(N)."""
    pooled: dict[str, list[dict]] = {}
    for rec in records:
        pooled.setdefault(rec["id"], []).append(rec)
    out = []
    for pid, recs in pooled.items():
        count = sum(r["count"] for r in recs)
        volume = sum(r["box"] ** 3 for r in recs)
        if count == 0:
            continue
        radii = np.concatenate([np.asarray(r["radii"], dtype=float) for r in recs])
        per_seed = np.array([r["n"] for r in recs])
        scatter = (
            per_seed.std(ddof=1) / per_seed.mean() / math.sqrt(len(recs)) if len(recs) > 1 else 0
        )
        R_seed = np.array([r["R_mean"] for r in recs if r["count"]])
        R_scatter = (
            R_seed.std(ddof=1) / R_seed.mean() / math.sqrt(len(R_seed)) if len(R_seed) > 1 else 0
        )
        pt = points[pid]
        out.append(
            Point(
                pid,
                pt["split"],
                pt["kind"],
                Parameters.from_dict(pt["params"]),
                count / volume,
                max(1.0 / math.sqrt(count), scatter),
                float(radii.mean()),
                max(R_scatter, radii.std() / radii.mean() / math.sqrt(count)),
                count,
            )
        )
    return sorted(out, key=lambda p: (p.split, p.id))


#: The closure of the absorber's volume the table evaluates (``--closure``).
CLOSURE = ["fraction"]


def absorber_n(point: Point, phi: float) -> float:
    """The absorber model's n (with its generations for a multi-rate protocol, Eq. [A7])."""
    return generation_densities(point.params, phi=phi, absorber=CLOSURE[0])[-1]


def free_growth_n(point: Point, kappa: float) -> float:
    """n of Eq. [A3] with the free-growth absorber's grown volume scaled by kappa (Eq. [A2g]: 1)."""
    params = point.params

    def residual(n, a, linear_distribution=False):
        n = np.asarray(n, dtype=float)
        v_cav = sphere_volume(a.R_cav)
        grown = v_cav + kappa * (free_growth_volume(n, a, params.c_in) - v_cav)
        return _residual(n, dataclasses.replace(a, R_cav=sphere_radius(grown)), linear_distribution)

    return _solve_one(params, False, True, residual)


def _fit_log_n(points: list[Point], n_model, bounds: tuple[float, float]) -> tuple[float, float]:
    """Weighted least squares of log(n_model(p, x)/n_3D) over the Breakage ``points`` for one
    scalar x in ``bounds``; returns (x, its 1-sigma from the loss's curvature)."""
    fit = [p for p in points if p.kind == "breakage"]

    def loss(x):
        return sum((math.log(n_model(p, x) / p.n) / max(p.n_se, 1e-3)) ** 2 for p in fit)

    best = minimize_scalar(loss, bounds=bounds, method="bounded", options={"xatol": 1e-4})
    x = float(best.x)
    h = 0.01
    curvature = (loss(x + h) - 2 * loss(x) + loss(x - h)) / h**2
    return x, math.sqrt(2.0 / curvature) if curvature > 0 else math.nan


def fit_kappa(points: list[Point]) -> tuple[float, float]:
    """As :func:`fit_phi`, the scale kappa of the free-growth absorber's grown volume."""
    return _fit_log_n(points, free_growth_n, (0.05, 3.0))


def kappa_check(points: list[Point], kappa: float) -> str:
    """n of the single-rate Breakage TEST points with the grown volume scaled by the fitted kappa
    against kappa = 1 (Eq. [A2g]): what a calibrated free growth would score out of sample."""
    test = [p for p in points if p.split != "fit" and p.kind == "breakage"]
    lines = []
    for k in (1.0, kappa):
        errors = sorted(
            ((free_growth_n(p, k) / p.n - 1.0, p.id) for p in test), key=lambda e: -abs(e[0])
        )
        worst = ", ".join(f"{pid} {e:+.1%}" for e, pid in errors[:3])
        median = float(np.median([abs(e) for e, _ in errors]))
        lines.append(
            f"kappa {k:.3f}: {len(test)} Breakage test points, |err n| median "
            f"{median:.1%}; largest {worst}"
        )
    return "\n".join(lines)


def fit_phi(points: list[Point]) -> tuple[float, float]:
    """Weighted least squares of log(n_model/n_3D) over ``points``; returns (phi, its 1-sigma)."""
    return _fit_log_n(points, absorber_n, (0.0, 0.8))


def table(points: list[Point], phi: float, cell: bool = False) -> tuple[str, dict]:
    name = "absorber" if CLOSURE[0] == "fraction" else CLOSURE[0]
    head = f"| point | split | kind | N cav | n 3D (1/um^3) | se | SI err n | {name} err n |"
    head += " cell err n |" if cell else ""
    head += f" R 3D (um) | SI err R | {name} err R |"
    rows = [head, "|" + "---|" * (head.count("|") - 1)]
    errors: dict[str, dict[str, list[float]]] = {}
    for p in points:
        try:
            si = predict_density(p.params, model="si")
            # the model itself at this phi: "absorber" ([A4], screened uptake) or "free_growth"
            # ([A4u] unscreened, [A5g] generations) -- not [A4] for both
            model = predict_density_absorber(
                p.params, phi=phi, absorber=CLOSURE[0], screened=CLOSURE[0] == "fraction"
            )
            n_abs, R_abs = model.n, model.R_final
        except NoCavitationError:
            continue
        e = {
            "si_n": si.n / p.n - 1,
            "abs_n": n_abs / p.n - 1,
            "si_R": si.R_final / p.R - 1,
            "abs_R": R_abs / p.R - 1,
        }
        cell_text = ""
        if cell:
            if p.cell and "n" in p.cell:  # stored with the ensemble point
                e["cell_n"] = p.cell["n"] / p.n - 1
                e["cell_R"] = p.cell["R_mean"] / p.R - 1
            else:
                e["cell_n"] = solve_density_dynamic(p.params) / p.n - 1
            cell_text = f" {e['cell_n']:+.1%} |"
        for k, v in e.items():
            errors.setdefault(p.group, {}).setdefault(k, []).append(v)
        rows.append(
            f"| {p.id} | {p.group} | {p.kind} | {p.count} | {p.n:.3e} | {p.n_se:.1%} | "
            f"{e['si_n']:+.1%} | {e['abs_n']:+.1%} |{cell_text} {p.R:.2f} | {e['si_R']:+.1%} | "
            f"{e['abs_R']:+.1%} |"
        )
    return "\n".join(rows), errors


def summary(errors: dict) -> str:
    lines = [
        "| points | model | median abs err n | worst abs err n | median abs err R | worst abs err R |",
        "|---|---|---|---|---|---|",
    ]
    for split, e in sorted(errors.items()):
        count = len(next(iter(e.values())))
        for model in ("si", "abs", "cell"):
            if f"{model}_n" not in e:
                continue
            n = np.abs(e[f"{model}_n"])
            R = np.abs(e.get(f"{model}_R", [np.nan]))
            name = {
                "si": "SI theory",
                "abs": "absorber" if CLOSURE[0] == "fraction" else CLOSURE[0],
                "cell": "cell model (reduced)",
            }[model]
            R_text = "-" if np.all(np.isnan(R)) else f"{np.median(R):.1%} | {R.max():.1%}"
            R_text = "- | -" if R_text == "-" else R_text
            lines.append(
                f"| {split} ({count}) | {name} | {np.median(n):.1%} | {n.max():.1%} | {R_text} |"
            )
    return "\n".join(lines)


def plot(points: list[Point], phi: float, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 5))
    for split, marker in (("fit", "o"), ("test", "s")):
        sel = [p for p in points if p.split == split]
        x = np.array([p.n for p in sel])
        xe = np.array([p.n * p.n_se for p in sel])
        si = np.array([predict_density(p.params).n for p in sel])
        ab = np.array([absorber_n(p, phi) for p in sel])
        ax.errorbar(
            x, si, xerr=xe, fmt=marker, mfc="none", color="tab:red", label=f"SI theory ({split})"
        )
        ax.errorbar(x, ab, xerr=xe, fmt=marker, color="tab:blue", label=f"absorber ({split})")
    lo = min(p.n for p in points) / 2
    hi = max(p.n for p in points) * 2
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.8, label="1:1")
    ax.fill_between(
        [lo, hi], [lo * 0.9, hi * 0.9], [lo * 1.1, hi * 1.1], color="0.9", label="+-10 %"
    )
    ax.set(xscale="log", yscale="log", xlim=(lo, hi), ylim=(lo, hi * 3))
    ax.set_xlabel(r"3D solver: density $n$ of cavitated droplets ($\mu$m$^{-3}$)")
    ax.set_ylabel(r"model: $n$ ($\mu$m$^{-3}$)")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=150)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ensemble", type=Path)
    parser.add_argument("--runs", type=Path)
    parser.add_argument("--design", type=Path)
    parser.add_argument(
        "--pool-max-dt",
        type=float,
        default=2.0,
        help="with --ensemble and --runs: pool our runs whose dt_max (s) is at most this",
    )
    parser.add_argument("--phi", type=float, default=None, help="evaluate at this phi (no fit)")
    parser.add_argument(
        "--closure",
        choices=ABSORBER_CLOSURES,
        default="fraction",
        help="the absorber's volume: Eq. [A2] (fraction phi, model 'absorber') or Eq. [A2g] "
        "(free growth, model 'free_growth'; then kappa is fitted as a check, phi only for [A7])",
    )
    parser.add_argument("--plot", type=Path)
    parser.add_argument(
        "--cell",
        action="store_true",
        help="add the reduced cell model (its stored prediction, else computed: ~1 s per point)",
    )
    parser.add_argument(
        "--export", type=Path, help="write the pooled points (JSON) for the regression test"
    )
    args = parser.parse_args(argv)
    if args.ensemble and args.runs:
        # pool: the ensemble's runs and ours where our step rule matched its dt_max
        records, design = _runs_from_ensemble(args.ensemble)
        seen = {(r["id"], r["seed"]) for r in records}
        ours = [
            r for r in _read_runs(args.runs, args.pool_max_dt) if (r["id"], r["seed"]) not in seen
        ]
        points = _from_runs(records + ours, design)
    elif args.ensemble:
        points = _from_ensemble(args.ensemble)
    elif args.runs and args.design:
        design = {p["id"]: p for p in json.loads(args.design.read_text())["points"]}
        points = _from_runs(_read_runs(args.runs), design)
    else:
        parser.error("give --ensemble and/or --runs with --design")
    fit_points = [p for p in points if p.split == "fit"]
    CLOSURE[0] = args.closure
    if args.closure == "free_growth":
        kappa, kappa_err = fit_kappa(fit_points)
        used = sum(p.kind == "breakage" for p in fit_points)
        print(
            f"free growth: scale kappa of the grown volume fitted on the {used} single-rate "
            f"Breakage fit points: {kappa:.4f} +- {kappa_err:.4f} (Eq. [A2g]: 1; the table uses 1)"
        )
        print(kappa_check(points, kappa))
        if args.phi is None:
            args.phi = ABSORBED_FRACTION  # [A7] only
    if args.phi is None:
        phi, phi_err = fit_phi(fit_points)
        used = sum(p.kind == "breakage" for p in fit_points)
        print(
            f"phi fitted on the {used} single-rate Breakage fit points: {phi:.4f} +- {phi_err:.4f}"
        )
    else:
        phi = args.phi
        print(f"phi given: {phi} (module constant {ABSORBED_FRACTION})")
    text, errors = table(points, phi, cell=args.cell)
    print(text)
    print()
    print(summary(errors))
    if args.export:
        write_json_atomic(
            args.export,
            {
                "provenance": {
                    "command": " ".join(["python", "bench/absorber_fit.py", *sys.argv[1:]]),
                    "runs": "bench/absorber_runs.py (one 3D run per design point and seed)",
                    "design": "bench/reference_ensemble_design.json, ensemble branch 778c6f3",
                    "ensemble": _ensemble_meta(args.ensemble),
                    "version": elastocav.__version__,
                    "phi_fit": phi,
                },
                "points": [
                    {
                        "id": p.id,
                        "split": p.split,
                        "kind": p.kind,
                        "params": p.params.to_dict(),
                        "n": p.n,
                        "n_se": p.n_se,
                        "R_mean": p.R,
                        "R_mean_se": p.R_se,
                        "count": p.count,
                    }
                    for p in points
                ],
            },
        )
        print(f"points: {args.export}")
    if args.plot:
        plot(points, phi, args.plot)
        print(f"plot: {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
