"""``partflow run burgers|shocktube|interaction|valve``: the CPM cases from the command line.

    partflow run burgers --case step --size 33 --method all --out DIR
    partflow run shocktube --tube tube1 --size 21 --out DIR        (or --states hL vL hR vR, --ramp)
    partflow run interaction --case collision --size 11 --out DIR  (overtaking, closed_end, reservoir)
    partflow run valve --v0 1e-3 --closure-time 0 --system linear --size 21 --t-end 12.5 --out DIR

Each writes ``DIR/<case>_profile.png`` (or ``valve_head.png``), ``DIR/<case>_xt.png`` (CPM particle
trajectories in the x-t plane) and ``DIR/<case>.npz`` (positions/times, numerical and exact
solutions per method, with the run's flags under ``parameters`` and partflow's version and provenance,
:func:`partflow.provenance.code_provenance`, under ``provenance``, both JSON), and prints the L1 error,
size and CPU time of each method; a line on stderr announces each run with its estimated time steps.

Every flag is checked before anything is computed; an error is one line on stderr that names the flag,
its value and the allowed range. Sizes are refused where the estimated memory (:data:`CPM_BYTES`,
:data:`FV_BYTES`, ...) exceeds :func:`partflow.validation.check_memory`'s limit, and runs of more than
:data:`MAX_TIME_STEPS` estimated time steps. Exit status: 0 done, 2 invalid argument, 3 blow-up.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from partflow.cases.cpm_interactions import INTERACTION_CASES
from partflow.cases.cpm_scalar import METHODS, SCALAR_CASES, CaseResult
from partflow.cases.cpm_systems import SHOCK_TUBES
from partflow.cases.cpm_water_hammer import head_rise_and_period
from partflow.cli_common import exit_status
from partflow.errors import InvalidArgumentError
from partflow.exact.isothermal import STATE_LIMIT, isothermal_riemann
from partflow.progress import reporting
from partflow.systems.characteristic import LinearAcousticSystem
from partflow.validation import check_integer, check_memory, check_output_directory, check_real

#: Peak bytes per CPM particle of one family (``--size``) and per FV cell, rounded up from
#: tracemalloc peaks of the four cases at two sizes (shock tube CPM 5.2 kB, FV 361 B); per
#: trajectory frame and particle (position and value of both families); per FV step of the valve's
#: probe history (190 B measured); per head sample of the valve.
CPM_BYTES = 8000
FV_BYTES = 512
FRAME_BYTES = 32
HISTORY_BYTES = 256
SAMPLE_BYTES = 64
#: Most time steps a run may take (about a day at the measured ~1 ms per Python-level step).
MAX_TIME_STEPS = 1e8
#: Head sampling interval of ``partflow run valve`` and the end of the first plateau after ``--t0``
#: (:func:`~partflow.cases.cpm_water_hammer.head_rise_and_period`).
SAMPLE_INTERVAL = 0.01
PLATEAU_END = 1.8
#: Trajectory frames of the x-t plot of each case (the valve: per unit of time).
FRAMES = {"burgers": 40, "shocktube": 30, "interaction": 120, "valve": 40}

#: the modules whose sources (with everything they import) a CPM run depends on
CASE_MODULES = ("partflow.cases.cpm_scalar", "partflow.cases.cpm_systems", "partflow.cases.cpm_interactions",
                "partflow.cases.cpm_water_hammer")


def add_cpm_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``burgers``, ``shocktube`` and ``valve`` sub-commands to the sub-parsers of
    ``partflow run``. Each parser sets ``handler``: ``args.handler(args)`` returns the exit status."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--method", choices=(*METHODS, "all"), default="all", help="solver (default: all)")
    common.add_argument("--size", type=int, default=None,
                        help="CPM particles (per family); FV cells are 20x this unless --cells is given")
    common.add_argument("--cells", type=int, default=None, help="FV cells")
    common.add_argument("--out", type=Path, default=Path("cpm_out"), help="output folder")
    burgers = subparsers.add_parser("burgers", parents=[common],
                                    help="CPM scalar cases (Hwang's slide 'Burger's Equation')",
                                    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    burgers.add_argument("--case", choices=tuple(SCALAR_CASES), default="step")
    burgers.set_defaults(handler=run_burgers_command, kernel_group="cpm", command_name="burgers")
    tube = subparsers.add_parser("shocktube", parents=[common], help="CPM isothermal shock tubes",
                                 description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    tube.add_argument("--tube", choices=tuple(SHOCK_TUBES), default="tube1")
    tube.add_argument("--states", type=float, nargs=4, metavar=("HL", "VL", "HR", "VR"), default=None)
    tube.add_argument("--t-end", type=float, default=0.25)
    tube.add_argument("--ramp", action="store_true",
                      help="CPM starts from a linear ramp over 0.5 +- 1/(size-1) instead of the split jump")
    tube.set_defaults(handler=run_shocktube_command, kernel_group="cpm", command_name="shocktube")
    interaction = subparsers.add_parser("interaction", parents=[common],
                                        help="CPM shock collisions and wall reflections (isothermal)",
                                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    interaction.add_argument("--case", choices=tuple(INTERACTION_CASES), default="collision")
    interaction.set_defaults(handler=run_interaction_command, kernel_group="cpm",
                             command_name="interaction")
    valve = subparsers.add_parser("valve", parents=[common], help="CPM water hammer: valve closure",
                                  description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    valve.add_argument("--v0", type=float, default=1e-3, help="initial velocity (> 0)")
    valve.add_argument("--t0", type=float, default=0.1, help="closure start time (>= 0)")
    valve.add_argument("--closure-time", type=float, default=0.0, help="cosine closure duration (0: sudden)")
    valve.add_argument("--system", choices=("linear", "isothermal"), default="linear")
    valve.add_argument("--t-end", type=float, default=12.5)
    valve.set_defaults(handler=run_valve_command, kernel_group="cpm", command_name="valve")


def _methods(args: argparse.Namespace) -> list[str]:
    return list(METHODS) if args.method == "all" else [args.method]


def _size(args: argparse.Namespace, method: str, default: int) -> int:
    cpm = default if args.size is None else args.size
    if method == "cpm":
        return cpm
    return 20 * cpm if args.cells is None else args.cells


def _speed(args: argparse.Namespace) -> float:
    """The fastest signal of the run (units of the sound or wave speed), for the step estimate."""
    if args.command_name == "valve":
        return 1.0 + args.v0
    if args.command_name == "shocktube":
        exact = isothermal_riemann(*_states(args))
        speeds = [abs(v) + 1.0 for v in (exact.v_left, exact.v_right, exact.v_star)]
        return max(speeds + [abs(s) for s in exact.shock_speeds if s is not None])
    return 1.0


def _states(args: argparse.Namespace) -> tuple[float, float, float, float]:
    return tuple(args.states) if args.states is not None else SHOCK_TUBES[args.tube]


def _check_flags(args: argparse.Namespace, default_size: int) -> None:
    """Every flag of the command, by the name the user typed: ranges, then memory and time steps."""
    check_output_directory("--out", args.out)
    for flag, value in (("--size", args.size), ("--cells", args.cells)):
        if value is not None:
            check_integer(flag, value, minimum=4)
    name = args.command_name
    t_end = {"burgers": 1.0, "interaction": 1.0}.get(name)
    if name == "shocktube":
        for label, value in zip(("HL", "VL", "HR", "VR"), _states(args), strict=True):
            check_real(f"--states {label}", value, low=-STATE_LIMIT, high=STATE_LIMIT)
        t_end = check_real("--t-end", args.t_end, low=0.0, low_open=True)
    if name == "valve":
        top = 1.0 if args.system == "isothermal" else LinearAcousticSystem.state_limit
        why = " (subsonic: the closure's wave must enter the pipe)" if args.system == "isothermal" else ""
        try:
            check_real("--v0", args.v0, low=0.0, high=top, low_open=True, high_open=args.system == "isothermal")
        except InvalidArgumentError as error:
            raise InvalidArgumentError(f"{error} for --system {args.system}{why}") from None
        t0 = check_real("--t0", args.t0, low=0.0)
        check_real("--closure-time", args.closure_time, low=0.0)
        t_end = check_real("--t-end", args.t_end)
        if not t_end > t0 + PLATEAU_END:
            raise InvalidArgumentError(f"--t-end = {t_end:g} must exceed --t0 + {PLATEAU_END:g} = {t0 + PLATEAU_END:g}"
                                       " (the end of the first head plateau, where the rise is measured)")
    frames = FRAMES[name] * (t_end if name == "valve" else 1.0)
    for method in _methods(args):
        size = _size(args, method, default_size)
        flag = "--size" if method == "cpm" or args.cells is None else "--cells"
        cpm = method == "cpm"
        value = args.size if flag == "--size" else args.cells
        unit = "CPM particles" if cpm else ("FV cells" + (" (20 x --size)" if args.cells is None else ""))
        steps = t_end * _speed(args) * size / (0.5 if cpm else 0.8)
        check_memory(flag, size if value is None else value, size * (CPM_BYTES if cpm else FV_BYTES)
                     + 2 * size * FRAME_BYTES * FRAMES[name] * cpm, f"{size} {unit} with --method {method}")
        if name == "valve":  # what grows with --t-end: head samples, x-t frames, the FV probe history
            check_memory("--t-end", t_end, SAMPLE_BYTES * t_end / SAMPLE_INTERVAL + HISTORY_BYTES * steps * (not cpm)
                         + 2 * size * FRAME_BYTES * frames * cpm, f"the history of {size} {unit} with --method "
                         f"{method}")
        if name in ("shocktube", "valve") and not steps <= MAX_TIME_STEPS:
            raise InvalidArgumentError(
                f"--t-end = {t_end:g} with {size} {unit} needs about {steps:.3g} time steps of {method}; the "
                f"limit is {MAX_TIME_STEPS:.0e} (shorten --t-end or use a smaller --size/--cells)")


@contextmanager
def _announced(args: argparse.Namespace, method: str, size: int) -> Iterator[None]:
    """One line on stderr before a run says what it is doing; on a terminal a bar then follows the
    run's time as the solvers report it (:mod:`partflow.progress`)."""
    from tqdm import tqdm

    unit = "particles per family" if method == "cpm" else "cells"
    print(f"partflow: {args.command_name} {method}: {size} {unit} ...", file=sys.stderr, flush=True)
    bar = tqdm(total=None, desc=f"{args.command_name} {method}", file=sys.stderr, disable=None, mininterval=0.5,
               bar_format="{desc}: t = {n:.4g} [{elapsed}]")

    def reached(time: float) -> None:
        bar.update(max(time - bar.n, 0.0))

    try:
        with reporting(reached):
            yield
    finally:
        bar.close()


