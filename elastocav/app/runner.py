"""Run a scene with the cheapest model that delivers its observables at its accuracy.

Three models, from cheap to expensive:

* ``theory`` -- the SI's analytic theory (:mod:`elastocav.theory`): density and final radius;
* ``reduced`` -- the radial cell model (:mod:`elastocav.reduced`): density, final radius, growth
  curve of the cavitated droplets, generations of multi-rate protocols;
* ``3d`` -- the many-droplet solver (:mod:`elastocav.validation`): everything, spatial statistics
  and size distributions included.

How accurate each model is, and what it costs, is measured by ``bench/tradeoff.py`` against a 3D
reference ensemble and shipped as ``elastocav/data/tradeoff.json``; :func:`choose_model` reads that
table and nothing else. A model whose measured error exceeds the target is not called accurate:
when no model meets the target the most accurate one that can deliver runs, and the choice says so.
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

from elastocav.app.scene import Boundaries, Domain, Observable, Scene, SceneError
from elastocav.progress import progress_enabled
from elastocav.reduced import density_dynamic_details, simulate_cell, solve_generations
from elastocav.results import SUMMARY_UNITS, Record, Result
from elastocav.storage import savefig_atomic, to_json_compatible
from elastocav.theory.density import predict_density
from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets
from elastocav.validation.analysis import DropletStatistics, PairCorrelation, VoronoiVolumes

__all__ = ["Choice", "Model", "RunResult", "TradeoffTable", "choose_model", "run_scene"]


class Model(enum.Enum):
    """The models a scene can run on."""

    THEORY = "theory"
    REDUCED = "reduced"
    FULL_3D = "3d"


#: Observables each model can deliver at all (whatever its accuracy).
CAPABILITIES: dict[Model, frozenset[Observable]] = {
    Model.THEORY: frozenset({Observable.DENSITY, Observable.FINAL_RADIUS}),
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


def _expected_error(row: dict, observable: Observable, box: float | None = None) -> float:
    """Systematic error plus the statistical scatter of one run; inf where nothing was measured.

    The scatter of a 3D run was measured in the benchmark's box; in a box of side ``box`` it scales
    like 1/sqrt(number of cavitated droplets), i.e. (box_benchmark / box)^(3/2).
    """
    error = row["errors"].get(observable.value)
    if error is None:
        return math.inf
    scatter = row.get("scatter", {}).get(observable.value) or 0.0  # null: not measured
    measured_box = row["setting"].get("box")
    if scatter and box is not None and measured_box is not None:
        scatter *= (measured_box / box) ** 1.5
    return abs(error) + scatter


def _worst_error(row: dict, observables, box: float | None = None) -> float:
    return max(_expected_error(row, o, box) for o in observables)


def choose_model(scene: Scene, table: TradeoffTable, *, forced: Model | None = None) -> Choice:
    """Pick the cheapest model setting whose measured error meets ``scene.accuracy`` for every observable.

    Only models that can run the scene's pressure law are candidates (``params.material.supports``;
    a law that the cell model cannot run goes to the theory or the 3D solver).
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
    if Model.FULL_3D in candidates and scene.domain is None and forced is None:
        # a 3D run needs a box; without one the 3D solver is only chosen if nothing else can deliver
        if len(candidates) > 1:
            candidates.remove(Model.FULL_3D)
    rows = [(m, r) for m in candidates for r in table.settings(m)]
    if not rows:
        raise SceneError(
            f"no measured setting in {table.source} for models {[m.value for m in candidates]}"
        )
    box = None if scene.domain is None else scene.domain.box
    scored = [(m, r, _worst_error(r, scene.observables, box)) for m, r in rows]
    meeting = [s for s in scored if s[2] <= scene.accuracy]
    if meeting:
        model, row, worst = min(meeting, key=lambda s: s[1]["wall_time"])
        reason = (
            f"cheapest model that delivers {', '.join(o.value for o in scene.observables)} within "
            f"{scene.accuracy:.0%}: measured worst error {worst:.1%} in about {row['wall_time']:.3g} s"
        )
        ok = True
    else:
        model, row, worst = min(scored, key=lambda s: (s[2], s[1]["wall_time"]))
        reason = (
            f"no model meets {scene.accuracy:.0%} for {', '.join(o.value for o in scene.observables)}; "
            f"running the most accurate one that can deliver them (measured worst error {worst:.1%})"
        )
        ok = False
    if forced is not None:
        reason = f"forced with --model; {reason}"
    reason += f" [errors from {table.source}, measured on the Fig. 2/3 Breakage sets]"
    errors = {o.value: _expected_error(row, o, box) for o in scene.observables}
    return Choice(model, dict(row["setting"]), reason, errors, float(row["wall_time"]), ok)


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
        """Save the plot a user wants to see for this run (growth curve, radii, g(r)); atomic."""
        import matplotlib  # lazy: only a plot needs matplotlib (slow to import)

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        panels = [k for k in ("radius", "radii", "g_r") if k in self.arrays]
        if not panels:
            return None
        fig, axes = plt.subplots(
            1, len(panels), figsize=(4.5 * len(panels), 3.5), constrained_layout=True
        )
        axes = np.atleast_1d(axes)
        for ax, key in zip(axes, panels, strict=True):
            if key == "radius":
                ax.plot(self.arrays["times"], self.arrays["radius"], "k-")
                ax.set(
                    xlabel="time t [s]",
                    ylabel="radius of the cavitated droplet R [µm]",
                    title="reduced cell model",
                )
            elif key == "radii":
                ax.plot(self.arrays["times"], self.arrays["radii"], "k-", lw=0.5, alpha=0.5)
                ax.set(xlabel="time t [s]", ylabel="droplet radii R_i [µm]", title="3D solver")
            else:
                ax.plot(self.arrays["g_r_scaled_distance"], self.arrays["g_r"], "ko-")
                ax.axhline(1, color="0.5", ls=":")
                ax.set(
                    xlabel="r / mean distance",
                    ylabel="g(r)",
                    title="pair correlation of cavitated droplets",
                )
        try:
            return savefig_atomic(fig, path, dpi=110)
        finally:
            plt.close(fig)

    def _units(self) -> dict[str, str]:
        errors = {f"expected_errors.{k}": "1" for k in self.choice.expected_errors}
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
        )
        return cls(scene, choice, g["observables"], s["wall_time"], record.arrays)


