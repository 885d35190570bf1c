"""Run a scene with the cheapest model that delivers its observables at its accuracy.

Three models, from cheap to expensive:

* ``theory`` -- the SI's analytic theory (:mod:`elastocav.theory`): density and final radius, and
  the polydispersity with the density models that predict it (``free_growth`` and ``cell``:
  Eqs. [A5e]-[A5p]; ``absorber``: the constant of its Eq. [A5]; not the SI theory ``si``); the
  density model ``cell`` runs the cell model with uptake for its n (tens to hundreds of ms);
* ``reduced`` -- the radial cell model (:mod:`elastocav.reduced`): density, final radius, growth
  curve of the cavitated droplets, generations of multi-rate protocols;
* ``3d`` -- the many-droplet solver (:mod:`elastocav.validation`): everything, spatial statistics
  and size distributions included.

How accurate each model is, and what it costs, is measured against 3D references: what each
setting costs and the 3D solver's own (discretisation and statistical) error come from
``bench/tradeoff.py`` (``elastocav/data/tradeoff.json``); the systematic error of the fast models
(the theory's density models and the cell model) for the density and the final radius, and of the
density models that predict it for the polydispersity, comes from the error map over the 3D
reference ensemble (:mod:`elastocav.app.error_map`), evaluated at the scene's parameters, with its
local (kriging) uncertainty; a scene outside the ensemble's design says so in its reason. A model
that does not predict an observable (the SI theory and the cell model: no polydispersity) is no
candidate for a scene that asks for it. A model whose measured error exceeds the target is not
called accurate: when no model meets the target the most accurate one that can deliver runs, and
the choice says so.

For the density and the final radius the map makes the absorber theory the fast model of choice
almost everywhere; the cell model is picked only where it alone meets the target or is the most
accurate when none does (a few scenes, ``bench/runner_menu.md``), and for the growth curve and
the generations, which only it delivers short of the 3D solver. Its density, final radius and
growth curve come from the fast path (:func:`elastocav.reduced.density_fast`: the standard
path's numbers to 2.4e-4 in tens of milliseconds per density, ``bench/bench_reduced.md``; the
first call of a process adds about a second for numba and its cached kernels), and the error
map describes that path; the generations of a multi-rate protocol run their cells by the same
fast path (``solve_generations(fast=True)``: the standard path's generations to round-off,
``bench/bench_reduced.md`` "Generations").
"""

from __future__ import annotations

import enum
import json
import math
import os
import time
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import ClassVar

import numpy as np

from elastocav.app.error_map import MAPPED_LAWS, ErrorMap, default_error_map, predicts
from elastocav.app.scene import Boundaries, Domain, Observable, Scene, SceneError
from elastocav.progress import progress_enabled
from elastocav.results import SUMMARY_UNITS, Record, Result
from elastocav.storage import savefig_atomic, to_json_compatible
from elastocav.theory import DEFAULT_DENSITY_MODEL, predict_density

__all__ = ["Choice", "Model", "RunResult", "TradeoffTable", "choose_model", "row_cost", "run_scene"]


class Model(enum.Enum):
    """The models a scene can run on."""

    THEORY = "theory"
    REDUCED = "reduced"
    FULL_3D = "3d"


#: Observables each model can deliver at all (whatever its accuracy). The theory's polydispersity
#: only with a density model that predicts one (:func:`_row_delivers`).
CAPABILITIES: dict[Model, frozenset[Observable]] = {
    Model.THEORY: frozenset(
        {Observable.DENSITY, Observable.FINAL_RADIUS, Observable.POLYDISPERSITY}
    ),
    Model.REDUCED: frozenset(
        {
            Observable.DENSITY,
            Observable.FINAL_RADIUS,
            Observable.GROWTH_CURVE,
            Observable.GENERATIONS,
        }
    ),
    Model.FULL_3D: frozenset(Observable) - {Observable.GENERATIONS},
}


@dataclass(frozen=True)
class TradeoffTable:
    """Measured error and cost of each model setting (rows of ``elastocav/data/tradeoff.json``).

    Each row: ``model``, ``setting`` (the resolution knobs, a dict), ``errors`` (observable ->
    relative error against the 3D reference), ``wall_time`` (s, on the benchmark machine).
    """

    rows: tuple[dict, ...]
    source: str

    @classmethod
    def load(cls, path: str | os.PathLike | None = None) -> TradeoffTable:
        if path is None:
            text = resources.files("elastocav").joinpath("data/tradeoff.json").read_text()
            source = "elastocav/data/tradeoff.json"
        else:
            text = Path(path).read_text()
            source = str(path)
        data = json.loads(text)
        return cls(rows=tuple(data["rows"]), source=source)

    def settings(self, model: Model) -> list[dict]:
        return [r for r in self.rows if r["model"] == model.value]


@dataclass(frozen=True)
class Choice:
    """The model a scene runs on, why, and what to expect."""

    model: Model
    setting: dict
    reason: str
    expected_errors: dict[str, float]
    expected_time: float
    meets_target: bool
    systematic_errors: dict[str, float] = field(default_factory=dict)
    """Observable -> the systematic part of ``expected_errors`` (the rest is statistical: a 3D run's
    scatter, or the error map's kriging uncertainty at the scene)."""


