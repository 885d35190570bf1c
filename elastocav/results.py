"""One schema for every result of elastocav: a base class, typed diagnostics, one HDF5 layout, one loader.

Every result object (the theory's :class:`~elastocav.theory.DensityPrediction`, the cell model's
:class:`~elastocav.reduced.CellResult` and :class:`~elastocav.reduced.GenerationsResult`, the 3D
solver's :class:`~elastocav.validation.SimulationResult`, a scene run's ``RunResult``) is a
dataclass deriving from :class:`Result`. It has

* ``kind`` -- the dotted name of its class, e.g. ``"elastocav.reduced.CellResult"`` (the key of
  the registry that :func:`load` dispatches on);
* ``params`` -- the :class:`~elastocav.parameters.Parameters` it was computed with;
* a package version (the ``version`` field or the diagnostics' one);
* typed diagnostics: a small frozen dataclass per model deriving from :class:`Diagnostics`
  (``result.diagnostics.steps``; ``result.diagnostics["steps"]`` reads the same, as a mapping);
* equality that compares arrays element-wise with NaN equal to NaN (:func:`values_equal`, the one
  implementation);
* ``save(path)`` / ``load(path)`` in the layout below, and ``summary()`` for ``--json`` output.

HDF5 layout (schema version :data:`SCHEMA_VERSION`)
---------------------------------------------------
Root attributes:
    ``kind`` (str), ``version`` (package version that computed the result), ``schema_version``
    (int), ``units`` (JSON map: scalar attribute name -> unit), one attribute per scalar field
    (``None`` and values HDF5 cannot hold natively are JSON text, their names listed in the
    attribute ``json_encoded``), ``parameters_json`` (exact JSON of the parameters).
Group ``parameters``:
    one attribute per parameter (:func:`elastocav.storage.write_parameters`).
Datasets:
    one per array field, each with the attribute ``units`` (``"1"`` for dimensionless numbers and
    counts).
Group ``diagnostics``:
    the diagnostics' fields as attributes (same encoding and ``units`` map as the root).
Other groups:
    a mapping field (e.g. the 3D solver's ``config``) as a group of attributes, same encoding.

Units are the package's (um, s, Pa, concentrations in 1/nu). Files without ``schema_version`` (the
layouts before it: ``elastocav run`` files with a JSON ``summary`` attribute, reduced-model files
with ``@kind``/``@version``, 3D files with the version inside a JSON ``diagnostics`` attribute) are
refused by :func:`load` with a :class:`ResultFileError` that names the file, the layout found and
the one expected.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

import elastocav
from elastocav.parameters import Parameters
from elastocav.storage import (
    PARAMETER_UNITS,
    dumps_json,
    read_parameters,
    to_json_compatible,
    write_hdf5_atomic,
    write_parameters,
)

__all__ = [
    "SCHEMA_VERSION",
    "SUMMARY_UNITS",
    "Diagnostics",
    "Record",
    "Result",
    "ResultFileError",
    "check_layout",
    "load",
    "result_class",
    "values_equal",
]

#: Version of the HDF5 layout described in the module docstring; bump it when the layout changes.
SCHEMA_VERSION = 1

#: Root attributes of the layout itself (not fields of a result).
_RESERVED = frozenset(
    {"kind", "version", "schema_version", "units", "json_encoded", "parameters_json"}
)

_REGISTRY: dict[str, type[Result]] = {}

#: The ``--json`` / :meth:`Result.summary` vocabulary: the same key means the same quantity in
#: every model's summary (agreed with the CLI, issue 9 item 7), with its unit.
SUMMARY_UNITS: dict[str, str] = {
    "n": "1/um^3",  # density of cavitated droplets
    "R_mean": "um",  # mean radius of the cavitated droplets at the end
    "R_std": "um",  # their standard deviation (3D)
    "L": "um",  # cell radius (3/(4 pi n))^(1/3)
    "t_cav": "s",  # first cavitation
    "t_bar": "s",  # the theory's evaluation time, Eq. [bar_t]
    "t_final": "s",  # end of the run / quench
    "cavitated": "1",
    "droplets": "1",
    "nucleated": "1",
    "n_error": "1",  # relative error estimate of n
    "balance_error": "1",
    "conservation_error": "1",
    "steps": "1",
    "wall_time": "s",
    "seed": "1",
}


class ResultFileError(ValueError):
    """A file that is not an elastocav result of the current layout (names file, found, expected)."""


# ------------------------------------------------------------------------------------- equality
def values_equal(a: object, b: object) -> bool:
    """Equality for result fields: arrays element-wise (same shape, NaN == NaN), recursively.

    Mappings, lists/tuples and dataclass instances are compared entry by entry with the same rule;
    a float NaN equals a float NaN; everything else with ``==``.
    """
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape:
            return False
        try:
            return bool(np.array_equal(a, b, equal_nan=True))
        except TypeError:  # non-numeric arrays have no NaN
            return bool(np.array_equal(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(values_equal(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(values_equal(x, y) for x, y in zip(a, b, strict=True))
    if dataclasses.is_dataclass(a) and not isinstance(a, type) and type(a) is type(b):
        return all(
            values_equal(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a)
        )
    return bool(a == b)


# ---------------------------------------------------------------------------------- attributes
_INT64 = np.iinfo(np.int64)


def _native(value: object) -> bool:
    """Whether HDF5 stores ``value`` as an attribute that reads back equal (else: JSON text)."""
    if isinstance(value, (bool, np.bool_, str, float, np.floating)):
        return True
    if isinstance(value, (int, np.integer)):
        return _INT64.min <= int(value) <= _INT64.max  # e.g. a 128-bit seed entropy is not
    return False


def _write_attrs(obj, values: Mapping[str, object], units: Mapping[str, str]) -> None:
    """Scalars of ``values`` as attributes of ``obj`` with the ``units`` map of those that have one."""
    encoded = []
    for key, value in values.items():
        if _native(value):
            obj.attrs[key] = value
        else:
            obj.attrs[key] = dumps_json(value)
            encoded.append(key)
    obj.attrs["json_encoded"] = dumps_json(encoded)
    obj.attrs["units"] = dumps_json({k: units[k] for k in values if k in units})


def _read_attrs(obj) -> dict[str, object]:
    """Inverse of :func:`_write_attrs` (reserved attributes left out)."""
    encoded = set(json.loads(obj.attrs.get("json_encoded", "[]")))
    out: dict[str, object] = {}
    for key, value in obj.attrs.items():
        if key in _RESERVED:
            continue
        if key in encoded:
            out[key] = json.loads(value)
        else:
            out[key] = value.item() if isinstance(value, np.generic) else value
    return out


# --------------------------------------------------------------------------------- diagnostics
class Diagnostics(Mapping):
    """Base of the typed diagnostics of a model: a frozen dataclass, readable as a mapping.

    Subclasses are ``@dataclass(frozen=True, eq=False)`` and list the unit of every numeric field in
    ``UNITS``. ``diag.steps`` is the typed access; ``diag["steps"]``, ``dict(diag)`` and
    ``diag.get("seed")`` read the same values (for code that treated diagnostics as a dict).
    """

    UNITS: ClassVar[Mapping[str, str]] = {}

    def __getitem__(self, key: str) -> Any:
        if key not in self._names():
            raise KeyError(
                f"{key!r}: not a field of {type(self).__name__}; fields: {self._names()}"
            )
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __len__(self) -> int:
        return len(self._names())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Mapping):
            return values_equal(dict(self), dict(other))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def _names(self) -> list[str]:
        return [f.name for f in dataclasses.fields(self)]  # type: ignore[arg-type]

    def to_dict(self) -> dict[str, object]:
        """The fields as a plain dict."""
        return dict(self)

    def replace(self, **changes: object) -> Diagnostics:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]

    @classmethod
    def from_dict(cls, data: Mapping[str, object]) -> Diagnostics:
        """Build from a mapping; unknown keys raise ``ValueError`` naming them and the fields."""
        if isinstance(data, cls):
            return data
        names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise ValueError(f"unknown {cls.__name__} key(s) {unknown}; fields: {names}")
        return cls(**data)


# -------------------------------------------------------------------------------------- result
@dataclasses.dataclass
class Record:
    """A result taken apart for storage: what goes where in the file."""

    params: Parameters | None
    version: str
    scalars: dict[str, object]
    arrays: dict[str, np.ndarray]
    groups: dict[str, dict[str, object]]
    diagnostics: Diagnostics | None


class Result:
    """Base of every result class (a dataclass with ``eq=False``, so that this equality holds).

    Class attributes a subclass sets:

    * ``kind``: its dotted public name, e.g. ``"elastocav.reduced.CellResult"``; registers the
      class with :func:`load` (the module part is imported by :func:`load` if needed).
    * ``model``: ``"theory"``, ``"reduced"`` or ``"3d"`` (the ``model`` key of :meth:`summary`).
    * ``UNITS``: unit of every array field and numeric scalar field (``"1"``: dimensionless), and
      ``"field.key"`` for the entries of a mapping or dataclass field (stored as a group).
    * ``diagnostics_type``: its :class:`Diagnostics` subclass (None if it has none); either the
      type of a field ``diagnostics``, or (flat diagnostics) the names of its fields are scalar
      fields of the result, stored together in the group ``diagnostics``.

    Subclasses whose fields are not plain scalars, arrays, mappings, ``params`` and ``diagnostics``
    override :meth:`_to_record` / :meth:`_from_record`.
    """

    kind: ClassVar[str] = ""
    model: ClassVar[str] = ""
    UNITS: ClassVar[Mapping[str, str]] = {}
    diagnostics_type: ClassVar[type[Diagnostics] | None] = None

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        kind = cls.__dict__.get("kind")
        if kind:
            if kind in _REGISTRY and _REGISTRY[kind].__qualname__ != cls.__qualname__:
                raise TypeError(f"result kind {kind!r} registered twice")
            _REGISTRY[kind] = cls

    # ---------------------------------------------------------------------------- equality
    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(
            values_equal(getattr(self, f.name), getattr(other, f.name))
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
        )

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------------------- JSON
    def summary(self) -> dict[str, object]:
        """Standard-JSON summary for ``--json`` output in the common vocabulary (:data:`SUMMARY_UNITS`).

        Keys: ``model``, ``law`` (the pressure law), ``version``, the quantities of
        :meth:`_summary_quantities` (``n``, ``R_mean`` and the model's extras), ``units`` (unit of
        every quantity key present; ``units["parameters"]``: unit of every parameter) and
        ``parameters``. :meth:`to_json_dict` has everything.
        """
        params: Parameters | None = getattr(self, "params", None)
        out: dict[str, object] = {
            "model": self.model,
            "law": None if params is None else params.to_dict()["pressure_law"],
            "version": self._version(),
            **self._summary_quantities(),
        }
        known = {**self._units(), **SUMMARY_UNITS}
        units: dict[str, object] = {k: known[k] for k in out if k in known}
        if params is not None:
            data = params.to_dict()
            units["parameters"] = {k: u for k, u in PARAMETER_UNITS.items() if k in data}
            out["parameters"] = data
        out["units"] = units
        return to_json_compatible(out)

    def _summary_quantities(self) -> dict[str, object]:
        """``n``, ``R_mean`` and the model's extras (keys of :data:`SUMMARY_UNITS` where they fit)."""
        raise NotImplementedError(f"{type(self).__name__} has no summary")

    def to_json_dict(self) -> dict[str, object]:
        """Everything as standards-compliant JSON data: fields, ``parameters``, ``units``, ``kind``."""
        record = self._to_record()
        out: dict[str, object] = {"kind": self.kind, "version": record.version}
        out.update(record.scalars)
        out.update(record.groups)
        out.update(record.arrays)
        if record.diagnostics is not None:
            out["diagnostics"] = record.diagnostics.to_dict()
        if record.params is not None:
            out["parameters"] = record.params.to_dict()
        out["units"] = self._units_of(out)
        return to_json_compatible(out)

    def _units_of(self, values: Mapping[str, object]) -> dict[str, str]:
        """Units of the quantities among ``values`` (``diagnostics.<field>`` for the diagnostics)."""
        units = {k: u for k, u in self._units().items() if k.split(".")[0] in values}
        if "diagnostics" in values and self.diagnostics_type is not None:
            units.update({f"diagnostics.{k}": u for k, u in self.diagnostics_type.UNITS.items()})
        return units

    # ---------------------------------------------------------------------------- storage
    def _units(self) -> Mapping[str, str]:
        """Units of the fields (``UNITS``; a subclass whose units depend on the data overrides)."""
        return self.UNITS

    def _version(self) -> str:
        version = getattr(self, "version", None)
        if version is None:
            version = getattr(getattr(self, "diagnostics", None), "version", None)
        return str(version) if version is not None else elastocav.__version__

    def _to_record(self) -> Record:
        """Sort the dataclass fields by type into the parts of the file."""
        record = Record(None, self._version(), {}, {}, {}, None)
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if f.name == "params":
                record.params = value
            elif f.name == "version":
                continue
            elif isinstance(value, Diagnostics):
                record.diagnostics = value
            elif isinstance(value, np.ndarray):
                record.arrays[f.name] = value
            elif value is None or isinstance(value, (str, bool, int, float, np.generic)):
                record.scalars[f.name] = value
            elif isinstance(value, Mapping):
                record.groups[f.name] = dict(value)
            elif dataclasses.is_dataclass(value) and not isinstance(value, type):
                # e.g. the 3D solver's Box: a group of its fields (_from_record rebuilds the type)
                record.groups[f.name] = {
                    g.name: getattr(value, g.name) for g in dataclasses.fields(value)
                }
            else:
                raise TypeError(
                    f"{type(self).__name__}.{f.name}: {type(value).__name__} has no storage rule; "
                    "override _to_record/_from_record"
                )
        if record.diagnostics is None and self.diagnostics_type is not None:
            # flat diagnostics: fields of the result itself, gathered into the typed group
            names = [f.name for f in dataclasses.fields(self.diagnostics_type)]
            record.diagnostics = self.diagnostics_type(**{k: record.scalars.pop(k) for k in names})
        return record

    @classmethod
    def _from_record(cls, record: Record) -> Result:
        """Inverse of :meth:`_to_record`."""
        names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        # groups that are no field (a checkpoint's solver state) are extras for other readers
        groups = {k: v for k, v in record.groups.items() if k in names}
        kwargs: dict[str, object] = {**record.scalars, **record.arrays, **groups}
        if "params" in names:
            kwargs["params"] = record.params
        if "version" in names:
            kwargs["version"] = record.version
        if record.diagnostics is not None:
            if "diagnostics" in names:
                kwargs["diagnostics"] = record.diagnostics
            else:  # flat diagnostics (see _to_record)
                kwargs.update(record.diagnostics.to_dict())
        return cls(**kwargs)

    def write(self, h5) -> None:
        """Write into an open HDF5 file or group in the layout of the module docstring."""
        record = self._to_record()
        units = self._units()
        missing = sorted(set(record.arrays) - set(units))
        if missing:  # a programming error: every dataset carries its unit
            raise TypeError(f"{type(self).__name__}.UNITS lacks the unit of arrays {missing}")
        h5.attrs["kind"] = self.kind
        h5.attrs["version"] = record.version
        h5.attrs["schema_version"] = SCHEMA_VERSION
        _write_attrs(h5, record.scalars, units)
        if record.params is not None:
            write_parameters(h5, record.params)
        for name, array in record.arrays.items():
            h5.create_dataset(name, data=np.asarray(array)).attrs["units"] = units[name]
        if record.diagnostics is not None:
            group = h5.create_group("diagnostics")
            _write_attrs(group, record.diagnostics.to_dict(), record.diagnostics.UNITS)
        for name, mapping in record.groups.items():
            prefix = f"{name}."  # the units of a group's entries are listed as "group.entry"
            group_units = {k[len(prefix) :]: u for k, u in units.items() if k.startswith(prefix)}
            _write_attrs(h5.create_group(name), mapping, group_units)

    @classmethod
    def read(cls, h5) -> Result:
        """Read from an open HDF5 file (inverse of :meth:`write`); checks layout and kind."""
        found = check_layout(h5, getattr(h5, "filename", "<HDF5 object>"))
        if found != cls.kind:
            raise ResultFileError(
                f"{h5.filename}: holds a {found!r} result; expected kind {cls.kind!r} "
                f"(elastocav.load reads any kind)"
            )
        groups, arrays = {}, {}
        for name, item in h5.items():
            if hasattr(item, "shape"):
                arrays[name] = np.array(item)
            elif name not in ("parameters", "diagnostics"):
                groups[name] = _read_attrs(item)
        diagnostics = None
        if "diagnostics" in h5 and cls.diagnostics_type is not None:
            diagnostics = cls.diagnostics_type.from_dict(_read_attrs(h5["diagnostics"]))
        record = Record(
            params=read_parameters(h5) if "parameters_json" in h5.attrs else None,
            version=str(h5.attrs["version"]),
            scalars=_read_attrs(h5),
            arrays=arrays,
            groups=groups,
            diagnostics=diagnostics,
        )
        return cls._from_record(record)

    def save(self, path: str | os.PathLike) -> Path:
        """Write to HDF5 at ``path`` atomically (temporary file in the same folder, then rename)."""
        return write_hdf5_atomic(path, self.write)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Result:
        """Read a file written by :meth:`save` (of this kind); gives back an equal object."""
        import h5py  # lazily, as in elastocav.storage: importing the package stays fast

        with h5py.File(path, "r") as h5:
            return cls.read(h5)


