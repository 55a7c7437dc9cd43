"""D* Lite on terrapath's 8-connected cell graph (Koenig and Likhachev 2002).

S. Koenig and M. Likhachev, "D* Lite", Proc. AAAI 2002, the optimised version of its Figure 4
(with the key modifier ``k_m``): a backward search from the goal that, when edge costs change,
repairs only the part of the cost-to-goal field that the change and the current start need.

Graph
-----
Exactly the graph of :mod:`.astar` (and its arrays): nodes are the cells of the map padded by one
lethal cell on each side, flat with row stride ``W = nx + 2``; a cell moves to its 8 neighbours
where the move mask (:func:`.astar.build_move_mask`: target free and, for a diagonal, both
orthogonal neighbours free) allows it; the edge cost is ``step x (hc[a] + hc[b])`` with ``hc`` half
the cell cost, the line integral between the two centres. The graph is undirected (the mask and the
costs are symmetric), so predecessors and successors coincide.

State
-----
``g`` and ``rhs`` per node, as in the paper: ``rhs(s) = min over moves (c(s, s') + g(s'))`` for
every node but the goal (``rhs = 0``); a node is *inconsistent* when ``g != rhs`` and is then in
the priority queue ``U``. The key is ``[min(g, rhs) + h(start, s) + k_m; min(g, rhs)]``, compared
lexicographically, with ``h = hscale x octile distance``; ``hscale`` must not exceed the smallest
cell cost the map has had since ``g`` was last reset (the adapter rebuilds otherwise), so that
``h`` stays consistent. When the start moves, ``k_m`` grows by ``h(last start, new start)`` and the
keys already queued remain lower bounds (the paper's Lemma 2).

Queue
-----
The shared lazy-deletion heap of :mod:`.heap` instead of a heap with update/remove: each node keeps
its current key in ``kc1``/``kc2`` and an ``inq`` flag, ``U.Update`` pushes a new entry and
``U.Remove`` clears the flag; an entry whose node is not queued or whose key differs from the
node's current key is *stale* and is dropped when it reaches the top (:func:`drop_stale`). The
heap's tie-breaker prefers the larger tie, so the second key component is stored negated. When the
heap fills, :func:`queue_compact` first drops every stale entry and the heap grows only if that
frees less than half of it. The same queue serves :mod:`.field_dstar_incremental`.

After :func:`search` the cost of the start is ``rhs[start]`` (the start itself may be left
over-consistent, as in the paper), and an optimal path follows from the
start the move minimising ``c(s, s') + g(s')`` (the paper, section "D* Lite"): :func:`extract`.
All kernels release the GIL (``nogil=True``), allocate nothing in their loops and also run with
``NUMBA_DISABLE_JIT=1``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .astar import build_move_mask, move_offsets
from .heap import heap_grow, heap_pop, heap_push
from .protocol import (
    EXHAUSTED,
    FOUND,
    GROW,
    LIMIT,
    OCT,
    RUNNING,
    ST_EXPANSIONS,
    ST_HEAP_SIZE,
    ST_STATUS,
)

# The status codes are those of :mod:`.protocol`, re-exported here for older callers.
__all__ = [
    "EXHAUSTED",
    "EXTRACT_FAILED",
    "EXTRACT_OK",
    "FOUND",
    "LIMIT",
    "drop_stale",
    "extract",
    "queue_compact",
    "queue_reserve",
    "refresh_mask",
    "search",
    "seed",
    "update_cells",
    "update_vertex",
]

_INF = np.inf

#: :func:`extract` codes
EXTRACT_OK = 0
EXTRACT_FAILED = 1  # no finite, strictly descending move (cannot happen after FOUND)

#: room an expansion may need in the heap (it pushes at most 9 entries)
_ROOM = 10


# ---------------------------------------------------------------------------- the lazy queue
@njit(cache=True, nogil=True, inline="always")
def queue_push(keys, ties, items, size, n, k1, k2, kc1, kc2, inq):
    """Queue node ``n`` with key ``[k1; k2]`` (or re-key it). Returns the new heap size."""
    kc1[n] = k1
    kc2[n] = k2
    inq[n] = 1
    return heap_push(keys, ties, items, size, k1, -k2, n)


@njit(cache=True, nogil=True, inline="always")
def _valid(keys, ties, items, i, kc1, kc2, inq):
    """Whether heap entry ``i`` is the current entry of a queued node."""
    n = items[i]
    return inq[n] != 0 and keys[i] == kc1[n] and -ties[i] == kc2[n]


@njit(cache=True, nogil=True, inline="always")
def drop_stale(keys, ties, items, size, kc1, kc2, inq):
    """Pop stale entries off the top so that ``keys[0]`` is ``U.TopKey()``. Returns the size."""
    while size > 0 and not _valid(keys, ties, items, 0, kc1, kc2, inq):
        size = heap_pop(keys, ties, items, size)
    return size


@njit(cache=True, nogil=True)
def queue_compact(keys, ties, items, size, kc1, kc2, inq):
    """Rebuild the heap in place from its valid entries only (one per node). Returns the size."""
    tk = keys[:size].copy()
    tt = ties[:size].copy()
    ti = items[:size].copy()
    n = 0
    for i in range(size):
        q = ti[i]
        # inq == 2 marks a node already kept, so a duplicate of its current entry is dropped too.
        if inq[q] == 1 and tk[i] == kc1[q] and -tt[i] == kc2[q]:
            n = heap_push(keys, ties, items, n, tk[i], tt[i], q)
            inq[q] = 2
    for i in range(n):
        inq[items[i]] = 1
    return n


@njit(cache=True, nogil=True)
def queue_reserve(keys, ties, items, size, kc1, kc2, inq, room):
    """Make room for ``room`` more entries: compact, then grow if still more than half full.

    Returns ``(keys, ties, items, size)``, new arrays when the heap grew.
    """
    if size + room <= keys.shape[0]:
        return keys, ties, items, size
    size = queue_compact(keys, ties, items, size, kc1, kc2, inq)
    while 2 * (size + room) > keys.shape[0]:
        keys, ties, items = heap_grow(keys, ties, items, size)
    return keys, ties, items, size


@njit(cache=True, nogil=True, inline="always")
def _octile(p, q, W):
    py = p // W
    qy = q // W
    ax = abs(p - py * W - (q - qy * W))
    ay = abs(py - qy)
    if ax > ay:
        return ax + OCT * ay
    return ay + OCT * ax


@njit(cache=True, nogil=True, inline="always")
def update_vertex(n, start, W, hscale, km, g, rhs, kc1, kc2, inq, keys, ties, items, size):
    """The paper's ``UpdateVertex``: queue ``n`` with its key if inconsistent, else dequeue it."""
    gn = g[n]
    rn = rhs[n]
    if gn != rn:
        m = gn if gn < rn else rn
        k1 = m + hscale * _octile(n, start, W) + km
        if inq[n] == 0 or kc1[n] != k1 or kc2[n] != m:
            size = queue_push(keys, ties, items, size, n, k1, m, kc1, kc2, inq)
    else:
        inq[n] = 0
    return size


