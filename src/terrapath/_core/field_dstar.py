"""Field D* on the corner lattice of a cost grid (Ferguson and Stentz 2006).

D. Ferguson and A. Stentz, "The Field D* Algorithm for Improved Path Planning and Replanning in
Uniform and Non-Uniform Cost Environments", Journal of Field Robotics 23(2), 2006 (also
CMU-RI-TR-05-19). The sections below restate, as terrapath uses them, the paper's node cost, the
off-lattice start and goal and the path extraction; docs/design-notes.md ("Field D*") says where
terrapath departs from the paper.

Lattice and layout
------------------
Nodes are cell corners. Everything is in *padded cell units*: the map is shifted by one cell so
that real corner ``(X, Y)`` is padded node ``(X + 1, Y + 1)``, and both nodes and cells live in
flat arrays of one row stride ``WN = nx + 3`` (``HN = ny + 3`` rows):

* node ``(u, v)`` is ``v * WN + u``;
* cell ``(i, j)`` (padded; real cell ``(i - 1, j - 1)``) spans ``[i, i+1] x [j, j+1]`` and is
  ``j * WN + i``, so the four cells around node ``n`` are NE ``n``, NW ``n - 1``, SE ``n - WN``
  and SW ``n - WN - 1``. Every cell outside the map is lethal (``+inf``).

A node is *usable* (``usable[n] == 1``) when at least one of its four cells is free and it is not
a *pinch corner* (two diagonally opposite lethal cells, the map border counting as lethal).
docs/conventions.md forbids passing through a pinch corner; the free space around one is one or
two 90 degree wedges, so a shortest path never needs to turn there and dropping those nodes loses
no optimal path (the start and goal, handled apart, may lie on one). Nodes on the padding are
never usable, so the search never reads outside the arrays.

Node cost
---------
The 8 *edges* around node ``s`` each join an orthogonal neighbour ``s1`` to a diagonal neighbour
``s2``; ``c`` is the cell with corners ``s, s1, s2`` and ``b`` the cell across ``s-s1``. With the
cost-to-goal ``g`` linear along the edge, :func:`edge_cost` gives the closed-form minimum of a
path from ``s`` through that edge, one of three kinds: along ``s-s1``, straight across ``c``
to a point ``(1, y)`` of ``s1-s2``, or along ``s-s1`` to ``(x, 0)`` then across ``c`` to ``s2``.
``g(s)`` is the minimum over the 8 edges. A lethal ``c`` is never crossed; moving along an edge
costs the cheaper of its two cells; an edge with both cells lethal gives nothing. One refinement
(:func:`edge_cost_guarded`): when the cell beyond ``s1-s2`` is lethal, an inner point of that
edge is a dead end (a path can only slide along it to an end, which heading for that end directly
beats), so its interpolated value, which no path achieves, is not used; only paths ending at
``s1`` or ``s2`` count. This removes the optimistic values that plain interpolation gives beside
obstacles.

Search
------
Backward from the goal, as D* Lite is, keeping two arrays over nodes: ``g`` (value of an expanded
node, ``+inf`` before) and ``rhs`` (the best one-step look-ahead value known). Expanding node ``n``
sets ``g[n] = rhs[n]`` and re-evaluates, for each usable neighbour ``m`` not yet expanded, the
two edges of ``m`` that have ``n`` as an end (:func:`update_from`); a lower value lowers
``rhs[m]`` and queues ``m``. Since every ``g`` only decreases and each edge's cost is monotone in
its end values, the running minimum equals the minimum over all 8 edges with the final values.
The priority is ``rhs + hw x |node - start|`` (``hw = w x min_cost / sqrt(2)``; :func:`search`
explains the ``1 / sqrt(2)``: it makes the keys monotone, so an expanded node is final and needs
no re-expansion), on a binary heap with decrease-key (ties toward larger ``rhs``, i.e. toward the
start). A node is in the heap exactly when it is inconsistent (``rhs < g``, as in D* Lite), so
the heap's position array needs no initialisation. The search stops once the smallest key passes
the start's own cost (:func:`point_step`) by :func:`start_margin`, or the queue empties. An
incremental repair (:mod:`.field_dstar_incremental`) can reuse :func:`node_cost` /
:func:`update_from` and the ``reopen`` mode of :func:`search` on the same arrays.

Start, goal and extraction
--------------------------
A point off the lattice is joined through the cells that contain it: its cost is the minimum over
the boundary edges of those cells of ``cell cost x |p - q| + g(q)`` (g interpolated along the
edge), with the closed-form one-dimensional minimiser :func:`segment_to_edge`; a point on a
lattice node uses the node formula. The goal seeds the corners of its cell(s) with the cost of the
straight segment to the goal. The path is extracted by repeating that step from the start
(:func:`extract_path`): every move stays in one free cell or runs along an edge with a free side,
so it never enters a lethal cell or squeezes through a pinch corner; the final check with the exact
segment kernel lives in the adapter.

The heap is private to this module: the shared lazy-deletion heap of :mod:`.heap` suits A*, but
here a node's value falls several times before it is expanded (each settled neighbour may lower
it), and decrease-key measured about 40% faster on 1000 x 1000 random terrain than pushing
duplicates. All kernels allocate nothing in their loops (the path buffer grows by doubling) and
also run with ``NUMBA_DISABLE_JIT=1``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .protocol import (
    EXHAUSTED,
    FOUND,
    FS_G_START,
    LIMIT,
    RUNNING,
    SQRT2,
    ST_EXPANSIONS,
    ST_HEAP_SIZE,
    ST_REOPENED,
    ST_STATUS,
)

# The status codes are those of :mod:`.protocol`, re-exported here for older callers.
__all__ = [
    "ALONG",
    "BOTTOM",
    "CROSS",
    "EXHAUSTED",
    "EXTRACT_FAILED",
    "EXTRACT_NO_DESCENT",
    "EXTRACT_OK",
    "FOUND",
    "LIMIT",
    "RUNNING",
    "edge_cost",
    "edge_cost_guarded",
    "edge_tables",
    "extract_path",
    "heap_decrease",
    "heap_insert",
    "heap_pop_min",
    "node_cost",
    "point_step",
    "search",
    "seed_goal",
    "segment_to_edge",
    "start_cost",
    "start_margin",
    "update_from",
    "usable_nodes",
]

_INF = np.inf

#: kinds of move out of a node through one edge (:func:`edge_cost`)
ALONG = 0  # along s-s1 to s1
CROSS = 1  # across c to (1, y) on s1-s2 (y = 1: to s2)
BOTTOM = 2  # along s-s1 to (x, 0), then across c to s2

#: return codes of :func:`extract_path`
EXTRACT_OK = 0
EXTRACT_FAILED = 1  # no finite move from a point (should not happen after FOUND)
EXTRACT_NO_DESCENT = 2  # a step did not lower the cost-to-goal: stopped rather than loop

#: moves without a new minimum of the cost-to-goal estimate before :func:`extract_path` gives up
DESCENT_WINDOW = 32


# ---------------------------------------------------------------------------- per-edge costs
@njit(cache=True, nogil=True, inline="always")
def edge_cost(g1, g2, c, b):
    """Closed-form cost of leaving a node through one edge (module notes, "Node cost").

    Node ``s`` at (0, 0), orthogonal neighbour ``s1`` at (1, 0), diagonal neighbour ``s2`` at
    (1, 1); ``g`` is linear along ``s1-s2``.

    Parameters
    ----------
    g1, g2 : float
        Cost-to-goal of ``s1`` and ``s2`` (``+inf`` when unknown).
    c : float
        Cost per unit length of the cell with corners ``s, s1, s2`` (``+inf`` lethal).
    b : float
        Cost of the other cell beside the edge ``s-s1``.

    Returns
    -------
    (cost, kind, t) : (float, int, float)
        ``cost`` of the best path through the edge (``+inf`` if none); ``kind`` is ALONG (go to
        ``s1``), CROSS (cross ``c`` to ``(1, t)``; ``t == 1`` is ``s2``) or BOTTOM (along ``s-s1``
        to ``(t, 0)``, then cross ``c`` to ``s2``).
    """
    if c == _INF:
        # c cannot be crossed: only the edge s-s1 itself, beside b.
        return b + g1, ALONG, 1.0
    if g1 <= g2:
        # s1 is at least as good as every point of s1-s2: go straight along s-s1.
        m = c if c < b else b
        return m + g1, ALONG, 1.0
    f = g1 - g2  # gain per unit of y along s1-s2 (> 0; +inf if g1 is unknown)
    if f <= b:
        # Cross c to (1, y): minimise c sqrt(1 + y^2) + g1 - y f over y in [0, 1].
        if c <= f:
            return SQRT2 * c + g2, CROSS, 1.0
        y = f / math.sqrt(c * c - f * f)
        if y >= 1.0:
            return SQRT2 * c + g2, CROSS, 1.0
        return c * math.sqrt(1.0 + y * y) + f * (1.0 - y) + g2, CROSS, y
    # f > b (b finite): along the bottom edge to (x, 0), then across c to s2.
    if c <= b:
        return SQRT2 * c + g2, CROSS, 1.0
    r = b / math.sqrt(c * c - b * b)  # = 1 - x*
    if r >= 1.0:
        return SQRT2 * c + g2, CROSS, 1.0
    return b * (1.0 - r) + c * math.sqrt(1.0 + r * r) + g2, BOTTOM, 1.0 - r


@njit(cache=True, nogil=True, inline="always")
def edge_cost_guarded(g1, g2, c, b, far):
    """:func:`edge_cost`, knowing the cost ``far`` of the cell beyond ``s1-s2`` (across from ``c``).

    When ``far`` is lethal, an inner point of ``s1-s2`` is a dead end: leaving it means running
    along the edge, at ``c`` per unit, to ``s1`` or ``s2``, which costs more than heading for that
    end straight away (triangle inequality). The linear interpolation there would promise a value
    no path achieves, so only paths that end at ``s1`` or ``s2`` count: along ``s-s1`` to ``s1``,
    or to ``s2`` as :func:`edge_cost` finds it with ``s1`` ignored.
    """
    v, kind, t = edge_cost(g1 if far != _INF else _INF, g2, c, b)
    if far == _INF:
        m = c if c < b else b
        a = m + g1
        if a <= v:
            return a, ALONG, 1.0
    return v, kind, t


@njit(cache=True, nogil=True, inline="always")
def segment_to_edge(c, d, t0, va, vb):
    """Minimise ``c |p - q(t)| + (1 - t) va + t vb`` over the points ``q(t)`` of a unit edge.

    The edge runs from ``A`` (``t = 0``) to ``B`` (``t = 1``); ``p`` lies at perpendicular
    distance ``d > 0`` from its line, with its projection at parameter ``t0``. The objective is
    convex in ``t``; its stationary point is ``t0 - k d / sqrt(c^2 - k^2)`` with
    ``k = vb - va``, clamped to ``[0, 1]`` (an end when ``|k| >= c``).

    Returns
    -------
    (cost, t) : (float, float)
        ``+inf`` when both ends are unknown; an unknown end is never interpolated.
    """
    if va == _INF:
        if vb == _INF:
            return _INF, 0.0
        t = 1.0
        v = vb
    elif vb == _INF:
        t = 0.0
        v = va
    else:
        k = vb - va
        if k >= c:
            t = 0.0
        elif k <= -c:
            t = 1.0
        else:
            t = t0 - k * d / math.sqrt(c * c - k * k)
            if t < 0.0:
                t = 0.0
            elif t > 1.0:
                t = 1.0
        if t == 0.0:
            v = va
        elif t == 1.0:
            v = vb
        else:
            v = va + t * k
    dt = t - t0
    return c * math.sqrt(d * d + dt * dt) + v, t


# ---------------------------------------------------------------------------- lattice tables
@njit(cache=True, nogil=True)
def edge_tables(WN):
    """Flat offsets of the 8 edges around a node and of the 8 neighbours, for row stride ``WN``.

    Returns
    -------
    s1, s2, cc, cb, cf : int64 arrays, shape (8,)
        Per edge ``e``: offsets of ``s1`` (orthogonal), ``s2`` (diagonal), the crossed cell ``c``,
        the cell ``b`` across ``s-s1`` and the cell beyond ``s1-s2``, relative to the node.
    s1x, s1y, s2x, s2y : int64 arrays, shape (8,)
        The same ``s1`` and ``s2`` as (dx, dy).
    nb : int64 array, shape (8,)
        Offsets of the 8 neighbours (E, W, N, S, NE, NW, SE, SW).
    nbx, nby : int64 arrays, shape (8,)
    via : int64 array, shape (8, 2)
        ``via[k]``: the two edges of neighbour ``n + nb[k]`` that have ``n`` as an end.
    """
    # Edges E1 E2 N1 N2 W1 W2 S1 S2: s1 orthogonal, s2 diagonal, c and b as cell (dx, dy)
    # offsets (NE (0, 0), NW (-1, 0), SE (0, -1), SW (-1, -1)).
    s1x = np.array([1, 1, 0, 0, -1, -1, 0, 0], dtype=np.int64)
    s1y = np.array([0, 0, 1, 1, 0, 0, -1, -1], dtype=np.int64)
    s2x = np.array([1, 1, 1, -1, -1, -1, 1, -1], dtype=np.int64)
    s2y = np.array([1, -1, 1, 1, 1, -1, -1, -1], dtype=np.int64)
    ccx = np.array([0, 0, 0, -1, -1, -1, 0, -1], dtype=np.int64)
    ccy = np.array([0, -1, 0, 0, 0, -1, -1, -1], dtype=np.int64)
    cbx = np.array([0, 0, -1, 0, -1, -1, -1, 0], dtype=np.int64)
    cby = np.array([-1, 0, 0, 0, -1, 0, -1, -1], dtype=np.int64)
    s1 = s1x + s1y * WN
    s2 = s2x + s2y * WN
    cc = ccx + ccy * WN
    cb = cbx + cby * WN
    cf = cc + s1  # the cell beyond s1-s2 is c shifted by the direction of s1
    nbx = np.array([1, -1, 0, 0, 1, -1, 1, -1], dtype=np.int64)
    nby = np.array([0, 0, 1, -1, 1, 1, -1, -1], dtype=np.int64)
    nb = nbx + nby * WN
    via = np.empty((8, 2), dtype=np.int64)
    for k in range(8):
        # n seen from its neighbour m = n + nb[k] is at (-nbx[k], -nby[k]).
        rx = -nbx[k]
        ry = -nby[k]
        j = 0
        for e in range(8):
            if (s1x[e] == rx and s1y[e] == ry) or (s2x[e] == rx and s2y[e] == ry):
                via[k, j] = e
                j += 1
    return s1, s2, cc, cb, cf, s1x, s1y, s2x, s2y, nb, nbx, nby, via


@njit(cache=True, nogil=True)
def usable_nodes(cell, WN, HN):
    """The usable mask over nodes (module docstring) of the padded flat ``cell`` array.

    Parameters
    ----------
    cell : float64 array, shape (WN * HN,)
        Padded cell costs (``+inf`` lethal and on the padding).
    WN, HN : int
        Row stride and number of rows.

    Returns
    -------
    uint8 array, shape (WN * HN,)
    """
    out = np.zeros(WN * HN, dtype=np.uint8)
    for v in range(1, HN - 1):
        for u in range(1, WN - 1):
            n = v * WN + u
            ne = cell[n] != _INF
            nw = cell[n - 1] != _INF
            se = cell[n - WN] != _INF
            sw = cell[n - WN - 1] != _INF
            if not (ne or nw or se or sw):
                continue
            if (not ne and not sw) or (not nw and not se):
                continue  # pinch corner
            out[n] = 1
    return out


# ---------------------------------------------------------------------------- node updates
@njit(cache=True, nogil=True, inline="always")
def _edge(cell, g, n, e, s1, s2, cc, cb, cf):
    """:func:`edge_cost_guarded` of edge ``e`` of node ``n``."""
    return edge_cost_guarded(
        g[n + s1[e]], g[n + s2[e]], cell[n + cc[e]], cell[n + cb[e]], cell[n + cf[e]]
    )


@njit(cache=True, nogil=True)
def node_cost(cell, g, n, s1, s2, cc, cb, cf):
    """``min`` over the 8 edges of node ``n`` of :func:`edge_cost_guarded` with the values ``g``.

    The full one-step look-ahead of D* Lite (``rhs``); :func:`search` uses the cheaper
    :func:`update_from` but both give the same value once every neighbour is final.
    """
    best = _INF
    for e in range(8):
        v = _edge(cell, g, n, e, s1, s2, cc, cb, cf)[0]
        if v < best:
            best = v
    return best


@njit(cache=True, nogil=True, inline="always")
def update_from(cell, g, m, k, s1, s2, cc, cb, cf, via):
    """Cost of node ``m`` through the two edges that end at its neighbour ``m - nb[k]``."""
    a = _edge(cell, g, m, via[k, 0], s1, s2, cc, cb, cf)[0]
    b = _edge(cell, g, m, via[k, 1], s1, s2, cc, cb, cf)[0]
    return a if a < b else b


# ---------------------------------------------------------------------------- off-lattice points
@njit(cache=True, nogil=True, inline="always")
def _cell_range(p):
    """Indices ``lo..hi`` of the cells whose closed span contains coordinate ``p``."""
    f = math.floor(p)
    i = int(f)
    if f == p:
        return i - 1, i
    return i, i


@njit(cache=True, nogil=True, inline="always")
def _lerp(va, vb, t):
    """``(1 - t) va + t vb`` without touching an unused infinite end."""
    if t == 0.0:
        return va
    if t == 1.0:
        return vb
    return va + t * (vb - va)


@njit(cache=True, nogil=True)
def point_step(cell, g, WN, px, py, gx, gy, s1, s2, cc, cb, cf, s1x, s1y, s2x, s2y):
    """The best first move from point ``(px, py)`` toward the goal ``(gx, gy)`` (padded units).

    On a lattice node: the minimum over its 8 edges (:func:`edge_cost_guarded`). Elsewhere: over
    the boundary edges of the free cells whose closed square contains the point, the straight
    segment to the best point of each edge (:func:`segment_to_edge`; only to its ends when the
    cell beyond the edge is lethal), or along the point's own edge to one of its ends at the
    cheaper of the two cells beside it. If the point shares a free cell with the goal, the
    straight segment to the goal is a candidate too.

    Returns
    -------
    (cost, npts, x1, y1, x2, y2, at_goal)
        ``cost`` of the best move plus the cost-to-goal where it ends (``+inf`` if none); the move
        goes to ``(x1, y1)`` and, when ``npts == 2``, on to ``(x2, y2)``; ``at_goal`` says that
        it ends at the goal.
    """
    best = _INF
    npts = 0
    x1 = px
    y1 = py
    x2 = px
    y2 = py
    at_goal = False
    if px == gx and py == gy:
        return 0.0, 0, px, py, px, py, True
    fx = math.floor(px) == px
    fy = math.floor(py) == py
    # Straight to the goal inside a shared free cell.
    glx, ghx = _cell_range(gx)
    gly, ghy = _cell_range(gy)
    for j in range(gly, ghy + 1):
        for i in range(glx, ghx + 1):
            c = cell[j * WN + i]
            if c == _INF or px < i or px > i + 1 or py < j or py > j + 1:
                continue
            m = c
            # A segment on a grid line runs along an edge: the cheaper side counts.
            if fx and px == gx:
                o = cell[j * WN + i - 1] if px == i else cell[j * WN + i + 1]
                m = c if c < o else o
            elif fy and py == gy:
                o = cell[(j - 1) * WN + i] if py == j else cell[(j + 1) * WN + i]
                m = c if c < o else o
            v = m * math.hypot(gx - px, gy - py)
            if v < best:
                best = v
                npts = 1
                x1 = gx
                y1 = gy
                at_goal = True
    if fx and fy:
        n = int(py) * WN + int(px)
        for e in range(8):
            v, kind, t = _edge(cell, g, n, e, s1, s2, cc, cb, cf)
            if v < best:
                best = v
                at_goal = False
                if kind == ALONG:
                    npts = 1
                    x1 = px + s1x[e]
                    y1 = py + s1y[e]
                elif kind == CROSS:
                    npts = 1
                    # (1, t) in the edge's frame: s1 + t (s2 - s1)
                    x1 = px + s1x[e] + t * (s2x[e] - s1x[e])
                    y1 = py + s1y[e] + t * (s2y[e] - s1y[e])
                    if t == 1.0:
                        x1 = px + s2x[e]
                        y1 = py + s2y[e]
                else:
                    npts = 2
                    x1 = px + t * s1x[e]
                    y1 = py + t * s1y[e]
                    x2 = px + s2x[e]
                    y2 = py + s2y[e]
        return best, npts, x1, y1, x2, y2, at_goal
    ilo, ihi = _cell_range(px)
    jlo, jhi = _cell_range(py)
    for j in range(jlo, jhi + 1):
        for i in range(ilo, ihi + 1):
            c = cell[j * WN + i]
            if c == _INF:
                continue
            n00 = j * WN + i  # node (i, j)
            for side in range(4):
                # side 0 bottom (i,j)-(i+1,j), 1 top (i,j+1)-(i+1,j+1),
                # 2 left (i,j)-(i,j+1), 3 right (i+1,j)-(i+1,j+1)
                if side == 0:
                    on = py == j
                    ax = float(i)
                    ay = float(j)
                    bx = ax + 1.0
                    by = ay
                    na = n00
                    nbn = n00 + 1
                    other = cell[n00 - WN]
                    d = py - j
                    t0 = px - i
                elif side == 1:
                    on = py == j + 1
                    ax = float(i)
                    ay = float(j + 1)
                    bx = ax + 1.0
                    by = ay
                    na = n00 + WN
                    nbn = n00 + WN + 1
                    other = cell[n00 + WN]
                    d = j + 1 - py
                    t0 = px - i
                elif side == 2:
                    on = px == i
                    ax = float(i)
                    ay = float(j)
                    bx = ax
                    by = ay + 1.0
                    na = n00
                    nbn = n00 + WN
                    other = cell[n00 - 1]
                    d = px - i
                    t0 = py - j
                else:
                    on = px == i + 1
                    ax = float(i + 1)
                    ay = float(j)
                    bx = ax
                    by = ay + 1.0
                    na = n00 + 1
                    nbn = n00 + WN + 1
                    other = cell[n00 + 1]
                    d = i + 1 - px
                    t0 = py - j
                va = g[na]
                vb = g[nbn]
                if on:
                    # The point lies on this edge: run along it to an end.
                    m = c if c < other else other
                    v = m * t0 + va
                    if v < best:
                        best = v
                        npts = 1
                        x1 = ax
                        y1 = ay
                        at_goal = False
                    v = m * (1.0 - t0) + vb
                    if v < best:
                        best = v
                        npts = 1
                        x1 = bx
                        y1 = by
                        at_goal = False
                elif other == _INF:
                    # Beyond the edge is lethal: an inner point is a dead end (see
                    # edge_cost_guarded), so head for one of its ends.
                    v = c * math.hypot(ax - px, ay - py) + va
                    if v < best:
                        best = v
                        npts = 1
                        x1 = ax
                        y1 = ay
                        at_goal = False
                    v = c * math.hypot(bx - px, by - py) + vb
                    if v < best:
                        best = v
                        npts = 1
                        x1 = bx
                        y1 = by
                        at_goal = False
                else:
                    v, t = segment_to_edge(c, d, t0, va, vb)
                    if v < best:
                        best = v
                        npts = 1
                        if t == 0.0:
                            x1 = ax
                            y1 = ay
                        elif t == 1.0:
                            x1 = bx
                            y1 = by
                        else:
                            x1 = ax + t * (bx - ax)
                            y1 = ay + t * (by - ay)
                        at_goal = False
    return best, npts, x1, y1, x2, y2, at_goal


# ---------------------------------------------------------------------------- indexed heap
# Entries (key, tie, item) in three arrays of capacity >= the number of nodes; ``pos[item]`` is
# the entry's index while the item is in the heap. Among equal keys the larger tie comes first.
@njit(cache=True, nogil=True, inline="always")
def _sift_up(keys, ties, items, pos, i, key, tie, item):
    while i > 0:
        parent = (i - 1) >> 1
        pk = keys[parent]
        if pk < key or (pk == key and ties[parent] >= tie):
            break
        keys[i] = pk
        ties[i] = ties[parent]
        q = items[parent]
        items[i] = q
        pos[q] = i
        i = parent
    keys[i] = key
    ties[i] = tie
    items[i] = item
    pos[item] = i


@njit(cache=True, nogil=True, inline="always")
def heap_insert(keys, ties, items, pos, size, key, tie, item):
    """Insert ``item`` (not in the heap). Returns the new size."""
    _sift_up(keys, ties, items, pos, size, key, tie, item)
    return size + 1


@njit(cache=True, nogil=True, inline="always")
def heap_decrease(keys, ties, items, pos, key, tie, item):
    """Lower the key of ``item`` (in the heap) to ``key``."""
    _sift_up(keys, ties, items, pos, pos[item], key, tie, item)


@njit(cache=True, nogil=True, inline="always")
def heap_pop_min(keys, ties, items, pos, size):
    """Remove the root (read ``keys[0]``, ``items[0]`` first). Returns the new size."""
    size -= 1
    if size <= 0:
        return 0
    key = keys[size]
    tie = ties[size]
    item = items[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        c2 = c + 1
        if c2 < size:
            k1 = keys[c]
            k2 = keys[c2]
            if k2 < k1 or (k2 == k1 and ties[c2] > ties[c]):
                c = c2
        kc = keys[c]
        if key < kc or (key == kc and tie >= ties[c]):
            break
        keys[i] = kc
        ties[i] = ties[c]
        q = items[c]
        items[i] = q
        pos[q] = i
        i = c
    keys[i] = key
    ties[i] = tie
    items[i] = item
    pos[item] = i
    return size


# ---------------------------------------------------------------------------- the search
@njit(cache=True, nogil=True)
def seed_goal(cell, usable, WN, gx, gy, sx, sy, hw, rhs, keys, ties, items, pos):
    """Seed the corners of the goal's free cell(s) with the cost of the segment to the goal.

    ``rhs`` must be all ``+inf`` and the heap empty. A corner that is not usable is skipped unless
    it is the goal itself. Returns the heap size.
    """
    size = 0
    glx, ghx = _cell_range(gx)
    gly, ghy = _cell_range(gy)
    for j in range(gly, ghy + 1):
        for i in range(glx, ghx + 1):
            c = cell[j * WN + i]
            if c == _INF:
                continue
            for cy in range(j, j + 2):
                for cx in range(i, i + 2):
                    q = cy * WN + cx
                    at = cx == gx and cy == gy
                    if usable[q] == 0 and not at:
                        continue
                    m = c
                    if cx == gx:  # along the cell's left or right edge
                        o = cell[j * WN + i - 1] if cx == i else cell[j * WN + i + 1]
                        m = c if c < o else o
                    elif cy == gy:  # along its bottom or top edge
                        o = cell[(j - 1) * WN + i] if cy == j else cell[(j + 1) * WN + i]
                        m = c if c < o else o
                    v = 0.0 if at else m * math.hypot(cx - gx, cy - gy)
                    if v < rhs[q]:
                        rhs[q] = v
    for cy in range(gly, ghy + 2):
        for cx in range(glx, ghx + 2):
            q = cy * WN + cx
            if rhs[q] < _INF:
                h = hw * math.hypot(cx - sx, cy - sy)
                size = heap_insert(keys, ties, items, pos, size, rhs[q] + h, rhs[q], q)
    return size


@njit(cache=True, nogil=True)
def start_margin(cell, WN, sx, sy, hw):
    """How far past the start's cost the smallest key must be before the search may stop.

    The start's cost interpolates between the corners of its cells, so a corner settled late can
    still lower it. With monotone keys an unsettled corner ``B`` ends with
    ``g(B) >= key - hw |B - S|``; once ``key >= g_start + c_max + hw d_max`` (``c_max`` the dearest
    free start cell, ``d_max`` the farthest corner) every such ``B`` has
    ``g(B) >= g_start + c_max``, and then no point of an edge ending at ``B`` beats the edge's
    other end, which the start's cost already counts.
    """
    ilo, ihi = _cell_range(sx)
    jlo, jhi = _cell_range(sy)
    cmax = 0.0
    dmax = 0.0
    for j in range(jlo, jhi + 1):
        for i in range(ilo, ihi + 1):
            c = cell[j * WN + i]
            if c == _INF:
                continue
            if c > cmax:
                cmax = c
            for cy in range(j, j + 2):
                for cx in range(i, i + 2):
                    d = math.hypot(cx - sx, cy - sy)
                    if d > dmax:
                        dmax = d
    return cmax + hw * dmax


@njit(cache=True, nogil=True)
def search(
    cell,
    usable,
    WN,
    sx,
    sy,
    gx,
    gy,
    hw,
    reopen,
    g,
    rhs,
    keys,
    ties,
    items,
    pos,
    state,
    fstate,
    limit,
):
    """Run (or resume) the backward Field D* search for at most ``limit`` expansions.

    Parameters
    ----------
    cell : float64 array, shape (N,)
        Padded cell costs per cell unit (module docstring), ``+inf`` lethal.
    usable : uint8 array, shape (N,)
        :func:`usable_nodes`.
    WN : int
        Row stride of nodes and cells.
    sx, sy, gx, gy : float
        Start and goal in padded cell units.
    hw : float
        The heuristic is ``hw x |node - start|``. ``hw <= min_cost / sqrt(2)`` keeps the keys
        monotone (module docstring), so that no node needs a second expansion.
    reopen : bool
        Re-expand a settled node whose value falls (D* Lite's rule). With ``False`` a settled node
        keeps its value and is not even re-evaluated: with monotone keys its value is already
        final (the tests check that both settings agree), and with ``hw`` above the bound this is
        weighted A* without re-expansions.
    g, rhs : float64 arrays, shape (N,)
        Node values (module docstring); ``+inf`` where unknown. Seed ``rhs`` and the heap with
        :func:`seed_goal` first.
    keys, ties, items, pos : float64, float64, int32, int32 arrays, shape (N,)
        The heap (its first ``state[ST_HEAP_SIZE]`` entries) and each queued node's entry index.
    state : int64 array, shape (N_STATE_FIELD,)
        ``[heap size, expansions, -1 (no best node), status, re-expansions]`` (:mod:`.protocol`);
        status RUNNING, FOUND, EXHAUSTED or LIMIT.
    fstate : float64 array, shape (1,)
        ``[cost-to-goal of the start]``, kept up to date as the start cell's corners settle.
    limit : int
        Maximum number of expansions in this call.

    Notes
    -----
    Why ``hw <= min_cost / sqrt(2)``: a node's value through an edge needs the edge's ends
    settled first, and the closed form gives ``g(s) - g(s1) >= c / sqrt(2)`` and
    ``g(s) - g(s2) >= c`` for every end it interpolates; so keys stay monotone (every end is
    expanded before the node) when the heuristic changes by at most ``c / sqrt(2)`` over a unit
    step. With the full ``min_cost`` Euclidean bound a node is often expanded before one of its
    ends, and the re-expansions that repair it cascade (measured: a 50 x 50 open map took 20
    million expansions instead of 1240).
    """
    s1, s2, cc, cb, cf, s1x, s1y, s2x, s2y, nb, nbx, nby, via = edge_tables(WN)
    # Corners of the start's cells: expanding one of them may lower the start's cost.
    ilo, ihi = _cell_range(sx)
    jlo, jhi = _cell_range(sy)
    ihi += 1
    jhi += 1
    size = state[ST_HEAP_SIZE]
    expansions = state[ST_EXPANSIONS]
    reopened = state[ST_REOPENED]
    gstart = fstate[FS_G_START]
    margin = start_margin(cell, WN, sx, sy, hw)
    stop = expansions + limit
    status = RUNNING
    # ComputeShortestPath of Ferguson and Stentz 2006 (one-shot, backward from the goal):
    while True:
        # 1. Stop once the queue is empty or its least key passes the start's cost (plus the
        # margin that keeps every node that could still lower it), or the chunk is done.
        if size == 0:
            status = FOUND if gstart < _INF else EXHAUSTED
            break
        if keys[0] >= gstart + margin:
            status = FOUND
            break
        if expansions >= stop:
            status = LIMIT
            break
        # 2. Pop the least-key node and make it consistent: g(n) = rhs(n).
        n = items[0]
        size = heap_pop_min(keys, ties, items, pos, size)
        r = rhs[n]
        gn = g[n]
        if gn < _INF:
            reopened += 1
        g[n] = r
        expansions += 1
        # 3. A corner of the start's cell(s): update the start's interpolated cost.
        v = n // WN
        u = n - v * WN
        if ilo <= u <= ihi and jlo <= v <= jhi:
            c = point_step(cell, g, WN, sx, sy, gx, gy, s1, s2, cc, cb, cf, s1x, s1y, s2x, s2y)[0]
            if c < gstart:
                gstart = c
        # 4. UpdateState of each neighbour m: rhs(m) from the two edges of m that end at n (the
        # interpolated cost, :func:`update_from`); a lower value re-keys m in the queue.
        for k in range(8):
            m = n + nb[k]
            gm = g[m]
            if gm < _INF and not reopen:
                continue  # settled
            if usable[m] == 0:
                continue
            val = update_from(cell, g, m, k, s1, s2, cc, cb, cf, via)
            rm = rhs[m]
            if not val < rm:
                continue
            if gm < _INF and val >= gm - 1e-12 * gm:
                continue  # a rounding-level gain is never worth a re-expansion
            rhs[m] = val
            dx = u + nbx[k] - sx
            dy = v + nby[k] - sy
            key = val + hw * math.sqrt(dx * dx + dy * dy)
            if rm < gm:  # inconsistent before: already queued
                heap_decrease(keys, ties, items, pos, key, val, m)
            else:
                size = heap_insert(keys, ties, items, pos, size, key, val, m)
    state[ST_HEAP_SIZE] = size
    state[ST_EXPANSIONS] = expansions
    state[ST_STATUS] = status
    state[ST_REOPENED] = reopened
    fstate[FS_G_START] = gstart


# ---------------------------------------------------------------------------- extraction
@njit(cache=True, nogil=True)
def extract_path(cell, g, WN, sx, sy, gx, gy, max_steps):
    """Interpolated descent from the start to the goal (module notes, "Start, goal and extraction").

    From the current point, take the move of :func:`point_step` and repeat until it reaches the
    goal. Each move's estimate (its cost plus the interpolated cost-to-goal where it ends) is the
    walk's cost-to-goal. Interpolation is not exact on an edge (a point between two nodes may be
    dearer to leave than the mean of its ends), so one move's estimate can exceed the previous
    one's by a little; but every move also pays its own length, so the estimate soon falls below
    its running minimum again. The walk stops with ``EXTRACT_NO_DESCENT`` rather than loop if the
    running minimum has not fallen for ``DESCENT_WINDOW`` moves, and after ``max_steps`` moves.

    Returns
    -------
    (code, xs, ys, n, estimate)
        ``code`` EXTRACT_OK, EXTRACT_FAILED or EXTRACT_NO_DESCENT; the first ``n`` entries of
        ``xs``, ``ys`` are the waypoints (padded cell units), start first; ``estimate`` is the
        start's cost-to-goal from the first step.
    """
    s1, s2, cc, cb, cf, s1x, s1y, s2x, s2y, nb, nbx, nby, via = edge_tables(WN)
    cap = 64
    xs = np.empty(cap, dtype=np.float64)
    ys = np.empty(cap, dtype=np.float64)
    xs[0] = sx
    ys[0] = sy
    n = 1
    px = sx
    py = sy
    best_v = _INF
    stalled = 0
    estimate = _INF
    for _ in range(max_steps):
        v, npts, x1, y1, x2, y2, at_goal = point_step(
            cell, g, WN, px, py, gx, gy, s1, s2, cc, cb, cf, s1x, s1y, s2x, s2y
        )
        if v == _INF:
            return EXTRACT_FAILED, xs, ys, n, estimate
        if estimate == _INF:
            estimate = v
        if v < best_v:
            best_v = v
            stalled = 0
        else:
            stalled += 1
            if stalled >= DESCENT_WINDOW:
                return EXTRACT_NO_DESCENT, xs, ys, n, estimate
        if n + 2 > cap:
            cap *= 2
            nx_ = np.empty(cap, dtype=np.float64)
            ny_ = np.empty(cap, dtype=np.float64)
            nx_[:n] = xs[:n]
            ny_[:n] = ys[:n]
            xs = nx_
            ys = ny_
        if npts >= 1:
            xs[n] = x1
            ys[n] = y1
            n += 1
        if npts == 2:
            xs[n] = x2
            ys[n] = y2
            n += 1
            px = x2
            py = y2
        else:
            px = x1
            py = y1
        if at_goal:
            return EXTRACT_OK, xs, ys, n, estimate
    return EXTRACT_NO_DESCENT, xs, ys, n, estimate


@njit(cache=True, nogil=True)
def start_cost(cell, g, WN, sx, sy, gx, gy):
    """Cost-to-goal of the point ``(sx, sy)`` from the current values ``g`` (:func:`point_step`)."""
    s1, s2, cc, cb, cf, s1x, s1y, s2x, s2y, nb, nbx, nby, via = edge_tables(WN)
    return point_step(cell, g, WN, sx, sy, gx, gy, s1, s2, cc, cb, cf, s1x, s1y, s2x, s2y)[0]
