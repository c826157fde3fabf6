"""Figure helpers shared by the CPM figures and the verification studies: reference-slope lines on
convergence plots, log axes whose tick labels do not collide, series styles that keep coincident
curves visible, and the test that a figure has labelled axes. Matplotlib with the Agg backend."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.axis import Axis  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogFormatterSciNotation, LogLocator, NullFormatter, NullLocator  # noqa: E402

#: Markers, dash patterns and z-orders of the series of one plot, in order: every series differs from
#: the others in all three, so a curve lying on another still shows (open markers over filled ones).
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
LINESTYLES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1)), (0, (3, 1, 1, 1, 1, 1)), (0, (1, 1)), (0, (8, 2)))
#: Dash patterns of the reference-slope lines, by order (grey, behind the data).
ORDER_STYLES = ((0, (2, 2)), (0, (6, 2)), (0, (6, 2, 1, 2)), (0, (1, 1)))
#: Largest relative difference at every point for which two series are drawn as coinciding.
COINCIDE_RTOL = 0.05


def series_style(k: int) -> dict[str, object]:
    """Matplotlib keywords of the ``k``-th series: colour, marker, dash pattern, a marker that shrinks
    and opens with ``k`` and a z-order that grows with it, so later series stay visible on earlier ones."""
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    return {"color": colours[k % len(colours)], "marker": MARKERS[k % len(MARKERS)],
            "ls": LINESTYLES[k % len(LINESTYLES)], "ms": max(7.0 - 1.2 * k, 3.0),
            "mfc": "none" if k % 2 else None, "zorder": 2.0 + 0.1 * k, "lw": 1.4}


def _same_x(x: np.ndarray | Mapping[str, np.ndarray] | None, a: str, b: str) -> bool:
    if not isinstance(x, Mapping):
        return True
    xa, xb = np.asarray(x[a], dtype=float), np.asarray(x[b], dtype=float)
    return xa.shape == xb.shape and bool(np.allclose(xa, xb))


def coincidences(series: Mapping[str, np.ndarray], rtol: float = COINCIDE_RTOL,
                 x: np.ndarray | Mapping[str, np.ndarray] | None = None, *, log: bool = True) -> dict[str, str]:
    """``{label: earlier label}`` for every series that lies on an earlier one at every point, at the
    same abscissae (``x`` shared, or per label): within ``rtol`` of it (relative) on a log axis, within
    ``rtol / 5`` of the range of all the series (or of their largest magnitude, if that is greater) on a
    linear one (``log=False``); curves a reader would take for one."""
    out: dict[str, str] = {}
    items = [(label, np.asarray(values, dtype=float)) for label, values in series.items()]
    finite = np.concatenate([v[np.isfinite(v)] for _, v in items]) if items else np.zeros(0)
    spread = float(max(finite.max() - finite.min(), np.abs(finite).max())) if finite.size else 0.0
    for k, (label, a) in enumerate(items):
        for other, b in items[:k]:
            if a.shape != b.shape or not a.size or not _same_x(x, label, other):
                continue
            if not (np.isfinite(a).all() and np.isfinite(b).all()):
                continue
            tolerance = rtol * np.abs(b) if log else np.full(b.shape, 0.2 * rtol * spread)
            if np.all(np.abs(a - b) <= tolerance):
                out[label] = other
                break
    return out


def legend_labels(series: Mapping[str, np.ndarray], rtol: float = COINCIDE_RTOL,
                  x: np.ndarray | Mapping[str, np.ndarray] | None = None, *, log: bool = True) -> dict[str, str]:
    """Legend text of each series: its label, with "(coincides with X)" when :func:`coincidences` finds it on X."""
    same = coincidences(series, rtol, x, log=log)
    return {label: f"{label} (coincides with {same[label]})" if label in same else label for label in series}


def plot_series(ax: Axes, x: np.ndarray | Mapping[str, np.ndarray], series: Mapping[str, np.ndarray], *,
                log: bool = True, **keywords: object) -> dict[str, Line2D]:
    """One line per series in the styles of :func:`series_style` (``keywords`` override them), coincident
    series (:func:`coincidences` on a log or a linear y axis) named in the legend; ``x`` is shared or
    given per label."""
    names = legend_labels(series, x=x, log=log)
    lines = {}
    for k, (label, values) in enumerate(series.items()):
        xs = x[label] if isinstance(x, Mapping) else x
        lines[label] = ax.plot(xs, values, label=names[label], **{**series_style(k), **keywords})[0]
    return lines


def finest_point(x: np.ndarray, y: np.ndarray, *, refine: str = "size") -> tuple[float, float, float] | None:
    """``(x, y, x_coarse)`` of the finest finite, positive point, the largest size (``refine="size"``)
    or the smallest spacing (``refine="spacing"``), with the coarsest such abscissa; None without any."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    good = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if not good.any():
        return None
    fine = np.argmax(x[good]) if refine == "size" else np.argmin(x[good])
    k = np.flatnonzero(good)[fine]
    coarse = x[good].min() if refine == "size" else x[good].max()
    return float(x[k]), float(y[k]), float(coarse)


