"""``partflow run burgers|shocktube|interaction|valve``: the CPM cases from the command line.

    partflow run burgers --case step --size 33 --method all --out DIR
    partflow run shocktube --tube tube1 --size 21 --out DIR        (or --states hL vL hR vR, --ramp)
    partflow run interaction --case collision --size 11 --out DIR  (overtaking, closed_end, reservoir)
    partflow run valve --v0 1e-3 --closure-time 0 --system linear --size 21 --t-end 12.5 --out DIR

Each writes ``DIR/<case>_profile.png`` (or ``valve_head.png``), ``DIR/<case>_xt.png`` (CPM particle
trajectories in the x-t plane) and ``DIR/<case>.npz`` (positions/times, numerical and exact
solutions per method), and prints the L1 error, size and CPU time of each method. Exit status:
0 done, 2 invalid argument, 3 blow-up.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from partflow.cli_common import print_error
from partflow.cpm.cases import METHODS, SCALAR_CASES, CaseResult
from partflow.cpm.interaction_cases import INTERACTION_CASES
from partflow.cpm.system_cases import SHOCK_TUBES
from partflow.cpm.water_hammer_cases import head_rise_and_period
from partflow.errors import PartflowError, SimulationBlowUpError


def add_cpm_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``burgers``, ``shocktube`` and ``valve`` sub-commands to the sub-parsers of
    ``partflow run``. Each parser sets ``handler``: ``args.handler(args)`` returns the exit status."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--method", choices=(*METHODS, "all"), default="all", help="solver (default: all)")
    common.add_argument("--size", type=int, default=None,
                        help="CPM particles (per family); FV cells are 20x this unless --cells is given")
    common.add_argument("--cells", type=int, default=None, help="FV cells")
    common.add_argument("--out", type=Path, default=Path("cpm_out"), help="output folder")
    burgers = subparsers.add_parser("burgers", parents=[common], help="CPM scalar cases (seed 'Burger's Equation')",
                                    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    burgers.add_argument("--case", choices=tuple(SCALAR_CASES), default="step")
    burgers.set_defaults(handler=run_burgers_command, kernel_group="cpm")
    tube = subparsers.add_parser("shocktube", parents=[common], help="CPM isothermal shock tubes",
                                 description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    tube.add_argument("--tube", choices=tuple(SHOCK_TUBES), default="tube1")
    tube.add_argument("--states", type=float, nargs=4, metavar=("HL", "VL", "HR", "VR"), default=None)
    tube.add_argument("--t-end", type=float, default=0.25)
    tube.add_argument("--ramp", action="store_true",
                      help="CPM starts from a linear ramp over 0.5 +- 1/(size-1) instead of the split jump")
    tube.set_defaults(handler=run_shocktube_command, kernel_group="cpm")
    interaction = subparsers.add_parser("interaction", parents=[common],
                                        help="CPM shock collisions and wall reflections (isothermal)",
                                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    interaction.add_argument("--case", choices=tuple(INTERACTION_CASES), default="collision")
    interaction.set_defaults(handler=run_interaction_command, kernel_group="cpm")
    valve = subparsers.add_parser("valve", parents=[common], help="CPM water hammer: valve closure",
                                  description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    valve.add_argument("--v0", type=float, default=1e-3, help="initial velocity (> 0)")
    valve.add_argument("--t0", type=float, default=0.1, help="closure start time (>= 0)")
    valve.add_argument("--closure-time", type=float, default=0.0, help="cosine closure duration (0: sudden)")
    valve.add_argument("--system", choices=("linear", "isothermal"), default="linear")
    valve.add_argument("--t-end", type=float, default=12.5)
    valve.set_defaults(handler=run_valve_command, kernel_group="cpm")


def _methods(args: argparse.Namespace) -> list[str]:
    return list(METHODS) if args.method == "all" else [args.method]


def _size(args: argparse.Namespace, method: str, default: int) -> int:
    cpm = default if args.size is None else args.size
    if method == "cpm":
        return cpm
    return 20 * cpm if args.cells is None else args.cells


def _report(results: list[CaseResult]) -> None:
    for r in results:
        print(f"{r.case:10s} {r.method:8s} size {r.size:6d}  L1 {r.l1:.4e}  CPU {r.cpu_seconds:.3g} s")


def _save(out: Path, stem: str, results: list[CaseResult]) -> None:
    arrays = {}
    for r in results:
        arrays[f"{r.method}_x"] = r.x
        arrays[f"{r.method}_solution"] = r.solution
        arrays[f"{r.method}_exact"] = r.exact
    np.savez(out / f"{stem}.npz", **arrays)


def _guarded(run) -> int:
    try:
        return run()
    except SimulationBlowUpError as error:
        print_error(f"blow-up at step {error.step}, t = {error.time:g}: {error}")
        return 3
    except PartflowError as error:
        print_error(str(error))
        return 2


def run_burgers_command(args: argparse.Namespace) -> int:
    """Run one scalar case with the chosen methods; write figures and npz into ``args.out``."""
    from partflow.cpm.cases import run_scalar_case

    return _guarded(lambda: _run_profile_case(
        args, args.case, lambda m, size, **kw: run_scalar_case(args.case, m, size, **kw), default_size=33,
        record=40, title=f"Burgers / advection: {args.case}"))


def _run_profile_case(args: argparse.Namespace, name: str, runner, *, default_size: int, record: int,
                      title: str, labels: tuple[str, ...] | None = None) -> int:
    """Run ``runner(method, size)`` for the chosen methods, report, plot profiles and CPM trajectories, save."""
    from partflow.cpm.plotting import plot_profiles, plot_trajectory

    args.out.mkdir(parents=True, exist_ok=True)
    results = [runner(m, _size(args, m, default_size)) for m in _methods(args)]
    _report(results)
    plot_profiles(results, args.out / f"{name}_profile.png", title=title,
                  **({"labels": labels} if labels is not None else {}))
    if "cpm" in _methods(args):
        traj = runner("cpm", _size(args, "cpm", default_size), record=record).trajectory
        plot_trajectory(traj, args.out / f"{name}_xt.png", title=f"CPM particles, {name}")
    _save(args.out, name, results)
    return 0


def run_shocktube_command(args: argparse.Namespace) -> int:
    """Run one shock tube with the chosen methods; write figures and npz into ``args.out``."""
    from partflow.cpm.system_cases import run_shock_tube

    states = None if args.states is None else tuple(args.states)
    return _guarded(lambda: _run_profile_case(
        args, args.tube, lambda m, size, **kw: run_shock_tube(args.tube, m, size, t_end=args.t_end, states=states,
                                                              ramp=args.ramp, **kw),
        default_size=21, record=30, title=f"shock tube {args.tube}", labels=("h", "v")))


def run_interaction_command(args: argparse.Namespace) -> int:
    """Run one shock-interaction case with the chosen methods; write figures and npz into ``args.out``."""
    from partflow.cpm.interaction_cases import run_interaction

    return _guarded(lambda: _run_profile_case(
        args, args.case, lambda m, size, **kw: run_interaction(args.case, m, size, **kw), default_size=11,
        record=120, title=f"shock interaction: {args.case}", labels=("h", "v")))


def run_valve_command(args: argparse.Namespace) -> int:
    """Run a valve closure with the chosen methods; print rise and period; write figures and npz."""
    from partflow.cpm.plotting import plot_head_history, plot_trajectory
    from partflow.cpm.water_hammer_cases import run_valve

    def run() -> int:
        args.out.mkdir(parents=True, exist_ok=True)
        options = {"v0": args.v0, "t0": args.t0, "closure_time": args.closure_time, "system": args.system,
                   "t_end": args.t_end, "sample_interval": 0.01}
        results = [run_valve(m, _size(args, m, 21), **options) for m in _methods(args)]
        _report(results)
        for r in results:
            rise, period = head_rise_and_period(r.x, r.solution[0], args.v0, args.t0)
            print(f"{r.method:8s} head rise / v0 {rise:.6f}  period {period:.6f}")
        plot_head_history(results, args.out / "valve_head.png", title="valve head", scale=args.v0)
        if "cpm" in _methods(args):
            traj = run_valve("cpm", _size(args, "cpm", 21), record=int(40 * args.t_end), **options).trajectory
            plot_trajectory(traj, args.out / "valve_xt.png", title="CPM particles, valve closure")
        _save(args.out, "valve", results)
        return 0

    return _guarded(run)
