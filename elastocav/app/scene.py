"""Scenes: one experiment described declaratively in TOML, loaded into a validated frozen object.

A scene names the physics (material, mixture, cooling protocol, nucleation), optionally a 3D domain,
the observables wanted and an accuracy target. Quantities may carry units (``E = "186 kPa"``); they
are converted once, at load, with pint, into the package units (um, s, Pa, 1/nu). A bare number is
taken to be in the package unit of its key. Example::

    name = "my experiment"
    preset = "fig2_breakage"          # start from a parameter set of the paper (optional)
    observables = ["density", "final_radius"]
    accuracy = 0.1                    # wanted relative error of every observable

    [material]
    pressure_law = "breakage"
    E = "80 kPa"                      # alone: P_cav_min, P_inf and eta scale with E (see below)
    P_inf = "60 kPa"                  # an explicit pressure wins over the scaling

    [protocol]
    rates = ["7.77e-6 1/s", "3.11e-5 1/s"]
    switch_times = ["960 s"]
    # or a temperature table, with c_sat linear in T:
    # temperatures = [["0 s", "300 K"], ["960 s", "296.3 K"], ["1232 s", "291.9 K"]]
    # c_sat_per_kelvin = "0.002 1/K"

    [domain]                          # only for the 3D solver
    box = "200 um"
    grid_spacing = "4 um"
    boundaries = "no-flux"

The stiffness rule (the same as the command line's ``--E``, :func:`elastocav.app.options.apply_overrides`):
``E`` alone scales the pressures the paper scales with E -- P_cav_min, P_inf and eta (through
eta/m) -- by E/E_preset (:meth:`~elastocav.parameters.Parameters.with_stiffness`, the paper's
Fig. 6A assumption); a pressure given explicitly in the scene wins over the scaling. So
``E = "80 kPa"`` on the Fig. 2 preset gives P_cav_min = 80 kPa, P_inf = 66.7 kPa and
eta/m = 1e5 E um^3 with E = 80 kPa, and the example above keeps P_inf = 60 kPa.

Every error names the key, the value and what is allowed (:class:`SceneError`).
"""

from __future__ import annotations

import enum
import functools
import itertools
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

from elastocav.app.cache import cache_dir
from elastocav.app.options import apply_overrides
from elastocav.parameters import Parameters
from elastocav.presets import PRESETS

__all__ = [
    "Boundaries",
    "Domain",
    "Observable",
    "Scene",
    "SceneError",
    "SceneKey",
    "load_scene",
    "parse_scene",
    "read_scene_data",
    "scene_schema",
]


class SceneError(ValueError):
    """A scene that cannot be run: the message names the key, the value and what is allowed."""


class Observable(enum.Enum):
    """What a scene can ask for."""

    DENSITY = "density"
    FINAL_RADIUS = "final_radius"
    GROWTH_CURVE = "growth_curve"
    SIZE_DISTRIBUTION = "size_distribution"
    PAIR_CORRELATION = "pair_correlation"
    VORONOI = "voronoi"
    POLYDISPERSITY = "polydispersity"
    GENERATIONS = "generations"


class Boundaries(enum.Enum):
    """Boundary conditions of the 3D box."""

    NO_FLUX = "no-flux"
    PERIODIC = "periodic"


@dataclass(frozen=True, kw_only=True)
class Domain:
    """The 3D box of the full solver."""

    box: float
    """Side length of the cubic box, um."""
    grid_spacing: float
    """Grid spacing h of the dilute field, um."""
    boundaries: Boundaries = Boundaries.NO_FLUX
    """No-flux walls (as in the paper) or periodic."""

    def __post_init__(self) -> None:
        for key in ("box", "grid_spacing"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0):
                raise SceneError(f"domain.{key} = {value!r}: allowed is a finite length > 0 um")
        if self.grid_spacing > self.box / 4:
            raise SceneError(
                f"domain.grid_spacing = {self.grid_spacing!r}: allowed is at most box/4 = {self.box / 4} um"
            )


