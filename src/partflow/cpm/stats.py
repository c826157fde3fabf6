"""Event counters of the scalar and system CPM runs (Hwang's slide "Particle Management" and "Shock Particle")."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class CPMStats:
    """Counters both CPM variants keep: time steps, particle-updates (particles advanced, summed over
    the steps), midpoint additions, merges, shock particles created and particles absorbed by them."""

    steps: int = 0
    particle_updates: int = 0
    additions: int = 0
    merges: int = 0
    shocks_created: int = 0
    absorbed: int = 0