def _map_key(model: Model, setting: dict) -> str | None:
    """The error map's key of a table row (None: the map does not cover the model)."""
    if model is Model.THEORY:
        return f"theory:{setting.get('density_model', DEFAULT_DENSITY_MODEL)}"
    if model is Model.REDUCED:
        return "reduced"
    return None


def _row_delivers(model: Model, setting: dict, observables) -> bool:
    """Whether a table row's model setting delivers every one of ``observables``: the model's
    :data:`CAPABILITIES` and, for the theory, what its density model predicts
    (:data:`~elastocav.app.error_map.PREDICTED_OBSERVABLES`: the SI theory no polydispersity)."""
    if not set(observables) <= CAPABILITIES[model]:
        return False
    key = _map_key(model, setting)
    return model is not Model.THEORY or all(predicts(key, o.value) for o in observables)


#: The cell model's setting the ensemble's predictions were made with (bench/reference_ensemble.py:
#: density_dynamic_details' defaults).
_MAPPED_REDUCED_SETTING = {"n_cells": 24, "rtol": 1e-3}


def _error_parts(
    row: dict,
    observable: Observable,
    box: float | None = None,
    *,
    params=None,
    error_map: ErrorMap | None = None,
    table: TradeoffTable | None = None,
) -> tuple[float, float, object]:
    """(systematic, statistical, map estimate or None) relative error of one table row.

    With an error map that covers the row's model and the observable: the map's interpolated
    |error| at ``params`` (plus, for a cell-model setting other than the mapped one, the difference
    of the two settings' errors in the table) and its uncertainty there (one predictive standard
    deviation of the kriging, :mod:`elastocav.app.error_map`). Otherwise the
    table's error and the statistical scatter of one run; the scatter of a 3D run was measured in
    the benchmark's box and scales like 1/sqrt(number of cavitated droplets), i.e.
    (box_benchmark / box)^(3/2). inf where nothing was measured.
    """
    model = Model(row["model"])
    key = _map_key(model, row["setting"])
    if error_map is not None and key is not None and params is not None:
        estimate = error_map.estimate(params, key, observable.value)
        if estimate is not None:
            offset = 0.0
            if model is Model.REDUCED and table is not None:
                mapped = next(
                    (
                        r
                        for r in table.settings(Model.REDUCED)
                        if r["setting"] == _MAPPED_REDUCED_SETTING
                    ),
                    None,
                )
                own, ref = row["errors"].get(observable.value), None
                if mapped is not None:
                    ref = mapped["errors"].get(observable.value)
                if own is not None and ref is not None:
                    offset = abs(own - ref)
            return abs(estimate.error) + offset, estimate.uncertainty, estimate
    error = row["errors"].get(observable.value)
    if error is None:
        return math.inf, 0.0, None
    scatter = row.get("scatter", {}).get(observable.value) or 0.0  # null: not measured
    measured_box = row["setting"].get("box")
    if scatter and box is not None and measured_box is not None:
        scatter *= (measured_box / box) ** 1.5
    return abs(error), scatter, None


def _expected_error(
    row: dict, observable: Observable, box: float | None = None, **map_args
) -> float:
    """Systematic error plus the statistical one (:func:`_error_parts`); inf where unmeasured."""
    systematic, statistical, _ = _error_parts(row, observable, box, **map_args)
    return systematic + statistical


def _worst_error(row: dict, observables, box: float | None = None, **map_args) -> float:
    return max(_expected_error(row, o, box, **map_args) for o in observables)


#: How the report names each model.
_MODEL_NAMES = {
    Model.THEORY: "theory (the SI's mean-field theory)",
    Model.REDUCED: "reduced (radial cell model)",
    Model.FULL_3D: "3d (many-droplet solver)",
}

#: Where each model's error comes from (measured by bench/tradeoff.py; docs/getting_started.md).
_ERROR_ORIGINS = {
    Model.THEORY: "the steady depletion profile around a droplet held at R_cav: real cavitated "
    "droplets grow and absorb more, so n comes out too high and R too low (by n^(-1/3))",
    Model.REDUCED: "one radial cell around one droplet, without competition between neighbours: "
    "n too low, R from the material balance too high; generations share material by a rule",
    Model.FULL_3D: "statistics: one box holds few cavitated droplets (scatter ~ 1/sqrt(count), "
    "measured in a 200 um box and scaled to this one); the grid spacing adds below 1 %",
}

#: How the report names the theory's density models (elastocav.theory.DENSITY_MODELS) and where
#: their errors come from; a model missing here is named by its key.
_DENSITY_MODEL_NAMES = {
    "si": "the SI's mean-field theory",
    "absorber": "the SI self-consistency around the grown absorber, docs/beyond_si_theory.md",
    "free_growth": "the SI self-consistency around the freely grown absorber, "
    "docs/beyond_si_theory.md",
    "cell": "the cell model with the sub-cavitation droplets' uptake over one geometric constant "
    "G, docs/beyond_si_theory.md",
}
_DENSITY_MODEL_ORIGINS = {
    "absorber": "a closure of the SI theory calibrated on the fit points of the 3D reference "
    "ensemble; its error map is built on the test points only (out of sample)",
    "free_growth": "a closure of the SI theory without a fitted constant in n (the final radius "
    "shares the absorber model's calibration); its error map is built on the test points only",
    "cell": "one radial cell with the uptake of the droplets that have not cavitated, its n "
    "divided by a packing constant G fitted on the fit points of the 3D reference ensemble (the "
    "cells of random droplets are not spheres); its error map is built on the test points only",
}


