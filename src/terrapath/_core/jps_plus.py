"""JPS+: jump point search over precomputed jump distances (Harabor and Grastien 2012, 2014; Rabin 2015).

:mod:`.jps` finds each jump point by scanning the grid cell by cell at search time. Where the map
does not change between queries, those scans can be done once: for every cell and each of the 8
directions, :func:`build_jump_table` stores how far the scan from that cell goes. The online
search (:func:`jps_plus_search`) then jumps along a straight or diagonal run in O(1) and only has
to handle the goal (a "target jump point", unknown to the table) by arithmetic on its coordinates.

Jump distances, no-corner-cutting rule
--------------------------------------
The rules are those of :mod:`.jps` (a diagonal move needs both orthogonal neighbours free). For a
free cell ``c`` and direction ``k`` the table holds a signed step count ``D``:

* straight ``k``: walking from ``c``, the first cell ``q`` (free, with every cell between free)
  that has a forced neighbour for that travel direction, i.e. a side cell ``q + s`` free whose
  cell behind it, ``q + s - d``, is lethal: ``D = +steps``. With none before a lethal cell,
  ``D = -(free steps before it)`` (so 0 means the next cell is lethal).
* diagonal ``k = (dx, dy)``: walking diagonally (each step needs the two orthogonal cells and the
  target free), the first cell from which the straight scan along ``(dx, 0)`` or ``(0, dy)`` has a
  positive distance (a *diagonal jump point*): ``D = +steps``; otherwise ``-(steps possible)``.

Both are filled by one backward sweep per direction (the distance of a cell follows from that of
the next cell), O(8 N) time. Entries are int8, 8 bytes per cell, saturated: a run longer than the
int8 range is stored as :data:`SAT_POS` / :data:`SAT_NEG` ("the next :data:`SAT_STEP` cells are
free and no jump point; read on from there", with the sign of the true distance), so any map
size works and the search follows long runs in steps of 126 cells. Layout ``table[c * 8 + k]``,
directions in the order of :data:`terrapath._core.astar.MOVE_DX`: E, W, N, S, NE, NW, SE, SW.

Online search, with intermediate pruning
----------------------------------------
Harabor and Grastien (2014, "Improving Jump Point Search") note that a diagonal jump point is only
a place where the path turns: its successors are the straight jump points found from it and the
next diagonal jump point. So the search never pushes it. Expanding ``p`` in a diagonal direction
walks the whole diagonal run (from table entry to table entry) and pushes, with parent ``p``, the
straight jump points found from each diagonal jump point on the way. A node's parent is then joined
to it by a diagonal run followed by a straight run (the canonical order of jump point search:
diagonal moves first), whose cost is exactly the octile distance, and whose last step gives the
travel direction at the node. :func:`terrapath._core.jps.extract_jps_path` expands such two-part
segments back into cells. This is A* over a subgraph that keeps an optimal path for every query, so
with the (consistent) octile heuristic the result is optimal, with the same cost as plain A*.

The goal enters as follows: a straight run reaches it when it lies on the run within the table's
distance; a diagonal run reaches its row or column after ``k = min(|gx - px|, |gy - py|)`` steps
(when the goal lies strictly inside the quadrant), and if the straight run from that cell reaches
the goal it is pushed (or the goal itself, when ``k`` lands on it).

Memory layout and open list
---------------------------
The search is bound by cache misses, not arithmetic, so its data are laid out for them:

* ``seen`` (uint8 per cell) says whether a cell is open (``tag``) or closed (``tag + 1``) in this
  query; the caller cycles ``tag`` through 2, 4, ..., 254 and clears ``seen`` on wrap-around. It is
  a quarter of the map in bytes, so closed-cell tests mostly hit cache.
* ``nodes`` holds one 16-byte record per cell, ``(g, parent)``: a relaxation touches one line.
* The open list is the radix heap of :mod:`.radix_queue` (Ahuja, Mehlhorn, Orlin and Tarjan
  1990) on ``int64(f * KEY_SCALE)``: with the consistent octile heuristic the popped keys never decrease,
  a push is O(1) and a pop amortised O(1) on these keys, against O(log n) for a d-ary heap.
  Each entry carries the node's ``g`` and its travel direction, so an expansion needs no record
  read; a successor whose key does not exceed the last popped key (f unchanged, the common case
  along a run toward the goal) goes to bucket 0, which pops last-in first-out: ties in f go to the
  most recent, deeper node, as the tie-break toward larger g does in :mod:`.astar`.

On the 20 longest random512-20-0 (Moving AI) queries this layout and queue measured about 2x
faster (4.0-4.7 ms against 8.3-9.0 ms per query) than the same search on separate g / parent /
stamp arrays with the 4-ary heap of :mod:`.heap`; replayed alone, that heap took 3.1 ms of the
work and the radix heap 1.2 ms.

Costs are in steps (cell units of a cost-1 map); chunked limits, the state layout and the status
codes are the kernel protocol of :mod:`.protocol`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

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
    ST_RQ_LAST,
    ST_RQ_TOP,
    ST_STATUS,
)
from .radix_queue import FREE_LIST, KEY_SCALE, rq_grow, rq_push, rq_refill

__all__ = [
    "MAX_CELLS",
    "NODE_DTYPE",
    "SAT_NEG",
    "SAT_POS",
    "SAT_STEP",
    "build_jump_table",
    "jps_plus_search",
    "jps_plus_start",
    "nodes_new",
]

#: Saturated table entries (int8): "the next SAT_STEP cells of the run are free and not jump
#: points; read on from there", with the sign of the true distance (a jump point further on, or
#: a lethal cell first).
SAT_POS = 127
SAT_NEG = -128
SAT_STEP = 126
#: Largest padded map: queue items pack ``cell << 4 | direction`` into an int32. Queue keys are
#: ``int64(f * KEY_SCALE)`` (:mod:`.radix_queue`): no path on such a map reaches f = 2**31 steps.
MAX_CELLS = 1 << 27
#: Direction code of the start (expands all 8 directions).
_START = 8
#: Per-cell search record, 16 bytes (aligned): cost so far in steps and the previous jump point.
NODE_DTYPE = np.dtype([("g", np.float64), ("parent", np.int32)], align=True)


def nodes_new(n: int) -> np.ndarray:
    """Search records for ``n`` padded cells (valid only where ``seen`` says so; pages untouched)."""
    return np.zeros(n, dtype=NODE_DTYPE)


@njit(cache=True, nogil=True, inline="always")
def _forced(free, q, d, perp):
    """Whether free cell ``q``, entered along flat offset ``d``, has a forced neighbour."""
    return (free[q + perp] != 0 and free[q + perp - d] == 0) or (
        free[q - perp] != 0 and free[q - perp - d] == 0
    )


@njit(cache=True, nogil=True, inline="always")
def _next_straight(free, table, c, n, k, d, perp):
    """Straight distance of ``c`` along offset ``d`` (direction ``k``) from that of ``n = c + d``."""
    if free[n] == 0:
        return 0
    if _forced(free, n, d, perp):
        return 1
    return _succ_dist(table[n * 8 + k])


@njit(cache=True, nogil=True, inline="always")
def _succ_dist(v):
    """Entry of a cell whose next cell (free, not a jump point) has entry ``v``, saturated."""
    if v == SAT_POS or v == SAT_NEG:
        return v
    if v > 0:
        return v + 1 if v < SAT_STEP else SAT_POS
    return v - 1 if v > -127 else SAT_NEG


@njit(cache=True, nogil=True)
def build_jump_table(free, W, H):
    """Jump distances of every cell in the 8 directions (module docstring).

    Parameters
    ----------
    free : uint8 array, shape (H * W,)
        1 free, 0 lethal; the one-cell border must be 0.
    W, H : int
        Padded width and height.

    Returns
    -------
    int8 array, shape (H * W * 8,)
        ``table[c * 8 + k]``: signed jump distance of cell ``c`` in direction ``k`` (E, W, N, S,
        NE, NW, SE, SW), in steps: 1..126 a jump point, 0..-127 a lethal cell after that many
        free cells, SAT_POS / SAT_NEG a longer run; 0 on lethal cells.
    """
    N = H * W
    table = np.zeros(N * 8, dtype=np.int8)
    # Straight runs. E and W within each row (the next cell is the one just swept); N and S from
    # the row above / below, swept first.
    for y in range(1, H - 1):
        row = y * W
        for x in range(W - 2, 0, -1):
            c = row + x
            if free[c] != 0:
                table[c * 8 + 0] = _next_straight(free, table, c, c + 1, 0, 1, W)
        for x in range(1, W - 1):
            c = row + x
            if free[c] != 0:
                table[c * 8 + 1] = _next_straight(free, table, c, c - 1, 1, -1, W)
    for y in range(H - 2, 0, -1):
        row = y * W
        for x in range(1, W - 1):
            c = row + x
            if free[c] != 0:
                table[c * 8 + 2] = _next_straight(free, table, c, c + W, 2, W, 1)
    for y in range(1, H - 1):
        row = y * W
        for x in range(1, W - 1):
            c = row + x
            if free[c] != 0:
                table[c * 8 + 3] = _next_straight(free, table, c, c - W, 3, -W, 1)
    # Diagonal runs: NE, NW sweep rows top-down, SE, SW bottom-up (the next cell is one row ahead).
    for k in range(4, 8):
        dh = 1 if k == 4 or k == 6 else -1
        dv = W if k <= 5 else -W
        kh = 0 if dh == 1 else 1
        kv = 2 if dv > 0 else 3
        for i in range(1, H - 1):
            y = H - 1 - i if dv > 0 else i
            row = y * W
            for x in range(1, W - 1):
                c = row + x
                if free[c] == 0:
                    continue
                n = c + dh + dv
                if free[c + dh] == 0 or free[c + dv] == 0 or free[n] == 0:
                    v = 0
                elif table[n * 8 + kh] > 0 or table[n * 8 + kv] > 0:
                    v = 1
                else:
                    v = _succ_dist(table[n * 8 + k])
                table[c * 8 + k] = v
    return table


@njit(cache=True, nogil=True, inline="always")
def _straight_target(table, c, cx, cy, k, dx, dy, d, gx, gy, goal):
    """Successor of ``c`` along straight direction ``k`` (unit ``(dx, dy)``, flat offset ``d``).

    Returns ``(node or -1, steps)``: the goal if it lies on the run within reach, else the jump
    point from the table, else -1 (the run ends at a lethal cell).
    """
    # Steps to the goal if it lies ahead on this line, else "never".
    m = (gx - cx) * dx if dy == 0 else (gy - cy) * dy
    if m <= 0 or (gy != cy if dy == 0 else gx != cx):
        m = 1 << 62
    steps = 0
    while True:
        D = np.int64(table[c * 8 + k])
        if D == SAT_POS or D == SAT_NEG:
            if m <= steps + SAT_STEP:
                return goal, m
            c += SAT_STEP * d
            steps += SAT_STEP
            continue
        if m <= steps + (D if D > 0 else -D):
            return goal, m
        if D > 0:
            return c + D * d, steps + D
        return -1, 0


@njit(cache=True, nogil=True, inline="always")
def _relax(
    nodes,
    seen,
    open8,
    closed8,
    rk,
    rg,
    ri,
    rn,
    heads,
    top,
    last,
    p,
    gp,
    q,
    dist,
    kq,
    qx,
    qy,
    gx,
    gy,
    lm,
    lg,
):
    """Offer ``q`` (at ``(qx, qy)``, entered along direction ``kq``) with parent ``p``.

    ``dist`` is the length of the segment from ``p``. The heuristic is the octile distance, raised
    to the landmark bound ``max_i |lm[q, i] - lg[i]|`` when landmarks are given. Returns
    ``(top, 1 if pushed else 0)``.
    """
    sq = seen[q]
    if sq == closed8:
        return top, 0
    ng = gp + dist
    r = nodes[q]
    if sq == open8 and ng >= r["g"]:
        return top, 0
    ax = abs(qx - gx)
    ay = abs(qy - gy)
    if ax > ay:
        h = ax + OCT * ay
    else:
        h = ay + OCT * ax
    L = lg.shape[0]
    if L:
        base = q * L
        for i in range(L):
            # NaN (a landmark that cannot reach the goal) never compares greater.
            d = abs(lm[base + i] - lg[i])
            if d > h:
                h = d
        if h == np.inf:
            return (
                top,
                0,
            )  # reachable from a landmark that reaches the goal, or vice versa: not connected
    if sq != open8:
        seen[q] = open8
    r["g"] = ng
    r["parent"] = p
    key = np.int64((ng + h) * KEY_SCALE)
    return rq_push(rk, rg, ri, rn, heads, top, last, key, ng, np.int32((q << 4) | kq)), 1


@njit(cache=True, nogil=True)
def _jps_plus_run(
    free, table, W, goal, nodes, seen, tag, rk, rg, ri, rn, heads, state, fstate, limit, lm, lg
):
    """The search loop of :func:`jps_plus_search`; stops with GROW when the queue may overflow."""
    open8 = np.uint8(tag)
    closed8 = np.uint8(tag + 1)
    H = free.shape[0] // W
    gy = goal // W
    gx = goal - gy * W
    count = state[ST_HEAP_SIZE]
    expansions = state[ST_EXPANSIONS]
    best = state[ST_NODE]
    top = state[ST_RQ_TOP]
    last = state[ST_RQ_LAST]
    best_h = fstate[FS_BEST_H]
    stop = expansions + limit
    status = RUNNING
    cap = rk.shape[0]
    # One expansion pushes at most 4 straight successors plus, per diagonal run, 2 per diagonal
    # jump point and the goal.
    reserve = 8 * min(H, W) + 16
    # Directions of the current expansion, as k in E, W, N, S, NE, NW, SE, SW.
    ks = np.empty(8, dtype=np.int64)
    kdx = np.array([1, -1, 0, 0, 1, -1, 1, -1], dtype=np.int64)
    kdy = np.array([0, 0, 1, -1, 1, 1, -1, -1], dtype=np.int64)
    while True:
        # 1. Stop when the queue is empty (no path), the chunk is done, or the queue needs room.
        if count == 0:
            status = EXHAUSTED
            break
        if expansions >= stop:
            status = LIMIT
            break
        if cap - count < reserve:
            status = GROW
            break
        # 2. Pop the entry of least f (radix queue, module docstring); skip stale entries.
        if heads[0] < 0:
            last = rq_refill(rk, rn, heads)
        e = heads[0]
        heads[0] = rn[e]
        rn[e] = heads[FREE_LIST]
        heads[FREE_LIST] = e
        count -= 1
        item = np.int64(ri[e])
        p = item >> 4
        if seen[p] == closed8:
            continue  # a stale entry: the node was closed with a smaller g
        # 3. Close it, track the best node, and stop at the goal.
        seen[p] = closed8
        expansions += 1
        gp = rg[e]
        kin = item & 15
        py = p // W
        px = p - py * W
        ax = abs(px - gx)
        ay = abs(py - gy)
        hp = ax + OCT * ay if ax > ay else ay + OCT * ax
        if hp < best_h:
            best_h = hp
            best = p
        if p == goal:
            best = p
            best_h = 0.0
            status = FOUND
            break
        # 4. Prune (Harabor and Grastien 2011): successor directions from the travel direction
        # into p: all 8 at the start; natural plus forced after a straight move; natural after a
        # diagonal one.
        ns = 0
        if kin == _START:
            for k in range(8):
                ks[k] = k
            ns = 8
        elif kin < 2:
            # Horizontal: natural E/W; N/S + the diagonal past a lethal cell behind are forced.
            ks[0] = kin
            ns = 1
            back = -kdx[kin]
            if free[p + W] != 0 and free[p + back + W] == 0:
                ks[ns] = 2
                ks[ns + 1] = 4 if kin == 0 else 5
                ns += 2
            if free[p - W] != 0 and free[p + back - W] == 0:
                ks[ns] = 3
                ks[ns + 1] = 6 if kin == 0 else 7
                ns += 2
        elif kin < 4:
            ks[0] = kin
            ns = 1
            back = -W if kin == 2 else W
            if free[p + 1] != 0 and free[p + 1 + back] == 0:
                ks[ns] = 0
                ks[ns + 1] = 4 if kin == 2 else 6
                ns += 2
            if free[p - 1] != 0 and free[p - 1 + back] == 0:
                ks[ns] = 1
                ks[ns + 1] = 5 if kin == 2 else 7
                ns += 2
        else:
            # Diagonal (only the goal is entered this way, and it is never expanded).
            ks[0] = 0 if kdx[kin] > 0 else 1
            ks[1] = 2 if kdy[kin] > 0 else 3
            ks[2] = kin
            ns = 3
        for i in range(ns):
            k = ks[i]
            dx = kdx[k]
            dy = kdy[k]
            if k < 4:
                # 5a. Straight: jump by the table (or to the goal) and relax that jump point.
                q, n = _straight_target(table, p, px, py, k, dx, dy, dx + dy * W, gx, gy, goal)
                if q >= 0:
                    top, pushed = _relax(
                        nodes,
                        seen,
                        open8,
                        closed8,
                        rk,
                        rg,
                        ri,
                        rn,
                        heads,
                        top,
                        last,
                        p,
                        gp,
                        q,
                        float(n),
                        k,
                        px + n * dx,
                        py + n * dy,
                        gx,
                        gy,
                        lm,
                        lg,
                    )
                    count += pushed
                continue
            # 5b. Diagonal run (intermediate pruning, Harabor and Grastien 2014): visit every
            # diagonal jump point (and the cell on the goal's row or column) and push the
            # straight jump points found from there, with parent p.
            kh = 0 if dx > 0 else 1
            kv = 2 if dy > 0 else 3
            dd = dx + dy * W
            kc = (gx - px) * dx
            kr = (gy - py) * dy
            kgoal = min(kc, kr) if kc >= 1 and kr >= 1 else -1
            c = p
            s = 0
            while True:
                D = np.int64(table[c * 8 + k])
                sat = D == SAT_POS or D == SAT_NEG
                if sat:
                    nxt = s + SAT_STEP
                else:
                    nxt = s + D if D > 0 else s - D
                if kgoal > s and kgoal <= nxt:
                    # The goal's row or column comes first (or with the next jump point).
                    c += (kgoal - s) * dd
                    s = kgoal
                    kgoal = -1
                    if c == goal:
                        top, pushed = _relax(
                            nodes,
                            seen,
                            open8,
                            closed8,
                            rk,
                            rg,
                            ri,
                            rn,
                            heads,
                            top,
                            last,
                            p,
                            gp,
                            c,
                            s * SQRT2,
                            k,
                            gx,
                            gy,
                            gx,
                            gy,
                            lm,
                            lg,
                        )
                        count += pushed
                        break
                elif sat:
                    # A long run without jump points: skip ahead and read on.
                    c += SAT_STEP * dd
                    s = nxt
                    continue
                elif D > 0:
                    c += D * dd
                    s = nxt
                else:
                    break
                cx = px + s * dx
                cy = py + s * dy
                base = gp + s * SQRT2
                q, n = _straight_target(table, c, cx, cy, kh, dx, 0, dx, gx, gy, goal)
                if q >= 0:
                    top, pushed = _relax(
                        nodes,
                        seen,
                        open8,
                        closed8,
                        rk,
                        rg,
                        ri,
                        rn,
                        heads,
                        top,
                        last,
                        p,
                        base,
                        q,
                        float(n),
                        kh,
                        cx + n * dx,
                        cy,
                        gx,
                        gy,
                        lm,
                        lg,
                    )
                    count += pushed
                q, n = _straight_target(table, c, cx, cy, kv, 0, dy, dy * W, gx, gy, goal)
                if q >= 0:
                    top, pushed = _relax(
                        nodes,
                        seen,
                        open8,
                        closed8,
                        rk,
                        rg,
                        ri,
                        rn,
                        heads,
                        top,
                        last,
                        p,
                        base,
                        q,
                        float(n),
                        kv,
                        cx,
                        cy + n * dy,
                        gx,
                        gy,
                        lm,
                        lg,
                    )
                    count += pushed
    state[ST_HEAP_SIZE] = count
    state[ST_EXPANSIONS] = expansions
    state[ST_NODE] = best
    state[ST_STATUS] = status
    state[ST_RQ_TOP] = top
    state[ST_RQ_LAST] = last
    fstate[FS_BEST_H] = best_h


@njit(cache=True, nogil=True)
def jps_plus_start(start, goal, W, nodes, seen, tag, rk, rg, ri, rn, heads, state, fstate):
    """Reset the queue and the search state for a query from ``start`` to ``goal``.

    Marks ``start`` open (``seen[start] = tag``) with ``g = 0`` and no parent, empties the queue
    and puts the start in it, and fills ``state`` (int64, shape (N_STATE_RQ,), the layout of
    :mod:`.protocol`: ``[queue entries, expansions, best node, status, bump pointer, last key]``)
    and ``fstate`` (float64, shape (1,)) with ``[octile distance of the best node to the goal]``.
    """
    if nodes.shape[0] > MAX_CELLS:
        raise ValueError("jps_plus_start: the map has more than 2**27 padded cells")
    heads[:] = -1
    seen[start] = tag
    r = nodes[start]
    r["g"] = 0.0
    r["parent"] = -1
    sy = start // W
    ty = goal // W
    ax = abs((start - sy * W) - (goal - ty * W))
    ay = abs(sy - ty)
    h = ax + OCT * ay if ax > ay else ay + OCT * ax
    key = np.int64(h * KEY_SCALE)
    rk[0] = key
    rg[0] = 0.0
    ri[0] = np.int32((start << 4) | _START)
    rn[0] = -1
    heads[0] = 0
    state[ST_HEAP_SIZE] = 1
    state[ST_EXPANSIONS] = 0
    state[ST_NODE] = start
    state[ST_STATUS] = RUNNING
    state[ST_RQ_TOP] = 1
    state[ST_RQ_LAST] = key
    fstate[FS_BEST_H] = np.inf


@njit(cache=True, nogil=True)
def jps_plus_search(
    free, table, W, goal, nodes, seen, tag, rk, rg, ri, rn, heads, state, fstate, limit, lm, lg
):
    """Run (or resume) JPS+ for at most ``limit`` expansions (start with :func:`jps_plus_start`).

    Parameters
    ----------
    free : uint8 array, shape (N,)
        1 free, 0 lethal, on the padded flat grid (border lethal).
    table : int8 array, shape (8 N,)
        Jump distances from :func:`build_jump_table` for this ``free``.
    W : int
        Padded row stride.
    goal : int
        Flat index of the goal.
    nodes : NODE_DTYPE array, shape (N,)
        ``g`` (steps) and ``parent`` (previous jump point, joined by a diagonal run then a straight
        run; -1 at the start), valid where ``seen`` is ``tag`` or ``tag + 1``.
    seen : uint8 array, shape (N,)
        ``tag``: open in this query, ``tag + 1``: closed, anything else: not seen.
    tag : int
        Even, 2 to 254.
    rk, rg, ri, rn, heads
        The radix queue (:func:`.radix_queue.queue_new`), holding ``state[ST_HEAP_SIZE]``
        entries.
    state : int64 array, shape (N_STATE_RQ,)
        ``[queue entries, expansions, best node, status, bump pointer, last key]`` (the layout
        and status codes of :mod:`.protocol`), best node = the expanded node nearest the goal
        (octile).
    fstate : float64 array, shape (1,)
        ``[octile distance of the best node to the goal]``.
    limit : int
        Maximum number of expansions in this call.
    lm : float64 array, shape (N * L,)
        Landmark distance fields (:func:`terrapath._core.landmarks.build_landmarks`); shape (0,)
        for the octile heuristic alone.
    lg : float64 array, shape (L,)
        The goal's row of ``lm``, NaN for a landmark that cannot reach the goal.

    Returns
    -------
    (rk, rg, ri, rn)
        The queue arrays (new, larger arrays if the queue had to grow).
    """
    stop = state[ST_EXPANSIONS] + limit
    while True:
        _jps_plus_run(
            free,
            table,
            W,
            goal,
            nodes,
            seen,
            tag,
            rk,
            rg,
            ri,
            rn,
            heads,
            state,
            fstate,
            stop - state[ST_EXPANSIONS],
            lm,
            lg,
        )
        if state[ST_STATUS] != GROW:
            return rk, rg, ri, rn
        # Growing here, outside the search loop, keeps the loop free of array re-binding.
        rk, rg, ri, rn = rq_grow(rk, rg, ri, rn, state[ST_RQ_TOP])
