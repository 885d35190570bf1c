"""Helpers shared by the figure scripts: atomic writes of figures and data, and 3D sweeps."""

from __future__ import annotations

import contextvars
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from elastocav.app.sweep import Job, run_sweep
from elastocav.parameters import Parameters
from elastocav.progress import progress_enabled
from elastocav.storage import (
    PARAMETER_UNITS,
    savefig_atomic,
    to_json_compatible,
    write_json_atomic,
    write_text_atomic,
)

__all__ = [
    "PROGRESS",
    "SIMULATE_TASK",
    "box_for_density",
    "density_and_error",
    "mean_and_error",
    "plain_log_ticks",
    "run_simulations",
    "save_figure",
    "show_progress",
    "write_csv",
    "write_json",
]

#: Address of a dask.distributed scheduler for the 3D sweeps (None: local processes); set by
#: :func:`elastocav.paper_figures.run_figures` for the figures it draws.
SCHEDULER: contextvars.ContextVar[str | None] = contextvars.ContextVar("scheduler", default=None)
#: Whether the 3D sweeps show a progress bar (True/False, None: when stderr is a terminal); set by
#: :func:`elastocav.paper_figures.run_figures`.
PROGRESS: contextvars.ContextVar[bool | None] = contextvars.ContextVar("progress", default=False)


def show_progress() -> bool:
    """Whether the figure being drawn shows progress bars for its runs."""
    return progress_enabled(PROGRESS.get())


#: Sweep task of one 3D run (see :func:`elastocav.paper_figures._tasks.simulate_density`).
SIMULATE_TASK = "elastocav.paper_figures._tasks:simulate_density"


def pyplot():
    """matplotlib.pyplot on the Agg backend (figures are files, never windows)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plain_log_ticks(axis, ticks: Sequence[float]) -> None:
    """Label a log ``axis`` at ``ticks`` with plain numbers (50, 100, 200) and no minor labels,
    where matplotlib's 3x10^0, 4x10^0 minor labels would crowd a short range."""
    from matplotlib.ticker import NullFormatter, ScalarFormatter  # lazy: matplotlib is heavy

    axis.set_ticks(list(ticks))
    axis.set_major_formatter(ScalarFormatter())
    axis.set_minor_formatter(NullFormatter())


def save_figure(fig, out: Path, name: str, dpi: int = 100) -> Path:
    """Write ``name``.png and ``name``.pdf atomically (complete or absent); returns the PNG path."""
    for suffix in (".png", ".pdf"):
        savefig_atomic(fig, out / f"{name}{suffix}", dpi=dpi)
    return out / f"{name}.png"


