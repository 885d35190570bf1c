"""One result schema: save/load round trips for every kind, units on every dataset, old files refused."""

import dataclasses
import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest

import elastocav
from elastocav import Parameters, get_preset
from elastocav.app.runner import Model, RunResult, run_scene
from elastocav.app.scene import parse_scene
from elastocav.reduced import CellResult, GenerationsResult, simulate_cell
from elastocav.reduced.generations import GenerationsDiagnostics
from elastocav.results import SCHEMA_VERSION, Result, ResultFileError, values_equal
from elastocav.theory import DensityPrediction, predict_density
from elastocav.validation import Box, SimulationResult, sample_droplets, simulate_droplets
from elastocav.validation.results import SimulationDiagnostics


def _cell() -> CellResult:
    # small and coarse (~0.2 s): the storage is under test, not the physics
    return simulate_cell(get_preset("fig2_breakage"), 3e-6, n_cells=8, rtol=5e-2, t_end=800.0)


def _simulation() -> SimulationResult:
    params = get_preset("fig3_breakage")
    droplets = sample_droplets(params, 40.0, rng=7)
    return simulate_droplets(
        params, Box(length=40.0, spacing=4.0), droplets, t_end=200.0, field_times=[100.0]
    )


def _generations() -> GenerationsResult:
    # built by hand (a real solve takes tens of seconds); NaN, int arrays and an empty G = 0 case
    return GenerationsResult(
        params=get_preset("si_triple_quench"),
        sharing="diffusion-limited",
        n_cells=24,
        rtol=1e-3,
        inner="moving",
        uptake=False,
        segment_ends=np.array([1e3, 2e3, 3e3]),
        cumulative_densities=np.array([1e-6, 1e-6, 3e-6]),
        cumulative_densities_coarse=np.array([1.1e-6, 1e-6, 3.2e-6]),
        segments=np.array([0, 2]),
        densities=np.array([1e-6, 2e-6]),
        density_errors=np.array([1e-8, 2e-7]),
        onset_times=np.array([300.0, math.nan]),
        completion_times=np.array([500.0, 2500.0]),
        final_radii=np.array([9.0, 5.0]),
        balance_error=1e-16,
        t_final=3e3,
        evaluations=40,
        wall_time=12.5,
        version=elastocav.__version__,
    )


def _run() -> RunResult:
    # a scene run on the theory (cheap); tests/test_runner.py round-trips every example scene
    return run_scene(parse_scene({"name": "round trip", "seed": 5}), forced=Model.THEORY)


KINDS = {
    "run": _run,
    "theory": lambda: predict_density(Parameters()),
    "reduced": _cell,
    "generations": _generations,
    "simulate": _simulation,
}


@pytest.fixture(scope="module", params=sorted(KINDS))
def result(request):
    return KINDS[request.param]()


def _walk(h5):
    """(path, object) of every group and dataset in the file, the root included."""
    items = [("/", h5)]
    h5.visititems(lambda name, obj: items.append((name, obj)))
    return items


def test_save_and_load_give_back_an_equal_object_of_the_right_type(result, tmp_path):
    path = result.save(tmp_path / "r.h5")
    back = elastocav.load(path)
    assert type(back) is type(result) and back == result
    assert type(result).load(path) == result  # the class method reads the same
    assert not list(tmp_path.glob(".*tmp*"))


def test_every_dataset_has_units_and_the_root_names_kind_version_schema(result, tmp_path):
    path = result.save(tmp_path / "r.h5")
    with h5py.File(path) as h5:
        assert h5.attrs["kind"] == result.kind and isinstance(result, Result)
        assert h5.attrs["schema_version"] == SCHEMA_VERSION
        assert h5.attrs["version"] == elastocav.__version__
        datasets = [(n, o) for n, o in _walk(h5) if isinstance(o, h5py.Dataset)]
        assert datasets or result.model in ("theory", "")  # the theory has only scalars
        for name, obj in datasets:
            assert isinstance(obj.attrs.get("units"), str) and obj.attrs["units"], name
        # every numeric scalar attribute (root, diagnostics, other groups) has a unit in the map
        for name, obj in _walk(h5):
            units = json.loads(obj.attrs.get("units", "{}")) if isinstance(obj, h5py.Group) else {}
            for key, value in obj.attrs.items():
                numeric = isinstance(value, (float, int, np.number)) and not isinstance(
                    value, (bool, np.bool_)
                )
                if numeric and key != "schema_version":
                    assert key in units, f"{name}@{key} has no unit"


