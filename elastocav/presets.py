"""Named parameter sets of the paper (main text and SI).

Every set starts from the Fig. 2 Breakage set (``Parameters()``) and changes what the figure's caption
changes. Values the captions do not print are chosen as documented in :mod:`elastocav.parameters`;
the triple-quench switch times, which the SI does not print either, are chosen here (see below).
"""

from __future__ import annotations

from elastocav.parameters import Parameters, PressureLaw

__all__ = ["PRESETS", "get_preset"]

_E_FIG2 = 186e3
_FIG2_BR = Parameters()

#: Fig. 2 Neo-Hookean: ell_i uniform in [0.1, 0.102] um, m = 7e-6 um^-3.
_FIG2_NH = _FIG2_BR.replace(pressure_law=PressureLaw.NEO_HOOKEAN, m=7e-6, ell=0.1, ell_max=0.102)

#: Figs. 3 and 4B (and SI Fig. [Cavitation_dependency]): eta/m = 3e5 E um^3.
_FIG3_BR = _FIG2_BR.replace(eta_over_m=3e5 * _E_FIG2)
_FIG3_NH = _FIG2_NH.replace(eta_over_m=3e5 * _E_FIG2)


def _double_quench() -> Parameters:
    """Fig. 5: E = 80 kPa (pressures P_cav^min = E, P_inf = 5/6 E and eta = 3e5 E m scale with E),
    alpha = 7.77e-6 for t < 960 s, then 3.11e-5."""
    return _FIG3_BR.with_stiffness(80e3).replace(alpha=7.77e-6, rate_changes=((960.0, 3.11e-5),))


def _triple_quench() -> Parameters:
    """SI Fig. [Triple_quench]: alpha0 = 7.77e-6, then 4 alpha0, then 16 alpha0, E = 186 kPa
    ("other parameters as in Figure 2", eta/m = 3e5 E). The SI prints no switch times: we keep the
    first switch of Fig. 5 (960 s) and switch again at 1100 s, which leaves about 33 s of the last
    rate before c_sat reaches c0 - delta_c."""
    a0 = 7.77e-6
    return _FIG3_BR.replace(alpha=a0, rate_changes=((960.0, 4 * a0), (1100.0, 16 * a0)))


PRESETS: dict[str, Parameters] = {
    "fig2_breakage": _FIG2_BR,
    "fig2_neo_hookean": _FIG2_NH,
    "fig3_breakage": _FIG3_BR,
    "fig3_neo_hookean": _FIG3_NH,
    # Fig. 4A varies eta/m around the Fig. 2 set, Fig. 4B varies alpha around the Fig. 3 set
    "fig4a_breakage": _FIG2_BR,
    "fig4b_breakage": _FIG3_BR,
    "fig5_double_quench": _double_quench(),
    # Fig. 6: alpha = 2.33e-5, pressures scale with E (use Parameters.with_stiffness for other E)
    "fig6_breakage": _FIG2_BR.replace(alpha=2.33e-5),
    "si_cavitation_radius": _FIG3_BR,
    "si_nucleation_breakage": _FIG2_BR,
    "si_nucleation_neo_hookean": _FIG2_NH,
    "si_polydispersity": _FIG3_BR,
    "si_double_quench": _double_quench(),
    "si_triple_quench": _triple_quench(),
}
"""Name -> parameter set of the figure it is named after."""


def get_preset(name: str) -> Parameters:
    """The parameter set called ``name`` (see :data:`PRESETS`)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(
            f"unknown preset {name!r}; allowed: {', '.join(sorted(PRESETS))}"
        ) from None
