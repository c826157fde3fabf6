"""``partflow run cavity`` and ``partflow run step``: the MPPM cases from the command line.

    partflow run cavity --re 1000 --diffusion sd --mesh 128 --t-end 100 --out DIR [--resume]
    partflow run step --re 389 --diffusion sd --mesh 34 --t-end 100 --out DIR [--resume]

Shows a progress bar with t, dt and the steady residual. The run directory ``DIR`` (layout:
:mod:`partflow.run_directory`) gets ``checkpoint.npz`` (and the one before it,
``checkpoint_previous.npz``) every ``--checkpoint-every`` steps, every ``--checkpoint-seconds`` of
wall time (default 60) and at the end; numbered outputs ``mesh_NNNN.vtu``, ``particles_NNNN.vtu``
and ``fields_NNNN.npz`` at t = 0, every ``--output-every`` time units and at the end, each listed
with its time in the ParaView series ``run.pvd``; ``history.csv`` at the end. The last line names
the case's headline figure (:mod:`partflow.run_summary`).

Run-directory rules:

* ``--out`` is checked before any computing; a fresh run into a directory that holds a run is
  refused unless ``--overwrite`` (which removes that run's files first); ``--resume`` and
  ``--overwrite`` exclude each other.
* ``--resume`` continues from ``DIR/checkpoint.npz`` with the case and settings stored there; flags
  given with it must agree (each differing flag is named, old and new value). A checkpoint that
  fails its checksum or cannot be read gives a one-line error naming the file; when
  ``checkpoint_previous.npz`` reads whole the error says so, and ``--resume --resume-previous``
  then continues from it (the corrupt file is kept as ``checkpoint_corrupt.npz``).
* ``--resume --t-end T`` with ``T`` equal to the checkpoint's time prints "nothing to do" and exits
  0, changing no file; ``T`` before the checkpoint's time is an error (exit 2).
* SIGINT (Ctrl-C) or SIGTERM: the step under way is finished, a checkpoint and ``history.csv`` are
  written, one line on stderr says where, and the command exits 130 (SIGINT) or 143 (SIGTERM,
  128 + 15). A second signal stops at once, without a new checkpoint (the last one written stays
  whole), exit 130.

Exit status: 0 done, 2 invalid argument, 3 blow-up, 130/143 stopped by a signal.
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading
from collections.abc import Iterator
from dataclasses import asdict
from pathlib import Path

import numpy as np
from tqdm import tqdm

from partflow.cases import REGISTRY, CaseSpec
from partflow.cli_common import print_error
from partflow.errors import InvalidArgumentError, PartflowError, SimulationBlowUpError
from partflow.io import CorruptCheckpointError
from partflow.mppm.controller import RunInterrupted, code_mismatch, load_state, run, settings_from_meta
from partflow.mppm.solver import HISTORY_COLUMNS, State, Stepper
from partflow.run_directory import CHECKPOINT, CORRUPT, HISTORY, PREVIOUS, RunDirectory
from partflow.run_summary import headline
from partflow.validation import check_integer, check_output_directory, check_real

#: Exit status of a run stopped by a signal: 128 + the signal's number (SIGINT 130, SIGTERM 143).
SIGNAL_EXIT = {signal.SIGINT: 130, signal.SIGTERM: 143}


#: Time between numbered outputs where neither ``--output-every`` nor a resumed run sets it.
DEFAULT_OUTPUT_EVERY = 10.0


def _add_case(subparsers: argparse._SubParsersAction, spec: CaseSpec) -> None:
    """A sub-command for the registered case ``spec``: its parameters' flags (types, defaults and choices
    from the case and settings dataclasses) and the run-control flags."""
    parser = subparsers.add_parser(spec.name, help=f"MPPM {spec.title.lower()} (Hwang's slides '{spec.title}')",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for parameter in spec.parameters:
        default = spec.default(parameter)
        parser.add_argument(parameter.flag, type=spec.field_type(parameter), choices=parameter.choices, default=None,
                            help=f"{parameter.help} (default {default})")
    parser.add_argument("--t-end", type=float, default=100.0, help="end time (> 0)")
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--checkpoint-every", type=int, default=500, help="steps between checkpoints")
    parser.add_argument("--checkpoint-seconds", type=float, default=60.0,
                        help="wall-clock seconds between checkpoints (> 0; default 60)")
    parser.add_argument("--output-every", type=float, default=None,
                        help=f"time between VTK/npz outputs (default {DEFAULT_OUTPUT_EVERY:g}, or the resumed "
                             "run's own; the final state is always written)")
    parser.add_argument("--resume", action="store_true", help=f"continue from OUT/{CHECKPOINT}; flags given "
                        "with it must match the checkpoint's case and settings")
    parser.add_argument("--resume-previous", action="store_true",
                        help=f"with --resume: when OUT/{CHECKPOINT} is corrupt, continue from OUT/{PREVIOUS} "
                        f"(the corrupt file is kept as {CORRUPT})")
    parser.add_argument("--overwrite", action="store_true", help="replace a run already in OUT")
    parser.add_argument("--continue-with-this-code", action="store_true",
                        help="with --resume: continue a checkpoint whose steps other code computed")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.set_defaults(handler=lambda args: _run_case_command(args, spec), kernel_group="mppm")


def add_mppm_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add a sub-command of ``partflow run`` for each case of :data:`partflow.cases.REGISTRY`.

    The parsers set ``handler``: call ``args.handler(args)``; it returns the exit status
    (0 done, 2 invalid argument, 3 blow-up, 130/143 stopped by SIGINT/SIGTERM).
    """
    for spec in REGISTRY.values():
        _add_case(subparsers, spec)