def _check_stop(stop_reason: str, complete: str, t: float) -> None:
    """A model run that did not reach its end is no result: Ctrl-C propagates, others raise."""
    if stop_reason == "interrupted":
        raise KeyboardInterrupt(f"interrupted at t = {t:.1f} s")
    if stop_reason != complete:
        raise RuntimeError(f"the model run stopped at t = {t:.4g} s ({stop_reason})")


def _run_theory(scene: Scene, setting: dict, progress: bool) -> tuple[dict, dict]:
    pred = predict_density(scene.params)
    return {"density": pred.n, "final_radius": pred.R_final, "t_cav": pred.t_cav}, {}


def _run_reduced(scene: Scene, setting: dict, progress: bool) -> tuple[dict, dict]:
    n_cells = int(setting.get("n_cells", 24))
    rtol = float(setting.get("rtol", 1e-3))
    details = density_dynamic_details(scene.params, n_cells=n_cells, rtol=rtol, progress=progress)
    run = simulate_cell(
        scene.params, details.n, n_cells=n_cells, rtol=rtol, t_end=scene.t_end, progress=progress
    )
    _check_stop(run.stop_reason, "t_end reached", float(run.times[-1]))
    obs: dict[str, object] = {
        "density": details.n,
        "final_radius": float(run.R[-1]),
        "t_cav": details.t_cav,
        "density_error_estimate": details.error_estimate,
    }
    arrays = {"times": run.times, "radius": run.R}
    if Observable.GENERATIONS in scene.observables:
        gen = solve_generations(scene.params, n_cells=n_cells, rtol=rtol)
        obs["generations"] = gen.n_generations
        arrays["generation_densities"] = np.asarray(gen.densities)
        arrays["generation_final_radii"] = np.asarray(gen.final_radii)
    return obs, arrays


def _run_3d(scene: Scene, setting: dict, progress: bool) -> tuple[dict, dict]:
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
    config = SolverConfig(
        coupling=setting.get("coupling", "sphere"),
        growth_tolerance=float(setting.get("growth_tolerance", 0.01)),
    )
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
    arrays = {"times": result.times, "radii": result.radii, "positions": result.positions}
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
) -> RunResult:
    """Choose the model for ``scene`` (or take ``forced``) and run it.

    ``progress``: show the model's progress bars (None: when stderr is a terminal). A model run
    interrupted by Ctrl-C raises ``KeyboardInterrupt``, one that stops early ``RuntimeError``:
    neither returns a partial result as if it were final.
    """
    table = TradeoffTable.load() if table is None else table
    choice = choose_model(scene, table, forced=forced)
    start = time.perf_counter()
    observables, arrays = _RUNNERS[choice.model](scene, choice.setting, progress_enabled(progress))
    return RunResult(scene, choice, observables, time.perf_counter() - start, arrays)
