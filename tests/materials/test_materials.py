"""The built-in materials: thresholds, CDF, growth criterion, parameter checks; geometry, c_eq."""

import math

import numpy as np
import pytest

from elastocav import Parameters, get_preset
from elastocav import geometry as geo
from elastocav.kinetics import (
    equilibrium_concentration,
    pressure_from_concentration,
    saturation_for_equilibrium,
)
from elastocav.materials import Breakage, NeoHookean, UniformThresholds, get_material
from elastocav.theory import cumulative_threshold_distribution

BR, NH = get_preset("fig2_breakage"), get_preset("fig2_neo_hookean")


def test_registry_resolves_the_parameter_field():
    assert type(BR.material) is Breakage and type(get_material(NH)) is NeoHookean
    assert Breakage.supports == {"theory", "reduced", "3d"}
    assert NeoHookean.supports == {"theory", "reduced", "3d"}


def test_thresholds_are_the_paper_ranges():
    assert BR.material.thresholds() == UniformThresholds(
        BR.P_cav_min, BR.P_cav_min + BR.eta, BR.eta
    )
    assert NH.material.thresholds() == UniformThresholds(0.1, 0.102, 0.102 - 0.1)
    gen = np.random.default_rng(1)
    ells = NH.material.sample_thresholds(gen, 1000)
    assert ells.min() >= 0.1 and ells.max() <= 0.102
    # the same draws as numpy's uniform: configurations of a seed do not change with the refactor
    np.testing.assert_array_equal(ells, np.random.default_rng(1).uniform(0.1, 0.102, 1000))


def test_cdf_is_eq_cumulative_distribution_capped_and_a_step_for_neo_hookean():
    P = np.array([0.0, BR.P_cav_min, BR.P_cav_min + 0.25 * BR.eta, BR.P_cav_min + 2 * BR.eta])
    assert BR.material.threshold_cdf(P) == pytest.approx([0.0, 0.0, 0.25, 1.0], abs=1e-15)
    limit = 5 * NH.E / 6
    assert list(NH.material.threshold_cdf([limit * 0.999, limit, limit * 1.001])) == [0, 1, 1]
    # the theory's c-form is the same CDF at the driving strength c_in kT log(c/c_sat)
    c_sat = 0.05
    c = equilibrium_concentration(P, c_sat, BR.c_in_kT)
    assert cumulative_threshold_distribution(c, c_sat, BR) == pytest.approx(
        BR.material.threshold_cdf(P), abs=1e-12
    )


def test_growth_criterion():
    assert BR.material.grows(BR.P_cav_min * 1.01) and not BR.material.grows(BR.P_cav_min * 0.99)
    thresholds = np.array([2e5, 3e5])
    assert list(BR.material.grows(2.5e5, thresholds)) == [True, False]
    # Neo-Hookean: 5E/6 whatever ell_i; P^NH stays below it at every radius
    assert list(NH.material.grows(0.84 * NH.E, np.array([0.1, 0.102]))) == [True, True]
    assert float(NH.material.pressure(1e4)) < 5 * NH.E / 6 < 0.84 * NH.E


def test_law_specific_parameter_checks():
    with pytest.raises(ValueError, match=r"parameter P_inf=.*< P_cav_min"):
        Parameters(P_inf=2e5)
    Parameters(pressure_law="neo-hookean", P_inf=2e5)  # P_inf means nothing for Neo-Hookean
    with pytest.raises(ValueError, match=r"parameter R_cav=.*> ell_max"):
        Parameters(pressure_law="neo-hookean", ell=0.1, ell_max=1.5, R_cav=1.0)
    Parameters(ell=0.1, ell_max=1.5, R_cav=1.0)  # ell_max means nothing for Breakage


def test_geometry_and_kinetics_inverses():
    R = np.array([0.1, 1.0, 9.38])
    np.testing.assert_allclose(geo.sphere_radius(geo.sphere_volume(R)), R, rtol=1e-15)
    n = np.array([1e-6, 4.26e-6, 1.875e-4])
    np.testing.assert_allclose(geo.cell_density(geo.cell_radius(n)), n, rtol=1e-14)
    # the cell has volume 1/n; two cells side by side are 2L apart
    np.testing.assert_allclose(geo.sphere_volume(geo.cell_radius(n)) * n, 1.0, rtol=1e-14)
    assert geo.mean_distance(7e-6) == pytest.approx(2 * (3 / (4 * math.pi * 7e-6)) ** (1 / 3))
    assert math.isnan(geo.mean_distance(0.0))
    assert float(geo.shell_volume(1.0, 2.0)) == pytest.approx(4 * math.pi / 3 * 7, rel=1e-15)
    c_sat, kT = 0.054, 11e6
    P = pressure_from_concentration(equilibrium_concentration(155e3, c_sat, kT), c_sat, kT)
    assert P == pytest.approx(155e3, rel=1e-12)
    c0 = 0.0697
    assert float(
        equilibrium_concentration(155e3, saturation_for_equilibrium(c0, 155e3, kT), kT)
    ) == pytest.approx(c0, rel=1e-15)
