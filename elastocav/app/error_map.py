r"""The expected error of each fast model as a function of the parameters (issue 11, item 4).

At every point of the 3D reference ensemble (:mod:`elastocav.ensemble`) a fast model's error is
known: :math:`e = \log(\mathrm{model}/\mathrm{3D})` of the density n, of the mean final radius R
and, for the models that predict it (:data:`PREDICTED_OBSERVABLES`), of the polydispersity
:math:`\sigma = \mathrm{std}\,R/\langle R\rangle` of the cavitated droplets, up to the 3D answer's
own statistical error. :class:`ErrorMap` interpolates e over the design in
log-parameter space with a local uncertainty, so that the scene runner
(:mod:`elastocav.app.runner`) picks a model by its expected error *at the scene's parameters*
instead of at the two Breakage sets it was once measured on.

* Coordinates (:func:`coordinates`): log10 of alpha, eta/m / E, E, m, R_cav and D, log10 of
  P_cav_min / E and the ratio P_inf / P_cav_min, each scaled to [0, 1] over the design's range. A
  multi-rate protocol enters with its mean rate delta_c / t_final.
* Groups: the pressure law and the protocol change what a model leaves out, so the Breakage linear
  quenches, the multi-rate protocols and the Neo-Hookean points are interpolated separately (a
  Neo-Hookean point uses only alpha, E, m and D; the others do not enter its law).
* Interpolation: Gaussian-process regression (kriging, :class:`Kriging`) of e with a constant
  mean, a Matérn-5/2 covariance :math:`s^2 k(|x - x'| / \ell)` over the scaled coordinates
  (isotropic: two dozen points cannot estimate eight length scales) and, as each point's noise,
  the variance of its 3D answer (its relative standard error squared, ``n_se``, ``R_mean_se`` or
  ``polydispersity_se``; the models themselves are deterministic). The polydispersity's is
  derived from the per-run radii the ensemble keeps
  (:attr:`~elastocav.ensemble.EnsemblePoint.polydispersity_se`): the seed scatter of the
  per-seed std R/<R> (sample standard deviation over the K seeds, over sqrt(K), relative to the
  pooled value), not below the sampling error 1/sqrt(2 (N - 1)) of a standard deviation of N
  pooled radii -- as n_se is the seed scatter floored by Poisson; 3.6-16.7 % on the shipped
  ensemble. The constant mean is integrated out under a flat prior
  (universal kriging), so its uncertainty is part of the prediction's.
* Hyperparameters s and :math:`\ell`: maximum of the restricted marginal likelihood (the
  likelihood of the data with the mean integrated out, :func:`restricted_log_likelihood`) over
  :data:`SIGNAL_BOUNDS` x :data:`LENGTH_BOUNDS`, found on a log grid refined twice around its best
  node (global within the bounds: with a handful of points the surface is flat or has several
  maxima, where a local optimiser depends on its start). A group of fewer than
  :data:`MIN_POINTS_FOR_HYPERPARAMETERS` points cannot estimate a signal variance and a length
  (with the mean that leaves almost no degree of freedom); it takes the Breakage group's
  hyperparameters for the same model and observable (how fast that model's error varies over the
  scaled design) and keeps its own data and mean.
* Uncertainty: the predictive standard deviation of the interpolated error (not of a new 3D
  run): near a design point it approaches that point's noise, far from all points it grows to
  the prior's :math:`\sqrt{s^2 + \mathrm{var}(\hat\mu)}`. A length at the lower bound means that
  the errors are not correlated at the design's spacing: the map is then the group's mean with
  the group's scatter everywhere except right at the points. The runner's expected error is
  ``|e_interpolated| + uncertainty`` (one standard deviation). The calibration is checked out of
  sample by :meth:`ErrorMap.leave_one_out_check` (each point predicted from the others, the
  hyperparameters refitted without it; ``bench/tradeoff.py`` tabulates how often the residual
  falls within one and two predictive standard deviations).
* Out of sample: a model calibrated on the ensemble's fit points (:data:`CALIBRATED_MODELS`) is
  mapped on the test points only, so that its map does not report the fit's own residuals; where
  a constant was fitted on the fit points of some kinds only (:data:`FITTED_KINDS`: the
  absorber's constant polydispersity, Breakage), the other fit points are out of sample and enter.
* Not predicted: a model that predicts no polydispersity (the SI theory, the cell model) has no
  map of it; :meth:`ErrorMap.estimate` raises :class:`NotPredictedError`.
* Range: a scene outside the design's range in any coordinate (for the small groups: outside the
  range of their points) is flagged; :meth:`ErrorMap.estimate` names the coordinates.

The map is built from the shipped ensemble, each (group, model, observable) when first asked for;
the predictions of the density models of :data:`elastocav.theory.DENSITY_MODELS` are recomputed at
the design points with today's code, but for ``"cell"``: its n_cell (a run of the buffered cell)
is read from ``elastocav/data/cell_uptake_predictions.json`` (:func:`cell_uptake_predictions`,
matched by the parameters' hash; ``python bench/cell_calibration.py --write`` regenerates it) and
the rest computed by :func:`elastocav.theory.cell.prediction_from_cell`, so that no cell model
runs here. The cell model's are those of the runner's fast path
(:func:`elastocav.reduced.density_fast`) stored in ``elastocav/data/cell_fast_predictions.json``
(:func:`cell_model_predictions`; ``python bench/bench_reduced.py --fast --predictions-only
--write`` regenerates it for a new ensemble in seconds), matched to a design point by the hash of
its parameters; a point the file does not cover falls back to the prediction stored in the
ensemble file (the standard path, :func:`~elastocav.reduced.density_dynamic_details`, which the
fast path matches to 2.4e-4 in n, bench/bench_reduced.md). Computing the cell model here would load it
and numba into every scene run, theory answers included. Recomputing the theory at every design point costs more than the rest of a scene
run, so :func:`default_error_map` keeps the predictions in a cache file
(:func:`elastocav.app.cache.cache_dir`) named by :func:`code_fingerprint`, a hash of the package's source and of the numpy and scipy versions:
any change of the code starts a new file, and each prediction is stored under its model and the
hash of its parameter set, so that added design points are computed and added. The same file keeps
each group's fitted hyperparameters (the likelihood's grid search, :func:`fit_hyperparameters`,
costs as much again) under the hash of the fit's inputs, so that a warm start only inverts the
covariance and evaluates the kernel (bench/bench_runner.md). The map imports nothing of scipy but
its version string: scipy.spatial and its dependencies would cost ``elastocav run`` more start-up
than everything else it does for a theory answer.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import math
import sys
import warnings
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import scipy

try:  # optional (extra "fast"): see _one_blas_thread
    from threadpoolctl import ThreadpoolController
except ImportError:  # pragma: no cover - numpy alone gives the same numbers
    ThreadpoolController = None

import elastocav
import elastocav.theory
from elastocav.app.cache import cache_dir
from elastocav.ensemble import ReferenceEnsemble, load_reference_ensemble
from elastocav.parameters import Parameters, PressureLaw
from elastocav.storage import dumps_json, write_json_atomic
from elastocav.theory import DENSITY_MODELS, predict_density
from elastocav.theory.cell import prediction_from_cell

__all__ = [
    "CELL_PREDICTIONS",
    "CELL_UPTAKE_PREDICTIONS",
    "MAPPED_LAWS",
    "MODEL_KEYS",
    "OBSERVABLES",
    "PREDICTED_OBSERVABLES",
    "ErrorEstimate",
    "ErrorMap",
    "Kriging",
    "LeaveOneOut",
    "NotPredictedError",
    "cell_model_predictions",
    "cell_uptake_predictions",
    "code_fingerprint",
    "coordinates",
    "fit_hyperparameters",
    "group_of",
    "matern52",
    "params_key",
    "predicts",
    "restricted_log_likelihood",
]

#: Observables of the map: the runner's name -> the ensemble's name (and, with ``_se``, of its
#: relative standard error: ``n_se``, ``R_mean_se``, ``polydispersity_se``).
OBSERVABLES = {"density": "n", "final_radius": "R_mean", "polydispersity": "polydispersity"}
#: The mapped models: ``"theory:NAME"`` for each density model, ``"reduced"`` the cell model.
MODEL_KEYS = (*(f"theory:{name}" for name in DENSITY_MODELS), "reduced")

#: The observables each model predicts (a model not listed: density and final radius). The
#: polydispersity std R/<R>: ``free_growth`` predicts it by Eqs. [A5e]-[A5p] of
#: :mod:`elastocav.theory.absorber`, ``absorber`` answers with the constant
#: :data:`~elastocav.theory.absorber.POLYDISPERSITY` that its Eq. [A5] assumes (both:
#: ``DensityPrediction.polydispersity``); the SI theory predicts none (its
#: ``DensityPrediction.polydispersity`` is None) and neither does the cell model (one droplet in
#: one radial cell: no distribution of sizes). For those the map refuses
#: (:class:`NotPredictedError`) and the runner does not pick them for the polydispersity.
PREDICTED_OBSERVABLES = {
    "theory:si": frozenset({"density", "final_radius"}),
    "theory:absorber": frozenset(OBSERVABLES),
    "theory:free_growth": frozenset(OBSERVABLES),
    "theory:cell": frozenset(OBSERVABLES),  # [C3]: free_growth's [A5e]-[A5p] at its n
    "reduced": frozenset({"density", "final_radius"}),
}

#: Models whose constants were fitted on the ensemble's "fit" points: mapped on "test" points only.
#: (``free_growth`` fits none in n, but shares [A5]'s polydispersity and [A7]'s phi with
#: ``absorber``, and its form was chosen after the large-gap test points had been studied; its
#: polydispersity's one constant, s_env of Eq. [A5e], was fitted on all 20 fit points.)
#: ``cell``'s G was fitted on the 16 single-rate Breakage fit points (and its polydispersity is
#: free_growth's).
CALIBRATED_MODELS = frozenset({"theory:absorber", "theory:free_growth", "theory:cell"})
#: (model, observable) -> the kinds of fit points its constant was fitted on, where that is not
#: every fit point: the other fit points are out of sample for it and the map takes them too.
#: ``absorber``'s polydispersity is the constant POLYDISPERSITY = 0.076, the median of the 16
#: Breakage fit points (theory/absorber.py): the Neo-Hookean and multi-rate fit points never
#: entered it (with them the multi-rate group holds the two protocols with a second generation,
#: where the constant misses by -67 and -88 %, bench/polydispersity.md, instead of only the
#: single-generation test protocol).
FITTED_KINDS = {("theory:absorber", "polydispersity"): frozenset({"breakage"})}


class NotPredictedError(ValueError):
    """A model asked for an observable it does not predict (:data:`PREDICTED_OBSERVABLES`)."""


def predicts(model: str, observable: str) -> bool:
    """Whether ``model`` (a key of :data:`MODEL_KEYS`) predicts ``observable`` at all."""
    return observable in PREDICTED_OBSERVABLES.get(model, frozenset({"density", "final_radius"}))


def _out_of_sample(model: str, observable: str, point) -> bool:
    """Whether ``point`` may enter the map of ``model``'s ``observable`` (module docstring)."""
    if model not in CALIBRATED_MODELS or point.split == "test":
        return True
    fitted = FITTED_KINDS.get((model, observable))
    return fitted is not None and point.kind not in fitted


