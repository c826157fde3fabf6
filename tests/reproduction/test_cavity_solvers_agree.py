"""Reproduction: two independent cavity solvers agree (MAC time marching and the steady Newton reference)."""

import numpy as np
import pytest

from partflow.fv.cavity import solve_cavity_fv
from partflow.fv.steady_cavity import continue_in_reynolds
from partflow.mppm.diagnostics import face_velocity_at
from partflow.verification.studies.cavity_reference import extrapolate

pytestmark = pytest.mark.reproduction

POINTS = np.linspace(0.1, 0.9, 9)


def test_fv_converges_to_the_extrapolated_newton_reference_at_second_order():
    steady = {n: continue_in_reynolds(n, [100.0])[100.0] for n in (64, 128, 256)}
    reference = extrapolate((64, 128, 256), {n: np.r_[r.centreline_u(POINTS), r.centreline_v(POINTS)]
                                            for n, r in steady.items()})
    errors = []
    for n in (16, 32):
        fv = solve_cavity_fv(n, 100.0, t_end=60.0, steady_tolerance=1e-7)
        u = face_velocity_at(fv.mesh, fv.u_face, fv.v_face, np.c_[np.full(POINTS.size, 0.5), POINTS])[0]
        v = face_velocity_at(fv.mesh, fv.u_face, fv.v_face, np.c_[POINTS, np.full(POINTS.size, 0.5)])[1]
        errors.append(np.abs(np.r_[u, v] - reference.value).max())
    assert reference.band.max() < 2e-3
    assert 1.6 < np.log2(errors[0] / errors[1]) < 2.4, errors
