"""What a referee checks on a figure, read from the matplotlib objects (no image comparison).

:func:`lint` returns one line per problem found in a drawn figure:

* every axis with tick labels has a label, and the label carries a unit in ``[...]`` unless it names a
  dimensionless quantity (:data:`DIMENSIONLESS`);
* no text holds raw TeX (``^{``, ``_{``, ``\\`` or an odd number of ``$`` outside math), an
  underscore inside a word (``R_cav``: write ``$R_\\mathrm{cav}$``) or an internal equation label
  (``Eq. [``, ``Eq. S``);
* legends, annotations and insets do not cover plotted data (lines, error bars, markers, bars),
  nor do legends and annotations cover insets, in display coordinates;
* tick labels of one axis do not collide, and axis titles, labels and offset texts do not collide
  (within one axes, and titles and labels across axes);
* no text is cut off at the figure's edge;
* a log axis spans more than a factor 1.5 (else its ticks read 6.9995e-6: a constant belongs on
  a linear axis).
"""

from __future__ import annotations

import itertools
import re

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PathCollection
from matplotlib.patches import Rectangle
from matplotlib.text import Text

__all__ = ["DIMENSIONLESS", "lint", "text_problems"]

#: Words that name a dimensionless quantity (its axis label needs no unit).
DIMENSIONLESS = (
    "count",
    "pair correlation",
    "polydispersity",
    "scaled",
    "p / e",
    "ratio",
    "relative",
    "number of",
    "/⟨",
    r"/\langle",
)

_MATH = re.compile(r"\$[^$]*\$")
_WORD_UNDERSCORE = re.compile(r"\S_\S")
_INTERNAL = ("Eq. [", "Eq. S", "Eq.S")


def text_problems(text: str) -> list[str]:
    """Raw TeX, underscores in words and internal labels in one string (math in $...$ allowed)."""
    problems = []
    if text.count("$") % 2:
        problems.append(f"unbalanced $ in {text!r}")
    plain = _MATH.sub("", text)
    for fragment in ("^{", "_{", "\\"):
        if fragment in plain:
            problems.append(f"raw TeX {fragment!r} outside $...$ in {text!r}")
    if _WORD_UNDERSCORE.search(plain):
        problems.append(f"underscore in a word (write math) in {text!r}")
    for label in _INTERNAL:
        if label in text:
            problems.append(f"internal equation label {label!r} in {text!r}")
    return problems


def _drawn_tick_labels(axis) -> list[Text]:
    """Tick labels matplotlib draws: visible, non-empty, at a tick inside the view interval."""
    lo, hi = sorted(axis.get_view_interval())
    tol = 1e-9 * max(abs(lo), abs(hi), 1e-300)
    out = []
    for tick in axis.get_major_ticks() + axis.get_minor_ticks():
        if not tick.get_visible() or not lo - tol <= tick.get_loc() <= hi + tol:
            continue
        out += [t for t in (tick.label1, tick.label2) if t.get_visible() and t.get_text().strip()]
    return out


def _visible_texts(fig) -> list[Text]:
    """Texts that are drawn (tick labels outside the view are not)."""
    ticks, drawn = set(), []
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            ticks |= {
                id(t)
                for tick in axis.get_major_ticks() + axis.get_minor_ticks()
                for t in (tick.label1, tick.label2)
            }
            drawn += _drawn_tick_labels(axis)
    others = [
        t
        for t in fig.findobj(Text)
        if id(t) not in ticks and t.get_visible() and t.get_text().strip()
    ]
    return others + drawn


def _has_tick_labels(axis) -> bool:
    return bool(_drawn_tick_labels(axis))


def _label_problems(ax: Axes, where: str) -> list[str]:
    problems = []
    for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
        if not axis.get_visible() or not _has_tick_labels(axis):
            continue
        label = axis.get_label_text().strip()
        if not label:
            problems.append(f"{where}: {name} axis has tick labels but no label")
            continue
        unit = re.search(r"\[[^\]]+\]", label)
        if not unit and not any(w in label.lower() for w in DIMENSIONLESS):
            problems.append(f"{where}: {name} label {label!r} has no unit [...]")
    return problems


def _data_points(ax: Axes) -> np.ndarray:
    """Display coordinates of everything plotted in ``ax`` (line segments densified)."""
    chunks = []
    for line in ax.lines:
        if not line.get_visible():
            continue
        reference = line.get_transform() is not ax.transData and line.get_label().startswith("_")
        if reference:  # an unlabelled axhline/axvline is a guide, not data
            continue
        xy = line.get_transform().transform(np.asarray(line.get_xydata(), float))
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if len(xy) == 0:
            continue
        if line.get_linestyle() not in ("None", "none", "", " ") and len(xy) > 1:
            t = np.linspace(0.0, 1.0, 12)[:, None, None]
            xy = (xy[:-1] * (1 - t) + xy[1:] * t).reshape(-1, 2)
        chunks.append(xy)
    for coll in ax.collections:
        if not coll.get_visible():
            continue
        if isinstance(coll, LineCollection):
            for seg in coll.get_segments():
                seg = coll.get_transform().transform(np.asarray(seg, float))
                if len(seg) > 1:
                    t = np.linspace(0.0, 1.0, 12)[:, None, None]
                    chunks.append((seg[:-1] * (1 - t) + seg[1:] * t).reshape(-1, 2))
        elif isinstance(coll, PathCollection):
            offsets = np.asarray(coll.get_offsets(), float)
            if offsets.size:
                chunks.append(coll.get_offset_transform().transform(offsets))
    for patch in ax.patches:
        if isinstance(patch, Rectangle) and patch.get_visible():
            box = patch.get_window_extent()
            xs = np.linspace(box.x0, box.x1, 6)
            ys = np.linspace(box.y0, box.y1, 6)
            chunks.append(np.array([(x, y) for x in xs for y in ys]))
    if not chunks:
        return np.zeros((0, 2))
    xy = np.concatenate(chunks)
    box = ax.get_window_extent()
    inside = (
        (xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1)
    )
    return xy[inside]


