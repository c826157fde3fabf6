"""``partflow warmup``: compile (or load from numba's cache) every numba kernel of the package up front.

Numba compiles a kernel for the argument types of its first call, so the warm-up calls each kernel
the way the runs do: tiny runs of every case family with every option that selects other kernels
(MPPM cavity and step with PS and SD, explicit and implicit diffusion, both face interpolations;
the operators and neighbour lists in 1-D and 2-D, periodic and bounded; every CPM case with every
method and the CPM mass integral; the FV references' pressure solve; the particle transport's paths with
every integrator, one particle leaving). Each group's JIT seconds
(:func:`partflow.timing.compile_seconds`) are reported and, where the group's cache was cold,
recorded as its measured compile time (:mod:`partflow.kernels`); kernels no warm-up run called are
named.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from partflow import kernels
from partflow.timing import compile_seconds


def _mppm_runs() -> None:
    from partflow.arrangements import perturbed_lattice
    from partflow.cases import REGISTRY
    from partflow.mppm.interpolation import INTERPOLATIONS
    from partflow.mppm.solver import SCHEMES
    from partflow.operators import METHODS, Box, build_operators
    from partflow.operators.neighbours import neighbour_lists

    for dimension in (1, 2):
        points = perturbed_lattice(12, alpha=0.3, seed=1, dimension=dimension)
        field = np.sin(2 * np.pi * points[:, 0])
        for periodic in (True, False):
            inside = points if periodic else points + 0.5 / 12  # cell-centred: inside the bounded box
            for method in METHODS:
                operators = build_operators(inside, r_e=3.1 / 12, method=method,
                                            box=Box.unit(dimension, periodic=periodic))
                operators.apply_gradient(field)
                _ = operators.laplacian @ field
            neighbour_lists(inside, 3.1 / 12, Box.unit(dimension, periodic=periodic))
    options = [{"--diffusion": method, "--scheme": scheme, "--face-interpolation": interpolation}
               for method in METHODS for scheme in SCHEMES for interpolation in INTERPOLATIONS]
    for name, mesh in (("cavity", 8), ("step", 4)):
        spec = REGISTRY[name]
        for values in options if name == "cavity" else options[:: len(SCHEMES) * len(INTERPOLATIONS)]:
            case, settings = spec.build({"--mesh": mesh, **values})
            stepper, state = spec.setup(case, settings)
            for _ in range(2):
                stepper.advance(state)


def _cpm_runs() -> None:
    from partflow.cases.cpm_interactions import INTERACTION_CASES, run_interaction
    from partflow.cases.cpm_scalar import METHODS, SCALAR_CASES, run_scalar_case, sine_mass_drift
    from partflow.cases.cpm_systems import SHOCK_TUBES, run_shock_tube
    from partflow.cases.cpm_water_hammer import run_valve

    for method in METHODS:
        record = 4 if method == "cpm" else 0  # the command line records CPM trajectories
        for name in SCALAR_CASES:
            run_scalar_case(name, method, 9, samples=50, record=record)
        for tube in SHOCK_TUBES:
            run_shock_tube(tube, method, 9, t_end=0.05, samples=50, record=record)
        for name in INTERACTION_CASES:
            run_interaction(name, method, 9, samples=50, record=record)
        for system in ("linear", "isothermal"):
            run_valve(method, 9, system=system, t_end=0.3, sample_interval=0.1, record=record)
    sine_mass_drift(9, t_end=0.05)


def _fv_runs() -> None:
    from partflow.fv.cavity import solve_cavity_fv

    solve_cavity_fv(8, 100.0, t_end=0.05)


def _transport_runs() -> None:
    from partflow.transport import INTEGRATORS, Box, Cloud, ParticleTransport, smith_hutton, solid_body_rotation

    for field in (solid_body_rotation(), smith_hutton()):
        field(np.zeros(2), np.full(2, 0.5))
        for method in INTEGRATORS:  # the third particle leaves, which calls the exit bisection
            cloud = Cloud.at(np.array([0.5, 0.6, 0.95]), np.array([0.6, 0.5, 0.5]), lambda x, y: x)
            ParticleTransport(field, Box(0.0, 1.0, 0.0, 1.0), method, 0.05).advance(cloud, 4)


RUNS: dict[str, Callable[[], None]] = {"mppm": _mppm_runs, "cpm": _cpm_runs, "fv": _fv_runs,
                                       "transport": _transport_runs}


@dataclass
class GroupWarmup:
    """What warming up one kernel group took."""

    group: str
    seconds: float
    jit_seconds: float
    kernels: int
    uncalled: list[str]


def warm_up(group: str) -> GroupWarmup:
    """Run the group's warm-up runs; record the JIT time where the group's cache was cold."""
    cold = bool(kernels.cold_packages(group))
    started = time.perf_counter()
    with compile_seconds() as jit:
        RUNS[group]()
    seconds = time.perf_counter() - started
    if cold:
        kernels.record_seconds(group, jit.seconds)
    found = kernels.group_kernels(group)
    # A kernel that only other kernels call gets no signature of its own when its callers load from the
    # cache (their cached code holds it); it was compiled, and cached, with them.
    uncalled = [f"{k.py_func.__module__}.{k.py_func.__name__}" for k in found
                if not k.signatures and not kernels.is_cached(k)]
    return GroupWarmup(group, seconds, jit.seconds, len(found), uncalled)


def warmup_command(args: object = None) -> int:
    """``partflow warmup``: warm every group up and print one line per group and a total."""
    total = 0.0
    for group in kernels.GROUPS:
        result = warm_up(group)
        total += result.seconds
        ready = result.kernels - len(result.uncalled)
        print(f"warmup {group}: {ready} of {result.kernels} kernels compiled or loaded in {result.seconds:.1f} s "
              f"(JIT {result.jit_seconds:.1f} s)"
              + (f"; not called by the warm-up runs: {', '.join(result.uncalled)}" if result.uncalled else ""))
    print(f"warmup: {total:.1f} s")
    return 0
