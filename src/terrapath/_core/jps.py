"""Jump point search (Harabor and Grastien 2011) on a uniform-cost, 8-connected grid.

Exact A* on maps where every free cell has the same cost: instead of pushing all 8 neighbours,
the search prunes the moves that some other optimal path already covers ("symmetric" paths) and
scans straight/diagonal lines until it meets a *jump point* (the goal, or a cell with a forced
neighbour); only jump points enter the open list.

This module implements the variant for the rule the rest of terrapath uses: a diagonal move needs
both orthogonal neighbours free (no corner cutting). Under that rule:

* Moving diagonally ``(dx, dy)`` into ``x``: both cells behind are free, so there are no forced
  neighbours. Natural successors are ``(dx, 0)``, ``(0, dy)`` and ``(dx, dy)``. A diagonal scan
  stops at ``x`` when a horizontal or vertical scan from ``x`` finds a jump point, and it cannot
  continue when either orthogonal neighbour ahead is lethal.
* Moving straight, e.g. ``(dx, 0)`` into ``x``: the natural successor is ``(dx, 0)``. For each side
  ``s`` in {+1, -1}, if ``x + (0, s)`` is free but ``x + (-dx, s)`` (the cell behind it) is lethal,
  the parent could not reach ``x + (0, s)`` diagonally, so ``(0, s)`` and ``(dx, s)`` are forced
  and ``x`` is a jump point. Vertical moves are symmetric.

A segment between two consecutive jump points is a straight or a pure diagonal run, so its length
is ``n`` or ``n sqrt(2)`` for ``n`` steps; :func:`extract_jps_path` expands the jump points back
into every cell of the run so the caller gets an ordinary 8-connected cell path.

Costs here are in steps (cell units of a cost-1 map); the adapter multiplies by the map's single
cell cost. Array layout, stamps, heap and chunked limits are those of :mod:`.astar`. This online
variant needs no precomputation, so it serves a map's first queries; :mod:`.jps_plus` does the
same search over precomputed jump distances once a map has served enough queries to pay for them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .heap import heap_grow, heap_pop, heap_push
from .protocol import (
    EXHAUSTED,
    FOUND,
    FS_BEST_H,
    GROW,
    LIMIT,
    OCT,
    RUNNING,
    SQRT2,
    ST_EXPANSIONS,
    ST_HEAP_SIZE,
    ST_NODE,
    ST_STATUS,
)

__all__ = ["extract_jps_path", "jps_search"]


@njit(cache=True, nogil=True)
def _sign(v):
    if v > 0:
        return 1
    if v < 0:
        return -1
    return 0


@njit(cache=True, nogil=True)
def _jump_straight(free, q, d, perp, goal):
    """Scan from ``q`` along flat offset ``d`` (``perp`` is the perpendicular unit offset).

    Returns ``(jump point or -1, steps taken)``.
    """
    n = 0
    while True:
        q += d
        n += 1
        if free[q] == 0:
            return -1, n
        if q == goal:
            return q, n
        # A free side cell whose cell behind is lethal is a forced neighbour.
        if (free[q + perp] != 0 and free[q + perp - d] == 0) or (
            free[q - perp] != 0 and free[q - perp - d] == 0
        ):
            return q, n


@njit(cache=True, nogil=True)
def _jump_diagonal(free, q, dh, dv, goal):
    """Scan diagonally from ``q`` by horizontal offset ``dh`` (+-1) and vertical ``dv`` (+-W).

    Returns ``(jump point or -1, diagonal steps taken)``.
    """
    W = abs(dv)
    n = 0
    while True:
        # No corner cutting: both orthogonal neighbours of the diagonal move must be free.
        if free[q + dh] == 0 or free[q + dv] == 0:
            return -1, n
        q += dh + dv
        n += 1
        if free[q] == 0:
            return -1, n
        if q == goal:
            return q, n
        j, _ = _jump_straight(free, q, dh, W, goal)
        if j >= 0:
            return q, n
        j, _ = _jump_straight(free, q, dv, 1, goal)
        if j >= 0:
            return q, n


@njit(cache=True, nogil=True)
def _jps_search_run(
    free,
    W,
    goal,
    hweight,
    g,
    parent,
    stamp,
    open_tag,
    keys,
    ties,
    items,
    state,
    fstate,
    limit,
):
    """The search loop of :func:`jps_search`; stops with GROW when the heap is nearly full."""
    closed_tag = open_tag + 1
    gy0 = goal // W
    gx0 = goal - gy0 * W
    size = state[ST_HEAP_SIZE]
    expansions = state[ST_EXPANSIONS]
    best = state[ST_NODE]
    best_h = fstate[FS_BEST_H]
    stop = expansions + limit
    status = RUNNING
    cap = keys.shape[0]
    sdx = np.empty(8, dtype=np.int64)
    sdy = np.empty(8, dtype=np.int64)
    while True:
        # 1. Stop when the open list is empty (no path), the chunk is done, or the heap is full.
        if size == 0:
            status = EXHAUSTED
            break
        if expansions >= stop:
            status = LIMIT
            break
        if size + 8 > cap:
            # An expansion pushes at most 8 entries: let the driver grow the heap and resume.
            status = GROW
            break
        # 2. Pop the open jump point of least f; skip stale entries.
        p = items[0]
        fp = keys[0]
        size = heap_pop(keys, ties, items, size)
        if stamp[p] == closed_tag:
            continue
        # 3. Close it, track the best node, and stop at the goal.
        stamp[p] = closed_tag
        expansions += 1
        gp = g[p]
        hp = fp - gp
        if hp < best_h:
            best_h = hp
            best = p
        if p == goal:
            best = p
            best_h = 0.0
            status = FOUND
            break
        py = p // W
        px = p - py * W
        # 4. Prune (Harabor and Grastien 2011): successor directions are all 8 at the start, else
        # the natural and forced ones of the travel direction.
        ns = 0
        par = parent[p]
        if par < 0:
            for ddx in (-1, 0, 1):
                for ddy in (-1, 0, 1):
                    if ddx != 0 or ddy != 0:
                        sdx[ns] = ddx
                        sdy[ns] = ddy
                        ns += 1
        else:
            qy = par // W
            qx = par - qy * W
            ddx = _sign(px - qx)
            ddy = _sign(py - qy)
            if ddx != 0 and ddy != 0:
                sdx[0] = ddx
                sdy[0] = 0
                sdx[1] = 0
                sdy[1] = ddy
                sdx[2] = ddx
                sdy[2] = ddy
                ns = 3
            elif ddx != 0:
                sdx[0] = ddx
                sdy[0] = 0
                ns = 1
                for s in (1, -1):
                    if free[p + s * W] != 0 and free[p - ddx + s * W] == 0:
                        sdx[ns] = 0
                        sdy[ns] = s
                        sdx[ns + 1] = ddx
                        sdy[ns + 1] = s
                        ns += 2
            else:
                sdx[0] = 0
                sdy[0] = ddy
                ns = 1
                for s in (1, -1):
                    if free[p + s] != 0 and free[p + s - ddy * W] == 0:
                        sdx[ns] = s
                        sdy[ns] = 0
                        sdx[ns + 1] = s
                        sdy[ns + 1] = ddy
                        ns += 2
        # 5. Jump: scan each direction to its jump point and relax it (g + run length).
        for i in range(ns):
            ex = sdx[i]
            ey = sdy[i]
            if ex != 0 and ey != 0:
                jp, n = _jump_diagonal(free, p, ex, ey * W, goal)
                dist = n * SQRT2
            elif ex != 0:
                jp, n = _jump_straight(free, p, ex, W, goal)
                dist = float(n)
            else:
                jp, n = _jump_straight(free, p, ey * W, 1, goal)
                dist = float(n)
            if jp < 0:
                continue
            sq = stamp[jp]
            if sq == closed_tag:
                continue
            ng = gp + dist
            if sq == open_tag and ng >= g[jp]:
                continue
            g[jp] = ng
            parent[jp] = p
            stamp[jp] = open_tag
            jy = jp // W
            jx = jp - jy * W
            ax = abs(jx - gx0)
            ay = abs(jy - gy0)
            if ax > ay:
                h = ax + OCT * ay
            else:
                h = ay + OCT * ax
            size = heap_push(keys, ties, items, size, ng + hweight * h, ng, jp)
    state[ST_HEAP_SIZE] = size
    state[ST_EXPANSIONS] = expansions
    state[ST_NODE] = best
    state[ST_STATUS] = status
    fstate[FS_BEST_H] = best_h


@njit(cache=True, nogil=True)
def jps_search(
    free,
    W,
    goal,
    hweight,
    g,
    parent,
    stamp,
    open_tag,
    keys,
    ties,
    items,
    state,
    fstate,
    limit,
):
    """Run (or resume) jump point search for at most ``limit`` jump-point expansions.

    Parameters
    ----------
    free : uint8 array, shape (N,)
        1 free, 0 lethal, on the padded flat grid (border lethal).
    W : int
        Padded row stride.
    goal : int
        Flat index of the goal.
    hweight : float
        Heuristic weight ``w >= 1`` (the heuristic is ``w x octile distance``, in steps).
    g, parent, stamp, open_tag, keys, ties, items, state, fstate, limit
        As for :func:`terrapath._core.astar.astar_search`; ``g`` is in steps and ``parent`` holds
        the previous *jump point*.

    Returns
    -------
    (keys, ties, items)
        The heap arrays (grown if needed).
    """
    stop = state[ST_EXPANSIONS] + limit
    while True:
        _jps_search_run(
            free,
            W,
            goal,
            hweight,
            g,
            parent,
            stamp,
            open_tag,
            keys,
            ties,
            items,
            state,
            fstate,
            stop - state[ST_EXPANSIONS],
        )
        if state[ST_STATUS] != GROW:
            return keys, ties, items
        # Growing here, outside the search loop, keeps the loop free of array re-binding, which
        # measured 2-3x slower.
        keys, ties, items = heap_grow(keys, ties, items, state[ST_HEAP_SIZE])


@njit(cache=True, nogil=True)
def extract_jps_path(parent, node, W):
    """Every cell (flat index) from the start to ``node``, filling in the runs between jump points.

    Consecutive jump points are joined by a diagonal run followed by a straight run (either may be
    empty: :mod:`.jps` uses pure runs, :mod:`.jps_plus` two-part ones), the canonical order of
    jump point search. Each is walked one cell at a time, so the result is a valid 8-connected cell
    path. A path visits each cell at most once, so a walk longer than ``parent`` has entries is
    a cycle (parents corrupted): it raises ``RuntimeError`` instead of looping forever.
    """
    # Count cells first: a segment of offset (ex, ey) has max(|ex|, |ey|) steps.
    n = 1
    p = node
    cap = parent.shape[0]
    while parent[p] >= 0:
        q = parent[p]
        py = p // W
        qy = q // W
        n += max(abs((p - py * W) - (q - qy * W)), abs(py - qy))
        if n > cap:
            raise RuntimeError(
                "extract_jps_path: the parent chain is longer than the map has cells (a cycle); "
                "this is a bug in terrapath, please report it"
            )
        p = q
    out = np.empty(n, dtype=np.int64)
    i = n - 1
    p = node
    out[i] = p
    while parent[p] >= 0:
        q = parent[p]
        py = p // W
        qy = q // W
        ex = (p - py * W) - (q - qy * W)
        ey = py - qy
        aex = abs(ex)
        aey = abs(ey)
        diag = min(aex, aey)
        # Walking back from p: the straight part first, then the diagonal part.
        if aex > aey:
            d = _sign(ex)
        else:
            d = _sign(ey) * W
        c = p
        for _ in range(max(aex, aey) - diag):
            c -= d
            i -= 1
            out[i] = c
        d = _sign(ex) + _sign(ey) * W
        for _ in range(diag):
            c -= d
            i -= 1
            out[i] = c
        p = q
    return out
