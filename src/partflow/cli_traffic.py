"""``partflow run traffic``: the LWR traffic cases (Hwang's slide "Traffic flow (LWR model)") from the command line.

    partflow run traffic --case sine|light|red --size N --t-end T --method all --out DIR
    partflow run traffic --case diverge|merge --size N --out DIR

Runs CPM (the Burgers CPM on w = f'(rho)) with N initial particles and/or UD and Van Leer with --cells cells
(20 N by default) to T (the case's default if left out), prints the L1 error against the exact density, the
particle and cell counts, the vehicles and the CPU time, and writes ``DIR/traffic_<case>.npz`` (parameters,
partflow version, per method x, density, exact density, and the CPM's shock positions),
``DIR/traffic_<case>_profile.png`` and ``DIR/traffic_<case>_xt.png``. Exit status: 0 done, 2 invalid argument,
3 blow-up. The junction cases (CPM only, t = 0.5) print each road's closed-form node flux, CPM's (from its
vehicle count) and the density at the node, and write ``DIR/traffic_<case>.npz`` with them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from partflow import __version__
from partflow.cases.cpm_scalar import METHODS
from partflow.cli_common import exit_status
from partflow.errors import InvalidArgumentError
from partflow.validation import check_integer, check_output_directory, check_real

CASES = ("sine", "light", "red", "diverge", "merge")
JUNCTIONS = ("diverge", "merge")


def add_traffic_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``traffic`` sub-command to the sub-parsers of ``partflow run``."""
    traffic = subparsers.add_parser("traffic", help="CPM for LWR traffic (Hwang's slide 'Traffic flow (LWR model)')",
                                    description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    traffic.add_argument("--case", choices=CASES, default="sine")
    traffic.add_argument("--method", choices=(*METHODS, "all"), default="all", help="solver (default: all)")
    traffic.add_argument("--size", type=int, default=65, help="CPM initial particles (>= 4)")
    traffic.add_argument("--cells", type=int, default=None, help="FV cells (default 20 x size)")
    traffic.add_argument("--t-end", type=float, default=None, help="end time (> 0; default: the case's)")
    traffic.add_argument("--out", type=Path, default=Path("traffic_out"), help="output folder")
    traffic.set_defaults(handler=run_traffic_command, kernel_group="cpm")


def run_traffic_command(args: argparse.Namespace) -> int:
    """Run one traffic case with the chosen methods; write the npz and the figures into ``args.out``."""
    return exit_status(lambda: _run(args))


def _run(args: argparse.Namespace) -> int:
    size = check_integer("--size", args.size, minimum=4)
    cells = check_integer("--cells", 20 * size if args.cells is None else args.cells, minimum=4)
    t_end = None if args.t_end is None else check_real("--t-end", args.t_end, low=0.0, low_open=True)
    out = check_output_directory("--out", args.out)
    if args.case in JUNCTIONS:
        return _run_junction(args.case, size, t_end, out)
    from partflow.cases.cpm_plotting import plot_profiles, plot_trajectory
    from partflow.cases.cpm_traffic import LAW, TRAFFIC_CASES, run_traffic_case

    case = TRAFFIC_CASES[args.case]
    t_end = case.t_end if t_end is None else t_end
    methods = list(METHODS) if args.method == "all" else [args.method]
    out.mkdir(parents=True, exist_ok=True)
    results = [run_traffic_case(args.case, m, size if m == "cpm" else cells, t_end=t_end) for m in methods]
    arrays: dict[str, object] = {"case": args.case, "t_end": t_end, "size": size, "cells": cells,
                                 "u_max": LAW.u_max, "rho_max": LAW.rho_max, "x_left": case.x_left,
                                 "x_right": case.x_right, "version": __version__}
    for r in results:
        vehicles = r.extra["vehicles_end"]
        print(f"traffic {args.case:6s} {r.method:8s} size {r.size:6d}  L1 {r.l1:.4e}  vehicles {vehicles:.6g}  "
              f"CPU {r.cpu_seconds:.3g} s")
        arrays[f"{r.method}_x"] = r.x
        arrays[f"{r.method}_density"] = r.solution[0]
        arrays[f"{r.method}_exact"] = r.exact[0]
        arrays[f"{r.method}_l1"] = r.l1
        if r.method == "cpm":
            arrays["cpm_shock_positions"] = np.array(r.shock_positions)
    stem = f"traffic_{args.case}"
    plot_profiles(results, out / f"{stem}_profile.png", title=f"LWR {args.case}, t = {t_end:g}", labels=("rho",))
    if "cpm" in methods:
        trajectory = run_traffic_case(args.case, "cpm", size, t_end=t_end, record=40).trajectory
        plot_trajectory(trajectory, out / f"{stem}_xt.png", title=f"CPM particles, LWR {args.case} (N = {size})")
    np.savez(out / f"{stem}.npz", **arrays)
    return 0


def _run_junction(name: str, size: int, t_end: float | None, out: Path) -> int:
    from partflow.cases.cpm_traffic_junctions import T_END, run_junction

    if t_end is not None and t_end != T_END:
        raise InvalidArgumentError(f"--t-end = {t_end:g}: the junction cases run to t = {T_END:g} (before any wave "
                                   "reaches a road's far end); leave --t-end out")
    result = run_junction(name, size)
    for k, (gamma, gamma_cpm, rho) in enumerate(zip(result["gamma"], result["gamma_cpm"], result["rho_node"],
                                                    strict=True)):
        print(f"traffic {name:7s} road {k + 1}  Gamma {gamma:.15g}  CPM {gamma_cpm:.15g}  rho at node {rho:.6g}")
    print(f"traffic {name:7s} total vehicle balance {result['total'][0]:.3e}")
    out.mkdir(parents=True, exist_ok=True)
    np.savez(out / f"traffic_{name}.npz", case=name, size=size, t_end=T_END, version=__version__, **result)
    return 0
