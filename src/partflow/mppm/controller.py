"""Running MPPM cases: the time loop, blow-up checks, checkpoints and resume.

The solver objects (:class:`~partflow.mppm.solver.Problem`, :class:`~partflow.mppm.solver.Settings`,
:class:`~partflow.mppm.solver.State`, :class:`~partflow.mppm.solver.Stepper`) advance one step;
this module advances a run: :func:`run` to an end time (or a steady state) with checkpoints every
so many steps and every so many seconds of wall time, and a clean stop when asked (a signal:
:class:`RunInterrupted`), :func:`run_resumable` resuming from a checkpoint or continuing a shorter
run, and :func:`save_state`/:func:`load_state` for the checkpoint files (compressed numpy with JSON
metadata and a checksum verified on load, :mod:`partflow.io`; with ``keep_previous`` the checkpoint
replaced is kept as :func:`previous_checkpoint`, so the last two are on disk).
"""

from __future__ import annotations

import math
import time as wallclock
import zipfile
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import numpy as np

from partflow import store
from partflow.errors import DegenerateNeighbourhoodError, InvalidArgumentError, SimulationBlowUpError
from partflow.io import load_checkpoint, save_checkpoint
from partflow.mppm.solver import Callback, Problem, Settings, State, Stepper
from partflow.provenance import code_provenance
from partflow.timing import compile_seconds
from partflow.validation import check_real


def check_blowup(state: State, problem: Problem, settings: Settings, checkpoint: str | None) -> None:
    """Raise :class:`SimulationBlowUpError` on a non-finite field or a speed above the blow-up limit."""
    finite = bool(np.all(np.isfinite(state.velocities)) and np.all(np.isfinite(state.pressure)))
    speed = float(np.abs(state.velocities).max()) if finite else math.inf
    if not finite or speed > settings.blowup_speed * problem.velocity_scale:
        what = "a non-finite velocity or pressure" if not finite else (
            f"max particle speed {speed:.3g} > {settings.blowup_speed:g} x velocity scale")
        raise SimulationBlowUpError(
            f"run blew up at step {state.step}, t = {state.time:.6g}: {what}; "
            f"last checkpoint: {checkpoint or 'none written'}", step=state.step, time=state.time, checkpoint=checkpoint)


STATE_ARRAYS = ("positions", "velocities", "u_face", "v_face", "pressure", "reference_u", "reference_v")
STATE_SCALARS = ("time", "step", "reference_time", "residual", "diffusion_seconds", "wall_seconds",
                 "compile_seconds", "removed", "added", "left")


def previous_checkpoint(path: str | Path) -> Path:
    """Where the checkpoint that ``path`` replaced is kept: ``checkpoint.npz`` -> ``checkpoint_previous.npz``."""
    target = Path(path)
    return target.with_name(f"{target.stem}_previous{target.suffix}")


def save_state(path: str | Path, state: State, meta: dict[str, object], keep_previous: bool = False) -> Path:
    """Checkpoint ``state`` with the case/settings ``meta`` (see :func:`partflow.io.save_checkpoint`),
    and ``written_by``, the code of this process (:func:`partflow.provenance.code_provenance`: partflow
    version, revision, solver sources, libraries); ``keep_previous``: keep the file it replaces as
    :func:`previous_checkpoint`."""
    arrays = {name: getattr(state, name) for name in STATE_ARRAYS if getattr(state, name) is not None}
    arrays["history"] = state.history_array()
    scalars = {name: getattr(state, name) for name in STATE_SCALARS}
    return save_checkpoint(path, arrays, {"state": scalars, "provenance": state.provenance, **meta,
                                          "written_by": code_provenance()},
                           previous=previous_checkpoint(path) if keep_previous else None)


class RunInterrupted(Exception):
    """:func:`run` stopped because ``stop()`` said so; ``state`` is where it stopped and
    ``checkpoint`` the checkpoint written there (None without a checkpoint path)."""

    def __init__(self, state: State, checkpoint: str | None) -> None:
        super().__init__(f"run stopped at step {state.step}, t = {state.time:.6g}; checkpoint: {checkpoint}")
        self.state = state
        self.checkpoint = checkpoint


