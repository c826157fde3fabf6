"""Properties of the prescribed-velocity particle transport over random data: in a uniform field every
integrator is exact, so a particle leaves where and when the straight line meets the box, on its boundary,
with its own value; a rotation keeps particles inside its inscribed disk at the distance from the centre up
to the integrator's error."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from partflow.transport import INTEGRATORS, Box, Cloud, ParticleTransport, solid_body_rotation, uniform

unit = st.floats(0.05, 0.95)
speeds = st.floats(-2.0, 2.0).filter(lambda s: abs(s) > 0.05)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(list(INTEGRATORS)), unit, unit, speeds, speeds, st.floats(0.01, 0.2))
def test_uniform_paths_leave_where_the_line_meets_the_box(name, x, y, u, v, dt):
    box = Box(0.0, 1.0, 0.0, 1.0)
    transport = ParticleTransport(uniform(u, v), box, name, dt)
    # time to the first wall: the smallest positive crossing time of x and of y; the run goes two steps
    # past it (a particle that lands exactly on the boundary at the last step has not left yet)
    t_exit = min((1.0 - x) / u if u > 0 else -x / u, (1.0 - y) / v if v > 0 else -y / v)
    steps = int(np.ceil(t_exit / dt)) + 2
    inside, exits = transport.advance(Cloud.at(np.array([x]), np.array([y]), lambda a, b: 3 * a - b), steps)
    assert len(inside) == 0 and len(exits.cloud) == 1
    assert abs(exits.time[0] - t_exit) < 1e-12 * (1 + t_exit / dt)
    left = exits.cloud
    assert abs(left.x[0] - (x + u * t_exit)) < 1e-11 and abs(left.y[0] - (y + v * t_exit)) < 1e-11
    margin = min(left.x[0], 1 - left.x[0], left.y[0], 1 - left.y[0])
    assert -1e-12 < margin < 1e-11  # on the boundary
    assert left.phi[0] == 3 * x - y


@settings(max_examples=40, deadline=None)
@given(st.floats(0.0, 0.45), st.floats(0.0, 2 * np.pi), st.integers(100, 400))
def test_rk4_rotation_keeps_the_distance_from_the_centre(radius, angle, steps):
    x, y = 0.5 + radius * np.cos(angle), 0.5 + radius * np.sin(angle)
    transport = ParticleTransport(solid_body_rotation(), Box(0.0, 1.0, 0.0, 1.0), "rk4", 1.0 / steps)
    inside, exits = transport.advance(Cloud.at(np.array([x]), np.array([y]), lambda a, b: a), steps)
    assert len(exits.cloud) == 0
    assert abs(np.hypot(inside.x[0] - 0.5, inside.y[0] - 0.5) - radius) < 10 * (2 * np.pi / steps) ** 4 * radius + 1e-14
