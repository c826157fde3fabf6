"""Piecewise-linear interpolation over particle nodes that may carry a jump (shock particles)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def interpolate_nodes(node_x, left_value, right_value, count, query, side=1):
    """Evaluate the piecewise-linear interpolant of ``count`` sorted nodes at each ``query`` point.

    Between nodes ``i`` and ``i+1`` the interpolant joins ``right_value[i]`` to ``left_value[i+1]``;
    a regular node has equal left and right values, a shock node does not. At a node position
    (or a stack of coincident nodes) ``side = 1`` gives the right limit, ``side = -1`` the left
    limit. Outside the nodes the end values are continued as constants.
    """
    out = np.empty(query.size)
    for q in range(query.size):
        xq = query[q]
        if xq < node_x[0] or (side < 0 and xq == node_x[0]):
            out[q] = left_value[0]
            continue
        if xq > node_x[count - 1] or (side > 0 and xq == node_x[count - 1]):
            out[q] = right_value[count - 1]
            continue
        # lo: last node left of xq (right limit: at or left of xq); hi = lo + 1
        lo = -1
        hi = count
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if node_x[mid] < xq or (side > 0 and node_x[mid] == xq):
                lo = mid
            else:
                hi = mid
        gap = node_x[hi] - node_x[lo]
        if gap <= 0.0:
            out[q] = right_value[lo] if side > 0 else left_value[hi]
        else:
            theta = (xq - node_x[lo]) / gap
            out[q] = (1.0 - theta) * right_value[lo] + theta * left_value[hi]
    return out


@njit(cache=True)
def integrate_nodes(node_x, left_value, right_value, count, x_left, x_right):
    """Exact integral of the interpolant of :func:`interpolate_nodes` over ``[x_left, x_right]``."""
    total = 0.0
    if x_left < node_x[0]:
        total += (min(node_x[0], x_right) - x_left) * left_value[0]
    if x_right > node_x[count - 1]:
        total += (x_right - max(node_x[count - 1], x_left)) * right_value[count - 1]
    for i in range(count - 1):
        a = node_x[i]
        b = node_x[i + 1]
        lo = max(a, x_left)
        hi = min(b, x_right)
        if hi <= lo or b <= a:
            continue
        slope = (left_value[i + 1] - right_value[i]) / (b - a)
        ulo = right_value[i] + slope * (lo - a)
        uhi = right_value[i] + slope * (hi - a)
        total += 0.5 * (hi - lo) * (ulo + uhi)
    return total
