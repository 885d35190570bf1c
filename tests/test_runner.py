"""The scene runner: model choice from the trade-off table, runs, outputs, example scenes."""

import json
import math
import re
from pathlib import Path

import h5py
import numpy as np
import pytest

import elastocav
from elastocav.app.cli import main
from elastocav.app.runner import Model, TradeoffTable, choose_model, row_cost, run_scene
from elastocav.app.scene import Observable, SceneError, load_scene, parse_scene
from elastocav.theory import DENSITY_MODELS, predict_density, solve_density

SCENES = sorted((Path(__file__).resolve().parents[1] / "scenes").glob("*.toml"))


def _table():
    rows = (
        {
            "model": "theory",
            "setting": {},
            "errors": {"density": 0.9, "final_radius": 0.2},
            "wall_time": 0.01,
        },
        {
            "model": "reduced",
            "setting": {"n_cells": 8},
            "errors": {"density": 0.3, "final_radius": 0.08, "growth_curve": 0.07},
            "wall_time": 0.5,
        },
        {
            "model": "reduced",
            "setting": {"n_cells": 24},
            "errors": {"density": 0.2, "final_radius": 0.07, "growth_curve": 0.07},
            "wall_time": 1.0,
        },
        {
            "model": "3d",
            "setting": {"grid_spacing": 4.0},
            "errors": {
                "density": 0.0,
                "final_radius": 0.0,
                "polydispersity": 0.0,
                "pair_correlation": 0.0,
            },
            "scatter": {"density": 0.15, "final_radius": 0.02, "polydispersity": 0.1},
            "wall_time": 10.0,
        },
    )
    return TradeoffTable(rows=rows, source="test table")


def _si_table():
    (row,) = [r for r in _table().rows if r["model"] == "theory"]
    return TradeoffTable(rows=(row,), source="test table")


@pytest.mark.parametrize(
    ("accuracy", "domain", "model", "meets"),
    [
        (1.0, False, Model.THEORY, True),  # theory's 90 % is good enough
        (0.25, False, Model.REDUCED, True),  # only the 24-cell reduced setting meets 25 %
        (0.1, False, Model.REDUCED, False),  # nobody meets 10 % without a box: most accurate runs
        (0.16, True, Model.FULL_3D, True),  # with a box the 3D solver's 15 % scatter meets 16 %
    ],
)
def test_choice_is_the_cheapest_that_meets_the_target(accuracy, domain, model, meets):
    data = {"accuracy": accuracy}
    if domain:
        data["domain"] = {"box": "100 um", "grid_spacing": "4 um"}
    choice = choose_model(parse_scene(data), _table())
    assert (choice.model, choice.meets_target) == (model, meets)
    if model is Model.REDUCED and meets:
        assert choice.setting == {"n_cells": 24}


def test_costs_below_ten_ms_count_as_equal_and_the_more_accurate_wins():
    # two theory settings of a few ms (single timings: not ordered by the runner) both meeting the
    # target: the more accurate one, although its recorded time is larger; above 10 ms the cheaper
    def row(name, error, wall_time):
        return {
            "model": "theory",
            "setting": {"density_model": name},
            "errors": {"density": error, "final_radius": error},
            "wall_time": wall_time,
        }

    scene = parse_scene({"accuracy": 0.1})
    table = TradeoffTable(rows=(row("si", 0.08, 0.002), row("absorber", 0.02, 0.007)), source="t")
    assert choose_model(scene, table).setting == {"density_model": "absorber"}
    assert "costs count as equal" in choose_model(scene, table).reason
    table = TradeoffTable(rows=(row("si", 0.08, 0.02), row("absorber", 0.02, 0.07)), source="t")
    assert choose_model(scene, table).setting == {"density_model": "si"}