@dataclass(frozen=True, kw_only=True)
class Scene:
    """A validated experiment: parameters, optional domain, observables, accuracy target, seed."""

    name: str
    params: Parameters
    observables: tuple[Observable, ...]
    accuracy: float
    """Wanted relative error of every observable (0 < accuracy <= 1)."""
    domain: Domain | None = None
    seed: int | None = None
    t_end: float | None = None
    """End of the run in s (default: the end of the quench)."""


# key -> (Parameters field, package unit for pint); sections as in the module docstring
_FIELDS: dict[str, dict[str, tuple[str, str | None]]] = {
    "material": {
        "pressure_law": ("pressure_law", None),
        "E": ("E", "Pa"),
        "ell": ("ell", "um"),
        "ell_max": ("ell_max", "um"),
        "R_cav": ("R_cav", "um"),
        "P_cav_min": ("P_cav_min", "Pa"),
        "P_inf": ("P_inf", "Pa"),
        "gamma": ("gamma", "Pa*um"),
    },
    "mixture": {
        "c0": ("c0", ""),
        "delta_c": ("delta_c", ""),
        "D": ("D", "um**2/s"),
        "c_in": ("c_in", ""),
        "c_in_kT": ("c_in_kT", "Pa"),
    },
    "nucleation": {
        "m": ("m", "1/um**3"),
        "eta_over_m": ("eta_over_m", "Pa*um**3"),
    },
}
_PROTOCOL_KEYS = {
    "rates": "1/s",
    "switch_times": "s",
    "temperatures": None,
    "c_sat_per_kelvin": "1/K",
}
_DOMAIN_KEYS = {"box": "um", "grid_spacing": "um", "boundaries": None}
_TOP_KEYS = {
    "name",
    "preset",
    "observables",
    "accuracy",
    "seed",
    "t_end",
    "material",
    "mixture",
    "nucleation",
    "protocol",
    "domain",
}


#: Defaults of the scene keys that are not parameters (parse_scene reads them from here).
_DEFAULTS: dict[str, object] = {
    "preset": "fig2_breakage",
    "observables": ("density", "final_radius"),
    "accuracy": 0.1,
    "domain.boundaries": Boundaries.NO_FLUX.value,
}

#: What each key that is not a Parameters field means: (unit shown to people, default in words or
#: None to take :data:`_DEFAULTS`, description). scene_schema() fails if a key lacks an entry.
_DESCRIPTIONS: dict[str, tuple[str, str | None, str]] = {
    "name": ("", "the file name without .toml", "Name of the scene, printed in the run report."),
    "preset": ("", None, "Parameter set of the paper to start from; the keys below change it."),
    "observables": (
        "",
        None,
        "What to compute: any of " + ", ".join(f"``{o.value}``" for o in Observable) + ".",
    ),
    "accuracy": (
        "relative",
        None,
        "Wanted relative error of every observable, in (0, 1]; the runner picks the cheapest "
        "model whose measured error meets it.",
    ),
    "seed": (
        "",
        "random",
        "Seed of the droplet positions and thresholds (3D model), an integer >= 0.",
    ),
    "t_end": ("s", "the end of the quench", "End of the run."),
    "protocol.rates": (
        "1/(s ν)",
        "the preset's alpha",
        "Rates at which c_sat decreases, one per segment of the protocol.",
    ),
    "protocol.switch_times": (
        "s",
        "none",
        "Times at which the next rate starts: one fewer than rates.",
    ),
    "protocol.temperatures": (
        "[s, K]",
        "none",
        "Instead of rates: a table of [time, temperature] points (cooling only); c_sat is linear "
        "in T.",
    ),
    "protocol.c_sat_per_kelvin": (
        "1/(ν K)",
        "none (required with temperatures)",
        "dc_sat/dT that turns the temperature table into rates.",
    ),
    "domain.box": (
        "µm",
        "none (required for the 3D model)",
        "Side of the cubic box of the 3D model.",
    ),
    "domain.grid_spacing": (
        "µm",
        "none (required for the 3D model)",
        "Grid spacing h of the dilute field, at most box/4.",
    ),
    "domain.boundaries": ("", None, "``no-flux`` walls (as in the paper) or ``periodic``."),
}

