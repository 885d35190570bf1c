"""The one parameter object of elastocav and the paper's parameter sets.

Units (as in the paper's Fig. 2 caption): lengths in um, time in s, pressures in Pa, concentrations
in units of 1/nu (so ``c_in = 1`` means droplets are pure droplet material). Names follow the paper's
symbols.

Values the paper leaves open are fixed here, in one place, with their derivation:

* ``c0`` -- the initial saturation concentration (:data:`C0_PAPER`), from the SI nucleation estimate;
* ``ell`` for the Breakage model (:data:`ELL_PAPER`), from the Neo-Hookean range of Fig. 2.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import sys
from dataclasses import dataclass

from elastocav.materials import Material, get_material, material_class
from elastocav.protocols import CoolingProtocol

__all__ = [
    "C0_PAPER",
    "ELL_PAPER",
    "GAMMA_MEASURED",
    "R_NUC_PAPER",
    "Parameters",
    "PressureLaw",
]

#: Surface tension of macroscopic droplets measured by Style et al. (SI), 4.4 mN/m in Pa um.
GAMMA_MEASURED = 4.4e3
#: Nucleation radius printed in the SI section "Droplet nucleation", in um (3.09 nm).
R_NUC_PAPER = 3.09e-3
_DELTA_C_PAPER = 0.0159
_C_IN_KT_PAPER = 11e6

#: Initial saturation concentration c0 (units of 1/nu), derived from the SI nucleation estimate.
#:
#: The SI writes the nucleation driving strength as g = c_in kT log(c0 / (c0 - delta_c)) and prints
#: R_nuc = 2 gamma / g = 3.09 nm for gamma = 4.4 mN/m and c_in kT = 11 MPa. Inverting,
#:
#:     g = 2 gamma / R_nuc = 2.848 MPa,   c0 = delta_c / (1 - exp(-g / (c_in kT))) = 0.06971.
#:
#: Independent check: c0 - delta_c = 0.0538, which is the value c_sat(300 K)/c_in = 0.054 that the SI
#: uses in its Ostwald-ripening estimate (the final saturation concentration of the quench).
C0_PAPER = _DELTA_C_PAPER / -math.expm1(-2.0 * GAMMA_MEASURED / (R_NUC_PAPER * _C_IN_KT_PAPER))

#: Mesh size of the Breakage model in um. The paper does not print it; its Neo-Hookean mesh sizes are
#: sampled in [0.1, 0.102] um (Fig. 2), so we use 0.1 um. The SI states that results do not depend on
#: ell (tests/theory/test_density.py checks this for the theory; it enters only via R_cav > ell).
ELL_PAPER = 0.1


class PressureLaw(enum.StrEnum):
    """Names of the built-in pressure laws (``Parameters.pressure_law`` takes any registered law
    name, see :mod:`elastocav.materials`; these members are equal to their strings)."""

    BREAKAGE = "breakage"  #: Eq. [Breakage_model]
    NEO_HOOKEAN = "neo-hookean"  #: Eq. [NeoHookean_model]


def _check(name: str, value: float, ok: bool, allowed: str) -> None:
    if not ok:
        raise ValueError(f"parameter {name}={value!r} is outside the allowed range: {allowed}")


@dataclass(frozen=True, kw_only=True)
class Parameters:
    """Physical parameters of droplets in an elastic matrix under cooling.

    ``Parameters()`` is the paper's Fig. 2 Breakage set; other sets are in :mod:`elastocav.presets`.
    Use :meth:`replace` for variations (the object is immutable and validated on construction).
    """

    pressure_law: str = PressureLaw.BREAKAGE.value
    """Elastic pressure law of the matrix: the name of a registered law (:mod:`elastocav.materials`;
    built in: ``"breakage"``, ``"neo-hookean"``). :attr:`material` is the law's object."""

    # --- mixture and cooling (Eqs. [Phi_eq], [quench]) ---
    alpha: float = 1.864e-5
    """alpha: rate at which c_sat decreases, in 1/(s nu) (first segment of a multi-rate protocol)."""
    delta_c: float = _DELTA_C_PAPER
    """Delta c: total decrease of c_sat over the quench, in 1/nu."""
    c0: float = C0_PAPER
    """c0: initial saturation (and initial dilute) concentration, in 1/nu; see :data:`C0_PAPER`."""
    rate_changes: tuple[tuple[float, float], ...] = ()
    """Multi-rate protocols: ``((t_1, alpha_1), (t_2, alpha_2), ...)``; from time t_k (s) the rate
    is alpha_k (1/(s nu)). Empty for the linear quench of Eq. [quench]."""
    D: float = 50.0
    """D: diffusivity of droplet material in the dilute phase, in um^2/s."""
    c_in: float = 1.0
    """c_in: concentration inside droplets, in 1/nu."""
    c_in_kT: float = _C_IN_KT_PAPER
    """c_in k_B T: pressure scale of Eq. [Phi_eq], in Pa."""
    gamma: float = 0.0
    """gamma: surface tension in Pa um (0: neglected, as in the paper's simulations; the measured
    value is :data:`GAMMA_MEASURED`)."""

    # --- matrix ---
    E: float = 186e3
    """E: Young's modulus of the matrix, in Pa (sets the Neo-Hookean pressure, Eq. [NeoHookean_model])."""
    ell: float = ELL_PAPER
    """ell: mesh size in um (Breakage: for all droplets; Neo-Hookean: lower end of the ell_i range)."""
    ell_max: float = 0.102
    """Upper end of the uniform range of Neo-Hookean mesh sizes ell_i, in um (Fig. 2: 0.102 um)."""
    R_cav: float = 1.0
    """R_cav: cavitation radius of the Breakage model, in um; also the radius above which a droplet
    counts as cavitated in analyses."""
    P_cav_min: float = 186e3
    """P_cav^min: lowest cavitation pressure of the Breakage model, in Pa (Fig. 2: E)."""
    P_inf: float = 155e3
    """P_inf: pressure on a broken (cavitated) droplet, in Pa (Fig. 2: 5/6 E)."""

    # --- nucleation sites and heterogeneity (Eq. [Cummulative_distribution]) ---
    m: float = 1.875e-4
    """m: density of nucleated droplets, in 1/um^3."""
    eta_over_m: float = 1e5 * 186e3
    """eta/m: heterogeneity of cavitation pressures per nucleated density, in Pa um^3
    (Fig. 2: 1e5 E um^3). Thresholds are P_cav uniform in [P_cav_min, P_cav_min + eta]."""

    def __post_init__(self) -> None:
        law = material_class(self.pressure_law)  # ValueError naming the registered laws
        object.__setattr__(self, "pressure_law", law.name)  # a plain str, also for enum members
        for f in dataclasses.fields(self):
            if f.name in ("pressure_law", "rate_changes"):
                continue
            value = getattr(self, f.name)
            _check(
                f.name,
                value,
                isinstance(value, (int, float)) and not isinstance(value, bool),
                "a real number",
            )
            _check(f.name, value, math.isfinite(value), "a finite number")
            object.__setattr__(self, f.name, float(value))
        for name in ("alpha", "delta_c", "D", "c_in", "c_in_kT", "E", "ell", "m", "eta_over_m"):
            _check(name, getattr(self, name), getattr(self, name) > 0, "> 0")
        _check("gamma", self.gamma, self.gamma >= 0, ">= 0")
        # a nucleated droplet is at least a mesh cell: m such droplets cannot fill more than the volume
        m_max = 3.0 / (4.0 * math.pi * self.ell**3)
        _check(
            "m",
            self.m,
            self.m < m_max,
            f"< 3/(4 pi ell^3) = {m_max:.4g} 1/um^3 (nucleated droplets of radius ell = {self.ell} um "
            "must fit in the volume)",
        )
        # derived scales must be numbers too: eta = eta_over_m m and the quench time delta_c/alpha
        _check(
            "eta_over_m",
            self.eta_over_m,
            math.isfinite(self.eta_over_m * self.m),
            f"eta_over_m * m = eta finite (< {sys.float_info.max:.3g} Pa) with m = {self.m!r}",
        )
        _check(
            "alpha",
            self.alpha,
            math.isfinite(self.delta_c / self.alpha),
            f"> delta_c / {sys.float_info.max:.3g} (the quench delta_c/alpha must take a finite time)",
        )
        _check(
            "c0", self.c0, self.c0 > self.delta_c, f"> delta_c = {self.delta_c} (c_sat stays > 0)"
        )
        _check("c0", self.c0, self.c0 < self.c_in, f"< c_in = {self.c_in} (dilute phase)")
        _check("ell_max", self.ell_max, self.ell_max >= self.ell, f">= ell = {self.ell}")
        _check("R_cav", self.R_cav, self.R_cav > self.ell, "> ell (mesh size)")
        _check("P_cav_min", self.P_cav_min, self.P_cav_min > 0, "> 0")
        _check("P_inf", self.P_inf, self.P_inf >= 0, ">= 0")
        for name, ok, allowed in law.parameter_constraints(self):
            _check(name, getattr(self, name), ok, allowed)
        self._validate_rate_changes()

    def _validate_rate_changes(self) -> None:
        try:
            changes = tuple((float(t), float(a)) for t, a in self.rate_changes)
        except (TypeError, ValueError):
            _check(
                "rate_changes", self.rate_changes, False, "pairs (t_switch in s, alpha in 1/(s nu))"
            )
        previous = 0.0
        for t, a in changes:
            _check(
                "rate_changes",
                self.rate_changes,
                math.isfinite(t) and t > previous,
                "switch times finite, > 0 and increasing",
            )
            _check(
                "rate_changes",
                self.rate_changes,
                math.isfinite(a) and a > 0 and math.isfinite(self.delta_c / a),
                "rates finite and > delta_c / 1.8e308 (each segment takes a finite time)",
            )
            previous = t
        object.__setattr__(self, "rate_changes", changes)

    # ------------------------------------------------------------------ derived values
    @property
    def material(self) -> Material:
        """The pressure law of :attr:`pressure_law` bound to these parameters."""
        return get_material(self)

    @property
    def eta(self) -> float:
        """eta: width of the cumulative threshold distribution, in Pa (eta/m times m)."""
        return self.eta_over_m * self.m

    @property
    def c_final(self) -> float:
        """Final saturation concentration c0 - delta_c, in 1/nu."""
        return self.c0 - self.delta_c

    @property
    def t_final(self) -> float:
        """Time at which the quench reaches c0 - delta_c, in s (delta_c/alpha for a linear quench)."""
        return CoolingProtocol.from_parameters(self).t_final

    def replace(self, **changes: object) -> Parameters:
        """A validated copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def with_stiffness(self, E: float) -> Parameters:
        """A copy with Young's modulus ``E`` and all pressures scaled by E_new/E_old.

        This is the paper's assumption in Fig. 6A: P_cav^min, P_inf and eta scale with E.
        """
        _check(
            "E",
            E,
            isinstance(E, (int, float)) and math.isfinite(E) and E > 0,
            "a finite number > 0",
        )
        s = E / self.E
        return self.replace(
            E=E, P_cav_min=self.P_cav_min * s, P_inf=self.P_inf * s, eta_over_m=self.eta_over_m * s
        )

    def to_dict(self) -> dict[str, object]:
        """Plain dict (JSON-, HDF5-attribute-friendly) of all fields."""
        out: dict[str, object] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "rate_changes":
                value = [list(pair) for pair in value]
            out[f.name] = value
        return out

    @classmethod
    def from_dict(cls, data: dict[str, object]) -> Parameters:
        """Inverse of :meth:`to_dict`; unknown keys raise ``ValueError``."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - names
        if unknown:
            raise ValueError(f"unknown parameter(s) {sorted(unknown)}; allowed: {sorted(names)}")
        kwargs = dict(data)
        if "rate_changes" in kwargs:
            kwargs["rate_changes"] = tuple(tuple(p) for p in kwargs["rate_changes"])  # type: ignore[union-attr]
        return cls(**kwargs)  # type: ignore[arg-type]
