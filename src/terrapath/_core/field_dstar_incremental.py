"""Incremental Field D*: D* Lite over the interpolated node costs (Ferguson and Stentz 2006).

D. Ferguson and A. Stentz, "The Field D* Algorithm for Improved Path Planning and Replanning in
Uniform and Non-Uniform Cost Environments", Journal of Field Robotics 23(2), 2006, section 4: Field
D* is D* Lite (Koenig and Likhachev 2002) in which a node's one-step look-ahead ``rhs`` is the
interpolated node cost. This module keeps the lattice, layout and every cost formula of
:mod:`.field_dstar` (imported, not copied) and adds what re-planning needs.

State
-----
Per node (cell corner, padded flat layout of :mod:`.field_dstar`): ``g``, ``rhs``, the current
key ``kc1``/``kc2`` and the ``inq`` flag of the lazy queue of :mod:`.dstar_lite`, and ``seed``:
the cost of the straight segment to the goal for the corners of the goal's cell(s)
(:func:`.field_dstar.seed_goal`), ``+inf`` elsewhere. The invariant is
``rhs(n) = min(seed(n), node_cost(n))`` (``node_cost`` only for usable nodes), exactly the value
the one-shot search of :func:`.field_dstar.search` converges to.

Keys are ``[min(g, rhs) + hw |n - start| + k_m; min(g, rhs)]`` with
``hw = w x min_cost / sqrt(2)``, the monotone-key scale of :mod:`.field_dstar` (``min_cost`` the
smallest cell cost since the last reset); ``k_m`` grows by ``hw |last start - new start|`` when
the start moves.

Repairs
-------
* An over-consistent node (``g > rhs``) settles ``g = rhs`` and lowers ``rhs`` of its usable
  neighbours through the two edges that end at it (:func:`.field_dstar.update_from`; the edge
  costs are monotone in the end values, so the running minimum stays exact).
* An under-consistent node (``g < rhs``: its value rose) gets ``g = +inf``; each neighbour whose
  ``rhs`` may have come through it (its value through those two edges, with the old ``g``,
  reaches its ``rhs``) is re-evaluated in full with :func:`.field_dstar.node_cost`.
* A changed cell changes the node cost of the 4 x 4 nodes around it (the two cells beside each edge
  and the cell beyond it, up to two cells away), the usable flag of its 4 corners
  (:func:`.field_dstar.usable_nodes` on a window) and, near the goal, the seeds; those nodes get
  ``rhs`` recomputed and are re-queued (:func:`update_cells`).

Termination
-----------
The start is a point, not a node: its cost interpolates over the corners of its cell(s)
(:func:`.field_dstar.point_step`). The search stops, as the one-shot search does, once the
smallest key reaches the start's cost plus :func:`.field_dstar.start_margin` (plus ``k_m``): then
every inconsistent corner has ``min(g, rhs) >= g_start + c_max`` and cannot change the start's
cost, while every node with a smaller key is consistent with its optimal value (D* Lite's
invariant), which is what the path extraction (:func:`.field_dstar.extract_path`) reads.
All kernels release the GIL and also run with ``NUMBA_DISABLE_JIT=1``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .dstar_lite import drop_stale, queue_push, queue_reserve
from .field_dstar import (
    _cell_range,
    edge_tables,
    node_cost,
    point_step,
    seed_goal,
    update_from,
    usable_nodes,
)
from .heap import heap_pop
from .protocol import (
    EXHAUSTED,
    FOUND,
    FS_G_START,
    GROW,
    LIMIT,
    RUNNING,
    ST_EXPANSIONS,
    ST_HEAP_SIZE,
    ST_STATUS,
)

# The status codes are those of :mod:`.protocol`, re-exported here for older callers.
__all__ = [
    "EXHAUSTED",
    "FOUND",
    "LIMIT",
    "compute_seed",
    "queue_goal",
    "refresh_usable",
    "search",
    "update_cells",
]

_INF = np.inf

#: room an expansion may need in the heap (at most 9 pushes)
_ROOM = 10


@njit(cache=True, nogil=True, inline="always")
def _update_vertex(n, WN, sx, sy, hw, km, g, rhs, kc1, kc2, inq, keys, ties, items, size):
    """D* Lite's ``UpdateVertex`` with the Euclidean key of the corner lattice."""
    gn = g[n]
    rn = rhs[n]
    if gn != rn:
        m = gn if gn < rn else rn
        v = n // WN
        dx = n - v * WN - sx
        dy = v - sy
        k1 = m + hw * math.sqrt(dx * dx + dy * dy) + km
        if inq[n] == 0 or kc1[n] != k1 or kc2[n] != m:
            size = queue_push(keys, ties, items, size, n, k1, m, kc1, kc2, inq)
    else:
        inq[n] = 0
    return size