def _given(args: argparse.Namespace, spec: CaseSpec) -> dict[str, object]:
    """Flag -> value of the case and settings flags the user gave."""
    return {p.flag: getattr(args, p.flag[2:].replace("-", "_")) for p in spec.parameters
            if getattr(args, p.flag[2:].replace("-", "_")) is not None}


def _load(checkpoint: Path, spec: CaseSpec) -> tuple[State, object, object, float | None]:
    """The state, case, settings and output interval (None where the checkpoint predates its record) in
    ``checkpoint``; a corrupt file raises :class:`CorruptCheckpointError`."""
    def unreadable(error: Exception) -> InvalidArgumentError:
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        return InvalidArgumentError(f"--resume: {checkpoint} holds no readable {spec.name} run ({reason})")

    try:
        state, meta = load_state(checkpoint)
    except InvalidArgumentError:
        raise  # no file, no partflow metadata, or corrupt: the message says which
    except (ValueError, KeyError, TypeError) as error:
        raise unreadable(error) from None
    try:
        every = meta.get("output_every")
        return (state, spec.case_type(**meta["case"]), settings_from_meta(meta["settings"]),
                None if every is None else float(every))
    except (ValueError, KeyError, TypeError) as error:
        raise unreadable(error) from None


def _newest_readable(directory: RunDirectory, spec: CaseSpec, args: argparse.Namespace
                     ) -> tuple[State, object, object, float | None]:
    """The checkpoint ``--resume`` continues: the newest; when it is corrupt or missing, the previous one under
    ``--resume-previous``, else a one-line error saying whether the previous one reads whole."""
    if not directory.checkpoint.is_file() and directory.previous.is_file():
        newest = f"--resume: {directory.checkpoint} is missing"
    else:
        try:
            return _load(directory.checkpoint, spec)
        except CorruptCheckpointError as error:
            newest = f"--resume: {directory.checkpoint} holds no readable {spec.name} run ({error})"
    if not directory.previous.is_file():
        raise InvalidArgumentError(f"{newest}; there is no {PREVIOUS} to fall back on")
    try:
        loaded = _load(directory.previous, spec)
    except CorruptCheckpointError as error:
        raise InvalidArgumentError(f"{newest}; {PREVIOUS} is unreadable too ({error})") from None
    if not args.resume_previous:
        raise InvalidArgumentError(f"{newest}; {directory.previous} (t = {loaded[0].time:.6g}, step "
                                   f"{loaded[0].step}) reads whole: add --resume-previous to continue from it")
    kept = directory.take_previous()
    what = f"is corrupt (kept as {CORRUPT})" if kept else "is missing"
    print(f"partflow: {directory.checkpoint.name} {what}; continuing from {PREVIOUS} at t = {loaded[0].time:.6g}",
          file=sys.stderr)
    return loaded


