"""A third pressure law defined here, run through every model that claims to support it.

The toy law is "no mesh" (Fig. 1A): P_E = 0, so P = P_gamma and, with gamma = 0, every nucleated
droplet grows from the start of the quench. It is one class plus its registration, as adding a
law to elastocav is (elastocav/materials/__init__.py).
"""

import math

import numpy as np
import pytest

from elastocav import Parameters, get_preset
from elastocav.materials import (
    MATERIALS,
    Material,
    UniformThresholds,
    UnsupportedModelError,
    models_supporting,
)
from elastocav.reduced import simulate_cell
from elastocav.theory import predict_density
from elastocav.theory.free_energy import free_energy, stationary_states
from elastocav.validation import Box, sample_droplets, simulate_droplets


class NoMesh(Material):
    """Droplets in a liquid: no elastic pressure at all."""

    name = "no-mesh"
    title = "No mesh"
    supports = frozenset({"theory", "3d"})
    threshold_name = "ell"
    threshold_unit = "um"
    lowest_growth_threshold = "0"

    def thresholds(self):
        return UniformThresholds.between(self.params.ell, self.params.ell)

    def elastic_pressure(self, R, threshold=None):
        return np.zeros(np.broadcast(np.asarray(R), np.asarray(self._threshold(threshold))).shape)

    def elastic_pressure_derivative(self, R, threshold=None):
        return self.elastic_pressure(R, threshold)

    def elastic_energy(self, R, threshold=None):
        return self.elastic_pressure(R, threshold)

    def growth_pressure(self, threshold=None):
        return np.zeros(np.shape(self._threshold(threshold)))

    def growth_thresholds(self):
        return UniformThresholds.between(0.0, 0.0)

    def cavitated_pressure(self):
        return 0.0


@pytest.fixture
def no_mesh(monkeypatch):
    monkeypatch.setitem(MATERIALS, NoMesh.name, NoMesh)
    return get_preset("fig3_breakage").replace(pressure_law="no-mesh", m=7e-6)


def test_an_unregistered_law_is_refused_with_the_registered_ones():
    with pytest.raises(ValueError, match=r"pressure_law='no-mesh'.*'breakage', 'neo-hookean'"):
        Parameters(pressure_law="no-mesh")


def test_registration_is_all_it_takes(no_mesh):
    assert isinstance(no_mesh.material, NoMesh) and no_mesh.pressure_law == "no-mesh"
    assert models_supporting(no_mesh) == ("theory", "3d")
    # Fig. 1D draws the no-mesh free energy by switching the elastic part off
    R = np.geomspace(1e-3, 2.0, 50)
    assert free_energy(R, 1e5, no_mesh) == pytest.approx(
        free_energy(R, 1e5, get_preset("fig3_breakage"), include_elastic=False), rel=0, abs=0
    )
    assert stationary_states(1e5, no_mesh, R_max=10.0) == []  # nothing holds a droplet


def test_theory_every_droplet_grows_from_the_start(no_mesh):
    pred = predict_density(no_mesh)
    assert pred.n == no_mesh.m and pred.t_cav == 0.0
    V = 4 / 3 * math.pi * no_mesh.R_cav**3 + no_mesh.delta_c / (no_mesh.m * no_mesh.c_in)
    assert pred.V_final == pytest.approx(V, rel=1e-12)  # growth law from t_cav = 0: c0 - c_final


def test_3d_every_droplet_grows_and_takes_up_the_quench_material(no_mesh):
    droplets = sample_droplets(no_mesh, 60.0, rng=4)
    assert np.all(droplets.thresholds == no_mesh.ell)
    res = simulate_droplets(
        no_mesh,
        Box(length=60.0, spacing=6.0),
        droplets,
        t_end=no_mesh.t_final,
        save_times=[no_mesh.t_final],
    )
    R = res.final_radii
    assert len(R) == len(droplets) > 0 and np.all(R > no_mesh.R_cav)
    n = len(R) / res.box.volume
    V = (4 * math.pi / 3 * R**3).mean()
    # material balance: c_eq = c_sat without a mesh, so only the diffusion lag at t_final stays
    # dissolved; measured 0.98 of delta_c / (n c_in), 5 % bounds it
    assert V == pytest.approx(no_mesh.delta_c / (n * no_mesh.c_in), rel=0.05)


def test_models_that_do_not_support_the_law_say_so_and_name_those_that_do(no_mesh):
    with pytest.raises(UnsupportedModelError) as info:
        simulate_cell(no_mesh, 7e-6)
    message = str(info.value)
    assert "'no-mesh'" in message and "'reduced'" in message and "'theory', '3d'" in message