def _density_model(choice: Choice) -> str | None:
    if choice.model is not Model.THEORY:
        return None
    return choice.setting.get("density_model", DEFAULT_DENSITY_MODEL)


def _model_title(choice: Choice) -> str:
    """The model as the report names it (the theory with its density model)."""
    name = _density_model(choice)
    if name is None:
        return _MODEL_NAMES[choice.model]
    return f"theory ({_DENSITY_MODEL_NAMES.get(name, name)})"


def _error_origin(choice: Choice) -> str:
    name = _density_model(choice)
    return _DENSITY_MODEL_ORIGINS.get(name, _ERROR_ORIGINS[choice.model])


#: Label and unit of each observable in the report ("relative": a fraction, printed in %).
_OBSERVABLE_LABELS = {
    "density": ("density of cavitated droplets n", "1/um^3"),
    "final_radius": ("final radius R (mean of the cavitated)", "um"),
    "t_cav": ("first cavitation time t_cav", "s"),
    "density_error_estimate": ("discretisation error of n (estimate)", "relative"),
    "polydispersity": ("polydispersity std(R)/mean(R)", "relative"),
    "cavitated": ("cavitated droplets", "droplets"),
    "droplets": ("nucleated droplets", "droplets"),
    "seed": ("seed of the droplets", ""),
    "conservation_error": ("material conservation error", "relative"),
    "generations": ("generations", ""),
    "voronoi_radius_correlation": ("correlation of R with the Voronoi radius", "(Pearson)"),
}


def _setting_text(setting: dict) -> str:
    """The model's resolution knobs (the benchmark's box is where its error was measured)."""
    # the box is where the benchmark measured; a density model is named in the model's title
    setting = {k: v for k, v in setting.items() if k not in ("box", "density_model")}
    units = {"grid_spacing": " um"}
    return ", ".join(
        f"{k} = {v:g}{units.get(k, '')}" if isinstance(v, float) else f"{k} = {v}"
        for k, v in setting.items()
    )


def _segment_rates(params) -> list[float]:
    return [params.alpha] + [rate for _, rate in params.rate_changes]


def _protocol_text(params) -> str:
    starts = [0.0] + [t for t, _ in params.rate_changes]
    parts = [
        f"alpha = {a:.3g} 1/(s nu) from {t:.0f} s"
        for t, a in zip(starts, _segment_rates(params), strict=True)
    ]
    return "; ".join(parts) + f"; end of the quench t_final = {params.t_final:.0f} s"


def _error_sources(choice: Choice) -> dict[str, tuple[float, float]]:
    """observable -> (systematic, statistical) relative error of the choice."""
    out = {}
    for key, total in choice.expected_errors.items():
        systematic = choice.systematic_errors.get(key)
        if systematic is not None and math.isfinite(total):
            out[key] = (systematic, max(total - systematic, 0.0))
    return out


def _map_note(estimates: list, error_map: ErrorMap) -> str:
    """Where the fast models' errors come from, and whether the scene is inside the design."""
    if not estimates:
        return ""
    first = estimates[0]
    outside = sorted({name for e in estimates for name in e.outside})
    text = (
        f" [errors of the fast models from the error map over the 3D reference ensemble "
        f"({error_map.source}; {first.points} {first.group.replace('_', '-')} points)"
    )
    if outside:
        text += (
            "; WARNING: the scene lies outside the ensemble's design in "
            + ", ".join(outside)
            + ", so these errors are extrapolated"
        )
    return text + "]"


#: Costs (s) below this are not told apart by :func:`choose_model`: timings of calls of a few
#: milliseconds vary by 2x with the load on a 2-core machine and do not order two such models
#: (elastocav/data/tradeoff.json, re-timed idle 2026-12-22 14:25 UTC with the median of 7
#: uncached calls: the SI theory 1.9 ms, ``"absorber"`` 2.9, ``"free_growth"`` 3.2; the same rows
#: at load 0.8 had taken 4.3-8.0 ms), and 10 ms is issue 11's cost target for a fast model. Among
#: them the most accurate is chosen. A row's cost is its time per call plus its ``load_time``,
#: the one-off cost of its model's first call in a fresh process (a run answers one scene per
#: process, and a sweep's scenes get the model a single run would): the density model ``"cell"``
#: takes 8.6 ms a call but first loads numba and its compiled kernels, 0.76 s, so the runner
#: takes it only where no cheaper setting meets the target; the same holds for the reduced
#: solver's rows (2-7 ms a call, the same load), which win the Neo-Hookean scenes only where the
#: theory misses the accuracy (bench/runner_menu.md), and whose errors (about -25 % in n) keep
#: them from winning the Breakage ones.
INDISTINGUISHABLE_COST = 0.01


def row_cost(row: dict) -> float:
    """Cost (s) of a table row for a run: its time per call plus the one-off ``load_time`` of
    its model in a fresh process (0 where the table has none)."""
    return float(row["wall_time"]) + float(row.get("load_time", 0.0))