@njit(cache=True, nogil=True, inline="always")
def _rhs_of(n, cell, usable, seed, g, s1, s2, cc, cb, cf):
    """``min(seed(n), node_cost(n))``, the node cost only for a usable node."""
    r = seed[n]
    if usable[n] != 0:
        v = node_cost(cell, g, n, s1, s2, cc, cb, cf)
        if v < r:
            r = v
    return r


# ---------------------------------------------------------------------------- map changes
@njit(cache=True, nogil=True)
def refresh_usable(cell, usable, WN, HN, x0, y0, x1, y1):
    """Recompute ``usable`` of the nodes ``[x0, x1] x [y0, y1]`` (padded) after cells changed.

    Runs :func:`.field_dstar.usable_nodes` on a window of cells around them (a node reads its 4
    cells) and copies the interior back; nodes on the padding stay unusable.
    """
    if x0 < 1:
        x0 = 1
    if y0 < 1:
        y0 = 1
    if x1 > WN - 2:
        x1 = WN - 2
    if y1 > HN - 2:
        y1 = HN - 2
    if x0 > x1 or y0 > y1:
        return
    ww = x1 - x0 + 3
    wh = y1 - y0 + 3
    win = np.empty(ww * wh)
    for j in range(wh):
        src = (y0 - 1 + j) * WN + x0 - 1
        for i in range(ww):
            win[j * ww + i] = cell[src + i]
    wu = usable_nodes(win, ww, wh)
    for j in range(1, wh - 1):
        dst = (y0 - 1 + j) * WN + x0 - 1
        for i in range(1, ww - 1):
            usable[dst + i] = wu[j * ww + i]


@njit(cache=True, nogil=True)
def compute_seed(cell, usable, WN, gx, gy, seed, pos):
    """Recompute ``seed`` on the corners of the goal's cell(s) with :func:`.field_dstar.seed_goal`.

    ``pos`` is int32 scratch of one entry per node (seed_goal's heap writes it).
    """
    glx, ghx = _cell_range(gx)
    gly, ghy = _cell_range(gy)
    for cy in range(gly, ghy + 2):
        for cx in range(glx, ghx + 2):
            seed[cy * WN + cx] = _INF
    keys = np.empty(16)
    ties = np.empty(16)
    items = np.empty(16, dtype=np.int32)
    seed_goal(cell, usable, WN, gx, gy, gx, gy, 0.0, seed, keys, ties, items, pos)


@njit(cache=True, nogil=True)
def queue_goal(
    cell, usable, seed, WN, gx, gy, sx, sy, hw, km, g, rhs, kc1, kc2, inq, keys, ties, items, size
):
    """Re-evaluate ``rhs`` of the goal's corners and (re-)queue them. Returns the heap size.

    With ``g = rhs = +inf`` everywhere this is D* Lite's ``Initialize``; after the seeds changed it
    is their repair.
    """
    s1, s2, cc, cb, cf, _a, _b, _c, _d, _nb, _nbx, _nby, _via = edge_tables(WN)
    glx, ghx = _cell_range(gx)
    gly, ghy = _cell_range(gy)
    for cy in range(gly, ghy + 2):
        for cx in range(glx, ghx + 2):
            n = cy * WN + cx
            r = _rhs_of(n, cell, usable, seed, g, s1, s2, cc, cb, cf)
            if r != rhs[n]:
                rhs[n] = r
                size = _update_vertex(
                    n, WN, sx, sy, hw, km, g, rhs, kc1, kc2, inq, keys, ties, items, size
                )
    return size


