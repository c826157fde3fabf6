"""Exact solutions of the LWR traffic model ``rho_t + f(rho)_x = 0``, ``f = u_max rho (1 - rho/rho_max)``
(Hwang's slide "Traffic flow (LWR model)"), built from the characteristics in ``rho`` and the Lax-Oleinik
(Newell) formula; they share no code with the CPM, the Burgers exact solutions or the flux of
:mod:`partflow.systems.traffic` (the flux is written out here again).

*Sine* (the slide's ``rho(x, 0) = sin[(x - x_L) pi/(x_R - x_L)]``, in units of ``rho_max``: amplitude
``A = rho_max`` by default) on ``[x_L, x_R]`` with an empty road entering at ``x_L`` (``rho = 0``, the
slide's value there) and free outflow at ``x_R`` (every characteristic there leaves: ``f' > 0``). This
is the Cauchy problem with ``rho0 = 0`` outside ``[x_L, x_R]``. Before breaking
``rho(x, t) = rho0(x0)`` with ``x = x0 + f'(rho0(x0)) t`` (Brent root per point); the breaking time is
``t_b = -1/min d f'(rho0)/dx0 = rho_max (x_R - x_L)/(2 pi u_max A)``, at the foot ``x0 = x_L``, place
``x_b = x_L + u_max t_b``. After ``t_b`` a shock ``0 | rho_R`` runs from ``x_b``: with the vehicle count
``M(x, t) = int_{-inf}^x rho`` (``M_t + f(M_x) = 0``), Lax-Oleinik gives
``M(x, t) = max_y [M0(y) - t L((x - y)/t)]``, ``L(q) = max_r (f(r) - r q)``. Left of the shock no vehicle
(``M = 0``); right of it the maximiser is the foot ``y`` of the characteristic through ``x`` on the branch
where ``x0 -> x0 + f'(rho0(x0)) t`` increases (``x0 >= c(t)``, ``cos(pi (c - x_L)/(x_R - x_L)) = t_b/t``),
where ``L(f'(r)) = f(r) - r f'(r) = u_max r^2/rho_max``. The shock is where the two values meet: its
right foot ``b`` solves ``M0(b) = t u_max rho0(b)^2/rho_max`` (Brent on ``[c, x_R]``) and
``x_s = b + f'(rho0(b)) t``. The vehicles on ``[x_L, x_R]`` are ``M(x_R, t)``.

*Red to green* (queue release): ``rho = rho_max`` on ``-L < x < 0``, 0 elsewhere, the light at 0 turning
green at ``t = 0``. The fan ``rho = rho_max/2 (1 - x/(u_max t))`` opens on ``|x| < u_max t``; the queue's
tail (a standing shock ``0 | rho_max`` at ``-L``) stays until the fan reaches it at ``t = L/u_max``; then it
moves with ``dx_s/dt = u_max (1 - (0 + rho_R)/rho_max) = (u_max + x_s/t)/2`` (``rho_R`` the fan's value at
``x_s``):
``x_s = u_max t - 2 sqrt(L u_max t)``. The tail is the last car of the queue (no vehicle behind it): it
passes the light when ``x_s = 0``, at the clearing time ``t_c = 4 L/u_max``. The same time from the vehicle
counts: the light sees ``rho = rho_max/2`` (flux ``u_max rho_max/4``) until then, so the
``rho_max L`` vehicles of the queue have passed it at ``t_c``.

*Green to red*: uniform flow ``rho_0 < rho_max`` meets a red light at ``x = 0`` (zero flux: the jam
``rho = rho_max`` ahead of it): a shock ``rho_0 | rho_max`` runs upstream at
``s = -f(rho_0)/(rho_max - rho_0)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from partflow.errors import InvalidArgumentError
from partflow.validation import check_finite_array, check_real

#: Brent's tolerances: absolute in x (relative to the domain's scale) and relative
_XTOL = 1e-15
_RTOL = 4.0 * float(np.finfo(float).eps)


def _check_model(u_max: float, rho_max: float) -> tuple[float, float]:
    return check_real("u_max", u_max, low=0.0, low_open=True), check_real("rho_max", rho_max, low=0.0, low_open=True)


@dataclass(frozen=True)
class SineTraffic:
    """The seed's sine density ``rho0 = A sin[(x - x_L) pi/(x_R - x_L)]`` on ``[x_L, x_R]`` (module docstring)."""

    x_left: float = 0.0
    x_right: float = 1.0
    u_max: float = 1.0
    rho_max: float = 1.0
    amplitude: float | None = None

    def __post_init__(self) -> None:
        check_real("x_left", self.x_left)
        check_real("x_right", self.x_right)
        if self.x_left >= self.x_right:
            raise InvalidArgumentError(f"x_left = {self.x_left:g} must be below x_right = {self.x_right:g}")
        _check_model(self.u_max, self.rho_max)
        if self.amplitude is not None:
            check_real("amplitude", self.amplitude, low=0.0, high=self.rho_max, low_open=True)

    @property
    def peak(self) -> float:
        return self.rho_max if self.amplitude is None else float(self.amplitude)

    @property
    def wavenumber(self) -> float:
        return math.pi / (self.x_right - self.x_left)

    def _speed(self, rho: np.ndarray | float) -> np.ndarray | float:
        return self.u_max * (1.0 - 2.0 * rho / self.rho_max)

    def initial(self, x: np.ndarray) -> np.ndarray:
        """``rho0(x)``: the sine on ``[x_L, x_R]``, 0 outside."""
        xq = np.asarray(x, dtype=float)
        inside = (xq >= self.x_left) & (xq <= self.x_right)
        return np.where(inside, self.peak * np.sin(self.wavenumber * (np.clip(xq, self.x_left, self.x_right)
                                                                     - self.x_left)), 0.0)

    def _initial_count(self, y: float) -> float:
        """``M0(y) = int_{x_L}^y rho0``."""
        z = min(max(y, self.x_left), self.x_right) - self.x_left
        return self.peak * (1.0 - math.cos(self.wavenumber * z)) / self.wavenumber

    def breaking(self) -> tuple[float, float]:
        """``(t_b, x_b)``: ``t_b = -1/min_x0 d f'(rho0)/dx0`` (at ``x0 = x_L``) and where it happens."""
        t_b = self.rho_max / (2.0 * self.u_max * self.peak * self.wavenumber)
        return t_b, self.x_left + self.u_max * t_b

    def _fold(self, t: float) -> float:
        """``c(t)``: the left end of the branch where the characteristic map increases (``x_L`` before ``t_b``)."""
        t_b, _ = self.breaking()
        return self.x_left if t <= t_b else self.x_left + math.acos(t_b / t) / self.wavenumber

    def _foot(self, x: float, t: float, low: float) -> float:
        """Brent root ``y`` in ``[low, x_R]`` of ``y + f'(rho0(y)) t = x``."""
        def residual(y: float) -> float:
            return y + self._speed(float(self.initial(np.array([y]))[0])) * t - x
        if residual(low) >= 0.0:
            return low
        return brentq(residual, low, self.x_right, xtol=_XTOL, rtol=_RTOL)

    def shock_position(self, t: float) -> float:
        """The shock's place at ``t`` (``nan`` before ``t_b``)."""
        t = check_real("t", t, low=0.0)
        t_b, _ = self.breaking()
        if t <= t_b:
            return float("nan")
        return self._shock(t)[0]

    def _shock(self, t: float) -> tuple[float, float]:
        """``(x_s, b)``: the shock and its right foot ``b``, root of ``M0(b) - t u_max rho0(b)^2/rho_max``."""
        def balance(b: float) -> float:
            rho = float(self.initial(np.array([b]))[0])
            return self._initial_count(b) - t * self.u_max * rho * rho / self.rho_max
        low = self._fold(t)
        if balance(low) > 0.0:
            raise InvalidArgumentError(f"t = {t:g}: no entropy shock foot on the increasing branch [{low:g}, x_R]")
        b = brentq(balance, low, self.x_right, xtol=_XTOL, rtol=_RTOL)
        return b + self._speed(float(self.initial(np.array([b]))[0])) * t, b

    def density(self, x: np.ndarray, t: float) -> np.ndarray:
        """``rho(x, t)``: 0 left of the first characteristic of the sine (or of the shock), ``rho0(foot)`` right
        of it, 0 beyond the last one; the value exactly at the shock is the right one."""
        xq = check_finite_array("x", x, ndim=1)
        t = check_real("t", t, low=0.0)
        t_b, _ = self.breaking()
        if t > t_b:
            start, low = self._shock(t)
        else:
            start, low = self.x_left + self.u_max * t, self.x_left
        end = self.x_right + self.u_max * t
        out = np.zeros_like(xq)
        for i, xi in enumerate(xq):
            if start <= xi <= end:
                out[i] = float(self.initial(np.array([self._foot(float(xi), t, low)]))[0])
        return out

    def vehicles(self, t: float) -> float:
        """``int_{x_L}^{x_R} rho(x, t) dx = M(x_R, t) = M0(y) - t u_max rho0(y)^2/rho_max`` at the foot ``y`` of
        ``x_R`` (Lax-Oleinik; nothing enters at ``x_L``, so ``M(x_L, t) = 0``)."""
        t = check_real("t", t, low=0.0)
        y = self._foot(self.x_right, t, self._shock(t)[1] if t > self.breaking()[0] else self.x_left)
        rho = float(self.initial(np.array([y]))[0])
        return self._initial_count(y) - t * self.u_max * rho * rho / self.rho_max


