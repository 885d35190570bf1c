"""The elastocav command line: density subcommand, overrides, JSON, errors."""

import json

import pytest

from elastocav import Parameters
from elastocav.app.cli import main
from elastocav.theory import solve_density


def test_density_json_matches_library(capsys):
    assert main(["density", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n"] == pytest.approx(solve_density(Parameters()), rel=1e-14)
    assert out["parameters"]["alpha"] == 1.864e-5


def test_overrides_and_stiffness_scaling(capsys):
    assert main(["density", "--json", "--alpha", "3e-5", "--E", "80e3"]) == 0
    out = json.loads(capsys.readouterr().out)
    expected = Parameters().with_stiffness(80e3).replace(alpha=3e-5)
    assert out["n"] == pytest.approx(solve_density(expected), rel=1e-14)


def test_table_and_plot(tmp_path, capsys):
    plot = tmp_path / "density.png"
    assert main(["density", "--preset", "fig3_breakage", "--plot", str(plot)]) == 0
    text = capsys.readouterr().out
    assert "density of cavitated droplets n" in text and plot.stat().st_size > 10_000


def test_bad_value_names_parameter(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["density", "--alpha", "-1"])
    assert exit_info.value.code == 2
    assert "parameter alpha=-1.0" in capsys.readouterr().err


def test_no_cavitation_is_reported(capsys):
    assert main(["density", "--json", "--E", "1e7"]) == 3
    assert json.loads(capsys.readouterr().out)["n"] == 0.0


def test_figures_subcommand(tmp_path, capsys):
    assert main(["figures", "--quick", "--only", "fig1", "--out", str(tmp_path)]) == 0
    assert "fig1:" in capsys.readouterr().out and (tmp_path / "fig1.png").exists()
    with pytest.raises(SystemExit):
        main(["figures", "--only", "fig99", "--out", str(tmp_path)])


def test_reduced_subcommand_is_wired(capsys):
    argv = [
        "reduced",
        "--preset",
        "fig3_breakage",
        "--n",
        "4e-6",
        "--json",
        "--n-cells",
        "12",
        "--no-progress",
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n"] == 4e-6 and out["balance_error"] < 1e-10  # conservation to round-off (issue 3)


def test_simulate_subcommand_is_wired(capsys):
    argv = [
        "simulate",
        "--box",
        "40",
        "--grid-spacing",
        "5",
        "--seed",
        "1",
        "--t-end",
        "200",
        "--json",
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["conservation_error"] < 1e-10  # issue 4: material conserved to 1e-10 relative
