"""Shared pieces of the cavity studies: Ghia data, run drivers, sampling and plots.

See ``partflow.verification.studies.cavity`` for the studies and their set-up.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from partflow.fv.cavity import FVCavityResult, solve_cavity_fv  # noqa: E402
from partflow.mesh import PressureMesh  # noqa: E402
from partflow.mppm.cavity import CavityCase, run_case, setup  # noqa: E402
from partflow.mppm.diagnostics import (  # noqa: E402
    face_velocity_at,
    primary_vortex,
    profile_deviation,
    stream_function,
)
from partflow.mppm.solver import Settings, State, Stepper  # noqa: E402
from partflow.plotting import legend_labels, series_style  # noqa: E402
from partflow.reference_tables import GhiaProfile, ghia  # noqa: E402,F401 (GhiaProfile: for the cavity studies)
from partflow.verification.framework import (  # noqa: E402
    StudyContext,
)
from partflow.verification.studies.common import cached_mac_run, run_or_last_checkpoint, save_figure  # noqa: E402

REYNOLDS = (100, 400, 1000)
FV_TOLERANCE = 1e-6
SETUP_MPPM = ("unit square, lid u = 1, rho = 1, nu = 1/Re, start from rest; pressure mesh n x n cells; "
              "1 fluid particle per cell on a regular lattice (jitter 0, seed 0); wall particles on the four "
              "walls at the particle spacing h_p; influence radius re = 3.1 h_p; dt = 0.5 h_p / max|u| (CFL); "
              "semi-implicit diffusion (I - dt nu L) u* = u^n (safeguard); fluid particles kept >= 0.5 h_p from "
              "walls and from each other, at most 2 per lattice cell, empty lattice cells refilled with the quadratic "
              "least-squares interpolation of the neighbours' velocities; face velocities by the seed's weighted "
              "average")
SETUP_FV = (f"staggered MAC mesh n x n, central differences, explicit Euler + projection, "
            f"dt = min(0.5 h/|u|, 0.2 h^2 Re, 1/(Re |u|^2)), run to max|du/dt| < {FV_TOLERANCE:g} or t = 100")


def centreline_points(coords: np.ndarray, vertical: bool) -> np.ndarray:
    return np.c_[np.full(coords.size, 0.5), coords] if vertical else np.c_[coords, np.full(coords.size, 0.5)]


def deviation_row(u_ghia: GhiaProfile, v_ghia: GhiaProfile, u: np.ndarray, v: np.ndarray) -> dict[str, float]:
    mu, ru = profile_deviation(u[u_ghia.keep], u_ghia.value[u_ghia.keep])
    mv, rv = profile_deviation(v[v_ghia.keep], v_ghia.value[v_ghia.keep])
    return {"max|u-uG|": mu, "rms|u-uG|": ru, "max|v-vG|": mv, "rms|v-vG|": rv}


@functools.cache
def fv_run(root: str, n: int, re: int) -> FVCavityResult:
    """The FV reference on the ``n x n`` mesh to its steady state or t = 100, kept in ``root/fv_*.npz``."""
    path = Path(root) / f"fv_re{re}_n{n}_t100_tol{FV_TOLERANCE:g}.npz"
    return cached_mac_run(path, lambda: solve_cavity_fv(n, float(re), t_end=100.0, steady_tolerance=FV_TOLERANCE),
                          lambda fields, history, scalars: FVCavityResult(
                              mesh=PressureMesh(n, n), reynolds=float(re), **fields, history=history, **scalars),
                          settings={"n": n, "reynolds": float(re), "t_end": 100.0, "steady_tolerance": FV_TOLERANCE})


def fv_velocity(result: FVCavityResult, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return face_velocity_at(result.mesh, result.u_face, result.v_face, points)


SAMPLING_NOTE = ("MPPM velocities at Ghia's points are the particle velocities sampled by the quadratic weighted "
                 "least-squares interpolation (radius re, the seed's weight, wall particles included), exact for "
                 "quadratic fields; 'max (weighted sampling)' is the larger of the two max deviations when the "
                 "particles are sampled by the seed's weighted average instead, whose O(re^2) smoothing and one-sided "
                 "bias next to the walls add their own error to the measurement")


def mppm_velocity(stepper: Stepper, state: State, points: np.ndarray, method: str = "quadratic") -> np.ndarray:
    """Particle velocities at ``points`` by ``method`` (wall particles included; see :data:`SAMPLING_NOTE`)."""
    return stepper.sample(points, state.positions, state.velocities, method)


@functools.cache
def mppm_run(root: str, re: int, method: str, n: int, t_end: float, particles_per_cell: int = 1,
             safeguard: bool = True, scheme: str = "implicit") -> tuple[Stepper, State, str]:
    """Run (or resume, or load) one MPPM cavity; returns the stepper, the state and a failure note."""
    case = CavityCase(float(re), n, particles_per_cell=particles_per_cell)
    settings = Settings(diffusion=method, scheme=scheme) if safeguard else Settings(
        diffusion=method, scheme=scheme, min_distance=0.25, wall_margin=0.25, max_per_cell=3)
    tag = f"re{re}_{method}_n{n}_ppc{particles_per_cell}_t{t_end:g}" + ("" if safeguard else "_nosafeguard") + (
        "" if scheme == "implicit" else f"_{scheme}")
    return run_or_last_checkpoint(lambda: run_case(case, settings, t_end, Path(root) / tag, checkpoint_every=500),
                                  lambda: setup(case, settings))


def run_root(ctx: StudyContext) -> str:
    return str(ctx.out_dir.resolve().parent / "runs" / "cavity")


def mppm_row(stepper: Stepper, state: State, re: int) -> dict[str, float]:
    u_g, v_g = ghia(re)
    u = mppm_velocity(stepper, state, centreline_points(u_g.coord, True))[:, 0]
    v = mppm_velocity(stepper, state, centreline_points(v_g.coord, False))[:, 1]
    u_w = mppm_velocity(stepper, state, centreline_points(u_g.coord, True), "weighted")[:, 0]
    v_w = mppm_velocity(stepper, state, centreline_points(v_g.coord, False), "weighted")[:, 1]
    weighted = deviation_row(u_g, v_g, u_w, v_w)
    vortex = primary_vortex(stepper.problem.mesh, stream_function(stepper.problem.mesh, state.u_face))
    return {**deviation_row(u_g, v_g, u, v), "max (weighted sampling)": max(weighted["max|u-uG|"],
                                                                          weighted["max|v-vG|"]),
            "psi_min": vortex.psi, "x_c": vortex.x, "y_c": vortex.y}


def plot_profiles(ctx: StudyContext, re: int, curves: dict[str, tuple[np.ndarray, np.ndarray]], name: str) -> Path:
    """u(0.5, y) and v(x, 0.5) curves (dict label -> (u on s, v on s), s = linspace(0, 1, 101)) with Ghia;
    lengths over the side L, velocities over the lid speed U (both 1). Each curve has its own dash pattern
    and z-order, and the legend names one that lies on another."""
    u_g, v_g = ghia(re)
    s = np.linspace(0.0, 1.0, 101)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.2))
    names = legend_labels({label: np.r_[u, v] for label, (u, v) in curves.items()}, log=False)
    for k, (label, (u, v)) in enumerate(curves.items()):
        style = {key: value for key, value in series_style(k).items() if key in ("color", "ls", "zorder")}
        a.plot(u, s, label=names[label], lw=1.2, **style)
        b.plot(s, v, label=names[label], lw=1.2, **style)
    for ax, g, vertical in ((a, u_g, True), (b, v_g, False)):
        x, y = (g.value, g.coord) if vertical else (g.coord, g.value)
        ax.plot(x[g.keep], y[g.keep], "ko", mfc="none", label="Ghia et al. 1982")
        ax.plot(x[~g.keep], y[~g.keep], "kx", label="Ghia, left out")
    a.set(xlabel="u(0.5, y) / U (-)", ylabel="y / L (-)", title=f"Re = {re}: u on the vertical centreline x = 0.5")
    b.set(xlabel="x / L (-)", ylabel="v(x, 0.5) / U (-)", title=f"Re = {re}: v on the horizontal centreline y = 0.5")
    a.legend(fontsize=7)
    return save_figure(fig, ctx.figure_dir / f"{name}.png")


def profile_curves_mppm(stepper: Stepper, state: State) -> tuple[np.ndarray, np.ndarray]:
    s = np.linspace(0.0, 1.0, 101)
    return (mppm_velocity(stepper, state, centreline_points(s, True))[:, 0],
            mppm_velocity(stepper, state, centreline_points(s, False))[:, 1])


def profile_curves_fv(result: FVCavityResult) -> tuple[np.ndarray, np.ndarray]:
    s = np.linspace(0.0, 1.0, 101)
    return fv_velocity(result, centreline_points(s, True))[0], fv_velocity(result, centreline_points(s, False))[1]


def plot_fields(ctx: StudyContext, stepper: Stepper, state: State, name: str) -> Path:
    """Particle distribution, particle velocity and streamlines of the projected face field."""
    mesh = stepper.problem.mesh
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.6))
    pos, vel = state.positions, state.velocities
    axes[0].scatter(pos[:, 0], pos[:, 1], s=0.3, c="k", linewidths=0, rasterized=True)
    axes[0].set_title(f"particle distribution ({pos.shape[0]} particles)")
    speed = np.hypot(vel[:, 0], vel[:, 1])
    sc = axes[1].scatter(pos[:, 0], pos[:, 1], s=float(np.clip(8e3 / pos.shape[0], 0.6, 6.0)), c=speed,
                         cmap="viridis", linewidths=0, rasterized=True)
    pick = slice(None, None, max(1, pos.shape[0] // 600))
    axes[1].quiver(pos[pick, 0], pos[pick, 1], vel[pick, 0], vel[pick, 1], scale=12, width=0.002)
    fig.colorbar(sc, ax=axes[1], label="|u| / U (-)")
    axes[1].set_title("particle velocity (colour: speed)")
    psi = stream_function(mesh, state.u_face)
    levels = np.r_[np.linspace(psi.min(), 0.0, 16)[:-1], np.geomspace(1e-6, max(psi.max(), 2e-6), 6)]
    axes[2].contour(mesh.x_faces(), mesh.y_faces(), psi.T, levels=np.unique(levels), colors="k", linewidths=0.6)
    axes[2].set_title(f"streamlines of the face velocity, t = {state.time:.4g}")
    for ax in axes:
        ax.set_aspect("equal")
        ax.set(xlim=(0, 1), ylim=(0, 1), xlabel="x / L (-)", ylabel="y / L (-)")
    return save_figure(fig, ctx.figure_dir / f"{name}.png", dpi=100)


def fv_sizes(ctx: StudyContext, re: int) -> tuple[int, ...]:
    """Full: 32^2, 64^2, 128^2 for every Re. Quick (CI budget): Re 100 on 32^2 and 64^2, Re 400 on 32^2,
    Re 1000 left out (explicit Euler needs dt <= 1/Re there, 10^5 steps to t = 100)."""
    if ctx.full:
        return (32, 64, 128)
    return {100: (32, 64), 400: (32,)}.get(re, ())


def ghia_samples(re: int, sampler) -> np.ndarray:
    """Computed u at Ghia's y and v at Ghia's x (kept points), concatenated."""
    u_g, v_g = ghia(re)
    u, v = sampler(u_g, v_g)
    return np.r_[u[u_g.keep], v[v_g.keep]]


def marks_note(re: int) -> str:
    u_g, v_g = ghia(re)
    left = [f"y = {c:.4f}" for c in u_g.coord[~u_g.keep & (u_g.coord > 0) & (u_g.coord < 1)]]
    left += [f"x = {c:.4f} (v)" for c in v_g.coord[~v_g.keep & (v_g.coord > 0) & (v_g.coord < 1)]]
    marked = [f"y = {c:.4f} (u)" for c in u_g.coord[u_g.marked]] + [f"x = {c:.4f} (v)" for c in v_g.coord[v_g.marked]]
    return (f"Re = {re}: left out (flagged as wrong): {', '.join(left) or 'none'}; kept but marked "
            f"(copy disagreement settled by majority) †: {', '.join(marked) or 'none'}; wall points left out.")


#: Full-size end time per Re. The seed runs every Re to t = 100; the Re 100 and 400 runs are trimmed to fit
#: ``nox -s verify -- --full`` in 2 h. On 32^2 the recirculation flow rate Q settles within 0.1 % by t = 10
#: (Re 100), t = 20-30 (Re 400) and t = 50 (Re 1000), so the trimmed times leave 2-3 settling times; each full run
#: must show it with :func:`steady_drift` (a check), so a run that is not steady at its end time fails.
FULL_END_TIMES = {100: 30.0, 400: 60.0, 1000: 100.0}
#: PS runs on the full meshes up to this size only (128^2 PS runs would take a third of the 2 h budget; the
#: seed's claim 'SD better than PS' is judged on every mesh where both run).
PS_FULL_LARGEST = 64
QUICK_END = 20.0


@dataclass(frozen=True)
class CavityPlan:
    """The MPPM cavity runs every cavity study reads: SD on every mesh, PS on ``ps_meshes``, Re ``reynolds``,
    each to its own end time (``end_times`` parallel to ``reynolds``)."""

    reynolds: tuple[int, ...]
    meshes: tuple[int, ...]
    ps_meshes: tuple[int, ...]
    end_times: tuple[float, ...]
    full: bool

    def t_end(self, re: int) -> float:
        return self.end_times[self.reynolds.index(re)]

    def methods(self, n: int) -> tuple[str, ...]:
        return ("ps", "sd") if n in self.ps_meshes else ("sd",)

    @property
    def compared(self) -> int:
        """The finest mesh on which both PS and SD run."""
        return self.ps_meshes[-1]

    def describe(self) -> str:
        ends = ", ".join(f"Re {re}: t = {t:g}" for re, t in zip(self.reynolds, self.end_times, strict=True))
        sd, ps = (", ".join(f"{n}^2" for n in meshes) for meshes in (self.meshes, self.ps_meshes))
        trimmed = (" (trimmed from the seed's t = 100 where the flow is steady earlier, each run checked steady at "
                   "its end)" if self.full else " (quick size)")
        return f"SD on {sd}, PS on {ps}; end times {ends}{trimmed}"


def mppm_plan(ctx: StudyContext) -> CavityPlan:
    """Quick: Re 100 on 32^2 to t = 20. Full: every Re on 32^2, 64^2, 128^2 (SD) and up to 64^2 (PS) to
    :data:`FULL_END_TIMES`. ``PARTFLOW_CAVITY_MESHES`` (comma-separated) replaces the meshes."""
    default = "32,64,128" if ctx.full else "32"
    meshes = tuple(int(m) for m in os.environ.get("PARTFLOW_CAVITY_MESHES", default).split(","))
    if not ctx.full:
        return CavityPlan((100,), meshes, meshes, (QUICK_END,), False)
    ps_meshes = tuple(n for n in meshes if n <= PS_FULL_LARGEST) or meshes[:1]
    return CavityPlan(REYNOLDS, meshes, ps_meshes, tuple(FULL_END_TIMES[re] for re in REYNOLDS), True)


def steady_drift(history: np.ndarray, window: float = 10.0) -> float:
    """``|mean Q(last window) - mean Q(window before)| / mean Q(last window)``: the drift of the recirculation
    flow rate (history column 3) between the last two windows of a run; the fluctuations of the moving cloud
    average out over a window; NaN for a run shorter than two windows."""
    time, flow = history[:, 0], history[:, 3]
    end = time[-1]
    if end < 2.0 * window:  # too short to tell: NaN, which no check passes
        return float("nan")
    last = flow[time > end - window].mean()
    before = flow[(time > end - 2.0 * window) & (time <= end - window)].mean()
    return float(abs(last - before) / last)