def load_state(path: str | Path) -> tuple[State, dict[str, object]]:
    """Inverse of :func:`save_state`: ``(state, meta)``. A checkpoint written before provenance was
    kept loads with an empty ``provenance``."""
    arrays, meta = load_checkpoint(path)
    scalars = meta.pop("state")
    state = State(**{name: arrays.get(name) for name in STATE_ARRAYS}, **scalars,  # type: ignore[arg-type]
                  provenance=list(meta.pop("provenance", [])))
    state.history = [tuple(row) for row in arrays["history"].tolist()]
    return state, meta


def _extend_provenance(state: State, start_step: int, start_time: float) -> None:
    """Count the step just taken to this process's code (:func:`partflow.provenance.code_provenance`):
    the last stretch grows when the same code wrote it up to the step before, else a stretch from
    ``(start_step, start_time)`` begins."""
    code = code_provenance()
    last = state.provenance[-1] if state.provenance else None
    if last is None or last.get("to_step") != start_step or any(last.get(k) != v for k, v in code.items()):
        last = {**code, "from_step": start_step, "from_time": start_time}
        state.provenance.append(last)
    last["to_step"], last["to_time"] = state.step, state.time


def describe_provenance(state: State, steps: bool = True) -> str:
    """The code that computed ``state``, stretch by stretch: "steps A-B (t = a-b): partflow V, revision R,
    solver sources S, libraries L, T threads" (the thread count where recorded); steps no stretch
    covers (before the first, written before provenance was kept, or between two) are "not recorded".
    ``steps=False`` leaves out the step and time ranges and the thread count (to group runs computed
    by the same code)."""
    parts = []
    reached = 0
    for seg in state.provenance:
        if seg["from_step"] > reached:
            parts.append(f"steps {reached}-{seg['from_step']}: not recorded" if steps else "not recorded")
        span = f"steps {seg['from_step']}-{seg['to_step']} (t = {seg['from_time']:.4g}-{seg['to_time']:.4g}): "
        threads = f", {seg['threads']} threads" if steps and "threads" in seg else ""
        parts.append((span if steps else "") + f"partflow {seg['partflow']}, revision {seg['revision']}, "
                     f"solver sources {seg['solver']}, {seg.get('libraries', 'libraries not recorded')}{threads}")
        reached = seg["to_step"]
    if state.step > reached:
        parts.append(f"steps {reached}-{state.step}: not recorded" if steps else "not recorded")
    return "; ".join(parts) if parts else "no steps taken"


