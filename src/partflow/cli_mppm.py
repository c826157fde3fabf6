"""``partflow run cavity`` and ``partflow run step``: the MPPM cases from the command line.

    partflow run cavity --re 1000 --diffusion sd --mesh 128 --t-end 100 --out DIR [--resume]
    partflow run step --re 389 --diffusion sd --mesh 34 --t-end 100 --out DIR [--resume]

Shows a progress bar with t, dt and the steady residual; writes ``DIR/checkpoint.npz`` every
``--checkpoint-every`` steps (and at the end); every ``--output-every`` time units writes
``DIR/particles_NNNN.vtk`` (VTK polydata), ``DIR/mesh_NNNN.vtk`` (VTK structured points) and
``DIR/fields_NNNN.npz``; at the end ``DIR/history.csv``. ``--resume`` continues from
``DIR/checkpoint.npz`` with the case and settings stored there.
"""

from __future__ import annotations

import argparse
import sys
import zipfile
from dataclasses import asdict
from pathlib import Path

import numpy as np
from tqdm import tqdm

from partflow.cases import REGISTRY, CaseSpec
from partflow.cli_common import print_error
from partflow.errors import InvalidArgumentError, PartflowError, SimulationBlowUpError
from partflow.io import save_checkpoint, write_mesh_vtk, write_particles_vtk
from partflow.mppm.controller import code_mismatch, load_state, run, settings_from_meta
from partflow.mppm.solver import HISTORY_COLUMNS, State, Stepper
from partflow.validation import check_integer, check_output_directory, check_real

CHECKPOINT_NAME = "checkpoint.npz"