def _resumed(directory: RunDirectory, spec: CaseSpec, args: argparse.Namespace
             ) -> tuple[Stepper, State, object, float | None]:
    """The stepper, state, case and recorded output interval of the run in ``directory``; flags given
    with ``--resume`` must agree with it, and its steps must come from this code unless
    ``--continue-with-this-code``."""
    state, case, settings, output_every = _newest_readable(directory, spec, args)
    saved = spec.flag_values(case, settings)
    differing = [f"{flag} {saved[flag]!r} in the checkpoint, {value!r} given"
                 for flag, value in _given(args, spec).items() if saved[flag] != value]
    if differing:
        raise InvalidArgumentError(f"--resume: {'; '.join(differing)}; leave these flags out to continue the run "
                                   "as it was set up, or start a new run in another --out")
    mismatch = code_mismatch(state)
    if mismatch and not args.continue_with_this_code:
        raise InvalidArgumentError(f"--resume: {directory.checkpoint} was computed by other code ({mismatch}); pass "
                                   "--continue-with-this-code to continue it anyway (the code of each stretch of "
                                   "steps is recorded), or start a new run")
    return Stepper(spec.problem(case), settings), state, case, output_every


def _output_interval(given: float | None, recorded: float | None) -> float:
    """``--output-every``: as given, else the resumed run's own, else :data:`DEFAULT_OUTPUT_EVERY`; a
    resume that changes the run's interval says so in one line."""
    if given is None:
        return DEFAULT_OUTPUT_EVERY if recorded is None else recorded
    every = check_real("--output-every", given, low=0.0, low_open=True)
    if recorded is not None and every != recorded:
        print(f"partflow: --output-every {every:g}: the run wrote its outputs every {recorded:g} time units "
              f"until now, every {every:g} from here on", file=sys.stderr)
    return every


def _fresh(directory: RunDirectory, spec: CaseSpec, args: argparse.Namespace) -> tuple[Stepper, State, object]:
    """A new run of ``spec`` into ``directory``: refused where it holds a run, unless ``--overwrite``
    (which removes that run's checkpoints, numbered outputs, series and history first)."""
    earlier = directory.run_files()
    if earlier and not args.overwrite:
        raise InvalidArgumentError(f"--out {directory.path} holds a run already ({earlier[0].name}); pass --resume "
                                   "to continue it, --overwrite to replace it, or another --out")
    case, settings = spec.build(_given(args, spec))
    try:
        stepper, state = spec.setup(case, settings)
    except InvalidArgumentError as error:
        raise InvalidArgumentError(spec.in_flags(str(error))) from None
    directory.clear()
    return stepper, state, case


class _StopRequest:
    """Signal handler: the first SIGINT/SIGTERM asks the run to stop after the step under way
    (``signum`` is set); a second one stops at once (:class:`KeyboardInterrupt`)."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def __call__(self, signum: int, frame: object) -> None:
        if self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum

    def __bool__(self) -> bool:
        return self.signum is not None


@contextlib.contextmanager
def _stop_on_signals() -> Iterator[_StopRequest]:
    """:class:`_StopRequest` installed for SIGINT and SIGTERM (in the main thread), the old handlers
    put back after."""
    request = _StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield request
        return
    old = {number: signal.signal(number, request) for number in SIGNAL_EXIT}
    try:
        yield request
    finally:
        for number, handler in old.items():
            signal.signal(number, handler)


def _write_history(out: Path, state: State) -> None:
    np.savetxt(out / HISTORY, state.history_array(), delimiter=",", header=",".join(HISTORY_COLUMNS), comments="")


def _check_end(args: argparse.Namespace, state: State, t_end: float, out: Path) -> bool:
    """With ``--resume``: False (nothing to do, said in one line) when the run is at ``t_end``
    already; an error when ``t_end`` is before the run's time."""
    if state.time < t_end * (1.0 - 1e-9):
        return True
    if state.time > t_end * (1.0 + 1e-9):
        raise InvalidArgumentError(f"--t-end {t_end:g} is before the checkpoint's t = {state.time:.6g} in {out}: "
                                   f"a run cannot go back; pass --t-end above {state.time:.6g} to continue it")
    print(f"partflow: the run in {out} is already at t = {state.time:.6g} = --t-end; nothing to do "
          "(pass a larger --t-end to continue it)")
    return False


