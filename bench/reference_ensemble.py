"""The 3D reference ensemble of issue 11: a space-filling design over the parameter space, each point
simulated with the 3D solver on several seeds, shipped as ``elastocav/data/reference_ensemble.json``.

Design (fixed before any model was fitted; :func:`design`):

* 24 Breakage points from a scrambled Sobol sequence (``scipy.stats.qmc.Sobol``, d = 8, seed
  :data:`SOBOL_SEED`), log-uniform over the ranges of :data:`RANGES`: alpha (1/s), eta/m in units
  of E um^3, E (Pa), m (1/um^3), R_cav (um), D (um^2/s); even design indices use the paper's
  stiffness scaling (``Parameters().with_stiffness(E)``: P_cav_min = E, P_inf = 5/6 E), odd ones
  vary the pressures independently of E (P_cav_min / E log-uniform in [0.5, 2], P_inf / P_cav_min
  uniform in [0.5, 0.95]). Sobol points that cannot give a countable 3D answer are skipped and
  listed (:func:`_infeasible`): no cavitation in the theory, or a predicted final radius below
  1.5 R_cav (droplets that never clearly pass R_cav are not counted as cavitated).
  KNOWN FLAW (found after the generation): the parity of a Sobol index fixes the first binary
  digit of one coordinate -- here eta/m: every even (scaled) point has eta/m < 1e5 E um^3 and every
  odd (independent) one eta/m >= 1e5 E um^3, so the effect of independent pressures cannot be told
  apart from that of a wide threshold spread on this design (the other coordinates are balanced
  between the halves). A next design should draw the pressure mode from its own coordinate.
* 3 Neo-Hookean points and 3 multi-rate protocols (:data:`EXTRA_POINTS`), chosen by hand to spread
  over E, m and alpha / over the rate-change patterns (slow-fast, slow-faster-fastest, fast-slow).
* Split: every third point (``index % 3 == 2``) is ``"test"`` (never used to fit a model), the
  others ``"fit"``.
* Batch 2 (2026-12-17, :func:`design_batch2`): 10 fresh Breakage TEST points that break the flaw
  above (the pressure mode drawn independently of the eta/m half) and add large-gap points,
  frozen in the design file (``--extend``) before any of them ran; run and merged into the file
  with ``--batch 2`` (batch 1's records are kept as they are).
* Batches 3 and 4 (``--more-seeds``, ``--periodic``): more seeds for the test points, then every
  point again in a periodic box; batch 5 (``--fresh``, :data:`BATCH5_RULE`): ten fresh test points
  that no model was chosen on; batch 6 (``--more-seeds-all``, :data:`BATCH6_RULE`): more seeds
  for every point, to a standard error of n of 5 %. Each rule is frozen in the design file before
  any of its runs; ``--collect`` merges the cached runs (docs/reference_ensemble.md).

Settings per point (:func:`settings`), from the point's own scales: the expected 3D density
n_est = n_cell / 0.78 (the reduced cell model is 0.73-0.82 of 3D on the Fig. 2/3 sets, issue 11;
n_SI / 1.6 where the cell model fails; m for Neo-Hookean), its droplet spacing d = n_est^(-1/3),
grid spacing h = d / 10 (on the Fig. 2/3 sets d/h = 9-11 is within 1 % of h = 2.5 um in n and R,
bench/tradeoff.md; and since a cavitated droplet holds about delta_c / n of material, R/h is then
about 1.5 at every point), and :data:`SEEDS` seeds of a box holding together :data:`TARGET_DROPLETS` = 400 expected
cavitated droplets (Poisson standard error 5 %) -- or, where that would cost more than
:data:`POINT_BUDGET` s (many nucleation sites per cavitated droplet: the cost of a run grows
with the sites m V, :func:`estimated_cost`), as many as the budget buys but at least
:data:`MIN_DROPLETS`; those points are flagged (``n_se_below_5pc`` false). The solver: etd2 (error tolerance 1e-2, float32 transforms, one FFT
thread) with dt_max = 2 s, the validated value (docs/validation_solver.md): scaling it with the
quench time was measured to move the final radii by 10 % at alpha = 1e-6 (:data:`DT_MAX`), so a slow
quench takes t_final / 2 s steps and its point gets fewer droplets for the same cost. The sweep
ends with a check on three points (:data:`CHECK_POINTS`; same seed, same droplets, a smaller box)
with dt_max halved and with h halved.

Run: ``python bench/reference_ensemble.py [--dry-run] [--collect] [--batch K] [--cache DIR]``
(cache default: :func:`default_cache_dir`): runs the jobs
through :func:`elastocav.app.sweep.run_sweep` (one local worker, cached per job: rerun to resume)
and writes the ensemble file. ``--dry-run`` prints the design, its settings and estimated cost.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.stats import qmc

import elastocav
from elastocav.parameters import Parameters, PressureLaw
from elastocav.storage import git_commit

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "elastocav" / "data" / "reference_ensemble.json"


def default_cache_dir() -> Path:
    """Where the sweep caches its runs unless ``--cache DIR`` says otherwise: the package's cache
    folder (:func:`elastocav.app.cache.cache_dir`: ``$ELASTOCAV_CACHE_DIR``, default
    ``$XDG_CACHE_HOME/elastocav`` or ``~/.cache/elastocav``) + ``/reference_ensemble``."""
    from elastocav.app.cache import CACHE_ENV, cache_dir

    root = cache_dir()
    if root is None:
        raise SystemExit(
            f"{CACHE_ENV} is empty (caching off), but the sweep resumes from its cache: "
            "pass --cache DIR"
        )
    return root / "reference_ensemble"


def _utc_now() -> str:
    """The time stamp of the file's and the batches' ``date`` fields."""
    return time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())


def _runs_solver(runs: list[dict]) -> dict:
    """Per point: how many of its runs had the far-field correction and how many did not."""
    return {
        "far_field_correction": sum(r["far_field_correction"] for r in runs),
        "kernel_average_read": sum(not r["far_field_correction"] for r in runs),
    }


def _replace_batch(out: dict, record: dict) -> None:
    """Put a batch's provenance record into the file, replacing an earlier one of that batch."""
    out["batches"] = [b for b in out["batches"] if b.get("batch") != record["batch"]] + [record]


def _stamp(out: dict, command: str) -> dict:
    """The file-level provenance a write sets: command, commit, date, completeness."""
    out["generated_by"] = command
    out["git_commit"] = git_commit(ROOT)
    out["date"] = _utc_now()
    out["complete"] = all(p["result"]["complete"] for p in out["points"])
    return out


def _run_jobs(jobs: list, cache_dir: Path) -> None:
    """Run the sweep on one local worker (cached per job: rerun to resume); report failures."""
    from elastocav.app.sweep import run_sweep

    for o in run_sweep(jobs, cache_dir=cache_dir, max_workers=1, progress=True):
        if not o.ok:
            print(f"FAILED {o.job.params} seed {o.job.seed}: {o.error}", file=sys.stderr)


TASK = "elastocav.paper_figures._tasks:simulate_density"

SOBOL_SEED = 20261215
N_BREAKAGE = 24
#: Ranges of the Breakage design (low, high); all log-uniform except P_inf_per_P_cav_min.
RANGES = {
    "alpha": (1e-6, 1e-4),
    "eta_over_m_per_E": (1e4, 1e6),
    "E": (30e3, 1e6),
    "m": (3e-5, 3e-4),
    "R_cav": (0.5, 3.0),
    "D": (5.0, 200.0),
    "P_cav_min_per_E": (0.5, 2.0),
    "P_inf_per_P_cav_min": (0.5, 0.95),
}
LINEAR = ("P_inf_per_P_cav_min",)

#: Seeds per point (see the module docstring).
SEEDS = 4
#: Grid spacing as a fraction of the expected droplet spacing n_est^(-1/3).
SPACING_FRACTION = 0.1
#: Ratio of the expected 3D density to the cell model's (issue 11: 0.73-0.82 on the Fig. 2/3 sets).
CELL_TO_3D = 1 / 0.78
SI_TO_3D = 1 / 1.6
#: dt_max in s: the validated absolute value (docs/validation_solver.md; converge 20:13 on the
#: BOARD: at alpha = 1e-6 on the Fig. 3 set dt_max = 37 s, i.e. 2 s scaled with the quench time,
#: moves the final radii by 10 % -- the jump at R_cav is not located by etd2's error control and the
#: growth after it is diffusive, on a time scale set by R^2/D, not by the quench).
DT_MAX = 2.0
ERROR_TOLERANCE = 1e-2


def _base() -> Parameters:
    return Parameters()


def _extra_points() -> list[tuple[str, Parameters]]:
    """The hand-picked Neo-Hookean and multi-rate points."""
    from elastocav import get_preset

    nh = get_preset("fig2_neo_hookean")
    fig3 = get_preset("fig3_breakage")
    return [
        ("nh_fig2", nh),
        ("nh_soft_dense_fast", nh.replace(E=60e3, m=2e-5, alpha=5e-5)),
        ("nh_stiff_sparse_slow", nh.replace(E=500e3, m=3e-6, alpha=5e-6, D=20.0)),
        ("multi_fig5_double", get_preset("fig5_double_quench")),
        ("multi_si_triple", get_preset("si_triple_quench")),
        # fast, then slow: half of delta_c at 4e-5 1/s, the rest at 4e-6 1/s
        ("multi_fast_slow", fig3.replace(alpha=4e-5, rate_changes=((200.0, 4e-6),))),
    ]


def _scale(u: np.ndarray) -> dict[str, float]:
    out = {}
    for (name, (lo, hi)), x in zip(RANGES.items(), u, strict=True):
        out[name] = lo + x * (hi - lo) if name in LINEAR else lo * (hi / lo) ** x
    return out


def _breakage_point(x: dict[str, float], independent: bool) -> Parameters:
    base = _base()
    E = x["E"]
    if independent:
        P_cav_min = x["P_cav_min_per_E"] * E
        p = base.replace(E=E, P_cav_min=P_cav_min, P_inf=x["P_inf_per_P_cav_min"] * P_cav_min)
    else:
        p = base.with_stiffness(E)
    return p.replace(
        alpha=x["alpha"],
        eta_over_m=x["eta_over_m_per_E"] * E,
        m=x["m"],
        R_cav=x["R_cav"],
        D=x["D"],
    )


