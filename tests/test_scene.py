"""Scenes: units converted once at load, every bad scene fails with key, value and what is allowed."""

import tomllib
from pathlib import Path

import pytest

from elastocav import Parameters, get_preset
from elastocav.app.scene import Boundaries, Observable, SceneError, load_scene, parse_scene


def test_units_are_converted_at_load(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        """
name = "units"
observables = ["density", "pair_correlation"]
accuracy = 0.05
seed = 3
[material]
E = "0.186 MPa"
P_cav_min = "186000 Pa"
P_inf = "155 kPa"
R_cav = "1000 nm"
[mixture]
D = "5e-11 m^2/s"
[nucleation]
m = "1.875e-13 1/nm^3"
[protocol]
rates = ["1.864e-5 1/s"]
[domain]
box = "0.2 mm"
grid_spacing = "4 um"
boundaries = "periodic"
"""
    )
    scene = load_scene(path)
    p = scene.params
    assert (
        p.E == pytest.approx(186e3) and p.R_cav == pytest.approx(1.0) and p.D == pytest.approx(50.0)
    )
    assert p.m == pytest.approx(1.875e-4, rel=1e-12)
    assert (
        scene.domain.box == pytest.approx(200.0) and scene.domain.boundaries is Boundaries.PERIODIC
    )
    assert scene.observables == (Observable.DENSITY, Observable.PAIR_CORRELATION)
    assert (scene.accuracy, scene.seed) == (0.05, 3)


def test_defaults_are_the_fig2_breakage_scene():
    scene = parse_scene({})
    assert scene.params == Parameters() and scene.domain is None
    assert scene.observables == (Observable.DENSITY, Observable.FINAL_RADIUS)


def test_multi_rate_protocol():
    scene = parse_scene(
        {
            "preset": "fig5_double_quench",
            "protocol": {"rates": ["7.77e-6 1/s", 3.11e-5], "switch_times": ["16 min"]},
        }
    )
    assert scene.params.alpha == 7.77e-6 and scene.params.rate_changes == ((960.0, 3.11e-5),)
    assert scene.params.E == get_preset("fig5_double_quench").E


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"materal": {}}, r"unknown key materal: allowed keys"),
        ({"material": {"Young": 1}}, r"unknown key material\.Young"),
        (
            {"material": {"E": "186 um"}},
            r"material\.E = '186 um': wrong units, allowed is a quantity in Pa",
        ),
        ({"material": {"E": "lots"}}, r"material\.E = 'lots': not a quantity"),
        (
            {"material": {"P_inf": "200 kPa"}},
            r"material\.P_inf: parameter P_inf=200000\.0 .* < P_cav_min",
        ),
        ({"mixture": {"D": -1}}, r"mixture\.D: parameter D=-1\.0 .*> 0"),
        ({"observables": ["size"]}, r"observables: 'size' is unknown; allowed are density"),
        ({"accuracy": 2}, r"accuracy = 2: allowed is a relative error in \(0, 1\]"),
        ({"seed": -4}, r"seed = -4: allowed is an integer >= 0"),
        ({"preset": "fig9"}, r"preset = 'fig9': allowed are"),
        (
            {"protocol": {"rates": [1e-5, 2e-5]}},
            r"protocol\.switch_times = \[\]: allowed is one switch time fewer",
        ),
        ({"domain": {"box": "200 um"}}, r"domain\.grid_spacing is missing"),
        (
            {"domain": {"box": "20 um", "grid_spacing": "10 um"}},
            r"domain\.grid_spacing = 10\.0: allowed is at most box/4",
        ),
        (
            {"domain": {"box": 200, "grid_spacing": 4, "boundaries": "open"}},
            r"domain\.boundaries = 'open'",
        ),
        ({"t_end": "-3 s"}, r"t_end = '-3 s': allowed is a time > 0 s"),
    ],
)
def test_bad_scenes_fail_fast_with_key_value_and_allowed(data, message):
    with pytest.raises(SceneError, match=message):
        parse_scene(data)