def test_a_rows_load_time_counts_in_its_cost():
    # the density model "cell" of the shipped table: ~9 ms a call, but ~0.8 s to load numba's
    # kernels in a fresh process; against a 3 ms model that also meets the target it loses, and
    # it is still taken where it alone meets the target (the reason then names the load)
    def row(name, error, wall_time, load_time=None):
        out = {
            "model": "theory",
            "setting": {"density_model": name},
            "errors": {"density": error, "final_radius": error},
            "wall_time": wall_time,
        }
        return out if load_time is None else {**out, "load_time": load_time}

    cheap, loaded = row("absorber", 0.08, 0.003, 0.001), row("cell", 0.02, 0.009, 0.8)
    table = TradeoffTable(rows=(cheap, loaded), source="t")
    assert row_cost(loaded) == pytest.approx(0.809)
    assert choose_model(parse_scene({"accuracy": 0.1}), table).setting == {
        "density_model": "absorber"
    }
    choice = choose_model(parse_scene({"accuracy": 0.05}), table)
    assert choice.setting == {"density_model": "cell"}
    assert "+ 0.8 s to load it in a fresh process" in choice.reason
    # without a load time (the 3D rows, older tables) the cost is the time per call
    assert row_cost(cheap | {"load_time": 0.0}) == row_cost({"wall_time": 0.003}) == 0.003


def test_spatial_observables_need_the_3d_solver():
    scene = parse_scene(
        {"observables": ["pair_correlation"], "domain": {"box": 100, "grid_spacing": 4}}
    )
    assert choose_model(scene, _table()).model is Model.FULL_3D
    with pytest.raises(
        SceneError, match="model = 'theory' cannot deliver observables pair_correlation"
    ):
        choose_model(scene, _table(), forced=Model.THEORY)


def test_unmeasured_observable_is_not_called_accurate():
    scene = parse_scene({"observables": ["generations"], "accuracy": 0.5})
    choice = choose_model(scene, _table())
    assert choice.model is Model.REDUCED and not choice.meets_target
    assert math.isinf(choice.expected_errors["generations"])


def test_forced_theory_run_gives_the_theory(tmp_path):
    # the theory's setting is its density model: the map picks the one that meets the target
    # (since the error map, the absorber model on the default scene; the SI theory stays
    # solve_density)
    result = run_scene(parse_scene({}), forced=Model.THEORY)
    density_model = result.choice.setting["density_model"]
    assert density_model in DENSITY_MODELS
    expected = predict_density(result.scene.params, model=density_model)
    assert result.observables["density"] == expected.n
    # the polydispersity of the density models that predict one (free_growth: Eq. [A5p])
    if expected.polydispersity is None:
        assert "polydispersity" not in result.observables
    else:
        assert result.observables["polydispersity"] == expected.polydispersity
    si = run_scene(parse_scene({}), forced=Model.THEORY, table=_si_table())
    assert si.observables["density"] == solve_density(si.scene.params)
    assert "polydispersity" not in si.observables  # the SI theory predicts none
    path = result.save(tmp_path / "run.h5")
    with h5py.File(path) as h5:
        assert h5.attrs["model"] == "theory" and h5["parameters"].attrs["alpha"] == 1.864e-5
    assert elastocav.load(path) == result