def choose_model(
    scene: Scene,
    table: TradeoffTable,
    *,
    forced: Model | None = None,
    error_map: ErrorMap | None = None,
) -> Choice:
    """Pick the cheapest model setting whose measured error meets ``scene.accuracy`` for every observable.

    A row's cost is its ``wall_time`` plus its ``load_time`` (:func:`row_cost`); costs below
    :data:`INDISTINGUISHABLE_COST` count as equal; among them the most accurate wins.

    Only models that can run the scene's pressure law are candidates (``params.material.supports``;
    a law that the cell model cannot run goes to the theory or the 3D solver). With ``error_map``
    the fast models' errors of density and final radius are the map's at the scene's parameters
    (:func:`_error_parts`); without, the table's.
    """
    wanted = set(scene.observables)
    material = scene.params.material
    law_models = [m for m in Model if m.value in material.supports]
    if forced is not None:
        if forced not in law_models:
            material.require(
                forced.value
            )  # UnsupportedModelError naming the law and who can run it
        missing = wanted - CAPABILITIES[forced]
        if missing:
            names = ", ".join(sorted(o.value for o in missing))
            raise SceneError(
                f"model = {forced.value!r} cannot deliver observables {names}; allowed models for "
                f"them: {', '.join(m.value for m in law_models if wanted <= CAPABILITIES[m])}"
            )
        candidates = [forced]
    else:
        candidates = [m for m in law_models if wanted <= CAPABILITIES[m]]
        if not candidates:
            raise SceneError(
                f"no model delivers {', '.join(sorted(o.value for o in wanted))} for "
                f"pressure_law = {material.name!r}; the models that run it "
                f"({', '.join(m.value for m in law_models)}) deliver "
                + "; ".join(
                    f"{m.value}: {', '.join(sorted(o.value for o in CAPABILITIES[m]))}"
                    for m in law_models
                )
            )
    if forced is None:
        # a model none of whose table settings delivers the observables (the theory with only the
        # SI theory's setting, for the polydispersity) is no candidate
        candidates = [
            m
            for m in candidates
            if any(_row_delivers(m, r["setting"], wanted) for r in table.settings(m))
        ] or candidates
    if Model.FULL_3D in candidates and scene.domain is None and forced is None:
        # a 3D run needs a box; without one the 3D solver is only chosen if nothing else can deliver
        if len(candidates) > 1:
            candidates.remove(Model.FULL_3D)
    rows = [(m, r) for m in candidates for r in table.settings(m)]
    if not rows:
        raise SceneError(
            f"no measured setting in {table.source} for models {[m.value for m in candidates]}"
        )
    # a theory setting whose density model does not predict a wanted observable (the SI theory's
    # polydispersity) is no candidate: it could not deliver it
    delivering = [(m, r) for m, r in rows if _row_delivers(m, r["setting"], wanted)]
    if not delivering:
        names = ", ".join(sorted(o.value for o in wanted))
        settings = "; ".join(f"{m.value} {r['setting']}" for m, r in rows)
        raise SceneError(
            f"no setting in {table.source} delivers {names} (settings: {settings}); the "
            "polydispersity needs a density model that predicts it (absorber, free_growth) or "
            "the 3D solver"
        )
    rows = delivering
    box = None if scene.domain is None else scene.domain.box
    map_args = {"params": scene.params, "error_map": error_map, "table": table}
    scored = [(m, r, _worst_error(r, scene.observables, box, **map_args)) for m, r in rows]
    meeting = [s for s in scored if s[2] <= scene.accuracy]
    if meeting:
        # costs below INDISTINGUISHABLE_COST count as equal; among them the most accurate
        model, row, worst = min(
            meeting, key=lambda s: (max(row_cost(s[1]), INDISTINGUISHABLE_COST), s[2])
        )
        reason = (
            f"cheapest model that delivers {', '.join(o.value for o in scene.observables)} within "
            f"{scene.accuracy:.0%}: measured worst error {worst:.1%} in about {row['wall_time']:.3g} s"
        )
        if row.get("load_time", 0.0) >= INDISTINGUISHABLE_COST:
            reason += f" (+ {row['load_time']:.2g} s to load it in a fresh process)"
        if row_cost(row) < INDISTINGUISHABLE_COST:
            reason += (
                f" (below {INDISTINGUISHABLE_COST * 1e3:g} ms costs count as equal: the most "
                "accurate of those)"
            )
        ok = True
    else:
        model, row, worst = min(scored, key=lambda s: (s[2], row_cost(s[1])))
        reason = (
            f"no model meets {scene.accuracy:.0%} for {', '.join(o.value for o in scene.observables)}; "
            "running the most accurate one that can deliver them ("
            + (
                f"measured worst error {worst:.1%} relative"
                if math.isfinite(worst)
                else "the error of some observable was never measured"
            )
            + ")"
        )
        ok = False
    if forced is not None:
        reason = f"forced with --model; {reason}"
    parts = {o.value: _error_parts(row, o, box, **map_args) for o in scene.observables}
    estimates = [p[2] for p in parts.values() if p[2] is not None]
    if len(estimates) < len(parts):
        reason += f" [errors from {table.source}, measured on the Fig. 2/3 Breakage sets"
        if scene.params.pressure_law not in MAPPED_LAWS:
            reason += (
                f"; WARNING: pressure_law = {scene.params.pressure_law!r} is in neither that "
                "table nor the error map, so they are the Breakage law's, not this law's"
            )
        reason += "]"
    if estimates:
        reason += _map_note(estimates, error_map)
    errors = {k: p[0] + p[1] for k, p in parts.items()}
    systematic = {k: p[0] for k, p in parts.items() if math.isfinite(p[0])}
    return Choice(
        model, dict(row["setting"]), reason, errors, float(row["wall_time"]), ok, systematic
    )