@njit(cache=True, nogil=True, inline="always")
def _best_rhs(n, hcost, mask, off, step, g):
    """``min over allowed moves (c(n, s') + g(s'))`` (``+inf`` for a node without moves)."""
    best = _INF
    m = mask[n]
    if m == 0:
        return best
    hn = hcost[n]
    for k in range(8):
        if (m >> k) & 1:
            q = n + off[k]
            v = step[k] * (hn + hcost[q]) + g[q]
            if v < best:
                best = v
    return best


# ---------------------------------------------------------------------------- map changes
@njit(cache=True, nogil=True)
def refresh_mask(free, mask, W, H, x0, y0, x1, y1):
    """Recompute the move mask of the padded cells ``[x0, x1] x [y0, y1]`` after ``free`` changed.

    Runs :func:`.astar.build_move_mask` on a window one cell wider on each side (a cell's mask
    depends only on its 3 x 3 neighbourhood) and copies the result back. Padding cells keep 0.
    """
    if x0 < 1:
        x0 = 1
    if y0 < 1:
        y0 = 1
    if x1 > W - 2:
        x1 = W - 2
    if y1 > H - 2:
        y1 = H - 2
    if x0 > x1 or y0 > y1:
        return
    ww = x1 - x0 + 3
    wh = y1 - y0 + 3
    win = np.empty(ww * wh, dtype=np.uint8)
    for j in range(wh):
        src = (y0 - 1 + j) * W + x0 - 1
        for i in range(ww):
            win[j * ww + i] = free[src + i]
    wm = build_move_mask(win, ww, wh)
    for j in range(1, wh - 1):
        dst = (y0 - 1 + j) * W + x0 - 1
        for i in range(1, ww - 1):
            mask[dst + i] = wm[j * ww + i]


