"""Figures of the pure-convection study (``convection``): error-versus-size plots with reference slopes, the
slotted disk after one turn, the Smith-Hutton outlet profile."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from partflow.exact.convection import slotted_disk, smith_hutton_outlet  # noqa: E402
from partflow.verification.studies.common import save_figure  # noqa: E402


def slope_plot(path, series: dict[str, tuple[np.ndarray, np.ndarray, float]], *, xlabel: str, ylabel: str,
                title: str):
    """Errors against a size, log-log, each with a dashed reference slope of its expected order."""
    fig, ax = plt.subplots(figsize=(6.2, 4.4))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (label, (x, e, p)) in enumerate(series.items()):
        colour = colours[k % len(colours)]
        ax.loglog(x, e, "o-", color=colour, label=label)
        ax.loglog(x, e[-1] * (x / x[-1]) ** p, "--", color=colour, lw=0.8, alpha=0.7, label=f"slope {p:.3g}")
    ax.set(xlabel=xlabel, ylabel=ylabel, title=title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return save_figure(fig, path)


def disk_figure(path, rotation, cells: int, integrator: str):
    """The slotted disk after one turn: MUSCL's cell averages beside the particles' values."""
    fig, axes = plt.subplots(1, 3, figsize=(11.0, 3.8))
    s = (np.arange(cells) + 0.5) / cells
    x, y = np.meshgrid(s, s)
    axes[0].pcolormesh(s, s, slotted_disk(x, y), vmin=0, vmax=1, shading="auto")
    axes[0].set_title("exact (initial and after one turn)")
    axes[1].pcolormesh(s, s, rotation.fv, vmin=0, vmax=1, shading="auto")
    axes[1].set_title(f"MUSCL (van Leer), {cells}^2, one turn")
    cloud = rotation.particles
    axes[2].scatter(cloud.x, cloud.y, c=cloud.phi, s=0.3, vmin=0, vmax=1)
    axes[2].set_title(f"particles ({integrator}), one turn")
    for ax in axes:
        ax.set(xlabel="x", ylabel="y", xlim=(0.25, 0.75), ylim=(0.5, 1.0), aspect="equal")
    return save_figure(fig, path)


def outlet_figure(path, outlet: dict[str, np.ndarray], cells: int):
    fig, ax = plt.subplots(figsize=(6.2, 4.0))
    fine = np.linspace(0.0, 1.0, 400)
    ax.plot(fine, smith_hutton_outlet(fine), "k-", lw=1.0, label="exact 1 + tanh(10 (1 - 2x))")
    ax.plot(outlet["x"], outlet["FV"], "s", mfc="none", ms=4, label=f"MUSCL outlet faces, {2 * cells}x{cells}")
    ax.plot(outlet["x exit"], outlet["particles"], ".", ms=3, label="particles at their exit points")
    ax.set(xlabel="x (outlet, y = 0)", ylabel="phi", title="Smith-Hutton outlet profile, no diffusion")
    ax.legend(fontsize=7)
    return save_figure(fig, path)
