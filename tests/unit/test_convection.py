"""Prescribed-velocity particle transport (partflow.transport), the exact pure-convection solutions and the
2-D MUSCL advection (partflow.fv.advection2d)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import ellipk

from partflow.convergence import observed_order
from partflow.errors import InvalidArgumentError
from partflow.exact.convection import (
    cell_averages,
    rotated,
    slotted_disk,
    smith_hutton_field,
    smith_hutton_inlet,
    smith_hutton_outlet,
    smooth_bump,
)
from partflow.fv.advection2d import MUSCLAdvection
from partflow.transport import (
    INTEGRATORS,
    Box,
    Cloud,
    Inlet,
    ParticleTransport,
    integrator,
    smith_hutton,
    solid_body_rotation,
    uniform,
)

UNIT = Box(0.0, 1.0, 0.0, 1.0)


def _ones(x, y):
    return np.ones_like(x)


@pytest.mark.parametrize("name", list(INTEGRATORS))
def test_a_uniform_field_moves_particles_exactly_and_they_leave_on_the_boundary(name):
    transport = ParticleTransport(uniform(1.0, 0.5), UNIT, name, 0.07)
    cloud = Cloud.at(np.array([0.1, 0.2]), np.array([0.1, 0.0]), lambda x, y: x + 10 * y)
    inside, exits = transport.advance(cloud, 5)
    assert np.allclose(inside.x, [0.1 + 0.35, 0.2 + 0.35], atol=1e-14)
    assert np.allclose(inside.y, [0.1 + 0.175, 0.175], atol=1e-14)
    assert len(exits.cloud) == 0
    inside, exits = transport.advance(inside, 20, time=0.35)
    assert len(inside) == 0
    # x reaches 1 first: after 0.9 and 0.8 time units from the start
    assert np.allclose(np.sort(exits.time), [0.8, 0.9], atol=1e-12)
    assert np.allclose(exits.cloud.x, 1.0, atol=1e-12)
    assert np.allclose(exits.cloud.phi, exits.cloud.x_start + 10 * exits.cloud.y_start, rtol=0, atol=0)


def test_rk4_follows_the_exact_rotation():
    transport = ParticleTransport(solid_body_rotation(), UNIT, "rk4", 1.0 / 400)
    x = np.array([0.5, 0.7, 0.3])
    y = np.array([0.8, 0.5, 0.4])
    inside, _ = transport.advance(Cloud.at(x, y, _ones), 100)  # a quarter turn
    ex, ey = rotated(x, y, np.pi / 2)
    assert np.allclose(inside.x, ex, atol=1e-9) and np.allclose(inside.y, ey, atol=1e-9)


@pytest.mark.parametrize("name, steps", [("euler", (800, 1600, 3200)), ("heun", (50, 100, 200)),
                                         ("rk4", (25, 50, 100))])
def test_one_turn_position_error_converges_at_the_integrator_order(name, steps):
    errors = []
    for n in steps:
        transport = ParticleTransport(solid_body_rotation(), UNIT, name, 1.0 / n)
        inside, _ = transport.advance(Cloud.at(np.array([0.5, 0.6]), np.array([0.75, 0.5]), _ones), n)
        errors.append(np.hypot(inside.x - inside.x_start, inside.y - inside.y_start).max())
    order = observed_order(1.0 / np.array(steps, dtype=float), np.array(errors))
    assert abs(order - INTEGRATORS[name].order) < 0.2


def test_smith_hutton_paths_leave_at_the_mirror_point_after_the_elliptic_time():
    x0 = np.array([-0.8, -0.5, -0.2])
    transport = ParticleTransport(smith_hutton(), Box(-1.0, 1.0, 0.0, 1.0), "rk4", 0.005)
    inside, exits = transport.advance(Cloud.at(x0, np.zeros(3), lambda x, y: smith_hutton_inlet(x)), 1000)
    assert len(inside) == 0
    order = np.argsort(exits.cloud.x_start)
    assert np.allclose(exits.cloud.x[order], -x0, atol=1e-9)
    assert np.allclose(exits.time[order], ellipk(x0**2), atol=1e-7)
    assert np.allclose(exits.cloud.phi[order], smith_hutton_outlet(-x0), atol=1e-8)


def test_inlet_rows_join_and_exits_keep_their_own_values():
    inlet = Inlet((0.0, 0.0), (1.0, 0.0), 4, lambda x, y: 3.0 * x)
    transport = ParticleTransport(uniform(0.0, 1.0), UNIT, "heun", 0.1)
    cloud, exits = transport.run(Cloud.empty(), 20, inlet=inlet, emit_every=2)
    assert len(cloud) + len(exits.cloud) == 10 * 4  # a row before every second step
    assert np.allclose(exits.time - exits.cloud.t_start, 1.0, atol=1e-12)  # u = 1 across a unit height
    assert np.allclose(np.sort(np.unique(exits.cloud.t_start)), 0.2 * np.arange(6), atol=1e-12)
    for part in (cloud, exits.cloud):
        assert np.array_equal(part.phi, 3.0 * part.x_start)
    assert np.allclose(np.unique(np.round(exits.cloud.x, 12)), (np.arange(4) + 0.5) / 4)


def test_fields_are_divergence_free():
    x, y = np.meshgrid(np.linspace(0.1, 0.9, 7), np.linspace(0.1, 0.9, 7))
    h = 1e-5
    for field in (uniform(0.3, -1.0), solid_body_rotation((0.4, 0.6), 2.0), smith_hutton()):
        div = (field(x + h, y)[0] - field(x - h, y)[0] + field(x, y + h)[1] - field(x, y - h)[1]) / (2 * h)
        assert np.abs(div).max() < 1e-8


def test_exact_smith_hutton_field_meets_the_inlet_and_the_outlet():
    x = np.linspace(0.0, 1.0, 11)
    assert np.allclose(smith_hutton_field(-x, 0.0 * x), smith_hutton_inlet(-x), atol=1e-14)
    assert np.allclose(smith_hutton_field(x, 0.0 * x), smith_hutton_outlet(x), atol=1e-14)
    assert slotted_disk(0.5, 0.7) == 0.0 and slotted_disk(0.4, 0.75) == 1.0 and slotted_disk(0.5, 0.88) == 1.0
    assert smooth_bump(0.5, 0.7) == 1.0 and smooth_bump(0.5, 0.96) == 0.0


def test_fv_keeps_a_constant_and_conserves_mass_on_a_periodic_box():
    fv = MUSCLAdvection(uniform(1.0, 0.5), (0.0, 1.0, 0.0, 1.0), 16, 12, periodic=True)
    assert np.allclose(fv.run(np.full((12, 16), 2.5), 0.3).phi, 2.5, atol=1e-13)
    phi0 = cell_averages(smooth_bump, (0.0, 1.0, 0.0, 1.0), 16, 12, 4)
    run = fv.run(phi0, 0.3)
    assert abs(run.phi.sum() - phi0.sum()) < 1e-12 * phi0.sum()
    closed = MUSCLAdvection(solid_body_rotation(), (0.0, 1.0, 0.0, 1.0), 16, 16, inflow=lambda x, y: 0 * x + 2.5)
    assert np.allclose(closed.run(np.full((16, 16), 2.5), 0.25).phi, 2.5, atol=1e-12)


def test_fromm_converges_at_second_order_on_a_periodic_sine():
    def sine(x, y):
        return np.sin(2 * np.pi * x) * np.cos(2 * np.pi * y)

    errors = []
    for n in (16, 32, 64):
        fv = MUSCLAdvection(uniform(1.0, 1.0), (0.0, 1.0, 0.0, 1.0), n, n, periodic=True, limiter="none")
        phi0 = cell_averages(sine, (0.0, 1.0, 0.0, 1.0), n, n, 4)
        errors.append(np.abs(fv.run(phi0, 1.0).phi - phi0).mean())
    assert abs(observed_order(1.0 / np.array([16, 32, 64]), np.array(errors)) - 2.0) < 0.2


def test_outflow_face_values_are_the_upwind_reconstruction():
    fv = MUSCLAdvection(uniform(1.0, 0.0), (0.0, 1.0, 0.0, 1.0), 8, 4, inflow=lambda x, y: 0 * x + 7.0)
    phi = np.tile(np.arange(8.0), (4, 1))  # linear in x: slope 1 per cell
    assert np.allclose(fv.boundary_face_values(phi, "right"), 7.5)
    assert np.allclose(fv.boundary_face_values(phi, "left"), 7.0)  # the inflow value


@pytest.mark.parametrize("call, message", [
    (lambda: ParticleTransport(uniform(1, 0), UNIT, "heun", 0.0), "dt = 0"),
    (lambda: ParticleTransport(uniform(1, 0), UNIT, "rk3", 0.1), "integrator = 'rk3'"),
    (lambda: integrator("midpoint"), "integrator = 'midpoint'"),
    (lambda: Box(1.0, 0.0, 0.0, 1.0), "x_min < x_max"),
    (lambda: solid_body_rotation(period=0.0), "period = 0"),
    (lambda: Inlet((0, 0), (1, 0), 0, _ones), "count = 0"),
    (lambda: Inlet((0, 0), (0, 0), 2, _ones), "no length"),
    (lambda: ParticleTransport(uniform(1, 0), UNIT, "euler", 0.1).advance(
        Cloud.at(np.array([1.5]), np.array([0.5]), _ones), 1), "outside the box"),
    (lambda: ParticleTransport(uniform(1, 0), UNIT, "euler", 0.1).advance(Cloud.empty(), -1), "steps = -1"),
    (lambda: MUSCLAdvection(uniform(1, 0), (0, 1, 0, 1), 1, 4, periodic=True), "nx = 1"),
    (lambda: MUSCLAdvection(uniform(1, 0), (0, 1, 0, 1), 4, 4, periodic=True, limiter="superbee"), "limiter"),
    (lambda: MUSCLAdvection(uniform(1, 0), (0, 1, 0, 1), 4, 4), "inflow must be given"),
    (lambda: MUSCLAdvection(uniform(1, 0), (0, 1, 0, 1), 4, 4, periodic=True).run(np.zeros((4, 4)), 1.0, 1.5),
     "courant = 1.5"),
    (lambda: MUSCLAdvection(uniform(1, 0), (0, 1, 0, 1), 4, 4, periodic=True).run(np.zeros((3, 4)), 1.0),
     "phi0 has shape"),
    (lambda: MUSCLAdvection(uniform(0, 0), (0, 1, 0, 1), 4, 4, periodic=True), "velocity is zero"),
])
def test_bad_input_gives_one_line_errors(call, message):
    with pytest.raises(InvalidArgumentError) as error:
        call()
    assert message in str(error.value) and "\n" not in str(error.value)


def test_the_warmup_calls_every_transport_kernel():
    from partflow import warmup

    result = warmup.warm_up("transport")
    assert result.kernels >= 4 and result.uncalled == []
