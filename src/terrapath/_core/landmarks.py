"""Differential heuristics for uniform-cost grids (landmarks; Goldberg and Harrelson 2005, Sturtevant et al. 2009).

For a landmark cell ``L`` with exact distances ``d_L``, the triangle inequality gives, for any
cells ``n`` and goal ``t``, ``dist(n, t) >= |d_L(n) - d_L(t)|``. The maximum over a few landmarks
(and the octile distance) is admissible and consistent, and on long queries it is far closer to
the true distance than the octile distance alone: with landmarks on the map's periphery, a query
whose goal lies "behind" the start as seen from a landmark gets a nearly exact heuristic, so A*
(or jump point search) expands little more than the cells near the optimal path.

Landmarks are placed by farthest-point selection (the first at the free cell nearest the map's
lower-left corner, then each at the reachable cell farthest from all chosen so far), which puts
them on the periphery. Their distance fields are exact Dijkstra fields over the same graph as the
searches (8-connected, no corner cutting, step lengths 1 and sqrt 2, in steps), computed with the
radix queue of :mod:`.radix_queue` (the open list of :mod:`.jps_plus`) on monotone keys.

Layout: ``lm[c * L + i]`` is the distance of cell ``c`` from landmark ``i`` (float64; ``inf`` where
unreachable and on lethal cells), so one relaxation reads one contiguous block of ``8 L`` bytes.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .dijkstra import dijkstra_field
from .protocol import (
    GROW,
    N_STATE_RQ,
    RUNNING,
    SQRT2,
    ST_HEAP_SIZE,
    ST_RQ_LAST,
    ST_RQ_TOP,
    ST_STATUS,
)
from .radix_queue import FREE_LIST, KEY_SCALE, rq_grow, rq_push, rq_refill

__all__ = ["build_landmarks", "build_weighted_landmarks", "uniform_distances"]


@njit(cache=True, nogil=True)
def _distances_run(free, W, dist, rk, rg, ri, rn, heads, state):
    """Dijkstra loop of :func:`uniform_distances`; stops with GROW when the pool needs room."""
    count = state[ST_HEAP_SIZE]
    top = state[ST_RQ_TOP]
    last = state[ST_RQ_LAST]
    cap = rk.shape[0]
    state[ST_STATUS] = RUNNING
    while count > 0:
        # 1. Make room (a settled cell pushes at most 8 entries), then pop the least distance.
        if cap - count < 8:
            state[ST_STATUS] = GROW
            break
        if heads[0] < 0:
            last = rq_refill(rk, rn, heads)
        e = heads[0]
        heads[0] = rn[e]
        rn[e] = heads[FREE_LIST]
        heads[FREE_LIST] = e
        count -= 1
        p = np.int64(ri[e])
        dp = rg[e]
        if dp > dist[p]:
            continue  # stale: p was reached more cheaply since (pushes are strictly improving)
        # 2. Relax the 4 orthogonal moves, then the 4 diagonals, each needing both orthogonal
        # cells free.
        for k in range(8):
            if k < 4:
                d = 1 if k == 0 else (-1 if k == 1 else (W if k == 2 else -W))
                q = p + d
                if free[q] == 0:
                    continue
                nd = dp + 1.0
            else:
                dx = 1 if k == 4 or k == 6 else -1
                dy = W if k <= 5 else -W
                q = p + dx + dy
                if free[q] == 0 or free[p + dx] == 0 or free[p + dy] == 0:
                    continue
                nd = dp + SQRT2
            if nd < dist[q]:
                dist[q] = nd
                top = rq_push(
                    rk, rg, ri, rn, heads, top, last, np.int64(nd * KEY_SCALE), nd, np.int32(q)
                )
                count += 1
    state[ST_HEAP_SIZE] = count
    state[ST_RQ_TOP] = top
    state[ST_RQ_LAST] = last


@njit(cache=True, nogil=True)
def uniform_distances(free, W, source, dist, rk, rg, ri, rn, heads):
    """Exact distances (steps) from ``source`` to every cell of a uniform-cost padded grid.

    Parameters
    ----------
    free : uint8 array, shape (N,)
        1 free, 0 lethal; the one-cell border must be 0.
    W : int
        Padded row stride.
    source : int
        Flat index of a free cell.
    dist : float64 array, shape (N,)
        Output, overwritten: ``inf`` where unreachable.
    rk, rg, ri, rn, heads
        A radix queue (:func:`terrapath._core.radix_queue.queue_new`), reused as scratch.

    Returns
    -------
    (rk, rg, ri, rn)
        The queue arrays (grown if needed).
    """
    dist[:] = np.inf
    heads[:] = -1
    dist[source] = 0.0
    rk[0] = 0
    rg[0] = 0.0
    ri[0] = source
    rn[0] = -1
    heads[0] = 0
    # The protocol's layout (only the queue slots are used): one entry, bump pointer 1, last 0.
    state = np.zeros(N_STATE_RQ, dtype=np.int64)
    state[ST_HEAP_SIZE] = 1
    state[ST_RQ_TOP] = 1
    while True:
        _distances_run(free, W, dist, rk, rg, ri, rn, heads, state)
        if state[ST_STATUS] != GROW:
            return rk, rg, ri, rn
        rk, rg, ri, rn = rq_grow(rk, rg, ri, rn, state[ST_RQ_TOP])


@njit(cache=True, nogil=True)
def _first_landmark(free, W):
    """The free cell with the smallest x + y (a corner of the map's free space)."""
    first = -1
    best = 1 << 62
    for c in range(free.shape[0]):
        if free[c] != 0:
            y = c // W
            v = (c - y * W) + y
            if v < best:
                best = v
                first = c
    return first


@njit(cache=True, nogil=True)
def _keep_field(lm, L, i, dist, mind):
    """Store ``dist`` as landmark ``i``'s field and fold it into ``mind`` (the least distance to
    any landmark so far); returns the reachable cell farthest from every landmark so far, the
    next landmark (-1 when none is left)."""
    far = -1
    fd = 0.0
    for c in range(dist.shape[0]):
        d = dist[c]
        lm[c * L + i] = d
        if d < mind[c]:
            mind[c] = d
        m = mind[c]
        if m < np.inf and m > fd:
            fd = m
            far = c
    return far


@njit(cache=True, nogil=True)
def _repeat_last(lm, cells, L, n):
    """A component smaller than ``L`` distinct cells: repeat field ``n - 1`` (harmless duplicates)."""
    N = lm.shape[0] // L
    for i in range(n, L):
        cells[i] = cells[n - 1]
        for c in range(N):
            lm[c * L + i] = lm[c * L + n - 1]


@njit(cache=True, nogil=True)
def build_landmarks(free, W, n_landmarks, rk, rg, ri, rn, heads):
    """Farthest-point landmarks and their distance fields.

    Parameters
    ----------
    free : uint8 array, shape (N,)
        Padded free mask (border lethal), with at least one free cell.
    W : int
        Padded row stride.
    n_landmarks : int
        Number of landmarks ``L`` (fewer if the component of the first one has fewer cells).
    rk, rg, ri, rn, heads
        Scratch radix queue (:func:`terrapath._core.radix_queue.queue_new`).

    Returns
    -------
    (lm, cells)
        ``lm``: float64 array, shape (N * L,), ``lm[c * L + i]`` = distance in steps from landmark
        ``i`` to cell ``c`` (``inf`` if unreachable); ``cells``: int64 array, shape (L,), the
        landmarks' flat indices.
    """
    N = free.shape[0]
    first = _first_landmark(free, W)
    L = n_landmarks
    lm = np.empty(N * L, dtype=np.float64)
    cells = np.empty(L, dtype=np.int64)
    dist = np.empty(N, dtype=np.float64)
    mind = np.full(N, np.inf)
    src = first
    n = 0
    for i in range(L):
        cells[i] = src
        rk, rg, ri, rn = uniform_distances(free, W, src, dist, rk, rg, ri, rn, heads)
        n += 1
        far = _keep_field(lm, L, i, dist, mind)
        if far < 0:
            break
        src = far
    if n < L:
        _repeat_last(lm, cells, L, n)
    return lm, cells


@njit(cache=True, nogil=True)
def build_weighted_landmarks(free, hcost, mask, W, n_landmarks):
    """Farthest-point landmarks and their exact cost fields on a map with several cell costs.

    The fields of :func:`build_landmarks` over the weighted graph of
    :func:`terrapath._core.astar.astar_search` (edge cost = step length x mean of the two cell
    costs, cell units), each one Dijkstra (:func:`terrapath._core.dijkstra.dijkstra_field`);
    landmarks are chosen as there (the free cell nearest the lower-left corner, then each at the
    reachable cell of largest least cost from those chosen), so they sit on the map's periphery.

    Parameters
    ----------
    free : uint8 array, shape (N,)
        Padded free mask with at least one free cell.
    hcost, mask : float64 and uint8 arrays, shape (N,)
        Half-costs and allowed moves of the padded map (as the A* kernel takes them).
    W : int
        Padded row stride.
    n_landmarks : int
        ``L``.

    Returns
    -------
    (lm, cells)
        ``lm[c * L + i]`` = least cost (cell units) between landmark ``i`` and cell ``c``
        (``inf`` if unreachable); ``cells`` the landmarks' flat indices.
    """
    N = free.shape[0]
    first = _first_landmark(free, W)
    L = n_landmarks
    lm = np.empty(N * L, dtype=np.float64)
    cells = np.empty(L, dtype=np.int64)
    mind = np.full(N, np.inf)
    src = first
    n = 0
    for i in range(L):
        cells[i] = src
        dist = dijkstra_field(hcost, mask, W, src)
        n += 1
        far = _keep_field(lm, L, i, dist, mind)
        if far < 0:
            break
        src = far
    if n < L:
        _repeat_last(lm, cells, L, n)
    return lm, cells