#: Unit of each quantity key of the figure JSON files: the same key means the same quantity in
#: every file and at any depth. Keys ending in a unit (``box_um``, ``g_Breakage_Pa``, ...) carry it
#: in their name (:data:`_SUFFIX_UNITS`); ``x`` has the unit of the parameter its dict ``varied``;
#: parameter dicts (``parameters``, ``base_parameters``, ``parameters_<label>``) have
#: :data:`~elastocav.storage.PARAMETER_UNITS`, listed as ``units["parameters"]``.
JSON_UNITS: dict[str, str] = {
    # densities of cavitated droplets
    **dict.fromkeys(
        (
            "n_sim",
            "n_theory",
            "n_dynamic",
            "n_sim_mean",
            "n_sim_sem",
            "n_sim_error_bar",
            "n_theory_at_E_sim",
            "n_target_at_E_inverse",
            "density",
            "densities",
        ),
        "1/um^3",
    ),
    # radii
    **dict.fromkeys(
        (
            "R_mean",
            "R_std",
            "R_mean_at_t_final",
            "R_std_at_t_final",
            "R_growth_law_at_t_final",
            "R_max_small",
            "R_theory_n_equals_m",
            "R_sim_mean",
            "R_sim_sem",
            "R_theory",
            "R_growth_law_at_sim_density",
            "final_radii",
            "spacing",
            "box_range",
        ),
        "um",
    ),
    **dict.fromkeys(("snapshot_times", "onset_times"), "s"),
    **dict.fromkeys(("alpha", "voronoi_alpha"), "1/(s nu)"),
    "eta_over_m_E": "um^3",  # eta/m in units of E
    # dimensionless numbers and counts
    **dict.fromkeys(
        (
            "conservation_error",
            "conservation_error_max",
            "nucleated",
            "cavitated",
            "count",
            "counts_per_seed",
            "cavitated_at_snapshots",
            "first_generation",
            "second_generation",
            "grew_past_5_ell",
            "segments",
            "seed",
            "seeds",
            "nucleation_seed",
            "alpha_factor",
            "g_bins",
            "r_scaled",
            "g",
            "ratio_theory_over_sim",
            "ratio_dynamic_over_sim",
            "ratio_theory_over_sim_median",
            "polydispersity_mean",
            "polydispersity_sem",
            "voronoi_correlation",
            "slope_log_n_log_Rcav_sim",
            "slope_log_n_log_Rcav_theory",
        ),
        "1",
    ),
}
#: Unit suffixes of key names (longest first).
_SUFFIX_UNITS = (
    ("_Pa_um3", "Pa um^3"),
    ("_per_um3", "1/um^3"),
    ("_per_s", "1/s"),
    ("_um", "um"),
    ("_Pa", "Pa"),
    ("_s", "s"),
)


def _key_unit(key: str) -> str | None:
    if key in JSON_UNITS:
        return JSON_UNITS[key]
    return next((u for suffix, u in _SUFFIX_UNITS if key.endswith(suffix)), None)


def json_units(data: dict) -> dict[str, object]:
    """Unit of every quantity key in ``data`` (at any depth; rules at :data:`JSON_UNITS`).

    Keys by name; ``x`` by dotted path (``"A.x"``: its unit depends on the panel); parameter dicts
    as ``units["parameters"]``; a ``solver_config`` by dotted path, with the 3D result's units.
    """
    units: dict[str, object] = {}

    def walk(value, path: str) -> None:
        if isinstance(value, dict):
            for key, item in value.items():
                key = str(key)
                if "parameters" in key and isinstance(item, dict):
                    units["parameters"] = dict(PARAMETER_UNITS)
                    continue
                if key == "solver_config" and isinstance(item, dict):
                    # a SolverConfig as a dict: the 3D result's units of its config
                    from elastocav.validation.results import (
                        SimulationResult,
                    )  # lazy: numba, 3D figures only

                    for field, unit in SimulationResult.UNITS.items():
                        if field.startswith("config.") and field[7:] in item:
                            units[f"{path}solver_config.{field[7:]}"] = unit
                    continue
                if key == "x" and value.get("varied") in PARAMETER_UNITS:
                    units[f"{path}{key}"] = PARAMETER_UNITS[value["varied"]]
                elif (unit := _key_unit(key)) is not None:
                    units[key] = unit
                walk(item, f"{path}{key}.")
        elif isinstance(value, (list, tuple)):
            for item in value:
                walk(item, path)

    walk(data, "")
    return units


def write_json(path: Path, data: dict) -> None:
    """Atomic, standards-compliant JSON (NaN and infinities as ``null``) with the key ``"units"``
    (:func:`json_units`)."""
    data = to_json_compatible(data)
    write_json_atomic(path, {**data, "units": json_units(data)})


#: Significant digits of the floats in the CSVs: the figures' data come from solvers with relative
#: tolerances of 1e-6 or coarser (theory root finding, ODE rtol), so 7 digits carry all that is known.
CSV_DIGITS = 7


