"""CPM benchmarks: the scalar numba loop rate (particle-updates per second, one thread) and CPU time
versus L1 error for CPM, UD and Van Leer on the Burgers step and the three shock tubes."""

import numba
import numpy as np
import pytest

from partflow.cases.cpm_scalar import run_scalar_case
from partflow.cases.cpm_systems import run_shock_tube
from partflow.cpm import ScalarCPM, sample_particles
from partflow.systems.scalar import BURGERS

LOOP_PARTICLES = 20_000


def _step_solver():
    x, u, shocks = sample_particles(BURGERS, lambda x: np.where(x < -0.5, 1.0, 0.5), -1.0, 1.0, LOOP_PARTICLES,
                                    jumps=[-0.5])
    spacing = 2.0 / LOOP_PARTICLES
    return (ScalarCPM(BURGERS, x, u, x_left=-1.0, x_right=1.0, add_spacing=1.5 * spacing, shocks=shocks,
                      inflow_left=1.0, dt_max=0.5 * spacing),), {}


def test_scalar_cpm_loop_rate(benchmark):
    """Target: >= 20 M particle-updates per second per core (numba, one thread). Under
    ``--benchmark-disable`` the loop runs once untimed (``benchmark.stats`` is then ``None``) and no
    rate is recorded."""
    previous = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        warm, = _step_solver()[0]
        warm.advance(1e-3)
        solvers = []

        def setup():
            args, kwargs = _step_solver()
            solvers.append(args[0])
            return args, kwargs

        benchmark.pedantic(lambda solver: solver.advance(0.02), setup=setup, rounds=5, warmup_rounds=0)
    finally:
        numba.set_num_threads(previous)
    updates = solvers[-1].stats.particle_updates
    assert updates > LOOP_PARTICLES  # the loop ran: at least one step over every particle
    benchmark.extra_info.update(particles=LOOP_PARTICLES, particle_updates=updates, threads=1,
                                operation="scalar CPM loop")
    if benchmark.stats is not None:
        benchmark.extra_info["rate_M_per_s"] = updates / benchmark.stats.stats.median / 1e6


CASES = [("step", "cpm", 9), ("step", "upwind", 200), ("step", "upwind", 800), ("step", "vanleer", 200),
         ("step", "vanleer", 800)]
TUBES = [(tube, method, size) for tube in ("tube1", "tube2", "tube3")
         for method, size in (("cpm", 11), ("upwind", 200), ("upwind", 800), ("vanleer", 200), ("vanleer", 800))]


def _cpu_versus_l1(benchmark, runner, case: str, method: str, size: int) -> None:
    """Time one solve (after an untimed compile/warm-up run) and record its L1 error and size."""
    result = runner(case, method, size, samples=2000)
    benchmark.pedantic(runner, args=(case, method, size), kwargs={"samples": 2000}, rounds=3, warmup_rounds=0)
    benchmark.extra_info.update(case=case, method=method, size=result.size, l1=result.l1, threads=1,
                                operation="cpu versus l1")


@pytest.mark.parametrize("case,method,size", CASES, ids=lambda v: str(v))
def test_burgers_step_cpu_versus_l1(benchmark, case, method, size):
    _cpu_versus_l1(benchmark, run_scalar_case, case, method, size)


@pytest.mark.parametrize("tube,method,size", TUBES, ids=lambda v: str(v))
def test_shock_tube_cpu_versus_l1(benchmark, tube, method, size):
    _cpu_versus_l1(benchmark, run_shock_tube, tube, method, size)
