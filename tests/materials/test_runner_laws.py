"""The runner and the CLI follow the scene's pressure law (issue 9: Neo-Hookean everywhere)."""

import json

import pytest

from elastocav.app.cli import main
from elastocav.app.runner import Model, TradeoffTable, choose_model, run_scene
from elastocav.app.scene import SceneError, parse_scene
from elastocav.materials import MATERIALS, UnsupportedModelError
from elastocav.theory import predict_density
from tests.materials.test_toy_law import NoMesh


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


def test_a_law_the_cell_model_cannot_run_never_goes_to_it(monkeypatch):
    monkeypatch.setitem(MATERIALS, NoMesh.name, NoMesh)
    scene = parse_scene({"preset": "fig3_breakage", "observables": ["density"], "accuracy": 0.25})
    # Breakage: the 25 % target picks the reduced model; the toy law: it cannot run there
    assert choose_model(scene, _table()).model is Model.REDUCED
    toy = parse_scene(
        {
            "preset": "fig3_breakage",
            "material": {"pressure_law": "no-mesh"},
            "observables": ["density"],
            "accuracy": 0.25,
        }
    )
    assert choose_model(toy, _table()).model is Model.THEORY
    with pytest.raises(UnsupportedModelError, match=r"'no-mesh'.*'reduced'.*'theory', '3d'"):
        choose_model(toy, _table(), forced=Model.REDUCED)
    growth = parse_scene({**_toy_dict(), "observables": ["growth_curve"]})
    with pytest.raises(SceneError, match=r"domain"):
        # only the 3D solver delivers it for this law, and it needs a box
        run_scene(growth, table=_table())
    with pytest.raises(SceneError, match=r"generations.*'no-mesh'"):
        choose_model(parse_scene({**_toy_dict(), "observables": ["generations"]}), _table())


def _toy_dict():
    return {"preset": "fig3_breakage", "material": {"pressure_law": "no-mesh"}, "accuracy": 0.25}


def test_neo_hookean_scene_can_use_the_cell_model():
    choice = choose_model(_scene(["growth_curve"]), _table())
    assert choice.model is Model.REDUCED


def test_run_and_density_give_the_neo_hookean_theory(capsys):
    """Issue 9: both returned the Breakage theory's n = 4.26e-6, R = 9.38 um."""
    scene = _scene(["density", "final_radius"], protocol={"rates": [4.66e-6]})
    result = run_scene(scene, forced=Model.THEORY)
    assert result.observables["density"] == 7e-6  # n = m in every density model
    # the runner's theory is the density model its error estimate picks (the SI theory's 7.99 um
    # of theory/test_neo_hookean.py is checked through the density command below)
    density_model = result.choice.setting.get("density_model", "si")
    expected = predict_density(scene.params, model=density_model).R_final
    assert result.observables["final_radius"] == expected
    assert main(["density", "--preset", "fig3_neo_hookean", "--alpha", "4.66e-6", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n"] == 7e-6 and round(out["R_final"], 2) == 7.99