def test_a_checkpoint_loads_as_the_partial_simulation_result(tmp_path):
    params = get_preset("fig3_breakage")
    droplets = sample_droplets(params, 40.0, rng=7)
    path = tmp_path / "ck.h5"
    part = simulate_droplets(
        params, Box(length=40.0, spacing=4.0), droplets, t_end=200.0, checkpoint=path, max_steps=5
    )
    back = elastocav.load(path)
    # the same result except the wall time (the checkpoint is written before the run returns)
    part.diagnostics = part.diagnostics.replace(wall_time=back.diagnostics.wall_time)
    assert isinstance(back, SimulationResult) and back == part
    assert back.diagnostics.stop_reason == "max_steps" and back.diagnostics.steps == 5
    with h5py.File(path) as h5:
        assert "state" in h5  # the solver state to resume from rides along, ignored by load


def test_units_follow_the_pressure_law(tmp_path):
    res = _simulation()
    res.params = res.params.replace(pressure_law="neo-hookean", ell_max=0.102)
    with h5py.File(res.save(tmp_path / "nh.h5")) as h5:
        assert h5["thresholds"].attrs["units"] == "um"  # NH thresholds are mesh sizes ell_i
        assert h5["radii"].attrs["units"] == "um" and h5["times"].attrs["units"] == "s"


def test_diagnostics_are_typed_and_read_as_a_mapping():
    res = _simulation()
    assert isinstance(res.diagnostics, SimulationDiagnostics)
    assert res.diagnostics.steps == res.diagnostics["steps"] > 0
    assert dict(res.diagnostics)["stop_reason"] == "t_end"
    with pytest.raises(ValueError, match=r"unknown SimulationDiagnostics key.*'stpes'"):
        SimulationDiagnostics.from_dict({"stpes": 3})
    cell = _cell()
    assert cell.diagnostics.steps == cell.steps and cell.diagnostics.stop_reason == cell.stop_reason
    gen = _generations()
    assert gen.diagnostics == GenerationsDiagnostics(evaluations=40, wall_time=12.5)


def test_equality_is_array_aware_with_nan_equal_to_nan():
    a = _generations()
    assert a == _generations()  # onset_times holds a NaN
    assert a != GenerationsResult(**{**a.__dict__, "final_radii": np.array([9.0, 5.000001])})
    assert a != GenerationsResult(**{**a.__dict__, "final_radii": np.array([9.0])})
    assert values_equal({"x": [1.0, math.nan]}, {"x": [1.0, math.nan]})
    assert not values_equal({"x": np.zeros(2)}, {"x": np.zeros(3)})


def _old_run(h5):
    h5.attrs["summary"] = json.dumps({"model": "theory"})
    h5.attrs["parameters_json"] = json.dumps(Parameters().to_dict())


def _old_reduced(h5):
    h5.attrs["kind"] = "elastocav.reduced.CellResult"
    h5.attrs["version"] = "0.1.0"
    h5.create_dataset("R", data=np.zeros(3))


def _old_simulate(h5):
    h5.attrs["box"] = json.dumps({"length": 40.0, "spacing": 4.0, "periodic": False})
    h5.attrs["config"] = json.dumps({})
    h5.attrs["diagnostics"] = json.dumps({"version": "0.1.0"})


@pytest.mark.parametrize(
    ("writer", "found"),
    [
        (_old_run, "`elastocav run` file of the old layout"),
        (_old_reduced, "old-layout file of kind 'elastocav.reduced.CellResult'"),
        (_old_simulate, "old-layout 3D simulate file"),
        (lambda h5: h5.attrs.update({"x": 1}), r"no attribute 'schema_version' \(root attributes"),
    ],
    ids=["run", "reduced", "simulate", "foreign"],
)
def test_old_layouts_give_a_clear_error(writer, found, tmp_path):
    path = tmp_path / "old.h5"
    with h5py.File(path, "w") as h5:
        writer(h5)
    expected = f"expected an elastocav result file with attribute schema_version = {SCHEMA_VERSION}"
    with pytest.raises(ResultFileError, match=f"{path}: .*{found}.*; {expected}"):
        elastocav.load(path)
    with pytest.raises(ResultFileError, match=str(path)):
        CellResult.load(path)


