"""A radix heap on int64 keys (Ahuja, Mehlhorn, Orlin and Tarjan 1990), for monotone searches.

A priority queue for searches whose popped keys never decrease (Dijkstra, and A* with a
consistent heuristic): a push is O(1) and a pop amortised O(1), against O(log n) for the d-ary
heap of :mod:`.heap`. Used by JPS+ (:mod:`.jps_plus`) and the landmark fields
(:mod:`.landmarks`).

Layout
------
The queue is five flat arrays, from :func:`queue_new`:

* an entry pool ``rk`` (int64 key), ``rg`` (float64 payload, e.g. the node's ``g``), ``ri``
  (int32 item) and ``rn`` (int32 link to the next entry of the same list);
* ``heads`` (int32, ``FREE_LIST + 1`` entries): ``heads[0..64]`` are the 65 buckets and
  ``heads[FREE_LIST]`` the free list of the pool (-1 = empty).

Bucket ``b > 0`` holds the entries whose key first differs from ``last`` (the last extracted
key) in bit ``b - 1``; bucket 0 holds the keys equal to (or, up to rounding, below) ``last`` and
pops last-in first-out. The caller keeps the entry count, the pool's bump pointer ``top`` and
``last`` (in the kernel's ``state``: ``ST_RQ_TOP``, ``ST_RQ_LAST`` of :mod:`.protocol`).

Keys are ``int64(value * KEY_SCALE)``. To pop: when ``heads[0] < 0``, ``last =
rq_refill(rk, rn, heads)``; then take ``e = heads[0]``, unlink it (``heads[0] = rn[e]``) and put
it on the free list (``rn[e] = heads[FREE_LIST]; heads[FREE_LIST] = e``). When the pool may
overflow, :func:`rq_grow` copies it into one twice as large (outside the search loop).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "FREE_LIST",
    "KEY_SCALE",
    "bit_length",
    "queue_new",
    "rq_grow",
    "rq_push",
    "rq_refill",
]

#: Keys are ``int64(value * KEY_SCALE)``: exact order down to 2**-32, no overflow below
#: value = 2**31.
KEY_SCALE = 4294967296.0
#: ``heads[0..64]`` are the radix buckets, ``heads[FREE_LIST]`` the free list of the entry pool.
FREE_LIST = 65


def queue_new(capacity: int) -> tuple[np.ndarray, ...]:
    """Empty radix-queue arrays ``(keys int64, g float64, items int32, next int32, heads int32)``.

    ``heads`` holds the 65 bucket lists and the free list of the entry pool (-1 = empty). JPS+
    packs ``cell << 4 | travel direction`` into ``items``.
    """
    capacity = max(int(capacity), 16)
    return (
        np.empty(capacity, dtype=np.int64),
        np.empty(capacity, dtype=np.float64),
        np.empty(capacity, dtype=np.int32),
        np.empty(capacity, dtype=np.int32),
        np.full(FREE_LIST + 1, -1, dtype=np.int32),
    )


@njit(cache=True, nogil=True, inline="always")
def bit_length(x):
    """Number of significant bits of ``x > 0`` (binary search; numba has no portable clz)."""
    n = 0
    if x >> 32:
        x >>= 32
        n += 32
    if x >> 16:
        x >>= 16
        n += 16
    if x >> 8:
        x >>= 8
        n += 8
    if x >> 4:
        x >>= 4
        n += 4
    if x >> 2:
        x >>= 2
        n += 2
    if x >> 1:
        x >>= 1
        n += 1
    return n + x


@njit(cache=True, nogil=True, inline="always")
def rq_push(rk, rg, ri, rn, heads, top, last, key, gq, item):
    """Insert an entry into the radix queue; returns the new bump pointer ``top``."""
    e = heads[FREE_LIST]
    if e >= 0:
        heads[FREE_LIST] = rn[e]
    else:
        e = top
        top += 1
    rk[e] = key
    rg[e] = gq
    ri[e] = item
    # Keys at or below the last extracted key are (up to rounding) equal to it: bucket 0, LIFO.
    b = 0 if key <= last else bit_length(key ^ last)
    rn[e] = heads[b]
    heads[b] = e
    return top


@njit(cache=True, nogil=True)
def rq_refill(rk, rn, heads):
    """Bucket 0 is empty: move the smallest key of the first non-empty bucket up (returns it).

    The caller guarantees the queue is not empty. Every entry of bucket ``b`` shares the bits of
    ``last`` above bit ``b - 1``, so once ``last`` becomes their minimum each lands in a lower
    bucket: an entry moves at most 64 times in all (Ahuja, Mehlhorn, Orlin and Tarjan 1990).
    """
    b = 1
    while heads[b] < 0:
        b += 1
    e = heads[b]
    m = rk[e]
    while e >= 0:
        if rk[e] < m:
            m = rk[e]
        e = rn[e]
    e = heads[b]
    heads[b] = -1
    while e >= 0:
        nx = rn[e]
        x = rk[e] ^ m
        bb = 0 if x == 0 else bit_length(x)
        rn[e] = heads[bb]
        heads[bb] = e
        e = nx
    return m


@njit(cache=True, nogil=True)
def rq_grow(rk, rg, ri, rn, top):
    """Copies of the queue's entry pool with twice the capacity (the first ``top`` entries kept)."""
    cap = 2 * rk.shape[0]
    nk = np.empty(cap, dtype=np.int64)
    ng = np.empty(cap, dtype=np.float64)
    ni = np.empty(cap, dtype=np.int32)
    nn = np.empty(cap, dtype=np.int32)
    nk[:top] = rk[:top]
    ng[:top] = rg[:top]
    ni[:top] = ri[:top]
    nn[:top] = rn[:top]
    return nk, ng, ni, nn
