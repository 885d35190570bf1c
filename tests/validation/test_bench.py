"""The benchmark script runs (quick mode, short time)."""

import importlib.util
import json
from pathlib import Path

import pytest

from tests.extras import require

BENCH = Path(__file__).resolve().parents[2] / "bench" / "bench_validation.py"


@pytest.mark.slow
def test_bench_quick_mode_runs(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("bench_validation", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path / "rows.json"
    assert module.main(["--quick", "--t-end", "20", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())
    assert [r["integrator"] for r in rows] == ["explicit", "fast"]
    assert all(r["conservation_error"] < 1e-10 for r in rows)  # exact exchange (test_solver)
    assert "speed-up" in capsys.readouterr().out


@pytest.mark.slow
def test_bench_pypde_row_reproduces_our_point_model(tmp_path):
    require("pde")
    spec = importlib.util.spec_from_file_location("bench_validation", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path / "rows.json"
    argv = ["--quick", "--t-end", "5", "--coupling", "point", "--integrators", "explicit"]
    argv += ["--pypde-steps", "50", "--pypde-backend", "scipy", "--json", str(out)]
    assert module.main(argv) == 0
    rows = json.loads(out.read_text())
    pp = rows[-1]
    assert pp["integrator"] == "py-pde-scipy" and pp["steps"] == rows[0]["steps"]
    # the same model and dt rule on the same grid: rounding only (measured 6e-15 um)
    assert pp["max_dR_vs_ours_after_K_steps"] < 1e-10
    assert pp["ours_steps_to_same_t"] == 50
