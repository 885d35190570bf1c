"""Pages of the documentation generated from the code, so that the two cannot drift.

``write_all(folder)`` writes

* ``scene_keys.md`` -- every key of a scene file with its unit, default and meaning, from
  :func:`elastocav.app.scene.scene_schema` (the tables the scene parser checks keys against);
* ``parameters.md`` -- every field of :class:`elastocav.parameters.Parameters` with its default and
  its attribute docstring (which holds the unit), read from the source as Sphinx's autodoc does.

docs/conf.py calls it on every build.
"""

from __future__ import annotations

import dataclasses
import enum
import re
from pathlib import Path

from sphinx.pycode import ModuleAnalyzer

from elastocav.app.scene import scene_schema
from elastocav.parameters import Parameters

_ROLE = re.compile(r":(\w+):`([^`]+)`")


def _cell(text: str) -> str:
    """One markdown table cell: no newlines, no bare pipes, reST roles as MyST roles."""
    text = _ROLE.sub(r"{\1}`\2`", " ".join(str(text).split()))
    return text.replace("|", "\\|")


def _field_docs() -> dict[str, str]:
    docs = ModuleAnalyzer.for_module("elastocav.parameters").find_attr_docs()
    return {name: " ".join(lines) for (cls, name), lines in docs.items() if cls == "Parameters"}


def _default(value) -> str:
    if isinstance(value, enum.Enum):
        value = value.value
    if isinstance(value, float):
        return f"{value:.6g}"
    return repr(value) if isinstance(value, tuple) else str(value)


def parameters_table() -> str:
    """Markdown table of the Parameters fields: name, default, meaning and unit."""
    docs = _field_docs()
    rows = ["| field | default | meaning and unit |", "|---|---|---|"]
    for f in dataclasses.fields(Parameters):
        text = docs.get(f.name)
        if not text:
            raise RuntimeError(f"Parameters.{f.name} has no attribute docstring (its unit)")
        rows.append(f"| `{f.name}` | {_cell(_default(f.default))} | {_cell(text)} |")
    return "\n".join(rows) + "\n"


def scene_table() -> str:
    """Markdown table of every scene key: key, unit, default, meaning."""
    docs = _field_docs()
    rows = ["| key | unit of a bare number | default | meaning |", "|---|---|---|---|"]
    for key in scene_schema():
        text = key.description if key.field is None else f"{docs[key.field]}"
        rows.append(
            f"| `{key.key}` | {_cell(key.unit) or '–'} | {_cell(key.default)} | {_cell(text)} |"
        )
    return "\n".join(rows) + "\n"


def write_all(folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in (("scene_keys.md", scene_table()), ("parameters.md", parameters_table())):
        path = folder / name
        if not path.exists() or path.read_text() != text:  # unchanged files keep Sphinx's cache
            path.write_text(text)


if __name__ == "__main__":  # pragma: no cover
    write_all(Path(__file__).resolve().parent / "_generated")
