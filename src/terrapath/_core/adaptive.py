"""A* over the border cells of uniform square leaves (a framed quadtree), exact for the fine grid.

Graph
-----
The nodes are the border cells of the leaves of :mod:`.adaptive_tree`, plus the start and the
goal when they lie inside a leaf (two extra ids, ``n`` and ``n + 1``). Two kinds of edges:

* **Across a leaf** of cost ``c`` (cost per cell unit): from a node to every other border cell
  of its leaf, costing ``c x octile distance``. The 8-connected path of that length (its
  diagonal steps first, then straight ones) stays inside the bounding box of the two cells,
  hence inside the leaf, where every cell is free and costs ``c``: it is a fine-grid path of
  exactly that cost, corner rule included. These edges are not stored; they are generated when
  a node is expanded (``4 s - 5`` of them in a leaf of side ``s``).
* **Between leaves**: the ordinary fine-grid moves of :mod:`.astar` from a border cell to an
  adjacent cell of another leaf (which is a border cell of that leaf), with the corner rule
  (a diagonal needs both orthogonal cells free) and cost ``length x (c_a + c_b) / 2``.

Exactness: cut any fine-grid path into maximal runs of cells of one leaf. A run enters and
leaves its leaf at border cells (or starts and ends at the query's start and goal) and costs at
least ``c x`` the octile distance of its ends, since every move in it costs ``c x`` its length;
the moves between runs are edges of the second kind. So this graph has a path no dearer than the
fine-grid optimum, and every path of it is a fine-grid path of the same cost: the optima are
equal, and A* with the heuristic of :mod:`.astar` (``hscale x octile``, consistent here too,
since every edge costs at least ``min cost x`` its octile length) is exact.

State, stamps, the heap and chunking are those of :mod:`.astar` and :mod:`.protocol`.
``spec`` describes the query: ``[sx, sy, sleaf, gx, gy, gleaf, sid, gid]``: start and goal
cells, their leaves and their node ids (a border node's id, or ``n`` / ``n + 1``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .adaptive_tree import popcount64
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

__all__ = ["adaptive_search", "adaptive_seed", "expand_cells"]


@njit(cache=True, nogil=True, inline="always")
def _octile(ax, ay):
    if ax > ay:
        return ax + OCT * ay
    return ay + OCT * ax


# ---------------------------------------------------------------------------- layout
#: ``leaves`` (float64, one row per leaf, :mod:`.adaptive_tree`; integers are exact): south-west
#: cell, side, cost per metre, first node, end of its nodes, first block, number of blocks.
LX, LY, LS, LC, LFIRST, LEND, LB, LNB = 0, 1, 2, 3, 4, 5, 6, 7
#: ``ls`` (float64, one row per leaf, per thread): tag of the query that touched it last, key
#: of its live entry in the global heap (inf: none).
STAMP, KEY = 0, 1
#: Border cells per block of a leaf's open list (module docstring).
BLOCK = 32


# ---------------------------------------------------------------------------- leaf open lists
# A leaf of side >= 2 keeps, per block of BLOCK consecutive border cells, the open cell of least
# f (ties: larger g) in ``bs`` (rows ``[f, g, node]``, per thread); the leaf's least f is the
# least of its blocks' (at most 16 for a 128-cell leaf). Relaxing across the leaf is one pass
# per block over arrays the compiler vectorizes, and only the blocks it changed are scanned for
# their new least; closing a cell rescans its block. The global heap holds one live entry per
# leaf: its least.
#
# The search loop is written out in one function: numba keeps an incref / decref pair per call
# (about 40 ns) for an inlined helper that takes arrays and loops or branches out.
@njit(cache=True, nogil=True, inline="always")
def _block_least(lo, hi, g, f):
    """``(f, g, node)`` of the open node of least f (ties: larger g) among ``lo .. hi - 1``;
    node -1 when none is open (closed nodes have f NaN, unseen ones f inf)."""
    bf = np.inf
    bg = 0.0
    bq = -1
    for q in range(lo, hi):
        fq = f[q]
        gq = g[q]
        better = fq < bf or (fq == bf and gq > bg and fq < np.inf)
        bf = fq if better else bf
        bg = gq if better else bg
        bq = q if better else bq
    return bf, bg, bq


@njit(cache=True, nogil=True)
def _relax_leaf(node_x, node_y, g, f, par, flags, q0, q1, p, pxf, pyf, gp, c, gxf, gyf, hscale):
    """Relax the nodes ``q0 .. q1 - 1`` across a leaf of cost ``c`` from node ``p`` at
    ``(pxf, pyf)`` with cost so far ``gp``; ``flags[q - q0]`` says whether ``q`` improved.

    Branch-free (``&``, ``|`` and selects) over the whole leaf in one loop, so that the
    compiler vectorizes it: about 0.4 ns a node, against 3 ns written inside the search loop.
    A closed node (f NaN) is never improved.
    """
    p32 = np.int32(p)
    base = np.uint64(q0)
    for j in range(q1 - q0):
        # an unsigned index: numba wraps negative signed indices, which stops vectorizing
        q = base + np.uint64(j)
        qx = np.float64(node_x[q])
        qy = np.float64(node_y[q])
        ax = abs(qx - pxf)
        ay = abs(qy - pyf)
        ng = gp + c * (max(ax, ay) + OCT * min(ax, ay))
        fq = f[q]
        gq = g[q]
        better = (ng < gq) & (fq == fq)
        bx = abs(qx - gxf)
        by = abs(qy - gyf)
        fn = ng + hscale * (max(bx, by) + OCT * min(bx, by))
        # every store unconditional (a select of the loaded value becomes a branch)
        g[q] = ng if better else gq
        f[q] = fn if better else fq
        pq = par[q]
        par[q] = pq + (p32 - pq) * np.int32(better)
        flags[j] = better


@njit(cache=True, nogil=True)
def _leaf_update(node_x, node_y, g, f, par, bs, flags8, flags64, q0, q1, b0, nb, pb, entry, p,
                 pxf, pyf, gp, c, gxf, gyf, hscale):  # fmt: skip
    """After node ``p`` of a leaf (nodes ``q0 .. q1 - 1``, blocks ``b0 .. b0 + nb - 1``) is
    closed: relax the leaf from it when it is an ``entry``, find the least of each changed
    block (and of ``p``'s block ``pb``) again, and return the leaf's least ``(f, g, node)``
    (node -1: none open). A function of its own, not inlined, so that its relaxing loop is
    vectorized."""
    if entry:
        _relax_leaf(node_x, node_y, g, f, par, flags8, q0, q1, p, pxf, pyf, gp, c, gxf, gyf, hscale)
        for j in range(q1 - q0, nb * BLOCK):
            flags8[j] = False  # the tail of the last block
    min_f = np.inf
    min_g = 0.0
    min_q = -1
    for b in range(b0, b0 + nb):
        changed = b == pb
        if entry:
            w = (b - b0) * (BLOCK // 8)
            changed |= (flags64[w] | flags64[w + 1] | flags64[w + 2] | flags64[w + 3]) != 0
        if changed:
            lo = q0 + (b - b0) * BLOCK
            bf, bg, bq = _block_least(lo, min(lo + BLOCK, q1), g, f)
            bs[b, 0] = bf
            bs[b, 1] = bg
            bs[b, 2] = bq
        bf = bs[b, 0]
        if bf < min_f or (bf == min_f and bs[b, 1] > min_g and bf < np.inf):
            min_f = bf
            min_g = bs[b, 1]
            min_q = np.int64(bs[b, 2])
    return min_f, min_g, min_q


@njit(cache=True, nogil=True)
def adaptive_seed(leaves, spec, hscale, g, f, par, bs, ls, tag, heap):
    """Open the start in an empty heap (touching its leaf): returns the heap size (1)."""
    n = g.shape[0] - 2
    sx, sy, sleaf, gx, gy, sid = spec[0], spec[1], spec[2], spec[3], spec[4], spec[6]
    ls[sleaf, STAMP] = tag
    for q in range(np.int64(leaves[sleaf, LFIRST]), np.int64(leaves[sleaf, LEND])):
        g[q] = np.inf
        f[q] = np.inf
    b0 = np.int64(leaves[sleaf, LB])
    for b in range(b0, b0 + np.int64(leaves[sleaf, LNB])):
        bs[b, 0] = np.inf
        bs[b, 1] = 0.0
        bs[b, 2] = -1.0
    for q in range(n, n + 2):
        g[q] = np.inf
        f[q] = np.inf
    f0 = hscale * _octile(abs(sx - gx), abs(sy - gy))
    g[sid] = 0.0
    f[sid] = f0
    par[sid] = -1
    if sid < n and leaves[sleaf, LNB] > 0:
        k = b0 + (sid - np.int64(leaves[sleaf, LFIRST])) // BLOCK
        bs[k, 0] = f0
        bs[k, 1] = 0.0
        bs[k, 2] = sid
    ls[sleaf, KEY] = f0
    keys, ties, items = heap
    keys[0] = f0
    ties[0] = 0.0
    items[0] = sid
    return 1


@njit(cache=True, nogil=True)
def _search_run(lethal, leaves, node_x, node_y, node_leaf, wc, rank2node, spec, hscale,
                g, f, par, bs, ls, flags8, flags64, tag, keys, ties, items, state, fstate,
                limit):  # fmt: skip
    """The loop of :func:`adaptive_search`; stops with GROW when the heap may overflow."""
    ny, nx = lethal.shape
    n = g.shape[0] - 2
    ns_id = n
    ng_id = n + 1
    sx, sy, sleaf = spec[0], spec[1], spec[2]
    gx, gy, gleaf = spec[3], spec[4], spec[5]
    gxf = np.float64(gx)
    gyf = np.float64(gy)
    gid = spec[7]
    goal_inside = gid == ng_id
    dxs = (1, -1, 0, 0, 1, -1, 1, -1)
    dys = (0, 0, 1, -1, 1, 1, -1, -1)
    size = state[ST_HEAP_SIZE]
    expansions = state[ST_EXPANSIONS]
    best = state[ST_NODE]
    best_h = fstate[FS_BEST_H]
    stop = expansions + limit
    status = RUNNING
    cap = keys.shape[0]
    while True:
        if size == 0:
            status = EXHAUSTED
            break
        if expansions >= stop:
            status = LIMIT
            break
        if size + 16 > cap:
            status = GROW  # an expansion pushes at most 9 entries
            break
        # 1. Pop the least f. An entry is live while it is its node's f and its leaf's key.
        p = np.int64(items[0])
        fp = keys[0]
        size = heap_pop(keys, ties, items, size)
        if f[p] != fp:
            continue  # closed (NaN), or a cheaper entry of the node was pushed since
        if p < n:
            px = np.int64(node_x[p])
            py = np.int64(node_y[p])
            L = np.int64(node_leaf[p])
        elif p == ns_id:
            px, py, L = sx, sy, sleaf
        else:
            px, py, L = gx, gy, gleaf
        if ls[L, KEY] != fp:
            continue  # a cheaper entry of this leaf was pushed since
        ls[L, KEY] = np.inf
        f[p] = np.nan  # closed
        expansions += 1
        gp = g[p]
        hp = fp - gp
        if hp < best_h:
            best_h = hp
            best = p
        if p == gid:
            best = p
            best_h = 0.0
            status = FOUND
            break
        s = np.int64(leaves[L, LS])
        c = leaves[L, LC]
        # 2. Across the leaf: every other border cell at c x the octile distance. A cell
        # reached across its own leaf relaxes nothing there: for every cell r of the leaf,
        # g(parent) + c oct(parent, r) <= g(p) + c oct(p, r) (triangle inequality), and the
        # parent has relaxed r already. A closed cell (f NaN) has its optimal g and is never
        # improved (a rounding tie that looks like a gain is ignored). The blocks that changed
        # (and p's, now closed) find their least again; the leaf's least (or the goal inside
        # it) becomes its one entry in the global heap.
        if s > 1:
            q0 = np.int64(leaves[L, LFIRST])
            q1 = np.int64(leaves[L, LEND])
            b0 = np.int64(leaves[L, LB])
            nb = np.int64(leaves[L, LNB])
            gin = goal_inside and gleaf == L
            pb = b0 + (p - q0) // BLOCK if p < n else -1
            pp = par[p]
            entry = pp < 0 or (sleaf if pp >= n else np.int64(node_leaf[pp])) != L
            min_f, min_g, min_q = _leaf_update(
                node_x, node_y, g, f, par, bs, flags8, flags64, q0, q1, b0, nb, pb, entry, p,
                np.float64(px), np.float64(py), gp, c, gxf, gyf, hscale,
            )  # fmt: skip
            if gin and entry:
                ng = gp + c * _octile(abs(gx - px), abs(gy - py))
                if ng < g[ng_id]:
                    g[ng_id] = ng
                    par[ng_id] = p
                    f[ng_id] = ng
            if gin:
                fg = f[ng_id]
                if fg < min_f or (fg == min_f and g[ng_id] > min_g and fg < np.inf):
                    min_f = fg
                    min_g = g[ng_id]
                    min_q = ng_id
            if min_q >= 0:
                ls[L, KEY] = min_f
                size = heap_push(keys, ties, items, size, min_f, min_g, min_q)
        if p >= n:
            continue  # the start inside a leaf: its only edges cross the leaf
        # 3. Fine moves into the other leaves (corner rule as in _core.astar); a cell that
        # becomes cheaper than its leaf's entry replaces it.
        x0 = np.int64(leaves[L, LX])
        y0 = np.int64(leaves[L, LY])
        for k in range(8):
            qx = px + dxs[k]
            qy = py + dys[k]
            if qx < 0 or qy < 0 or qx >= nx or qy >= ny:
                continue
            if x0 <= qx < x0 + s and y0 <= qy < y0 + s:
                continue
            if lethal[qy, qx]:
                continue
            step = 1.0
            if k >= 4:
                if lethal[py, qx] or lethal[qy, px]:
                    continue
                step = SQRT2
            # the node of cell (qx, qy): its rank among the node cells (adaptive_tree)
            fc = qy * nx + qx
            wd = fc >> 6
            below = wc[wd, 0] & ((np.uint64(1) << np.uint64(fc & 63)) - np.uint64(1))
            q = np.int64(rank2node[np.int64(wc[wd, 1]) + popcount64(below)])
            M = np.int64(node_leaf[q])
            m0 = np.int64(leaves[M, LFIRST])
            if ls[M, STAMP] != tag:
                # first touch of leaf M in this query: its nodes are unseen
                ls[M, STAMP] = tag
                ls[M, KEY] = np.inf
                for r in range(m0, np.int64(leaves[M, LEND])):
                    g[r] = np.inf
                    f[r] = np.inf
                mb = np.int64(leaves[M, LB])
                for b in range(mb, mb + np.int64(leaves[M, LNB])):
                    bs[b, 0] = np.inf
                    bs[b, 1] = 0.0
                    bs[b, 2] = -1.0
            ng = gp + step * 0.5 * (c + leaves[M, LC])
            if not ng < g[q] or f[q] != f[q]:
                continue
            g[q] = ng
            par[q] = p
            fnew = ng + hscale * _octile(abs(qx - gx), abs(qy - gy))
            f[q] = fnew
            if leaves[M, LNB] > 0:
                b = np.int64(leaves[M, LB]) + (q - m0) // BLOCK
                if fnew < bs[b, 0] or (fnew == bs[b, 0] and ng > bs[b, 1]):
                    bs[b, 0] = fnew
                    bs[b, 1] = ng
                    bs[b, 2] = q
            if fnew < ls[M, KEY]:
                ls[M, KEY] = fnew
                size = heap_push(keys, ties, items, size, fnew, ng, q)
    state[ST_HEAP_SIZE] = size
    state[ST_EXPANSIONS] = expansions
    state[ST_NODE] = best
    state[ST_STATUS] = status
    fstate[FS_BEST_H] = best_h


@njit(cache=True, nogil=True)
def adaptive_search(lethal, leaves, node_x, node_y, node_leaf, wc, rank2node, spec, hscale,
                    g, f, par, bs, ls, flags8, flags64, tag, keys, ties, items, state, fstate,
                    limit):  # fmt: skip
    """Run (or resume) the search for at most ``limit`` expansions.

    Parameters
    ----------
    lethal : bool array, shape (ny, nx)
        The map's lethal mask (the corner rule of the moves between leaves).
    leaves : float64 array, shape (leaves, 8)
        The leaves (``LX ... LNB``, :mod:`.adaptive_tree`).
    node_x, node_y, node_leaf : int32 arrays, shape (n,)
        Each node's cell and leaf.
    wc, rank2node
        The cell-to-node lookup (:mod:`.adaptive_tree`).
    spec : int64 array, shape (8,)
        The query (module docstring).
    hscale : float
        ``w x min cost``: the heuristic is ``hscale x octile distance``.
    g, f : float64 arrays; par : int32 array, shape (n + 2,)
        Per node id: cost so far, f (NaN: closed, inf: unseen) and parent; valid in the
        leaves this query has touched.
    bs : float64 array, shape (blocks, 4)
        Per block of a leaf's border: its open node of least f, as ``[f, g, node]``.
    ls : float64 array, shape (leaves, 4)
        Per leaf: the query tag that touched it, the key of its live heap entry.
    flags8, flags64 : bool array, shape (k,), and its uint64 view, shape (k / 8,)
        Scratch: which nodes of a leaf improved (``k`` a multiple of ``BLOCK`` at least the
        largest leaf's border).
    tag : int
        This query's tag (> 0; a leaf with another tag is untouched).
    keys, ties, items, state, fstate, limit
        As in :func:`terrapath._core.astar.astar_search`.

    Returns
    -------
    (keys, ties, items)
        The heap arrays (new ones if the heap grew).
    """
    stop = state[ST_EXPANSIONS] + limit
    while True:
        _search_run(
            lethal, leaves, node_x, node_y, node_leaf, wc, rank2node, spec, hscale,
            g, f, par, bs, ls, flags8, flags64, tag, keys, ties, items, state, fstate,
            stop - state[ST_EXPANSIONS],
        )  # fmt: skip
        if state[ST_STATUS] != GROW:
            return keys, ties, items
        keys, ties, items = heap_grow(keys, ties, items, state[ST_HEAP_SIZE])


@njit(cache=True, nogil=True)
def expand_cells(par, node, node_x, node_y, spec):
    """The fine cells ``(ix, iy)`` of the path from the start to ``node``.

    Consecutive nodes of the parent chain are joined by their octile staircase (diagonal steps
    first): one move between leaves, or the path across a leaf, which stays inside it.
    A chain longer than there are nodes is a cycle and raises ``RuntimeError``.
    """
    n = node_x.shape[0]
    cap = par.shape[0]
    chain = np.empty(16, dtype=np.int64)
    m = 0
    p = node
    while p >= 0:
        if m == chain.shape[0]:
            if m > cap:
                raise RuntimeError(
                    "expand_cells: the parent chain is longer than the map has nodes (a cycle); "
                    "this is a bug in terrapath, please report it"
                )
            bigger = np.empty(2 * m, dtype=np.int64)
            bigger[:m] = chain
            chain = bigger
        chain[m] = p
        m += 1
        p = np.int64(par[p])
    xs = np.empty(m, dtype=np.int64)
    ys = np.empty(m, dtype=np.int64)
    for i in range(m):
        q = chain[m - 1 - i]
        if q < n:
            xs[i] = node_x[q]
            ys[i] = node_y[q]
        elif q == n:
            xs[i] = spec[0]
            ys[i] = spec[1]
        else:
            xs[i] = spec[3]
            ys[i] = spec[4]
    total = 1
    for i in range(1, m):
        total += max(abs(xs[i] - xs[i - 1]), abs(ys[i] - ys[i - 1]))
    ox = np.empty(total, dtype=np.int64)
    oy = np.empty(total, dtype=np.int64)
    ox[0] = xs[0]
    oy[0] = ys[0]
    j = 1
    for i in range(1, m):
        x, y = xs[i - 1], ys[i - 1]
        ddx = xs[i] - x
        ddy = ys[i] - y
        sx = 1 if ddx > 0 else (-1 if ddx < 0 else 0)
        sy = 1 if ddy > 0 else (-1 if ddy < 0 else 0)
        ax, ay = abs(ddx), abs(ddy)
        for _ in range(min(ax, ay)):
            x += sx
            y += sy
            ox[j] = x
            oy[j] = y
            j += 1
        for _ in range(abs(ax - ay)):
            if ax > ay:
                x += sx
            else:
                y += sy
            ox[j] = x
            oy[j] = y
            j += 1
    return ox, oy
