"""Prescribed-velocity particle transport: a scalar carried along exact paths of a divergence-free field,
the paths integrated by an explicit Runge-Kutta strategy (Hwang's slides "Pure convection"). A neutral layer:
it imports no method (mppm, cpm, fv); the finite-volume advection that it is compared with shares only the
velocity fields of :mod:`partflow.transport.fields`."""

from partflow.transport.fields import VelocityField, smith_hutton, solid_body_rotation, uniform
from partflow.transport.integrators import EULER, HEUN, INTEGRATORS, RK4, Integrator, integrator
from partflow.transport.particles import Box, Cloud, Exits, Inlet, ParticleTransport

__all__ = [
    "EULER", "HEUN", "INTEGRATORS", "RK4", "Box", "Cloud", "Exits", "Inlet", "Integrator", "ParticleTransport",
    "VelocityField", "integrator", "smith_hutton", "solid_body_rotation", "uniform",
]
