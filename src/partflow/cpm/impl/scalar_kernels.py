"""Time loop of the scalar characteristic particle method (numba).

Particle arrays (length ``capacity``, first ``n`` live): ``x`` position, ``u`` value, ``kind``
(``REGULAR``, ``SHOCK``, ``DEAD`` while a step compacts), and for shock particles the two
*ghosts* ``(gxl, gul)`` and ``(gxr, gur)``: the last particle absorbed from each side, which
keeps moving on its characteristic so that the one-sided state at the shock is the linear
interpolant between the nearest regular particle and the ghost (exact for piecewise-linear
data of Burgers' equation). Law codes: 0 linear advection ``f = a u``, 1 Burgers ``f = u^2/2``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

REGULAR = 0
SHOCK = 1
DEAD = -1

STATUS_DONE = 0
STATUS_FULL = 1
STATUS_SEAM_COLLISION = 2
STATUS_NONFINITE = 3
STATUS_STEP_LIMIT = 4

# counters[k]: 0 steps, 1 particle-updates, 2 additions, 3 merges, 4 non-conservative merges,
# 5 shocks created, 6 particles absorbed by shocks, 7 shock-shock merges
COUNTER_NAMES = ("steps", "particle_updates", "additions", "merges", "nonconservative_merges", "shocks_created",
                 "absorbed", "shock_merges")
COUNTER_COUNT = len(COUNTER_NAMES)


@njit(cache=True)
def characteristic_speed(law, a, u):
    """``f'(u)``: ``a`` for linear advection, ``u`` for Burgers."""
    return a if law == 0 else u


@njit(cache=True)
def rankine_hugoniot_speed(law, a, ul, ur):
    """``sigma = (f(ul) - f(ur)) / (ul - ur)``: ``a`` (linear) or ``(ul + ur)/2`` (Burgers)."""
    return a if law == 0 else 0.5 * (ul + ur)


@njit(cache=True)
def _live_left(kind, i):
    j = i - 1
    while j >= 0 and kind[j] == DEAD:
        j -= 1
    return j


@njit(cache=True)
def _live_right(kind, n, i):
    k = i + 1
    while k < n and kind[k] == DEAD:
        k += 1
    return k


@njit(cache=True)
def shock_left_state(x, u, kind, gxl, gul, i, xs):
    """State just left of shock ``i`` at position ``xs``: line from the left neighbour to the ghost."""
    j = _live_left(kind, i)
    if j < 0 or kind[j] != REGULAR or gxl[i] <= x[j]:
        return gul[i]
    theta = min(max((xs - x[j]) / (gxl[i] - x[j]), 0.0), 1.0)
    return u[j] + theta * (gul[i] - u[j])


@njit(cache=True)
def shock_right_state(x, u, kind, n, gxr, gur, i, xs):
    """State just right of shock ``i`` at ``xs``: line from the ghost to the right neighbour."""
    k = _live_right(kind, n, i)
    if k >= n or kind[k] != REGULAR or x[k] <= gxr[i]:
        return gur[i]
    theta = min(max((xs - gxr[i]) / (x[k] - gxr[i]), 0.0), 1.0)
    return gur[i] + theta * (u[k] - gur[i])


@njit(cache=True)
def node_values(x, u, kind, gxl, gul, gxr, gur, n):
    """Left and right values of every node (equal for regular particles)."""
    left = np.empty(n)
    right = np.empty(n)
    for i in range(n):
        if kind[i] == SHOCK:
            left[i] = shock_left_state(x, u, kind, gxl, gul, i, x[i])
            right[i] = shock_right_state(x, u, kind, n, gxr, gur, i, x[i])
        else:
            left[i] = u[i]
            right[i] = u[i]
    return left, right


@njit(cache=True)
def _absorb(x, u, kind, n, gxl, gul, gxr, gur, i, xs, counters):
    j = _live_left(kind, i)
    while j >= 0 and kind[j] == REGULAR and x[j] >= xs:
        gxl[i] = x[j]
        gul[i] = u[j]
        kind[j] = DEAD
        counters[6] += 1
        j = _live_left(kind, j)
    k = _live_right(kind, n, i)
    while k < n and kind[k] == REGULAR and x[k] <= xs:
        gxr[i] = x[k]
        gur[i] = u[k]
        kind[k] = DEAD
        counters[6] += 1
        k = _live_right(kind, n, k)


