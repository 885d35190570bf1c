"""elastocav: droplets that grow inside elastic matrices and break them (cavitate).

A toolkit for the theory of Vidal-Henriquez & Zwicker, "Cavitation controls droplet sizes in elastic
media": the mean-field analytic theory (:mod:`elastocav.theory`), a reduced radial cell model
(:mod:`elastocav.reduced`) and the full 3D many-droplet solver (:mod:`elastocav.validation`).
"""

from elastocav.parameters import C0_PAPER, ELL_PAPER, Parameters, PressureLaw
from elastocav.presets import PRESETS, get_preset
from elastocav.protocols import CoolingProtocol
from elastocav.results import load  # reads any result file (run, reduced, simulate): ground only

__version__ = "0.1.0"

__all__ = [
    "C0_PAPER",
    "ELL_PAPER",
    "PRESETS",
    "CoolingProtocol",
    "Parameters",
    "PressureLaw",
    "__version__",
    "get_preset",
    "load",
]
