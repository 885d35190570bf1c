"""Numerical settings of the 3D solver: the time integrator and the droplet-grid coupling.

The schemes themselves are in :mod:`~elastocav.validation.steppers` (one class per
:class:`Integrator`); the coupling in :mod:`~elastocav.validation.coupling`.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from elastocav.validation.coupling import Coupling

__all__ = ["Integrator", "SolverConfig"]


class Integrator(enum.Enum):
    """Time integration scheme."""

    EXPLICIT = "explicit"  #: forward Euler (the paper's method)
    FAST = "fast"  #: Lie splitting: exact diffusion propagator + implicit exchange (1st order)
    ETD2 = "etd2"  #: exponential integrator for the field + Rosenbrock for droplets (2nd order)


@dataclass(frozen=True, kw_only=True)
class SolverConfig:
    """Numerical settings of the 3D solver (physical settings are in Parameters and Box)."""

    integrator: Integrator | None = None
    """Time stepper; None (default) picks by coupling: ``explicit`` for ``point`` (the paper's
    method is point sink AND forward Euler), else ``etd2`` (second order)."""
    coupling: Coupling = Coupling.SPHERE
    """Droplet-grid coupling."""
    dt_max: float = 2.0
    """Largest step of the fast and etd2 integrators, in s. The fast (first-order) integrator
    needs it for accuracy. etd2's error control sets its step by itself since the fixes of
    docs/validation_solver.md ("etd2's answer depended on dt_max"): with dt_max = 1e9 the
    final radii of the Fig. 3 100 um scene move by 3e-3 um at tol 1e-2 and 1.4e-3 um at tol
    3e-3, of its alpha = 1e-6 version (t_final 15900 s) by 0.009 / 0.001 um, against the
    reference (bench/bench_convergence.md has the whole table). The 2 s default is kept: on the
    Fig. 3 scene the error estimate, not dt_max, sets 660 of 771 steps (200 um; dt_max only
    before t = 300 s), so removing it saves 6-9 % of the steps for twice the step error
    (docs/validation_solver.md, "Where the steps and the time go"), and recorded default results
    and budget.minimum_steps stay valid. For slow quenches pass dt_max=1024 together with
    long_step_time=1 (the Fig. 3 set at alpha = 1e-6: 1657 steps and 8.1e-5 um against the
    default's 7961 and 2.5e-4; not the default because it takes more steps on the Fig. 3 boxes
    of 200 um and more: docs/validation_solver.md, "Long steps"); dt_max=1e9 with the plain
    rule (the advice before) is not controlled there (5.1e-2 um at tol 1e-2). With the background drift (the default since 2026-12-22) dt_max sets
    most of the Fig. 3 scene's steps after the cavitation window (100 um: 457 steps, 104 with
    dt_max unbounded) and keeps the slow quench accurate (docs/validation_solver.md, "Fewer
    steps")."""
    dt_initial: float = 0.01
    """First step of the fast and etd2 integrators, in s (then at most doubled per step)."""
    growth_tolerance: float = 0.01
    """Fast integrator: largest relative radius change of any droplet in one step."""
    error_tolerance: float = 1e-2
    """etd2: largest estimated local error of any droplet radius in one step, relative to R."""
    fft_workers: int = 1
    """etd2: threads of scipy.fft (-1: all cores). One by default: on the 2-core benchmark machine,
    idle, two threads were slower at 200 um (h 4: 14.2 / 16.9 s against 12.8 / 11.9 s wall,
    interleaved, 2026-12-18) and no faster at 400 um or 1 mm (h 5: within 1-8 %, both ways), for
    ~10 % more CPU; the transforms give the same bits either way (bench/bench_validation.md,
    "Idle run"; rerun with ``python bench/bench_validation.py --fft-threads --sizes 200``, and
    ``--sizes 400 --extrapolate-from 400 --extrapolate-steps 200`` for the 400 um rows)."""
    field_dtype: str = "float64"
    """etd2: precision of the field's transforms, ``"float64"`` or ``"float32"`` (the field and
    the material balance stay float64 either way)."""
    explicit_safety: float = 0.9
    """Explicit integrator: fraction of the forward-Euler stability limits used as dt."""
    kernel_width_cells: float = 1.0
    """s_h: smallest coupling-kernel width, in grid cells (sphere coupling)."""
    kernel_width_radii: float = 1.5
    """s_R: coupling-kernel width in droplet radii once that is wider (sphere coupling)."""
    kernel_cutoff: float = 2.0
    """Kernel cut at this many widths."""
    far_field_correction: bool = True
    """``sphere`` coupling: read the smooth far field at the droplet's centre, not its kernel
    average -- the read less m2_i/(6D) times the rate of change of the droplet's background
    over the last accepted step (the far-field correction of
    :mod:`~elastocav.validation.coupling`; it makes std R / <R> independent of the kernel
    width). False: the kernel average (``sphere`` before the correction, kept for comparison).
    No effect on ``sphere_self`` (kept as it was: the coupling before the overlap correction)
    or ``point`` (the paper's sink reads its cell)."""

    equilibrium_drift: str = "background"
    """etd2: the non-autonomous term f_t of its W-method, the drift of each droplet's
    equilibrium (ExponentialRosenbrockStepper). ``"background"`` (default since 2026-12-22):
    df/dt at fixed V through c_sat(t) AND the droplet's background, whose rate is the far-field
    correction's filtered one (validation/far_field.py; sampled for this term also where the
    correction is off). ``"c_sat"``: through c_sat(t) alone, at a fixed field (the default
    before), which pushes intact droplets along a drift that does not happen once the field near
    them follows the cavitated droplets' c_eq. Measured (bench/bench_validation.md, "Fewer
    steps"; reference tol 1e-4 or 3e-4): Fig. 3 scene 100 um 576 -> 457 steps, rms error of the
    cavitated radii 6.6e-3 -> 2.5e-3 um; 200 um (h 4) 773 -> 546 steps, 3.5e-3 -> 1.9e-3 um; the
    slow quench (alpha = 1e-6, dt_max 2 s) the same 7961 steps and 2.47e-4 um either way. With
    dt_max unbounded and the plain step rule the background term's error is poorly controlled on
    slow quenches (5.1e-2 / 2.0e-2 um at tol 1e-2 / 3e-3, against c_sat's 8.1e-3 / 9.3e-4; its
    stiff intact droplets run into a 2-cycle with their background's rate at steps of ~5 s and
    more); use long_step_time there (docs/validation_solver.md, "Long steps")."""

    long_step_time: float | None = None
    """etd2: tau (s) beyond which a step must meet a tighter error bound, error_tolerance x
    (tau/dt)^2 for a step dt > tau; None: error_tolerance at any dt (the rule before). Meant for
    dt_max >> tau: the embedded estimate does not see the error that steps longer than a few s
    make with the background drift (the drift's rate is a secant over the last step, and stiff
    intact droplets then run into a 2-cycle whose amplitude the tolerance holds, the cavitated
    droplets' error accumulating over the long steps; docs/validation_solver.md, "Long steps").
    Measured (bench/bench_validation.md, "Long steps"; dt_max = 1024 s, tau = 1 s, tol 1e-2):
    slow quench (Fig. 3 set at alpha = 1e-6, 100 um) 1657 steps, 8.1e-5 um against the
    default's 7961 and 2.5e-4; Fig. 3 100 um 376 steps, 2.46e-3 um against 457 and 2.47e-3;
    but Fig. 3 200 um 610 steps against 544 (it judges the late 1-2 s steps more strictly),
    hence not the default."""

    locate_crossings: bool = False
    """etd2: locate each droplet's crossing of the radius where its pressure law jumps (Breakage:
    R_cav, P_cav -> P_inf) inside the W-step instead of letting the error estimate reject the step
    down to it (ExponentialRosenbrockStepper, "Located crossings"). Off by default: it changes
    the answers beyond rounding (within the time-step error, measured in docs/validation_solver.md,
    "Located crossings"), and the recorded 3D results were made without it."""

    error_radius_floor: float | None = None
    """etd2: a droplet smaller than this radius (um) has its step error judged against the floor
    instead of its own radius, i.e. an absolute tolerance error_tolerance x floor on small
    droplets; None (default): relative to R for every droplet. Once the crossings are located
    (``locate_crossings``) the cavitation window's steps are set by small intact droplets with
    high thresholds dissolving toward ell as their neighbours cavitate (R 0.12-0.33 R_cav at
    400 um), which hold almost no material; a floor of R_cav stops them from setting the step
    (docs/validation_solver.md, "Located crossings"). Measured with ``locate_crossings``, floor
    R_cav: 400 um 451 steps against 635 (located alone) and 842 (default), rms error of the
    cavitated radii 1.3e-3 against 6.2e-4 / 6.7e-4 um; 1 mm periodic 523 steps, 824 s against the
    default's 1294 and 1940 s, 3 of 4566 more droplets cavitate (floor 0.4 R_cav: 721 steps, 1093
    s, 1 more). Off by default, as ``locate_crossings``: the error of the intact droplets just
    below R_cav, which decide n, is then no longer controlled relative to their size
    (``error_jump_distance`` keeps it so)."""

    error_jump_distance: bool = False
    """etd2: a droplet below the radius where its pressure law jumps (Breakage: R_cav; no effect for a
    law without a jump) has its step error judged against max(R, R_cav - R) instead of R:
    relative to how far it is from crossing, the distance that decides whether it cavitates. So
    droplets from R_cav / 2 up keep the default's relative control (unlike a floor of R_cav),
    and the small dissolving intact droplets that set the steps once the crossings are located
    get an absolute tolerance of about error_tolerance x R_cav (docs/validation_solver.md,
    "Located crossings", "The distance rule"). Measured with ``locate_crossings`` (Fig. 3 set, h
    5): at tol 3e-3 fewer steps and smaller errors than the default at tol 1e-2 on 60-400 um
    boxes (400 um: 610 steps, rms 3.8e-4 um, against 842 and 6.7e-4); at tol 1e-2 400 um 460
    steps, 1.2e-3 um; 1 mm periodic 579 steps, 864 s against 1294, 1940 s, 4568 against 4566
    cavitated (two marginal droplets flip), at tol 3e-3 1166 steps, 1724 s, the default's 4566.
    Off by default: the located piece has no error estimate, and every recorded 3D result was
    made without it."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "coupling", Coupling(self.coupling))
        if self.integrator is None:
            auto = Integrator.EXPLICIT if self.coupling is Coupling.POINT else Integrator.ETD2
            object.__setattr__(self, "integrator", auto)
        object.__setattr__(self, "integrator", Integrator(self.integrator))
        if self.coupling is Coupling.POINT and self.integrator is not Integrator.EXPLICIT:
            # the point sink reads its own depletion, so it is a model only together with the
            # scheme it was run with: the fast integrator changes the answer (Fig. 3 scene, seed
            # 1: 48 / 62 cavitated at h = 5 / 4 um against 66 / 73 with forward Euler)
            raise ValueError(
                f"parameter integrator={self.integrator.value!r} with coupling='point': the point "
                "sink (the paper's method) runs with integrator='explicit' only (or leave "
                "integrator unset); the convergent couplings take any integrator"
            )
        for name in (
            "dt_max",
            "dt_initial",
            "growth_tolerance",
            "error_tolerance",
            "kernel_width_cells",
            "kernel_width_radii",
            "kernel_cutoff",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"parameter {name}={v!r} outside the allowed range: finite > 0")
        tau = self.long_step_time
        if tau is not None and not (
            isinstance(tau, (int, float, np.floating)) and math.isfinite(tau) and tau > 0
        ):
            raise ValueError(
                f"parameter long_step_time={tau!r} outside the allowed range: None or finite > 0"
            )
        for name in ("far_field_correction", "locate_crossings", "error_jump_distance"):
            flag = getattr(self, name)
            if not isinstance(flag, (bool, np.bool_)):
                raise ValueError(f"parameter {name}={flag!r}: need True or False")
            object.__setattr__(self, name, bool(flag))
        floor = self.error_radius_floor
        if floor is not None and not (
            isinstance(floor, (int, float, np.floating)) and math.isfinite(floor) and floor > 0
        ):
            raise ValueError(
                f"parameter error_radius_floor={floor!r} outside the allowed range: None or "
                "finite > 0 (um)"
            )
        if self.field_dtype not in ("float64", "float32"):
            raise ValueError(
                f"parameter field_dtype={self.field_dtype!r}: need 'float64' or 'float32'"
            )
        if self.equilibrium_drift not in ("c_sat", "background"):
            raise ValueError(
                f"parameter equilibrium_drift={self.equilibrium_drift!r}: need 'c_sat' or "
                "'background'"
            )
        if not (0 < self.explicit_safety <= 1):
            raise ValueError(f"parameter explicit_safety={self.explicit_safety!r}: need (0, 1]")
        if self.kernel_width_radii < 1.2:
            raise ValueError(
                f"parameter kernel_width_radii={self.kernel_width_radii!r}: need >= 1.2 so that "
                "the self-potential correction 4 pi g R/h stays below 1"
            )