@njit(cache=True, nogil=True)
def update_cells(
    hcost,
    free,
    mask,
    W,
    H,
    cells,
    half,
    goal,
    start,
    hscale,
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
    """Apply new cell costs and repair ``rhs`` of every node whose edges changed.

    Parameters
    ----------
    hcost : float64 array, shape (N,)
        Half cell cost per padded cell (``+inf`` lethal); updated in place.
    free, mask : uint8 arrays, shape (N,)
        Free flags and move masks (:mod:`.astar`); updated in place.
    W, H : int
        Padded width and height.
    cells : int64 array, shape (K,)
        Flat padded indices of the changed cells.
    half : float64 array, shape (K,)
        Their new half costs (``+inf`` lethal).
    goal, start : int
        Flat indices of the goal and of the start the keys are computed for.
    hscale, km : float
        Heuristic scale and key modifier.
    searched : bool
        False before the first search: only the map arrays change.
    g, rhs, kc1, kc2, inq, keys, ties, items :
        Search state and queue; the heap must have room for ``9 K`` more entries.
    size : int
        Heap size.

    Returns
    -------
    int
        The new heap size.

    Notes
    -----
    An edge's cost depends on its two cells and its existence (the corner rule) on the cells
    orthogonal to a diagonal move; every such cell of a changed cell's edges lies in its 3 x 3
    neighbourhood, and so do both ends of each affected edge. Recomputing ``rhs`` of those nodes
    from scratch (instead of the paper's per-edge tests) is the same repair for the graph.
    """
    K = cells.shape[0]
    if K == 0:
        return size
    x0 = W
    y0 = H
    x1 = -1
    y1 = -1
    for i in range(K):
        p = cells[i]
        hcost[p] = half[i]
        free[p] = 1 if half[i] < _INF else 0
        py = p // W
        px = p - py * W
        x0 = min(x0, px)
        x1 = max(x1, px)
        y0 = min(y0, py)
        y1 = max(y1, py)
    # One window over the changes' bounding box when it is compact, else one per cell.
    if (x1 - x0 + 5) * (y1 - y0 + 5) <= 25 * K + 256:
        refresh_mask(free, mask, W, H, x0 - 1, y0 - 1, x1 + 1, y1 + 1)
    else:
        for i in range(K):
            p = cells[i]
            py = p // W
            px = p - py * W
            refresh_mask(free, mask, W, H, px - 1, py - 1, px + 1, py + 1)
    if not searched:
        return size
    off, step, _dx, _dy = move_offsets(W)
    for i in range(K):
        p = cells[i]
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                s = p + dy * W + dx
                if s == goal:
                    continue
                r = _best_rhs(s, hcost, mask, off, step, g)
                if r != rhs[s]:
                    rhs[s] = r
                    size = update_vertex(
                        s, start, W, hscale, km, g, rhs, kc1, kc2, inq, keys, ties, items, size
                    )
    return size


@njit(cache=True, nogil=True)
def seed(goal, start, W, hscale, g, rhs, kc1, kc2, inq, keys, ties, items):
    """The paper's ``Initialize`` on arrays already reset (``g = rhs = +inf``, ``inq = 0``).

    Returns the heap size (1).
    """
    rhs[goal] = 0.0
    return queue_push(
        keys, ties, items, 0, goal, hscale * _octile(goal, start, W), 0.0, kc1, kc2, inq
    )


# ---------------------------------------------------------------------------- the search
@njit(cache=True, nogil=True)
def _search_run(
    hcost, mask, W, start, goal, hscale, km, g, rhs, kc1, kc2, inq, keys, ties, items, state, limit
):
    """The loop of :func:`search`; stops with GROW when the heap may overflow."""
    off, step, _dx, _dy = move_offsets(W)
    size = state[ST_HEAP_SIZE]
    expansions = state[ST_EXPANSIONS]
    stop = expansions + limit
    cap = keys.shape[0]
    status = RUNNING
    # ComputeShortestPath of Koenig and Likhachev 2002 (the optimised version of Figure 4):
    while True:
        # 1. Drop stale heap entries; stop when U.TopKey() is no longer below
        # CalculateKey(start) and the start is consistent, or the chunk is done.
        size = drop_stale(keys, ties, items, size, kc1, kc2, inq)
        gs = g[start]
        rs = rhs[start]
        ms = gs if gs < rs else rs
        ks1 = ms + km
        # At the end the start's rhs (not its g: it may stay over-consistent) is its cost.
        if size == 0:
            status = FOUND if rs < _INF else EXHAUSTED
            break
        t1 = keys[0]
        t2 = -ties[0]
        # The paper's loop runs while U.TopKey() < CalculateKey(start) or rhs(start) > g(start).
        # Keys that tie in exact arithmetic (common: octile distances on uniform ground) differ
        # by rounding once k_m and a moved start enter them, and a stale node whose key ties
        # with the start's must still be processed; so every key up to a relative 1e-10 above
        # the start's first component is processed (more work, never a wrong answer).
        if not (t1 <= ks1 + 1e-10 * ks1 or rs > gs):
            status = FOUND if rs < _INF else EXHAUSTED
            break
        if expansions >= stop:
            status = LIMIT
            break
        if size + _ROOM > cap:
            status = GROW
            break
        # 2. u := U.Top(); k_old < CalculateKey(u): U.Update(u, k_new) and go on.
        u = items[0]
        size = heap_pop(keys, ties, items, size)
        gu = g[u]
        ru = rhs[u]
        mu = gu if gu < ru else ru
        n1 = mu + hscale * _octile(u, start, W) + km
        if t1 < n1 or (t1 == n1 and t2 < mu):
            # The key was a lower bound (the start moved since it was computed): re-key.
            size = queue_push(keys, ties, items, size, u, n1, mu, kc1, kc2, inq)
            continue
        expansions += 1
        m = mask[u]
        hu = hcost[u]
        if gu > ru:
            # 3. Over-consistent (g(u) > rhs(u)): g(u) = rhs(u), U.Remove(u), and for each
            # predecessor s: rhs(s) = min(rhs(s), c(s, u) + g(u)), UpdateVertex(s).
            g[u] = ru
            inq[u] = 0
            for k in range(8):
                if ((m >> k) & 1) == 0:
                    continue
                s = u + off[k]
                if s == goal:
                    continue
                v = step[k] * (hu + hcost[s]) + ru
                if v < rhs[s]:
                    rhs[s] = v
                    size = update_vertex(
                        s, start, W, hscale, km, g, rhs, kc1, kc2, inq, keys, ties, items, size
                    )
        else:
            # 4. Under-consistent: g_old = g(u), g(u) = inf; each predecessor s whose rhs came
            # through u (rhs(s) = c(s, u) + g_old: the same float expression, so the equality
            # test is exact) gets rhs(s) = min over its successors, UpdateVertex(s); then
            # UpdateVertex(u).
            g[u] = _INF
            for k in range(8):
                if ((m >> k) & 1) == 0:
                    continue
                s = u + off[k]
                if s == goal:
                    continue
                if rhs[s] == step[k] * (hu + hcost[s]) + gu:
                    rhs[s] = _best_rhs(s, hcost, mask, off, step, g)
                    size = update_vertex(
                        s, start, W, hscale, km, g, rhs, kc1, kc2, inq, keys, ties, items, size
                    )
            size = update_vertex(
                u, start, W, hscale, km, g, rhs, kc1, kc2, inq, keys, ties, items, size
            )
    state[ST_HEAP_SIZE] = size
    state[ST_EXPANSIONS] = expansions
    state[ST_STATUS] = status


@njit(cache=True, nogil=True)
def search(
    hcost, mask, W, start, goal, hscale, km, g, rhs, kc1, kc2, inq, keys, ties, items, state, limit
):
    """The paper's ``ComputeShortestPath`` for at most ``limit`` expansions.

    Parameters
    ----------
    hcost, mask : arrays of :mod:`.astar` (half cell costs, move masks), shape (N,)
    W : int
        Padded row stride.
    start, goal : int
        Flat indices.
    hscale : float
        Heuristic scale (at most the smallest cell cost since the last reset).
    km : float
        Key modifier.
    g, rhs, kc1, kc2 : float64 arrays, shape (N,)
    inq : uint8 array, shape (N,)
    keys, ties, items : the heap arrays (:mod:`.heap`), ``state[ST_HEAP_SIZE]`` entries.
    state : int64 array, shape (N_STATE,)
        ``[heap size, expansions, -1 (no best node), status]`` (:mod:`.protocol`); status FOUND
        (``rhs[start]`` is the optimal cost), EXHAUSTED (no path) or LIMIT.
    limit : int

    Returns
    -------
    (keys, ties, items)
        The heap arrays (new ones when it grew).
    """
    stop = state[ST_EXPANSIONS] + limit
    while True:
        _search_run(
            hcost,
            mask,
            W,
            start,
            goal,
            hscale,
            km,
            g,
            rhs,
            kc1,
            kc2,
            inq,
            keys,
            ties,
            items,
            state,
            stop - state[ST_EXPANSIONS],
        )
        if state[ST_STATUS] != GROW:
            return keys, ties, items
        keys, ties, items, size = queue_reserve(
            keys, ties, items, state[ST_HEAP_SIZE], kc1, kc2, inq, _ROOM
        )
        state[ST_HEAP_SIZE] = size


@njit(cache=True, nogil=True)
def extract(hcost, mask, W, start, goal, g, max_steps):
    """The path from ``start``: repeatedly the move minimising ``c(s, s') + g(s')``.

    Returns
    -------
    (code, nodes, n, cost)
        ``code`` EXTRACT_OK or EXTRACT_FAILED; the first ``n`` entries of ``nodes`` (int64) are the
        flat indices from the start to the goal; ``cost`` is the sum of the edge costs along them,
        summed from the start (as A* sums its ``g``).
    """
    off, step, _dx, _dy = move_offsets(W)
    cap = 64
    nodes = np.empty(cap, dtype=np.int64)
    nodes[0] = start
    n = 1
    p = start
    cost = 0.0
    for _ in range(max_steps):
        if p == goal:
            return EXTRACT_OK, nodes, n, cost
        m = mask[p]
        best = _INF
        bq = -1
        bc = 0.0
        hp = hcost[p]
        for k in range(8):
            if ((m >> k) & 1) == 0:
                continue
            q = p + off[k]
            c = step[k] * (hp + hcost[q])
            v = c + g[q]
            if v < best:
                best = v
                bq = q
                bc = c
        if bq < 0 or best == _INF or not g[bq] < g[p]:
            return EXTRACT_FAILED, nodes, n, cost
        if n == cap:
            cap *= 2
            nn = np.empty(cap, dtype=np.int64)
            nn[:n] = nodes[:n]
            nodes = nn
        nodes[n] = bq
        n += 1
        cost += bc
        p = bq
    return EXTRACT_FAILED, nodes, n, cost