# -------------------------------------------------------------------------------------- loader
def _describe_old_layout(attrs) -> str:
    """What a file without ``schema_version`` looks like (the layouts before schema version 1)."""
    keys = sorted(attrs.keys())
    if "summary" in attrs:
        return "an `elastocav run` file of the old layout (results in a JSON attribute 'summary')"
    if "kind" in attrs and "version" in attrs:
        return (
            f"an old-layout file of kind {attrs['kind']!r} version {attrs['version']!r} "
            "(no schema version)"
        )
    if "diagnostics" in attrs and "config" in attrs:
        return "an old-layout 3D simulate file (version inside the JSON attribute 'diagnostics')"
    return f"no attribute 'schema_version' (root attributes: {keys})"


def check_layout(h5, path: str | os.PathLike) -> str:
    """The ``kind`` of an open result file; :class:`ResultFileError` unless it has this layout."""
    expected = f"an elastocav result file with attribute schema_version = {SCHEMA_VERSION}"
    found = h5.attrs.get("schema_version")
    if found is None:
        raise ResultFileError(
            f"{os.fspath(path)}: {_describe_old_layout(h5.attrs)}; expected {expected} "
            f"(elastocav {elastocav.__version__}). Re-run the command that produced it."
        )
    if int(found) != SCHEMA_VERSION:
        raise ResultFileError(
            f"{os.fspath(path)}: schema_version = {int(found)}; expected {expected} "
            f"(elastocav {elastocav.__version__} reads only that)"
        )
    kind = h5.attrs.get("kind")
    if not isinstance(kind, str) or not kind:
        raise ResultFileError(f"{os.fspath(path)}: no attribute 'kind'; expected {expected}")
    return kind


