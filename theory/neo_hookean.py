r"""Theory of the Neo-Hookean matrix: every nucleated droplet grows, n = m.

Derivation (main text, Eqs. [NeoHookean_model], [Growth_condition], [Phi_eq],
[Droplet_long_term_growth]). The Neo-Hookean pressure

.. math:: P^\mathrm{NH}_i(R) = E\left(\frac56 - \frac{2\ell_i}{3R} - \frac{\ell_i^4}{6R^4}\right)

increases monotonically in R towards 5E/6. A droplet in a dilute phase of concentration c feels the
driving strength :math:`g = c_\mathrm{in}k_BT\log(c/c_\mathrm{sat}(t))` (Eq. [Phi_eq]) and grows where
:math:`g > P(R)` (Eq. [Growth_condition]): for :math:`g < 5E/6` it is held at the stable radius
:math:`P^\mathrm{NH}_i(R_*) = g` (at most a few :math:`\ell_i` until g is close to 5E/6), for
:math:`g > 5E/6` no radius holds it. The growth threshold 5E/6 does not depend on the mesh size
:math:`\ell_i`, so the cumulative distribution of thresholds (Eq. [Cummulative_distribution]) is a
step: all nucleated droplets pass it together. The held droplets take up a negligible volume
(:math:`m\,\frac{4\pi}{3}R_*^3 \ll \Delta c/c_\mathrm{in}`), so the dilute phase is still at
:math:`c_0` when

.. math:: c_\mathrm{eq}(5E/6, c_\mathrm{sat}(t_\mathrm{cav})) = c_0
          \quad\Longleftrightarrow\quad c_\mathrm{sat}(t_\mathrm{cav}) = c_0\,e^{-5E/(6c_\mathrm{in}k_BT)},

which is :func:`elastocav.theory.density.first_cavitation_time` for a law whose lowest growth
threshold is 5E/6. No droplet is left behind: unlike Breakage, where a cavitated droplet depletes
its surroundings below the thresholds of the stronger droplets around it, here every droplet crosses
its (common) threshold at the same time, so the density of growing droplets is

.. math:: n = m .

From then on the growing droplets take up the excess material, Eq. [Droplet_long_term_growth]:
:math:`V(t_\mathrm{final}) = V_\mathrm{cav} + (c_\mathrm{sat}(t_\mathrm{cav}) - c_\mathrm{sat}(t_\mathrm{final}))/(n c_\mathrm{in})`,
and for large droplets :math:`V \approx \Delta c/(n c_\mathrm{in})` (the paper's material balance).
For the Fig. 3 set this gives R = 7.99 um (growth law) and 8.16 um (:math:`\Delta c/(m c_\mathrm{in})`).

The growth law counts all of :math:`c_\mathrm{sat}(t_\mathrm{cav}) - c_\mathrm{sat}(t)` as taken up; in the
quasi-static end state the dilute phase instead stays at :math:`c_\mathrm{eq}(P(R))`, 1.4 % above
c_sat; :func:`quasi_static_final_radius` solves that balance (8.02 um for Fig. 3), an upper bound for
a finite cooling rate, where the droplets lag behind.

Everything here holds for any law whose growth threshold is one pressure shared by all droplets
(:meth:`~elastocav.materials.Material.growth_thresholds` of width 0): :func:`predict_density`
(:mod:`elastocav.theory.density`) uses it for such laws. Symbolic check:
:func:`elastocav.theory.symbolic.derive_common_threshold_theory`.
"""

from __future__ import annotations

from elastocav.geometry import sphere_radius, sphere_volume
from elastocav.kinetics import equilibrium_concentration
from elastocav.materials import UnsupportedModelError
from elastocav.parameters import Parameters
from elastocav.protocols import CoolingProtocol

__all__ = [
    "common_growth_pressure",
    "common_threshold_density",
    "has_common_threshold",
    "quasi_static_final_radius",
]


def has_common_threshold(params: Parameters) -> bool:
    """Whether every nucleated droplet of this law grows at one and the same driving strength."""
    return params.material.growth_thresholds().width == 0.0


def common_growth_pressure(params: Parameters) -> float:
    """The one growth pressure of all droplets (Neo-Hookean: 5E/6), in Pa.

    Raises:
        UnsupportedModelError: the law's thresholds are spread over droplets (Breakage: use the SI
            self-consistency of :mod:`elastocav.theory.density`).
    """
    material = params.material
    thresholds = material.growth_thresholds()
    if thresholds.width != 0.0:
        raise UnsupportedModelError(
            f"parameter pressure_law={material.name!r}: growth thresholds spread over "
            f"[{thresholds.low:g}, {thresholds.high:g}] Pa; the common-threshold theory needs one"
        )
    return thresholds.low


def common_threshold_density(params: Parameters) -> float:
    """Density of growing droplets when all share one growth threshold: n = m (1/um^3)."""
    common_growth_pressure(params)  # refuses laws with spread thresholds
    return params.m


def quasi_static_final_radius(params: Parameters, n: float | None = None) -> float:
    r"""Radius (um) at the end of the quench if the droplets and the dilute phase are in equilibrium.

    Material per volume is conserved; at t_final the dilute phase is at
    :math:`c_\mathrm{eq}(P(R), c_\mathrm{sat}(t_\mathrm{final}))` and n droplets hold c_in V each. As in
    the model equations (and the 3D solver's material count) the dilute field fills the whole
    volume, the droplets being sinks in it:

    .. math:: c_0 + n c_\mathrm{in} V_0 = c_\mathrm{eq}(P(R)) + n c_\mathrm{in} V,

    with :math:`V_0 = \frac{4\pi}{3}\ell^3` the initial droplets, the pressure law of ``params``
    at the lowest threshold, and n = m by default.
    """
    n = common_threshold_density(params) if n is None else float(n)
    material = params.material
    c_final = float(CoolingProtocol.from_parameters(params).c_sat(params.t_final))
    total = params.c0 + n * params.c_in * float(sphere_volume(params.ell))

    def balance(R):
        c_eq = float(equilibrium_concentration(material.pressure(R), c_final, params.c_in_kT))
        return c_eq + n * params.c_in * float(sphere_volume(R)) - total

    # lazy: scipy.optimize costs ~0.1 s of start-up that the Breakage scenes never use
    from scipy.optimize import brentq

    R_hi = float(sphere_radius(total / (n * params.c_in)))  # all material in the droplets
    return float(brentq(balance, params.R_cav, R_hi, xtol=1e-12, rtol=1e-14))