def _covers(box, points: np.ndarray, margin: float = 1.0) -> int:
    if len(points) == 0:
        return 0
    return int(
        np.sum(
            (points[:, 0] > box.x0 + margin)
            & (points[:, 0] < box.x1 - margin)
            & (points[:, 1] > box.y0 + margin)
            & (points[:, 1] < box.y1 - margin)
        )
    )


def _overlap(a, b, margin: float = 0.5) -> bool:
    return (
        a.x0 + margin < b.x1 - margin
        and b.x0 + margin < a.x1 - margin
        and a.y0 + margin < b.y1 - margin
        and b.y0 + margin < a.y1 - margin
    )


def _cover_problems(ax: Axes, where: str, renderer) -> list[str]:
    problems = []
    points = _data_points(ax)
    insets = [c for c in ax.child_axes if c.get_visible()]
    covering = []
    legend = ax.get_legend()
    if legend is not None and legend.get_visible():
        covering.append(("legend", legend.get_window_extent(renderer)))
    for text in ax.texts:
        if text.get_visible() and text.get_text().strip():
            covering.append((f"text {text.get_text()!r}", text.get_window_extent(renderer)))
    for k, inset in enumerate(insets):
        n = _covers(inset.get_tightbbox(renderer), points)
        if n:
            problems.append(f"{where}: inset {k} covers {n} plotted data points")
    for name, box in covering:
        n = _covers(box, points)
        if n:
            problems.append(f"{where}: {name} covers {n} plotted data points")
        for inset in insets:
            if _overlap(box, inset.get_tightbbox(renderer)):
                problems.append(f"{where}: {name} overlaps an inset")
    return problems


def _collision_problems(ax: Axes, where: str, renderer) -> list[str]:
    problems = []
    for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
        boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in _drawn_tick_labels(axis)]
        for (ta, a), (tb, b) in itertools.combinations(boxes, 2):
            if _overlap(a, b):
                problems.append(f"{where}: {name} tick labels {ta!r} and {tb!r} collide")
    named = [
        ("title", ax.title),
        ("left title", ax._left_title),
        ("right title", ax._right_title),
        ("x label", ax.xaxis.label),
        ("y label", ax.yaxis.label),
        ("x offset text", ax.xaxis.get_offset_text()),
        ("y offset text", ax.yaxis.get_offset_text()),
    ]
    boxes = [
        (n, t.get_window_extent(renderer))
        for n, t in named
        if t.get_visible() and t.get_text().strip()
    ]
    for (na, a), (nb, b) in itertools.combinations(boxes, 2):
        if _overlap(a, b):
            problems.append(f"{where}: {na} and {nb} collide")
    return problems


def _figure_collisions(fig, name: str, renderer) -> list[str]:
    """Titles and axis labels of different axes (and the figure's title) must not collide."""
    texts = [("figure title", fig._suptitle)] if fig._suptitle is not None else []
    for k, ax in enumerate(fig.axes):
        if ax.get_visible():
            texts += [
                (f"axes {k} {n}", t)
                for n, t in (
                    ("title", ax.title),
                    ("x label", ax.xaxis.label),
                    ("y label", ax.yaxis.label),
                )
            ]
    boxes = [
        (n, id(t.axes) if t.axes is not None else None, t.get_window_extent(renderer))
        for n, t in texts
        if t.get_visible() and t.get_text().strip()
    ]
    problems = []
    for (na, aa, a), (nb, ab, b) in itertools.combinations(boxes, 2):
        if aa != ab and _overlap(a, b):
            problems.append(f"{name}: {na} and {nb} collide")
    return problems


def _log_problems(ax: Axes, where: str) -> list[str]:
    problems = []
    for name, axis, lim in (("x", ax.xaxis, ax.get_xlim()), ("y", ax.yaxis, ax.get_ylim())):
        if axis.get_scale() == "log" and _has_tick_labels(axis):
            lo, hi = sorted(lim)
            if lo > 0 and hi / lo < 1.5:
                problems.append(f"{where}: log {name} axis spans only x{hi / lo:.3g}")
    return problems


def lint(fig, name: str = "figure") -> list[str]:
    """Every problem :mod:`this module <tests.paper_figures.figure_lint>` looks for in ``fig``."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    problems = []
    page = fig.bbox
    for text in _visible_texts(fig):
        problems.extend(f"{name}: {p}" for p in text_problems(text.get_text()))
        box = text.get_window_extent(renderer)
        if (
            box.x0 < page.x0 - 1
            or box.x1 > page.x1 + 1
            or box.y0 < page.y0 - 1
            or box.y1 > page.y1 + 1
        ):
            problems.append(f"{name}: text {text.get_text()!r} is cut off at the figure edge")
    problems += _figure_collisions(fig, name, renderer)
    for k, ax in enumerate(fig.axes):
        if not ax.get_visible():
            continue
        title = ax.get_title() or ax.get_title("left") or f"axes {k}"
        where = f"{name} [{title}]"
        problems += _label_problems(ax, where)
        problems += _cover_problems(ax, where, renderer)
        problems += _collision_problems(ax, where, renderer)
        problems += _log_problems(ax, where)
    return problems
