"""Characteristic particle method (CPM) for 1-D hyperbolic problems (Hwang's slides from
"Characteristic particle method (CPM)" on): scalar laws in :mod:`partflow.cpm.scalar`, systems in
characteristic form in :mod:`partflow.cpm.system_cpm` (the laws themselves live in :mod:`partflow.systems`; Riemann
waves as particles in :mod:`partflow.cpm.waves`), boundary conditions in
:mod:`partflow.cpm.boundaries`, LWR traffic on the Burgers particles in :mod:`partflow.cpm.traffic`. The
seed's cases, which run the CPM beside the finite-volume baselines, live in the case layer above both
methods (:mod:`partflow.cases`, the ``cpm_*`` modules); this package imports no other method."""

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
