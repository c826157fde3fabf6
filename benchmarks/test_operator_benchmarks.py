"""Neighbour search, PS and SD assembly and application in 2-D at 1e4, 1e5 and 1e6 particles."""

import numpy as np
import pytest

from benchmarks.conftest import SIDES, cloud
from partflow.operators import build_operators, neighbour_lists


def _rounds(side: int) -> int:
    return 3 if side >= 1000 else 7


@pytest.mark.parametrize("side", SIDES, ids=lambda s: f"n{s * s}")
def test_neighbour_search(benchmark, side, threads):
    pts, r_e, box = cloud(side)
    neighbour_lists(pts, r_e, box)
    indptr, _ = benchmark.pedantic(neighbour_lists, args=(pts, r_e, box), rounds=_rounds(side), warmup_rounds=1)
    benchmark.extra_info.update(particles=pts.shape[0], threads=threads, neighbours=float(np.diff(indptr).mean()),
                                operation="neighbour search")


@pytest.mark.parametrize("method", ["ps", "sd"])
@pytest.mark.parametrize("side", SIDES, ids=lambda s: f"n{s * s}")
def test_laplacian_assembly_and_one_application(benchmark, side, method, threads):
    """Build the Laplacian (neighbour search included) and apply it once: one diffusion evaluation."""
    pts, r_e, box = cloud(side)
    phi = np.sin(2 * np.pi * pts[:, 0])

    def assemble_and_apply():
        ops = build_operators(pts, r_e, method=method, box=box, gradient=False)
        return ops.laplacian @ phi

    assemble_and_apply()
    benchmark.pedantic(assemble_and_apply, rounds=_rounds(side), warmup_rounds=1)
    benchmark.extra_info.update(particles=pts.shape[0], threads=threads, method=method,
                                operation="laplacian assembly + 1 application")


@pytest.mark.parametrize("method", ["ps", "sd"])
@pytest.mark.parametrize("side", SIDES, ids=lambda s: f"n{s * s}")
def test_full_assembly(benchmark, side, method, threads):
    """Gradient and Laplacian together (neighbour search included)."""
    pts, r_e, box = cloud(side)
    build_operators(pts, r_e, method=method, box=box)
    benchmark.pedantic(build_operators, args=(pts, r_e), kwargs={"method": method, "box": box},
                       rounds=_rounds(side), warmup_rounds=1)
    benchmark.extra_info.update(particles=pts.shape[0], threads=threads, method=method,
                                operation="gradient + laplacian assembly")


@pytest.mark.parametrize("method", ["ps", "sd"])
@pytest.mark.parametrize("side", SIDES, ids=lambda s: f"n{s * s}")
def test_laplacian_application(benchmark, side, method):
    """One sparse mat-vec with an assembled Laplacian (scipy, single-threaded)."""
    pts, r_e, box = cloud(side)
    lap = build_operators(pts, r_e, method=method, box=box, gradient=False).laplacian
    phi = np.sin(2 * np.pi * pts[:, 0])
    benchmark.pedantic(lap.dot, args=(phi,), rounds=20, warmup_rounds=2)
    benchmark.extra_info.update(particles=pts.shape[0], threads=1, method=method, operation="laplacian application",
                                nonzeros=int(lap.nnz))
