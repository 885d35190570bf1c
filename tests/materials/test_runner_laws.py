"""The runner and the CLI follow the scene's pressure law (issue 9: Neo-Hookean everywhere)."""

import json

import pytest

from elastocav.app.cli import main
from elastocav.app.runner import Model, TradeoffTable, choose_model, run_scene
from elastocav.app.scene import SceneError, parse_scene
from elastocav.materials import UnsupportedModelError


def _table():
    """Reduced cheaper than the 3D solver and better than the theory, as in the shipped table."""
    rows = (
        {"model": "theory", "setting": {}, "errors": {"density": 0.9, "final_radius": 0.2}},
        {
            "model": "reduced",
            "setting": {"n_cells": 24},
            "errors": {"density": 0.2, "final_radius": 0.07, "growth_curve": 0.07},
        },
        {
            "model": "3d",
            "setting": {"grid_spacing": 5.0},
            "errors": {"density": 0.0, "final_radius": 0.0, "growth_curve": 0.0},
        },
    )
    return TradeoffTable(
        rows=tuple({**r, "wall_time": w} for r, w in zip(rows, (0.01, 1, 10), strict=True)),
        source="test",
    )


def _scene(observables, **extra):
    return parse_scene(
        {"preset": "fig3_neo_hookean", "observables": observables, "accuracy": 0.25, **extra}
    )


def test_neo_hookean_scene_never_goes_to_the_cell_model():
    # Breakage: the 25 % target picks the reduced model; Neo-Hookean: it cannot run the law
    br = parse_scene({"preset": "fig3_breakage", "observables": ["density"], "accuracy": 0.25})
    assert choose_model(br, _table()).model is Model.REDUCED
    choice = choose_model(_scene(["density", "final_radius"]), _table())
    assert choice.model is Model.THEORY
    domain = {"domain": {"box": "100 um", "grid_spacing": "5 um"}}
    assert choose_model(_scene(["growth_curve"], **domain), _table()).model is Model.FULL_3D


def test_forcing_a_model_that_cannot_run_the_law_names_the_law_and_who_can():
    with pytest.raises(UnsupportedModelError, match=r"'neo-hookean'.*'reduced'.*'theory', '3d'"):
        choose_model(_scene(["density"]), _table(), forced=Model.REDUCED)


def test_no_model_for_the_observables_of_this_law_is_a_scene_error():
    with pytest.raises(SceneError, match=r"generations.*'neo-hookean'"):
        choose_model(_scene(["generations"]), _table())


def test_run_and_density_give_the_neo_hookean_theory(capsys):
    """Issue 9: both returned the Breakage theory's n = 4.26e-6, R = 9.38 um."""
    scene = _scene(["density", "final_radius"], protocol={"rates": [4.66e-6]})
    result = run_scene(scene, forced=Model.THEORY)
    assert result.observables["density"] == 7e-6
    assert round(result.observables["final_radius"], 2) == 7.99  # theory/test_neo_hookean.py
    assert main(["density", "--preset", "fig3_neo_hookean", "--alpha", "4.66e-6", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n"] == 7e-6 and round(out["R_final"], 2) == 7.99