def test_shipped_table_is_from_the_benchmark():
    """Provenance of elastocav/data/tradeoff.json (written by ``python bench/tradeoff.py``): its
    rows are the benchmark's combine() of its per-set rows, the 3D references are whole droplet
    counts, every density model has its theory row, and the SI theory's errors recompute from the
    stored references with today's theory (so a change of the theory that moves them requires
    ``python bench/tradeoff.py --ensemble-only``)."""
    from importlib import resources

    from elastocav import get_preset
    from elastocav.theory import predict_density

    table = TradeoffTable.load()
    assert {r["model"] for r in table.rows} == {"theory", "reduced", "3d"}
    assert all(r["wall_time"] > 0 for r in table.rows)
    data = json.loads(resources.files("elastocav").joinpath("data/tradeoff.json").read_text())
    assert data["generated_by"] == "python bench/tradeoff.py"
    tradeoff = _load_bench("tradeoff")
    assert tradeoff.combine(data["per_set"]) == data["rows"]
    from elastocav.theory import DENSITY_MODELS

    assert {
        r["setting"].get("density_model") for r in data["rows"] if r["model"] == "theory"
    } == set(DENSITY_MODELS)
    # the SI theory is pinned: a change that moves its errors needs the table regenerated; a
    # calibrated density model moves with its fit (`python bench/tradeoff.py --ensemble-only`
    # refreshes its rows; the runner takes its n and R errors from the error map anyway)
    for density_model in ("si",):
        errors = {"density": [], "final_radius": []}
        for ref in data["reference"]:
            # the reference density is the mean count of cavitated droplets over the seeds' boxes
            count = ref["reference"]["n"] * ref["box"] ** 3 * len(ref["seeds"])
            assert count == pytest.approx(round(count), abs=1e-6)
            pred = predict_density(get_preset(ref["set"]), model=density_model)
            errors["density"].append(pred.n / ref["reference"]["n"] - 1)
            errors["final_radius"].append(pred.R_final / ref["reference"]["R"] - 1)
        (theory_row,) = [
            r
            for r in data["rows"]
            if r["model"] == "theory" and r["setting"] == {"density_model": density_model}
        ]
        for obs, values in errors.items():
            # combine() keeps the larger |error| of the two sets; same arithmetic, so to round-off
            assert theory_row["errors"][obs] == pytest.approx(max(values, key=abs), rel=1e-9)


def _load_bench(name):
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "bench" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"bench_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_every_example_scene_runs(path, tmp_path):
    scene = load_scene(path)
    result = run_scene(scene)
    assert set(o.value for o in scene.observables) <= set(result.observables) | {
        "growth_curve",
        "size_distribution",
        "pair_correlation",
        "voronoi",
    }
    if "conservation_error" in result.observables:
        assert result.observables["conservation_error"] < 1e-10
    assert elastocav.load(result.save(tmp_path / "r.h5")) == result
    _check_report(result)
    png = result.plot(tmp_path / "r.png")
    assert (png is None) == (result.choice.model.value == "theory")


_UNITS = ("1/um^3", "um", "s", "relative", "droplets", "(Pearson)")


def _check_report(result) -> None:
    """The printed report: the model and why, relative errors, a unit on every number."""
    report = result.report()
    lines = report.splitlines()
    assert lines[1].startswith(f"model: {result.choice.model.value}")
    assert "why:" in report and "where it comes from:" in report
    errors = [line for line in lines if line.startswith("    ") and "%" in line]
    assert all("relative" in line for line in errors)
    assert len(errors) + report.count("not measured") == len(result.choice.expected_errors)
    start = lines.index("results:") + 1
    for line in lines[start : start + len(result.observables)]:
        assert line.endswith(_UNITS) or line.split()[0] in ("generations", "seed"), line
    if "generation_densities" in result.arrays:
        table = [line for line in lines if re.match(r"\s+\d+\s+\d+: ", line)]
        assert len(table) == result.observables["generations"] >= 1
        assert "n [1/um^3]" in report and "final R [um]" in report and "onset [s]" in report