@njit(cache=True)
def _compact(x, u, kind, gxl, gul, gxr, gur, n):
    m = 0
    for i in range(n):
        if kind[i] != DEAD:
            x[m] = x[i]
            u[m] = u[i]
            kind[m] = kind[i]
            gxl[m] = gxl[i]
            gul[m] = gul[i]
            gxr[m] = gxr[i]
            gur[m] = gur[i]
            m += 1
    return m


@njit(cache=True)
def _insert(x, u, kind, gxl, gul, gxr, gur, n, at, xnew, unew):
    for i in range(n, at, -1):
        x[i] = x[i - 1]
        u[i] = u[i - 1]
        kind[i] = kind[i - 1]
        gxl[i] = gxl[i - 1]
        gul[i] = gul[i - 1]
        gxr[i] = gxr[i - 1]
        gur[i] = gur[i - 1]
    x[at] = xnew
    u[at] = unew
    kind[at] = REGULAR
    return n + 1


@njit(cache=True)
def _rotate(x, u, kind, gxl, gul, gxr, gur, n, to_front, shift):
    """Move the last particle to the front (``to_front``) or the first to the back, shifted."""
    src = n - 1 if to_front else 0
    vals = (x[src] + shift, u[src], kind[src], gxl[src] + shift, gul[src], gxr[src] + shift, gur[src])
    if to_front:
        for i in range(n - 1, 0, -1):
            x[i], u[i], kind[i] = x[i - 1], u[i - 1], kind[i - 1]
            gxl[i], gul[i], gxr[i], gur[i] = gxl[i - 1], gul[i - 1], gxr[i - 1], gur[i - 1]
        dst = 0
    else:
        for i in range(n - 1):
            x[i], u[i], kind[i] = x[i + 1], u[i + 1], kind[i + 1]
            gxl[i], gul[i], gxr[i], gur[i] = gxl[i + 1], gul[i + 1], gxr[i + 1], gur[i + 1]
        dst = n - 1
    x[dst], u[dst], kind[dst], gxl[dst], gul[dst], gxr[dst], gur[dst] = vals


@njit(cache=True)
def _right_value(x, u, kind, n, gxr, gur, i):
    if kind[i] == SHOCK:
        return shock_right_state(x, u, kind, n, gxr, gur, i, x[i])
    return u[i]


@njit(cache=True)
def _left_value(x, u, kind, gxl, gul, i):
    if kind[i] == SHOCK:
        return shock_left_state(x, u, kind, gxl, gul, i, x[i])
    return u[i]


@njit(cache=True)
def _merge_pair(x, u, kind, n, gxl, gul, gxr, gur, i, counters):
    """Replace regular particles ``i, i+1`` by one at their midpoint keeping the local integral.

    With neighbours ``a = i-1`` and ``d = i+2`` the merged value solves
    ``[(m - x_a)(u_a + u_m) + (x_d - m)(u_m + u_d)]/2 = I_old`` (trapezoids over ``[x_a, x_d]``);
    it is clipped to ``[min(u_i, u_{i+1}), max(u_i, u_{i+1})]`` (no new extrema), in which case
    the merge is counted as non-conservative.
    """
    a = i - 1
    d = i + 2
    xa, xb, xc, xd = x[a], x[i], x[i + 1], x[d]
    ua = _right_value(x, u, kind, n, gxr, gur, a)
    ud = _left_value(x, u, kind, gxl, gul, d)
    ub, uc = u[i], u[i + 1]
    old = 0.5 * ((xb - xa) * (ua + ub) + (xc - xb) * (ub + uc) + (xd - xc) * (uc + ud))
    m = 0.5 * (xb + xc)
    um = (2.0 * old - (m - xa) * ua - (xd - m) * ud) / (xd - xa)
    lo = min(ub, uc)
    hi = max(ub, uc)
    if um < lo or um > hi:
        um = min(max(um, lo), hi)
        counters[4] += 1
    x[i] = m
    u[i] = um
    kind[i + 1] = DEAD
    counters[3] += 1