@njit(cache=True, nogil=True)
def update_cells(
    cell,
    usable,
    seed,
    pos,
    WN,
    HN,
    cells,
    costs,
    gx,
    gy,
    sx,
    sy,
    hw,
    km,
    searched,
    g,
    rhs,
    kc1,
    kc2,
    inq,
    keys,
    ties,
    items,
    size,
):
    """Apply new cell costs and repair ``rhs`` of every node whose interpolated cost may change.

    Parameters
    ----------
    cell : float64 array, shape (N,)
        Padded cell costs per cell unit (``+inf`` lethal); updated in place.
    usable : uint8 array, shape (N,)
        Usable nodes (:func:`.field_dstar.usable_nodes`); updated in place.
    seed : float64 array, shape (N,)
        Goal seeds (module docstring); updated in place when a change is near the goal.
    pos : int32 array, shape (N,)
        Scratch for :func:`compute_seed`.
    WN, HN : int
        Row stride and number of rows.
    cells : int64 array, shape (K,)
        Flat padded indices of the changed cells.
    costs : float64 array, shape (K,)
        Their new costs.
    gx, gy, sx, sy : float
        Goal and start (the start the keys are computed for), padded cell units.
    hw, km : float
        Heuristic scale and key modifier.
    searched : bool
        False before the first search: only the map arrays (and seeds) change.
    g, rhs, kc1, kc2, inq, keys, ties, items :
        Search state and queue; the heap must have room for ``16 K + 9`` more entries.
    size : int

    Returns
    -------
    int
        The new heap size.
    """
    K = cells.shape[0]
    if K == 0:
        return size
    x0 = WN
    y0 = HN
    x1 = -1
    y1 = -1
    glx, ghx = _cell_range(gx)
    gly, ghy = _cell_range(gy)
    near_goal = False
    for i in range(K):
        p = cells[i]
        cell[p] = costs[i]
        py = p // WN
        px = p - py * WN
        x0 = min(x0, px)
        x1 = max(x1, px)
        y0 = min(y0, py)
        y1 = max(y1, py)
        # seed_goal reads the goal's cells, their orthogonal neighbours and the usable flags
        # of their corners (which read the cells around those).
        if glx - 2 <= px <= ghx + 2 and gly - 2 <= py <= ghy + 2:
            near_goal = True
    # Cell (i, j) has corners (i..i+1, j..j+1).
    if (x1 - x0 + 4) * (y1 - y0 + 4) <= 16 * K + 256:
        refresh_usable(cell, usable, WN, HN, x0, y0, x1 + 1, y1 + 1)
    else:
        for i in range(K):
            p = cells[i]
            py = p // WN
            px = p - py * WN
            refresh_usable(cell, usable, WN, HN, px, py, px + 1, py + 1)
    if near_goal:
        compute_seed(cell, usable, WN, gx, gy, seed, pos)
    if not searched:
        return size
    s1, s2, cc, cb, cf, _a, _b, _c, _d, _nb, _nbx, _nby, _via = edge_tables(WN)
    for i in range(K):
        p = cells[i]
        for dv in range(-1, 3):
            for du in range(-1, 3):
                n = p + dv * WN + du
                r = _rhs_of(n, cell, usable, seed, g, s1, s2, cc, cb, cf)
                if r != rhs[n]:
                    rhs[n] = r
                    size = _update_vertex(
                        n, WN, sx, sy, hw, km, g, rhs, kc1, kc2, inq, keys, ties, items, size
                    )
    if near_goal:
        size = queue_goal(
            cell,
            usable,
            seed,
            WN,
            gx,
            gy,
            sx,
            sy,
            hw,
            km,
            g,
            rhs,
            kc1,
            kc2,
            inq,
            keys,
            ties,
            items,
            size,
        )
    return size