#: Package unit of each parameter key as people read it (pint strings are for the parser).
_SHOWN_UNITS = {
    "Pa*um": "Pa µm",
    "um": "µm",
    "um**2/s": "µm²/s",
    "1/um**3": "1/µm³",
    "Pa*um**3": "Pa µm³",
    "Pa": "Pa",
    "": "1/ν",
    None: "",
}


@dataclass(frozen=True)
class SceneKey:
    """One key of the scene format (:func:`scene_schema`)."""

    key: str
    """Dotted key, e.g. ``material.E``."""
    unit: str
    """Unit of a bare number (a string with units is converted); empty for non-quantities."""
    default: str
    """What applies when the key is absent."""
    description: str
    """What the key sets."""
    field: str | None = None
    """The :class:`~elastocav.parameters.Parameters` field it sets (None for scene-level keys)."""


def scene_schema(preset: str = "fig2_breakage") -> tuple[SceneKey, ...]:
    """Every key a scene file may hold, in file order, built from the tables the parser checks keys
    against (so the documentation generated from it cannot drift from the parser).

    Parameter keys default to the value of ``preset`` (what a scene without ``preset`` starts from).
    """
    base = PRESETS[preset]
    keys: list[SceneKey] = []

    def scene_key(name: str) -> SceneKey:
        unit, default, text = _DESCRIPTIONS[name]
        if default is None:
            value = _DEFAULTS[name]
            default = ", ".join(value) if isinstance(value, tuple) else str(value)
        return SceneKey(name, unit, default, text)

    keys += [scene_key(name) for name in _DESCRIPTIONS if "." not in name]
    for section, fields in _FIELDS.items():
        for key, (field, unit) in fields.items():
            value = getattr(base, field)
            if isinstance(value, enum.Enum):
                value = value.value
            shown = value if isinstance(value, str) else f"{value:.6g}"
            keys.append(
                SceneKey(
                    f"{section}.{key}",
                    _SHOWN_UNITS.get(unit, unit),
                    f"{shown} ({preset})",
                    f"Sets ``Parameters.{field}``.",
                    field,
                )
            )
    keys += [scene_key(f"protocol.{k}") for k in _PROTOCOL_KEYS]
    keys += [scene_key(f"domain.{k}") for k in _DOMAIN_KEYS]
    return tuple(keys)


@functools.lru_cache(maxsize=1)
def _units():
    import pint

    folder = cache_dir()
    if folder is not None:
        try:  # pint's cache of its parsed definitions (keyed by their hash): 0.3 s less per start
            return pint.UnitRegistry(cache_folder=folder / "pint")
        except OSError:  # an unwritable cache folder: parse the definitions every time
            pass
    return pint.UnitRegistry()