@njit(cache=True)
def _merge_shocks(x, u, kind, n, gxl, gul, gxr, gur, x_start, i, k, dt, law, a, counters):
    """Merge shock ``k`` into its left neighbour shock ``i`` at the point where their paths met.

    Over the step both moved on straight lines from ``x_start``; they met after
    ``tau = dt (s_k - s_i)/(d_i - d_k)`` (``d``: displacements over the step, ``tau = dt`` where
    the step was cut at their meeting) at ``x_m`` (mean of the two lines there, so the merge is
    mirror-symmetric). The merged shock has the outer states (left of ``i``, right of ``k``) and
    goes on from ``x_m`` with their Rankine-Hugoniot speed for ``dt - tau``, absorbing the regular
    particles it passes. Exact for piecewise-constant data (straight shock paths), so the merge
    conserves the integral; ``x_start[i]`` is set to the start of the merged shock's line, so that
    a further shock met in the same step merges on the same rule.
    """
    di = x[i] - x_start[i]
    dk = x[k] - x_start[k]
    gap = x_start[k] - x_start[i]
    frac = 1.0
    if di - dk > 0.0:
        frac = min(max(gap / (di - dk), 0.0), 1.0)
    xm = 0.5 * (x_start[i] + frac * di + x_start[k] + frac * dk)
    gxr[i], gur[i] = gxr[k], gur[k]
    kind[k] = DEAD
    counters[7] += 1
    speed = rankine_hugoniot_speed(law, a, shock_left_state(x, u, kind, gxl, gul, i, xm),
                                   shock_right_state(x, u, kind, n, gxr, gur, i, xm))
    x[i] = xm + (1.0 - frac) * dt * speed
    x_start[i] = xm - frac * dt * speed
    _absorb(x, u, kind, n, gxl, gul, gxr, gur, i, x[i], counters)


@njit(cache=True)
def _is_merge_candidate(x, u, kind, i, merge_spacing, merge_jump):
    """Regular neighbours ``i, i+1`` closer than ``merge_spacing`` with values within ``merge_jump``."""
    return kind[i] == REGULAR and kind[i + 1] == REGULAR and x[i + 1] - x[i] < merge_spacing \
        and abs(u[i + 1] - u[i]) <= merge_jump


@njit(cache=True)
def _merge_selection(x, u, kind, n, merge_spacing, merge_jump):
    """Left indices ``i`` of the pairs ``(i, i+1)`` to merge this step, mirror-symmetric.

    A pair is a candidate when both are regular, closer than ``merge_spacing`` and their values
    differ by at most ``merge_jump``. Chosen pairs lie at least 3 apart, so the neighbours
    ``i-1`` and ``i+2`` that :func:`_merge_pair` reads are untouched by every other merge and the
    merges are independent of their order. Candidates closer than 3 form a cluster; in each
    cluster the left half is chosen greedily from its left end and the right half greedily from
    its right end; where the two middle picks clash, the pair between them is taken if it is a
    candidate, else the one with the clearly smaller gap, else neither. The choice is thus the
    mirror image of the choice for the mirrored particles (a left-to-right greedy scan is not,
    and shifted the stationary shock of the sine case by 2.8e-7 at N = 512).
    """
    cand = np.empty(max(n, 1), dtype=np.int64)
    m = 0
    for i in range(1, n - 2):
        if _is_merge_candidate(x, u, kind, i, merge_spacing, merge_jump):
            cand[m] = i
            m += 1
    chosen = np.empty(m, dtype=np.int64)
    right = np.empty(m, dtype=np.int64)
    count = 0
    start = 0
    while start < m:
        end = start
        while end + 1 < m and cand[end + 1] - cand[end] < 3:
            end += 1
        middle = cand[start] + cand[end]  # twice the cluster's centre
        first = count
        for k in range(start, end + 1):  # left half, greedy from the left end
            if 2 * cand[k] > middle:
                break
            if count == first or cand[k] - chosen[count - 1] >= 3:
                chosen[count] = cand[k]
                count += 1
        picks = 0
        for k in range(end, start - 1, -1):  # right half, greedy from the right end
            if 2 * cand[k] < middle:
                break
            if picks == 0 or right[picks - 1] - cand[k] >= 3:
                right[picks] = cand[k]
                picks += 1
        if count > first and picks > 0:
            lo = chosen[count - 1]
            hi = right[picks - 1]
            if hi == lo:  # the centre candidate, picked from both ends
                picks -= 1
            elif hi - lo < 3:  # the two middle picks clash: the centre pair, else the closer one
                count -= 1
                picks -= 1
                gap_lo = x[lo + 1] - x[lo]
                gap_hi = x[hi + 1] - x[hi]
                if hi - lo == 2 and _is_merge_candidate(x, u, kind, lo + 1, merge_spacing, merge_jump):
                    chosen[count] = lo + 1
                    count += 1
                elif gap_lo < (1.0 - 1e-9) * gap_hi:
                    chosen[count] = lo
                    count += 1
                elif gap_hi < (1.0 - 1e-9) * gap_lo:
                    right[picks] = hi
                    picks += 1
        for k in range(picks - 1, -1, -1):
            chosen[count] = right[k]
            count += 1
        start = end + 1
    return chosen[:count]