def _report(results: list[CaseResult]) -> None:
    for r in results:
        print(f"{r.case:10s} {r.method:8s} size {r.size:6d}  L1 {r.l1:.4e}  CPU {r.cpu_seconds:.3g} s")


def _save(out: Path, stem: str, results: list[CaseResult], args: argparse.Namespace) -> None:
    """``out/stem.npz``: per method ``x``, ``solution`` and ``exact``, and, as JSON strings, the run's
    ``parameters`` (every flag, the sizes each method ran with) and ``provenance`` (partflow's version,
    revision, the digest of the case modules and all they import (CPM, FV, exact solutions), the libraries)."""
    from partflow import __version__
    from partflow.provenance import closure_digest, code_provenance

    arrays = {}
    for r in results:
        arrays[f"{r.method}_x"] = r.x
        arrays[f"{r.method}_solution"] = r.solution
        arrays[f"{r.method}_exact"] = r.exact
    flags = {key: (str(value) if isinstance(value, Path) else value) for key, value in vars(args).items()
             if key not in ("handler", "kernel_group")}
    parameters = {"case": stem, **flags, "final_sizes": {r.method: r.size for r in results}}
    provenance = {**code_provenance(), "solver": closure_digest(CASE_MODULES)}
    np.savez(out / f"{stem}.npz", **arrays, parameters=np.array(json.dumps(parameters)),
             provenance=np.array(json.dumps(provenance)), partflow_version=np.array(__version__))