@dataclass(frozen=True, eq=False)
class RunResult(Result):
    """What a scene run produced (a :class:`~elastocav.results.Result`: ``save``,
    ``elastocav.load``, array-aware equality).

    In the file (layout of :mod:`elastocav.results`): the scene's parameters; the root attributes
    ``scene``, ``accuracy``, ``seed``, ``t_end``, ``scene_observables``, ``domain``, ``model``,
    ``reason``, ``meets_target``, ``expected_time``, ``wall_time``; the groups ``setting``,
    ``expected_errors`` and ``observables``; one dataset per entry of ``arrays``.
    """

    kind = "elastocav.app.runner.RunResult"
    UNITS: ClassVar[dict[str, str]] = {
        "accuracy": "1",
        "t_end": "s",
        "seed": "1",
        "expected_time": "s",
        "wall_time": "s",
        # arrays (one dataset each)
        "times": "s",
        "radius": "um",
        "radii": "um",
        "positions": "um",
        "g_r": "1",
        "g_r_scaled_distance": "1",
        "voronoi_volumes": "um^3",
        "generation_densities": "1/um^3",
        "generation_final_radii": "um",
        "generation_segments": "1",
        "generation_onset_times": "s",
        "generation_completion_times": "s",
        "generation_density_errors": "1/um^3",
        "cavitation_times": "s",
        # observables
        "observables.density": "1/um^3",
        "observables.final_radius": "um",
        "observables.t_cav": "s",
        "observables.density_error_estimate": "1",
        "observables.polydispersity": "1",
        "observables.cavitated": "1",
        "observables.droplets": "1",
        "observables.seed": "1",
        "observables.conservation_error": "1",
        "observables.generations": "1",
        "observables.voronoi_radius_correlation": "1",
        # model settings of the tradeoff table
        "setting.n_cells": "1",
        "setting.rtol": "1",
        "setting.grid_spacing": "um",
        "setting.box": "um",
        "setting.growth_tolerance": "1",
        "setting.error_tolerance": "1",
    }

    scene: Scene
    choice: Choice
    observables: dict[str, object]
    wall_time: float
    arrays: dict[str, np.ndarray] = field(default_factory=dict)

    def summary(self) -> dict:
        """Standard-JSON summary: model, reason, expected errors, scalar observables."""
        scalars = {
            k: v
            for k, v in self.observables.items()
            if isinstance(v, (int, float, str, type(None)))
        }
        return to_json_compatible(
            {
                "scene": self.scene.name,
                "model": self.choice.model.value,
                "setting": self.choice.setting,
                "reason": self.choice.reason,
                "meets_target": self.choice.meets_target,
                "expected_errors": self.choice.expected_errors,  # inf (unmeasured) -> null
                "expected_time": self.choice.expected_time,
                "observables": scalars,
                "wall_time": self.wall_time,
            }
        )

    def plot(self, path: str | os.PathLike) -> Path | None:
        """Save the picture of this run (atomic): R(t) with the cavitation times and the rate
        switches and end of the quench marked; the generations (cell model) or the size histogram
        (3D); g(r) where it was computed. None for the theory (nothing over time to show)."""
        a = self.arrays
        panels = [
            name
            for name, present in (
                ("growth", "radius" in a or "radii" in a),
                ("generations", "generation_densities" in a),
                ("histogram", "radii" in a),
                ("g_r", "g_r" in a),
            )
            if present
        ]
        if not panels:
            return None
        import matplotlib  # lazy: only a plot needs matplotlib (a second to import)

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(
            1, len(panels), figsize=(4.8 * len(panels), 3.8), constrained_layout=True
        )
        for ax, panel in zip(np.atleast_1d(axes), panels, strict=True):
            getattr(self, f"_plot_{panel}")(ax)
        fig.suptitle(f"{self.scene.name}: {_model_title(self.choice)}")
        try:
            return savefig_atomic(fig, path, dpi=110)
        finally:
            plt.close(fig)

    def _plot_growth(self, ax) -> None:
        a, params = self.arrays, self.scene.params
        times = np.asarray(a["times"])
        if "radius" in a:
            multi = "generation_onset_times" in a
            label = "one cell at the total $n$" if multi else "cavitated droplet (cell model)"
            ax.plot(times, a["radius"], "k-", label=label)
            for g, t in enumerate(a.get("generation_onset_times", [])):
                ax.plot(
                    t, params.R_cav, "^", color=f"C{g}", mec="k", label=f"generation {g + 1} starts"
                )
            t_cav = self.observables.get("t_cav")
            if not multi and isinstance(t_cav, float) and math.isfinite(t_cav):
                ax.plot(t_cav, params.R_cav, "v", color="C3", label="cavitation $t_\\mathrm{cav}$")
            top = np.nanmax(a["radius"])
        else:
            radii = np.asarray(a["radii"])
            big = radii[-1] > params.R_cav
            ax.plot(times, radii[:, ~big], color="0.75", lw=0.4)
            ax.plot(times, radii[:, big], color="k", lw=0.6)
            ax.plot([], [], color="0.75", label=f"held at mesh size: {(~big).sum()}")
            ax.plot([], [], color="k", label=f"cavitated: {big.sum()}")
            if "cavitation_times" in a and big.any():
                t = np.asarray(a["cavitation_times"])[big]
                ax.plot(
                    t,
                    np.full(t.shape, params.R_cav),
                    "v",
                    color="C3",
                    ms=4,
                    label="cavitation times",
                )
            top = np.nanmax(radii)
        for k, (t, _) in enumerate(params.rate_changes):
            if t <= times[-1]:
                ax.axvline(t, color="0.4", ls=":", label="rate switch" if k == 0 else None)
        if params.t_final <= times[-1] * (1 + 1e-9):
            ax.axvline(
                params.t_final, color="C0", ls="--", label="end of quench $t_\\mathrm{final}$"
            )
        ax.set(
            xlabel="time $t$ [s]",
            ylabel="droplet radius $R$ [µm]",
            yscale="log",
            ylim=(None, 8 * top),
            title="growth",
        )
        ax.legend(fontsize=7, loc="upper left")

    def _plot_generations(self, ax) -> None:
        a = self.arrays
        n = np.asarray(a["generation_densities"])
        R = np.asarray(a["generation_final_radii"])
        gens = np.arange(1, len(n) + 1)
        ax.bar(gens, R, color=[f"C{k}" for k in range(len(n))])
        ax.set_xticks(gens, [f"gen {g}\n$n$ = {v:.2g} µm⁻³" for g, v in zip(gens, n, strict=True)])
        ax.set(ylabel="final radius $R$ [µm]", title="generations (cell model)")

    def _plot_histogram(self, ax) -> None:
        final = np.asarray(self.arrays["radii"])[-1]
        big = final[final > self.scene.params.R_cav]
        if big.size:
            ax.hist(big, bins=max(3, min(15, big.size // 2)), color="0.4")
        ax.set(
            xlabel="final radius $R$ [µm]",
            ylabel="count of cavitated droplets",
            title="size distribution",
        )

    def _plot_g_r(self, ax) -> None:
        ax.plot(self.arrays["g_r_scaled_distance"], self.arrays["g_r"], "ko-")
        ax.axhline(1, color="0.5", ls=":")
        ax.set(
            xlabel="scaled distance $r$ / mean distance",
            ylabel="pair correlation $g(r)$",
            title="cavitated droplets",
        )

    def report(
        self, *, output: str | os.PathLike | None = None, plot: str | os.PathLike | None = None
    ) -> str:
        """The run as a person reads it: model and why, its expected relative error and where that
        error comes from, the protocol, every number with its unit, the generations (reduced),
        the size histogram and cavitation times (3D)."""
        scene, choice, params = self.scene, self.choice, self.scene.params
        lines = [
            f"scene {scene.name!r}: {params.pressure_law} law, accuracy wanted "
            f"{scene.accuracy:.0%} relative",
            f"model: {_model_title(choice)}"
            + (f" ({_setting_text(choice.setting)})" if _setting_text(choice.setting) else ""),
            f"  why: {choice.reason}",
            "  expected error (relative; systematic against the 3D reference plus a statistical "
            "part: the scatter of one 3D run, or the error map's uncertainty at the scene):",
        ]
        sources = _error_sources(choice)
        for key, value in choice.expected_errors.items():
            if not math.isfinite(value):
                lines.append(f"    {key:<24s} not measured")
                continue
            systematic, scatter = sources.get(key, (math.nan, math.nan))
            detail = (
                ""
                if not math.isfinite(systematic)
                else f" (systematic {systematic:.0%}, statistical {scatter:.0%})"
            )
            lines.append(f"    {key:<24s} {value:.0%} relative{detail}")
        lines.append(f"  where it comes from: {_error_origin(choice)}")
        lines.append(f"protocol: {_protocol_text(params)}")
        lines.append("results:")
        for key, value in self.observables.items():
            label, unit = _OBSERVABLE_LABELS.get(key, (key, ""))
            if key == "final_radius" and "generation_final_radii" in self.arrays:
                label = "final radius R of one cell at the total n"
            if isinstance(value, float):
                text = "nan" if not math.isfinite(value) else f"{value:.4g}"
                if unit == "relative" and math.isfinite(value):
                    text = f"{value:.2%}" if abs(value) >= 1e-4 else f"{value:.1e}"
            else:
                text = str(value)
            lines.append(f"  {label:<44s} {text:>12s} {unit}".rstrip())
        lines += self._generation_lines() + self._droplet_lines()
        where = [f"wall time {self.wall_time:.2f} s"]
        if output is not None:
            where.append(f"results in {output}")
        if plot is not None:
            where.append(f"plot {plot}")
        lines.append("; ".join(where))
        return "\n".join(lines)

    def _generation_lines(self) -> list[str]:
        a = self.arrays
        if "generation_densities" not in a:
            return []
        rates = _segment_rates(self.scene.params)
        lines = [
            "generations (reduced cell model; one generation per rate segment in which droplets "
            "cavitated):",
            "  gen  rate segment [1/(s nu)]  onset [s]  completion [s]  n [1/um^3]  final R [um]",
        ]
        for g, n in enumerate(a["generation_densities"]):
            k = int(a["generation_segments"][g]) if "generation_segments" in a else -1
            rate = f"{k + 1}: {rates[k]:.3g}" if k >= 0 else "?"
            onset = a.get("generation_onset_times", [math.nan] * (g + 1))[g]
            done = a.get("generation_completion_times", [math.nan] * (g + 1))[g]
            R = a["generation_final_radii"][g]
            lines.append(
                f"  {g + 1:>3d}  {rate:<23s} {onset:>9.0f}  {done:>14.0f}  {n:>10.3e}  {R:>12.2f}"
            )
        return lines

    def _droplet_lines(self) -> list[str]:
        a, params = self.arrays, self.scene.params
        if "radii" not in a:
            return []
        final = np.asarray(a["radii"])[-1]
        big = final > params.R_cav
        lines = []
        if "cavitation_times" in a and big.any():
            t = np.asarray(a["cavitation_times"])[big]
            t = t[np.isfinite(t)]
            if t.size:
                lines.append(
                    f"cavitation times: first {t.min():.0f} s, median {np.median(t):.0f} s, "
                    f"last {t.max():.0f} s ({t.size} droplets)"
                )
        if big.sum() >= 2:
            counts, edges = np.histogram(final[big], bins=min(8, int(big.sum())))
            lines.append("size histogram of the cavitated droplets at the end:")
            width = max(counts.max(), 1)
            for c, lo, hi in zip(counts, edges, edges[1:], strict=False):
                bar = "#" * round(30 * float(c) / width)
                lines.append(f"  R in [{lo:6.2f}, {hi:6.2f}) um  {c:>4d}  {bar}")
        return lines

    def _units(self) -> dict[str, str]:
        errors = {f"expected_errors.{k}": "1" for k in self.choice.expected_errors}
        errors |= {f"systematic_errors.{k}": "1" for k in self.choice.systematic_errors}
        vocabulary = {f"observables.{k}": u for k, u in SUMMARY_UNITS.items()}  # n, R_mean, ...
        return {**vocabulary, **self.UNITS, **errors}

    def _to_record(self) -> Record:
        scene, choice = self.scene, self.choice
        domain = scene.domain
        return Record(
            params=scene.params,
            version=self._version(),
            scalars={
                "scene": scene.name,
                "accuracy": scene.accuracy,
                "seed": scene.seed,
                "t_end": scene.t_end,
                "scene_observables": [o.value for o in scene.observables],
                "domain": None
                if domain is None
                else {
                    "box": domain.box,
                    "grid_spacing": domain.grid_spacing,
                    "boundaries": domain.boundaries.value,
                },
                "model": choice.model.value,
                "reason": choice.reason,
                "meets_target": choice.meets_target,
                "expected_time": choice.expected_time,
                "wall_time": self.wall_time,
            },
            arrays={k: np.asarray(v) for k, v in self.arrays.items()},
            groups={
                "setting": dict(choice.setting),
                "expected_errors": dict(choice.expected_errors),
                "systematic_errors": dict(choice.systematic_errors),
                "observables": dict(self.observables),
            },
            diagnostics=None,
        )

    @classmethod
    def _from_record(cls, record: Record) -> RunResult:
        s, g = record.scalars, record.groups
        domain = s["domain"]
        scene = Scene(
            name=s["scene"],
            params=record.params,
            observables=tuple(Observable(o) for o in s["scene_observables"]),
            accuracy=s["accuracy"],
            domain=None
            if domain is None
            else Domain(
                box=domain["box"],
                grid_spacing=domain["grid_spacing"],
                boundaries=Boundaries(domain["boundaries"]),
            ),
            seed=s["seed"],
            t_end=s["t_end"],
        )
        choice = Choice(
            model=Model(s["model"]),
            setting=g["setting"],
            reason=s["reason"],
            expected_errors=g["expected_errors"],
            expected_time=s["expected_time"],
            meets_target=s["meets_target"],
            systematic_errors=g.get("systematic_errors", {}),
        )
        return cls(scene, choice, g["observables"], s["wall_time"], record.arrays)


def _check_stop(stop_reason: str, complete: str, t: float) -> None:
    """A model run that did not reach its end is no result: Ctrl-C propagates, others raise."""
    if stop_reason == "interrupted":
        raise KeyboardInterrupt(f"interrupted at t = {t:.1f} s")
    if stop_reason != complete:
        raise RuntimeError(f"the model run stopped at t = {t:.4g} s ({stop_reason})")


def _run_theory(scene: Scene, setting: dict, progress: bool) -> tuple[dict, dict]:
    pred = predict_density(scene.params, model=setting.get("density_model", DEFAULT_DENSITY_MODEL))
    obs = {"density": pred.n, "final_radius": pred.R_final, "t_cav": pred.t_cav}
    if pred.polydispersity is not None:
        # the density model's std R/<R> (free_growth: Eqs. [A5e]-[A5p]; absorber: the constant
        # of its Eq. [A5]), with an error map of its own (elastocav.app.error_map); the SI theory
        # predicts none and is not chosen for a scene that asks for it (_row_delivers)
        obs["polydispersity"] = pred.polydispersity
    return obs, {}


def _run_reduced(scene: Scene, setting: dict, progress: bool) -> tuple[dict, dict]:
    # lazy: a run loads only the model it runs (start-up time of the fast models)
    from elastocav.reduced import density_fast, solve_generations

    n_cells = int(setting.get("n_cells", 24))
    rtol = float(setting.get("rtol", 1e-3))
    # the fast path (tens of ms; bench/bench_reduced.md): the standard path's density and final
    # radius to 2.4e-4 and 8e-5, the growth curve of the run at the root, the coarse root's error
    # estimate
    fast = density_fast(
        scene.params,
        n_cells=n_cells,
        rtol=rtol,
        t_end=scene.t_end,
        error_estimate=True,
        progress=progress,
    )
    obs: dict[str, object] = {
        "density": fast.n,
        "final_radius": fast.R_final,
        "t_cav": fast.t_cav,
        "density_error_estimate": fast.error_estimate,
    }
    arrays = {"times": fast.times, "radius": fast.R}
    if Observable.GENERATIONS in scene.observables:
        # the cell runs by the fast path: the same generations as the standard path's to
        # round-off (bench/bench_reduced.md "Generations")
        gen = solve_generations(scene.params, n_cells=n_cells, rtol=rtol, fast=True)
        obs["generations"] = gen.n_generations
        arrays["generation_densities"] = np.asarray(gen.densities)
        arrays["generation_final_radii"] = np.asarray(gen.final_radii)
        arrays["generation_segments"] = np.asarray(gen.segments, dtype=int)
        arrays["generation_onset_times"] = np.asarray(gen.onset_times)
        arrays["generation_completion_times"] = np.asarray(gen.completion_times)
        arrays["generation_density_errors"] = np.asarray(gen.density_errors)
    return obs, arrays


def _run_3d(scene: Scene, setting: dict, progress: bool) -> tuple[dict, dict]:
    # lazy: the 3D solver loads numba's kernels (about half a second), which no other model needs
    from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets
    from elastocav.validation.analysis import DropletStatistics, PairCorrelation, VoronoiVolumes

    if scene.domain is None:
        raise SceneError("domain is missing: the 3d model needs [domain] box and grid_spacing")
    params = scene.params
    # the chosen table setting fixes the resolution; the scene's own grid spacing is the fallback
    spacing = float(setting.get("grid_spacing", scene.domain.grid_spacing))
    # a whole number of cells along the box
    spacing = scene.domain.box / max(1, round(scene.domain.box / spacing))
    box = Box(
        length=scene.domain.box,
        spacing=spacing,
        periodic=scene.domain.boundaries.value == "periodic",
    )
    droplets = sample_droplets(params, box.length, rng=scene.seed)
    t_end = scene.t_end if scene.t_end is not None else params.t_final
    # the table row's knobs: coupling, integrator (None: the coupling's default, explicit for the
    # point sink) and etd2's error tolerance (growth_tolerance steers only integrator 'fast')
    coupling = setting.get("coupling", "sphere")
    knobs = {"coupling": coupling, "integrator": setting.get("integrator")}
    if coupling != "point":
        knobs["error_tolerance"] = float(setting.get("error_tolerance", 1e-2))
        knobs["growth_tolerance"] = float(setting.get("growth_tolerance", 0.01))
    config = SolverConfig(**knobs)
    result = simulate_droplets(params, box, droplets, t_end=t_end, config=config, progress=progress)
    _check_stop(result.diagnostics["stop_reason"], "t_end", result.diagnostics["t"])
    R = result.radii[-1]
    stats = DropletStatistics(params.R_cav, box.length**3).compute(R)
    obs: dict[str, object] = {
        "density": stats.density,
        "final_radius": stats.mean_radius,
        "polydispersity": stats.polydispersity,
        "cavitated": stats.count,
        "droplets": len(droplets),
        "seed": droplets.seed,
        "conservation_error": result.diagnostics["conservation_error"],
    }
    arrays = {
        "times": result.times,
        "radii": result.radii,
        "positions": result.positions,
        "cavitation_times": result.cavitation_times,
    }
    if Observable.PAIR_CORRELATION in scene.observables:
        pc = PairCorrelation(
            bins=30, r_max=box.length / 2, box_length=box.length, periodic=box.periodic
        )
        pc.compute(result.positions[R > params.R_cav])
        arrays["g_r"], arrays["g_r_scaled_distance"] = pc.g, pc.scaled_bin_centers
    if Observable.VORONOI in scene.observables:
        vv = VoronoiVolumes(box.length, periodic=box.periodic).compute(
            result.positions[R > params.R_cav], R[R > params.R_cav]
        )
        arrays["voronoi_volumes"] = vv.volumes
        obs["voronoi_radius_correlation"] = vv.correlation
    return obs, arrays


_RUNNERS = {Model.THEORY: _run_theory, Model.REDUCED: _run_reduced, Model.FULL_3D: _run_3d}


def run_scene(
    scene: Scene,
    *,
    forced: Model | None = None,
    table: TradeoffTable | None = None,
    progress: bool | None = False,
    error_map: ErrorMap | None = None,
) -> RunResult:
    """Choose the model for ``scene`` (or take ``forced``) and run it.

    ``progress``: show the model's progress bars (None: when stderr is a terminal). A model run
    interrupted by Ctrl-C raises ``KeyboardInterrupt``, one that stops early ``RuntimeError``:
    neither returns a partial result as if it were final. Without ``table`` the shipped table and
    error map are used; with a ``table`` only the given ``error_map`` (None: the table's errors).
    """
    if table is None:  # the shipped table goes with the shipped error map
        table = TradeoffTable.load()
        error_map = default_error_map() if error_map is None else error_map
    choice = choose_model(scene, table, forced=forced, error_map=error_map)
    start = time.perf_counter()
    observables, arrays = _RUNNERS[choice.model](scene, choice.setting, progress_enabled(progress))
    return RunResult(scene, choice, observables, time.perf_counter() - start, arrays)