@dataclass(frozen=True)
class QueueRelease:
    """Red to green: a queue ``rho_max`` on ``(-L, 0)`` behind a light at 0 that turns green at ``t = 0``."""

    queue_length: float = 1.0
    u_max: float = 1.0
    rho_max: float = 1.0

    def __post_init__(self) -> None:
        check_real("queue_length", self.queue_length, low=0.0, low_open=True)
        _check_model(self.u_max, self.rho_max)

    @property
    def clearing_time(self) -> float:
        """``t_c = 4 L/u_max``: the tail (last car) reaches the light."""
        return 4.0 * self.queue_length / self.u_max

    def tail(self, t: float) -> float:
        """The queue's tail: ``-L`` until ``L/u_max``, then ``u_max t - 2 sqrt(L u_max t)``."""
        t = check_real("t", t, low=0.0)
        if t <= self.queue_length / self.u_max:
            return -self.queue_length
        return self.u_max * t - 2.0 * math.sqrt(self.queue_length * self.u_max * t)

    def density(self, x: np.ndarray, t: float) -> np.ndarray:
        """``rho(x, t)``: 0 behind the tail, ``rho_max`` in the queue not yet reached by the fan, the fan, 0 ahead."""
        xq = check_finite_array("x", x, ndim=1)
        t = check_real("t", t, low=0.0)
        tail = self.tail(t)
        if t == 0.0:
            return np.where((xq >= tail) & (xq < 0.0), self.rho_max, 0.0)
        front = self.u_max * t
        fan = 0.5 * self.rho_max * (1.0 - np.clip(xq, -front, front) / front)
        return np.where((xq < tail) | (xq >= front), 0.0, fan)

    def passed(self, t: float) -> float:
        """Vehicles that have passed the light by ``t``: ``int_0^t f(rho(0, s)) ds = u_max rho_max min(t, t_c)/4``."""
        t = check_real("t", t, low=0.0)
        return 0.25 * self.u_max * self.rho_max * min(t, self.clearing_time)

    @property
    def vehicles(self) -> float:
        """``rho_max L``, the queue's vehicles (conserved)."""
        return self.rho_max * self.queue_length


@dataclass(frozen=True)
class RedLight:
    """Green to red: uniform ``rho_0`` upstream of a light at 0 that turns red at ``t = 0`` (jam ahead of it)."""

    rho_0: float = 0.3
    u_max: float = 1.0
    rho_max: float = 1.0

    def __post_init__(self) -> None:
        _check_model(self.u_max, self.rho_max)
        check_real("rho_0", self.rho_0, low=0.0, high=self.rho_max, high_open=True)

    @property
    def shock_speed(self) -> float:
        """``s = -f(rho_0)/(rho_max - rho_0)`` (Rankine-Hugoniot with ``f(rho_max) = 0``)."""
        flux = self.u_max * self.rho_0 * (1.0 - self.rho_0 / self.rho_max)
        return -flux / (self.rho_max - self.rho_0)

    def density(self, x: np.ndarray, t: float) -> np.ndarray:
        """``rho_0`` upstream of the shock ``s t``, ``rho_max`` from it on."""
        xq = check_finite_array("x", x, ndim=1)
        t = check_real("t", t, low=0.0)
        return np.where(xq < self.shock_speed * t, self.rho_0, self.rho_max)
