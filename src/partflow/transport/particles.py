"""Particles that carry a scalar along the exact paths of a prescribed velocity field (Hwang's slides
"Pure convection"; "Lagrangean treatment on convection term" of "Merits of particle method").

A particle's value never changes: ``D phi / Dt = 0`` holds along ``dx/dt = u(x)``, so the only error
of the carried field is the path error of the time integrator (:mod:`partflow.transport.integrators`).
Particles move in the box ``[x0, x1] x [y0, y1]``; one that reaches the boundary (an outlet, where
``u . n > 0``) stops there and leaves the cloud, with its exit point and time kept in :class:`Exits`.
An :class:`Inlet` segment seeds a row of particles carrying the inlet value at chosen steps.
Each particle keeps its start point and start time, so its value can be checked against the initial
(or inlet) field where it started.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.transport.fields import VelocityField
from partflow.transport.impl import paths
from partflow.transport.integrators import Integrator, integrator
from partflow.validation import check_finite_array, check_integer, check_real

ScalarFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Box:
    """The rectangle ``[x_min, x_max] x [y_min, y_max]`` the particles move in."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    def __post_init__(self) -> None:
        for name in ("x_min", "x_max", "y_min", "y_max"):
            check_real(name, getattr(self, name))
        if not (self.x_min < self.x_max and self.y_min < self.y_max):
            raise InvalidArgumentError(f"box = ({self.x_min:g}, {self.x_max:g}) x ({self.y_min:g}, {self.y_max:g}) "
                                       "must have x_min < x_max and y_min < y_max")

    def as_array(self) -> np.ndarray:
        return np.array([self.x_min, self.x_max, self.y_min, self.y_max])

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Whether each point lies in the closed box."""
        return (x >= self.x_min) & (x <= self.x_max) & (y >= self.y_min) & (y <= self.y_max)


@dataclass
class Cloud:
    """Particle positions, carried values, start points and start times (one entry per particle)."""

    x: np.ndarray
    y: np.ndarray
    phi: np.ndarray
    x_start: np.ndarray
    y_start: np.ndarray
    t_start: np.ndarray

    @classmethod
    def at(cls, x: np.ndarray, y: np.ndarray, value: ScalarFunction, time: float = 0.0) -> Cloud:
        """Particles at ``(x, y)`` carrying ``value(x, y)``, started at ``time``."""
        xs = check_finite_array("x", x, ndim=1)
        ys = check_finite_array("y", y, shape=xs.shape)
        phi = check_finite_array("value(x, y)", value(xs, ys), shape=xs.shape)
        return cls(xs.copy(), ys.copy(), phi, xs.copy(), ys.copy(), np.full(xs.size, float(time)))

    @classmethod
    def empty(cls) -> Cloud:
        return cls(*(np.empty(0) for _ in range(6)))

    def __len__(self) -> int:
        return int(self.x.size)

    def select(self, keep: np.ndarray) -> Cloud:
        return Cloud(*(getattr(self, k)[keep] for k in _CLOUD_FIELDS))

    def joined(self, other: Cloud) -> Cloud:
        return Cloud(*(np.concatenate([getattr(self, k), getattr(other, k)]) for k in _CLOUD_FIELDS))


_CLOUD_FIELDS = ("x", "y", "phi", "x_start", "y_start", "t_start")


@dataclass
class Exits:
    """The particles that left: the cloud entries at their exit point, and the exit times."""

    cloud: Cloud
    time: np.ndarray

    def joined(self, other: Exits) -> Exits:
        return Exits(self.cloud.joined(other.cloud), np.concatenate([self.time, other.time]))


@dataclass(frozen=True)
class Inlet:
    """``count`` particles at the midpoints of ``count`` equal parts of the segment ``start``-``end``
    (on the boundary of the box), carrying ``value(x, y)``."""

    start: tuple[float, float]
    end: tuple[float, float]
    count: int
    value: ScalarFunction

    def __post_init__(self) -> None:
        check_finite_array("start", self.start, shape=(2,))
        check_finite_array("end", self.end, shape=(2,))
        check_integer("count", self.count, minimum=1)
        if tuple(self.start) == tuple(self.end):
            raise InvalidArgumentError(f"inlet start = end = {tuple(self.start)}: the segment has no length")

    def seed(self, time: float) -> Cloud:
        """The inlet row at ``time``."""
        s = (np.arange(self.count) + 0.5) / self.count
        x = self.start[0] + s * (self.end[0] - self.start[0])
        y = self.start[1] + s * (self.end[1] - self.start[1])
        return Cloud.at(x, y, self.value, time)


class ParticleTransport:
    """Advance particles through ``field`` in ``box`` with ``integrator`` (a name or an
    :class:`Integrator`) and the fixed step ``dt``."""

    def __init__(self, field: VelocityField, box: Box, method: str | Integrator, dt: float) -> None:
        if not isinstance(field, VelocityField):
            raise InvalidArgumentError(f"field must be a VelocityField, got {type(field).__name__}")
        if not isinstance(box, Box):
            raise InvalidArgumentError(f"box must be a Box, got {type(box).__name__}")
        self.field = field
        self.box = box
        self.integrator = method if isinstance(method, Integrator) else integrator(method)
        self.dt = check_real("dt", dt, low=0.0, low_open=True)
        self._a, self._b = self.integrator.tableau()

    def advance(self, cloud: Cloud, steps: int, time: float = 0.0) -> tuple[Cloud, Exits]:
        """``steps`` steps from ``time``: the particles still inside, and those that left (at their exit)."""
        check_integer("steps", steps, minimum=0)
        outside = ~self.box.contains(cloud.x, cloud.y)
        if outside.any():
            first = int(np.flatnonzero(outside)[0])
            raise InvalidArgumentError(f"particle {first} at ({cloud.x[first]:g}, {cloud.y[first]:g}) is outside "
                                       f"the box {self.box}")
        moved = Cloud(*(getattr(cloud, k).copy() for k in _CLOUD_FIELDS))
        exit_time = np.full(len(moved), -1.0)
        paths.advance(self.field.kind, self.field.params(), self._a, self._b, self.box.as_array(), self.dt,
                      int(steps), moved.x, moved.y, exit_time)
        gone = exit_time >= 0.0
        return moved.select(~gone), Exits(moved.select(gone), time + exit_time[gone])

    def run(self, cloud: Cloud, steps: int, *, inlet: Inlet | None = None, emit_every: int = 1,
            time: float = 0.0) -> tuple[Cloud, Exits]:
        """``steps`` steps from ``time``; with an ``inlet``, a new inlet row joins the cloud before every
        ``emit_every``-th step (the first included)."""
        check_integer("steps", steps, minimum=0)
        check_integer("emit_every", emit_every, minimum=1)
        if inlet is None:
            return self.advance(cloud, steps, time)
        exits = Exits(Cloud.empty(), np.empty(0))
        done = 0
        while done < steps:
            cloud = cloud.joined(inlet.seed(time + done * self.dt))
            chunk = min(emit_every, steps - done)
            cloud, left = self.advance(cloud, chunk, time + done * self.dt)
            exits = exits.joined(left)
            done += chunk
        return cloud, exits
