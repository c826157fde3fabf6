"""Characteristic particle method (CPM) for 1-D hyperbolic problems (seed slides from
"Characteristic particle method (CPM)" on): scalar laws in :mod:`partflow.cpm.scalar`,
2x2 systems in characteristic form in :mod:`partflow.cpm.systems`."""

from partflow.cpm.scalar import BURGERS, ScalarCPM, ScalarLaw, Trajectory, linear_advection, sample_particles

__all__ = ["BURGERS", "ScalarCPM", "ScalarLaw", "Trajectory", "linear_advection", "sample_particles"]