def run(stepper: Stepper, state: State, t_end: float, *, steady_tolerance: float | None = None,
        checkpoint_path: str | Path | None = None, checkpoint_every: int = 0,
        meta: dict[str, object] | None = None, callback: Callback | None = None,
        resumed_from: str | Path | None = None, checkpoint_seconds: float | None = None,
        keep_previous: bool = False, stop: Callable[[], bool] | None = None) -> State:
    """Advance ``state`` to ``t_end`` (or until the steady residual drops below ``steady_tolerance``).

    Every ``checkpoint_every`` steps (0: never), once ``checkpoint_seconds`` of wall time have passed
    since the last checkpoint (None: never), and at the end the state is written to
    ``checkpoint_path`` with ``meta`` (``keep_previous``: the last two checkpoints are kept,
    :func:`save_state`). A non-finite field, a speed above the blow-up limit or a degenerate SD
    neighbourhood stops the run with :class:`SimulationBlowUpError` naming the step and time (the
    time at the start of the failing step) and the last checkpoint (which is kept).
    ``callback(state)`` runs after every step. ``stop()`` is asked before every step: when it is true
    the state (all steps taken whole) is checkpointed and :class:`RunInterrupted` raised.
    ``resumed_from``: the checkpoint ``state`` was loaded from, named as the last checkpoint until a
    newer one is written.
    """
    t_end = check_real("t_end", t_end, low=0.0, low_open=True)
    if steady_tolerance is not None:
        check_real("steady_tolerance", steady_tolerance, low=0.0, low_open=True)
    if checkpoint_seconds is not None:
        check_real("checkpoint_seconds", checkpoint_seconds, low=0.0, low_open=True)
    if (checkpoint_every or checkpoint_seconds is not None) and checkpoint_path is None:
        raise InvalidArgumentError("checkpoint_every > 0 or checkpoint_seconds needs a checkpoint_path")
    settings_meta = {"settings": asdict(stepper.settings), **(meta or {})}
    last_checkpoint: str | None = None if resumed_from is None else str(resumed_from)
    last_saved, saved_step = wallclock.perf_counter(), -1

    def save() -> str | None:
        """Checkpoint the state, unless this call did at this step already (the previous checkpoint
        stays a different one)."""
        nonlocal last_saved, saved_step
        if checkpoint_path is None or saved_step == state.step:
            return last_checkpoint
        written = str(save_state(checkpoint_path, state, settings_meta, keep_previous))
        last_saved, saved_step = wallclock.perf_counter(), state.step
        return written

    while state.time < t_end * (1.0 - 1e-12):
        if stop is not None and stop():
            raise RunInterrupted(state, save())
        started = wallclock.perf_counter()
        start_step, start_time = state.step, state.time
        try:
            with compile_seconds() as jit:
                stepper.advance(state, t_end)
        except (DegenerateNeighbourhoodError, SimulationBlowUpError) as error:
            raise SimulationBlowUpError(
                f"run blew up at step {state.step + 1}, t = {state.time:.6g}: {error}; last checkpoint: "
                f"{last_checkpoint or 'none written'}", step=state.step + 1, time=state.time,
                checkpoint=last_checkpoint) from error
        state.wall_seconds += wallclock.perf_counter() - started - jit.seconds
        state.compile_seconds += jit.seconds
        _extend_provenance(state, start_step, start_time)
        check_blowup(state, stepper.problem, stepper.settings, last_checkpoint)
        if callback is not None:
            callback(state)
        due = checkpoint_seconds is not None and wallclock.perf_counter() - last_saved >= checkpoint_seconds
        if (checkpoint_every and state.step % checkpoint_every == 0) or due:
            last_checkpoint = save()
        if steady_tolerance is not None and state.residual < steady_tolerance:
            break
    save()
    return state


LEGACY_SETTINGS = {"face_interpolation": "weighted", "refill_interpolation": "weighted"}


def settings_from_meta(saved: dict) -> Settings:
    """The :class:`Settings` stored in a checkpoint's metadata. A checkpoint written before an option
    existed ran with that option's earlier behaviour (:data:`LEGACY_SETTINGS`: the weighted average
    for faces and for refilled particles), so resuming it keeps that behaviour."""
    return Settings(**{**LEGACY_SETTINGS, **saved})


#: Case parameters added after checkpoints were first written, with the value every earlier run had
#: (the step's lattice jitter and its seed): a checkpoint without them is a run with these values.
LEGACY_CASE = {"jitter": 0.0, "seed": 0}


def _saved_case(saved: object, case: dict[str, object]) -> object:
    """The case stored in a checkpoint, with the :data:`LEGACY_CASE` parameters of ``case`` that it predates."""
    if not isinstance(saved, dict):
        return saved
    return {**{key: value for key, value in LEGACY_CASE.items() if key in case}, **saved}


def code_mismatch(state: State) -> str:
    """Empty when every stretch of ``state`` was computed by this process's solver sources and
    libraries (:func:`partflow.provenance.code_provenance`), else what differs."""
    code = code_provenance()
    if state.step > 0 and not state.provenance:
        return "no provenance recorded"
    reached = 0
    for stretch in state.provenance:
        if stretch["from_step"] != reached:
            return f"steps {reached}-{stretch['from_step']} not recorded"
        for name in ("solver", "libraries"):
            if stretch.get(name) != code[name]:
                span = f"steps {stretch['from_step']}-{stretch['to_step']}"
                return f"{span}: {name} {stretch.get(name)!r} -> {code[name]!r}"
        reached = stretch["to_step"]
    return "" if reached == state.step else f"steps {reached}-{state.step} not recorded"


