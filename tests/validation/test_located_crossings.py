"""etd2 with the R_cav crossings located inside the W-step (``SolverConfig.locate_crossings``,
off by default; ExponentialRosenbrockStepper, "Located crossings"; measured in
docs/validation_solver.md, "Located crossings"), and the error scales for small droplets
(``SolverConfig.error_radius_floor``, ``SolverConfig.error_jump_distance``).

Scene: the whole Fig. 3 quench in the 60 um box of tests/validation/test_long_steps.py (sites of
seed 8, two droplets cavitate, at 145 and 148 s), h = 5 um; reference: the default at
error_tolerance 3e-4 (618 steps).
"""

from types import SimpleNamespace

import numpy as np
import pytest

from elastocav import Parameters, get_preset
from elastocav.geometry import sphere_volume
from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets
from elastocav.validation.steppers import ExponentialRosenbrockStepper

PARAMS = get_preset("fig3_breakage")


def run(**config):
    box = Box(length=60.0, spacing=5.0)
    droplets = sample_droplets(PARAMS, 60.0, rng=8)
    return simulate_droplets(
        PARAMS,
        box,
        droplets,
        t_end=PARAMS.t_final,
        save_times=[PARAMS.t_final],
        config=SolverConfig(**config),
    )


@pytest.fixture(scope="module")
def runs():
    return {
        "reference": run(error_tolerance=3e-4),
        "plain": run(),
        "located": run(locate_crossings=True),
        "floor": run(locate_crossings=True, error_radius_floor=PARAMS.R_cav),
        "distance": run(locate_crossings=True, error_jump_distance=True),
    }


def test_located_crossings_conserve_material(runs):
    # the located droplet's k2 is set so that the field's sink gives exactly its gain
    assert runs["located"].diagnostics["conservation_error"] < 1e-12


def test_located_crossings_cavitate_the_same_droplets(runs):
    ref = runs["reference"].final_radii > PARAMS.R_cav
    assert ref.sum() == 2
    np.testing.assert_array_equal(runs["located"].final_radii > PARAMS.R_cav, ref)


def test_located_crossing_costs_at_most_one_steps_error_at_r_cav(runs):
    """The piece after the crossing is explicit and has no embedded estimate, so the tolerance
    does not bound it; one step's allowed error at the crossing, error_tolerance x R_cav =
    0.015 um, does (measured 1.0e-3 um; the plain default, which rejects down to short steps at
    each crossing, 6.9e-5: locating trades accuracy for steps on this small scene)."""
    ref = runs["reference"].final_radii
    cavitated = ref > PARAMS.R_cav
    error = np.abs(runs["located"].final_radii - ref)[cavitated].max()
    assert error < 1e-2 * PARAMS.R_cav


def test_located_crossings_take_fewer_steps(runs):
    # measured 434 against 443 here (200 um: 448 against 544; 400 um: 635 against 842)
    assert runs["located"].diagnostics["steps"] < runs["plain"].diagnostics["steps"]


def test_a_continuous_law_has_nothing_to_locate():
    params = Parameters(pressure_law="neo-hookean")
    assert params.material.pressure_jump_radius() is None
    assert PARAMS.material.pressure_jump_radius() == PARAMS.R_cav


def test_locate_crossings_must_be_a_bool():
    with pytest.raises(ValueError, match="locate_crossings"):
        SolverConfig(locate_crossings="yes")


def test_error_floor_keeps_the_cavitated_droplets(runs):
    """With the floor the step error of a droplet below R_cav is judged against R_cav: it may take
    longer steps, but the cavitated droplets' radii stay within the same bound as the located
    run's (one step's allowed error at R_cav; measured 7.5e-4 um in 434 steps, the located run's
    1.0e-3 in 434: on this small scene dt_max, not the small droplets, sets the steps; at 400 um
    451 against 635, docs/validation_solver.md)."""
    ref = runs["reference"].final_radii
    cavitated = ref > PARAMS.R_cav
    np.testing.assert_array_equal(runs["floor"].final_radii > PARAMS.R_cav, cavitated)
    error = np.abs(runs["floor"].final_radii - ref)[cavitated].max()
    assert error < 1e-2 * PARAMS.R_cav
    assert runs["floor"].diagnostics["steps"] <= runs["located"].diagnostics["steps"]
    assert runs["floor"].diagnostics["conservation_error"] < 1e-12


@pytest.mark.parametrize("floor", [0.0, -1.0, float("nan"), "1"])
def test_error_radius_floor_range(floor):
    with pytest.raises(ValueError, match="error_radius_floor"):
        SolverConfig(error_radius_floor=floor)


def _step_error(radii, dR, **config):
    """ExponentialRosenbrockStepper._error for droplets of these radii with |dR| each."""
    config = SolverConfig(**config)
    jump = PARAMS.R_cav if config.error_jump_distance else None
    stepper = SimpleNamespace(config=config, R_jump_error=jump)
    V = sphere_volume(np.asarray(radii, float))
    error_V = 4.0 * np.pi * np.asarray(radii) ** 2 * dR  # dV = 4 pi R^2 dR, to first order
    active = np.ones(len(V), bool)
    return [
        ExponentialRosenbrockStepper._error(
            stepper, error_V[k : k + 1], V[k : k + 1], None, active[:1]
        )
        for k in range(len(V))
    ]


def test_error_scales_of_small_droplets():
    """|dR| / R by default; |dR| / max(R, floor) with the floor; |dR| / max(R, R_cav - R) below
    R_cav with the distance rule, which from R_cav / 2 up is the default's |dR| / R."""
    R_cav, dR = PARAMS.R_cav, 1e-3
    radii = np.array([0.1, 0.4, 0.6, 0.9, 2.0]) * R_cav
    np.testing.assert_allclose(_step_error(radii, dR), dR / radii, rtol=1e-12)
    np.testing.assert_allclose(
        _step_error(radii, dR, error_radius_floor=R_cav),
        dR / np.maximum(radii, R_cav),
        rtol=1e-12,
    )
    np.testing.assert_allclose(
        _step_error(radii, dR, error_jump_distance=True),
        dR / np.array([0.9, 0.6, 0.6, 0.9, 2.0]) / R_cav,
        rtol=1e-12,
    )
    both = _step_error(radii, dR, error_jump_distance=True, error_radius_floor=0.7 * R_cav)
    np.testing.assert_allclose(both, dR / np.array([0.9, 0.7, 0.7, 0.9, 2.0]) / R_cav, rtol=1e-12)


def test_distance_rule_keeps_the_cavitated_droplets(runs):
    """With the distance rule the cavitated droplets stay within the located run's bound (one
    step's allowed error at R_cav) and the same droplets cavitate; it takes no more steps than
    the located run (measured on this scene 7.5e-4 um in 434 steps, as the floor's: dt_max sets
    the steps here; at 200 um 437 against 448, docs/validation_solver.md)."""
    ref = runs["reference"].final_radii
    cavitated = ref > PARAMS.R_cav
    out = runs["distance"]
    np.testing.assert_array_equal(out.final_radii > PARAMS.R_cav, cavitated)
    assert np.abs(out.final_radii - ref)[cavitated].max() < 1e-2 * PARAMS.R_cav
    assert out.diagnostics["steps"] <= runs["located"].diagnostics["steps"]
    assert out.diagnostics["conservation_error"] < 1e-12


def test_error_jump_distance_must_be_a_bool():
    with pytest.raises(ValueError, match="error_jump_distance"):
        SolverConfig(error_jump_distance=1)
