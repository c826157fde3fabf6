"""Separation and reattachment lengths of the FV step from the wall shear (Hwang's slides "Backward facing
step flow"; Armaly et al. 1983 notation: ``x1`` reattachment on the lower wall, ``x4 .. x5`` the
separated region on the upper wall).

The wall shear is the one the FV scheme applies in its viscous flux at a no-slip wall: with the
first x-face row at ``dy/2`` from the wall and the ghost value ``u_ghost = -u_1``,

    tau_w / nu = du/dn |_wall = (u_1 - u_ghost)/dy = 2 u_1/dy,

``n`` the normal into the fluid (``+y`` on the lower wall, ``-y`` on the upper one), so ``tau_w > 0``
where the near-wall flow goes downstream on either wall. Its zeros behind the step (``x > 0``) are
located between neighbouring x-faces by linear interpolation: between ``tau_k`` and ``tau_{k+1}`` of
different sign (a sign is negative for ``tau < 0``), ``x = x_k + (x_{k+1} - x_k) tau_k/(tau_k - tau_{k+1})``;
a change from negative to non-negative is a reattachment, the reverse a separation. The wall starts at
the step corner ``x = 0``: a lower wall that is separated at its first face separated there.

``x1``: the first reattachment on the lower wall (nan when the recirculation reaches the outlet, or
without reversed flow); ``x4``: the first separation on the upper wall, ``x5`` the reattachment that
follows it (nan where absent). Lengths are returned over the step height ``S``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.mesh import PressureMesh
from partflow.validation import check_finite_array, check_real

REATTACHMENT = 1
SEPARATION = -1


@dataclass(frozen=True)
class WallShearSeparation:
    """``x1/S``, ``x4/S``, ``x5/S`` of the module docstring and every zero of the wall shear behind the
    step, ``(x/S, kind)`` with kind :data:`REATTACHMENT` or :data:`SEPARATION`, on each wall."""

    x1: float
    x4: float
    x5: float
    lower_zeros: tuple[tuple[float, int], ...]
    upper_zeros: tuple[tuple[float, int], ...]


def wall_shear_rate(mesh: PressureMesh, u_face: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``du/dn`` at the lower and upper walls (module docstring), one value per x-face column."""
    u = check_finite_array("u_face", u_face, shape=(mesh.nx + 1, mesh.ny))
    return 2.0 * u[:, 0] / mesh.dy, 2.0 * u[:, -1] / mesh.dy


def shear_zeros(x: np.ndarray, shear: np.ndarray) -> list[tuple[float, int]]:
    """The zeros ``(x, kind)`` of ``shear`` sampled at increasing ``x`` (module docstring)."""
    negative = shear < 0.0
    changes = np.flatnonzero(negative[1:] != negative[:-1])
    a, b = shear[changes], shear[changes + 1]
    where = x[changes] + (x[changes + 1] - x[changes]) * a / (a - b)
    kinds = np.where(negative[changes], REATTACHMENT, SEPARATION)
    return [(float(p), int(k)) for p, k in zip(where, kinds, strict=True)]


def _first(zeros: list[tuple[float, int]], kind: int, after: float = -math.inf) -> float:
    return next((x for x, k in zeros if k == kind and x > after), math.nan)


def step_separation(mesh: PressureMesh, u_face: np.ndarray, step_height: float) -> WallShearSeparation:
    """The lengths of :class:`WallShearSeparation` from the near-wall x-faces behind the step (``x > 0``)."""
    step_height = check_real("step_height", step_height, low=0.0, low_open=True)
    if np.shape(u_face) != (mesh.nx + 1, mesh.ny):
        raise InvalidArgumentError(f"u_face has shape {np.shape(u_face)}, expected {(mesh.nx + 1, mesh.ny)}")
    x = mesh.x_faces()
    behind = x > 1e-12 * max(1.0, abs(mesh.upper[0]))
    if not behind.any():
        raise InvalidArgumentError(f"the mesh ends at x = {mesh.upper[0]:g}: it has no wall behind a step at x = 0")
    lower, upper = (rate[behind] for rate in wall_shear_rate(mesh, u_face))
    x = x[behind]
    zeros_lower = shear_zeros(x, lower)
    zeros_upper = shear_zeros(x, upper)
    if lower[0] < 0.0:
        zeros_lower.insert(0, (0.0, SEPARATION))
    if upper[0] < 0.0:
        zeros_upper.insert(0, (0.0, SEPARATION))
    x1 = _first(zeros_lower, REATTACHMENT)
    x4 = _first(zeros_upper, SEPARATION)
    x5 = _first(zeros_upper, REATTACHMENT, after=x4) if math.isfinite(x4) else math.nan
    return WallShearSeparation(x1=x1 / step_height, x4=x4 / step_height, x5=x5 / step_height,
                               lower_zeros=tuple((p / step_height, k) for p, k in zeros_lower),
                               upper_zeros=tuple((p / step_height, k) for p, k in zeros_upper))