#: Bounds of the kriging signal standard deviation s of the log error: from 0.1 % (the error is
#: a constant) to a factor e^3 = 20 (beyond any model of the menu).
SIGNAL_BOUNDS = (1e-3, 3.0)
#: Bounds of the correlation length in the scaled coordinates (the design spans [0, 1] in each of
#: up to 8 coordinates, nearest neighbours of 24 points lie about 0.4 apart): from well below
#: the spacing (uncorrelated errors) to the design's diameter sqrt(8). Not beyond: for lengths
#: much longer than every distance in the design the covariance over it is
#: s^2 (1 - O(d^2/length^2)), so the data fix only s/length (a gentle trend), the likelihood is
#: flat along s ~ length, and the maximum runs to whichever bound comes first -- which then sets
#: the prior uncertainty far from the design, not the data. (Measured on batch 3's ensemble with
#: the bound at 100: free_growth's n error fitted s = 3.0 at length 97, a prior of 424 % far
#: away for errors of standard deviation 7 % on the design; with sqrt(8): s = 0.096, prior 13 %,
#: and the same leave-one-out coverage, 72 % / 94 % within 1 / 2 sigma.)
LENGTH_BOUNDS = (0.05, math.sqrt(8.0))
#: A group estimates its own hyperparameters from at least this many points (module docstring).
MIN_POINTS_FOR_HYPERPARAMETERS = 6
#: Floor of a point's noise variance (a relative standard error of 0.1 %), so that the covariance
#: stays well conditioned where a 3D standard error is missing or tiny.
_NOISE_FLOOR = 1e-6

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