def write_csv(path: Path, columns: dict[str, Sequence[float]]) -> None:
    """Atomic CSV of equal-length columns with a header line of their names.

    Integer columns (counts, panel indices) are written as integers, floats with
    :data:`CSV_DIGITS` significant digits, missing values as ``nan``.
    """
    bad = [name for name in columns if not name or any(c in name for c in ", ")]
    if bad:
        raise ValueError(f"CSV column names {bad}: allowed are names without spaces or commas")
    formatted = []
    for values in columns.values():
        array = np.asarray(values)
        if array.dtype.kind in "iub":
            formatted.append([str(int(v)) for v in array])
        else:
            formatted.append([f"{float(v):.{CSV_DIGITS}g}" for v in array.astype(float)])
    lengths = {len(f) for f in formatted}
    if len(lengths) > 1:
        raise ValueError(f"CSV columns of {path.name} differ in length: {sorted(lengths)}")
    lines = [",".join(columns)] + [",".join(row) for row in zip(*formatted, strict=True)]
    write_text_atomic(path, "\n".join(lines) + "\n")


def box_for_density(n_expected: float, count: float, spacing: float, lo: float, hi: float) -> float:
    """Box side (um, a multiple of ``spacing``, clipped to [lo, hi]) holding ``count`` droplets at
    density ``n_expected`` (1/um^3)."""
    L = (count / n_expected) ** (1.0 / 3.0) if n_expected > 0 else hi
    L = min(max(L, lo), hi)
    return spacing * math.ceil(L / spacing)


def run_simulations(
    points: Sequence[tuple[Parameters, float]],
    seeds: Sequence[int],
    *,
    spacing: float,
    cache_dir: Path,
    t_end_factor: float = 1.0,
    keep_history: bool = False,
    max_workers: int = 2,
) -> list[list[dict]]:
    """3D runs of every (parameters, box side) point for every seed, through the sweep cache.

    Returns, per point, the list of the task's result dicts (one per seed; a failed job raises).
    """
    jobs = [
        Job(
            SIMULATE_TASK,
            params,
            seed=int(seed),
            options={
                "box": float(L),
                "grid_spacing": float(spacing),
                "t_end_factor": float(t_end_factor),
                "keep_history": bool(keep_history),
            },
        )
        for params, L in points
        for seed in seeds
    ]
    outcomes = run_sweep(
        jobs,
        cache_dir=cache_dir,
        scheduler=SCHEDULER.get(),
        max_workers=max_workers,
        progress=show_progress(),
    )
    failed = [o.error for o in outcomes if not o.ok]
    if failed:
        raise RuntimeError(f"{len(failed)} simulation(s) failed; first: {failed[0]}")
    k = len(seeds)
    return [[o.result for o in outcomes[i * k : (i + 1) * k]] for i in range(len(points))]


def mean_and_error(values: Sequence[float]) -> tuple[float, float]:
    """Mean and standard error of the mean over seeds (error NaN for fewer than two values)."""
    v = np.asarray([x for x in values if x is not None and np.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan, math.nan
    err = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan
    return float(v.mean()), err


def density_and_error(runs: Sequence[dict]) -> tuple[float, float, float]:
    """Density n of cavitated droplets over seeds with an error bar that does not vanish by chance.

    Returns the mean of n over the seeds (1/um^3), its seed-to-seed standard error, and the error
    bar the figures draw: the larger of that standard error and the Poisson error sqrt(N)/V of the
    pooled count N in the pooled volume V. Two seeds with equal counts have a standard error of 0,
    but the count is still a random number; the Poisson error is its size for independent droplets
    (cavitation suppression makes counts more regular, so it is an upper estimate there).
    """
    n, sem = mean_and_error([r["n"] for r in runs])
    count = sum(r["count"] for r in runs)
    volume = sum(r["box"] ** 3 for r in runs)
    poisson = math.sqrt(max(count, 1)) / volume if volume > 0 else math.nan
    bar = poisson if not math.isfinite(sem) else max(sem, poisson)
    return n, sem, bar
