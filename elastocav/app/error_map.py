r"""The expected error of each fast model as a function of the parameters (issue 11, item 4).

At every point of the 3D reference ensemble (:mod:`elastocav.ensemble`) a fast model's error is
known: :math:`e = \log(\mathrm{model}/\mathrm{3D})` of the density n and of the mean final radius R.
:class:`ErrorMap` interpolates e over the design in log-parameter space and attaches an
uncertainty, so that the scene runner (:mod:`elastocav.app.runner`) picks a model by its expected
error *at the scene's parameters* instead of at the two Breakage sets it was once measured on.

* Coordinates (:func:`coordinates`): log10 of alpha, eta/m / E, E, m, R_cav and D, log10 of
  P_cav_min / E and the ratio P_inf / P_cav_min, each scaled to [0, 1] over the design's range. A
  multi-rate protocol enters with its mean rate delta_c / t_final.
* Groups: the pressure law and the protocol change what a model leaves out, so the Breakage linear
  quenches, the multi-rate protocols and the Neo-Hookean points are interpolated separately (a
  Neo-Hookean point uses only alpha, E, m and D; the others do not enter its law).
* Interpolation: :class:`scipy.interpolate.RBFInterpolator` with the linear kernel
  :math:`\phi(r) = -r` and a constant (degree 0): exact at the design points, no overshoot beyond
  the data's convex combination far from them (it tends to a constant), and defined for a handful of
  points (the three Neo-Hookean ones).
* Uncertainty: the root mean square of the leave-one-out residuals of the group (each point
  predicted from the others), which contains both the interpolation error and the 3D reference's
  statistical error (a group of one point: that point's ``|e|``). The runner's expected error is
  ``|e_interpolated| + uncertainty``.
* Out of sample: a model calibrated on the ensemble's fit points (:data:`CALIBRATED_MODELS`) is
  mapped on the test points only, so that its map does not report the fit's own residuals.
* Range: a scene outside the design's range in any coordinate (for the small groups: outside the
  range of their points) is flagged; :meth:`ErrorMap.estimate` names the coordinates.

The map is built from the shipped ensemble; the predictions of the density models of
:data:`elastocav.theory.DENSITY_MODELS` are recomputed at the design points (milliseconds each, so
the map always describes today's code), the cell model's are the ones stored in the ensemble file
(seconds each).
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import RBFInterpolator

from elastocav.ensemble import ReferenceEnsemble, load_reference_ensemble
from elastocav.parameters import Parameters, PressureLaw
from elastocav.theory import DENSITY_MODELS, predict_density

__all__ = ["MODEL_KEYS", "OBSERVABLES", "ErrorEstimate", "ErrorMap", "coordinates", "group_of"]

#: Observables of the map: the runner's name -> the ensemble's name.
OBSERVABLES = {"density": "n", "final_radius": "R_mean"}
#: The mapped models: ``"theory:NAME"`` for each density model, ``"reduced"`` the cell model.
MODEL_KEYS = (*(f"theory:{name}" for name in DENSITY_MODELS), "reduced")

#: Models whose constants were fitted on the ensemble's "fit" points: mapped on "test" points only.
CALIBRATED_MODELS = frozenset({"theory:absorber"})

#: Coordinate name -> (function of the parameters, log scale?).
_COORDINATES = {
    "alpha": (lambda p: p.delta_c / p.t_final, True),
    "eta_over_m_per_E": (lambda p: p.eta_over_m / p.E, True),
    "E": (lambda p: p.E, True),
    "m": (lambda p: p.m, True),
    "R_cav": (lambda p: p.R_cav, True),
    "D": (lambda p: p.D, True),
    "P_cav_min_per_E": (lambda p: p.P_cav_min / p.E, True),
    "P_inf_per_P_cav_min": (lambda p: p.P_inf / p.P_cav_min, False),
}
#: The coordinates that enter each group's law.
GROUP_COORDINATES = {
    "breakage": tuple(_COORDINATES),
    "multi_rate": tuple(_COORDINATES),
    "neo_hookean": ("alpha", "E", "m", "D"),
}


def group_of(params: Parameters) -> str:
    """The map's group of a parameter set: ``"neo_hookean"``, ``"multi_rate"`` or ``"breakage"``."""
    if params.pressure_law == PressureLaw.NEO_HOOKEAN:
        return "neo_hookean"
    if params.pressure_law != PressureLaw.BREAKAGE:
        raise ValueError(
            f"parameter pressure_law={params.pressure_law!r}: the error map covers the laws "
            f"{PressureLaw.BREAKAGE.value!r} and {PressureLaw.NEO_HOOKEAN.value!r}"
        )
    return "multi_rate" if params.rate_changes else "breakage"


def coordinates(params: Parameters, names=tuple(_COORDINATES)) -> np.ndarray:
    """The unscaled coordinates (log10 where the scale is logarithmic) of ``params``."""
    out = []
    for name in names:
        function, log = _COORDINATES[name]
        value = function(params)
        out.append(math.log10(value) if log else value)
    return np.asarray(out, dtype=float)


def _design_bounds(meta: dict, names) -> tuple[np.ndarray, np.ndarray]:
    ranges = meta["design"]["ranges"]
    lo = [math.log10(ranges[n][0]) if _COORDINATES[n][1] else ranges[n][0] for n in names]
    hi = [math.log10(ranges[n][1]) if _COORDINATES[n][1] else ranges[n][1] for n in names]
    return np.asarray(lo), np.asarray(hi)