def _run_case_command(args: argparse.Namespace, spec: CaseSpec) -> int:
    """Run or resume the case ``spec``; print errors as one line on stderr."""
    name = spec.name
    try:
        out = check_output_directory("--out", args.out)
        t_end = check_real("--t-end", args.t_end, low=0.0, low_open=True)
        every = check_integer("--checkpoint-every", args.checkpoint_every, minimum=1)
        seconds = check_real("--checkpoint-seconds", args.checkpoint_seconds, low=0.0, low_open=True)
        if args.output_every is not None:
            check_real("--output-every", args.output_every, low=0.0, low_open=True)
        if args.resume and args.overwrite:
            raise InvalidArgumentError("--resume and --overwrite exclude each other")
        if args.resume_previous and not args.resume:
            raise InvalidArgumentError("--resume-previous goes with --resume")
        directory = RunDirectory(out)
        if args.resume:
            stepper, state, case, recorded = _resumed(directory, spec, args)
            if not _check_end(args, state, t_end, out):
                return 0
        else:
            (stepper, state, case), recorded = _fresh(directory, spec, args), None
        output_every = _output_interval(args.output_every, recorded)
        out.mkdir(parents=True, exist_ok=True)
        output_meta = {"case": asdict(case), "output_every": output_every}
        index = [directory.cut_series(state.time)]
        next_time = [(np.floor(state.time / output_every * (1 + 1e-12)) + 1) * output_every]

        def output(current: State) -> None:
            directory.write_output(stepper, current, index[0], output_meta)
            index[0] += 1

        bar = tqdm(total=t_end, initial=state.time, unit="t", disable=args.no_progress, file=sys.stderr,
                   mininterval=0.5, smoothing=0,
                   bar_format="{l_bar}{bar}| t={n:.3f}/{total:g} [{elapsed}<{remaining}]{postfix}")
        jit_seen = [state.compile_seconds]

        def progress(current: State) -> None:
            # Kernel compilation stays out of the bar's elapsed time and ETA (the mean rate since its start).
            if not bar.disable:  # a disabled bar keeps no clock
                bar.start_t += current.compile_seconds - jit_seen[0]
            jit_seen[0] = current.compile_seconds
            bar.set_postfix_str(f"dt={current.history[-1][1]:.3g} residual={current.residual:.3g}", refresh=False)
            bar.update(min(current.time, t_end) - bar.n)
            if current.time >= next_time[0] * (1 - 1e-12):
                output(current)
                next_time[0] = (np.floor(current.time / output_every * (1 + 1e-12)) + 1) * output_every

        if state.step == 0:
            output(state)
        try:
            with _stop_on_signals() as stop:
                state = run(stepper, state, t_end, checkpoint_path=directory.checkpoint, checkpoint_every=every,
                            checkpoint_seconds=seconds, keep_previous=True, meta=output_meta, callback=progress,
                            resumed_from=directory.checkpoint if args.resume else None, stop=lambda: bool(stop))
        except RunInterrupted as stopped:
            bar.close()
            _write_history(out, stopped.state)
            number = signal.Signals(stop.signum or signal.SIGINT)
            print(f"partflow: stopped by {number.name} at t = {stopped.state.time:.6g} (step {stopped.state.step}); "
                  f"checkpoint written to {stopped.checkpoint}; continue with --resume", file=sys.stderr)
            return SIGNAL_EXIT.get(number, 130)
        except KeyboardInterrupt:
            bar.close()
            print(f"partflow: stopped at once by a second signal, no new checkpoint; the last one written is in "
                  f"{out}", file=sys.stderr)
            return 130
        finally:
            bar.close()
        if directory.last_output_time() < state.time * (1 - 1e-12):
            output(state)
        _write_history(out, state)
        print(f"{name} Re={case.reynolds:g} {stepper.settings.diffusion.upper()} "
              f"mesh {stepper.problem.mesh.nx}x{stepper.problem.mesh.ny}: t = {state.time:.6g} after {state.step} "
              f"steps; {headline(stepper, state, case)}; run {state.wall_seconds:.1f} s (diffusion "
              f"{state.diffusion_seconds:.1f} s), kernel compilation {state.compile_seconds:.1f} s apart; "
              f"output in {out} (series {directory.series.name})")
        return 0
    except SimulationBlowUpError as error:
        print_error(str(error))
        return 3
    except PartflowError as error:
        print_error(str(error))
        return 2
