"""The error map over the reference ensemble (elastocav.app.error_map) and its use by the runner.

The map is tested on a synthetic ensemble whose 3D answers and model predictions are set by hand,
so that what the interpolation must return is known: the exact value at each design point (the
linear RBF interpolates), leave-one-out residuals equal to refitting without the point, and the
out-of-range flag.
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.interpolate import RBFInterpolator

from elastocav.app.error_map import ErrorMap, coordinates, group_of
from elastocav.app.runner import Model, TradeoffTable, choose_model
from elastocav.app.scene import parse_scene
from elastocav.ensemble import ReferenceEnsemble, _point, load_reference_ensemble
from elastocav.parameters import Parameters
from elastocav.storage import to_json_compatible

# the design's ranges as the shipped ensemble records them (bench/reference_ensemble.py writes them)
RANGES = {
    name: tuple(bounds)
    for name, bounds in load_reference_ensemble().meta["design"]["ranges"].items()
}


def _synthetic(k=12, seed=3):
    """k Breakage points inside RANGES with 3D n = 1e-5 and a reduced-model error that varies
    smoothly with alpha: n_reduced / n_3D = 0.7 + 0.1 log10(alpha / 1e-6)."""
    rng = np.random.default_rng(seed)
    records = []
    for i in range(k):
        u = rng.uniform(size=8)
        x = {
            name: lo * (hi / lo) ** ui if name != "P_inf_per_P_cav_min" else lo + ui * (hi - lo)
            for (name, (lo, hi)), ui in zip(RANGES.items(), u, strict=True)
        }
        E = x["E"]
        P = x["P_cav_min_per_E"] * E
        params = Parameters().replace(
            E=E,
            P_cav_min=P,
            P_inf=x["P_inf_per_P_cav_min"] * P,
            eta_over_m=x["eta_over_m_per_E"] * E,
            alpha=x["alpha"],
            m=x["m"],
            R_cav=x["R_cav"],
            D=x["D"],
        )
        ratio = 0.7 + 0.1 * math.log10(x["alpha"] / 1e-6)
        records.append(
            {
                "id": f"p{i}",
                "index": i,
                "kind": "breakage",
                "split": "test" if i % 3 == 2 else "fit",
                "params": params.to_dict(),
                "result": {
                    "n": 1e-5,
                    "n_se": 0.05,
                    "R_mean": 5.0,
                    "R_mean_se": 0.01,
                    "std_R": 0.5,
                    "complete": True,
                },
                "predictions": {"reduced": {"n": 1e-5 * ratio, "R_mean": 5.0 / ratio ** (1 / 3)}},
            }
        )
    meta = {"kind": "elastocav.reference_ensemble", "design": {"ranges": RANGES}}
    points = tuple(_point(to_json_compatible(r)) for r in records)
    return ReferenceEnsemble(points=points, meta=meta, source="synthetic")


@pytest.fixture(scope="module")
def synthetic_map():
    return ErrorMap(_synthetic(), models=("reduced",))


def test_map_is_exact_at_the_design_points(synthetic_map):
    # the linear RBF interpolates: at a design point the map returns that point's own error (to
    # the round-off of a 12 x 12 solve)
    for point in synthetic_map.ensemble:
        est = synthetic_map.estimate(point.params, "reduced", "density")
        assert est.error == pytest.approx(point.error("reduced", "n"), abs=1e-9)
        assert est.outside == () and est.group == "breakage" and est.points == 12


def test_leave_one_out_is_a_refit_without_the_point(synthetic_map):
    ensemble = synthetic_map.ensemble
    names = tuple(RANGES)
    lo = np.array(
        [math.log10(a) if n != "P_inf_per_P_cav_min" else a for n, (a, b) in RANGES.items()]
    )
    hi = np.array(
        [math.log10(b) if n != "P_inf_per_P_cav_min" else b for n, (a, b) in RANGES.items()]
    )
    X = (np.array([coordinates(p.params, names) for p in ensemble]) - lo) / (hi - lo)
    y = np.log([1 + p.error("reduced", "n") for p in ensemble])
    i = 4
    keep = np.arange(len(y)) != i
    refit = RBFInterpolator(X[keep], y[keep], kernel="linear", degree=0)(X[i : i + 1])[0]
    loo = synthetic_map.leave_one_out("reduced", "density")
    assert loo[i] == pytest.approx(math.expm1(y[i] - refit), rel=1e-9)
    # the uncertainty is the rms of the log residuals, reported as a relative error
    rms = math.sqrt(np.mean(np.log1p(loo) ** 2))
    est = synthetic_map.estimate(ensemble.points[0].params, "reduced", "density")
    assert est.uncertainty == pytest.approx(math.expm1(rms), rel=1e-9)
    assert 0 < est.uncertainty < 0.2  # the synthetic error varies by 0.2 over the design


def test_a_scene_outside_the_design_is_flagged(synthetic_map):
    inside = synthetic_map.ensemble.points[0].params
    outside = inside.replace(alpha=1e-7, D=500.0)
    assert synthetic_map.estimate(outside, "reduced", "density").outside == ("alpha", "D")
    assert synthetic_map.estimate(inside, "reduced", "density").outside == ()
    # a model or group the map does not hold gives no estimate
    assert synthetic_map.estimate(inside, "theory:si", "density") is None
    nh = Parameters().replace(pressure_law="neo-hookean", m=7e-6, ell_max=0.102)
    assert group_of(nh) == "neo_hookean"
    assert synthetic_map.estimate(nh, "reduced", "density") is None


def _table():
    return TradeoffTable(
        rows=(
            {
                "model": "theory",
                "setting": {"density_model": "si"},
                "errors": {"density": 0.9, "final_radius": 0.2},
                "wall_time": 0.01,
            },
            {
                "model": "reduced",
                "setting": {"n_cells": 24, "rtol": 1e-3},
                "errors": {"density": 0.5, "final_radius": 0.3},
                "wall_time": 1.0,
            },
        ),
        source="test table",
    )


def test_runner_takes_the_errors_from_the_map(synthetic_map):
    point = synthetic_map.ensemble.points[0]
    scene = parse_scene({"accuracy": 1.0})
    scene = dataclasses.replace(scene, params=point.params)
    choice = choose_model(scene, _table(), forced=Model.REDUCED, error_map=synthetic_map)
    est = synthetic_map.estimate(point.params, "reduced", "density")
    # the map's |error| + its leave-one-out uncertainty, not the table's 50 %
    assert choice.expected_errors["density"] == pytest.approx(abs(est.error) + est.uncertainty)
    assert choice.systematic_errors["density"] == pytest.approx(abs(est.error))
    assert "error map" in choice.reason and "outside" not in choice.reason
    far = dataclasses.replace(scene, params=point.params.replace(alpha=1e-7))
    choice = choose_model(far, _table(), forced=Model.REDUCED, error_map=synthetic_map)
    assert "outside the ensemble's design in alpha" in choice.reason
    # without a map the table's errors stand
    plain = choose_model(scene, _table(), forced=Model.REDUCED)
    assert plain.expected_errors["density"] == 0.5


def test_a_calibrated_model_is_mapped_on_the_test_points_only():
    ensemble = _synthetic()
    error_map = ErrorMap(ensemble, models=("theory:absorber",))
    est = error_map.estimate(ensemble.points[0].params, "theory:absorber", "density")
    tests = [p for p in ensemble if p.split == "test"]
    assert est.points == len(tests) == 4
    # ...while its errors are still reported at every design point
    assert len(error_map.design_errors["theory:absorber", "density"]) == len(ensemble)


def test_the_shipped_map_covers_every_group_and_flags_a_far_scene():
    """On the shipped ensemble: every fast model is mapped for n and R in the Breakage group, and
    a scene far outside the design (alpha = 1e-7 1/s, below the design's 1e-6) says so."""
    from elastocav.app.error_map import MODEL_KEYS, default_error_map

    error_map = default_error_map()
    for model in MODEL_KEYS:
        for obs in ("density", "final_radius"):
            assert "breakage" in error_map.groups(model, obs)
    scene = parse_scene({"accuracy": 0.5})
    far = dataclasses.replace(scene, params=scene.params.replace(alpha=1e-7))
    choice = choose_model(far, TradeoffTable.load(), error_map=error_map)
    assert "outside the ensemble's design in alpha" in choice.reason
    near = choose_model(scene, TradeoffTable.load(), error_map=error_map)
    assert "error map" in near.reason and "outside" not in near.reason
