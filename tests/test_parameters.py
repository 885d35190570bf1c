"""Parameters: the paper's values, validation, presets, round trips."""

import math

import pytest

from elastocav import C0_PAPER, PRESETS, Parameters, PressureLaw, get_preset
from elastocav.theory.estimates import nucleation_driving_strength, nucleation_radius


def test_default_is_the_fig2_breakage_caption():
    p = Parameters()
    assert p.pressure_law == PressureLaw.BREAKAGE == "breakage"
    assert (p.alpha, p.E, p.delta_c, p.D, p.c_in, p.c_in_kT) == (
        1.864e-5,
        186e3,
        0.0159,
        50.0,
        1.0,
        11e6,
    )
    assert (p.R_cav, p.m, p.P_cav_min) == (1.0, 1.875e-4, 186e3)
    assert p.P_inf == pytest.approx(5 / 6 * p.E, rel=1e-15)
    assert p.eta_over_m == pytest.approx(1e5 * p.E, rel=1e-15)


def test_c0_reproduces_the_si_nucleation_radius_and_ostwald_input():
    p = Parameters()
    g = nucleation_driving_strength(p.c0, p.delta_c, p.c_in_kT)
    # circular by construction: C0_PAPER is defined by R_nuc = 3.09 nm, so this is only the round
    # trip (to round-off); the next check is the independent one
    assert nucleation_radius(g) == pytest.approx(3.09e-3, rel=1e-12)
    # independent check: the SI's Ostwald estimate uses c_sat(300 K)/c_in = 0.054 = c0 - delta_c,
    # printed to two digits, so agreement within half a unit of the last digit (0.0005)
    assert abs(p.c_final - 0.054) < 0.0005
    assert p.c0 == C0_PAPER


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"D": 0.0}, "D"),
        ({"D": -1.0}, "D"),
        ({"E": 0.0}, "E"),
        ({"alpha": -1e-5}, "alpha"),
        ({"m": 0.0}, "m"),
        ({"eta_over_m": 0.0}, "eta_over_m"),
        ({"R_cav": 0.1}, "R_cav"),
        ({"R_cav": 0.05}, "R_cav"),
        ({"P_inf": 186e3}, "P_inf"),
        ({"P_inf": 2e5}, "P_inf"),
        ({"alpha": math.nan}, "alpha"),
        ({"E": math.inf}, "E"),
        ({"c0": 0.01}, "c0"),
        ({"delta_c": 0.0}, "delta_c"),
        ({"gamma": -1.0}, "gamma"),
        ({"ell_max": 0.05}, "ell_max"),
        ({"rate_changes": ((960.0, -1.0),)}, "rate_changes"),
        ({"rate_changes": ((960.0, 1e-5), (900.0, 1e-5))}, "rate_changes"),
        ({"pressure_law": "rubber"}, "pressure_law"),
        ({"alpha": "fast"}, "alpha"),
        # derived scales (issue 12): eta = eta_over_m m would be inf, t_final = delta_c/alpha inf,
        # more nucleated droplets of radius ell than fit in the volume
        ({"m": 10.0, "eta_over_m": 1e308}, "eta_over_m"),
        ({"alpha": 5e-324}, "alpha"),
        ({"rate_changes": ((960.0, 5e-324),)}, "rate_changes"),
        ({"m": 1e300}, "m"),
        ({"m": 240.0}, "m"),
    ],
)
def test_meaningless_values_raise_naming_parameter_and_range(changes, name):
    with pytest.raises(ValueError, match=rf"parameter {name}=.*allowed range"):
        Parameters(**changes)


def test_immutable_and_replace_validates():
    p = Parameters()
    with pytest.raises(AttributeError):
        p.alpha = 1.0  # type: ignore[misc]
    q = p.replace(alpha=2e-5)
    assert q.alpha == 2e-5 and p.alpha == 1.864e-5
    with pytest.raises(ValueError, match="alpha"):
        p.replace(alpha=0.0)


def test_neo_hookean_does_not_need_breakage_pressures():
    # P_inf >= P_cav_min is meaningless only for the Breakage law
    p = Parameters(pressure_law="neo-hookean", P_inf=3e5)
    assert p.pressure_law == PressureLaw.NEO_HOOKEAN


def test_with_stiffness_scales_all_pressures():
    p = Parameters().with_stiffness(80e3)
    assert p.E == 80e3
    assert p.P_cav_min == pytest.approx(80e3)
    assert p.P_inf == pytest.approx(5 / 6 * 80e3)
    assert p.eta_over_m == pytest.approx(1e5 * 80e3)


def test_dict_round_trip_and_unknown_keys():
    for p in PRESETS.values():
        assert Parameters.from_dict(p.to_dict()) == p
    with pytest.raises(ValueError, match="unknown parameter"):
        Parameters.from_dict({"alpah": 1.0})


def test_presets_follow_the_captions():
    fig5 = get_preset("fig5_double_quench")
    assert fig5.E == 80e3 and fig5.alpha == 7.77e-6 and fig5.rate_changes == ((960.0, 3.11e-5),)
    assert fig5.eta_over_m == pytest.approx(3e5 * 80e3)
    assert get_preset("fig3_breakage").eta_over_m == pytest.approx(3e5 * 186e3)
    nh = get_preset("fig2_neo_hookean")
    assert nh.pressure_law == PressureLaw.NEO_HOOKEAN and (nh.m, nh.ell, nh.ell_max) == (
        7e-6,
        0.1,
        0.102,
    )
    assert get_preset("fig6_breakage").alpha == 2.33e-5
    triple = get_preset("si_triple_quench")
    assert [a for _, a in triple.rate_changes] == pytest.approx([4 * 7.77e-6, 16 * 7.77e-6])
    with pytest.raises(ValueError, match="unknown preset"):
        get_preset("fig7")