def test_cli_default_scene_and_json(tmp_path, capsys):
    out = tmp_path / "run.h5"
    assert main(["run", "--json", "--model", "theory", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["model"] == "theory" and summary["observables"]["density"] > 0
    assert out.exists()
    bad = tmp_path / "bad.toml"
    bad.write_text('[material]\nE = "3 um"\n')
    assert main(["run", str(bad)]) == 2
    assert "material.E" in capsys.readouterr().err


def test_run_command_lists_the_runner_models():
    from elastocav.materials import MODELS

    assert list(MODELS) == [m.value for m in Model]


#: What a theory run of `elastocav run` must not import (bench/bench_runner.md: start-up costs):
#: the 3D solver (numba), the cell model, matplotlib (no picture), scipy's optimize (~0.1 s; the
#: Breakage theory needs no brentq), spatial and sparse (~0.25 s; the error map's distances are
#: numpy's) and tqdm (~40 ms; no bar is drawn).
_NOT_LOADED_BY_A_THEORY_RUN = (
    "matplotlib",
    "numba",
    "elastocav.validation",
    "elastocav.reduced",
    "scipy.optimize",
    "scipy.spatial",
    "scipy.sparse",
    "tqdm",
)


@pytest.mark.parametrize("accuracy", ["0.3", "0.1"])
def test_a_theory_run_loads_neither_the_3d_solver_nor_matplotlib(tmp_path, accuracy):
    """The start-up of `elastocav run` (issue 11: well under 1 s for the default scene): a scene
    the theory answers imports none of :data:`_NOT_LOADED_BY_A_THEORY_RUN`. A fresh
    interpreter, as the command starts (the first with this test session's cache folder may
    be a cold one, the second finds it warm: both paths load the same)."""
    import subprocess
    import sys

    code = (
        "import sys; from elastocav.app.cli import main; "
        f"status = main(['run', '--no-progress', '--accuracy', '{accuracy}', "
        f"'--out', {str(tmp_path / 'run.h5')!r}]); "
        f"print(status, *(m in sys.modules for m in {_NOT_LOADED_BY_A_THEORY_RUN!r}))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.splitlines()[-1] == "0" + " False" * len(_NOT_LOADED_BY_A_THEORY_RUN)
    assert (tmp_path / "run.h5").exists() and not (tmp_path / "run.png").exists()


def test_a_free_growth_run_reports_its_polydispersity():
    """Where the theory answers with the free-growth model, the run reports that model's
    std R/<R> (Eqs. [A5e]-[A5p], DensityPrediction.polydispersity), to the bit."""
    table = TradeoffTable(
        rows=tuple(
            r
            for r in TradeoffTable.load().rows
            if r["model"] != "theory" or r["setting"]["density_model"] == "free_growth"
        ),
        source="free_growth only",
    )
    result = run_scene(parse_scene({}), forced=Model.THEORY, table=table)
    assert result.choice.setting["density_model"] == "free_growth"
    expected = predict_density(result.scene.params, model="free_growth").polydispersity
    assert expected is not None and 0.0 < expected < 1.0
    assert result.observables["polydispersity"] == expected


def test_a_cell_model_run_is_the_fast_path():
    """The runner's cell-model answers (density, final radius, growth curve, error estimate) are
    those of elastocav.reduced.density_fast at the chosen setting, the path the error map
    describes (tests/test_error_map.py); the same deterministic code, so equal to the bit."""
    from elastocav.reduced import density_fast

    scene = parse_scene({"preset": "fig2_neo_hookean"})
    result = run_scene(scene, forced=Model.REDUCED)
    setting = result.choice.setting
    d = density_fast(
        scene.params, n_cells=setting["n_cells"], rtol=setting["rtol"], error_estimate=True
    )
    assert result.observables["density"] == d.n
    assert result.observables["final_radius"] == d.R_final
    assert result.observables["density_error_estimate"] == d.error_estimate
    np.testing.assert_array_equal(result.arrays["radius"], d.R)


def test_the_runners_generations_are_the_fast_paths():
    """A scene asking for the generations gets solve_generations(fast=True) at the chosen
    setting (the same deterministic code: equal to the bit), which equals the standard path's to
    round-off (tests/reduced/test_generations.py)."""
    from elastocav.reduced import solve_generations

    scene = parse_scene({"preset": "fig5_double_quench", "observables": ["generations"]})
    result = run_scene(scene)
    assert result.choice.model is Model.REDUCED
    setting = result.choice.setting
    gen = solve_generations(
        scene.params, n_cells=setting["n_cells"], rtol=setting["rtol"], fast=True
    )
    assert result.observables["generations"] == gen.n_generations == 2
    np.testing.assert_array_equal(result.arrays["generation_densities"], gen.densities)
    np.testing.assert_array_equal(result.arrays["generation_final_radii"], gen.final_radii)


def _polydispersity_scene(accuracy, box=None):
    data = {"observables": ["polydispersity"], "accuracy": accuracy}
    if box is not None:
        data["domain"] = {"box": f"{box} um", "grid_spacing": "5 um"}
    return parse_scene(data)


def test_a_polydispersity_scene_runs_the_3d_solver_or_the_best_fast_model():
    """The runner picks by the error map's polydispersity error (the density models that predict
    one: absorber's constant, free_growth's and cell's Eqs. [A5e]-[A5p]); the SI theory is never
    chosen for it. At a tight 5 %: the fast models' expected errors on the default scene (Fig. 2 Breakage)
    exceed 5 % (checked below: the map's signal s is 0.12-0.15 in log sigma over its 18 Breakage
    test points, bench/tradeoff.md), while the 3D solver in a 1 mm box does not (the table's scatter of one 200 um run,
    13 %, times (200/1000)^1.5, plus its systematic 0.5 %): the 3D solver. Without a box the
    most accurate fast model runs, and says that it misses the target."""
    from elastocav.app.error_map import default_error_map
    from elastocav.app.runner import _expected_error

    table, error_map = TradeoffTable.load(), default_error_map()
    fast = {
        r["setting"]["density_model"]: _expected_error(
            r, Observable.POLYDISPERSITY, params=parse_scene({}).params, error_map=error_map
        )
        for r in table.settings(Model.THEORY)
        if r["setting"]["density_model"] != "si"
    }
    assert set(fast) == {"absorber", "free_growth", "cell"} and min(fast.values()) > 0.05
    choice = choose_model(_polydispersity_scene(0.05, box=1000), table, error_map=error_map)
    assert choice.model is Model.FULL_3D and choice.meets_target
    choice = choose_model(_polydispersity_scene(0.05), table, error_map=error_map)
    assert choice.model is Model.THEORY and not choice.meets_target
    best = min(fast, key=fast.get)
    assert choice.setting["density_model"] == best
    assert choice.expected_errors["polydispersity"] == pytest.approx(fast[best], rel=1e-12)
    assert "error map" in choice.reason
    # a loose target: the theory answers, with the polydispersity of its density model
    result = run_scene(_polydispersity_scene(0.5))
    assert result.choice.model is Model.THEORY and result.choice.meets_target
    name = result.choice.setting["density_model"]
    expected = predict_density(result.scene.params, model=name).polydispersity
    assert name != "si" and result.observables["polydispersity"] == expected


def test_the_si_theory_is_no_candidate_for_the_polydispersity():
    # the SI theory predicts none: with it as the table's only theory setting the 3D solver runs
    # (given a box), and a forced theory run is refused
    scene = _polydispersity_scene(1.0, box=100)
    assert choose_model(scene, _table()).model is Model.FULL_3D
    with pytest.raises(SceneError, match="no setting in test table delivers polydispersity"):
        choose_model(scene, _table(), forced=Model.THEORY)
    with pytest.raises(SceneError, match="no setting in test table delivers polydispersity"):
        choose_model(_polydispersity_scene(1.0), _si_table())


def test_a_registered_law_outside_the_error_map_runs_and_says_so(softer_breakage):
    """A law the user registers runs on the cell model (whose compiled kernels do not know it:
    the standard path, tests/reduced/test_fast.py) and on the theory; neither the trade-off table
    nor the error map holds it, and the choice says that its errors are the Breakage law's."""
    from elastocav.reduced import density_fast

    params = softer_breakage
    scene = parse_scene(
        {
            "name": "softer",
            "preset": "fig3_breakage",
            "material": {"pressure_law": "softer-breakage"},
            "observables": ["density", "final_radius"],
            "accuracy": 0.1,
        }
    )
    assert scene.params == params
    forced = run_scene(scene, forced=Model.REDUCED)
    setting = forced.choice.setting
    expected = density_fast(params, n_cells=setting["n_cells"], rtol=setting["rtol"]).n
    assert forced.observables["density"] == expected  # the same function, the same numbers
    assert "WARNING: pressure_law = 'softer-breakage'" in forced.choice.reason
    chosen = run_scene(scene)
    assert "softer-breakage" in chosen.choice.reason and chosen.observables["density"] > 0
