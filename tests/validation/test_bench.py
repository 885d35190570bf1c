"""The 3D benchmark script runs (quick mode: 60 um, 20 s) and its py-pde row is the paper's model."""

import importlib.util
import json
from pathlib import Path

import pytest

from tests.extras import require

BENCH = Path(__file__).resolve().parents[2] / "bench" / "bench_validation.py"


def _module():
    spec = importlib.util.spec_from_file_location("bench_validation", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_bench_quick_mode_runs_every_row(tmp_path, capsys):
    require("pde")
    out = tmp_path / "rows.json"
    argv = ["--quick", "--pypde-backend", "scipy", "--json", str(out)]
    assert _module().main(argv) == 0
    rows = json.loads(out.read_text())
    methods = [r["method"] for r in rows["scene"]]
    assert methods[0] == "ours, default (etd2)" and "explicit Euler, sphere" in methods
    assert all(r["conservation_error"] < 1e-10 for r in rows["scene"] if "conservation_error" in r)
    pp = rows["scene"][-1]
    assert pp["coupling"] == "point" and pp["integrator"] == "explicit"
    # the same model and dt rule on the same grid: rounding only (measured 6e-15 um)
    assert pp["max_dR_vs_ours"] < 1e-10 and pp["ours_steps_to_same_t"] == pp["measured_steps"]
    assert [r["L_um"] for r in rows["scaling"]] == [40.0, 60.0]
    assert all(r["peak_rss_GiB"] > 0 for r in rows["scaling"])
    assert "| method |" in capsys.readouterr().out


def test_work_precision_patches_are_undone():
    """Part 3 swaps etd2's norm, step rule and f_t for one run: afterwards the solver is the
    default again (the same functions on the class and in the modules)."""
    from elastocav.validation import coupling, steppers

    bench = _module()
    S = steppers.ExponentialRosenbrockStepper
    names = ("_error", "_propose", "_time_derivative", "_try", "_advance", "restart", "_carried")
    before = {n: S.__dict__[n] for n in names}
    ladder, snap = coupling.WIDTH_LADDER, steppers.snap_to_ladder
    patches = {
        "norm": bench._volume_norm,
        "window": (0.0, 1.0, 0.1),
        "drift": bench._read_drift,
        "locate": 1.0,
        "ladder": 1024,
        "snap": False,
        "carried": False,
    }
    with pytest.raises(RuntimeError), bench._patched(**patches):
        assert S.__dict__["_error"] is bench._volume_norm and coupling.WIDTH_LADDER == 1024
        raise RuntimeError  # the patches must be undone on an error too
    assert {n: S.__dict__[n] for n in names} == before
    assert (coupling.WIDTH_LADDER, steppers.snap_to_ladder) == (ladder, snap)


@pytest.mark.slow
def test_work_precision_quick_mode(tmp_path):
    out = tmp_path / "rows.json"
    argv = ["--quick", "--work-precision", "--skip-compare", "--sizes", "--json", str(out)]
    assert _module().main(argv) == 0
    (table,) = json.loads(out.read_text())["work_precision"]
    ref, default = table["rows"][:2]
    assert ref["max_dR"] == 0.0 and ref["d_std_R"] == 0.0
    # the default against tol 1e-3 on 40 um: a step error, nonzero and below 1 % of the radii
    assert 0.0 < default["max_dR"] < 0.01 * default["mean_R"]
    assert all(r["conservation_error"] < 1e-10 for r in table["rows"])
