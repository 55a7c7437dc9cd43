"""8-connected grid A* on a flat, padded cost array (Hart, Nilsson and Raphael 1968).

Graph
-----
Nodes are cell centres. A cell moves to its 8 neighbours; an orthogonal step has length 1 and a
diagonal step sqrt(2) (cell units). A diagonal move needs both orthogonal neighbours free (the
Moving AI "no corner cutting" rule), so a path never squeezes between two diagonally touching
lethal cells. The edge cost is ``length x (c_a + c_b) / 2``: exactly the line integral of the cell
cost along the segment between the two centres (half of it lies in each cell; a diagonal passes the
shared corner, which has zero length).

Layout
------
Every per-cell array is flat over the map padded by one lethal cell on each side, with row stride
``W = nx + 2``: cell ``(ix, iy)`` is ``(iy + 1) * W + ix + 1`` and the 8 neighbours are fixed
offsets, so the inner loop has no bounds checks. :func:`build_move_mask` precomputes, per cell, a
byte whose bit ``k`` says whether move ``k`` is allowed (target free and, for a diagonal, both
orthogonal neighbours free); the search then never looks at lethal cells or corner cells.

Buffers are reused between queries. ``stamp`` tells whether ``g``/``parent`` of a cell belong to
the current query: ``stamp == open_tag`` means "seen in this query, g valid", ``stamp ==
open_tag + 1`` means "closed". The adapter bumps ``open_tag`` by 2 per query, so no per-cell array
is re-initialised.

Search
------
``f = g + w * h`` with ``h`` = octile distance x the map's minimum cell cost (admissible and
consistent; with ``w > 1`` the path is within ``w`` x optimal, without re-opening closed nodes:
Likhachev, Gordon and Thrun 2003). Ties in ``f`` go to the larger ``g``. The open list is the
lazy-deletion heap of :mod:`.heap`. The search runs in chunks of at most ``limit`` expansions and
keeps its whole state in the arrays passed in, so the caller can check a wall-clock deadline
between chunks (numba cannot read the clock cheaply) and resume: the kernel protocol of
:mod:`.protocol` (state layout and status codes).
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

# The status codes are those of :mod:`.protocol`, re-exported here for older callers.
__all__ = [
    "EXHAUSTED",
    "FOUND",
    "LIMIT",
    "RUNNING",
    "astar_search",
    "build_move_mask",
    "extract_path",
    "move_offsets",
    "uniform_cost",
]

#: Relative margin taken off each landmark bound: the fields are float sums of up to ~10**6
#: terms, so their rounding (about 1e-16 x terms, relative) stays far below it and the bound
#: stays admissible.
LM_SLACK = 1e-10

#: move k: (dx, dy); bits 0-3 orthogonal (E, W, N, S), bits 4-7 diagonal (NE, NW, SE, SW)
MOVE_DX = np.array([1, -1, 0, 0, 1, -1, 1, -1], dtype=np.int64)
MOVE_DY = np.array([0, 0, 1, -1, 1, 1, -1, -1], dtype=np.int64)


@njit(cache=True, nogil=True)
def move_offsets(W):
    """Flat offsets, step lengths, dx and dy of the 8 moves for row stride ``W``."""
    dx = np.array([1, -1, 0, 0, 1, -1, 1, -1], dtype=np.int64)
    dy = np.array([0, 0, 1, -1, 1, 1, -1, -1], dtype=np.int64)
    off = dx + dy * W
    step = np.array([1.0, 1.0, 1.0, 1.0, SQRT2, SQRT2, SQRT2, SQRT2])
    return off, step, dx, dy


@njit(cache=True, nogil=True)
def uniform_cost(cost, lethal):
    """Whether every non-lethal entry of ``cost`` has the same value (flat arrays, same size).

    What :attr:`terrapath.maps.grid.GridMap.is_uniform` says, in one pass without a copy and
    stopping at the first differing cell: it runs on a map's first query.
    """
    n = cost.shape[0]
    i0 = 0
    while i0 < n and lethal[i0]:
        i0 += 1
    if i0 == n:
        return True
    first = cost[i0]
    # Branch-free blocks (they vectorise), with an exit between blocks.
    for b in range(i0, n, 4096):
        bad = 0
        for i in range(b, min(b + 4096, n)):
            bad |= (cost[i] != first) & (lethal[i] == 0)
        if bad:
            return False
    return True


@njit(cache=True, nogil=True)
def build_move_mask(free, W, H):
    """Allowed-move bitmask per cell of a padded ``free`` array.

    Parameters
    ----------
    free : uint8 array, shape (H * W,)
        1 for a free cell, 0 for lethal; the one-cell border must be 0.
    W, H : int
        Padded width and height.

    Returns
    -------
    uint8 array, shape (H * W,)
        Bit ``k`` set when move ``k`` (see :func:`move_offsets`) is allowed from the cell: the
        target is free and, for a diagonal, both orthogonal neighbours are free. 0 on lethal cells.
    """
    off, _step, dx, dy = move_offsets(W)
    mask = np.zeros(H * W, dtype=np.uint8)
    for iy in range(1, H - 1):
        row = iy * W
        for ix in range(1, W - 1):
            p = row + ix
            if free[p] == 0:
                continue
            m = 0
            for k in range(4):
                if free[p + off[k]] != 0:
                    m |= 1 << k
            for k in range(4, 8):
                if free[p + off[k]] != 0 and free[p + dx[k]] != 0 and free[p + dy[k] * W] != 0:
                    m |= 1 << k
            mask[p] = m
    return mask


@njit(cache=True, nogil=True)
def _astar_search_run(
    hcost,
    mask,
    W,
    goal,
    hscale,
    lm,
    lg,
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
    """The search loop of :func:`astar_search`; stops with GROW when the heap is nearly full."""
    off, step, dx, dy = move_offsets(W)
    L = lg.shape[0]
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
        # 2. Pop the open node of least f (ties: larger g); skip stale entries.
        p = items[0]
        fp = keys[0]
        size = heap_pop(keys, ties, items, size)
        if stamp[p] == closed_tag:
            continue  # a stale entry: the cell was closed with a smaller g
        # 3. Close it and track the best node (least heuristic) for a partial result.
        stamp[p] = closed_tag
        expansions += 1
        gp = g[p]
        hp = fp - gp
        if hp < best_h:
            best_h = hp
            best = p
        # 4. Goal test (on expansion, so the goal's g is optimal).
        if p == goal:
            best = p
            best_h = 0.0
            status = FOUND
            break
        # 5. Relax each allowed move (the mask applies the corner rule): a lower g re-parents
        # the neighbour and pushes it with f = g + w h (lazy deletion leaves the old entry).
        m = mask[p]
        if m == 0:
            continue
        py = p // W
        px = p - py * W
        cp = hcost[p]
        for k in range(8):
            if ((m >> k) & 1) == 0:
                continue
            q = p + off[k]
            sq = stamp[q]
            if sq == closed_tag:
                continue
            ng = gp + step[k] * (cp + hcost[q])
            if sq == open_tag and ng >= g[q]:
                continue
            ax = abs(px + dx[k] - gx0)
            ay = abs(py + dy[k] - gy0)
            if ax > ay:
                h = hscale * (ax + OCT * ay)
            else:
                h = hscale * (ay + OCT * ax)
            # Landmark bounds |d_i(q) - d_i(goal)| (none when L = 0), less a rounding margin;
            # NaN (the goal unreachable from landmark i) compares false and is ignored.
            base = q * L
            for i in range(L):
                a = lm[base + i]
                b = lg[i]
                d = abs(a - b) - LM_SLACK * (a + b)
                if d > h:
                    h = d
            if h == np.inf:
                continue  # q and the goal lie in different components: q leads nowhere
            g[q] = ng
            parent[q] = p
            stamp[q] = open_tag
            size = heap_push(keys, ties, items, size, ng + h, ng, q)
    state[ST_HEAP_SIZE] = size
    state[ST_EXPANSIONS] = expansions
    state[ST_NODE] = best
    state[ST_STATUS] = status
    fstate[FS_BEST_H] = best_h


@njit(cache=True, nogil=True)
def astar_search(
    hcost,
    mask,
    W,
    goal,
    hscale,
    lm,
    lg,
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
    """Run (or resume) A* for at most ``limit`` expansions.

    Parameters
    ----------
    hcost : float64 array, shape (N,)
        Half the cell cost (cost per cell unit / 2) of each padded cell; lethal cells are never
        read (the move mask excludes them).
    mask : uint8 array, shape (N,)
        Allowed moves per cell (:func:`build_move_mask`).
    W : int
        Padded row stride.
    goal : int
        Flat index of the goal cell.
    hscale : float
        ``w x min_cost``: the heuristic is ``hscale x octile distance`` (cell units).
    lm, lg : float64 arrays, shapes (N * L,) and (L,)
        Landmarks (ALT: Goldberg and Harrelson 2005; weight 1 only): ``lm[c * L + i]`` is the
        cost (cell units) between landmark ``i`` and cell ``c``, ``inf`` where unreachable
        (:func:`terrapath._core.landmarks.build_weighted_landmarks`); ``lg`` the goal's row,
        NaN where the goal is unreachable from landmark ``i``. The heuristic is then
        ``max(hscale x octile, max_i |d_i(n) - d_i(goal)|)``: the graph is undirected, so each
        bound is admissible and consistent by the triangle inequality, and so is the maximum.
        Empty arrays (``L = 0``): the octile heuristic alone.
    g : float64 array, shape (N,)
        Cost so far (cell units), valid where ``stamp`` is ``open_tag`` or ``open_tag + 1``.
    parent : int32 array, shape (N,)
        Predecessor's flat index (-1 at the start).
    stamp : uint32 array, shape (N,)
        Generation stamps (module docstring).
    open_tag : int
        This query's "seen" stamp; ``open_tag + 1`` is "closed".
    keys, ties, items : heap arrays (:mod:`.heap`), holding ``state[ST_HEAP_SIZE]`` entries.
    state : int64 array, shape (N_STATE,)
        ``[heap size, expansions, best node, status]`` (:mod:`.protocol`); status is one of
        RUNNING, FOUND, EXHAUSTED, LIMIT. ``best node`` is the expanded node with the smallest
        heuristic (the goal when found).
    fstate : float64 array, shape (1,)
        ``[weighted heuristic of the best node]``.
    limit : int
        Maximum number of expansions in this call.

    Returns
    -------
    (keys, ties, items)
        The heap arrays (new, larger arrays if the heap had to grow).
    """
    stop = state[ST_EXPANSIONS] + limit
    while True:
        _astar_search_run(
            hcost,
            mask,
            W,
            goal,
            hscale,
            lm,
            lg,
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
def extract_path(parent, node):
    """Flat indices from the start to ``node`` by following ``parent`` (-1 ends the chain).

    A chain visits each node at most once, so a walk longer than ``parent`` has entries is a
    cycle (parents corrupted): it raises ``RuntimeError`` instead of looping forever.
    """
    n = 0
    p = node
    cap = parent.shape[0]
    while p >= 0:
        n += 1
        if n > cap:
            raise RuntimeError(
                "extract_path: the parent chain is longer than the map has nodes (a cycle); "
                "this is a bug in terrapath, please report it"
            )
        p = parent[p]
    out = np.empty(n, dtype=np.int64)
    p = node
    i = n - 1
    while p >= 0:
        out[i] = p
        i -= 1
        p = parent[p]
    return out
