"""The shipped 3D reference ensemble (issue 11): design points with their 3D answers and provenance.

``elastocav/data/reference_ensemble.json`` is written by ``python bench/reference_ensemble.py``
(design, settings and the argument for them are in that script's docstring). Each point holds its
parameters, its split (``"fit"`` or ``"test"``, fixed before any model was fitted), the 3D density
n of cavitated droplets and mean radius with their standard errors over seeds, the settings and
provenance of every run (seed, box, h, solver config, wall time, steps), and the SI theory's and
the cell model's predictions at the point.

This is a ground module (it reads package data and imports only :mod:`elastocav.parameters`), so
models and their tests may use it::

    from elastocav.ensemble import load_reference_ensemble

    ensemble = load_reference_ensemble()
    for point in ensemble.select(split="test"):
        print(point.id, point.params.alpha, point.n, point.n_se)
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from elastocav.parameters import Parameters

__all__ = ["EnsemblePoint", "ReferenceEnsemble", "load_reference_ensemble"]

#: Kinds of design points.
KINDS = ("breakage", "neo_hookean", "multi_rate")
SPLITS = ("fit", "test")


@dataclass(frozen=True)
class EnsemblePoint:
    """One design point: parameters, the 3D answer and the fast models' predictions."""

    id: str
    index: int
    kind: str
    """``"breakage"``, ``"neo_hookean"`` or ``"multi_rate"``."""
    split: str
    """``"fit"`` or ``"test"`` (test points are never used to fit a model)."""
    params: Parameters
    n: float
    """3D density of cavitated droplets (R > R_cav), pooled over seeds, in 1/um^3."""
    n_se: float | None
    """Relative standard error of n: the seed scatter, but not below the Poisson 1/sqrt(N)."""
    R_mean: float
    """Mean radius of the cavitated droplets, pooled over seeds, in um."""
    R_mean_se: float | None
    """Relative standard error of R_mean from the seed scatter of the per-seed means."""
    std_R: float
    """Standard deviation of the cavitated radii (pooled), in um."""
    predictions: dict
    """Model name (``"si"``, ``"reduced"``) -> ``{"n", "R_mean", "wall_time", ...}`` or ``{"error"}``."""
    record: dict = field(repr=False)
    """The whole JSON record of the point (settings, runs, provenance)."""

    @property
    def batch(self) -> int:
        """Design batch: 1 (the 30 points of 2026-12-15), 2 (10 fresh test points, 2026-12-17) or
        5 (10 fresh test points, 2026-12-22; batches 3 and 4 reran the points of 1 and 2)."""
        return int(self.record.get("batch", 1))

    @property
    def complete(self) -> bool:
        """True when every planned seed finished."""
        return bool(self.record["result"]["complete"])

    @property
    def polydispersity(self) -> float:
        """std R / <R> of the cavitated radii pooled over seeds (the file's ``polydispersity``)."""
        return _nan(self.record["result"].get("polydispersity"))

    @property
    def polydispersity_se(self) -> float:
        """Relative standard error of :attr:`polydispersity`, as for n: the seed scatter of the
        per-seed std R/<R> (sample standard deviation over the K seeds with >= 2 droplets, over
        sqrt(K)), but not below the sampling error of a standard deviation of N pooled radii,
        1/sqrt(2 (N - 1)) (normal radii). NaN with fewer than 2 droplets."""
        per_seed = [
            float(np.std(r["radii"]) / np.mean(r["radii"]))
            for r in self.record.get("runs", ())
            if len(r.get("radii") or ()) >= 2
        ]
        total = sum(len(r.get("radii") or ()) for r in self.record.get("runs", ()))
        if total < 2 or not math.isfinite(self.polydispersity) or self.polydispersity == 0:
            return math.nan
        floor = 1.0 / math.sqrt(2.0 * (total - 1))
        if len(per_seed) < 2:
            return floor
        scatter = float(np.std(per_seed, ddof=1)) / math.sqrt(len(per_seed))
        return max(scatter / self.polydispersity, floor)

    def rerun_settings(self, grid_spacing: float | None = None) -> dict:
        """Keyword arguments (``box``, ``grid_spacing``, ``config``, ``periodic``) that repeat this
        point's shipped runs (:func:`elastocav.paper_figures._tasks.simulate_density` takes
        them), optionally at another grid spacing. The stored config of batches 1-4 lacks etd2's
        drift term because they were run while ``"c_sat"`` was the default (before 2026-12-22;
        batch 5 names it); it is pinned here so that a rerun repeats the shipped arithmetic."""
        s = self.record["settings"]
        return {
            "box": s["box"],
            "grid_spacing": s["grid_spacing"] if grid_spacing is None else grid_spacing,
            "config": {**s["config"], "equilibrium_drift": "c_sat"},
            "periodic": True,  # the file's boundaries (batch 4: periodic boxes)
        }

    def error(self, model: str, observable: str = "n") -> float:
        """Relative error predicted/3D - 1 of ``model`` for ``observable`` (``"n"`` or
        ``"R_mean"``); NaN where the model gave no answer."""
        value = self.predictions.get(model, {}).get(observable)
        reference = getattr(self, observable)
        if value is None or not math.isfinite(reference) or reference == 0:
            return math.nan
        return value / reference - 1.0


