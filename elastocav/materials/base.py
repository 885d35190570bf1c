r"""What every pressure law provides: the :class:`Material` interface and the law registry.

A material is a pressure law P_E(R) of the matrix (Eq. [Growth_condition]: P = P_gamma + P_E) with
its per-droplet heterogeneity, bound to one :class:`~elastocav.parameters.Parameters`. The models
(theory, reduced, 3d) ask the material for everything that depends on the law, and a material
declares in :attr:`Material.supports` which models can run it. Adding a law is one new module with
a subclass and one :func:`register` call in :mod:`elastocav.materials`.

Two threshold distributions belong to a law:

* :meth:`Material.thresholds` -- the per-droplet parameter the 3D solver samples (Breakage: the
  cavitation pressure P_cav^(i) in Pa; Neo-Hookean: the mesh size ell_i in um);
* :meth:`Material.growth_thresholds` -- the driving strength g above which a droplet grows without
  bound (Eq. [Growth_condition] at every R), over the nucleated droplets; its CDF is
  Eq. [Cummulative_distribution] (:meth:`Material.threshold_cdf`). For Breakage the two coincide;
  every Neo-Hookean droplet grows above 5E/6 whatever its ell_i.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

if TYPE_CHECKING:  # type hints only: the parameters module imports this registry
    from elastocav.parameters import Parameters

__all__ = [
    "MATERIALS",
    "MODELS",
    "Material",
    "UniformThresholds",
    "UnsupportedModelError",
    "laplace_pressure",
    "laplace_pressure_derivative",
    "material_class",
    "register",
]

#: The models of elastocav, cheap to expensive: the SI theory, the radial cell model, the 3D solver.
MODELS = ("theory", "reduced", "3d")


class UnsupportedModelError(ValueError):
    """A model was asked to run a pressure law that it cannot run."""


def laplace_pressure(R, gamma):
    r"""Laplace pressure :math:`P_\gamma = 2\gamma/R` (text after Eq. [Growth_condition])."""
    return 2.0 * np.asarray(gamma) / np.asarray(R, dtype=float)


def laplace_pressure_derivative(R, gamma):
    r""":math:`dP_\gamma/dR = -2\gamma/R^2`."""
    return -2.0 * np.asarray(gamma) / np.asarray(R, dtype=float) ** 2


@dataclass(frozen=True)
class UniformThresholds:
    """Thresholds uniform in [low, high] (``width = high - low``; 0: every droplet has ``low``).

    ``width`` is stored, not recomputed, so that a law whose parameters give the width (the
    Breakage eta) uses exactly that number.
    """

    low: float
    high: float
    width: float

    @classmethod
    def between(cls, low: float, high: float) -> UniformThresholds:
        return cls(low=float(low), high=float(high), width=float(high) - float(low))

    @classmethod
    def starting_at(cls, low: float, width: float) -> UniformThresholds:
        return cls(low=float(low), high=float(low) + float(width), width=float(width))

    def sample(self, gen: np.random.Generator, size) -> np.ndarray:
        """``size`` thresholds drawn with ``gen`` (one uniform draw each, also when width = 0)."""
        return gen.uniform(self.low, self.high, size=size)

    def cdf(self, x):
        r"""Fraction of thresholds <= x: :math:`\min(1, \max(0, (x - \mathrm{low})/\mathrm{width}))`,
        a unit step at ``low`` when width = 0 (Eq. [Cummulative_distribution], capped at 1)."""
        x = np.asarray(x, dtype=float)
        if self.width == 0.0:
            return np.where(x >= self.low, 1.0, 0.0)
        return np.clip((x - self.low) / self.width, 0.0, 1.0)


class Material(abc.ABC):
    """A pressure law of the matrix with its per-droplet heterogeneity, for one parameter set.

    Subclasses set the class attributes and implement the abstract methods. Per-droplet arguments
    ``threshold`` (arrays broadcasting with R) default to :meth:`default_threshold`.
    """

    name: ClassVar[str]
    """Value of ``Parameters.pressure_law`` that selects this law (e.g. ``"breakage"``)."""
    title: ClassVar[str]
    """Name for people and plots (e.g. ``"Breakage"``)."""
    supports: ClassVar[frozenset[str]]
    """The models (of :data:`MODELS`) that can run this law."""
    threshold_name: ClassVar[str]
    """Symbol of the per-droplet parameter (``"P_cav"``, ``"ell"``), for messages and files."""
    threshold_unit: ClassVar[str]
    """Unit of the per-droplet parameter (``"Pa"``, ``"um"``)."""
    lowest_growth_threshold: ClassVar[str]
    """Symbol of the lowest growth threshold in messages (``"P_cav_min"``, ``"5E/6"``)."""
    cell_uptake: ClassVar[bool] = False
    """Whether the cell model's uptake by held sub-threshold droplets
    (:func:`elastocav.reduced.dynamics.compute_held_material`, a closed form over a linear ramp
    with uniform thresholds) describes this law."""

    def __init__(self, params: Parameters) -> None:
        self.params = params

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"

    # ---------------------------------------------------------------------- parameters and models
    @classmethod
    def parameter_constraints(cls, params: Parameters) -> list[tuple[str, bool, str]]:
        """Checks this law adds to the parameter validation: ``(name, ok, allowed range)`` each."""
        return []

    def require(self, model: str) -> None:
        """Raise :class:`UnsupportedModelError` unless ``model`` can run this law."""
        if model not in self.supports:
            able = ", ".join(repr(m) for m in MODELS if m in self.supports) or "none"
            raise UnsupportedModelError(
                f"parameter pressure_law={self.name!r}: the {model!r} model cannot run the "
                f"{self.title} law; models that can: {able}"
            )

    # ------------------------------------------------------------------ per-droplet heterogeneity
    @abc.abstractmethod
    def thresholds(self) -> UniformThresholds:
        """Distribution of the per-droplet parameter over the nucleated droplets."""

    def default_threshold(self) -> float:
        """The per-droplet parameter of a droplet that is not given one: the lowest threshold."""
        return self.thresholds().low

    def sample_thresholds(self, gen: np.random.Generator, size) -> np.ndarray:
        """Per-droplet parameters of ``size`` droplets, drawn with ``gen`` (the 3D solver's)."""
        return self.thresholds().sample(gen, size)

    def _threshold(self, threshold):
        return self.default_threshold() if threshold is None else threshold

    # ------------------------------------------------------------------------------ pressure law
    @abc.abstractmethod
    def elastic_pressure(self, R, threshold=None):
        """P_E(R) in Pa of a droplet with per-droplet parameter ``threshold``."""

    @abc.abstractmethod
    def elastic_pressure_derivative(self, R, threshold=None):
        """dP_E/dR in Pa/um."""

    @abc.abstractmethod
    def elastic_energy(self, R, threshold=None):
        r""":math:`F_E = \int P_E\,dV` in Pa um^3 (Eq. [Free_energy_noP]), 0 at R = 0."""

    def pressure(self, R, threshold=None):
        """Total pressure P = P_gamma + P_E of Eq. [Growth_condition], in Pa."""
        gamma = self.params.gamma
        P = self.elastic_pressure(R, threshold)
        return P + (laplace_pressure(R, gamma) if gamma else 0.0)

    def pressure_derivative(self, R, threshold=None):
        """dP/dR of :meth:`pressure`, in Pa/um."""
        gamma = self.params.gamma
        d = self.elastic_pressure_derivative(R, threshold)
        return d + (laplace_pressure_derivative(R, gamma) if gamma else 0.0)

    # ------------------------------------------------------------------- growth (cavitation)
    @abc.abstractmethod
    def growth_pressure(self, threshold=None):
        """Driving strength g (Pa) above which a droplet grows without bound: the supremum of its
        elastic pressure over R (surface tension neglected, as in the paper's simulations)."""

    @abc.abstractmethod
    def growth_thresholds(self) -> UniformThresholds:
        """Distribution of :meth:`growth_pressure` over the nucleated droplets."""

    def intact_pressure(self, R, threshold=None):
        """The elastic pressure before cavitation, continued smoothly beyond R_cav (for the
        ``"reduced"`` cell model, which declares cavitation itself when R passes R_cav)."""
        raise NotImplementedError(f"the {self.title} law defines no intact-mesh branch")

    def broken_pressure(self, R, threshold=None):
        """The elastic pressure on a droplet after cavitation (for the ``"reduced"`` cell model)."""
        raise NotImplementedError(f"the {self.title} law defines no pressure after cavitation")

    def pressure_jump_radius(self) -> float | None:
        """The radius (um) at which the pressure law jumps (a discontinuous right-hand side of the
        droplets' dynamics, which etd2 can locate per droplet: ``SolverConfig.locate_crossings``),
        or None for a continuous law."""
        return None

    def threshold_error(self, threshold: float) -> str | None:
        """None if ``threshold`` is a valid per-droplet parameter, else its allowed range (text)."""
        return None if np.isfinite(threshold) else "a finite number"

    @abc.abstractmethod
    def cavitated_pressure(self) -> float:
        """Pressure (Pa) on a droplet that has cavitated (R > R_cav), as the SI theory takes it."""

    def threshold_cdf(self, P):
        r"""Fraction :math:`\mathcal F` of nucleated droplets that grow at driving strength P,
        Eq. [Cummulative_distribution] (the CDF of :meth:`growth_thresholds`, capped at 1)."""
        return self.growth_thresholds().cdf(P)

    def grows(self, g, threshold=None):
        """The growth criterion: whether driving ``g`` (Pa) exceeds the droplet's growth pressure."""
        return np.asarray(g) > self.growth_pressure(threshold)

    def self_consistency_inputs(self) -> dict[str, float]:
        """Inputs of the SI self-consistency theory (theory.density) in its parametrisation:
        growth thresholds uniform in [P_cav_min, P_cav_min + eta_over_m m], P_inf once cavitated."""
        g = self.growth_thresholds()
        return {
            "P_cav_min": g.low,
            "eta_over_m": g.width / self.params.m,
            "P_inf": self.cavitated_pressure(),
        }


#: Registered laws: ``Parameters.pressure_law`` value -> Material subclass.
MATERIALS: dict[str, type[Material]] = {}


def register(cls: type[Material]) -> type[Material]:
    """Register a Material subclass under ``cls.name`` (usable as a class decorator)."""
    unknown = set(cls.supports) - set(MODELS)
    if unknown:
        raise ValueError(f"{cls.__name__}.supports names unknown models {sorted(unknown)}")
    MATERIALS[cls.name] = cls
    return cls


def material_class(name: str) -> type[Material]:
    """The registered law called ``name``; ``ValueError`` naming the allowed ones otherwise."""
    try:
        return MATERIALS[name]
    except (KeyError, TypeError):
        allowed = ", ".join(repr(k) for k in MATERIALS)
        raise ValueError(
            f"parameter pressure_law={name!r} is outside the allowed range: one of {allowed}"
        ) from None
