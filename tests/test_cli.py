"""The elastocav command line: one vocabulary for every subcommand (issue 9, item 7)."""

import json

import pytest

import elastocav
from elastocav import Parameters, __version__, get_preset
from elastocav.app.cli import main
from elastocav.app.options import DEFAULT_PRESET, apply_overrides, parse_rate_changes
from elastocav.app.output import UsageError
from elastocav.storage import dumps_json
from elastocav.theory import DENSITY_MODELS, predict_density, solve_density


def strict_json(text: str) -> dict:
    """json.loads that refuses NaN/Infinity (issue 9: standards-compliant JSON only)."""
    return json.loads(text, parse_constant=lambda c: 1 / 0)


COMMON_KEYS = {"command", "version", "model", "law", "preset", "n", "R_mean", "units", "parameters"}

#: Every subcommand with --json and tiny settings (seconds each).
JSON_RUNS = {
    "density": (["density"], "theory"),
    "reduced": (["reduced", "--n", "4e-6", "--n-cells", "12", "--rtol", "1e-2"], "reduced"),
    "simulate": (
        ["simulate", "--box", "40", "--grid-spacing", "5", "--seed", "1", "--t-end", "200"],
        "3d",
    ),
    "run": (["run", "--model", "theory"], "theory"),
}


@pytest.mark.parametrize("name", sorted(JSON_RUNS))
def test_every_subcommand_has_the_common_json_keys(name, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # run writes elastocav-run.h5 / .png
    argv, model = JSON_RUNS[name]
    assert main([*argv, "--json", "--no-progress"]) == 0
    out = strict_json(capsys.readouterr().out)
    assert COMMON_KEYS <= set(out), COMMON_KEYS - set(out)
    assert out["command"] == name and out["model"] == model and out["version"] == __version__
    assert out["law"] == "breakage" and out["preset"] == DEFAULT_PRESET
    assert out["units"]["n"] == "1/um^3" and out["units"]["R_mean"] == "um"
    assert out["units"]["parameters"]["eta_over_m"] == "Pa um^3"
    assert out["parameters"] == get_preset(DEFAULT_PRESET).to_dict()
    # every number-valued quantity key carries its unit
    quantities = {k for k, v in out.items() if isinstance(v, float) and k != "version"}
    assert quantities <= set(out["units"]), quantities - set(out["units"])
    assert out["n"] > 0 and out["R_mean"] > 1.0


def test_figures_json(tmp_path, capsys):
    assert main(["figures", "--quick", "--only", "fig1", "--out-dir", str(tmp_path), "--json"]) == 0
    out = strict_json(capsys.readouterr().out)
    assert out["command"] == "figures" and out["version"] == __version__ and "units" in out
    assert (tmp_path / "fig1.png").exists() and out["figures"]["fig1"].endswith("fig1.png")


def test_density_json_matches_library(capsys):
    assert main(["density", "--json"]) == 0
    out = strict_json(capsys.readouterr().out)
    assert out["n"] == pytest.approx(solve_density(Parameters()), rel=1e-14)
    assert out["parameters"]["alpha"] == 1.864e-5


def test_overrides_and_stiffness_scaling(capsys):
    assert main(["density", "--json", "--alpha", "3e-5", "--E", "80e3"]) == 0
    out = strict_json(capsys.readouterr().out)
    expected = Parameters().with_stiffness(80e3).replace(alpha=3e-5)
    assert out["n"] == pytest.approx(solve_density(expected), rel=1e-14)


def test_explicit_pressure_wins_over_the_stiffness_scaling(capsys):
    assert main(["density", "--json", "--E", "80e3", "--P-inf", "60e3"]) == 0
    p = strict_json(capsys.readouterr().out)["parameters"]
    assert p["E"] == 80e3 and p["P_inf"] == 60e3
    assert p["P_cav_min"] == pytest.approx(80e3) and p["eta_over_m"] == pytest.approx(1e5 * 80e3)
    # the one rule, as a function (the scene uses the same)
    assert apply_overrides(Parameters(), {"E": 80e3, "P_inf": 60e3}).P_inf == 60e3


def test_law_and_rate_changes_options(capsys):
    argv = [
        "density",
        "--json",
        "--law",
        "neo-hookean",
        "--rate-changes",
        "960:3.11e-5,1100:1.2e-4",
    ]
    assert main(argv) == 0
    p = strict_json(capsys.readouterr().out)["parameters"]
    assert p["pressure_law"] == "neo-hookean"
    assert p["rate_changes"] == [[960.0, 3.11e-5], [1100.0, 1.2e-4]]
    assert parse_rate_changes("none") == ()
    with pytest.raises(UsageError, match="--rate-changes"):
        parse_rate_changes("960=3e-5")


def test_strict_json_writes_null_for_nan():
    assert strict_json(dumps_json({"a": float("nan"), "b": [float("inf"), 1.0]})) == {
        "a": None,
        "b": [None, 1.0],
    }


def test_table_and_plot(tmp_path, capsys):
    plot = tmp_path / "density.png"
    assert main(["density", "--preset", "fig3_breakage", "--plot", str(plot)]) == 0
    text = capsys.readouterr().out
    assert "density of cavitated droplets n" in text and plot.stat().st_size > 10_000


def test_no_cavitation_is_reported(capsys):
    assert main(["density", "--json", "--E", "1e7"]) == 3
    out = strict_json(capsys.readouterr().out)
    assert out["n"] == 0.0 and out["R_mean"] is None and "error" in out


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"elastocav {__version__}"


@pytest.mark.parametrize("command", ["density", "reduced", "simulate", "run"])
def test_help_names_the_default_preset(command, capsys):
    assert main([command, "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert f"(default: {DEFAULT_PRESET})" in text and "--law" in text and "--rate-changes" in text


@pytest.mark.parametrize("command", ["reduced", "simulate", "run", "figures"])
def test_long_commands_take_no_progress(command, capsys):
    assert main([command, "--help"]) == 0
    assert "--no-progress" in capsys.readouterr().out


def test_reduced_subcommand_is_wired(capsys):
    argv = ["reduced", "--preset", "fig3_breakage", "--n", "4e-6", "--json", "--n-cells", "12"]
    assert main([*argv, "--no-progress"]) == 0
    out = strict_json(capsys.readouterr().out)
    assert out["n"] == 4e-6 and out["balance_error"] < 1e-10  # conservation to round-off (issue 3)


def test_simulate_subcommand_is_wired(capsys):
    argv = ["simulate", "--box", "40", "--grid-spacing", "5", "--seed", "1", "--t-end", "200"]
    assert main([*argv, "--json"]) == 0
    out = strict_json(capsys.readouterr().out)
    assert out["conservation_error"] < 1e-10  # issue 4: material conserved to 1e-10 relative


def test_run_overrides_apply_on_top_of_the_scene(tmp_path, capsys):
    out = tmp_path / "r.h5"
    argv = ["run", "--model", "theory", "--alpha", "3e-5", "--out", str(out), "--json"]
    assert main(argv) == 0
    data = strict_json(capsys.readouterr().out)
    assert data["parameters"]["alpha"] == 3e-5
    # the theory row runs the density model the error map picked; the override reaches it
    chosen = data["setting"]["density_model"]
    expected = predict_density(Parameters(alpha=3e-5), model=chosen).n
    assert data["n"] == pytest.approx(expected, rel=1e-12)
    assert expected != pytest.approx(predict_density(Parameters(), model=chosen).n, rel=1e-3)
    assert (
        main(["run", "--model", "theory", "--preset", "fig3_breakage", "--json", "--out", str(out)])
        == 0
    )
    data = strict_json(capsys.readouterr().out)
    assert data["preset"] == "fig3_breakage"
    assert data["parameters"] == get_preset("fig3_breakage").to_dict()


def test_run_accuracy_option_replaces_the_scenes(tmp_path, capsys):
    out = tmp_path / "r.h5"
    assert main(["run", "--accuracy", "0.1", "--json", "--out", str(out)]) == 0
    assert elastocav.load(out).scene.accuracy == 0.1
    assert main(["run", "--json", "--out", str(out)]) == 0
    assert elastocav.load(out).scene.accuracy == 0.3  # the default scene's
    capsys.readouterr()
    assert main(["run", "--accuracy", "1.5", "--out", str(out)]) == 2
    assert "accuracy = 1.5: allowed is a relative error in (0, 1]" in capsys.readouterr().err


def test_density_model_option_picks_the_model(capsys):
    for model in DENSITY_MODELS:
        assert main(["density", "--json", "--density-model", model]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["density_model"] == model and out["model"] == "theory"
        assert out["n"] == pytest.approx(predict_density(Parameters(), model=model).n, rel=1e-14)
    assert main(["density", "--density-model", "nope"]) == 2
    assert "si, absorber" in capsys.readouterr().err