def _saved_run(checkpoint: Path, case: dict[str, object], settings: Settings) -> State | None:
    """The state in ``checkpoint`` when it holds a run of ``case`` with ``settings`` computed by this
    code (:func:`code_mismatch`), else None: a run by other code is recomputed, never reused (or, under
    the cached-only policy, refused: :func:`partflow.store.refuse_or_note`)."""
    if not checkpoint.exists():
        store.refuse_or_note(checkpoint, "not computed yet", quiet=True)
        return None
    try:
        saved, meta = load_state(checkpoint)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as error:
        store.refuse_or_note(checkpoint, f"unreadable ({type(error).__name__}: {error})")
        return None
    saved_settings = meta.get("settings")
    if _saved_case(meta.get("case"), case) != case or not isinstance(saved_settings, dict) \
            or asdict(settings_from_meta(saved_settings)) != asdict(settings):
        store.refuse_or_note(checkpoint, "holds another case or other settings")
        return None
    mismatch = code_mismatch(saved)
    if mismatch:
        store.refuse_or_note(checkpoint, f"computed by other code ({mismatch})")
        return None
    return saved


def run_resumable(stepper: Stepper, state: State, case: dict[str, object], t_end: float,
                  directory: str | Path | None = None, *, checkpoint_every: int = 1000,
                  callback: Callback | None = None, start: str | Path | None = None) -> State:
    """:func:`run` with checkpoints in ``directory/checkpoint.npz``: a checkpoint there that holds
    the same ``case`` (a dict of the case parameters) and settings is resumed (a finished run is
    just loaded); without ``directory`` the run is not checkpointed.

    ``start``: the final checkpoint of an earlier, shorter run of the same case and settings, which
    a run without a checkpoint of its own continues from instead of ``state`` (a run to t = 300 grows
    out of the finished run to t = 100; its wall and diffusion times add up both parts). A start
    already at ``t_end`` is copied into ``directory``. The checkpoint does not record the end time
    of the run that wrote it, so pass a finished run: a mid-run checkpoint would continue without
    the shortened step that landed that run on its end time.
    """
    t_end = check_real("t_end", t_end, low=0.0, low_open=True)
    checkpoint = None if directory is None else Path(directory) / "checkpoint.npz"
    resumed_from: Path | None = None
    own = None if checkpoint is None else _saved_run(checkpoint, case, stepper.settings)
    if own is not None:
        state, resumed_from = own, checkpoint
    elif start is not None:
        if not Path(start).is_file():
            raise InvalidArgumentError(f"start = {str(start)!r} is not a file; pass the checkpoint.npz of a "
                                       "finished shorter run")
        begun = _saved_run(Path(start), case, stepper.settings)
        if begun is None:
            raise InvalidArgumentError(f"start = {str(start)!r} must be a checkpoint of the same case and settings, "
                                       "computed by this code "
                                       f"(case {case}, settings {asdict(stepper.settings)})")
        if begun.time > t_end * (1.0 + 1e-12):
            raise InvalidArgumentError(f"start = {str(start)!r} is at t = {begun.time:.6g}, beyond t_end = {t_end:g}")
        state, resumed_from = begun, Path(start)
    if checkpoint is not None and resumed_from == checkpoint and state.time >= t_end * (1.0 - 1e-12):
        return state  # a finished run, just loaded; a finished start goes to run(), which saves it here
    if store.reuse_policy() == "cached-only":
        store.refuse_or_note(checkpoint or Path("(no run directory)"),
                             f"unfinished (t = {state.time:.6g} of {t_end:g})")
    return run(stepper, state, t_end, checkpoint_path=checkpoint,
               checkpoint_every=checkpoint_every if checkpoint else 0, meta={"case": case}, callback=callback,
               resumed_from=resumed_from)