# ---------------------------------------------------------------------------- the search
@njit(cache=True, nogil=True)
def _search_run(
    cell,
    usable,
    seed,
    WN,
    sx,
    sy,
    gx,
    gy,
    hw,
    km,
    margin,
    g,
    rhs,
    kc1,
    kc2,
    inq,
    keys,
    ties,
    items,
    state,
    fstate,
    limit,
):
    """The loop of :func:`search`; stops with GROW when the heap may overflow."""
    s1, s2, cc, cb, cf, s1x, s1y, s2x, s2y, nb, _nbx, _nby, via = edge_tables(WN)
    ilo, ihi = _cell_range(sx)
    jlo, jhi = _cell_range(sy)
    ihi += 1
    jhi += 1
    size = state[ST_HEAP_SIZE]
    expansions = state[ST_EXPANSIONS]
    gstart = fstate[FS_G_START]
    stop = expansions + limit
    cap = keys.shape[0]
    status = RUNNING
    through = np.zeros(8, dtype=np.uint8)
    # ComputeShortestPath of D* Lite (Koenig and Likhachev 2002) over the interpolated node
    # costs, as Field D* (Ferguson and Stentz 2006) runs it:
    while True:
        # 1. Drop stale heap entries; stop once the queue is empty or its least key reaches the
        # start's cost plus the margin (module docstring), or the chunk is done.
        size = drop_stale(keys, ties, items, size, kc1, kc2, inq)
        if size == 0:
            status = FOUND if gstart < _INF else EXHAUSTED
            break
        t1 = keys[0]
        if t1 >= gstart + margin + km:
            status = FOUND
            break
        if expansions >= stop:
            status = LIMIT
            break
        if size + _ROOM > cap:
            status = GROW
            break
        # 2. u := U.Top(); if its key is out of date (k_old < CalculateKey(u)), re-key it.
        t2 = -ties[0]
        u = items[0]
        size = heap_pop(keys, ties, items, size)
        gu = g[u]
        ru = rhs[u]
        mu = gu if gu < ru else ru
        v = u // WN
        uu = u - v * WN
        dx = uu - sx
        dy = v - sy
        n1 = mu + hw * math.sqrt(dx * dx + dy * dy) + km
        if t1 < n1 or (t1 == n1 and t2 < mu):
            # A lower bound from before the start moved: re-key.
            size = queue_push(keys, ties, items, size, u, n1, mu, kc1, kc2, inq)
            continue
        expansions += 1
        if gu > ru:
            # 3. Over-consistent: g(u) = rhs(u); lower rhs of each usable neighbour through the
            # two edges that end at u, and UpdateVertex it.
            g[u] = ru
            inq[u] = 0
            for k in range(8):
                m = u + nb[k]
                if usable[m] == 0:
                    continue
                val = update_from(cell, g, m, k, s1, s2, cc, cb, cf, via)
                if val < rhs[m]:
                    rhs[m] = val
                    size = _update_vertex(
                        m, WN, sx, sy, hw, km, g, rhs, kc1, kc2, inq, keys, ties, items, size
                    )
        else:
            # 4. Under-consistent: g(u) = inf; the neighbours whose rhs may have come through u
            # (value via u with the old g reaches their rhs) are re-evaluated in full, then u
            # itself (UpdateVertex).
            for k in range(8):
                m = u + nb[k]
                through[k] = 0
                if usable[m] == 0:
                    continue
                a = update_from(cell, g, m, k, s1, s2, cc, cb, cf, via)
                if a < _INF and a <= rhs[m]:
                    through[k] = 1
            g[u] = _INF
            for k in range(8):
                if through[k] == 0:
                    continue
                m = u + nb[k]
                r = _rhs_of(m, cell, usable, seed, g, s1, s2, cc, cb, cf)
                if r != rhs[m]:
                    rhs[m] = r
                    size = _update_vertex(
                        m, WN, sx, sy, hw, km, g, rhs, kc1, kc2, inq, keys, ties, items, size
                    )
            size = _update_vertex(
                u, WN, sx, sy, hw, km, g, rhs, kc1, kc2, inq, keys, ties, items, size
            )
        # 5. A corner of the start's cell(s) changed: recompute the start's interpolated cost.
        if ilo <= uu <= ihi and jlo <= v <= jhi:
            gstart = point_step(
                cell, g, WN, sx, sy, gx, gy, s1, s2, cc, cb, cf, s1x, s1y, s2x, s2y
            )[0]
    state[ST_HEAP_SIZE] = size
    state[ST_EXPANSIONS] = expansions
    state[ST_STATUS] = status
    fstate[FS_G_START] = gstart


@njit(cache=True, nogil=True)
def search(
    cell,
    usable,
    seed,
    WN,
    sx,
    sy,
    gx,
    gy,
    hw,
    km,
    margin,
    g,
    rhs,
    kc1,
    kc2,
    inq,
    keys,
    ties,
    items,
    state,
    fstate,
    limit,
):
    """Repair the node values until the start's cost is final, for at most ``limit`` expansions.

    Parameters
    ----------
    cell, usable, seed : node/cell arrays (module docstring), shape (N,)
    WN : int
        Row stride.
    sx, sy, gx, gy : float
        Start and goal, padded cell units.
    hw, km : float
        Heuristic scale and key modifier.
    margin : float
        :func:`.field_dstar.start_margin` of the start.
    g, rhs, kc1, kc2, inq : search state, shape (N,)
    keys, ties, items : the lazy heap, ``state[ST_HEAP_SIZE]`` entries.
    state : int64 array, shape (N_STATE,)
        ``[heap size, expansions, -1 (no best node), status]`` (:mod:`.protocol`); FOUND,
        EXHAUSTED or LIMIT.
    fstate : float64 array, shape (1,)
        ``[start's cost]``: pass :func:`.field_dstar.start_cost` of the current ``g``; kept up
        to date as the start's corners change.
    limit : int

    Returns
    -------
    (keys, ties, items)
        The heap arrays (new ones when it grew).
    """
    stop = state[ST_EXPANSIONS] + limit
    while True:
        _search_run(
            cell,
            usable,
            seed,
            WN,
            sx,
            sy,
            gx,
            gy,
            hw,
            km,
            margin,
            g,
            rhs,
            kc1,
            kc2,
            inq,
            keys,
            ties,
            items,
            state,
            fstate,
            stop - state[ST_EXPANSIONS],
        )
        if state[ST_STATUS] != GROW:
            return keys, ties, items
        keys, ties, items, size = queue_reserve(
            keys, ties, items, state[ST_HEAP_SIZE], kc1, kc2, inq, _ROOM
        )
        state[ST_HEAP_SIZE] = size