def _quantity(key: str, value: object, unit: str) -> float:
    """``value`` (number in package units, or a string with units) as a float in ``unit``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise SceneError(
            f"{key} = {value!r}: allowed is a number or a string with units of {unit or 'none'}"
        )
    if isinstance(value, (int, float)):
        number = float(value)
    else:
        import pint

        registry = _units()
        try:
            quantity = registry.Quantity(value)
            number = float(quantity.to(unit or "dimensionless").magnitude)
        except pint.DimensionalityError:
            raise SceneError(
                f"{key} = {value!r}: wrong units, allowed is a quantity in {unit or 'no units'}"
            ) from None
        except (pint.UndefinedUnitError, ValueError, AttributeError, TypeError, AssertionError):
            raise SceneError(
                f"{key} = {value!r}: not a quantity, allowed is e.g. '1.5 {unit or ''}'".rstrip()
                + "'"
            ) from None
    if not math.isfinite(number):
        raise SceneError(f"{key} = {value!r}: allowed is a finite number")
    return number


def _check_keys(where: str, table: dict, allowed) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        prefix = f"{where}." if where else ""
        raise SceneError(
            f"unknown key {prefix}{unknown[0]}: allowed keys are {', '.join(sorted(allowed))}"
        )


def _temperature(key: str, value: object) -> float:
    """A temperature in K: a number (K) or a string such as '300 K' or '25 degC' (offset units)."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    match = re.fullmatch(r"\s*([-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?)\s*(\S.*)?", str(value))
    try:
        return float(
            _units().Quantity(float(match.group(1)), match.group(2) or "K").to("K").magnitude
        )
    except Exception:
        raise SceneError(
            f"{key} = {value!r}: allowed is a temperature such as '300 K' or '25 degC'"
        ) from None


def _temperature_table(protocol: dict, changes: dict, origin: dict) -> None:
    """A cooling protocol given as a table of (time, temperature) points.

    c_sat is linear in T (the paper's assumption), c_sat = c0 - c_sat_per_kelvin (T_0 - T), so a
    piecewise-linear T(t) gives the rates alpha_k = c_sat_per_kelvin * (T_k - T_{k+1}) / (t_{k+1} -
    t_k), switch times t_k and delta_c = c_sat_per_kelvin (T_0 - T_last). Only cooling is allowed
    (every rate > 0).
    """
    if "rates" in protocol or "switch_times" in protocol:
        raise SceneError("protocol: give either rates and switch_times or temperatures, not both")
    if "c_sat_per_kelvin" not in protocol:
        raise SceneError(
            "protocol.c_sat_per_kelvin is missing: allowed is dc_sat/dT in 1/(nu K), e.g. 0.002"
        )
    slope = _quantity("protocol.c_sat_per_kelvin", protocol["c_sat_per_kelvin"], "1/K")
    table = protocol["temperatures"]
    if (
        not isinstance(table, list)
        or len(table) < 2
        or any(not isinstance(r, list) or len(r) != 2 for r in table)
    ):
        raise SceneError(
            f"protocol.temperatures = {table!r}: allowed is a list of at least two [time, temperature] pairs"
        )
    times = [_quantity(f"protocol.temperatures[{k}][0]", r[0], "s") for k, r in enumerate(table)]
    temps = [_temperature(f"protocol.temperatures[{k}][1]", r[1]) for k, r in enumerate(table)]
    if times[0] != 0 or any(b <= a for a, b in itertools.pairwise(times)):
        raise SceneError(f"protocol.temperatures: times {times} must start at 0 s and increase")
    rates = [
        slope * (ta - tb) / (sb - sa)
        for sa, sb, ta, tb in zip(times, times[1:], temps, temps[1:], strict=False)
    ]
    if slope <= 0 or any(a <= 0 for a in rates):
        raise SceneError(
            f"protocol.temperatures = {table!r}: allowed is cooling only (every temperature below the one before) "
            "with c_sat_per_kelvin > 0"
        )
    changes["alpha"] = rates[0]
    changes["rate_changes"] = tuple(zip(times[1:-1], rates[1:], strict=True))
    changes["delta_c"] = slope * (temps[0] - temps[-1])
    for key in ("alpha", "rate_changes", "delta_c"):
        origin[key] = "protocol.temperatures"


def parse_scene(data: dict, *, name: str = "scene") -> Scene:
    """Validate a scene given as a dict (what TOML parses to)."""
    _check_keys("", data, _TOP_KEYS)
    preset = data.get("preset", _DEFAULTS["preset"])
    if preset not in PRESETS:
        raise SceneError(f"preset = {preset!r}: allowed are {', '.join(sorted(PRESETS))}")
    changes: dict[str, object] = {}
    origin: dict[str, str] = {}
    for section, fields in _FIELDS.items():
        table = data.get(section, {})
        if not isinstance(table, dict):
            raise SceneError(f"{section} = {table!r}: allowed is a table")
        _check_keys(section, table, fields)
        for key, value in table.items():
            field, unit = fields[key]
            changes[field] = value if unit is None else _quantity(f"{section}.{key}", value, unit)
            origin[field] = f"{section}.{key}"
    protocol = data.get("protocol", {})
    if not isinstance(protocol, dict):
        raise SceneError(f"protocol = {protocol!r}: allowed is a table ([protocol] with rates ...)")
    _check_keys("protocol", protocol, _PROTOCOL_KEYS)
    if "temperatures" in protocol:
        _temperature_table(protocol, changes, origin)
    elif protocol:
        rates = [
            _quantity(f"protocol.rates[{k}]", v, "1/s")
            for k, v in enumerate(protocol.get("rates", []))
        ]
        switches = [
            _quantity(f"protocol.switch_times[{k}]", v, "s")
            for k, v in enumerate(protocol.get("switch_times", []))
        ]
        if not rates or len(switches) != len(rates) - 1:
            raise SceneError(
                f"protocol.switch_times = {protocol.get('switch_times', [])!r}: allowed is one switch time "
                f"fewer than rates ({len(rates)} rates given, at least one needed)"
            )
        changes["alpha"] = rates[0]
        changes["rate_changes"] = tuple(zip(switches, rates[1:], strict=True))
        origin["alpha"] = "protocol.rates"
        origin["rate_changes"] = "protocol"
    try:
        params = apply_overrides(PRESETS[preset], changes)
    except ValueError as err:
        match = re.search(r"parameter (\w+)=", str(err))
        key = origin.get(match.group(1), match.group(1)) if match else "?"
        raise SceneError(f"{key}: {err}") from None
    observables = data.get("observables", list(_DEFAULTS["observables"]))
    allowed_obs = [o.value for o in Observable]
    if not isinstance(observables, list) or not observables:
        raise SceneError(
            f"observables = {observables!r}: allowed is a non-empty list of {', '.join(allowed_obs)}"
        )
    for obs in observables:
        if obs not in allowed_obs:
            raise SceneError(
                f"observables: {obs!r} is unknown; allowed are {', '.join(allowed_obs)}"
            )
    accuracy = data.get("accuracy", _DEFAULTS["accuracy"])
    if (
        isinstance(accuracy, bool)
        or not isinstance(accuracy, (int, float))
        or not 0 < accuracy <= 1
    ):
        raise SceneError(f"accuracy = {accuracy!r}: allowed is a relative error in (0, 1]")
    seed = data.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise SceneError(f"seed = {seed!r}: allowed is an integer >= 0")
    domain = None
    if "domain" in data:
        table = data["domain"]
        if not isinstance(table, dict):
            raise SceneError(
                f"domain = {table!r}: allowed is a table ([domain] with box and grid_spacing)"
            )
        _check_keys("domain", table, _DOMAIN_KEYS)
        for key in ("box", "grid_spacing"):
            if key not in table:
                raise SceneError(f"domain.{key} is missing: allowed is a length such as '200 um'")
        boundaries = table.get("boundaries", _DEFAULTS["domain.boundaries"])
        if boundaries not in [b.value for b in Boundaries]:
            raise SceneError(
                f"domain.boundaries = {boundaries!r}: allowed are 'no-flux', 'periodic'"
            )
        domain = Domain(
            box=_quantity("domain.box", table["box"], "um"),
            grid_spacing=_quantity("domain.grid_spacing", table["grid_spacing"], "um"),
            boundaries=Boundaries(boundaries),
        )
    t_end = None if "t_end" not in data else _quantity("t_end", data["t_end"], "s")
    if t_end is not None and t_end <= 0:
        raise SceneError(f"t_end = {data['t_end']!r}: allowed is a time > 0 s")
    return Scene(
        name=str(data.get("name", name)),
        params=params,
        observables=tuple(Observable(o) for o in dict.fromkeys(observables)),
        accuracy=float(accuracy),
        domain=domain,
        seed=seed,
        t_end=t_end,
    )


def load_scene(path: str | Path) -> Scene:
    """Load and validate a scene TOML file."""
    return parse_scene(read_scene_data(path), name=Path(path).stem)


def read_scene_data(path: str | Path) -> dict:
    """The dict a scene TOML file parses to (not yet validated: :func:`parse_scene` does that)."""
    path = Path(path)
    if not path.exists():
        raise SceneError(f"scene file {str(path)!r} does not exist: allowed is a TOML file")
    if not path.is_file():
        raise SceneError(f"scene file {str(path)!r} is not a file: allowed is a TOML file")
    try:
        data = tomllib.loads(path.read_text())
    except UnicodeDecodeError:
        raise SceneError(f"{path}: not a text file (allowed is a TOML file)") from None
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"{path}: not valid TOML ({err})") from None
    return data
