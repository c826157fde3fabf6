"""Reproduction: the seed's cavity claims at a small size (slides "Cavity flow")."""

import numpy as np
import pytest

from partflow.fv.cavity import solve_cavity_fv
from partflow.mppm.cavity import CavityCase, setup
from partflow.mppm.controller import run
from partflow.mppm.diagnostics import face_velocity_at
from partflow.mppm.solver import Settings
from partflow.verification.framework import read_reference

pytestmark = pytest.mark.reproduction


def ghia_re100():
    u, _ = read_reference("ghia1982_table1_u_vertical_centerline.csv")
    v, _ = read_reference("ghia1982_table2_v_horizontal_centerline.csv")
    ku = (u.y > 0) & (u.y < 1)
    kv = (v.x > 0) & (v.x < 1)
    return (np.c_[np.full(ku.sum(), 0.5), u.y[ku]], u.u_Re100[ku].to_numpy(),
            np.c_[v.x[kv], np.full(kv.sum(), 0.5)], v.v_Re100[kv].to_numpy())


def test_fv_reference_matches_ghia_at_re100_on_32_cells():
    pu, ug, pv, vg = ghia_re100()
    result = solve_cavity_fv(32, 100.0, t_end=60.0, steady_tolerance=1e-5)
    u = face_velocity_at(result.mesh, result.u_face, result.v_face, pu)[0]
    v = face_velocity_at(result.mesh, result.u_face, result.v_face, pv)[1]
    assert max(np.abs(u - ug).max(), np.abs(v - vg).max()) < 0.01


def test_sd_is_closer_to_ghia_than_ps_at_re100():
    pu, ug, pv, vg = ghia_re100()
    worst = {}
    for method in ("ps", "sd"):
        stepper, state = setup(CavityCase(100.0, 16, particles_per_cell=2), Settings(diffusion=method))
        run(stepper, state, 5.0)
        u = stepper.sample(pu, state.positions, state.velocities)[:, 0]
        v = stepper.sample(pv, state.positions, state.velocities)[:, 1]
        worst[method] = max(np.abs(u - ug).max(), np.abs(v - vg).max())
    assert worst["sd"] < worst["ps"]