def _add_case(subparsers: argparse._SubParsersAction, spec: CaseSpec) -> None:
    """A sub-command for the registered case ``spec``: its parameters' flags (types, defaults and choices
    from the case and settings dataclasses) and the run-control flags."""
    parser = subparsers.add_parser(spec.name, help=f"MPPM {spec.title.lower()} (seed slides '{spec.title}')",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for parameter in spec.parameters:
        default = spec.default(parameter)
        parser.add_argument(parameter.flag, type=spec.field_type(parameter), choices=parameter.choices, default=None,
                            help=f"{parameter.help} (default {default})")
    parser.add_argument("--t-end", type=float, default=100.0, help="end time (> 0)")
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--checkpoint-every", type=int, default=500, help="steps between checkpoints")
    parser.add_argument("--output-every", type=float, default=10.0, help="time between VTK/npz outputs")
    parser.add_argument("--resume", action="store_true", help=f"continue from OUT/{CHECKPOINT_NAME}; flags given "
                        "with it must match the checkpoint's case and settings")
    parser.add_argument("--overwrite", action="store_true", help="replace a run already in OUT")
    parser.add_argument("--continue-with-this-code", action="store_true",
                        help="with --resume: continue a checkpoint whose steps other code computed")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.set_defaults(handler=lambda args: _run_case_command(args, spec), kernel_group="mppm")


def add_mppm_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add a sub-command of ``partflow run`` for each case of :data:`partflow.cases.REGISTRY`.

    The parsers set ``handler``: call ``args.handler(args)``; it returns the exit status
    (0 done, 2 invalid argument, 3 blow-up).
    """
    for spec in REGISTRY.values():
        _add_case(subparsers, spec)


def write_fields(out: Path, stepper: Stepper, state: State, index: int) -> None:
    """VTK files for the particles and the mesh, and a compressed numpy file, tagged ``index``."""
    mesh = stepper.problem.mesh
    speed = np.hypot(state.velocities[:, 0], state.velocities[:, 1])
    write_particles_vtk(out / f"particles_{index:04d}.vtk", state.positions,
                        {"velocity": state.velocities, "speed": speed}, title=f"MPPM particles t={state.time:.6g}")
    centre_velocity = np.stack([0.5 * (state.u_face[1:] + state.u_face[:-1]),
                                0.5 * (state.v_face[:, 1:] + state.v_face[:, :-1])], axis=-1)
    write_mesh_vtk(out / f"mesh_{index:04d}.vtk", mesh.lower, (mesh.dx, mesh.dy), (mesh.nx, mesh.ny),
                   {"pressure": state.pressure, "velocity": centre_velocity}, title=f"MPPM mesh t={state.time:.6g}")
    save_checkpoint(out / f"fields_{index:04d}.npz",
                    {"positions": state.positions, "velocities": state.velocities, "u_face": state.u_face,
                     "v_face": state.v_face, "pressure": state.pressure}, {"time": state.time, "step": state.step})


def _given(args: argparse.Namespace, spec: CaseSpec) -> dict[str, object]:
    """Flag -> value of the case and settings flags the user gave."""
    return {p.flag: getattr(args, p.flag[2:].replace("-", "_")) for p in spec.parameters
            if getattr(args, p.flag[2:].replace("-", "_")) is not None}


def _resumed(checkpoint: Path, spec: CaseSpec, args: argparse.Namespace) -> tuple[Stepper, State, object]:
    """The stepper, state and case of ``checkpoint``; flags given with ``--resume`` must agree with it,
    and its steps must come from this code unless ``--continue-with-this-code``."""
    try:
        state, meta = load_state(checkpoint)
        case = spec.case_type(**meta["case"])
        settings = settings_from_meta(meta["settings"])
    except (OSError, EOFError, zipfile.BadZipFile, ValueError, KeyError, TypeError) as error:
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise InvalidArgumentError(f"--resume: {checkpoint} holds no readable {spec.name} run ({reason})") from None
    saved = spec.flag_values(case, settings)
    differing = [f"{flag} {saved[flag]!r} in the checkpoint, {value!r} given"
                 for flag, value in _given(args, spec).items() if saved[flag] != value]
    if differing:
        raise InvalidArgumentError(f"--resume: {'; '.join(differing)}; leave these flags out to continue the run "
                                   "as it was set up, or start a new run in another --out")
    mismatch = code_mismatch(state)
    if mismatch and not args.continue_with_this_code:
        raise InvalidArgumentError(f"--resume: {checkpoint} was computed by other code ({mismatch}); pass "
                                   "--continue-with-this-code to continue it anyway (the code of each stretch of "
                                   "steps is recorded), or start a new run")
    return Stepper(spec.problem(case), settings), state, case


def _fresh(out: Path, spec: CaseSpec, args: argparse.Namespace) -> tuple[Stepper, State, object]:
    """A new run of ``spec`` into ``out``: refused where ``out`` holds a run, unless ``--overwrite``
    (which removes that run's checkpoint and numbered outputs first)."""
    earlier = sorted(out.glob("checkpoint*.npz")) + sorted(out.glob("*_[0-9][0-9][0-9][0-9].*"))
    if earlier and not args.overwrite:
        raise InvalidArgumentError(f"--out {out} holds a run already ({earlier[0].name}); pass --resume to continue "
                                   "it, --overwrite to replace it, or another --out")
    case, settings = spec.build(_given(args, spec))
    try:
        stepper, state = spec.setup(case, settings)
    except InvalidArgumentError as error:
        raise InvalidArgumentError(spec.in_flags(str(error))) from None
    for path in earlier + [out / "history.csv"]:
        path.unlink(missing_ok=True)
    return stepper, state, case


def _run_case_command(args: argparse.Namespace, spec: CaseSpec) -> int:
    """Run or resume the case ``spec``; print errors as one line on stderr."""
    name = spec.name
    try:
        out = check_output_directory("--out", args.out)
        t_end = check_real("--t-end", args.t_end, low=0.0, low_open=True)
        every = check_integer("--checkpoint-every", args.checkpoint_every, minimum=1)
        output_every = check_real("--output-every", args.output_every, low=0.0, low_open=True)
        checkpoint = out / CHECKPOINT_NAME
        if args.resume and args.overwrite:
            raise InvalidArgumentError("--resume and --overwrite exclude each other")
        if args.resume:
            stepper, state, case = _resumed(checkpoint, spec, args)
        else:
            stepper, state, case = _fresh(out, spec, args)
        out.mkdir(parents=True, exist_ok=True)
        meta = {"case": asdict(case)}
        bar = tqdm(total=t_end, initial=state.time, unit="t", disable=args.no_progress, file=sys.stderr,
                   mininterval=0.5, smoothing=0,
                   bar_format="{l_bar}{bar}| t={n:.3f}/{total:g} [{elapsed}<{remaining}]{postfix}")
        next_output = [int(state.time / output_every + 1e-9)]
        jit_seen = [state.compile_seconds]

        def progress(current: State) -> None:
            # Kernel compilation stays out of the bar's elapsed time and ETA (the mean rate since its start).
            if not bar.disable:  # a disabled bar keeps no clock
                bar.start_t += current.compile_seconds - jit_seen[0]
            jit_seen[0] = current.compile_seconds
            bar.set_postfix_str(f"dt={current.history[-1][1]:.3g} residual={current.residual:.3g}", refresh=False)
            bar.update(min(current.time, t_end) - bar.n)
            if current.time >= (next_output[0] + 1) * output_every * (1 - 1e-12):
                next_output[0] += 1
                write_fields(out, stepper, current, next_output[0])

        if state.step == 0:
            write_fields(out, stepper, state, 0)
        try:
            state = run(stepper, state, t_end, checkpoint_path=checkpoint, checkpoint_every=every, meta=meta,
                        callback=progress, resumed_from=checkpoint if args.resume else None)
        finally:
            bar.close()
        history = state.history_array()
        np.savetxt(out / "history.csv", history, delimiter=",", header=",".join(HISTORY_COLUMNS), comments="")
        print(f"{name} Re={case.reynolds:g} {stepper.settings.diffusion.upper()} "
              f"mesh {stepper.problem.mesh.nx}x{stepper.problem.mesh.ny}: t = {state.time:.6g} after {state.step} "
              f"steps, residual {state.residual:.3g}, monitor {history[-1, 3]:.4g}; "
              f"run {state.wall_seconds:.1f} s (diffusion {state.diffusion_seconds:.1f} s), kernel compilation "
              f"{state.compile_seconds:.1f} s apart; output in {out}")
        return 0
    except SimulationBlowUpError as error:
        print_error(str(error))
        return 3
    except PartflowError as error:
        print_error(str(error))
        return 2