#: The pressure laws the reference ensemble holds (a user's registered law is in no group).
MAPPED_LAWS = (PressureLaw.BREAKAGE.value, PressureLaw.NEO_HOOKEAN.value)


def group_of(params: Parameters) -> str:
    """The map's group of a parameter set: ``"neo_hookean"``, ``"multi_rate"`` or ``"breakage"``."""
    if params.pressure_law == PressureLaw.NEO_HOOKEAN:
        return "neo_hookean"
    if params.pressure_law not in MAPPED_LAWS:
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


def matern52(distance, length):
    r"""The Matérn-5/2 correlation :math:`(1 + \sqrt5 r + 5 r^2/3)\,e^{-\sqrt5 r}`, r = d / length.

    Twice differentiable (a smooth error surface, not an analytic one: the squared exponential
    would claim more smoothness than a handful of points can show)."""
    r = math.sqrt(5.0) * np.asarray(distance) / length
    return (1.0 + r + r * r / 3.0) * np.exp(-r)


def _distances(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Euclidean distances between the rows of A and B, the squares summed coordinate by
    coordinate in order: the bits of scipy.spatial.distance.cdist (checked on 200 random 34 x 5
    sets of 4, 6 and 8 coordinates; numpy's pairwise ``sum(axis=-1)`` differs in the last bit from
    8 coordinates on), without importing scipy.spatial (~0.25 s of ``elastocav run``'s start-up,
    more than the rest of a theory run)."""
    squares = np.zeros((len(A), len(B)))
    for k in range(A.shape[1]):
        squares = squares + (A[:, None, k] - B[None, :, k]) ** 2
    return np.sqrt(squares)


def restricted_log_likelihood(signal, length, distances, y, noise) -> np.ndarray:
    r"""Log marginal likelihood of the data y with the constant mean integrated out (flat prior).

    For :math:`K = s^2 k(D/\ell) + \mathrm{diag}(\nu)`, :math:`A = 1^T K^{-1} 1` and
    :math:`q = y^T K^{-1} y - (1^T K^{-1} y)^2 / A`:
    :math:`\log L = -\tfrac12 q - \tfrac12\log\det K - \tfrac12\log A - \tfrac{k-1}2\log 2\pi`
    (restricted / residual maximum likelihood). ``signal`` and ``length`` broadcast against each
    other (a grid is evaluated in one call); returns an array of their broadcast shape.

    Evaluated through one eigendecomposition per length: with :math:`W = \mathrm{diag}(\nu)^{-1/2}`
    and :math:`W k W = U \Lambda U^T`, :math:`K = W^{-1} U (s^2\Lambda + 1) U^T W^{-1}`, so every
    signal s of that length costs O(k).
    """
    signal, length = np.broadcast_arrays(np.asarray(signal, float), np.asarray(length, float))
    out = np.empty(signal.shape)
    k = len(y)
    w = 1.0 / np.sqrt(noise)
    const = -0.5 * (k - 1) * math.log(2 * math.pi) - 0.5 * float(np.sum(np.log(noise)))
    for ell in np.unique(length):
        at = length == ell
        lam, U = np.linalg.eigh(matern52(distances, ell) * np.outer(w, w))
        lam = np.maximum(lam, 0.0)  # a correlation matrix: round-off below zero only
        a, b = U.T @ (w * y), U.T @ w
        s2lam = signal[at][:, None] ** 2 * lam
        d = 1.0 / (s2lam + 1.0)
        A = (d * b * b).sum(axis=1)
        q = (d * a * a).sum(axis=1) - (d * a * b).sum(axis=1) ** 2 / A
        out[at] = -0.5 * q - 0.5 * np.log1p(s2lam).sum(axis=1) - 0.5 * np.log(A) + const
    return out


def fit_hyperparameters(distances, y, noise, *, nodes: int = 25, refinements: int = 2):
    """(signal, length) maximising :func:`restricted_log_likelihood` within the bounds.

    A ``nodes`` x ``nodes`` grid in log(signal), log(length) over :data:`SIGNAL_BOUNDS` x
    :data:`LENGTH_BOUNDS`, then ``refinements`` times a grid of the same size over +-1 node of
    the best one (the final spacing is the first's over ((nodes - 1) / 2)^refinements: 1/3456 of
    the log range for the defaults, finer than the likelihood can resolve)."""
    lo = np.log([SIGNAL_BOUNDS[0], LENGTH_BOUNDS[0]])
    hi = np.log([SIGNAL_BOUNDS[1], LENGTH_BOUNDS[1]])
    for _ in range(refinements + 1):
        s = np.linspace(lo[0], hi[0], nodes)
        ell = np.linspace(lo[1], hi[1], nodes)
        S, L = np.meshgrid(s, ell, indexing="ij")
        ll = restricted_log_likelihood(np.exp(S), np.exp(L), distances, y, noise)
        i, j = np.unravel_index(np.nanargmax(ll), ll.shape)
        best = np.array([s[i], ell[j]])
        step = np.array([s[1] - s[0], ell[1] - ell[0]])
        lo = np.maximum(best - step, np.log([SIGNAL_BOUNDS[0], LENGTH_BOUNDS[0]]))
        hi = np.minimum(best + step, np.log([SIGNAL_BOUNDS[1], LENGTH_BOUNDS[1]]))
    return float(np.exp(best[0])), float(np.exp(best[1]))


@functools.cache
def _blas_controller():
    """threadpoolctl's view of the loaded BLAS libraries, looked up once per process (3-4 ms)."""
    return ThreadpoolController()


def _one_blas_thread():
    """One BLAS thread for the kriging's 20-50 point matrices: from n = 32 on, LAPACK's blocked
    eigensolver hands work to OpenBLAS's threads, and on a busy machine each hand-off waits for a
    scheduler slice (measured 31 ms instead of 0.15 ms per 34 x 34 eigh at load 5 on 2 cores).
    Same arithmetic either way."""
    if ThreadpoolController is None:  # pragma: no cover
        return contextlib.nullcontext()
    return _blas_controller().limit(limits=1, user_api="blas")


@dataclass(frozen=True)
class LeaveOneOut:
    """Each point predicted by the kriging of the others (hyperparameters refitted without it)."""

    residuals: np.ndarray
    """Log error minus its prediction from the other points."""
    predicted_std: np.ndarray
    """Predictive standard deviation of the residual: the interpolation's and the point's noise."""

    @property
    def z(self) -> np.ndarray:
        """Standardised residuals: about N(0, 1) when the uncertainty is calibrated."""
        return self.residuals / self.predicted_std

    def coverage(self, sigmas: float) -> float:
        """Fraction of the residuals within ``sigmas`` predicted standard deviations (Gaussian:
        0.683 for 1, 0.954 for 2)."""
        return float(np.mean(np.abs(self.z) <= sigmas))


class Kriging:
    """Gaussian-process regression of one group's log errors (module docstring).

    Args:
        X: design points, scaled coordinates (k x d).
        y: log errors at the points (k).
        noise: variance of each y (k): the 3D answer's relative standard error squared.
        hyperparameters: (signal, length) to use instead of fitting them (borrowed).
        fit: what fits them otherwise, called as ``fit(distances, y, noise)`` (default
            :func:`fit_hyperparameters`; the error map's cache passes its stored fits).
    """

    def __init__(
        self, X, y, noise, hyperparameters: tuple[float, float] | None = None, *, fit=None
    ):
        self.X = np.asarray(X, float)
        self.y = np.asarray(y, float)
        self.noise = np.maximum(np.asarray(noise, float), _NOISE_FLOOR)
        self.borrowed = hyperparameters is not None
        D = _distances(self.X, self.X)
        with _one_blas_thread():
            if hyperparameters is None:
                hyperparameters = (fit or fit_hyperparameters)(D, self.y, self.noise)
            self.signal, self.length = (float(h) for h in hyperparameters)
            K = self.signal**2 * matern52(D, self.length) + np.diag(self.noise)
            self._Kinv = np.linalg.inv(K)
        self._Kinv1 = self._Kinv.sum(axis=1)
        self._A = float(self._Kinv1.sum())
        self.mean = float(self._Kinv1 @ self.y / self._A)
        """The generalised-least-squares constant mean."""
        self._weights = self._Kinv @ (self.y - self.mean)

    def predict(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Predictive mean and standard deviation of the log error at the rows of ``x`` (scaled)."""
        x = np.atleast_2d(np.asarray(x, float))
        ks = self.signal**2 * matern52(_distances(x, self.X), self.length)
        mean = self.mean + ks @ self._weights
        u = 1.0 - ks @ self._Kinv1
        var = self.signal**2 - np.einsum("ij,jk,ik->i", ks, self._Kinv, ks) + u * u / self._A
        return mean, np.sqrt(np.maximum(var, 0.0))

    @property
    def prior_std(self) -> float:
        """The uncertainty far from every point: sqrt(s^2 + var of the mean)."""
        return math.sqrt(self.signal**2 + 1.0 / self._A)

    def leave_one_out(self) -> LeaveOneOut:
        """:class:`LeaveOneOut` of the points (empty below two points)."""
        k = len(self.y)
        residuals, std = np.zeros(0), np.zeros(0)
        if k >= 2:
            residuals, std = np.empty(k), np.empty(k)
            for i in range(k):
                keep = np.arange(k) != i
                refit = Kriging(
                    self.X[keep],
                    self.y[keep],
                    self.noise[keep],
                    (self.signal, self.length) if self.borrowed else None,
                )
                mean, sd = refit.predict(self.X[i])
                residuals[i] = self.y[i] - mean[0]
                std[i] = math.sqrt(sd[0] ** 2 + self.noise[i])
        return LeaveOneOut(residuals, std)


@dataclass(frozen=True)
class ErrorEstimate:
    """The map's answer for one model and observable at one parameter set."""

    error: float
    """Interpolated relative error model/3D - 1 (signed)."""
    uncertainty: float
    """Relative uncertainty of ``error``: exp of the kriging's predictive standard deviation of
    the log error, minus 1."""
    group: str
    points: int
    """Design points behind the estimate."""
    outside: tuple[str, ...]
    """Coordinates in which the parameters lie outside the group's range (empty: inside)."""

    @property
    def expected(self) -> float:
        """What the runner compares with the target: ``|error| + uncertainty``."""
        return abs(self.error) + self.uncertainty


@dataclass(frozen=True)
class _GroupMap:
    kriging: Kriging
    lo: np.ndarray
    hi: np.ndarray
    ids: tuple[str, ...]

    def scaled(self, x: np.ndarray) -> np.ndarray:
        return (x - self.lo) / np.where(self.hi > self.lo, self.hi - self.lo, 1.0)


class ErrorMap:
    """Expected relative error of each model in :data:`MODEL_KEYS` for each observable of
    :data:`OBSERVABLES`, as a function of the parameters (module docstring).

    Each (group, model, observable) is built when first asked for (a scene needs only its own
    group and the runner's candidate models).

    Args:
        ensemble: the reference ensemble (default: the shipped one).
        models: model keys to map (default :data:`MODEL_KEYS`).
    """

    def __init__(
        self, ensemble: ReferenceEnsemble | None = None, models=MODEL_KEYS, *, cache: bool = False
    ):
        self.ensemble = load_reference_ensemble() if ensemble is None else ensemble
        self.models = tuple(models)
        self.source = self.ensemble.source
        self._points: dict[str, list] = {}
        for point in self.ensemble:
            if math.isfinite(point.n) and point.n > 0 and math.isfinite(point.R_mean):
                self._points.setdefault(group_of(point.params), []).append(point)
        self._maps: dict[tuple[str, str, str], _GroupMap | None] = {}
        self._predictions: dict[tuple[str, str], dict] = {}
        self._cache = _PredictionCache() if cache else None

    def _prediction(self, model: str, point) -> dict:
        key = (model, point.id)
        if key not in self._predictions:
            if model == "reduced":  # stored in the ensemble
                self._predictions[key] = _predict(model, point)
            elif self._cache is not None:
                self._predictions[key] = self._cache.get(model, point)
            else:
                self._predictions[key] = _predict(model, point)
        return self._predictions[key]

    def _log_errors(self, model: str, observable: str, points) -> np.ndarray:
        name = OBSERVABLES[observable]
        return np.array(
            [_log_error(self._prediction(model, p).get(name), getattr(p, name)) for p in points]
        )

    @functools.cached_property
    def design_errors(self) -> dict[tuple[str, str], dict[str, float]]:
        """(model, observable) -> {point id: relative error} at every design point (fit and test),
        for the observables each model predicts (:data:`PREDICTED_OBSERVABLES`)."""
        out: dict[tuple[str, str], dict[str, float]] = {}
        for points in self._points.values():
            for model in self.models:
                for obs in (o for o in OBSERVABLES if predicts(model, o)):
                    y = self._log_errors(model, obs, points)
                    for p, value in zip(points, y, strict=True):
                        out.setdefault((model, obs), {})[p.id] = math.expm1(value)
        if self._cache is not None:
            self._cache.save()
        return out

    def _map(self, group: str, model: str, observable: str) -> _GroupMap | None:
        key = (group, model, observable)
        if key in self._maps:
            return self._maps[key]
        self._maps[key] = None
        points = self._points.get(group, [])
        if (
            model not in self.models
            or observable not in OBSERVABLES
            or not predicts(model, observable)
            or not points
        ):
            return None
        # a calibrated model is mapped out of sample: on the test points (and the fit points of
        # kinds its constant was not fitted on, FITTED_KINDS)
        points = [p for p in points if _out_of_sample(model, observable, p)]
        y = self._log_errors(model, observable, points)
        ok = np.isfinite(y)
        points = [p for p, good in zip(points, ok, strict=True) if good]
        if not points:
            return None
        names = GROUP_COORDINATES[group]
        X = np.array([coordinates(p.params, names) for p in points])
        if group == "breakage":
            lo, hi = _design_bounds(self.ensemble.meta, names)
        else:  # a few hand-picked points: their own range
            lo, hi = X.min(axis=0), X.max(axis=0)
        se_name = OBSERVABLES[observable] + "_se"
        noise = np.array([(getattr(p, se_name) or 0.0) ** 2 for p in points])
        hyperparameters = None
        if len(points) < MIN_POINTS_FOR_HYPERPARAMETERS:
            donor = self._map("breakage", model, observable) if group != "breakage" else None
            if donor is not None:
                hyperparameters = (donor.kriging.signal, donor.kriging.length)
            elif len(points) < 2:
                return None
        scaled = (X - lo) / np.where(hi > lo, hi - lo, 1.0)
        fit = None if self._cache is None else self._cache.fit
        kriging = Kriging(scaled, y[ok], noise, hyperparameters, fit=fit)
        gmap = _GroupMap(kriging, lo, hi, tuple(p.id for p in points))
        self._maps[key] = gmap
        if self._cache is not None:
            self._cache.save()
        return gmap

    def groups(self, model: str, observable: str) -> list[str]:
        """The groups in which ``model``'s ``observable`` is mapped."""
        return [g for g in self._points if self._map(g, model, observable) is not None]

    def kriging(self, model: str, observable: str, group: str = "breakage") -> Kriging:
        """The fitted :class:`Kriging` of one group (its hyperparameters, mean and points)."""
        _require_predicted(model, observable)
        gmap = self._map(group, model, observable)
        if gmap is None:
            raise KeyError(f"no map of {model!r} {observable!r} in group {group!r}")
        return gmap.kriging

    def point_ids(self, model: str, observable: str, group: str = "breakage") -> tuple[str, ...]:
        """The ids of the design points one group's map is built on (its out-of-sample points)."""
        _require_predicted(model, observable)
        gmap = self._map(group, model, observable)
        return () if gmap is None else gmap.ids

    def leave_one_out_check(
        self, model: str, observable: str, group: str = "breakage"
    ) -> LeaveOneOut:
        """Out-of-sample check of the map's uncertainty (:meth:`Kriging.leave_one_out`)."""
        return self.kriging(model, observable, group).leave_one_out()

    def leave_one_out(self, model: str, observable: str, group: str = "breakage") -> np.ndarray:
        """Relative leave-one-out residuals (exp of the log residual, minus 1) of one group."""
        return np.expm1(self.leave_one_out_check(model, observable, group).residuals)

    def estimate(self, params: Parameters, model: str, observable: str) -> ErrorEstimate | None:
        """The expected error of ``model`` for ``observable`` at ``params`` (None: not mapped,
        also for a pressure law the ensemble does not hold, e.g. a user's registered law).

        Raises :class:`NotPredictedError` where the model does not predict the observable at all
        (:data:`PREDICTED_OBSERVABLES`: the SI theory's and the cell model's polydispersity)."""
        _require_predicted(model, observable)
        if params.pressure_law not in MAPPED_LAWS:
            return None
        group = group_of(params)
        gmap = self._map(group, model, observable)
        if gmap is None:
            return None
        names = GROUP_COORDINATES[group]
        x = coordinates(params, names)
        outside = tuple(
            name
            for name, v, lo, hi in zip(names, x, gmap.lo, gmap.hi, strict=True)
            if not (lo - 1e-9 <= v <= hi + 1e-9)
        )
        mean, std = gmap.kriging.predict(gmap.scaled(x))
        return ErrorEstimate(
            error=math.expm1(mean[0]),
            uncertainty=math.expm1(std[0]),
            group=group,
            points=len(gmap.kriging.y),
            outside=outside,
        )


def params_key(params: Parameters) -> str:
    """sha256 of a parameter set (its sorted JSON): names a prediction at these parameters."""
    text = dumps_json(params.to_dict(), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """sha256 of the source of every module of the package and of the numpy/scipy/python versions:
    what a theory prediction depends on besides its parameters."""
    digest = hashlib.sha256()
    for package in (elastocav, elastocav.theory):
        root = Path(package.__file__).parent
        for path in sorted(root.rglob("*.py")):
            digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    digest.update(f"numpy {np.__version__} scipy {scipy.__version__} {sys.version}".encode())
    return digest.hexdigest()


class _PredictionCache:
    """The theory's predictions at design points and the kriging's fitted hyperparameters, in one
    JSON file per code fingerprint.

    A fit is stored under the hash of its exact inputs (distances, log errors, noise): the same
    inputs give the same maximum, so a stored fit returns :func:`fit_hyperparameters`'s answer to
    the bit (JSON keeps a float's repr), and new points or new predictions make a new key.
    """

    def __init__(self):
        folder = cache_dir()
        self.path = None if folder is None else folder / f"error_map_{code_fingerprint()[:24]}.json"
        self.entries: dict[str, dict] = {}
        self.fits: dict[str, list[float]] = {}
        self.dirty = False
        if self.path is not None:
            try:
                data = json.loads(self.path.read_text())
                if data.get("code") == code_fingerprint():
                    self.entries = dict(data["predictions"])
                    self.fits = {
                        str(k): [float(v[0]), float(v[1])] for k, v in data["fits"].items()
                    }
            except (OSError, ValueError, KeyError, TypeError, AttributeError, IndexError):
                self.entries, self.fits = {}, {}  # no file yet, or a broken one: recompute

    @staticmethod
    def _key(model: str, point) -> str:
        return f"{model}|{params_key(point.params)}"

    def get(self, model: str, point) -> dict:
        key = self._key(model, point)
        if key not in self.entries:
            self.entries[key] = _predict(model, point)
            self.dirty = True
        return self.entries[key]

    def fit(self, distances, y, noise) -> tuple[float, float]:
        """:func:`fit_hyperparameters`, stored under the hash of its inputs."""
        digest = hashlib.sha256()
        for array in (distances, y, noise):
            array = np.ascontiguousarray(array, dtype=float)
            digest.update(repr(array.shape).encode() + array.tobytes())
        key = digest.hexdigest()
        if key not in self.fits:
            self.fits[key] = list(fit_hyperparameters(distances, y, noise))
            self.dirty = True
        signal, length = self.fits[key]
        return signal, length

    def save(self) -> None:
        if self.path is None or not self.dirty:
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            write_json_atomic(
                self.path,
                {
                    "kind": "elastocav.error_map_cache",
                    "code": code_fingerprint(),
                    "predictions": self.entries,
                    "fits": self.fits,
                },
                indent=None,
            )
            self.dirty = False
        except OSError:  # a read-only home: the map works without its cache
            pass


#: The cell model's predictions at the design points (module docstring), package data.
CELL_PREDICTIONS = "data/cell_fast_predictions.json"
#: The buffered cell's n_cell at the design points (density model ``"cell"``), package data.
CELL_UPTAKE_PREDICTIONS = "data/cell_uptake_predictions.json"


@functools.lru_cache(maxsize=1)
def cell_model_predictions() -> dict[str, dict]:
    """Point id -> the fast path's ``{"params", "n", "R_mean", ...}`` (or ``{"params", "error"}``)
    from :data:`CELL_PREDICTIONS`; empty without the file."""
    try:
        text = resources.files("elastocav").joinpath(CELL_PREDICTIONS).read_text()
    except FileNotFoundError:  # pragma: no cover - the file is package data
        return {}
    return dict(json.loads(text)["points"])


@functools.lru_cache(maxsize=1)
def cell_uptake_predictions() -> dict[str, dict]:
    """Point id -> ``{"params", "n_cell", ...}`` from :data:`CELL_UPTAKE_PREDICTIONS` (written by
    ``python bench/cell_calibration.py --write``); empty without the file."""
    try:
        text = resources.files("elastocav").joinpath(CELL_UPTAKE_PREDICTIONS).read_text()
    except FileNotFoundError:  # pragma: no cover - the file is package data
        return {}
    return dict(json.loads(text)["points"])


def _predict_cell(point) -> dict:
    """Model ``"cell"`` at a design point from its stored n_cell ([C2]-[C3] of
    :func:`elastocav.theory.cell.prediction_from_cell`: no cell run, no numba); {} where the file
    holds no n_cell for these parameters (``python bench/cell_calibration.py --write``)."""
    stored = cell_uptake_predictions().get(point.id)
    if stored is None or stored.get("params") != params_key(point.params):
        return {}
    n_cell = stored.get("n_cell")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pred = prediction_from_cell(point.params, math.nan if n_cell is None else float(n_cell))
    return {"n": pred.n, "R_mean": pred.R_final, "polydispersity": pred.polydispersity}


def _predict(model: str, point) -> dict:
    """A model's n, R_mean and (where it predicts one) polydispersity at a design point ({}: no
    answer)."""
    if model == "reduced":
        fast = cell_model_predictions().get(point.id)
        if fast is not None and fast["params"] == params_key(point.params):
            return {k: fast[k] for k in ("n", "R_mean") if k in fast}
        return point.predictions.get("reduced", {})
    if model == "theory:cell":
        return _predict_cell(point)
    name = model.split(":", 1)[1]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pred = predict_density(point.params, model=name)
    except ValueError:  # no cavitation in this model: no error to map
        return {}
    out = {"n": pred.n, "R_mean": pred.R_final}
    if pred.polydispersity is not None:
        out["polydispersity"] = pred.polydispersity
    return out


def _require_predicted(model: str, observable: str) -> None:
    if observable in OBSERVABLES and not predicts(model, observable):
        who = [m for m in MODEL_KEYS if predicts(m, observable)]
        raise NotPredictedError(
            f"model {model!r} does not predict {observable!r} (not predicted: no error to map); "
            f"the models that predict it: {', '.join(who)}"
        )


def _log_error(value, reference: float) -> float:
    if value is None or not (reference > 0) or not (value > 0):
        return math.nan
    return math.log(value / reference)


@functools.lru_cache(maxsize=1)
def default_error_map() -> ErrorMap:
    """The map of the shipped ensemble (built once per process, each part when first asked for),
    with the prediction cache."""
    return ErrorMap(cache=True)
