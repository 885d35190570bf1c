"""Numerical settings of the 3D solver: the time integrator and the droplet-grid coupling.

The schemes themselves are in :mod:`~elastocav.validation.steppers` (one class per
:class:`Integrator`); the coupling in :mod:`~elastocav.validation.coupling`.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from elastocav.validation.coupling import Coupling

__all__ = ["Integrator", "SolverConfig"]


class Integrator(enum.Enum):
    """Time integration scheme."""

    EXPLICIT = "explicit"  #: forward Euler (the paper's method)
    FAST = "fast"  #: exact diffusion propagator + implicit exchange, adaptive dt


@dataclass(frozen=True, kw_only=True)
class SolverConfig:
    """Numerical settings of the 3D solver (physical settings are in Parameters and Box)."""

    integrator: Integrator = Integrator.FAST
    """Time stepper."""
    coupling: Coupling = Coupling.SPHERE
    """Droplet-grid coupling."""
    dt_max: float = 2.0
    """Largest step of the fast integrator, in s."""
    dt_initial: float = 0.01
    """First step of the fast integrator, in s (then at most doubled per step)."""
    growth_tolerance: float = 0.01
    """Fast integrator: largest relative radius change of any droplet in one step."""
    explicit_safety: float = 0.9
    """Explicit integrator: fraction of the forward-Euler stability limits used as dt."""
    kernel_width_cells: float = 1.0
    """s_h: smallest coupling-kernel width, in grid cells (sphere coupling)."""
    kernel_width_radii: float = 1.5
    """s_R: coupling-kernel width in droplet radii once that is wider (sphere coupling)."""
    kernel_cutoff: float = 2.0
    """Kernel cut at this many widths."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "integrator", Integrator(self.integrator))
        object.__setattr__(self, "coupling", Coupling(self.coupling))
        for name in (
            "dt_max",
            "dt_initial",
            "growth_tolerance",
            "kernel_width_cells",
            "kernel_width_radii",
            "kernel_cutoff",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"parameter {name}={v!r} outside the allowed range: finite > 0")
        if not (0 < self.explicit_safety <= 1):
            raise ValueError(f"parameter explicit_safety={self.explicit_safety!r}: need (0, 1]")
        if self.kernel_width_radii < 1.2:
            raise ValueError(
                f"parameter kernel_width_radii={self.kernel_width_radii!r}: need >= 1.2 so that "
                "the self-potential correction 4 pi g R/h stays below 1"
            )
