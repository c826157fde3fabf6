"""Benchmark fixtures: thread-count control and particle clouds cached per size.

numba's OpenMP threading layer (libgomp) lets idle workers spin for a while between parallel regions
before they sleep, unless ``OMP_WAIT_POLICY`` says otherwise. The suite runs with whatever the
environment sets (``nox -s benchmarks`` runs it with libgomp's default, then the full steps once more
with ``PASSIVE``, sleeping workers, partflow's default and the better choice when other jobs share the
cores: ``benchmarks/threading_table.py``); every threaded
benchmark records the policy in its ``extra_info`` ("default" when unset).
"""

import os
from functools import lru_cache

import numba
import numpy as np
import pytest

from partflow.arrangements import perturbed_lattice
from partflow.operators import Box

#: Particle counts of the operator benchmarks (1e4, 1e5, 1e6 particles: n_C^2 with n_C = 100, 316, 1000).
SIDES = (100, 316, 1000)
#: r_e = 3.1 spacings gives about 30 neighbours per particle in 2-D.
R_E_FACTOR = 3.1


@lru_cache(maxsize=4)
def cloud(side: int) -> tuple[np.ndarray, float, Box]:
    """The alpha = 0.3 perturbed lattice (seed 1), its r_e and the periodic unit square."""
    return perturbed_lattice(side, 0.3, 1, 2), R_E_FACTOR / side, Box.unit(2, periodic=True)


@pytest.fixture(params=[1, 2], ids=lambda t: f"threads{t}")
def threads(request, benchmark):
    """Run the benchmark with 1 and with 2 numba threads (capped at what the machine has)."""
    wanted = min(request.param, numba.config.NUMBA_NUM_THREADS)
    if wanted < request.param:
        pytest.skip(f"only {numba.config.NUMBA_NUM_THREADS} numba thread(s) available")
    previous = numba.get_num_threads()
    numba.set_num_threads(wanted)
    benchmark.extra_info["omp_wait_policy"] = os.environ.get("OMP_WAIT_POLICY") or "default"
    yield wanted
    numba.set_num_threads(previous)