def _guarded(run, args: argparse.Namespace | None = None, default_size: int = 0) -> int:
    """``run()`` after :func:`_check_flags` (where ``args`` is given); errors as one line on stderr."""
    def checked() -> int:
        if args is not None:
            _check_flags(args, default_size)
        return run()

    return exit_status(checked)


def run_burgers_command(args: argparse.Namespace) -> int:
    """Run one scalar case with the chosen methods; write figures and npz into ``args.out``."""
    from partflow.cases.cpm_scalar import run_scalar_case

    return _guarded(lambda: _run_profile_case(
        args, args.case, lambda m, size, **kw: run_scalar_case(args.case, m, size, **kw), default_size=33,
        record=FRAMES["burgers"], title=f"Burgers / advection: {args.case}"), args, 33)


def _run_profile_case(args: argparse.Namespace, name: str, runner, *, default_size: int, record: int,
                      title: str, labels: tuple[str, ...] | None = None) -> int:
    """Run ``runner(method, size)`` for the chosen methods, report, plot profiles and CPM trajectories, save."""
    from partflow.cases.cpm_plotting import plot_profiles, plot_trajectory

    args.out.mkdir(parents=True, exist_ok=True)
    results = []
    for m in _methods(args):
        with _announced(args, m, _size(args, m, default_size)):
            results.append(runner(m, _size(args, m, default_size)))
    _report(results)
    plot_profiles(results, args.out / f"{name}_profile.png", title=title,
                  **({"labels": labels} if labels is not None else {}))
    if "cpm" in _methods(args):
        traj = runner("cpm", _size(args, "cpm", default_size), record=record).trajectory
        plot_trajectory(traj, args.out / f"{name}_xt.png", title=f"CPM particles, {name}")
    _save(args.out, name, results, args)
    return 0