def _infeasible(params: Parameters) -> str | None:
    """Why a design point cannot give a countable 3D answer (None: it can)."""
    from elastocav.theory import NoCavitationError, predict_density

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pred = predict_density(params)
    except (NoCavitationError, ValueError) as err:
        return f"theory: {err}"
    if not pred.R_final > 1.5 * params.R_cav:
        return f"SI final radius {pred.R_final:.3g} um < 1.5 R_cav = {1.5 * params.R_cav:.3g} um"
    return None


def design() -> list[dict]:
    """The design points: ``{"id", "index", "kind", "split", "pressures", "params", "unit_cube"}``."""
    sobol = qmc.Sobol(d=len(RANGES), scramble=True, seed=SOBOL_SEED).random(64)
    points, skipped = [], []
    for row, u in enumerate(sobol):
        if len(points) == N_BREAKAGE:
            break
        independent = len(points) % 2 == 1
        params = _breakage_point(_scale(u), independent)
        why = _infeasible(params)
        if why is not None:
            skipped.append({"sobol_row": row, "reason": why})
            continue
        points.append(
            {
                "kind": "breakage",
                "pressures": "independent" if independent else "scaled",
                "params": params,
                "sobol_row": row,
            }
        )
    for name, params in _extra_points():
        kind = "neo_hookean" if params.pressure_law == PressureLaw.NEO_HOOKEAN else "multi_rate"
        points.append({"kind": kind, "pressures": "scaled", "params": params, "name": name})
    for i, point in enumerate(points):
        point["index"] = i
        point["id"] = point.get("name", f"br{i:02d}")
        point["split"] = "test" if i % 3 == 2 else "fit"
    design.skipped = skipped
    return points


# ------------------------------------------------------------- batch 2: fresh test points
#: Batch 2 (frozen 2026-12-17, before any of its runs and before any model change): fresh TEST
#: points only, never fitted. They break batch 1's tie of the pressure mode to eta/m (module
#: docstring) and add points with a large pressure gap.
#:
#: 1. The next Sobol rows 24-31 of the same sequence. There, too, the row's parity fixes the eta/m
#:    half, so the pressure mode is drawn independently of it: in each eta/m half (below / above
#:    :data:`ETA_SPLIT`) half of the rows, chosen by a seeded permutation (:data:`BATCH2_MODE_SEED`),
#:    get independent pressures, the others the paper's scaling; each of the four combinations
#:    occurs twice.
#: 2. Budget: a row whose estimated cost (:func:`estimated_cost`, 4 seeds, the batch-1 sizing
#:    rules) exceeds :data:`BATCH2_COST_CAP` is replaced by the first unused row >= 32 of the same
#:    eta/m half with the same pressure mode within the cap (the session had ~1500 s of one core
#:    for the batch). This keeps the costliest corner (slow quenches with sparse cavitation, many
#:    sites per droplet) out of batch 2; batch 1 covers it.
#: 3. Gap points: in each eta/m half the first unused Sobol row >= 32 that, with independent
#:    pressures at the corner of largest gap (P_cav_min = 2 E, P_inf = 0.5 P_cav_min, the ends of
#:    their ranges), has a gap ratio (:func:`gap_ratio`) of at least :data:`GAP_RATIO_MIN` (batch 1's
#:    failures br17 and br06 have 2.4 and 2.2 with the 3D n) within the cap.
BATCH2_ROWS = tuple(range(24, 32))
SPARE_ROWS = tuple(range(32, 64))
#: The boundary of the eta/m halves, in E um^3: the geometric middle of the range 1e4..1e6.
ETA_SPLIT = 1e5
BATCH2_MODE_SEED = 20261217
GAP_RATIO_MIN = 2.0
#: Estimated cost cap (s of one core, all 4 seeds) of a batch-2 point.
BATCH2_COST_CAP = 300.0


#: The rule of batch 2 in words (recorded in the design file and the ensemble file).
BATCH2_RULE = (
    "Sobol rows 24-31, the pressure mode by a seeded permutation within each eta/m half (each "
    "mode x half twice); a row above the estimated cost cap of 300 s (4 seeds) replaced by the "
    "next unused row >= 32 of the same half and mode; plus per eta/m half the first unused row "
    ">= 32 whose point with independent pressures at the corner of largest gap (P_cav_min = 2 E, "
    "P_inf = 0.5 P_cav_min) has gap ratio >= 2 within the cap (bench/reference_ensemble.py, "
    "design_batch2)"
)


def gap_ratio(params: Parameters) -> float:
    """(P_cav_min - P_inf) / (eta n / m): the pressure gap a cavitated droplet's surroundings must
    fall below its threshold, against the threshold spread reached at the n-th droplet, with the
    absorber model's n (a design quantity: it says where a point lies, not how well it is
    predicted)."""
    from elastocav.theory import predict_density

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        n = predict_density(params, model="absorber").n
    return (params.P_cav_min - params.P_inf) / (params.eta_over_m * n)


def _point_cost(params: Parameters) -> float:
    s = settings(params, predictions(params))
    return SEEDS * estimated_cost(params, s, s["droplets_per_seed"])