@dataclass(frozen=True)
class ErrorEstimate:
    """The map's answer for one model and observable at one parameter set."""

    error: float
    """Interpolated relative error model/3D - 1 (signed)."""
    uncertainty: float
    """Relative uncertainty of ``error`` (leave-one-out scatter of the group)."""
    group: str
    points: int
    """Design points behind the estimate."""
    outside: tuple[str, ...]
    """Coordinates in which the parameters lie outside the group's range (empty: inside)."""

    @property
    def expected(self) -> float:
        """What the runner compares with the target: ``|error| + uncertainty``."""
        return abs(self.error) + self.uncertainty


class _GroupMap:
    """RBF interpolation of one group's log errors, with leave-one-out residuals."""

    def __init__(self, X: np.ndarray, y: np.ndarray, lo: np.ndarray, hi: np.ndarray):
        self.lo, self.hi = lo, hi
        self.scale = np.where(hi > lo, hi - lo, 1.0)
        self.X = (X - lo) / self.scale
        self.y = y
        self.interpolator = self._fit(self.X, y)
        self.loo = self._leave_one_out()
        if self.loo.size:
            self.uncertainty = float(np.sqrt(np.mean(self.loo**2)))
        else:  # one point: no residual to measure; its own |error| stands for the uncertainty
            self.uncertainty = float(np.max(np.abs(y)))

    @staticmethod
    def _fit(X, y):
        return RBFInterpolator(X, y, kernel="linear", degree=0)

    def _leave_one_out(self) -> np.ndarray:
        """Residuals y_i - interpolation of the other points at x_i (empty below two points)."""
        k = len(self.y)
        if k < 2:
            return np.zeros(0)
        out = np.empty(k)
        for i in range(k):
            keep = np.arange(k) != i
            out[i] = self.y[i] - self._fit(self.X[keep], self.y[keep])(self.X[i : i + 1])[0]
        return out

    def __call__(self, x: np.ndarray) -> float:
        return float(self.interpolator(((x - self.lo) / self.scale)[None, :])[0])


class ErrorMap:
    """Expected relative error of each model in :data:`MODEL_KEYS` for each observable of
    :data:`OBSERVABLES`, as a function of the parameters (module docstring).

    Args:
        ensemble: the reference ensemble (default: the shipped one).
        models: model keys to map (default :data:`MODEL_KEYS`).
    """

    def __init__(self, ensemble: ReferenceEnsemble | None = None, models=MODEL_KEYS):
        self.ensemble = load_reference_ensemble() if ensemble is None else ensemble
        self.models = tuple(models)
        self.source = self.ensemble.source
        self._maps: dict[tuple[str, str, str], _GroupMap] = {}
        #: (model, observable) -> {point id: relative error} at every design point (fit and test)
        self.design_errors: dict[tuple[str, str], dict[str, float]] = {}
        groups: dict[str, list] = {}
        for point in self.ensemble:
            if math.isfinite(point.n) and point.n > 0 and math.isfinite(point.R_mean):
                groups.setdefault(group_of(point.params), []).append(point)
        for group, points in groups.items():
            names = GROUP_COORDINATES[group]
            X = np.array([coordinates(p.params, names) for p in points])
            if group == "breakage":
                lo, hi = _design_bounds(self.ensemble.meta, names)
            else:  # a few hand-picked points: their own range
                lo, hi = X.min(axis=0), X.max(axis=0)
            for model in self.models:
                predicted = [self._prediction(model, p) for p in points]
                # a calibrated model is mapped out of sample: on the test points only
                used = np.array(
                    [model not in CALIBRATED_MODELS or p.split == "test" for p in points]
                )
                for obs, name in OBSERVABLES.items():
                    y = np.array(
                        [
                            _log_error(pred.get(name), getattr(p, name))
                            for pred, p in zip(predicted, points, strict=True)
                        ]
                    )
                    for p, value in zip(points, y, strict=True):
                        self.design_errors.setdefault((model, obs), {})[p.id] = math.expm1(value)
                    ok = np.isfinite(y) & used
                    if ok.any():
                        self._maps[group, model, obs] = _GroupMap(X[ok], y[ok], lo, hi)

    @staticmethod
    def _prediction(model: str, point) -> dict:
        if model == "reduced":
            return point.predictions.get("reduced", {})
        name = model.split(":", 1)[1]
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                pred = predict_density(point.params, model=name)
        except ValueError:  # no cavitation in this model: no error to map
            return {}
        return {"n": pred.n, "R_mean": pred.R_final}

    def groups(self, model: str, observable: str) -> list[str]:
        return [g for (g, m, o) in self._maps if m == model and o == observable]

    def leave_one_out(self, model: str, observable: str, group: str = "breakage") -> np.ndarray:
        """Relative leave-one-out residuals (exp of the log residual, minus 1) of one group."""
        return np.expm1(self._maps[group, model, observable].loo)

    def estimate(self, params: Parameters, model: str, observable: str) -> ErrorEstimate | None:
        """The expected error of ``model`` for ``observable`` at ``params`` (None: not mapped)."""
        group = group_of(params)
        gmap = self._maps.get((group, model, observable))
        if gmap is None:
            return None
        names = GROUP_COORDINATES[group]
        x = coordinates(params, names)
        outside = tuple(
            name
            for name, v, lo, hi in zip(names, x, gmap.lo, gmap.hi, strict=True)
            if not (lo - 1e-9 <= v <= hi + 1e-9)
        )
        return ErrorEstimate(
            error=math.expm1(gmap(x)),
            uncertainty=math.expm1(gmap.uncertainty),
            group=group,
            points=len(gmap.y),
            outside=outside,
        )


def _log_error(value, reference: float) -> float:
    if value is None or not (reference > 0) or not (value > 0):
        return math.nan
    return math.log(value / reference)


@functools.lru_cache(maxsize=1)
def default_error_map() -> ErrorMap:
    """The map of the shipped ensemble (built once per process: about a second)."""
    return ErrorMap()