def test_other_bad_files_name_what_was_found(tmp_path):
    res = predict_density(Parameters())
    path = res.save(tmp_path / "p.h5")
    with pytest.raises(ResultFileError, match=r"holds a 'elastocav.theory.DensityPrediction'"):
        CellResult.load(path)
    with h5py.File(path, "a") as h5:
        h5.attrs["schema_version"] = SCHEMA_VERSION + 1
    with pytest.raises(ResultFileError, match=f"schema_version = {SCHEMA_VERSION + 1}; expected"):
        elastocav.load(path)
    with h5py.File(path, "a") as h5:
        h5.attrs["schema_version"] = SCHEMA_VERSION
        h5.attrs["kind"] = "elastocav.nowhere.Thing"
    with pytest.raises(ResultFileError, match=r"unknown result kind 'elastocav.nowhere.Thing'"):
        elastocav.load(path)
    (tmp_path / "t.h5").write_text("not hdf5")
    with pytest.raises(ResultFileError, match="not an HDF5 file"):
        elastocav.load(tmp_path / "t.h5")
    with pytest.raises(FileNotFoundError, match=r"missing.h5"):
        elastocav.load(tmp_path / "missing.h5")


def test_density_prediction_keeps_its_dict_and_adds_units():
    pred = predict_density(Parameters())
    fields = {f.name for f in dataclasses.fields(DensityPrediction)}
    assert set(pred.as_dict()) == fields - {"params"}  # the predicted quantities, as before
    data = pred.to_json_dict()
    assert data["units"]["n"] == "1/um^3" and data["units"]["R_final"] == "um"
    assert data["parameters"] == Parameters().to_dict()
    assert isinstance(pred, DensityPrediction)


def _strict_json(text: str):
    """json.loads that refuses the non-standard tokens NaN, Infinity, -Infinity."""

    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=refuse)


# the run's summary is the CLI's report (tests/test_runner.py, tests/test_cli*.py)
@pytest.mark.parametrize("name", sorted(set(KINDS) - {"run"}))
def test_summary_speaks_the_common_vocabulary_in_standard_json(name):
    summary = KINDS[name]().summary()
    data = _strict_json(json.dumps(summary))
    assert {"model", "law", "version", "n", "R_mean", "units", "parameters"} <= set(data)
    assert data["model"] in ("theory", "reduced", "3d") and data["law"] == "breakage"
    units = data["units"]
    assert units["n"] == "1/um^3" and units["R_mean"] == "um"
    quantities = {k for k, v in data["parameters"].items() if not isinstance(v, str)}
    assert quantities <= set(units["parameters"])  # every numeric parameter has its unit
    for key, value in data.items():
        values = value if isinstance(value, list) else [value]
        if any(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            assert key in units, f"summary quantity {key!r} has no unit"


def test_json_helpers_write_null_for_nan_and_infinities(tmp_path):
    from elastocav.storage import dumps_json, write_json_atomic

    data = {"a": math.inf, "b": [np.float64("nan"), np.int64(3)], "c": np.array([-math.inf, 1.0])}
    assert _strict_json(dumps_json(data)) == {"a": None, "b": [None, 3], "c": [None, 1.0]}
    path = write_json_atomic(tmp_path / "x.json", {"p": Parameters(), "flag": np.bool_(True)})
    assert _strict_json(path.read_text()) == {"p": Parameters().to_dict(), "flag": True}
    with pytest.raises(TypeError, match="not JSON-able: object"):
        dumps_json({"x": object()})


@pytest.mark.parametrize(
    "relative",
    [
        "elastocav/data/tradeoff.json",
        "docs/figures/fig3_full.json",
        "docs/figures/fig4_full.json",
        "docs/figures/fig6_full.json",
        "docs/figures/si_polydispersity_full.json",
    ],
)
def test_shipped_json_is_standard(relative):
    _strict_json((Path(__file__).resolve().parents[1] / relative).read_text())
