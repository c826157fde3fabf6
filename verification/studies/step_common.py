"""Shared pieces of the backward-facing-step studies: Armaly's data, run drivers and plots.

See ``partflow.verification.studies.step`` for the studies and their set-up.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from partflow.fv.separation import step_separation  # noqa: E402
from partflow.fv.step import FVStepResult, solve_step_fv  # noqa: E402
from partflow.mppm.diagnostics import face_velocity_at  # noqa: E402
from partflow.mppm.solver import HISTORY_COLUMNS, Settings, State, Stepper  # noqa: E402
from partflow.mppm.step import (  # noqa: E402
    ARMALY_STEP_RATIO,
    BULK_VELOCITY,
    StepCase,
    StepGeometry,
    particle_separation_lengths,
    run_case,
    separation_lengths,
    setup,
)
from partflow.verification.framework import QUICK_NOTE, Check, Kind, StudyContext, read_reference, target_kind  # noqa: E402
from partflow.verification.studies.common import cached_mac_run, run_or_last_checkpoint, save_figure  # noqa: E402

UPSTREAM = 2.0
DOWNSTREAM = 20.0
FV_TOLERANCE = 1e-5
START_TIME = 100.0
STEADY_END = 300.0
#: End time of the FV runs of study step_fv at full size: the steady state (or t = 300), except at Re 389, where
#: the three meshes run to the MPPM end time t = 100 only: n_h 51 to its steady state (t ~ 270) takes ~30 min on 2
#: cores and does not fit the full verify's 2 h.
FV_FULL_END = {100: STEADY_END, 389: START_TIME}
ENSEMBLE_JITTER = 0.2
BAND = 0.10
MESH_CHANGE = 0.03
#: FV meshes of one geometry each (S/h of the coarsest), for the GCI of x1/S: full and quick size.
FV_FULL_MESHES = (17, 34, 51)
FV_QUICK_MESHES = (9, 18, 27)
MONITOR = HISTORY_COLUMNS.index("monitor")
PARTICLES = HISTORY_COLUMNS.index("particles")
_CASE, _SETTINGS = StepCase(100.0), Settings()
SETUP_GEOMETRY = (f"inlet channel of height h = 1 and length {UPSTREAM:g} h, step height S = n_s/n_h h with "
                  f"n_s = round({ARMALY_STEP_RATIO:g} n_h) unless a study says otherwise (S/h = "
                  + ", ".join(f"{StepGeometry(n).step_height:.3f} on n_h = {n}" for n in (9, 17, 34, 51))
                  + f"), channel of length {DOWNSTREAM:g} h behind the step; square pressure cells of side h/n_h; "
                  f"parabolic inflow with U_b = {BULK_VELOCITY:g}, Re = U_b 2h/nu (Armaly's), no-slip walls, "
                  "outlet: MPPM's zero-gradient outflow rescaled to the inflow, FV's own pressure outlet (p = 0, "
                  "du/dx = 0, nothing rescaled); start from rest")
SETUP_MPPM = (f"{_CASE.particles_per_cell} fluid particle per pressure cell on a regular lattice (no jitter), one "
              "layer of wall particles on every wall, inlet particles with the inflow and outlet particles with the "
              f"last outflow; r_e = {_CASE.support:g} h_p; dt = {_SETTINGS.cfl:g} h_p / max({1.5 * BULK_VELOCITY:g}, "
              f"max|u|); {'semi-implicit' if _SETTINGS.scheme == 'implicit' else 'explicit'} diffusion; particles "
              f"kept >= {_SETTINGS.wall_margin:g} h_p from walls and {_SETTINGS.min_distance:g} h_p from each other, "
              f"at most {_SETTINGS.max_per_cell} per lattice cell, empty lattice cells of the fluid refilled with the "
              f"{_SETTINGS.refill_interpolation} least-squares interpolation of the neighbours' velocities (this "
              f"injects the inflow), particles within {_SETTINGS.wall_margin:g} h_p of the outlet removed; face "
              f"velocities by the seed's {_SETTINGS.face_interpolation} average; the pressure equation solved "
              "directly (the Schur complement of two DCT-diagonalised rectangles, set up once)")
SETUP_FV = ("staggered MAC mesh with the step's cells blocked, central differences, explicit Euler + projection "
            "(FV's own projection, partflow.fv.projection: sparse divergence and gradient, the five-point pressure "
            "matrix factorised once), dt = min(0.5 h/|u|, 0.2 h^2/nu, nu/|u|^2), "
            f"to max|du/dt| < {FV_TOLERANCE:g} or t_end")


def relative_change(value: float, reference: float) -> float:
    """``(value - reference) / reference``."""
    return (value - reference) / reference


def late_window(history: np.ndarray, column: int) -> np.ndarray:
    """``column`` of an MPPM history over the last quarter of the run."""
    return history[history[:, 0] >= 0.75 * history[-1, 0], column]


def count_drift(history: np.ndarray) -> float:
    """``(max - min)/mean`` of the particle count over the last quarter of the run (NaN if empty)."""
    if not len(history):
        return math.nan
    late = late_window(history, PARTICLES)
    return float((late.max() - late.min()) / late.mean())


def late_statistics(history: np.ndarray, column: int) -> tuple[float, float]:
    """Mean and standard deviation of ``column`` over the last quarter of the run (NaN if empty)."""
    if not len(history):
        return math.nan, math.nan
    late = late_window(history, column)
    late = late[np.isfinite(late)]
    return (float(late.mean()), float(late.std())) if late.size else (math.nan, math.nan)


def whole_run_rate(state: State) -> float:
    """Million particle-steps per second of a whole run: mean particle count x steps / stepping seconds."""
    history = state.history_array()
    if not len(history) or state.wall_seconds <= 0:
        return math.nan
    return float(history[:, PARTICLES].mean()) * state.step / state.wall_seconds / 1e6


def run_threads(state: State) -> str:
    """The numba thread counts recorded for the stretches of a run, with the steps each ran ("not
    recorded" for steps written by code that did not record it)."""
    steps: dict[int, int] = {}
    for seg in state.provenance:
        if "threads" in seg:
            steps[int(seg["threads"])] = steps.get(int(seg["threads"]), 0) + seg["to_step"] - seg["from_step"]
    missing = state.step - sum(steps.values())
    parts = [f"{count} ({done} steps)" if len(steps) > 1 or missing else str(count)
             for count, done in sorted(steps.items())]
    return ", ".join(parts + ([f"not recorded ({missing} steps)"] if missing and steps else [])) or "not recorded"


def reached_check(study: str, label: str, state: State, end: float) -> Check:
    """The check that the run ``label`` reached its end time (no blow-up)."""
    return Check(study, f"{label} reached t = {end:g}", state.time / end, 1.0 - 1e-9, 1.0 + 1e-9,
                 "issue 4: no blow-up over the run")


def armaly() -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Armaly et al. (1983) digitised ``(Re, x1/S, header)``."""
    frame, header = read_reference("armaly1983_bfs_primary_reattachment_digitized.csv")
    return frame["Re"].to_numpy(float), frame["x1_over_S"].to_numpy(float), header


def armaly_header() -> str:
    """The header of Armaly's data file as a markdown quote (the source and caveats, copied into reports)."""
    return "\n".join(f"> {line}" for line in armaly()[2])


def armaly_at(re: float) -> float:
    """Armaly's x1/S at ``re`` (linear between the digitised points)."""
    res, x1, _ = armaly()
    return float(np.interp(re, res, x1))


def geometry(n: int, downstream: float = DOWNSTREAM, step_cells: int = 0) -> StepGeometry:
    """The studies' step on ``n`` cells across the inlet (``step_cells = 0``: ``round(ARMALY_STEP_RATIO n)``)."""
    return StepGeometry(n, step_cells, upstream=UPSTREAM, downstream=downstream)


@functools.cache
def fv_run(root: str, n: int, re: float, downstream: float = DOWNSTREAM, t_end: float = 100.0,
           step_cells: int = 0) -> FVStepResult:
    """The FV reference run, kept in ``root/fv_*.npz`` (a long run is computed once per checkout); a run
    beyond ``t = 100`` continues the ``t = 100`` run (or is that run, when it is steady already).
    ``step_cells``: cells across the step (0: the default of :func:`geometry`)."""
    shape = geometry(n, downstream, step_cells)
    own = "" if shape.step_cells == geometry(n, downstream).step_cells else f"_ns{shape.step_cells}"
    path = Path(root) / f"fv_re{re:g}_n{n}{own}_ld{downstream:g}_t{t_end:g}_tol{FV_TOLERANCE:g}.npz"

    def compute() -> FVStepResult:
        start = fv_run(root, n, re, downstream, START_TIME, step_cells) if t_end > START_TIME else None
        if start is not None and start.steady:
            return start
        return solve_step_fv(shape, float(re), t_end=t_end, steady_tolerance=FV_TOLERANCE, initial=start)

    def build(fields: dict[str, np.ndarray], history: list, scalars: dict) -> FVStepResult:
        mesh = shape.mesh()
        return FVStepResult(geometry=shape, mesh=mesh, reynolds=float(re), **fields,
                            separation=step_separation(mesh, fields["u_face"], shape.step_height),
                            history=history, **scalars)

    settings = {"geometry": dataclasses.asdict(shape), "reynolds": float(re), "t_end": t_end,
                "continued_from": START_TIME if t_end > START_TIME else None, "steady_tolerance": FV_TOLERANCE}
    return cached_mac_run(path, compute, build, settings=settings)


def run_root(ctx: StudyContext) -> str:
    return str(ctx.out_dir.resolve().parent / "runs" / "step")


def run_tag(re: float, method: str, n: int, t_end: float, downstream: float = DOWNSTREAM, seed: int = 0) -> str:
    """Directory name of a run; ``seed > 0``: the lattice jittered by :data:`ENSEMBLE_JITTER` with that seed."""
    tag = f"re{re:g}_{method}_n{n}_ld{downstream:g}_t{t_end:g}"
    return f"{tag}_jitter{ENSEMBLE_JITTER:g}_seed{seed}" if seed else tag


def mppm_run(root: str, re: float, method: str, n: int, t_end: float, downstream: float = DOWNSTREAM,
             seed: int = 0) -> tuple[Stepper, State, str]:
    """Run (or resume, or load) one MPPM step; returns the stepper, the state and a failure note.
    A run beyond ``t = 100`` continues the finished ``t = 100`` run (as :func:`fv_run` does); each
    run is made or loaded once per process, however its arguments are spelled. ``seed = 0``: the
    regular lattice; ``seed > 0``: one member of the ensemble of jittered lattices."""
    return _mppm_run(str(root), float(re), str(method), int(n), float(t_end), float(downstream), int(seed))


def mppm_case(re: float, n: int, downstream: float = DOWNSTREAM, seed: int = 0) -> StepCase:
    """The case of :func:`mppm_run` (``seed > 0``: the lattice jittered by :data:`ENSEMBLE_JITTER`)."""
    return StepCase(float(re), inlet_cells=int(n), upstream=UPSTREAM, downstream=float(downstream),
                    jitter=ENSEMBLE_JITTER if seed else 0.0, seed=int(seed))


@functools.cache
def _mppm_run(root: str, re: float, method: str, n: int, t_end: float,
              downstream: float, seed: int) -> tuple[Stepper, State, str]:
    case = mppm_case(re, n, downstream, seed)
    settings = Settings(diffusion=method)
    directory = Path(root) / run_tag(re, method, n, t_end, downstream, seed)
    start = None
    if t_end > START_TIME:
        stepper, state, note = mppm_run(root, re, method, n, START_TIME, downstream, seed)
        if note:
            return stepper, state, note
        start = Path(root) / run_tag(re, method, n, START_TIME, downstream, seed) / "checkpoint.npz"
    return run_or_last_checkpoint(lambda: run_case(case, settings, t_end, directory, checkpoint_every=500,
                                                   start=start),
                                  lambda: setup(case, settings))


def fv_not_steady(root: str, n: int, re: float, t_end: float) -> str:
    """``""`` when the FV reference on the ``n`` mesh is steady by ``t_end``, else a note saying it is not: a run
    ending at ``t_end`` is then not the steady flow that Armaly measured. (The MPPM runs end at the seed's t = 100
    to fit the full verify in 2 h, so at Re 389 they end before the steady state.)"""
    run = fv_run(root, n, re, t_end=t_end)
    if run.steady:
        return ""
    return (f"the FV reference on n_h = {n} is not steady at t = {t_end:g} (residual max|du/dt| = {run.residual:.1e} "
            f"> {FV_TOLERANCE:g})")


def armaly_kind(full: bool, not_steady: str) -> tuple[Kind, str]:
    """The kind of a comparison with Armaly's steady experiment and the note for its reason: a target at
    full size on a steady run; an observation at quick size, or when ``not_steady`` (:func:`fv_not_steady`)."""
    if not_steady:
        return Kind.OBSERVATION, f"; shown, not judged: {not_steady}, and Armaly measured the steady flow"
    return target_kind(full), QUICK_NOTE * (not full)


def mppm_separation(stepper: Stepper, state: State, n: int, downstream: float = DOWNSTREAM):
    """Separation lengths of the MPPM solution: the particle velocities sampled at the near-wall
    x-face points by the quadratic least-squares interpolation."""
    return particle_separation_lengths(stepper, state, geometry(n, downstream).step_height)


def mppm_face_separation(stepper: Stepper, state: State, n: int, downstream: float = DOWNSTREAM):
    """Separation lengths from the projected face field (the seed's weighted average near the wall)."""
    return separation_lengths(stepper.problem.mesh, state.u_face, geometry(n, downstream).step_height)


#: Most particles drawn in the particle panel of a field figure (an even subsample above it).
PANEL_PARTICLES = 60_000
#: Window (time units) and fraction of :func:`corner_samples`.
CORNER_WINDOW, CORNER_FRACTION = 5.0, 0.5
CORNER_LABEL = "x1/S of a corner patch (see text)"


def corner_samples(t: np.ndarray, x1: np.ndarray) -> np.ndarray:
    """Samples of a monitored ``x1/S`` history below ``CORNER_FRACTION`` of the largest value over the
    preceding ``CORNER_WINDOW`` time units. ``x1`` is the end of the first run of ``u < 0`` along the
    lower wall (:func:`partflow.mppm.step.separation_lengths`); while the secondary corner eddy behind
    the step forms or vanishes, the near-wall ``u`` in the corner is close to zero and changes sign
    within a few cells of the step, so for a few steps that first run is a patch at the step, not the
    primary bubble. Only the figure marks them; the measures the checks judge are unchanged."""
    t, x1 = np.asarray(t, dtype=float), np.asarray(x1, dtype=float)
    flagged = np.zeros(x1.shape, dtype=bool)
    start = 0
    for k in range(x1.size):
        while t[start] < t[k] - CORNER_WINDOW:
            start += 1
        before = x1[start:k]
        before = before[np.isfinite(before)]
        flagged[k] = bool(before.size) and x1[k] < CORNER_FRACTION * before.max()
    return flagged


def corner_note(histories: dict[str, np.ndarray]) -> str:
    """Report text explaining the samples :func:`corner_samples` marks in ``histories`` (empty without any)."""
    spans = []
    for label, history in histories.items():
        mask = corner_samples(history[:, 0], history[:, MONITOR])
        if mask.any():
            times = history[mask, 0]
            spans.append(f"{label}: {int(mask.sum())} of {mask.size} steps, t = {times.min():.3g}..{times.max():.3g}")
    if not spans:
        return ""
    return ("Grey crosses in the x1/S history: steps whose x1/S is below "
            f"{CORNER_FRACTION:g} of its largest value over the preceding {CORNER_WINDOW:g} time units ("
            + "; ".join(spans) + "). The history's x1/S is the end of the first run of u < 0 along the lower wall; "
            "while the secondary corner eddy behind the step forms or vanishes, u in the corner is close to zero "
            "and changes sign within a few cells of the step, so that first run is a patch at the step instead of "
            "the primary bubble. They are drawn apart from the curve, not removed; the checks use the end state "
            "and the last quarter of the history, not these steps.")


def plot_streamlines(ctx: StudyContext, mesh, u_face: np.ndarray, v_face: np.ndarray, title: str, name: str,
                     positions: np.ndarray | None = None, velocities: np.ndarray | None = None,
                     x_max: float = 12.0) -> Path:
    """Streamlines of the face field over ``x < x_max`` and, when given, the particles coloured by
    their speed ``|u|/U_b`` (at most ``PANEL_PARTICLES``, rasterised, dots sized to the count); lengths
    over the step height ``S = H - 1`` (the inlet channel has height 1)."""
    step = mesh.upper[1] - 1.0
    xs = np.linspace(mesh.lower[0], min(mesh.upper[0], x_max), 400)
    ys = np.linspace(0.0, mesh.upper[1], 60)
    gx, gy = np.meshgrid(xs, ys)
    u, v = face_velocity_at(mesh, u_face, v_face, np.c_[gx.ravel(), gy.ravel()])
    fluid = ~((gx < 0.0) & (gy < step))
    u = np.where(fluid.ravel(), u, np.nan).reshape(gx.shape)
    v = np.where(fluid.ravel(), v, np.nan).reshape(gx.shape)
    rows = 1 if positions is None else 2
    fig, ax = plt.subplots(figsize=(11, 2.3 if rows == 1 else 4.5), nrows=rows, squeeze=False, layout="constrained")
    ax[0, 0].streamplot(xs / step, ys / step, u, v, density=(4.0, 1.2), linewidth=0.5, arrowsize=0.5,
                        broken_streamlines=False)
    ax[0, 0].set_title(f"{title}: streamlines of the face velocity", fontsize=9)
    if positions is not None:
        inside = np.flatnonzero(positions[:, 0] < x_max)
        stride = max(1, math.ceil(inside.size / PANEL_PARTICLES))
        keep = inside[::stride]
        speed = (np.hypot(velocities[keep, 0], velocities[keep, 1]) / BULK_VELOCITY if velocities is not None
                 else np.zeros(keep.size))
        size = float(np.clip(4e4 / max(keep.size, 1), 1.0, 6.0))
        dots = ax[1, 0].scatter(positions[keep, 0] / step, positions[keep, 1] / step, s=size, c=speed,
                                cmap="viridis", linewidths=0, rasterized=True)
        shown = f"{keep.size} particles" + (f" (every {stride}th)" if stride > 1 else "")
        ax[1, 0].set_title(f"particles at x/S < {x_max / step:.3g}, {shown}, coloured by speed", fontsize=9)
        if velocities is not None:
            fig.colorbar(dots, ax=ax[:, 0].tolist(), label="|u| / U_b (-)", fraction=0.02, pad=0.01)
    for a in ax[:, 0]:
        a.fill_between([mesh.lower[0] / step, 0.0], 0.0, 1.0, color="0.6")
        a.set_xlim(mesh.lower[0] / step, min(mesh.upper[0], x_max) / step)
        a.set_ylim(0.0, mesh.upper[1] / step)
        a.set_aspect("equal")
        a.set(xlabel="x/S (-)", ylabel="y/S (-)")
    return save_figure(fig, ctx.figure_dir / f"{name}.png")