def test_invalid_toml(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("E = = 3")
    with pytest.raises(SceneError, match="not valid TOML"):
        load_scene(path)


def test_temperature_table_gives_rates_switches_and_delta_c():
    table = [["0 s", "300 K"], ["960 s", "296.27 K"], ["20 min", "291.8 K"]]
    scene = parse_scene({"protocol": {"temperatures": table, "c_sat_per_kelvin": "0.002 1/K"}})
    p = scene.params
    assert p.alpha == pytest.approx(0.002 * 3.73 / 960, rel=1e-12)
    assert p.rate_changes[0][0] == 960.0
    assert p.rate_changes[0][1] == pytest.approx(0.002 * 4.47 / 240, rel=1e-12)
    assert p.delta_c == pytest.approx(0.002 * 8.2, rel=1e-12)
    # Celsius works through pint's offset units
    celsius = parse_scene(
        {
            "protocol": {
                "temperatures": [[0, "25 degC"], [100, "24 degC"]],
                "c_sat_per_kelvin": 0.001,
            }
        }
    )
    assert celsius.params.alpha == pytest.approx(1e-5, rel=1e-9)
    with pytest.raises(SceneError, match="cooling only"):
        parse_scene(
            {"protocol": {"temperatures": [[0, 290], [100, 300]], "c_sat_per_kelvin": 0.001}}
        )
    with pytest.raises(SceneError, match="c_sat_per_kelvin is missing"):
        parse_scene({"protocol": {"temperatures": table}})


def test_scene_schema_lists_exactly_the_keys_the_parser_accepts():
    from elastocav.app import scene as scene_module

    schema = {k.key for k in scene_module.scene_schema()}
    sections = {"material", "mixture", "nucleation", "protocol", "domain"}
    parser = (
        (scene_module._TOP_KEYS - sections)
        | {f"{s}.{k}" for s, fields in scene_module._FIELDS.items() for k in fields}
        | {f"protocol.{k}" for k in scene_module._PROTOCOL_KEYS}
        | {f"domain.{k}" for k in scene_module._DOMAIN_KEYS}
    )
    assert schema == parser


def test_scene_schema_defaults_are_what_an_empty_scene_gets():
    from elastocav.app.scene import parse_scene, scene_schema

    empty = parse_scene({})
    keys = {k.key: k for k in scene_schema()}
    assert keys["accuracy"].default == str(empty.accuracy)
    assert keys["observables"].default == ", ".join(o.value for o in empty.observables)
    for key in keys.values():
        if key.field is not None and key.field != "pressure_law":
            # shown with 6 significant digits: equal within 1e-5 relative
            value, exact = float(key.default.split()[0]), getattr(empty.params, key.field)
            assert abs(value - exact) <= 1e-5 * abs(exact), key


def test_E_alone_scales_the_pressures_an_explicit_pressure_wins():
    """One rule for scene E and CLI --E (issue 9): E scales P_cav_min, P_inf and eta (via eta/m)."""
    base = get_preset("fig2_breakage")
    alone = parse_scene({"material": {"E": "80 kPa"}}).params
    assert alone == base.with_stiffness(80e3)
    assert alone.P_cav_min == pytest.approx(80e3) and alone.P_inf == pytest.approx(80e3 * 155 / 186)
    assert alone.eta_over_m == pytest.approx(1e5 * 80e3)
    explicit = parse_scene({"material": {"E": "80 kPa", "P_inf": "60 kPa"}}).params
    assert explicit.P_inf == 60e3 and explicit.P_cav_min == pytest.approx(80e3)


def test_shipped_scenes_keep_their_parameters():
    """The shipped scenes that set E give P_cav_min and P_inf explicitly and E/eta consistent with
    their preset, so the stiffness rule changes none of their numbers."""
    for path in sorted((Path(__file__).resolve().parents[1] / "scenes").glob("*.toml")):
        material = tomllib.loads(path.read_text()).get("material", {})
        if "E" in material:
            assert {"P_cav_min", "P_inf"} <= set(material), path.name
            scene = load_scene(path)
            explicit = {k: getattr(scene.params, k) for k in ("P_cav_min", "P_inf", "eta_over_m")}
            preset = get_preset(tomllib.loads(path.read_text())["preset"])
            old_rule = preset.replace(E=scene.params.E, **explicit)  # the rule before issue 9
            assert scene.params == old_rule, path.name


def test_units_are_the_same_through_pints_cache(tmp_path, monkeypatch):
    # elastocav.app.cache: pint's parsed definitions are cached (keyed by pint on their hash);
    # without a cache, with a fresh one, with a filled one and with an unwritable one (a file where
    # the folder should be) the scene's parameters are identical
    from elastocav.app import scene as scene_module

    data = tomllib.loads(Path("scenes/fig2_breakage.toml").read_text())
    blocked = tmp_path / "file"
    blocked.write_text("")
    params = []
    try:
        for folder in ("", tmp_path / "cache", tmp_path / "cache", blocked):
            monkeypatch.setenv("ELASTOCAV_CACHE_DIR", str(folder))
            scene_module._units.cache_clear()
            params.append(parse_scene(data).params)
    finally:
        scene_module._units.cache_clear()
    assert all(p == params[0] for p in params)
    assert (tmp_path / "cache" / "pint").is_dir()
