"""Figures of the CPM cases: profiles, x-t particle trajectories (Hwang's slide "Particle Trajectory"),
error-versus-size curves and valve head histories. Matplotlib with the Agg backend."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from partflow.cases.cpm_scalar import CaseResult  # noqa: E402
from partflow.cpm.scalar import Trajectory  # noqa: E402
from partflow.cpm.system_cpm import SystemTrajectory  # noqa: E402
from partflow.plotting import add_order_lines, legend, legend_labels, order_anchors, save, tidy_log_axes  # noqa: E402

#: Colour, dash pattern, name, marker and z-order of each method: every method differs in all of them,
#: so a curve on another (CPM on the exact solution) stays visible.
STYLE = {"cpm": ("C3", "-", "CPM", "o", 2.3), "upwind": ("C0", "--", "UD", "s", 2.2),
         "vanleer": ("C2", "-.", "Van Leer", "^", 2.1)}
#: The theoretical orders of the L1 plots and the methods whose finest point anchors each slope line:
#: first order for upwind (and for every method across a shock), second for CPM and Van Leer on smooth data.
ORDERS = {1.0: ("upwind",), 2.0: ("cpm", "vanleer")}
#: L1 errors below this are round-off (the exact CPM cases): drawn, named so, never an anchor.
ROUND_OFF = 1e-12


def plot_profiles(results: list[CaseResult], path: Path, *, title: str, labels: tuple[str, ...] = ("u",)) -> Path:
    """Numerical profiles of each method against the exact one (one panel per component); the exact
    curve is drawn broad and grey beneath, and the legend names a method that lies on it."""
    fig, axes = plt.subplots(1, len(labels), figsize=(5.5 * len(labels), 3.8), squeeze=False)
    for c, ax in enumerate(axes[0]):
        first = results[0]
        curves = {"exact": first.exact[c], **{f"{STYLE[r.method][2]} ({r.size})": r.solution[c] for r in results}}
        xs = {"exact": first.x, **{f"{STYLE[r.method][2]} ({r.size})": r.x for r in results}}
        names = legend_labels(curves, x=xs, log=False)
        ax.plot(first.x, first.exact[c], "-", color="0.55", lw=3.0, zorder=1.5, label=names["exact"])
        for r in results:
            colour, line, name, _, order = STYLE[r.method]
            key = f"{name} ({r.size})"
            ax.plot(r.x, r.solution[c], color=colour, ls=line, lw=1.2, zorder=order, label=names[key])
        ax.set_xlabel("x (-)")
        ax.set_ylabel(f"{labels[c]} (-)")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title)
    return save(fig, path)


def plot_trajectory(trajectory: Trajectory | SystemTrajectory, path: Path, *, title: str) -> Path:
    """Particle positions in the x-t plane: right-running, left-running and shock particles."""
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for t, frame in zip(trajectory.times, trajectory.positions, strict=True):
        if isinstance(trajectory, SystemTrajectory):
            ax.plot(frame[1], np.full(frame[1].size, t), ".", color="C3", ms=1.5)
            ax.plot(frame[0], np.full(frame[0].size, t), ".", color="C0", ms=1.5)
        else:
            ax.plot(frame, np.full(frame.size, t), ".", color="C3", ms=1.5)
    if isinstance(trajectory, SystemTrajectory):
        for t, shocks in zip(trajectory.times, trajectory.shocks, strict=True):
            for _, xs in shocks:
                ax.plot([xs], [t], "o", mfc="none", color="k", ms=3)
        ax.plot([], [], ".", color="C3", label="right-running")
        ax.plot([], [], ".", color="C0", label="left-running")
    else:
        for t, frame, shock in zip(trajectory.times, trajectory.positions, trajectory.is_shock, strict=True):
            ax.plot(frame[shock], np.full(int(shock.sum()), t), "o", mfc="none", color="k", ms=3)
        ax.plot([], [], ".", color="C3", label="particle")
    ax.plot([], [], "o", mfc="none", color="k", label="shock particle")
    ax.set_xlabel("x (-)")
    ax.set_ylabel("t (-)")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(title)
    return save(fig, path)


def plot_convergence(rows: dict[str, tuple[np.ndarray, np.ndarray]], path: Path, *, title: str,
                     xlabel: str = "N, particles (CPM) / cells (FV) (-)",
                     orders: dict[float, tuple[str, ...]] | None = None) -> Path:
    """L1 error against size for each method (log-log), with a reference slope per theoretical order
    (``orders``, default :data:`ORDERS`) through the finest point of its first method above round-off,
    over that method's sizes."""
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    for method, (sizes, errors) in rows.items():
        colour, line, name, marker, order = STYLE[method]
        exact = bool(np.all(np.asarray(errors) < ROUND_OFF))
        ax.loglog(sizes, np.maximum(errors, 1e-17), marker=marker, color=colour, ls=line, zorder=order,
                  mfc="none" if method != "cpm" else None, label=name + (" (at round-off: exact)" if exact else ""))
    anchors = order_anchors({m: r[0] for m, r in rows.items()}, {m: r[1] for m, r in rows.items()},
                            ORDERS if orders is None else orders, floor=ROUND_OFF)
    add_order_lines(ax, anchors)
    tidy_log_axes(ax)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("L1 error (-)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(f"L1 error against N: {title}")
    return save(fig, path)


def plot_head_history(results: list[CaseResult], path: Path, *, title: str, scale: float) -> Path:
    """Valve head ``h(1, t)/v0`` of each method against the exact linear solution (broad, grey, beneath)."""
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    curves = {"exact (linear)": results[0].exact[0] / scale,
              **{f"{STYLE[r.method][2]} ({r.size})": r.solution[0] / scale for r in results}}
    names = legend_labels(curves, x={"exact (linear)": results[0].x,
                                     **{f"{STYLE[r.method][2]} ({r.size})": r.x for r in results}}, log=False)
    ax.plot(results[0].x, curves["exact (linear)"], "-", color="0.55", lw=3.0, zorder=1.5,
            label=names["exact (linear)"])
    for r in results:
        colour, line, name, _, order = STYLE[r.method]
        ax.plot(r.x, r.solution[0] / scale, color=colour, ls=line, lw=1.1, zorder=order,
                label=names[f"{name} ({r.size})"])
    ax.set_xlabel("t (-)")
    ax.set_ylabel("h(1, t) / v0 (-)")
    ax.grid(alpha=0.3)
    legend(ax, limit=0)
    ax.set_title(title)
    return save(fig, path)