@njit(cache=True)
def advance(x, u, kind, gxl, gul, gxr, gur, n, t, t_end, dt_max, law, a, add_spacing, merge_spacing,
            merge_jump, periodic, x_left, x_right, inflow_left, inflow_right, counters, max_steps):
    """Advance the particles from ``t`` to ``t_end``; return ``(n, t, status)``.

    Each step: ``dt = min(dt_max, t_end - t, first meeting of two regular neighbours or of two
    adjacent shocks)`` (meeting times from the speeds at the step's start, ``f'(u)`` and
    ``sigma``); regular particles and ghosts move exactly, ``x += f'(u) dt``; shock particles move
    with the Rankine-Hugoniot speed by Heun's rule, absorbing the regular particles that reach
    them; colliding regular neighbours become a shock particle, which also catches at once a
    further regular neighbour met at the same point (several particles of a linear ramp focus
    together); shocks that met merge where their paths cross (:func:`_merge_shocks`); then
    boundaries (periodic rotation, or removal of outgoing particles and inflow of the constant
    ``inflow_*`` state where it is finite), additions where a gap exceeds ``add_spacing`` and
    conservative merges where a gap is below ``merge_spacing`` with a jump below ``merge_jump``
    (pairs chosen mirror-symmetrically by :func:`_merge_selection`).
    """
    capacity = x.size
    length = x_right - x_left
    sigma = np.empty(capacity)
    x_start = np.empty(capacity)
    meet = np.empty(capacity)
    steps = 0
    while t < t_end:
        if 2 * n + 4 >= capacity:
            return n, t, STATUS_FULL
        if steps >= max_steps:
            return n, t, STATUS_STEP_LIMIT
        for i in range(n):
            x_start[i] = x[i]
            if kind[i] == SHOCK:
                sigma[i] = rankine_hugoniot_speed(
                    law, a, shock_left_state(x, u, kind, gxl, gul, i, x[i]),
                    shock_right_state(x, u, kind, n, gxr, gur, i, x[i]))
            else:
                sigma[i] = characteristic_speed(law, a, u[i])
        # the array is compact here: neighbours i, i+1 have no particle between them
        dt = min(dt_max, t_end - t)
        for i in range(n - 1):
            meet[i] = np.inf
            if kind[i] == kind[i + 1] and sigma[i] > sigma[i + 1]:
                meet[i] = max((x[i + 1] - x[i]) / (sigma[i] - sigma[i + 1]), 0.0)
                dt = min(dt, meet[i])
        if periodic and kind[n - 1] == kind[0] and sigma[n - 1] > sigma[0]:
            gap = x[0] + length - x[n - 1]
            if kind[0] == REGULAR and gap / (sigma[n - 1] - sigma[0]) < dt_max:
                return n, t, STATUS_SEAM_COLLISION
            if kind[0] == SHOCK:  # cut at their meeting: one of them crosses the seam first and they merge
                if gap <= 1e-12 * (1.0 + abs(x_right)):  # except where they meet on the seam itself
                    return n, t, STATUS_SEAM_COLLISION
                dt = min(dt, gap / (sigma[n - 1] - sigma[0]))
        if t_end - t - dt < 1e-13 * max(1.0, abs(t_end)):
            dt = t_end - t
        for i in range(n):
            if kind[i] == REGULAR:
                x[i] += characteristic_speed(law, a, u[i]) * dt
            else:
                gxl[i] += characteristic_speed(law, a, gul[i]) * dt
                gxr[i] += characteristic_speed(law, a, gur[i]) * dt
        for i in range(n):
            if kind[i] != SHOCK:
                continue
            s_old = x[i]
            s_pred = s_old + dt * sigma[i]
            _absorb(x, u, kind, n, gxl, gul, gxr, gur, i, s_pred, counters)
            sigma_new = rankine_hugoniot_speed(
                law, a, shock_left_state(x, u, kind, gxl, gul, i, s_pred),
                shock_right_state(x, u, kind, n, gxr, gur, i, s_pred))
            x[i] = s_old + 0.5 * dt * (sigma[i] + sigma_new)
            _absorb(x, u, kind, n, gxl, gul, gxr, gur, i, x[i], counters)
        t += dt
        steps += 1
        counters[0] += 1
        counters[1] += n
        # collisions: regular neighbours that met become a shock; shocks that met merge
        i = _live_right(kind, n, -1)
        while i < n:
            k = _live_right(kind, n, i)
            if k >= n:
                break
            tol = 1e-12 * (1.0 + abs(x[k]))
            if kind[i] == SHOCK and kind[k] == SHOCK and (x[i] >= x[k] - tol or (k == i + 1 and meet[i] <= dt)):
                _merge_shocks(x, u, kind, n, gxl, gul, gxr, gur, x_start, i, k, dt, law, a, counters)
                continue
            if x[i] >= x[k] - tol:
                if kind[i] == REGULAR and kind[k] == REGULAR:
                    if characteristic_speed(law, a, u[i]) > characteristic_speed(law, a, u[k]):
                        gxl[i], gul[i], gxr[i], gur[i] = x[i], u[i], x[k], u[k]
                        x[i] = 0.5 * (x[i] + x[k])
                        kind[i] = SHOCK
                        kind[k] = DEAD
                        counters[5] += 1
                        continue
                elif kind[i] == SHOCK and characteristic_speed(law, a, u[k]) < characteristic_speed(
                        law, a, shock_left_state(x, u, kind, gxl, gul, i, x[i])):
                    # a third particle met at the same point (all of a linear ramp focus at once):
                    # it is caught now, so the first step's states are those of the outermost pair
                    gxr[i], gur[i] = x[k], u[k]
                    kind[k] = DEAD
                    counters[6] += 1
                    continue
                elif kind[k] == SHOCK and characteristic_speed(law, a, u[i]) > characteristic_speed(
                        law, a, shock_right_state(x, u, kind, n, gxr, gur, k, x[k])):
                    gxl[k], gul[k] = x[i], u[i]
                    kind[i] = DEAD
                    counters[6] += 1
                    i = k
                    continue
            i = k
        n = _compact(x, u, kind, gxl, gul, gxr, gur, n)
        for i in range(n):
            if not np.isfinite(x[i]) or not np.isfinite(u[i]):
                return n, t, STATUS_NONFINITE
        if periodic:
            while x[n - 1] >= x_right:
                _rotate(x, u, kind, gxl, gul, gxr, gur, n, True, -length)
            while x[0] < x_left:
                _rotate(x, u, kind, gxl, gul, gxr, gur, n, False, length)
        else:
            while n > 2 and x[1] <= x_left:
                kind[0] = DEAD
                n = _compact(x, u, kind, gxl, gul, gxr, gur, n)
            while n > 2 and x[n - 2] >= x_right:
                n -= 1
            if np.isfinite(inflow_left) and characteristic_speed(law, a, inflow_left) > 0.0 \
                    and x[0] - x_left > add_spacing:
                n = _insert(x, u, kind, gxl, gul, gxr, gur, n, 0, x_left, inflow_left)
            if np.isfinite(inflow_right) and characteristic_speed(law, a, inflow_right) < 0.0 \
                    and x_right - x[n - 1] > add_spacing:
                n = _insert(x, u, kind, gxl, gul, gxr, gur, n, n, x_right, inflow_right)
        # management: one addition per over-wide gap, one merge per over-close smooth pair
        i = n - 2
        while i >= 0:
            gap = x[i + 1] - x[i]
            if gap > add_spacing:
                ur = _right_value(x, u, kind, n, gxr, gur, i)
                ul = _left_value(x, u, kind, gxl, gul, i + 1)
                n = _insert(x, u, kind, gxl, gul, gxr, gur, n, i + 1, x[i] + 0.5 * gap, 0.5 * (ur + ul))
                counters[2] += 1
            i -= 1
        if periodic and x[0] + length - x[n - 1] > add_spacing:
            ur = _right_value(x, u, kind, n, gxr, gur, n - 1)
            ul = _left_value(x, u, kind, gxl, gul, 0)
            xm = 0.5 * (x[n - 1] + x[0] + length)
            if xm >= x_right:
                n = _insert(x, u, kind, gxl, gul, gxr, gur, n, 0, xm - length, 0.5 * (ur + ul))
            else:
                n = _insert(x, u, kind, gxl, gul, gxr, gur, n, n, xm, 0.5 * (ur + ul))
            counters[2] += 1
        chosen = _merge_selection(x, u, kind, n, merge_spacing, merge_jump)
        for i in chosen:
            _merge_pair(x, u, kind, n, gxl, gul, gxr, gur, i, counters)
        if chosen.size:
            n = _compact(x, u, kind, gxl, gul, gxr, gur, n)
    return n, t, STATUS_DONE
