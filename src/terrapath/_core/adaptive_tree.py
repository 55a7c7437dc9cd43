"""The adaptive planner's decomposition: a forest of quadtrees of uniform square leaves.

The map is cut into tiles of ``T x T`` cells (``T`` a power of two, the largest leaf side),
aligned on cell (0, 0). Each tile is a quadtree: a block is a *leaf* when every cell in it lies
on the map and has the same finite cost; a block whose cells are all lethal is dropped (no
leaf, no node); any other block splits into four, down to single cells. Blocks are aligned on
multiples of their side, so a leaf of side ``s`` starts at a multiple of ``s``.

Nodes
-----
The search nodes are the *border cells* of the leaves (a "framed quadtree", Chen, Szczerba and
Uhran 1997): a leaf of side 1 is one node, a leaf of side ``s >= 2`` has ``4 s - 4``, numbered
consecutively from ``leaf_first[L]`` in this order: the bottom row west to east (``s``), the top
row west to east (``s``), the west column south to north without its corners (``s - 2``), the
east column likewise (``s - 2``). ``node_x``, ``node_y`` and ``node_leaf`` give each node's cell
and leaf. Interior cells of a leaf are no nodes: the search crosses a leaf in one edge between
two of its border cells.

Cell to node
------------
A border cell's node is found from its cell by a rank over a bitmap of the node cells in raster
order (bit ``f & 63`` of word ``f >> 6`` for the flat cell ``f = y nx + x``): the number of node
cells before it (counted per word, plus a popcount within the word) indexes ``rank2node``. This
costs 4 bytes per node and 2 bits per cell, against 4 bytes per cell for a full lookup array.

Set-up is resumable: :func:`build_band` decomposes one band of tile rows into preallocated
arrays (sized for the worst case and touched only as far as they are filled), so the adapter can
check its deadline between bands; :func:`build_rank` finishes the lookup once every band is in (``wc``: each word's bits beside
its count, one cache line per lookup).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["build_band", "build_rank", "locate", "nodes_per_leaf", "popcount64"]

_M1 = np.uint64(0x5555555555555555)
_M2 = np.uint64(0x3333333333333333)
_M4 = np.uint64(0x0F0F0F0F0F0F0F0F)
_H01 = np.uint64(0x0101010101010101)


@njit(cache=True, nogil=True, inline="always")
def popcount64(x):
    """Set bits of a uint64 (SWAR: no popcount intrinsic in numba)."""
    x = x - ((x >> np.uint64(1)) & _M1)
    x = (x & _M2) + ((x >> np.uint64(2)) & _M2)
    x = (x + (x >> np.uint64(4))) & _M4
    return np.int64((x * _H01) >> np.uint64(56))


@njit(cache=True, nogil=True, inline="always")
def nodes_per_leaf(s):
    """Border cells of a leaf of side ``s``: 1, or ``4 s - 4``."""
    return 1 if s == 1 else 4 * s - 4


@njit(cache=True, nogil=True)
def _emit(
    x0, y0, s, c, nx, leaf_x0, leaf_y0, leaf_s, leaf_c, node_x, node_y, node_leaf, words, counts
):
    """Append leaf ``(x0, y0, s)`` of cost ``c`` and its border nodes (module docstring)."""
    L = counts[0]
    leaf_x0[L] = x0
    leaf_y0[L] = y0
    leaf_s[L] = s
    leaf_c[L] = c
    k = counts[1]
    if s == 1:
        node_x[k] = x0
        node_y[k] = y0
        node_leaf[k] = L
        k += 1
    else:
        for i in range(s):  # bottom row
            node_x[k] = x0 + i
            node_y[k] = y0
            node_leaf[k] = L
            k += 1
        for i in range(s):  # top row
            node_x[k] = x0 + i
            node_y[k] = y0 + s - 1
            node_leaf[k] = L
            k += 1
        for j in range(1, s - 1):  # west column
            node_x[k] = x0
            node_y[k] = y0 + j
            node_leaf[k] = L
            k += 1
        for j in range(1, s - 1):  # east column
            node_x[k] = x0 + s - 1
            node_y[k] = y0 + j
            node_leaf[k] = L
            k += 1
    for i in range(counts[1], k):
        f = np.int64(node_y[i]) * nx + node_x[i]
        words[f >> 6] |= np.uint64(1) << np.uint64(f & 63)
    counts[0] = L + 1
    counts[1] = k


@njit(cache=True, nogil=True)
def build_band(
    cost,
    T,
    ty_from,
    ty_to,
    leaf_x0,
    leaf_y0,
    leaf_s,
    leaf_c,
    node_x,
    node_y,
    node_leaf,
    words,
    counts,
):
    """Decompose the tile rows ``ty_from <= ty < ty_to`` (tiles of ``T x T`` cells).

    Parameters
    ----------
    cost : float64 array, shape (ny, nx)
        Cost per metre; ``inf`` is lethal.
    T : int
        Tile side, a power of two: the largest leaf.
    ty_from, ty_to : int
        Band of tile rows (tile row ``ty`` covers cell rows ``ty T .. ty T + T - 1``).
    leaf_x0, leaf_y0, leaf_s : int32 arrays; leaf_c : float64 array
        Leaves (south-west cell, side, cost per metre), appended from ``counts[0]``.
    node_x, node_y, node_leaf : int32 arrays
        Border nodes, appended from ``counts[1]``.
    words : uint64 array, shape (ceil(nx ny / 64),)
        Node bitmap (module docstring); the new nodes' bits are set.
    counts : int64 array, shape (2,)
        ``[leaves, nodes]`` so far; updated.
    """
    ny, nx = cost.shape
    levels = 0
    while (1 << levels) < T:
        levels += 1
    offs = np.zeros(levels + 1, dtype=np.int64)
    total = 0
    for k in range(levels + 1):
        offs[k] = total
        side = T >> k
        total += side * side
    pyr = np.empty(total, dtype=np.float64)
    stack = np.empty((4 * levels + 4, 3), dtype=np.int64)
    ntx = (nx + T - 1) // T
    for ty in range(ty_from, ty_to):
        ty0 = ty * T
        for tx in range(ntx):
            tx0 = tx * T
            # Level 0: the cells (NaN off the map); level k: a block's common value, or NaN.
            for j in range(T):
                y = ty0 + j
                row = j * T
                for i in range(T):
                    x = tx0 + i
                    if y < ny and x < nx:
                        pyr[row + i] = cost[y, x]
                    else:
                        pyr[row + i] = np.nan
            for k in range(1, levels + 1):
                side = T >> k
                child = 2 * side
                o, oc = offs[k], offs[k - 1]
                for j in range(side):
                    for i in range(side):
                        a = pyr[oc + (2 * j) * child + 2 * i]
                        b = pyr[oc + (2 * j) * child + 2 * i + 1]
                        c = pyr[oc + (2 * j + 1) * child + 2 * i]
                        d = pyr[oc + (2 * j + 1) * child + 2 * i + 1]
                        # NaN compares unequal to everything, so a NaN child splits the block.
                        pyr[o + j * side + i] = a if (a == b and a == c and a == d) else np.nan
            # Leaves, top-down: a uniform finite block is a leaf, a lethal one is dropped.
            top = 0
            stack[0, 0] = levels
            stack[0, 1] = 0
            stack[0, 2] = 0
            top = 1
            while top > 0:
                top -= 1
                k = stack[top, 0]
                bx = stack[top, 1]
                by = stack[top, 2]
                v = pyr[offs[k] + by * (T >> k) + bx]
                if v == v:  # not NaN: uniform
                    if v < np.inf:
                        s = 1 << k
                        _emit(
                            tx0 + bx * s, ty0 + by * s, s, v, nx,
                            leaf_x0, leaf_y0, leaf_s, leaf_c, node_x, node_y, node_leaf,
                            words, counts,
                        )  # fmt: skip
                elif k > 0:
                    for q in range(3, -1, -1):  # south-west child first
                        stack[top, 0] = k - 1
                        stack[top, 1] = 2 * bx + (q & 1)
                        stack[top, 2] = 2 * by + (q >> 1)
                        top += 1


@njit(cache=True, nogil=True)
def build_rank(words, node_x, node_y, nx):
    """``(wc, rank2node)``: per bitmap word its bits and the node cells before it (an
    ``(nw, 2)`` uint64 array: one cache line per lookup), and the node by raster rank."""
    nw = words.shape[0]
    wc = np.empty((nw, 2), dtype=np.uint64)
    acc = 0
    for w in range(nw):
        wc[w, 0] = words[w]
        wc[w, 1] = np.uint64(acc)
        acc += popcount64(words[w])
    n = node_x.shape[0]
    rank2node = np.empty(n, dtype=np.int32)
    for i in range(n):
        f = np.int64(node_y[i]) * nx + node_x[i]
        w = f >> 6
        b = np.uint64(f & 63)
        below = words[w] & ((np.uint64(1) << b) - np.uint64(1))
        rank2node[np.int64(wc[w, 1]) + popcount64(below)] = i
    return wc, rank2node


@njit(cache=True, nogil=True, inline="always")
def _node_at(wc, rank2node, f):
    w = f >> 6
    b = np.uint64(f & 63)
    bits = wc[w, 0]
    q = np.int64(-1)
    if ((bits >> b) & np.uint64(1)) != np.uint64(0):
        below = bits & ((np.uint64(1) << b) - np.uint64(1))
        q = np.int64(rank2node[np.int64(wc[w, 1]) + popcount64(below)])
    return q


@njit(cache=True, nogil=True)
def locate(wc, rank2node, node_leaf, leaves, nx, x, y, T):
    """``(node, leaf)`` of cell ``(x, y)``: its node (-1 for a leaf's interior cell) and leaf
    (-1 for a lethal cell). ``leaves`` holds the search's leaf rows (:mod:`.adaptive`:
    south-west cell and side first).

    An interior cell's leaf is the aligned block of side ``s`` (``T, T / 2, ...``) whose
    south-west corner cell is a node of a leaf of that very block.
    """
    q = _node_at(wc, rank2node, np.int64(y) * nx + x)
    out_q = np.int64(-1)
    out_l = np.int64(-1)
    if q >= 0:
        out_q = q
        out_l = np.int64(node_leaf[q])
    s = T
    while out_l < 0 and s >= 2:
        bx = x - x % s
        by = y - y % s
        c = _node_at(wc, rank2node, np.int64(by) * nx + bx)
        if c >= 0:
            L = np.int64(node_leaf[c])
            if leaves[L, 2] == s and leaves[L, 0] == bx and leaves[L, 1] == by:
                out_l = L
        s //= 2
    return out_q, out_l
