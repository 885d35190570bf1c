"""The benchmark script runs (quick mode, short time)."""

import importlib.util
import json
from pathlib import Path

import pytest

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
