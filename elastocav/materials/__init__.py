"""Pressure laws of the elastic matrix, one module each, and their registry.

``get_material(params)`` (or ``params.material``) returns the :class:`Material` of
``params.pressure_law``. Adding a law: a module with a :class:`Material` subclass and one
:func:`register` line below.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .base import (
    MATERIALS,
    MODELS,
    Material,
    UniformThresholds,
    UnsupportedModelError,
    laplace_pressure,
    laplace_pressure_derivative,
    material_class,
    register,
)
from .breakage import Breakage
from .neo_hookean import NeoHookean

if TYPE_CHECKING:  # type hints only: the parameters module imports this registry
    from elastocav.parameters import Parameters

__all__ = [
    "MATERIALS",
    "MODELS",
    "Breakage",
    "Material",
    "NeoHookean",
    "UniformThresholds",
    "UnsupportedModelError",
    "get_material",
    "laplace_pressure",
    "laplace_pressure_derivative",
    "material_class",
    "models_supporting",
    "register",
]

register(Breakage)
register(NeoHookean)


def get_material(params: Parameters) -> Material:
    """The material (pressure law bound to ``params``) that ``params.pressure_law`` names."""
    return material_class(params.pressure_law)(params)


def models_supporting(params: Parameters) -> tuple[str, ...]:
    """The models (in the order of :data:`MODELS`, cheap first) that can run this parameter set."""
    supports = material_class(params.pressure_law).supports
    return tuple(m for m in MODELS if m in supports)