@dataclass(frozen=True)
class ReferenceEnsemble:
    """The ensemble file: its points and the file-level provenance."""

    points: tuple[EnsemblePoint, ...]
    meta: dict = field(repr=False)
    source: str = ""

    def __len__(self) -> int:
        return len(self.points)

    def __iter__(self):
        return iter(self.points)

    def point(self, point_id: str) -> EnsemblePoint:
        """The design point named ``point_id`` (e.g. ``"br42"``)."""
        for p in self.points:
            if p.id == point_id:
                return p
        raise KeyError(
            f"parameter point_id={point_id!r}: not a point of {self.source or 'the ensemble'}"
        )

    def select(
        self, *, split: str | None = None, kind: str | None = None, batch: int | None = None
    ) -> list[EnsemblePoint]:
        """The points of one split and/or kind and/or design batch."""
        if split is not None and split not in SPLITS:
            raise ValueError(f"parameter split={split!r}: allowed {SPLITS}")
        if kind is not None and kind not in KINDS:
            raise ValueError(f"parameter kind={kind!r}: allowed {KINDS}")
        return [
            p
            for p in self.points
            if (split is None or p.split == split)
            and (kind is None or p.kind == kind)
            and (batch is None or p.batch == batch)
        ]


def _nan(value) -> float:
    return math.nan if value is None else float(value)


def _point(record: dict) -> EnsemblePoint:
    result = record["result"]
    return EnsemblePoint(
        id=record["id"],
        index=int(record["index"]),
        kind=record["kind"],
        split=record["split"],
        params=Parameters.from_dict(record["params"]),
        n=_nan(result["n"]),
        n_se=result["n_se"],
        R_mean=_nan(result["R_mean"]),
        R_mean_se=result["R_mean_se"],
        std_R=_nan(result["std_R"]),
        predictions=record["predictions"],
        record=record,
    )


def load_reference_ensemble(path: str | os.PathLike | None = None) -> ReferenceEnsemble:
    """Read the reference ensemble (default: the package's ``data/reference_ensemble.json``)."""
    if path is None:
        text = resources.files("elastocav").joinpath("data/reference_ensemble.json").read_text()
        source = "elastocav/data/reference_ensemble.json"
    else:
        text, source = Path(path).read_text(), str(path)
    data = json.loads(text)
    if data.get("kind") != "elastocav.reference_ensemble":
        raise ValueError(f"{source}: not a reference ensemble file (kind {data.get('kind')!r})")
    points = tuple(_point(r) for r in data["points"])
    meta = {k: v for k, v in data.items() if k != "points"}
    return ReferenceEnsemble(points=points, meta=meta, source=source)
