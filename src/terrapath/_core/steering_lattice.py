"""Steering-limited interpolated lattice search: the 2012 report's "Field D* interpolation" planner.

The report (Whittington 2012, section 4.3) expands, from the current point, the points of the
square one cell out from it (the border of the 3 x 3 block centred on the point) at steps of
``1 / delta`` cell: ``8 delta`` successors, each allowed only if the heading of the step differs
from the current heading by at most the steering limit. This kernel runs that search as a
Hybrid-A*-style best-first search (Dolgov, Thrun, Montemerlo and Diebel 2010): continuous states
in ``(cell, heading bin)`` buckets, the first/best state kept per bucket.

States and buckets
------------------
A state is a point and the heading of the step that reached it. Every step moves by an offset
``(off_i[k], off_j[k]) / delta`` cells, so every point is ``(x0 + i / delta, y0 + j / delta)``
for integers ``(i, j)`` (the *lattice coordinates*, stored exactly as int32): positions leave the
cell grid but never drift. The heading of a state is a direction index ``k`` in
``[0, n_dirs)`` (the step that reached it) or ``n_dirs`` for the start state, whose heading is
the caller's start heading. The closed set is over buckets ``b = cell * nbins + dir_bin[k]``; a
bucket holds one state (the one with the lowest cost so far, replaced only by a strictly better
one, never after the bucket is closed), with its ``parent`` bucket. Closed buckets never change,
so the parent chains are stable.

Steps and costs
---------------
The successors of a state with direction ``d`` are ``succ[d, :succ_n[d]]`` (precomputed by the
caller: the directions within the steering limit of ``d``), so the loop does no trigonometry.
A step is taken only if its segment is free under the blocking rule (docs/conventions.md, Cost)
(:func:`terrapath._core.segment.segment_cost` is finite) and, when it starts on a pinch corner,
if the turn there does not squeeze between the two lethal cells (the vertex rule of
:func:`terrapath._core.segment.polyline_cost`). Its cost is the exact line integral of cell cost
along the segment plus ``turn_cost[d, j]`` (the turn penalty of that heading change).

Search
------
``f = g + max(hscale * max(|p - goal| - goal_tol, 0), wfield * (phi(p) + turn(p, heading)))``:
the Euclidean distance to the goal disc x the map's minimum cost, and (``use_field``) the
cost-to-go bound ``phi`` of :func:`lattice_heuristic_fields` / :func:`lattice_heuristic_at`
plus the turn-penalty bound :func:`turn_bound`, each weighted by the heuristic weight. Both
terms are admissible and consistent (every step costs at least its line integral's fall in
``phi`` plus its turn's fall in the turn bound, and at least its length x the minimum cost), so
their maximum is too. A successor whose ``phi`` is ``inf`` (lethal cells cut it off from the
goal) is dropped. The goal is a special node
(``goal_item``): a step whose landing point lies within ``goal_tol`` of the goal and whose
direction is allowed by ``goal_ok`` relaxes it with ``g`` of the landing point. The search stops
when the goal node is popped, so the returned landing step obeys the steering limit like every
other step (there is no jump to the goal). Heap entries are ``(f, g, bucket)`` in the 4-ary
lazy-deletion heap of :mod:`.heap`; an entry is current only while its ``g`` equals the bucket's
``g`` (a replaced state leaves a stale entry behind, skipped when it surfaces).

The search runs in chunks of at most ``limit`` expansions, keeping its whole state in the arrays
passed in, so the caller can check a wall-clock deadline between chunks and resume (as
:func:`terrapath._core.astar.astar_search`). All coordinates are cell units.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .heap import heap_grow, heap_pop, heap_push
from .protocol import (
    EXHAUSTED,
    FOUND,
    FS_BEST_H,
    FS_GOAL_G,
    GROW,
    LIMIT,
    RUNNING,
    ST_EXPANSIONS,
    ST_GOAL_DIR,
    ST_GOAL_PARENT,
    ST_HEAP_SIZE,
    ST_NODE,
    ST_STATUS,
)
from .segment import SNAP_CELLS, pinch_corner, segment_cost, snap, vertex_crosses_pinch
from .terrain_moves import segment_terrain

# The status codes are those of :mod:`.protocol`, re-exported here for older callers.
__all__ = [
    "EXHAUSTED",
    "FOUND",
    "LIMIT",
    "RUNNING",
    "centre_values",
    "corner_run",
    "corner_seed",
    "corner_weights",
    "extract_lattice_path",
    "lattice_heuristic_at",
    "lattice_heuristic_fields",
    "lattice_search",
    "turn_bound",
]

_INF = np.inf
_FSNAP = SNAP_CELLS


@njit(cache=True, nogil=True, inline="always")
def turn_bound(ex, ey, dist, heading, goal_tol, turn_rate):
    """A lower bound on the turn penalties still to pay from a point heading ``heading``.

    ``(ex, ey)`` is the vector to the goal, ``dist`` its length. Any path from the point to a
    point ``z`` of the goal disc has a step whose heading is within the (short) arc spanned by
    the other headings that contains the chord direction to ``z`` (a sum of vectors lies in the
    cone of its terms), so it turns in total at least the angle between ``heading`` and the
    nearest chord direction to the disc: ``max(|bearing - heading| - asin(goal_tol / dist), 0)``.
    The bound is consistent on its own (a step turning by ``t`` changes it by at most ``t``:
    the chord from the start of a step lies on the arc between the step's heading and the
    chord from its end), so it adds to any bound consistent for the segment costs alone.
    """
    if dist <= goal_tol or turn_rate == 0.0:
        return 0.0
    dd = abs(math.atan2(ey, ex) - heading)
    if dd > math.pi:
        dd = 2.0 * math.pi - dd
    dd -= math.asin(goal_tol / dist)
    if dd <= 0.0:
        return 0.0
    return turn_rate * dd


@njit(cache=True, nogil=True)
def _lattice_run(
    cost,
    x0,
    y0,
    delta,
    off_i,
    off_j,
    step_min,
    dir_bin,
    nbins,
    succ,
    succ_n,
    turn_cost,
    goal_ok,
    gx,
    gy,
    goal_tol,
    hscale,
    wfield,
    use_field,
    fa,
    fbc,
    fbm,
    dir_heading,
    turn_rate,
    g,
    li,
    lj,
    bdir,
    parent,
    stamp,
    open_tag,
    keys,
    ties,
    items,
    state,
    fstate,
    limit,
    terr=None,
):
    """The search loop of :func:`lattice_search`; stops with GROW when the heap is nearly full."""
    ny, nx = cost.shape
    closed_tag = open_tag + 1
    n_dirs = off_i.shape[0]
    goal_item = g.shape[0]
    max_succ = succ.shape[1]
    fdelta = float(delta)
    size = state[ST_HEAP_SIZE]
    expansions = state[ST_EXPANSIONS]
    best = state[ST_NODE]
    goal_parent = state[ST_GOAL_PARENT]
    goal_dir = state[ST_GOAL_DIR]
    best_h = fstate[FS_BEST_H]
    goal_g = fstate[FS_GOAL_G]
    stop = expansions + limit
    status = RUNNING
    cap = keys.shape[0]
    # Best-first search over (cell, heading bin) buckets (Dolgov et al. 2010's pruning):
    while True:
        # 1. Stop when the open list is empty (no path), the chunk is done, or the heap is full.
        if size == 0:
            status = EXHAUSTED
            break
        if expansions >= stop:
            status = LIMIT
            break
        if size + max_succ + 1 > cap:
            # An expansion pushes at most one entry per successor plus the goal node.
            status = GROW
            break
        # 2. Pop the least f; the goal node popped with its current g ends the search.
        b = items[0]
        fb = keys[0]
        gb = ties[0]
        size = heap_pop(keys, ties, items, size)
        if b == goal_item:
            if gb == goal_g:
                status = FOUND
                best = goal_item
                best_h = 0.0
                break
            continue  # a stale goal entry (the goal was relaxed again with a smaller g)
        if stamp[b] == closed_tag or gb != g[b]:
            continue  # closed, or an entry of a state since replaced by a cheaper one
        # 3. Close the bucket and track the best state for a partial result.
        stamp[b] = closed_tag
        expansions += 1
        hb = fb - gb
        if hb < best_h:
            best_h = hb
            best = b
        d = bdir[b]
        bi = li[b]
        bj = lj[b]
        px = x0 + bi / fdelta
        py = y0 + bj / fdelta
        # 4. The vertex rule: a state on a pinch corner may not turn across the lethal pair there.
        pinch = 0
        if d < n_dirs:
            sx = snap(px)
            sy = snap(py)
            if (
                sx == math.floor(sx)
                and sy == math.floor(sy)
                and 0.0 <= sx <= nx
                and 0.0 <= sy <= ny
            ):
                pinch = pinch_corner(cost, int(sx), int(sy))
        # 5. Each step within the steering limit: bucket test, cost-to-go bound, segment cost;
        # a landing within the goal disc relaxes the goal node, and the bucket keeps the
        # cheaper state (pushed with f = g + the heuristic of the module docstring).
        for j in range(succ_n[d]):
            k = succ[d, j]
            if pinch != 0 and vertex_crosses_pinch(pinch, off_i[d], off_j[d], off_i[k], off_j[k]):
                continue
            qi = bi + off_i[k]
            qj = bj + off_j[k]
            qx = x0 + qi / fdelta
            qy = y0 + qj / fdelta
            ex = qx - gx
            ey = qy - gy
            dist = math.sqrt(ex * ex + ey * ey)
            at_goal = dist <= goal_tol and goal_ok[k] != 0
            cx = math.floor(qx)
            cy = math.floor(qy)
            # A point on the east/north border (or a hair outside after rounding) has no cell of
            # its own by the half-open rule: it belongs to the border cell.
            cx = min(max(cx, 0), nx - 1)
            cy = min(max(cy, 0), ny - 1)
            q = (cy * nx + cx) * nbins + dir_bin[k]
            sq = stamp[q]
            # The bucket test comes before the segment walk: most successors of a dense search
            # land in closed buckets, and those cost nothing then.
            if not at_goal:
                if sq == closed_tag:
                    continue
                if sq == open_tag and gb + turn_cost[d, j] + step_min[k] >= g[q]:
                    continue  # even the cheapest possible segment would not improve the bucket
            hf = 0.0
            if use_field != 0:
                hf = lattice_heuristic_at(fa, fbc, fbm, qx, qy)
                if hf == _INF and not at_goal:
                    continue  # cut off from the goal: no path on from there
            if terr is None:
                c = segment_cost(cost, px, py, qx, qy)
            else:
                # Sloped terrain / time (lattice_search, ``terr``): the weight rule per piece.
                c = segment_terrain(
                    cost, terr[0], terr[1], terr[2], terr[3], px, py, qx, qy,
                    terr[4][k, 0], terr[4][k, 1], terr[5][d, j], terr[6], terr[7], terr[8],
                )  # fmt: skip
            if c == _INF:
                continue
            ng = gb + c + turn_cost[d, j]
            if at_goal and ng < goal_g:
                goal_g = ng
                goal_parent = b
                goal_dir = k
                size = heap_push(keys, ties, items, size, ng, ng, goal_item)
            if sq == closed_tag:
                continue
            if sq == open_tag and ng >= g[q]:
                continue
            g[q] = ng
            li[q] = qi
            lj[q] = qj
            bdir[q] = k
            parent[q] = b
            stamp[q] = open_tag
            h = dist - goal_tol
            if h < 0.0:
                h = 0.0
            hk = hscale * h
            if use_field != 0:
                hf += turn_bound(gx - qx, gy - qy, dist, dir_heading[k], goal_tol, turn_rate)
                if wfield * hf > hk:
                    hk = wfield * hf
            size = heap_push(keys, ties, items, size, ng + hk, ng, q)
    state[ST_HEAP_SIZE] = size
    state[ST_EXPANSIONS] = expansions
    state[ST_NODE] = best
    state[ST_STATUS] = status
    state[ST_GOAL_PARENT] = goal_parent
    state[ST_GOAL_DIR] = goal_dir
    fstate[FS_BEST_H] = best_h
    fstate[FS_GOAL_G] = goal_g


@njit(cache=True, nogil=True)
def lattice_search(
    cost,
    x0,
    y0,
    delta,
    off_i,
    off_j,
    step_min,
    dir_bin,
    nbins,
    succ,
    succ_n,
    turn_cost,
    goal_ok,
    gx,
    gy,
    goal_tol,
    hscale,
    wfield,
    use_field,
    fa,
    fbc,
    fbm,
    dir_heading,
    turn_rate,
    g,
    li,
    lj,
    bdir,
    parent,
    stamp,
    open_tag,
    keys,
    ties,
    items,
    state,
    fstate,
    limit,
    terr=None,
):
    """Run (or resume) the steering-limited lattice search for at most ``limit`` expansions.

    Parameters
    ----------
    cost : float64 array, shape (ny, nx)
        Cost per cell unit of each cell, ``+inf`` lethal.
    x0, y0 : float
        Start point, cell units; lattice point ``(i, j)`` is ``(x0 + i / delta, y0 + j / delta)``.
    delta : int
        Interpolation factor: steps are multiples of ``1 / delta`` cell.
    off_i, off_j : int32 arrays, shape (n_dirs,)
        Step offsets of the ``n_dirs = 8 delta`` directions, in lattice units
        (``max(|off_i|, |off_j|) == delta``).
    step_min : float64 array, shape (n_dirs,)
        A lower bound on the cost of a step in each direction (its length x the minimum cell
        cost, slightly shrunk for rounding), cost x cell units.
    dir_bin : int32 array, shape (n_dirs + 1,)
        Heading bin of each direction; entry ``n_dirs`` is the start heading's bin.
    nbins : int
        Number of heading bins.
    succ : int32 array, shape (n_dirs + 1, max_succ)
        ``succ[d, :succ_n[d]]``: the directions a state of direction ``d`` may step in (row
        ``n_dirs``: those allowed from the start heading).
    succ_n : int32 array, shape (n_dirs + 1,)
    turn_cost : float64 array, shape (n_dirs + 1, max_succ)
        Turn penalty of each allowed step, cost x cell units.
    goal_ok : uint8 array, shape (n_dirs,)
        1 where a step in that direction may end the path (the goal heading tolerance).
    gx, gy : float
        Goal point, cell units.
    goal_tol : float
        The landing point of the last step must lie within this distance of the goal, cells.
    hscale : float
        ``heuristic_weight x min cost`` (per cell unit).
    wfield : float
        ``heuristic_weight`` (multiplies the cost-to-go bound).
    use_field : int
        1: the heuristic is ``max(hscale x distance to the disc, wfield x`` the bound of
        :func:`lattice_heuristic_at` ``)``, and a successor whose bound is ``inf`` (cut off from
        the goal) is dropped; 0: the Euclidean term alone (``fa``, ``fbc``, ``fbm`` unused).
    fa, fbc, fbm : float64 arrays
        The bound's vertex values (:func:`lattice_heuristic_fields`).
    dir_heading : float64 array, shape (n_dirs,)
        Heading of each direction, radians in [-pi, pi).
    turn_rate : float
        Turn penalty per radian, cost x cell units (for :func:`turn_bound`).
    g : float64 array, shape (n_buckets,)
        Cost so far of each bucket's state, cost x cell units, including turn penalties.
    li, lj : int32 arrays, shape (n_buckets,)
        Lattice coordinates of each bucket's state.
    bdir : int32 array, shape (n_buckets,)
        Direction index of each bucket's state (``n_dirs`` for the start).
    parent : int32 array, shape (n_buckets,)
        Predecessor bucket (-1 at the start).
    stamp : uint32 array, shape (n_buckets,)
        ``open_tag``: seen in this query; ``open_tag + 1``: closed; anything else: unseen.
    open_tag : int
    keys, ties, items : heap arrays (:mod:`.heap`) holding ``state[ST_HEAP_SIZE]`` entries; the
        item ``n_buckets`` is the goal node.
    state : int64 array, shape (N_STATE_LATTICE,)
        ``[heap size, expansions, best bucket, status, goal parent bucket, goal direction]``
        (:mod:`.protocol`); status is RUNNING, FOUND, EXHAUSTED or LIMIT. ``best bucket`` is the
        expanded state nearest the goal (``n_buckets`` once found).
    fstate : float64 array, shape (N_FSTATE_LATTICE,)
        ``[weighted heuristic of the best bucket, g of the goal node (inf until relaxed)]``.
    limit : int
        Maximum number of expansions in this call.
    terr : None or tuple
        ``None``: step costs are the line integral of ``cost`` (the code compiled for it is the
        plain search). On sloped terrain or for the time objective, ``(gx, gy, speed, params,
        dir_cs, pace_floor, bix, biy, blen)``: the cells' Horn gradient, terrain speed and the
        :func:`terrapath._core.attitude.weight_at` scalars, ``dir_cs[k] = (cos, sin)`` of each
        direction, ``pace_floor[d, j]`` the least weight of successor ``j`` of direction ``d``
        (the curvature limit of the time objective) and the walk's scratch arrays; a step costs
        :func:`terrapath._core.terrain_moves.segment_terrain` (``inf``: an infeasible attitude).

    Returns
    -------
    (keys, ties, items)
        The heap arrays (new, larger ones if the heap had to grow).
    """
    stop = state[ST_EXPANSIONS] + limit
    while True:
        _lattice_run(
            cost,
            x0,
            y0,
            delta,
            off_i,
            off_j,
            step_min,
            dir_bin,
            nbins,
            succ,
            succ_n,
            turn_cost,
            goal_ok,
            gx,
            gy,
            goal_tol,
            hscale,
            wfield,
            use_field,
            fa,
            fbc,
            fbm,
            dir_heading,
            turn_rate,
            g,
            li,
            lj,
            bdir,
            parent,
            stamp,
            open_tag,
            keys,
            ties,
            items,
            state,
            fstate,
            stop - state[ST_EXPANSIONS],
            terr,
        )
        if state[ST_STATUS] != GROW:
            return keys, ties, items
        keys, ties, items = heap_grow(keys, ties, items, state[ST_HEAP_SIZE])


@njit(cache=True, nogil=True)
def extract_lattice_path(parent, li, lj, bdir, node):
    """Lattice coordinates and direction indices of the states from the start to bucket ``node``.

    Returns
    -------
    (i, j, dirs) : int64 arrays, shape (n,)
        The chain of bucket states, start first (its direction is the start's pseudo-direction).
    """
    n = 0
    p = node
    while p >= 0:
        n += 1
        p = parent[p]
    oi = np.empty(n, dtype=np.int64)
    oj = np.empty(n, dtype=np.int64)
    od = np.empty(n, dtype=np.int64)
    p = node
    m = n - 1
    while p >= 0:
        oi[m] = li[p]
        oj[m] = lj[p]
        od[m] = bdir[p]
        m -= 1
        p = parent[p]
    return oi, oj, od


# ---------------------------------------------------------------------------- cost-to-go bound
# Two lower bounds of the continuous cost-to-go, as piecewise-linear (P1) potentials on a
# triangulation of the cells (see :func:`lattice_heuristic_fields`). A P1 potential whose gradient
# on every triangle of a free cell has norm <= that cell's cost per unit length is consistent for
# *every* path: along a segment it falls by at most the line integral of cost (along a cell edge
# by at most the cheaper neighbour's cost, since the tangential derivative is shared). Each
# gradient bound is enforced through differences between mesh vertices alone, so the largest
# such potential with value 0 on the goal disc is a shortest-path distance (Dijkstra).

_SQRT1_2 = 0.7071067811865476


@njit(cache=True, nogil=True)
def _goal_cells(cost, gx, gy, goal_tol):
    """Mask of the cells whose closed square meets the goal disc, shape (ny, nx)."""
    ny, nx = cost.shape
    out = np.zeros((ny, nx), dtype=np.uint8)
    for iy in range(max(math.floor(gy - goal_tol) - 1, 0), min(math.floor(gy + goal_tol) + 2, ny)):
        for ix in range(
            max(math.floor(gx - goal_tol) - 1, 0), min(math.floor(gx + goal_tol) + 2, nx)
        ):
            dx = max(ix - gx, 0.0, gx - (ix + 1))
            dy = max(iy - gy, 0.0, gy - (iy + 1))
            if dx * dx + dy * dy <= goal_tol * goal_tol:
                out[iy, ix] = 1
    return out


@njit(cache=True, nogil=True)
def corner_weights(cost, side_scale, diag_scale):
    """Edge weights of the corner graph: ``(hw, vw, dw)`` with an ``inf`` border.

    A cell side weighs ``side_scale x`` the cheaper of its (free) cells; with ``diag_scale > 0``
    the two diagonals of each free cell weigh ``diag_scale x`` its cost. ``hw[cy, cx + 1]``:
    side (cx, cy)-(cx + 1, cy); ``vw[cy + 1, cx]``: side (cx, cy)-(cx, cy + 1); ``dw[iy + 1,
    ix + 1]``: the diagonals of cell (ix, iy).
    """
    ny, nx = cost.shape
    hw = np.full((ny + 1, nx + 2), _INF)
    vw = np.full((ny + 2, nx + 1), _INF)
    dw = np.full((ny + 2, nx + 2), _INF)
    for iy in range(ny):
        for ix in range(nx):
            c = cost[iy, ix]
            if c == _INF:
                continue
            hw[iy, ix + 1] = min(hw[iy, ix + 1], side_scale * c)
            hw[iy + 1, ix + 1] = min(hw[iy + 1, ix + 1], side_scale * c)
            vw[iy + 1, ix] = min(vw[iy + 1, ix], side_scale * c)
            vw[iy + 1, ix + 1] = min(vw[iy + 1, ix + 1], side_scale * c)
            if diag_scale > 0.0:
                dw[iy + 1, ix + 1] = diag_scale * c
    return hw, vw, dw


@njit(cache=True, nogil=True)
def corner_seed(seed, dist, keys, ties, items):
    """Open the corners of the ``seed`` cells at distance 0; returns the heap's size."""
    ny, nx = seed.shape
    W = nx + 1
    size = 0
    for iy in range(ny):
        for ix in range(nx):
            if seed[iy, ix] != 0:
                for cy in range(iy, iy + 2):
                    for cx in range(ix, ix + 2):
                        v = cy * W + cx
                        if dist[v] > 0.0:
                            dist[v] = 0.0
                            size = heap_push(keys, ties, items, size, 0.0, 0.0, v)
    return size


@njit(cache=True, nogil=True)
def corner_run(hw, vw, dw, diag, W, dist, keys, ties, items, size, todo):
    """Resume the corner Dijkstra for at most ``todo`` heap pops; returns ``(size, keys,
    ties, items)`` (``size == 0``: done). The heap grows when it must."""
    pops = 0
    while size > 0 and pops < todo:
        v = items[0]
        dv = keys[0]
        size = heap_pop(keys, ties, items, size)
        pops += 1
        if dv > dist[v]:
            continue  # a stale entry
        if size + 8 > keys.shape[0]:
            keys, ties, items = heap_grow(keys, ties, items, size)
        cy = v // W
        cx = v - cy * W
        for k in range(8 if diag else 4):
            if k == 0:
                w, u = hw[cy, cx + 1], v + 1
            elif k == 1:
                w, u = hw[cy, cx], v - 1
            elif k == 2:
                w, u = vw[cy + 1, cx], v + W
            elif k == 3:
                w, u = vw[cy, cx], v - W
            elif k == 4:
                w, u = dw[cy + 1, cx + 1], v + W + 1
            elif k == 5:
                w, u = dw[cy + 1, cx], v + W - 1
            elif k == 6:
                w, u = dw[cy, cx + 1], v - W + 1
            else:
                w, u = dw[cy, cx], v - W - 1
            if w == _INF:
                continue
            nd = dv + w
            if nd < dist[u]:
                dist[u] = nd
                size = heap_push(keys, ties, items, size, nd, 0.0, u)
    return size, keys, ties, items


@njit(cache=True, nogil=True)
def _corner_dijkstra(cost, seed, side_scale, diag_scale):
    """Shortest distances over the corners from the corners of the ``seed`` cells.

    The graph of :func:`corner_weights`, searched to the end (:func:`corner_run`). Returns
    shape (ny + 1, nx + 1).
    """
    ny, nx = cost.shape
    W = nx + 1
    n = W * (ny + 1)
    hw, vw, dw = corner_weights(cost, side_scale, diag_scale)
    dist = np.full(n, _INF)
    cap = n + 64
    keys = np.empty(cap, dtype=np.float64)
    ties = np.empty(cap, dtype=np.float64)
    items = np.empty(cap, dtype=np.int32)
    size = corner_seed(seed, dist, keys, ties, items)
    corner_run(hw, vw, dw, diag_scale > 0.0, W, dist, keys, ties, items, size, 1 << 62)
    return dist.reshape(ny + 1, W)


@njit(cache=True, nogil=True)
def centre_values(cost, seed, bc):
    """Potential B at the cell centres from its corner values ``bc`` (see below)."""
    ny, nx = cost.shape
    bm = np.full((ny, nx), _INF)
    for iy in range(ny):
        for ix in range(nx):
            if seed[iy, ix] != 0:
                bm[iy, ix] = 0.0
            elif cost[iy, ix] < _INF:
                lo = min(bc[iy, ix], bc[iy, ix + 1], bc[iy + 1, ix], bc[iy + 1, ix + 1])
                bm[iy, ix] = lo + 0.5 * cost[iy, ix]
    return bm


@njit(cache=True, nogil=True)
def lattice_heuristic_fields(cost, gx, gy, goal_tol):
    """Corner and centre values of two consistent lower bounds of the cost to the goal disc.

    Both are P1 (piecewise-linear) potentials, zero on every cell meeting the disc, each
    computed by one Dijkstra search from those cells:

    * **A**, on the corners, each cell split into two triangles along either diagonal: a
      gradient with both components (the two legs' differences) at most ``c / sqrt 2`` has norm
      at most ``c``; so a side weighs ``min(cost of its two cells) / sqrt 2``. Exact on
      diagonals of a uniform field, ``1 / sqrt 2`` along an axis (the L1 metric / sqrt 2). Both
      triangulations bound the gradient, so the interpolant is the larger of the two.
    * **B**, on corners and cell centres, each cell split into four triangles (a side and the
      centre): the side and the two half diagonals bound ``|gx| + |gy|`` by ``c``, hence the
      norm; a side weighs ``min(cost of its two cells)``, a corner-centre half diagonal half its
      cell's cost. Exact along the axes, ``1 / sqrt 2`` on diagonals (the L-infinity metric).

    Their maximum is within ``cos(22.5 deg) = 0.924`` of the true cost in a uniform field, in
    every direction. Lethal cells add no constraint (nothing crosses their interior); a vertex cut
    off from the goal by lethal cells gets ``inf``, a sound prune.

    Parameters
    ----------
    cost : float64 array, shape (ny, nx)
        Cost per cell unit, ``inf`` lethal.
    gx, gy : float
        Goal point, cell units.
    goal_tol : float
        Radius of the goal disc, cells.

    Returns
    -------
    (a, b_corner, b_centre) : float64 arrays, shapes (ny + 1, nx + 1), (ny + 1, nx + 1), (ny, nx)
        Cost x cell units; corner ``(cx, cy)`` is the point ``(cx, cy)``, centre ``(ix, iy)`` the
        point ``(ix + 0.5, iy + 0.5)``. See :func:`lattice_heuristic_at`.
    """
    seed = _goal_cells(cost, gx, gy, goal_tol)
    a = _corner_dijkstra(cost, seed, _SQRT1_2, 0.0)
    # B: a centre is a hub joining its cell's corners at half the cell's cost each, so corner
    # distances are those of the corner graph with diagonals at the full cell cost, and a
    # centre's value follows from its corners.
    bc = _corner_dijkstra(cost, seed, 1.0, 1.0)
    return a, bc, centre_values(cost, seed, bc)


@njit(cache=True, nogil=True, inline="always")
def _edge(p, q, t):
    """Linear interpolation on a mesh edge (``inf`` if either end is)."""
    if p == _INF or q == _INF:
        return _INF
    return p + t * (q - p)


@njit(cache=True, nogil=True)
def lattice_heuristic_at(fa, fbc, fbm, x, y):
    """The larger of the two potentials of :func:`lattice_heuristic_fields` at point ``(x, y)``.

    The P1 interpolants are continuous: on a cell edge (within ``SNAP`` of it) only the edge's
    two corners count, so a point on the edge of a lethal cell gets the value of the free side.
    ``inf`` when a vertex involved is cut off from the goal.
    """
    ny, nx = fbm.shape
    ix = min(max(math.floor(x), 0), nx - 1)
    iy = min(max(math.floor(y), 0), ny - 1)
    fx = min(max(x - ix, 0.0), 1.0)
    fy = min(max(y - iy, 0.0), 1.0)
    if fx < _FSNAP:
        fx = 0.0
    elif fx > 1.0 - _FSNAP:
        fx = 1.0
    if fy < _FSNAP:
        fy = 0.0
    elif fy > 1.0 - _FSNAP:
        fy = 1.0
    xin = 0.0 < fx < 1.0
    yin = 0.0 < fy < 1.0
    if not xin and not yin:
        cx = ix + int(fx)
        cy = iy + int(fy)
        return max(fa[cy, cx], fbc[cy, cx])
    if not xin:
        cx = ix + int(fx)
        return max(_edge(fa[iy, cx], fa[iy + 1, cx], fy), _edge(fbc[iy, cx], fbc[iy + 1, cx], fy))
    if not yin:
        cy = iy + int(fy)
        return max(_edge(fa[cy, ix], fa[cy, ix + 1], fx), _edge(fbc[cy, ix], fbc[cy, ix + 1], fx))
    a = fa[iy, ix]
    b = fa[iy, ix + 1]
    d = fa[iy + 1, ix]
    e = fa[iy + 1, ix + 1]
    if a == _INF or b == _INF or d == _INF or e == _INF:
        return _INF
    # Potential A, diagonal a-e: triangle (a, b, e) below it, (a, d, e) above.
    if fx >= fy:
        h1 = a + fx * (b - a) + fy * (e - b)
    else:
        h1 = a + fy * (d - a) + fx * (e - d)
    # Potential A, diagonal b-d: triangle (a, b, d) below it, (b, d, e) above.
    if fx + fy <= 1.0:
        h2 = a + fx * (b - a) + fy * (d - a)
    else:
        h2 = e + (1.0 - fx) * (d - e) + (1.0 - fy) * (b - e)
    ha = max(h1, h2)
    # Potential B: the triangle of the nearest side, apex at the centre m.
    m = fbm[iy, ix]
    a = fbc[iy, ix]
    b = fbc[iy, ix + 1]
    d = fbc[iy + 1, ix]
    e = fbc[iy + 1, ix + 1]
    if m == _INF or a == _INF or b == _INF or d == _INF or e == _INF:
        return ha
    lo = min(fx, fy, 1.0 - fx, 1.0 - fy)
    if lo == fy:
        p, q, u, s = a, b, fx, 2.0 * fy
    elif lo == 1.0 - fy:
        p, q, u, s = d, e, fx, 2.0 - 2.0 * fy
    elif lo == fx:
        p, q, u, s = a, d, fy, 2.0 * fx
    else:
        p, q, u, s = b, e, fy, 2.0 - 2.0 * fx
    hb = p * (1.0 - u - 0.5 * s) + q * (u - 0.5 * s) + m * s
    return max(ha, hb)