def design_batch2(first_index: int) -> list[dict]:
    """The points of batch 2 (see :data:`BATCH2_ROWS`), indexed from ``first_index``; all TEST."""
    sobol = qmc.Sobol(d=len(RANGES), scramble=True, seed=SOBOL_SEED).random(64)

    def half_of(row):
        return "low" if _scale(sobol[row])["eta_over_m_per_E"] < ETA_SPLIT else "high"

    def ok(params):
        return _infeasible(params) is None and _point_cost(params) <= BATCH2_COST_CAP

    rng = np.random.default_rng(BATCH2_MODE_SEED)
    chosen = []  # (row, unit-cube point, independent, role)
    used = set(BATCH2_ROWS)
    for half in ("low", "high"):
        rows = [row for row in BATCH2_ROWS if half_of(row) == half]
        flags = rng.permutation(np.arange(len(rows)) < len(rows) // 2)
        for row, independent in zip(rows, flags, strict=True):
            role = f"sobol row {row}, eta/m {half}"
            if not ok(_breakage_point(_scale(sobol[row]), bool(independent))):
                spare = next(
                    r
                    for r in SPARE_ROWS
                    if r not in used
                    and half_of(r) == half
                    and ok(_breakage_point(_scale(sobol[r]), bool(independent)))
                )
                used.add(spare)
                role = f"replaces sobol row {row} (cost cap), eta/m {half}"
                row = spare
            chosen.append((row, sobol[row], bool(independent), role))
    for half in ("low", "high"):
        for row in SPARE_ROWS:
            if row in used or half_of(row) != half:
                continue
            u = sobol[row].copy()
            u[list(RANGES).index("P_cav_min_per_E")] = 1.0
            u[list(RANGES).index("P_inf_per_P_cav_min")] = 0.0
            params = _breakage_point(_scale(u), True)
            if ok(params) and gap_ratio(params) >= GAP_RATIO_MIN:
                used.add(row)
                chosen.append((row, u, True, f"gap point, sobol row {row}, eta/m {half}"))
                break
    points = []
    for row, u, independent, role in sorted(chosen, key=lambda c: c[0]):
        params = _breakage_point(_scale(u), independent)
        points.append(
            {
                "kind": "breakage",
                "pressures": "independent" if independent else "scaled",
                "params": params,
                "sobol_row": row,
                "unit_cube": [float(x) for x in u],
                "batch": 2,
                "role": role,
                "gap_ratio_absorber": gap_ratio(params),
            }
        )
    for i, point in enumerate(points):
        point["index"] = first_index + i
        point["id"] = f"br{point['sobol_row']:02d}"
        point["split"] = "test"
    return points


def predictions(params: Parameters) -> dict:
    """The fast models' answers at a point: SI theory and reduced cell model (n, R, wall time)."""
    from elastocav.reduced import density_dynamic_details, simulate_cell
    from elastocav.theory import predict_density

    out: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        start = time.perf_counter()
        try:
            pred = predict_density(params)
            out["si"] = {
                "n": pred.n,
                "R_mean": pred.R_final,
                "threshold_limited": pred.threshold_limited,
                "wall_time": time.perf_counter() - start,
            }
        except Exception as err:  # recorded, not fatal: the error table shows it
            out["si"] = {"error": f"{type(err).__name__}: {err}"}
        start = time.perf_counter()
        try:
            d = density_dynamic_details(params)
            run = simulate_cell(params, d.n)
            out["reduced"] = {
                "n": d.n,
                "R_mean": float(run.R[-1]),
                "error_estimate": d.error_estimate,
                "wall_time": time.perf_counter() - start,
            }
        except Exception as err:
            out["reduced"] = {"error": f"{type(err).__name__}: {err}"}
    return out


def settings(params: Parameters, pred: dict) -> dict:
    """Box, grid spacing and solver settings of a point from its own scales (module docstring);
    the box holds :func:`planned_droplets` / :data:`SEEDS` expected cavitated droplets."""
    if params.pressure_law == PressureLaw.NEO_HOOKEAN:
        n_est, source = params.m, "m (Neo-Hookean: every nucleated droplet grows)"
    elif "n" in pred.get("reduced", {}):
        n_est, source = pred["reduced"]["n"] * CELL_TO_3D, "cell model / 0.78"
    else:
        n_est, source = pred["si"]["n"] * SI_TO_3D, "SI theory / 1.6"
    d = n_est ** (-1.0 / 3.0)
    h = float(f"{SPACING_FRACTION * d:.2g}")
    config = {
        "integrator": "etd2",
        "error_tolerance": ERROR_TOLERANCE,
        "field_dtype": "float32",
        "fft_workers": 1,
        "dt_max": DT_MAX,
    }
    out = {"n_expected": n_est, "n_expected_from": source, "droplet_spacing": d, "config": config}

    def sized(droplets_per_seed: float) -> dict:
        cells = max(8, round((droplets_per_seed / n_est) ** (1.0 / 3.0) / h))
        box = cells * h
        return {
            **out,
            "box": box,
            "grid_spacing": h,
            "cells_per_side": cells,
            "sites_per_seed": params.m * box**3,
            "droplets_per_seed": n_est * box**3,
        }

    planned = planned_droplets(params, sized(TARGET_DROPLETS / SEEDS))
    return {**sized(planned / SEEDS), "planned_droplets": planned}


#: Cavitated droplets per point for a Poisson standard error of 5 % (1/sqrt(400)).
TARGET_DROPLETS = 400
#: Fewest droplets per point (Poisson 9 %), and the wall-time cap (s, all seeds) of a point.
MIN_DROPLETS = 48
POINT_BUDGET = 170.0


def planned_droplets(params: Parameters, s: dict) -> int:
    """Cavitated droplets planned at a point: :data:`TARGET_DROPLETS` where the estimated cost of
    all seeds stays below :data:`POINT_BUDGET`, else as many as that budget buys, but at least
    :data:`MIN_DROPLETS` (the one-core budget of the session is about 80 minutes; such points
    get a standard error above 5 % and are flagged in the file)."""
    cost = SEEDS * estimated_cost(params, s, s["droplets_per_seed"])
    fraction = min(1.0, POINT_BUDGET / cost)
    return int(max(MIN_DROPLETS, round(TARGET_DROPLETS * fraction)))


def estimated_cost(params: Parameters, s: dict, droplets: float) -> float:
    """Rough wall time (s) of one seed with ``droplets`` expected cavitated droplets: steps x
    per-step cost, calibrated on two design points on this (loaded, 2-core) machine, 20:25 UTC
    2026-12-15, dt_max = 2 s: br07 (132.6 um, h 3.4 um, 141 sites, 40 cavitated, 430 steps) 17 ms
    per step, br01 (280.8 um, h 7.2 um, 6284 sites, first 200 steps) 106 ms per step give ~4 ms +
    0.15 us per cell + 15 us per nucleation site + 0.1 ms per cavitated droplet; steps ~150 +
    0.6 t_final / dt_max (the Fig. 2 set: 591 steps for 853 s)."""
    scale = droplets / s["droplets_per_seed"]
    steps = 150 + 1.2 * params.t_final / s["config"]["dt_max"]
    per_step = 4e-3 + scale * (
        0.15e-6 * s["cells_per_side"] ** 3 + 15e-6 * s["sites_per_seed"] + 0.1e-3 * droplets
    )
    return steps * per_step


def seeds_of(point: dict) -> list[int]:
    """The point's seeds: :data:`SEEDS` of them, or the ``seeds_total`` batch 3 froze for it."""
    return [1000 * point["index"] + k for k in range(1, point.get("seeds_total", SEEDS) + 1)]


def jobs_of(points: list[dict]):
    """Sweep jobs, seed-round by seed-round (a stopped sweep leaves every point with some seeds)."""
    from elastocav.app.sweep import Job

    jobs = []
    for k in range(SEEDS):
        for point in points:
            s = point["settings"]
            jobs.append(
                Job(
                    TASK,
                    point["params"],
                    seed=seeds_of(point)[k],
                    options={
                        "box": s["box"],
                        "grid_spacing": s["grid_spacing"],
                        "config": s["config"],
                    },
                )
            )
    return jobs


def check_jobs(points: list[dict]) -> list:
    """The step/grid check: on two points (slow and fast quench) a smaller box (about 25
    cavitated droplets), seed 1 of the point, at the ensemble's settings, with dt_max halved and
    with h halved (same droplets: the box is a multiple of both spacings)."""
    from elastocav.app.sweep import Job

    jobs = []
    for point in points:
        if point["id"] not in CHECK_POINTS:
            continue
        s, params = point["settings"], point["params"]
        h = s["grid_spacing"]
        box = h * max(8, round((25 / s["n_expected"]) ** (1.0 / 3.0) / h))
        variants = {
            "base": (h, s["config"]),
            "dt_max/2": (h, {**s["config"], "dt_max": s["config"]["dt_max"] / 2}),
            "h/2": (h / 2, s["config"]),
        }
        for label, (spacing, config) in variants.items():
            job = Job(
                TASK,
                params,
                seed=seeds_of(point)[0],
                options={"box": box, "grid_spacing": spacing, "config": config},
            )
            jobs.append((point["id"], label, job))
    return jobs


#: Points of the dt_max / h check: a slow, a fast and a medium quench (cheap ones: few sites).
CHECK_POINTS = ("br02", "br04", "br07")


#: The frozen design: points, split and per-point settings, written once by ``--redesign``. The
#: settings depend on the cell model's density at each point; freezing them keeps the sweep's job
#: keys (and so its cache) stable when the models change later.
DESIGN_FILE = ROOT / "bench" / "reference_ensemble_design.json"


def prepare(redesign: bool = False) -> list[dict]:
    """The design points with their settings (from :data:`DESIGN_FILE` unless ``redesign``)."""
    from elastocav.storage import write_json_atomic

    if DESIGN_FILE.exists() and not redesign:
        data = json.loads(DESIGN_FILE.read_text())
        design.skipped = data["skipped"]
        points = data["points"]
        for point in points:
            point["params"] = Parameters.from_dict(point["params"])
            point.setdefault("batch", 1)
        return points
    points = design()
    for point in points:
        point["settings"] = settings(point["params"], predictions(point["params"]))
    frozen = [{**p, "params": p["params"].to_dict()} for p in points]
    write_json_atomic(
        DESIGN_FILE,
        {
            "generated_by": "python bench/reference_ensemble.py --redesign",
            "skipped": design.skipped,
            "points": frozen,
        },
    )
    return points


def extend_design() -> list[dict]:
    """Append batch 2 (:func:`design_batch2`, with its settings) to :data:`DESIGN_FILE` once."""
    from elastocav.storage import write_json_atomic

    data = json.loads(DESIGN_FILE.read_text())
    if any(p.get("batch", 1) == 2 for p in data["points"]):
        raise SystemExit(f"{DESIGN_FILE.name} already holds batch 2; it is frozen")
    new = design_batch2(first_index=len(data["points"]))
    for point in new:
        point["settings"] = settings(point["params"], predictions(point["params"]))
    data["points"] += [{**p, "params": p["params"].to_dict()} for p in new]
    data.setdefault("batches", []).append(
        {
            "batch": 2,
            "generated_by": "python bench/reference_ensemble.py --extend",
            "date": _utc_now(),
            "git_commit": git_commit(ROOT),
            "rule": BATCH2_RULE,
            "split": "test (every point)",
        }
    )
    write_json_atomic(DESIGN_FILE, data)
    return prepare()


def _relative_se(values) -> float | None:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size < 2 or v.mean() == 0:
        return None
    return float(v.std(ddof=1) / math.sqrt(v.size) / abs(v.mean()))


def summarise(point: dict, runs: list[dict]) -> dict:
    """n, R and their standard errors over the seeds that finished (``runs``: task results)."""
    s = point["settings"]
    volume = s["box"] ** 3
    counts = [r["count"] for r in runs]
    total = int(sum(counts))
    radii = np.concatenate([np.asarray(r["radii"], dtype=float) for r in runs]) if runs else []
    n = total / (len(runs) * volume) if runs else math.nan
    se_n = _relative_se([c / volume for c in counts])
    se_poisson = 1 / math.sqrt(total) if total else None
    # the standard error quoted is the seed scatter, but never below Poisson (3 or 4 seeds
    # estimate a scatter to +-40 %, so a lucky small spread does not count as precision)
    se = None if se_n is None else max(se_n, se_poisson or 0.0)
    seed_means = [r["mean_radius"] for r in runs if r["mean_radius"] is not None]
    R_mean = float(np.mean(radii)) if total else math.nan
    std_R = float(np.std(radii)) if total else math.nan
    return {
        "n": n,
        "n_se": se,
        "n_se_seeds": se_n,
        "n_se_poisson": se_poisson,
        "n_se_below_5pc": bool(se is not None and se < 0.05),
        "R_mean": R_mean,
        "R_mean_se": _relative_se(seed_means),
        "R_mean_se_pooled": std_R / math.sqrt(total) / R_mean if total > 1 else None,
        "std_R": std_R,
        "polydispersity": std_R / R_mean if total else math.nan,
        "cavitated_counts": counts,
        "cavitated_total": total,
        "seeds_done": len(runs),
        "seeds_planned": len(seeds_of(point)),
        "complete": len(runs) == len(seeds_of(point)),
    }


def _run_record(r: dict) -> dict:
    keys = (
        "seed",
        "count",
        "n",
        "mean_radius",
        "std_radius",
        "nucleated",
        "wall_time",
        "steps",
        "stop_reason",
        "conservation_error",
        "radii",
        "cavitation_times",
    )
    return {k: r.get(k) for k in keys}


UNITS = {
    "params": "see elastocav.storage.PARAMETER_UNITS",
    "result.n": "1/um^3",
    "result.n_se": "1 (relative)",
    "result.n_se_seeds": "1 (relative)",
    "result.n_se_poisson": "1 (relative)",
    "result.R_mean": "um",
    "result.R_mean_se": "1 (relative)",
    "result.R_mean_se_pooled": "1 (relative)",
    "result.std_R": "um",
    "result.polydispersity": "1",
    "settings.box": "um",
    "settings.grid_spacing": "um",
    "settings.droplet_spacing": "um",
    "settings.n_expected": "1/um^3",
    "settings.config.dt_max": "s",
    "runs.n": "1/um^3",
    "runs.mean_radius": "um",
    "runs.std_radius": "um",
    "runs.radii": "um",
    "runs.cavitation_times": "s",
    "runs.wall_time": "s",
    "predictions.*.n": "1/um^3",
    "predictions.*.R_mean": "um",
    "predictions.*.wall_time": "s",
    "check.*.n": "1/um^3",
    "check.*.R_mean": "um",
}


#: Provenance of batch 1 (the 30 points of 2026-12-15), kept when a later batch is merged in.
BATCH1 = {
    "batch": 1,
    "points": 30,
    "runs_git_commit": "0173de73cdcc9fce63c74dfbbc909fad06a73525",
    "date": "2026-12-15 21:47 UTC",
    "split_rule": "index % 3 == 2 -> test",
}


def collect(
    points: list[dict],
    cache_dir: Path,
    command: str,
    runs_commit: str | None = None,
    *,
    previous: dict | None = None,
    batch: int | None = None,
) -> dict:
    """The ensemble file's content from whatever the cache holds (a partial ensemble is flagged).

    ``batch``: only that batch's points come from the cache; every other point keeps its record
    from ``previous`` (the file as it was), so a new batch is merged in without rerunning the old
    ones (whose runs another machine's cache holds)."""
    from elastocav.app.sweep import ResultCache

    cache = ResultCache(cache_dir)
    old = {r["id"]: r for r in (previous or {}).get("points", [])}
    jobs = jobs_of(points)
    by_point: dict[int, list[dict]] = {}
    per_point = len(points)
    for i, job in enumerate(jobs):
        if batch is not None and points[i % per_point]["batch"] != batch:
            continue
        result = cache.get(job.key())
        if result is not None:
            by_point.setdefault(i % per_point, []).append(result)
    out_points = []
    commit = runs_commit or git_commit(ROOT)
    for i, point in enumerate(points):
        if batch is not None and point["batch"] != batch:
            if point["id"] not in old:
                raise ValueError(f"point {point['id']} (batch {point['batch']}) is not in the file")
            out_points.append({**old[point["id"]], "batch": point["batch"]})
            continue
        runs = by_point.get(i, [])
        record = {
            "id": point["id"],
            "index": point["index"],
            "kind": point["kind"],
            "split": point["split"],
            "pressures": point["pressures"],
            "sobol_row": point.get("sobol_row"),
            "batch": point["batch"],
            "params": point["params"].to_dict(),
            "settings": point["settings"],
            "seeds": seeds_of(point),
            "result": summarise(point, runs),
            "predictions": point["predictions"],
            "wall_time": float(sum(r["wall_time"] for r in runs)),
            "runs": [_run_record(r) for r in runs],
        }
        if point["batch"] != 1:
            record["role"] = point["role"]
            record["unit_cube"] = point["unit_cube"]
            record["gap_ratio_absorber"] = point["gap_ratio_absorber"]
            record["runs_git_commit"] = commit
        out_points.append(record)
    checks = []
    for pid, label, job in check_jobs(points):
        r = cache.get(job.key())
        if r is not None:
            checks.append(
                {
                    "point": pid,
                    "variant": label,
                    "box": job.options["box"],
                    "grid_spacing": job.options["grid_spacing"],
                    "dt_max": job.options["config"]["dt_max"],
                    "seed": job.seed,
                    "count": r["count"],
                    "n": r["n"],
                    "R_mean": r["mean_radius"],
                    "std_R": r["std_radius"],
                    "steps": r["steps"],
                    "wall_time": r["wall_time"],
                }
            )
    if not checks and previous is not None:
        checks = previous.get("check", [])
    batches = [BATCH1]
    if any(p["batch"] == 2 for p in points):
        design_data = json.loads(DESIGN_FILE.read_text())
        rule = next(b for b in design_data.get("batches", []) if b["batch"] == 2)
        done = batch == 2 or previous is None
        previous_b2 = next((b for b in (previous or {}).get("batches", []) if b["batch"] == 2), {})
        batches.append(
            {
                **{k: v for k, v in rule.items() if k != "date"},
                "design_date": rule["date"],
                "points": sum(p["batch"] == 2 for p in points),
                "runs_git_commit": commit if done else previous_b2.get("runs_git_commit"),
                "date": _utc_now() if done else previous_b2.get("date"),
            }
        )
    return {
        "kind": "elastocav.reference_ensemble",
        "schema_version": 1,
        "generated_by": command,
        "package_version": elastocav.__version__,
        "git_commit": git_commit(ROOT),
        # the code batch 1's 3D runs ran with; later batches: "batches" and each point's record
        "runs_git_commit": BATCH1["runs_git_commit"] if batch is not None else commit,
        "date": _utc_now(),
        "task": TASK,
        "design": {
            "sampler": "scipy.stats.qmc.Sobol(d=8, scramble=True)",
            "seed": SOBOL_SEED,
            "ranges": RANGES,
            "linear": list(LINEAR),
            "skipped": design.skipped,
            "split_rule": "batch 1: index % 3 == 2 -> test; batch 2: every point test",
            "target_droplets": TARGET_DROPLETS,
            "min_droplets": MIN_DROPLETS,
            "point_budget_s": POINT_BUDGET,
            "seeds": SEEDS,
            "spacing_fraction": SPACING_FRACTION,
            "dt_max": DT_MAX,
        },
        "batches": batches,
        "units": UNITS,
        "complete": all(p["result"]["complete"] for p in out_points),
        "points": out_points,
        "check": checks,
    }


#: Batch 3 (2026-12-22): more seeds for the thin TEST points, and their runs with today's solver.
#: The rule depends only on the number of droplets the shipped four seeds cavitated, never on a
#: model's error: a test point gets K = max(4, ceil(4 N_target / N_4)) seeds, N_target = 204
#: (Poisson standard error 7 %), but no more extra seeds than :data:`MORE_SEEDS_CAP` s of one
#: core buy at the point's recorded wall time per seed. (Choosing K from N_4 is sequential
#: sampling: it biases the pooled n by O(1/N), far below its standard error.) Why 7 % and not 5 %:
#: the thin points are the sparse, slow ones (30-90 droplets in 4 seeds, 40-110 s per seed);
#: 5 % would cost about 4x the session's core-hours. The worst-case target of issue 11 (|err| <=
#: 10 % on 20 test points) cannot be told from a perfect model with references at se 15-18 %.
#: Every batch-3 run uses the default solver of its commit, with the far-field correction of the
#: sphere coupling (:data:`MORE_SEEDS_CONFIG`, also in the job's cache key); the new seeds run
#: first, then the shipped seeds 1-4 again, so that a point whose runs all finished is one solver's
#: answer; a shipped run not yet rerun stays in the record, tagged with its solver.
MORE_SEEDS_SE = 0.07
MORE_SEEDS_CAP = 1000.0
MORE_SEEDS_CONFIG = {"far_field_correction": True}
MORE_SEEDS_RULE = (
    "test points only; K = max(4, ceil(4 * 204 / N4)) seeds (N4: cavitated droplets of the shipped "
    f"4 seeds; 204 = Poisson se {MORE_SEEDS_SE:.0%}), extra seeds capped at {MORE_SEEDS_CAP:.0f} s of "
    "one core at the recorded wall time per seed; runs with far_field_correction=True (new seeds "
    "first, then seeds 1-4 rerun)"
)


def freeze_more_seeds(shipped: dict) -> list[dict]:
    """Write each test point's ``seeds_total`` (the rule of :data:`MORE_SEEDS_RULE`, from the
    shipped file's counts) into :data:`DESIGN_FILE`, once."""
    from elastocav.storage import write_json_atomic

    data = json.loads(DESIGN_FILE.read_text())
    if any(b.get("batch") == 3 for b in data.get("batches", [])):
        raise SystemExit(f"{DESIGN_FILE.name} already holds batch 3; it is frozen")
    records = {r["id"]: r for r in shipped["points"]}
    plan = {}
    for point in data["points"]:
        if point["split"] != "test":
            continue
        record = records[point["id"]]
        n4 = record["result"]["cavitated_total"]
        per_seed = record["wall_time"] / len(record["runs"])
        target = (1 / MORE_SEEDS_SE) ** 2
        k = max(SEEDS, math.ceil(SEEDS * target / n4))
        k = min(k, SEEDS + math.floor(MORE_SEEDS_CAP / per_seed))
        point["seeds_total"] = k
        plan[point["id"]] = k
    data.setdefault("batches", []).append(
        {
            "batch": 3,
            "kind": "more seeds for the test points",
            "generated_by": "python bench/reference_ensemble.py --more-seeds",
            "date": _utc_now(),
            "git_commit": git_commit(ROOT),
            "rule": MORE_SEEDS_RULE,
            "seeds_total": plan,
        }
    )
    write_json_atomic(DESIGN_FILE, data)
    return prepare()


def _more_seeds_job(point: dict, seed: int):
    from elastocav.app.sweep import Job

    s = point["settings"]
    return Job(
        TASK,
        point["params"],
        seed=seed,
        options={
            "box": s["box"],
            "grid_spacing": s["grid_spacing"],
            "config": {**s["config"], **MORE_SEEDS_CONFIG},
        },
    )


def more_seeds_jobs(points: list[dict]) -> list:
    """Batch 3's jobs: the new seeds round by round, then the shipped seeds 1-4 again."""
    frozen = [p for p in points if "seeds_total" in p and p["batch"] < 5]
    jobs = []
    for k in range(SEEDS, max((p["seeds_total"] for p in frozen), default=SEEDS)):
        jobs += [_more_seeds_job(p, seeds_of(p)[k]) for p in frozen if k < p["seeds_total"]]
    for k in range(SEEDS):
        jobs += [_more_seeds_job(p, seeds_of(p)[k]) for p in frozen]
    return jobs


def rerun_fit_jobs(points: list[dict]) -> list:
    """The fit points' four seeds again with batch 3's solver (``--more-seeds --rerun-fit``),
    round by round, so that the whole file can become one solver's answer; no choice in it
    depends on a result."""
    fit = [p for p in points if "seeds_total" not in p and p["batch"] < 5]
    return [_more_seeds_job(p, seeds_of(p)[k]) for k in range(SEEDS) for p in fit]


def collect_more_seeds(
    points: list[dict], cache_dir: Path, shipped: dict, command: str, runs_commit: str | None = None
) -> dict:
    """The ensemble file with batch 3 merged in: each point's runs (a fit point's four, a test
    point's frozen ``seeds_total``) are its batch-3 runs
    from the cache where they finished, else its shipped run of that seed (tagged with its
    solver); its statistics are recomputed over all of them (:func:`summarise`)."""
    from elastocav.app.sweep import ResultCache

    cache = ResultCache(cache_dir)
    commit = runs_commit or git_commit(ROOT)
    out = copy.deepcopy(shipped)
    by_id = {p["id"]: p for p in points}
    for record in out["points"]:
        if record.get("batch", 1) >= 5:  # batch 5 has its own seeds and solver settings
            continue
        point = by_id[record["id"]]
        old_commit = record.get("runs_git_commit", BATCH1["runs_git_commit"])
        shipped_runs = {r["seed"]: r for r in record["runs"]}
        runs = []
        for seed in seeds_of(point):
            result = cache.get(_more_seeds_job(point, seed).key())
            if result is not None:
                run = {**_run_record(result), "far_field_correction": True, "git_commit": commit}
            elif seed in shipped_runs:
                run = {"far_field_correction": False, "git_commit": old_commit}
                run.update(shipped_runs[seed])
            else:
                continue
            runs.append(run)
        record["seeds"] = seeds_of(point)
        record["runs"] = runs
        record["result"] = summarise(point, runs)
        record["wall_time"] = float(sum(r["wall_time"] for r in runs))
        record["runs_solver"] = _runs_solver(runs)
        commits = {r["git_commit"] for r in runs}
        record["runs_git_commit"] = commits.pop() if len(commits) == 1 else sorted(commits)
    _replace_batch(
        out,
        {
            "batch": 3,
            "kind": "more seeds for the test points",
            "rule": MORE_SEEDS_RULE,
            "runs_git_commit": commit,
            "date": _utc_now(),
        },
    )
    every_run = [r for record in out["points"] for r in record["runs"]]
    commits = {r["git_commit"] for r in every_run}
    if len(commits) == 1 and all(r["far_field_correction"] for r in every_run):
        out["runs_git_commit"] = commits.pop()
        notes = [
            {**n, "superseded": f"batch 3 ({time.strftime('%Y-%m-%d')}): every run redone"}
            for n in out.get("provenance_notes", [])
        ]
        out["provenance_notes"] = [
            *notes,
            {
                "date": time.strftime("%Y-%m-%d"),
                "note": "Every run of the file was made by batch 3 (--more-seeds --rerun-fit) "
                "with the far-field correction of the sphere coupling, at runs_git_commit; the "
                "earlier kernel-average runs are gone from it. The batches' own runs_git_commit "
                "fields say what their first runs ran with.",
            },
        ]
    return _stamp(out, command)


#: Batch 4 (2026-12-22): every point again in a periodic box. Batch 3's boxes have the paper's
#: no-flux walls, and a box of 4-6 droplet spacings with walls is biased (docs/reference_ensemble.md,
#: "Known flaw 2": on the Fig. 3 set n +7 %, <R> -3.6 % against the same droplets in a periodic
#: box). The rule uses nothing but batch 3's frozen design: each point's seeds (its
#: ``seeds_total``, else :data:`SEEDS`), box, grid spacing and solver (:data:`MORE_SEEDS_CONFIG`)
#: unchanged, boundaries periodic; the seed rounds first (a stopped sweep leaves every point with
#: some seeds), then the box-size check :data:`BOX_CHECK_POINTS`: the first :data:`BOX_CHECK_SEEDS`
#: seeds of each in a periodic box of twice the side (8x the volume, same h), which tells whether
#: the periodic box of the ensemble is large enough. The batch-3 (no-flux) statistics stay in the
#: file beside the periodic ones, so that the wall bias is measured at every point, paired.
PERIODIC_OPTIONS = {"periodic": True}
#: Box-size check: the step/grid check's points (:data:`CHECK_POINTS`: slow, fast, medium quench,
#: chosen 2026-12-15 as cheap ones) and br42, the free_growth model's worst test point of batch 3
#: (a large pressure gap: chosen by a model's error, so it is a check only, never a reference).
BOX_CHECK_POINTS = (*CHECK_POINTS, "br42")
BOX_CHECK_SEEDS = 2
BOX_CHECK_FACTOR = 2
PERIODIC_RULE = (
    "every point; batch 3's seeds, box, grid spacing and solver (far_field_correction=True), "
    "periodic boundaries; seed rounds first, then the box-size check: the first "
    f"{BOX_CHECK_SEEDS} seeds of {', '.join(BOX_CHECK_POINTS)} in a periodic box of "
    f"{BOX_CHECK_FACTOR}x the side"
)


def freeze_periodic() -> list[dict]:
    """Record batch 4's rule (:data:`PERIODIC_RULE`) in :data:`DESIGN_FILE`, once."""
    from elastocav.storage import write_json_atomic

    data = json.loads(DESIGN_FILE.read_text())
    if any(b.get("batch") == 4 for b in data.get("batches", [])):
        return prepare()
    data.setdefault("batches", []).append(
        {
            "batch": 4,
            "kind": "every point in a periodic box, and a box-size check",
            "generated_by": "python bench/reference_ensemble.py --periodic",
            "date": _utc_now(),
            "git_commit": git_commit(ROOT),
            "rule": PERIODIC_RULE,
            "options": PERIODIC_OPTIONS,
            "box_check": {
                "points": list(BOX_CHECK_POINTS),
                "seeds": BOX_CHECK_SEEDS,
                "box_factor": BOX_CHECK_FACTOR,
            },
        }
    )
    write_json_atomic(DESIGN_FILE, data)
    return prepare()


def _periodic_job(point: dict, seed: int, box_factor: int = 1):
    """A point's periodic run: batch 4's job, and that of the fresh batches 5 and 7, whose frozen
    config already holds :data:`MORE_SEEDS_CONFIG` (the merge is then the identity: same key)."""
    from elastocav.app.sweep import Job

    s = point["settings"]
    return Job(
        TASK,
        point["params"],
        seed=seed,
        options={
            "box": s["box"] * box_factor,
            "grid_spacing": s["grid_spacing"],
            "config": {**s["config"], **MORE_SEEDS_CONFIG},
            **PERIODIC_OPTIONS,
        },
    )


def periodic_jobs(points: list[dict]) -> list:
    """Batch 4's jobs: seed rounds over every point of batches 1-4, then the box-size check."""
    points = [p for p in points if p["batch"] < 5]
    most = max(len(seeds_of(p)) for p in points)
    jobs = [
        _periodic_job(p, seeds_of(p)[k])
        for k in range(most)
        for p in points
        if k < len(seeds_of(p))
    ]
    by_id = {p["id"]: p for p in points}
    for pid in BOX_CHECK_POINTS:
        jobs += [
            _periodic_job(by_id[pid], seed, BOX_CHECK_FACTOR)
            for seed in seeds_of(by_id[pid])[:BOX_CHECK_SEEDS]
        ]
    return jobs


def _paired(no_flux: list[dict], periodic: list[dict]) -> dict:
    """Wall effect at one point, paired by seed (same droplets, walls vs periodic): the relative
    change of the pooled count and of the per-seed mean radii, with the standard error of the
    paired per-seed differences."""
    p_by = {r["seed"]: r for r in periodic}
    pairs = [(r, p_by[r["seed"]]) for r in no_flux if r["seed"] in p_by]
    if not pairs:
        return {}
    c_nf = np.array([a["count"] for a, _ in pairs], dtype=float)
    c_p = np.array([b["count"] for _, b in pairs], dtype=float)
    d = c_nf - c_p
    out = {
        "seeds_paired": len(pairs),
        "n": float(d.sum() / c_p.sum()),
        "n_se": float(d.std(ddof=1) * math.sqrt(len(d)) / c_p.sum()) if len(d) > 1 else None,
    }
    both = [(a, b) for a, b in pairs if a["mean_radius"] and b["mean_radius"]]
    if both:
        dr = np.array([a["mean_radius"] / b["mean_radius"] - 1 for a, b in both])
        out["R_mean"] = float(dr.mean())
        out["R_mean_se"] = float(dr.std(ddof=1) / math.sqrt(len(dr))) if len(dr) > 1 else None
    return out


def wall_effect_summary(out: dict) -> str:
    """The numbers docs/reference_ensemble.md quotes for batch 4: the paired wall effect over the
    design (median and range of n and R, the polydispersity with and without walls, how the n
    effect goes with the droplets per box) and the box-size check."""
    points = out["points"]
    dn = np.array([p["wall_effect"]["n"] for p in points])
    dR = np.array([p["wall_effect"]["R_mean"] for p in points])
    per_box = np.array([p["result"]["cavitated_total"] / len(p["runs"]) for p in points])
    poly = [
        np.median([r["polydispersity"] for r in results])
        for results in ([p["no_flux"]["result"] for p in points], [p["result"] for p in points])
    ]
    lines = [
        f"wall effect over {len(points)} points (no-flux / periodic - 1, paired by seed): "
        f"n median {np.median(dn):+.1%} ({dn.min():+.1%} .. {dn.max():+.1%}), "
        f"R median {np.median(dR):+.1%} ({dR.min():+.1%} .. {dR.max():+.1%}); "
        f"std R/<R> median {poly[0]:.3f} no-flux, {poly[1]:.3f} periodic; correlation of the n "
        f"effect with log droplets per box {np.corrcoef(np.log(per_box), dn)[0, 1]:.2f}"
    ]
    for pid, c in out.get("box_check", {}).items():
        ref = next(p for p in points if p["id"] == pid)["result"]
        r, v = c["result"], c["vs_ensemble_box"]
        lines.append(
            f"box check {pid}: {c['box']:.0f} um, {r['cavitated_total']} cavitated; n {v['n']:+.1%} "
            f"(se {r['n_se_poisson']:.1%} + {ref['n_se']:.1%}), R {v['R_mean']:+.1%}, std R/<R> "
            f"{r['polydispersity']:.3f} / {ref['polydispersity']:.3f}"
        )
    return "\n".join(lines)


def collect_periodic(
    points: list[dict], cache_dir: Path, shipped: dict, command: str, runs_commit: str | None = None
) -> dict:
    """The ensemble file with batch 4 merged in: each point's ``runs`` and ``result`` become its
    periodic runs (the same seeds as batch 3); batch 3's no-flux statistics move to ``no_flux``
    (its runs without the radii lists), ``wall_effect`` compares the two paired by seed, and the
    file's ``box_check`` holds the 2x-box runs of :data:`BOX_CHECK_POINTS`."""
    from elastocav.app.sweep import ResultCache

    cache = ResultCache(cache_dir)
    commit = runs_commit or git_commit(ROOT)
    out = copy.deepcopy(shipped)
    by_id = {p["id"]: p for p in points}
    for record in out["points"]:
        if record.get("batch", 1) >= 5:  # periodic from the start, no no-flux twin
            continue
        point = by_id[record["id"]]
        if "no_flux" not in record:  # first merge: keep batch 3's answer beside the new one
            record["no_flux"] = {
                "result": record["result"],
                "runs": [
                    {k: v for k, v in r.items() if k not in ("radii", "cavitation_times")}
                    for r in record["runs"]
                ],
                "runs_git_commit": record["runs_git_commit"],
                "wall_time": record["wall_time"],
            }
        runs = []
        for seed in seeds_of(point):
            result = cache.get(_periodic_job(point, seed).key())
            if result is not None:
                runs.append(
                    {
                        **_run_record(result),
                        "far_field_correction": True,
                        "periodic": True,
                        "git_commit": commit,
                    }
                )
        record["boundaries"] = "periodic"
        record["runs"] = runs
        record["result"] = summarise(point, runs)
        record["wall_time"] = float(sum(r["wall_time"] for r in runs))
        record["runs_solver"] = _runs_solver(runs)
        record["runs_git_commit"] = commit
        nf, pr = record["no_flux"]["result"], record["result"]
        record["wall_effect"] = {
            **_paired(record["no_flux"]["runs"], runs),
            "polydispersity": nf["polydispersity"] / pr["polydispersity"] - 1
            if pr["cavitated_total"]
            else None,
            "note": "no-flux walls / periodic - 1, same seeds and droplets",
        }
    checks = {}
    for pid in BOX_CHECK_POINTS:
        point = by_id[pid]
        seeds = seeds_of(point)[:BOX_CHECK_SEEDS]
        runs = []
        for seed in seeds:
            result = cache.get(_periodic_job(point, seed, BOX_CHECK_FACTOR).key())
            if result is not None:
                runs.append({**_run_record(result), "periodic": True, "git_commit": commit})
        big = {
            **point,
            "settings": {**point["settings"], "box": point["settings"]["box"] * BOX_CHECK_FACTOR},
        }
        summary = summarise(big, runs)
        ref = next(r for r in out["points"] if r["id"] == pid)["result"]
        checks[pid] = {
            "box": big["settings"]["box"],
            "box_factor": BOX_CHECK_FACTOR,
            "seeds": seeds,
            "result": {
                k: summary[k]
                for k in (
                    "n",
                    "n_se",
                    "n_se_poisson",
                    "R_mean",
                    "R_mean_se",
                    "R_mean_se_pooled",
                    "polydispersity",
                    "cavitated_total",
                    "seeds_done",
                )
            },
            "runs": [
                {k: v for k, v in r.items() if k not in ("radii", "cavitation_times")} for r in runs
            ],
            "vs_ensemble_box": {
                "n": summary["n"] / ref["n"] - 1,
                "R_mean": summary["R_mean"] / ref["R_mean"] - 1,
                "polydispersity": summary["polydispersity"] / ref["polydispersity"] - 1,
                "note": "2x-box periodic / the point's periodic reference - 1 (different droplets)",
            },
        }
    out["box_check"] = checks
    out["boundaries"] = "periodic"
    _replace_batch(
        out,
        {
            "batch": 4,
            "kind": "every point in a periodic box, and a box-size check",
            "rule": PERIODIC_RULE,
            "runs_git_commit": commit,
            "date": _utc_now(),
        },
    )
    notes = [n for n in out.get("provenance_notes", []) if "batch 4" not in n.get("note", "")]
    out["provenance_notes"] = [
        *notes,
        {
            "date": time.strftime("%Y-%m-%d"),
            "note": "batch 4 (--periodic): every point's runs and result are now periodic boxes "
            "(same seeds, boxes, h and solver as batch 3, at runs_git_commit); batch 3's no-flux "
            "statistics are kept per point under no_flux, their paired difference under "
            "wall_effect, and the 2x-box check under box_check.",
        },
    ]
    out["runs_git_commit"] = commit
    return _stamp(out, command)


#: Batch 5 (frozen 2026-12-22 evening, before any of its runs): fresh TEST points, never fitted
#: and never looked at while a model was chosen. Batches 1-4's test points were (the buffered
#: cell's form was chosen after its errors at six of them had been seen), so their score is not
#: a clean out-of-sample one; this batch is. The rule depends on nothing a model got wrong:
#:
#: 1. The unused Sobol rows 34-43 of the same sequence (:data:`BATCH5_ROWS`; 39 and 42 are batch 2's
#:    gap points), the pressure mode by a seeded permutation within each eta/m half
#:    (:data:`BATCH5_MODE_SEED`), as batch 2. No row is replaced for its cost (batch 2 replaced two,
#:    which left out the sparse, slow corner): a costly point gets fewer seeds instead.
#: 2. Gap points as batch 2's rule, from rows >= 44: per eta/m half the first row whose point at the
#:    corner of largest gap has gap ratio >= :data:`GAP_RATIO_MIN`.
#: 3. Seeds: K = max(4, ceil(4 x 400 / N_planned)) (400 droplets: Poisson 5 %), but no more than
#:    :data:`BATCH5_COST_CAP` s of one core buy at :func:`estimated_cost` (which read 2-2.5x the
#:    idle machine's wall time in batches 3 and 4); at least 4.
#: 4. Runs as batch 4's: periodic boxes, far-field correction, and the drift term every earlier
#:    batch ran with (``equilibrium_drift="c_sat"``, pinned in the config), so that the whole file
#:    is one solver's answer.
BATCH5_ROWS = (34, 35, 36, 37, 38, 40, 41, 43)
BATCH5_SPARE_ROWS = tuple(range(44, 64))
BATCH5_MODE_SEED = 20261222
#: Estimated cost cap (s of one core, all seeds, :func:`estimated_cost`) of a batch-5 point.
BATCH5_COST_CAP = 1000.0
BATCH5_CONFIG = {**MORE_SEEDS_CONFIG, "equilibrium_drift": "c_sat"}
BATCH5_RULE = (
    "fresh test points: Sobol rows 34-43 not yet used (34-38, 40, 41, 43), the pressure mode by a "
    "seeded permutation within each eta/m half, no row replaced for its cost; plus per eta/m half "
    "the first row >= 44 whose point with independent pressures at the corner of largest gap has "
    "gap ratio >= 2 within the cap; K = max(4, ceil(4 * 400 / N_planned)) seeds, capped at "
    f"{BATCH5_COST_CAP:.0f} s of one core (estimated_cost), at least 4; periodic boxes, "
    "far_field_correction=True, equilibrium_drift='c_sat' (bench/reference_ensemble.py, "
    "design_batch5)"
)


#: Batch 7 (frozen 2026-12-22 evening, before any of its runs): fresh TEST points again, after every
#: earlier test point had been seen -- for judging a correction of the buffered cell chosen on them
#: (bench/cell_burst_candidate.py, committed before this batch ran). Batch 5's rule with the next
#: unused rows: Sobol rows 45, 46, 48-51 (the pressure mode by a seeded permutation within each
#: eta/m half) and, since that correction is about the large-gap points, per eta/m half the first
#: TWO rows >= 52 whose point at the corner of largest gap has gap ratio >= 2 within the cap; seeds,
#: solver and boxes as batch 5.
BATCH7_ROWS = (45, 46, 48, 49, 50, 51)
BATCH7_SPARE_ROWS = tuple(range(52, 64))
BATCH7_MODE_SEED = 20261223
BATCH7_RULE = (
    "fresh test points: Sobol rows 45, 46, 48-51, the pressure mode by a seeded permutation within "
    "each eta/m half, no row replaced for its cost; plus per eta/m half the first two rows >= 52 "
    "whose point with independent pressures at the corner of largest gap has gap ratio >= 2 within "
    f"the cap; seeds, boxes and solver as batch 5 (cap {BATCH5_COST_CAP:.0f} s) "
    "(bench/reference_ensemble.py, design_batch7)"
)


def design_batch7(first_index: int) -> list[dict]:
    """The points of batch 7 (:data:`BATCH7_RULE`); all TEST."""
    return _design_fresh(first_index, BATCH7_ROWS, BATCH7_SPARE_ROWS, BATCH7_MODE_SEED, 2, 7)


def _batch5_seeds(params: Parameters, s: dict) -> int:
    """Seeds of a batch-5 point (rule 3 of :data:`BATCH5_RULE`)."""
    k = max(SEEDS, math.ceil(SEEDS * TARGET_DROPLETS / s["planned_droplets"]))
    per_seed = estimated_cost(params, s, s["droplets_per_seed"])
    return max(SEEDS, min(k, math.floor(BATCH5_COST_CAP / per_seed)))


def design_batch5(first_index: int) -> list[dict]:
    """The points of batch 5 (:data:`BATCH5_RULE`) with their settings and seeds; all TEST."""
    return _design_fresh(first_index, BATCH5_ROWS, BATCH5_SPARE_ROWS, BATCH5_MODE_SEED, 1, 5)


def _design_fresh(
    first_index: int, fresh_rows, spare_rows, mode_seed: int, gaps_per_half: int, batch: int
) -> list[dict]:
    """Fresh test points: ``fresh_rows`` with the pressure mode by a seeded permutation within
    each eta/m half, plus per half the first ``gaps_per_half`` rows of ``spare_rows`` whose point
    at the corner of largest gap has gap ratio >= :data:`GAP_RATIO_MIN` within the cost cap; the
    seeds of :func:`_batch5_seeds`, batch 5's solver config. Skipped rows go to
    ``design_batch5.skipped``."""
    sobol = qmc.Sobol(d=len(RANGES), scramble=True, seed=SOBOL_SEED).random(64)

    def half_of(row):
        return "low" if _scale(sobol[row])["eta_over_m_per_E"] < ETA_SPLIT else "high"

    rng = np.random.default_rng(mode_seed)
    chosen = []  # (row, unit-cube point, independent, role)
    for half in ("low", "high"):
        rows = [row for row in fresh_rows if half_of(row) == half]
        flags = rng.permutation(np.arange(len(rows)) < len(rows) // 2)
        for row, independent in zip(rows, flags, strict=True):
            chosen.append((row, sobol[row], bool(independent), f"sobol row {row}, eta/m {half}"))
    for half in ("low", "high"):
        found = 0
        for row in spare_rows:
            if half_of(row) != half or found == gaps_per_half:
                continue
            u = sobol[row].copy()
            u[list(RANGES).index("P_cav_min_per_E")] = 1.0
            u[list(RANGES).index("P_inf_per_P_cav_min")] = 0.0
            params = _breakage_point(_scale(u), True)
            if (
                _infeasible(params) is None
                and _point_cost(params) <= BATCH5_COST_CAP
                and gap_ratio(params) >= GAP_RATIO_MIN
            ):
                chosen.append((row, u, True, f"gap point, sobol row {row}, eta/m {half}"))
                found += 1
    points = []
    for row, u, independent, role in sorted(chosen, key=lambda c: c[0]):
        params = _breakage_point(_scale(u), independent)
        why = _infeasible(params)
        if why is not None:
            design_batch5.skipped.append({"sobol_row": row, "reason": why})
            continue
        s = settings(params, predictions(params))
        s["config"] = {**s["config"], **BATCH5_CONFIG}
        points.append(
            {
                "kind": "breakage",
                "pressures": "independent" if independent else "scaled",
                "params": params,
                "sobol_row": row,
                "unit_cube": [float(x) for x in u],
                "batch": batch,
                "role": role,
                "gap_ratio_absorber": gap_ratio(params),
                "settings": s,
                "seeds_total": _batch5_seeds(params, s),
            }
        )
    for i, point in enumerate(points):
        point["index"] = first_index + i
        point["id"] = f"br{point['sobol_row']:02d}"
        point["split"] = "test"
    return points


design_batch5.skipped = []


def freeze_batch5(batch: int = 5) -> list[dict]:
    """Append fresh batch ``batch`` (5: :func:`design_batch5`, 7: :func:`design_batch7`) to
    :data:`DESIGN_FILE`, once."""
    from elastocav.storage import write_json_atomic

    data = json.loads(DESIGN_FILE.read_text())
    if any(b.get("batch") == batch for b in data.get("batches", [])):
        return prepare()
    design_batch5.skipped = []
    designer = {5: design_batch5, 7: design_batch7}[batch]
    new = designer(first_index=len(data["points"]))
    data["points"] += [{**p, "params": p["params"].to_dict()} for p in new]
    data["batches"].append(
        {
            "batch": batch,
            "kind": "fresh test points",
            "generated_by": "python bench/reference_ensemble.py --fresh"
            + ("" if batch == 5 else f" --fresh-batch {batch}"),
            "date": _utc_now(),
            "git_commit": git_commit(ROOT),
            "rule": {5: BATCH5_RULE, 7: BATCH7_RULE}[batch],
            "split": "test (every point)",
            "skipped": design_batch5.skipped,
            "seeds_total": {p["id"]: p["seeds_total"] for p in new},
        }
    )
    write_json_atomic(DESIGN_FILE, data)
    return prepare()


def batch5_jobs(points: list[dict], batch: int = 5) -> list:
    """A fresh batch's jobs, seed round by seed round (a stopped sweep leaves every point some
    seeds)."""
    fresh = [p for p in points if p["batch"] == batch]
    most = max((len(seeds_of(p)) for p in fresh), default=0)
    return [
        _periodic_job(p, seeds_of(p)[k]) for k in range(most) for p in fresh if k < len(seeds_of(p))
    ]


#: Batch 6 (frozen 2026-12-22 evening, before any of its runs): more seeds for every point, so
#: that each reaches the standard error of n issue 11 asks for (below 5 %). Batches 3 and 5 sized
#: the test points for 7 % and 5 % Poisson; the fit points kept four seeds (se 5-15 %). The rule
#: uses the shipped file's statistics only, never a model's error: a point with K seeds and
#: standard error se (seed scatter floored by Poisson) gets K6 = max(K, ceil(K (se / 0.05)^2))
#: seeds, but no more extra seeds than :data:`BATCH6_CAP` s of one core buy at its recorded wall
#: time per seed. The new seeds run as the point's earlier periodic runs (:func:`_periodic_job`),
#: test points first, round by round, on two local workers. A point is
#: merged only when all its new seeds finished (else it keeps its record, and the file says so).
#: Sequential sampling again: the bias is O(1/N), far below the standard error.
BATCH6_SE = 0.05
BATCH6_CAP = 1300.0
BATCH6_RULE = (
    "every point; K6 = max(K, ceil(K * (se / 0.05)^2)) seeds (K, se: the shipped seeds and "
    f"relative standard error of n), extra seeds capped at {BATCH6_CAP:.0f} s of one core at the "
    "recorded wall time per seed; the point's own periodic job (batch 4's or batch 5's); test "
    "points first; a point is merged only when all its seeds finished"
)


def batch6_seed_counts(shipped: dict) -> dict[str, int]:
    """K6 per point id (:data:`BATCH6_RULE`) from the shipped file's statistics."""
    out = {}
    for record in shipped["points"]:
        k, se = len(record["runs"]), record["result"]["n_se"]
        want = max(k, math.ceil(k * (se / BATCH6_SE) ** 2)) if se else k
        per_seed = record["wall_time"] / k
        out[record["id"]] = min(want, k + math.floor(BATCH6_CAP / per_seed))
    return out


def _seeds6(point: dict, k6: int) -> list[int]:
    return seeds_of({**point, "seeds_total": k6})


def freeze_batch6(shipped: dict) -> list[dict]:
    """Record batch 6's seed counts (:func:`batch6_seed_counts`) in :data:`DESIGN_FILE`, once."""
    from elastocav.storage import write_json_atomic

    data = json.loads(DESIGN_FILE.read_text())
    if not any(b.get("batch") == 6 for b in data.get("batches", [])):
        counts = batch6_seed_counts(shipped)
        data["batches"].append(
            {
                "batch": 6,
                "kind": "more seeds for every point (se of n below 5 %)",
                "generated_by": "python bench/reference_ensemble.py --more-seeds-all",
                "date": _utc_now(),
                "git_commit": git_commit(ROOT),
                "rule": BATCH6_RULE,
                "seeds_total": counts,
                "inputs": {
                    r["id"]: {
                        "K": len(r["runs"]),
                        "se": r["result"]["n_se"],
                        "wall_per_seed_s": r["wall_time"] / len(r["runs"]),
                    }
                    for r in shipped["points"]
                },
            }
        )
        write_json_atomic(DESIGN_FILE, data)
    return prepare()


def batch6_counts() -> dict[str, int]:
    data = json.loads(DESIGN_FILE.read_text())
    return next(b for b in data["batches"] if b["batch"] == 6)["seeds_total"]


def batch6_jobs(points: list[dict], shipped: dict) -> list:
    """Batch 6's new seeds: test points' rounds first, then the fit points'."""
    counts = batch6_counts()
    have = {r["id"]: len(r["runs"]) for r in shipped["points"]}
    jobs = []
    for split in ("test", "fit"):  # batch 7 came later: not in batch 6's counts
        sel = [p for p in points if p["split"] == split and p["id"] in counts]
        for k in range(max(counts.values())):
            jobs += [
                _periodic_job(p, _seeds6(p, counts[p["id"]])[k])
                for p in sel
                if have[p["id"]] <= k < counts[p["id"]]
            ]
    return jobs


def collect_batch6(
    points: list[dict], cache_dir: Path, shipped: dict, command: str, runs_commit: str | None = None
) -> dict:
    """The file with batch 6 merged in: a point whose new seeds all finished gets them appended
    to its runs and its statistics recomputed over all of them; the others stay as they were."""
    from elastocav.app.sweep import ResultCache

    cache = ResultCache(cache_dir)
    commit = runs_commit or git_commit(ROOT)
    counts = batch6_counts()
    out = copy.deepcopy(shipped)
    by_id = {p["id"]: p for p in points}
    merged, left = [], []
    for record in out["points"]:
        if record["id"] not in counts:  # a later batch
            continue
        point = by_id[record["id"]]
        k6 = counts[record["id"]]
        seeds = _seeds6(point, k6)
        new = seeds[len(record["runs"]) :]
        results = [cache.get(_periodic_job(point, seed).key()) for seed in new]
        if not new:  # already at the target
            continue
        if any(r is None for r in results):
            left.append(record["id"])
            continue
        runs = record["runs"] + [
            {**_run_record(r), "far_field_correction": True, "periodic": True, "git_commit": commit}
            for r in results
        ]
        record["seeds"] = seeds
        record["runs"] = runs
        record["result"] = summarise({**point, "seeds_total": k6}, runs)
        record["wall_time"] = float(sum(r["wall_time"] for r in runs))
        record["runs_solver"] = _runs_solver(runs)
        commits = {r["git_commit"] for r in runs}
        record["runs_git_commit"] = commits.pop() if len(commits) == 1 else sorted(commits)
        record["seeds_batch6"] = {"before": len(seeds) - len(new), "added": len(new)}
        merged.append(record["id"])
    # the box-size check's comparison, redone against the references with the new seeds
    for pid, check in out.get("box_check", {}).items():
        ref = next(r for r in out["points"] if r["id"] == pid)["result"]
        res = check["result"]
        check["vs_ensemble_box"].update(
            {
                "n": res["n"] / ref["n"] - 1,
                "R_mean": res["R_mean"] / ref["R_mean"] - 1,
                "polydispersity": res["polydispersity"] / ref["polydispersity"] - 1,
                "reference": "the point's periodic reference with batch 6's seeds",
            }
        )
    _replace_batch(
        out,
        {
            "batch": 6,
            "kind": "more seeds for every point (se of n below 5 %)",
            "rule": BATCH6_RULE,
            "runs_git_commit": commit,
            "date": _utc_now(),
            "merged": merged,
            "not_merged": left,
        },
    )
    return _stamp(out, command)


def _main_batch6(args) -> None:
    from elastocav.storage import write_json_atomic

    shipped = json.loads(args.out.read_text())
    points = freeze_batch6(shipped)
    jobs = batch6_jobs(points, shipped)
    print(f"batch 6: {len(jobs)} jobs", flush=True)
    if args.dry_run:
        return
    if not args.collect:
        from elastocav.app.sweep import run_sweep

        for o in run_sweep(jobs, cache_dir=args.cache, max_workers=2, progress=True):
            if not o.ok:
                print(f"FAILED {o.job.params} seed {o.job.seed}: {o.error}", file=sys.stderr)
        return
    command = "python bench/reference_ensemble.py --more-seeds-all --collect"
    content = collect_batch6(points, args.cache, shipped, command, args.runs_commit)
    write_json_atomic(args.out, content)
    print(f"wrote {args.out}; not merged: {content['batches'][-1]['not_merged']}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dry-run", action="store_true", help="print the design and its cost")
    parser.add_argument(
        "--collect", action="store_true", help="write the file from the cache only (no runs)"
    )
    parser.add_argument(
        "--redesign", action="store_true", help=f"recompute the frozen design ({DESIGN_FILE.name})"
    )
    parser.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="folder of the run cache (default: $ELASTOCAV_CACHE_DIR, else $XDG_CACHE_HOME/elastocav "
        "or ~/.cache/elastocav, then /reference_ensemble)",
    )
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument(
        "--runs-commit", default=None, help="git commit the cached runs were made with (--collect)"
    )
    parser.add_argument(
        "--extend", action="store_true", help="append batch 2 to the frozen design, once"
    )
    parser.add_argument(
        "--batch",
        type=int,
        default=None,
        help="run (or collect) only this batch and merge it into the existing --out file",
    )
    parser.add_argument(
        "--more-seeds",
        action="store_true",
        help="batch 3: more seeds for the thin test points (frozen once), run, merge into --out",
    )
    parser.add_argument(
        "--rerun-fit",
        action="store_true",
        help="with --more-seeds: also rerun the fit points' four seeds with batch 3's solver",
    )
    parser.add_argument(
        "--periodic",
        action="store_true",
        help="batch 4: every point in a periodic box and a box-size check, run, merge into --out",
    )
    parser.add_argument(
        "--fresh",
        action="store_true",
        help="batch 5: fresh test points (frozen once), run; with --collect merge into --out",
    )
    parser.add_argument(
        "--fresh-batch", type=int, default=5, choices=(5, 7), help="with --fresh: which batch"
    )
    parser.add_argument("--workers", type=int, default=1, help="local workers of a --fresh run")
    parser.add_argument(
        "--more-seeds-all",
        action="store_true",
        help="batch 6: more seeds for every point (se of n below 5 %%); with --collect merge",
    )
    args = parser.parse_args(argv)
    if args.cache is None:
        args.cache = default_cache_dir()
    if args.more_seeds_all:
        return _main_batch6(args)
    if args.fresh:
        return _main_fresh(args)
    if args.periodic:
        return _main_periodic(args)
    if args.more_seeds:
        return _main_more_seeds(args)
    points = extend_design() if args.extend else prepare(args.redesign)
    points = [p for p in points if p["batch"] < 5]  # batch 5: --fresh
    if args.batch is not None:
        if not any(p["batch"] == args.batch for p in points):
            raise SystemExit(f"--batch {args.batch}: the design has no such batch")
        selected = [p for p in points if p["batch"] == args.batch]
    else:
        selected = points
    if args.dry_run or args.collect:  # (a run computes them after its jobs)
        for point in selected:
            point["predictions"] = predictions(point["params"])
    total = 0.0
    for p in selected:
        s, q = p["settings"], p["params"]
        cost = SEEDS * estimated_cost(q, s, s["droplets_per_seed"])
        total += cost
        pred = p.get("predictions", {})
        si = pred.get("si", {}).get("n", math.nan)
        red = pred.get("reduced", {}).get("n", math.nan)
        print(
            f"{p['id']:>22} {p['split']:4} a={q.alpha:.2e} eta/m/E={q.eta_over_m / q.E:.2e} "
            f"E={q.E:.3g} Pc={q.P_cav_min:.3g} Pi={q.P_inf:.3g} m={q.m:.2e} Rc={q.R_cav:.2f} "
            f"D={q.D:.3g} | nSI={si:.3g} nred={red:.3g} L={s['box']:.4g} h={s['grid_spacing']} "
            f"sites={s['sites_per_seed']:.0f} dtmax={s['config']['dt_max']} N={s['planned_droplets']} cost~{cost:.0f}s",
            flush=True,
        )
    print(f"skipped Sobol rows: {design.skipped}")
    print(f"estimated total: {total / 60:.0f} min ({len(selected)} points x {SEEDS} seeds)")
    if args.dry_run:
        return
    from elastocav.storage import write_json_atomic

    command = "python bench/reference_ensemble.py" + (" --collect" if args.collect else "")
    if args.batch is not None:
        command += f" --batch {args.batch}"
    if not args.collect:
        # seed rounds, then the step/grid check (batch 1's points)
        jobs = jobs_of(selected)
        if args.batch in (None, 1):
            jobs += [job for _, _, job in check_jobs(selected)]
        _run_jobs(jobs, args.cache)
    if not args.collect:  # after the runs: the fast models' answers for the file
        for point in selected:
            point["predictions"] = predictions(point["params"])
    previous = json.loads(args.out.read_text()) if args.batch and args.out.exists() else None
    content = collect(
        points, args.cache, command, args.runs_commit, previous=previous, batch=args.batch
    )
    write_json_atomic(args.out, content)
    print(f"wrote {args.out}")


def _main_more_seeds(args) -> None:
    from elastocav.storage import write_json_atomic

    shipped = json.loads(args.out.read_text())
    points = prepare()
    if not any("seeds_total" in p for p in points):
        points = freeze_more_seeds(shipped)
    frozen = [p for p in points if "seeds_total" in p]
    for p in frozen:
        print(f"{p['id']:>22}: {p['seeds_total']} seeds", flush=True)
    command = "python bench/reference_ensemble.py --more-seeds" + (
        " --collect" if args.collect else ""
    )
    if not args.collect:
        jobs = more_seeds_jobs(points) + (rerun_fit_jobs(points) if args.rerun_fit else [])
        _run_jobs(jobs, args.cache)
    write_json_atomic(
        args.out, collect_more_seeds(points, args.cache, shipped, command, args.runs_commit)
    )
    print(f"wrote {args.out}")


def _main_periodic(args) -> None:
    from elastocav.storage import write_json_atomic

    points = freeze_periodic()
    jobs = periodic_jobs(points)
    print(f"batch 4: {len(jobs)} jobs", flush=True)
    if not args.collect:
        _run_jobs(jobs, args.cache)
        return  # the file is written by --collect (--runs-commit: the commit the runs ran at)
    shipped = json.loads(args.out.read_text())
    command = "python bench/reference_ensemble.py --periodic --collect"
    content = collect_periodic(points, args.cache, shipped, command, args.runs_commit)
    write_json_atomic(args.out, content)
    print(f"wrote {args.out}")
    print(wall_effect_summary(content))


def collect_batch5(
    points: list[dict],
    cache_dir: Path,
    shipped: dict,
    command: str,
    runs_commit: str | None = None,
    batch: int = 5,
) -> dict:
    """The ensemble file with batch 5's points appended (or replaced, on a second collect): each
    with its periodic runs from the cache, its statistics (:func:`summarise`) and the fast models'
    answers at it (:func:`predictions`); the earlier points stay as they are."""
    from elastocav.app.sweep import ResultCache

    cache = ResultCache(cache_dir)
    commit = runs_commit or git_commit(ROOT)
    out = copy.deepcopy(shipped)
    out["points"] = [r for r in out["points"] if r.get("batch", 1) != batch]
    for point in (p for p in points if p["batch"] == batch):
        runs = []
        for seed in seeds_of(point):
            result = cache.get(_periodic_job(point, seed).key())
            if result is not None:
                runs.append(
                    {
                        **_run_record(result),
                        "far_field_correction": True,
                        "periodic": True,
                        "git_commit": commit,
                    }
                )
        out["points"].append(
            {
                "id": point["id"],
                "index": point["index"],
                "kind": point["kind"],
                "split": point["split"],
                "pressures": point["pressures"],
                "sobol_row": point["sobol_row"],
                "batch": batch,
                "role": point["role"],
                "unit_cube": point["unit_cube"],
                "gap_ratio_absorber": point["gap_ratio_absorber"],
                "params": point["params"].to_dict(),
                "settings": point["settings"],
                "seeds": seeds_of(point),
                "seeds_total": point["seeds_total"],
                "boundaries": "periodic",
                "result": summarise(point, runs),
                "predictions": predictions(point["params"]),
                "wall_time": float(sum(r["wall_time"] for r in runs)),
                "runs": runs,
                "runs_solver": _runs_solver(runs),
                "runs_git_commit": commit,
            }
        )
    _replace_batch(
        out,
        {
            "batch": batch,
            "kind": "fresh test points",
            "rule": {5: BATCH5_RULE, 7: BATCH7_RULE}[batch],
            "points": sum(p["batch"] == batch for p in points),
            "runs_git_commit": commit,
            "date": _utc_now(),
        },
    )
    tag = f"batch {batch}"
    notes = [n for n in out.get("provenance_notes", []) if tag not in n.get("note", "")]
    out["provenance_notes"] = [
        *notes,
        {
            "date": time.strftime("%Y-%m-%d"),
            "note": f"{tag} (--fresh): fresh test points, periodic boxes, the solver of batch 4 "
            "(far-field correction, equilibrium_drift='c_sat' pinned in each point's config) at "
            "the batch's runs_git_commit; no model was fitted to or chosen on them.",
        },
    ]
    return _stamp(out, command)


def _main_fresh(args) -> None:
    from elastocav.storage import write_json_atomic

    batch = args.fresh_batch
    points = freeze_batch5(batch)
    fresh = [p for p in points if p["batch"] == batch]
    for p in fresh:
        s = p["settings"]
        cost = len(seeds_of(p)) * estimated_cost(p["params"], s, s["droplets_per_seed"])
        print(
            f"{p['id']} {p['pressures']:11} {p['role']}: box {s['box']:.4g} um, h "
            f"{s['grid_spacing']}, {len(seeds_of(p))} seeds x {s['droplets_per_seed']:.0f} "
            f"droplets, cost ~{cost:.0f} s",
            flush=True,
        )
    jobs = batch5_jobs(points, batch)
    print(f"batch {batch}: {len(jobs)} jobs", flush=True)
    if args.dry_run:
        return
    if not args.collect:
        from elastocav.app.sweep import run_sweep

        for o in run_sweep(jobs, cache_dir=args.cache, max_workers=args.workers, progress=True):
            if not o.ok:
                print(f"FAILED {o.job.params} seed {o.job.seed}: {o.error}", file=sys.stderr)
        return  # the file is written by --collect (--runs-commit: the commit the runs ran at)
    shipped = json.loads(args.out.read_text())
    command = "python bench/reference_ensemble.py --fresh --collect" + (
        "" if batch == 5 else f" --fresh-batch {batch}"
    )
    content = collect_batch5(points, args.cache, shipped, command, args.runs_commit, batch)
    write_json_atomic(args.out, content)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    sys.exit(main())
