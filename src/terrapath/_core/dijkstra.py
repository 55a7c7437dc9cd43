"""Dijkstra cost-to-go field over the 8-connected grid graph (Dijkstra 1959).

Same graph as :mod:`.astar` (no corner cutting, edge cost = step length x mean of the two cell
costs). The graph is undirected (both the edge cost and the corner rule are symmetric), so the
distance *from* the goal is the cost *to* the goal from every cell: the exact, obstacle-aware
heuristic that Hybrid A* uses later.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .astar import move_offsets
from .heap import heap_grow, heap_pop, heap_push
from .protocol import GROW, N_STATE, RUNNING, ST_HEAP_SIZE, ST_STATUS

__all__ = ["dijkstra_field"]


@njit(cache=True, nogil=True)
def _dijkstra_run(hcost, mask, W, off, step, dist, done, keys, ties, items, state):
    """The Dijkstra loop; stops with GROW when the heap needs room (no array re-binding inside)."""
    size = state[ST_HEAP_SIZE]
    cap = keys.shape[0]
    state[ST_STATUS] = RUNNING
    while size > 0:
        if size + 8 > cap:
            # An expansion pushes at most 8 entries: let the caller grow the heap and resume.
            state[ST_STATUS] = GROW
            break
        # 1. Pop the least distance; skip cells already settled (stale entries).
        p = items[0]
        size = heap_pop(keys, ties, items, size)
        if done[p] != 0:
            continue
        # 2. Settle it and relax each allowed move (the move mask applies the corner rule).
        done[p] = 1
        dp = dist[p]
        m = mask[p]
        cp = hcost[p]
        for k in range(8):
            if ((m >> k) & 1) == 0:
                continue
            q = p + off[k]
            if done[q] != 0:
                continue
            nd = dp + step[k] * (cp + hcost[q])
            if nd < dist[q]:
                dist[q] = nd
                size = heap_push(keys, ties, items, size, nd, nd, q)
    state[ST_HEAP_SIZE] = size


@njit(cache=True, nogil=True)
def dijkstra_field(hcost, mask, W, source):
    """Cost from ``source`` to every cell, in cell units.

    Parameters
    ----------
    hcost : float64 array, shape (N,)
        Half the cell cost of each padded cell (as :func:`terrapath._core.astar.astar_search`).
    mask : uint8 array, shape (N,)
        Allowed moves per cell (:func:`terrapath._core.astar.build_move_mask`).
    W : int
        Padded row stride.
    source : int
        Flat index of the source (the goal of later queries).

    Returns
    -------
    float64 array, shape (N,)
        Cost-to-go in cell units; ``inf`` where unreachable (and on the padding).
    """
    off, step, _dx, _dy = move_offsets(W)
    n = hcost.shape[0]
    dist = np.full(n, np.inf)
    done = np.zeros(n, dtype=np.uint8)
    keys = np.empty(1024, dtype=np.float64)
    ties = np.empty(1024, dtype=np.float64)
    items = np.empty(1024, dtype=np.int32)
    dist[source] = 0.0
    # The protocol's layout (:mod:`.protocol`; only the heap size and the status are used).
    state = np.zeros(N_STATE, dtype=np.int64)
    state[ST_HEAP_SIZE] = heap_push(keys, ties, items, 0, 0.0, 0.0, source)
    while True:
        _dijkstra_run(hcost, mask, W, off, step, dist, done, keys, ties, items, state)
        if state[ST_STATUS] != GROW:
            return dist
        # Growing here, outside the search loop, keeps the loop free of array re-binding.
        keys, ties, items = heap_grow(keys, ties, items, state[ST_HEAP_SIZE])