def order_label(order: float) -> str:
    """``"order p"``, the legend text of a reference slope."""
    return f"order {order:g}"


def add_order_lines(ax: Axes, anchors: Mapping[float, tuple[float, float, float]], *,
                    refine: str = "size") -> list[Line2D]:
    """Reference slopes on a log-log convergence plot: for each theoretical order ``p`` a grey line
    through its anchor ``(x_f, y_f, x_c)``, the finest measured point of a series checked for that
    order and the coarsest abscissa of that series, with ``y = y_f (x / x_f)^(-p)`` against a size
    (error ~ N^-p) or ``y_f (x / x_f)^p`` against a spacing (``refine="spacing"``, error ~ h^p), drawn
    from ``x_c`` to ``x_f`` behind the data and labelled "order p" in the legend. Returns the lines."""
    if refine not in ("size", "spacing"):
        raise ValueError(f"refine must be 'size' or 'spacing', got {refine!r}")
    sign = -1.0 if refine == "size" else 1.0
    lines = []
    for k, (order, (x_f, y_f, x_c)) in enumerate(sorted(anchors.items())):
        xs = np.geomspace(min(x_f, x_c), max(x_f, x_c), 32)
        ys = y_f * (xs / x_f) ** (sign * order)
        lines.append(ax.plot(xs, ys, color="0.45", lw=1.0, ls=ORDER_STYLES[k % len(ORDER_STYLES)], zorder=1.0,
                             label=order_label(order))[0])
    return lines


def order_anchors(x: np.ndarray | Mapping[str, np.ndarray], series: Mapping[str, np.ndarray],
                  orders: Mapping[float, Sequence[str]], *, refine: str = "size",
                  floor: float = 0.0) -> dict[float, tuple[float, float, float]]:
    """For each order, :func:`finest_point` of the first listed series that has one above ``floor``
    (``floor`` drops series at round-off, whose order means nothing). ``x`` is shared or per label."""
    anchors = {}
    for order, labels in orders.items():
        for label in labels:
            if label not in series:
                continue
            xs = x[label] if isinstance(x, Mapping) else x
            values = np.asarray(series[label], dtype=float)
            point = finest_point(xs, np.where(values > floor, values, np.nan), refine=refine)
            if point is not None:
                anchors[order] = point
                break
    return anchors


def _plain(value: float, _position: int = 0) -> str:
    return f"{value:g}"


def tidy_log_axis(axis: Axis, base: float = 10.0) -> None:
    """Major ticks a reader can tell apart on a log axis: plain numbers at 1, 2, 5 x 10^k where the
    axis spans under two decades (the default labels every minor tick there, and they collide),
    powers of ``base`` in scientific notation elsewhere; minor ticks never labelled. Call after the
    data are plotted (it reads the view limits)."""
    lo, hi = sorted(axis.get_view_interval())
    decades = math.log10(hi / lo) if lo > 0 and hi > 0 else math.inf
    if base != 10.0:
        axis.set_major_locator(LogLocator(base=base))
        axis.set_major_formatter(FuncFormatter(_plain))
        axis.set_minor_locator(NullLocator())
        return
    if decades < 2.0:
        axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(_plain))
    else:
        axis.set_major_locator(LogLocator(base=10.0, numticks=8))
        axis.set_major_formatter(LogFormatterSciNotation(base=10.0))
    axis.set_minor_locator(LogLocator(base=10.0, subs=np.arange(2, 10) * 1.0, numticks=12))
    axis.set_minor_formatter(NullFormatter())


def tidy_log_axes(ax: Axes) -> None:
    """:func:`tidy_log_axis` on each log axis of ``ax`` (base 2 kept where set)."""
    for axis, scale in ((ax.xaxis, ax.get_xscale()), (ax.yaxis, ax.get_yscale())):
        if scale == "log":
            base = getattr(axis.get_transform(), "base", 10.0)
            tidy_log_axis(axis, base=float(base))


def unlabelled_axes(fig: plt.Figure) -> list[str]:
    """Descriptions of the data axes of ``fig`` without an x or y label (colour bars excluded): empty
    for a figure every reader can read."""
    missing = []
    for k, ax in enumerate(fig.axes):
        if ax.get_label() == "<colorbar>" or not ax.get_visible():
            continue
        for which, text in (("x", ax.get_xlabel()), ("y", ax.get_ylabel())):
            if not text.strip():
                missing.append(f"axes {k} ({ax.get_title() or fig.get_suptitle()!r}): no {which} label")
    return missing


def save(fig: plt.Figure, path: Path, dpi: int = 110) -> Path:
    """Lay out (unless the figure has its own layout engine), write and close ``fig``; return ``path``."""
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def legend(ax: Axes, *, limit: int = 6, **keywords: object) -> None:
    """A legend inside the axes, or to their right (the figure widened to hold it) when it has more than
    ``limit`` entries."""
    if len(ax.get_legend_handles_labels()[1]) > limit:
        width, height = ax.figure.get_size_inches()
        ax.figure.set_size_inches(width + 2.6, height)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **keywords)
    else:
        ax.legend(fontsize=7, **keywords)
