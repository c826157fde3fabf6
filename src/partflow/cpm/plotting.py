"""Figures of the CPM cases: profiles, x-t particle trajectories (seed "Particle Trajectory"),
error-versus-size curves and valve head histories. Matplotlib with the Agg backend."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from partflow.cpm.cases import CaseResult  # noqa: E402
from partflow.cpm.scalar import Trajectory  # noqa: E402
from partflow.cpm.system_cpm import SystemTrajectory  # noqa: E402

STYLE = {"cpm": ("C3", "-", "CPM"), "upwind": ("C0", "--", "UD"), "vanleer": ("C2", "-.", "Van Leer")}


def plot_profiles(results: list[CaseResult], path: Path, *, title: str, labels: tuple[str, ...] = ("u",)) -> Path:
    """Numerical profiles of each method against the exact one (one panel per component)."""
    fig, axes = plt.subplots(1, len(labels), figsize=(5.5 * len(labels), 3.8), squeeze=False)
    for c, ax in enumerate(axes[0]):
        first = results[0]
        ax.plot(first.x, first.exact[c], "k-", lw=1.0, label="exact")
        for r in results:
            colour, line, name = STYLE[r.method]
            ax.plot(r.x, r.solution[c], color=colour, ls=line, lw=1.2, label=f"{name} ({r.size})")
        ax.set_xlabel("x")
        ax.set_ylabel(labels[c])
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
    ax.set_xlabel("x")
    ax.set_ylabel("t")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_convergence(rows: dict[str, tuple[np.ndarray, np.ndarray]], path: Path, *, title: str,
                     xlabel: str = "particles (CPM) / cells (FV)") -> Path:
    """L1 error against size for each method (log-log)."""
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for method, (sizes, errors) in rows.items():
        colour, line, name = STYLE[method]
        ax.loglog(sizes, np.maximum(errors, 1e-17), marker="o", color=colour, ls=line, label=name)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("L1 error")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_head_history(results: list[CaseResult], path: Path, *, title: str, scale: float) -> Path:
    """Valve head ``h(1, t)/v0`` of each method against the exact linear solution."""
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    ax.plot(results[0].x, results[0].exact[0] / scale, "k-", lw=1.0, label="exact (linear)")
    for r in results:
        colour, line, name = STYLE[r.method]
        ax.plot(r.x, r.solution[0] / scale, color=colour, ls=line, lw=1.1, label=f"{name} ({r.size})")
    ax.set_xlabel("t")
    ax.set_ylabel("h(1, t) / v0")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
