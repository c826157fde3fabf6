"""Characteristic particle method (CPM) for 1-D hyperbolic problems (seed slides from
"Characteristic particle method (CPM)" on): scalar laws in :mod:`partflow.cpm.scalar`, systems in
characteristic form in :mod:`partflow.cpm.system_cpm` (the laws themselves live in :mod:`partflow.systems`; Riemann
waves as particles in :mod:`partflow.cpm.waves`), boundary conditions in
:mod:`partflow.cpm.boundaries`, the seed's cases in :mod:`partflow.cpm.cases` and
:mod:`partflow.cpm.water_hammer_cases`, shock interactions in :mod:`partflow.cpm.interaction_cases`."""

from partflow.cpm.boundaries import (
    FreeBoundary,
    HeadBoundary,
    VelocityBoundary,
    closed_end,
    constant_head,
    periodic_head,
    valve_closure,
)
from partflow.cpm.scalar import ScalarCPM, Trajectory, sample_particles
from partflow.cpm.system_cpm import ShockParticle, SystemCPM, SystemTrajectory
from partflow.cpm.waves import Wave, boundary_wave, make_wave, riemann_waves

__all__ = [
    "FreeBoundary",
    "HeadBoundary",
    "ScalarCPM",
    "ShockParticle",
    "SystemCPM",
    "SystemTrajectory",
    "Trajectory",
    "VelocityBoundary",
    "Wave",
    "boundary_wave",
    "closed_end",
    "constant_head",
    "make_wave",
    "periodic_head",
    "riemann_waves",
    "sample_particles",
    "valve_closure",
]