def result_class(kind: str, path: str | os.PathLike = "<file>") -> type[Result]:
    """The class registered for ``kind``.

    A class registers when its module is imported; the module part of ``kind`` is imported here if
    needed. This is data-driven dispatch (like a plugin registry), not an import that dodges a
    cycle: the ground never imports a model statically, and only names in the ``elastocav``
    namespace are imported, so a file cannot make the loader import arbitrary code.
    """
    if kind not in _REGISTRY and kind.startswith("elastocav."):
        module = kind.rpartition(".")[0]
        try:
            importlib.import_module(module)
        except ImportError:
            pass  # reported below with the known kinds
    if kind not in _REGISTRY:
        raise ResultFileError(
            f"{os.fspath(path)}: unknown result kind {kind!r}; expected one of {sorted(_REGISTRY)}"
        )
    return _REGISTRY[kind]


def load(path: str | os.PathLike) -> Result:
    """Read any elastocav result file: returns the object of the kind it holds, equal to the saved one.

    Accepts the files written by ``save`` of every :class:`Result` (``elastocav run``, ``elastocav
    reduced``, ``elastocav simulate`` and 3D checkpoints, ``DensityPrediction.save``,
    ``GenerationsResult.save``).

    Raises:
        FileNotFoundError: if ``path`` does not exist.
        ResultFileError: for files of an older layout (no ``schema_version``), another schema
            version or an unknown kind; the message names the file, what it found and what is
            expected.
    """
    import h5py  # lazily, as in elastocav.storage: importing the package stays fast

    if not os.path.exists(path):
        raise FileNotFoundError(f"parameter path={os.fspath(path)!r}: no such file")
    try:
        h5 = h5py.File(path, "r")
    except OSError as err:
        raise ResultFileError(
            f"{os.fspath(path)}: not an HDF5 file ({err}); expected an elastocav result file"
        ) from err
    with h5:
        kind = check_layout(h5, path)
        return result_class(kind, path).read(h5)