def run_shocktube_command(args: argparse.Namespace) -> int:
    """Run one shock tube with the chosen methods; write figures and npz into ``args.out``."""
    from partflow.cases.cpm_systems import run_shock_tube

    states = None if args.states is None else tuple(args.states)
    return _guarded(lambda: _run_profile_case(
        args, args.tube, lambda m, size, **kw: run_shock_tube(args.tube, m, size, t_end=args.t_end, states=states,
                                                              ramp=args.ramp, **kw),
        default_size=21, record=FRAMES["shocktube"], title=f"shock tube {args.tube}", labels=("h", "v")),
        args, 21)


def run_interaction_command(args: argparse.Namespace) -> int:
    """Run one shock-interaction case with the chosen methods; write figures and npz into ``args.out``."""
    from partflow.cases.cpm_interactions import run_interaction

    return _guarded(lambda: _run_profile_case(
        args, args.case, lambda m, size, **kw: run_interaction(args.case, m, size, **kw), default_size=11,
        record=FRAMES["interaction"], title=f"shock interaction: {args.case}", labels=("h", "v")), args, 11)


def run_valve_command(args: argparse.Namespace) -> int:
    """Run a valve closure with the chosen methods; print rise and period; write figures and npz."""
    from partflow.cases.cpm_plotting import plot_head_history, plot_trajectory
    from partflow.cases.cpm_water_hammer import run_valve

    def run() -> int:
        args.out.mkdir(parents=True, exist_ok=True)
        options = {"v0": args.v0, "t0": args.t0, "closure_time": args.closure_time, "system": args.system,
                   "t_end": args.t_end, "sample_interval": SAMPLE_INTERVAL}
        results = []
        for m in _methods(args):
            with _announced(args, m, _size(args, m, 21)):
                results.append(run_valve(m, _size(args, m, 21), **options))
        _report(results)
        for r in results:
            rise, period = head_rise_and_period(r.x, r.solution[0], args.v0, args.t0)
            shown = f"{period:.6f}" if math.isfinite(period) else "not measured (fewer than two upward zero " \
                "crossings of the head before --t-end)"
            print(f"{r.method:8s} head rise / v0 {rise:.6f}  period {shown}")
        plot_head_history(results, args.out / "valve_head.png", title="valve head", scale=args.v0)
        if "cpm" in _methods(args):
            traj = run_valve("cpm", _size(args, "cpm", 21), record=int(FRAMES["valve"] * args.t_end),
                             **options).trajectory
            plot_trajectory(traj, args.out / "valve_xt.png", title="CPM particles, valve closure")
        _save(args.out, "valve", results, args)
        return 0

    return _guarded(run, args, 21)
