"""The kernel protocol: status codes, the layout of the search state and shared constants.

Every resumable search kernel of :mod:`terrapath._core` follows one protocol, and its adapter in
:mod:`terrapath.search` drives it the same way. This module holds the names of that protocol as
plain module-level integers and floats, so a numba kernel reads them as compile-time globals
(``from .protocol import ST_STATUS``) and an adapter reads the same names. It imports nothing
from the package (numpy only) and has no numba functions.

Seeding
-------
The adapter allocates every array the kernel works in (per-node values, stamps, the open list)
and reuses them between queries (stamp generations mark what belongs to the current query). It
then *seeds* a query: it puts the start (or, for the backward searches, the goal) in the open
list and builds the int64 ``state`` array with :func:`new_state`: ``heap size`` entries in the
open list, no expansions, the start as ``node`` and status RUNNING, followed by the kernel's own
slots; and a float64 ``fstate`` array (below). JPS+ seeds itself (``jps_plus_start``).

Chunks and resuming
-------------------
A kernel call ``kernel(..., state, fstate, todo)`` runs at most ``todo`` expansions, counted
from ``state[ST_EXPANSIONS]``, and returns with everything it needs to go on in the arrays
passed in: ``state``, ``fstate``, the per-node arrays and the open list. Calling it again with
the same arrays resumes exactly where it stopped. The adapter calls it in chunks
(:func:`terrapath.search._common.run_chunked`) and checks the wall-clock deadline and the
expansion budget between chunks, since numba cannot read the clock cheaply. The open-list
arrays are returned by the kernel: when the heap (or queue) is nearly full, the inner loop stops
with the internal status GROW, its driver grows the arrays outside the loop (which keeps array
re-binding out of the hot loop) and resumes, and the caller must keep the arrays it gets back.

State slots
-----------
``state`` (int64), the slots every resumable kernel shares:

==================  ==========================================================================
``ST_HEAP_SIZE``    entries in the open list (heap or radix queue), stale entries included
``ST_EXPANSIONS``   expansions so far in this query (over all chunks)
``ST_NODE``         the best node: the expanded node nearest the goal by the heuristic, and the
                    goal once FOUND (A*, JPS, JPS+, Theta*, steering lattice, Hybrid A*); the
                    backward searches (D* Lite, Field D*) leave it at -1
``ST_STATUS``       one of the status codes below
==================  ==========================================================================

Per-kernel slots follow from index ``N_STATE`` on:

* JPS+ and the landmark fields (radix queue): ``ST_RQ_TOP`` (bump pointer of the entry pool),
  ``ST_RQ_LAST`` (last extracted key); ``N_STATE_RQ`` slots in all.
* Theta*: ``ST_WALKS`` (segment walks), ``ST_REQUEUED`` (Lazy Theta* re-queued nodes);
  ``N_STATE_THETA``.
* Steering lattice: ``ST_GOAL_PARENT`` (bucket the goal node was reached from, -1 before),
  ``ST_GOAL_DIR`` (direction of that last step, -1 before); ``N_STATE_LATTICE``.
* Field D* (one-shot): ``ST_REOPENED`` (re-expansions); ``N_STATE_FIELD``.
* Hybrid A*: ``S_*`` in :mod:`terrapath._core.hybrid_astar` (node count, hash entries, shot
  counters...), from ``N_STATE`` on.

``fstate`` (float64): ``FS_BEST_H`` is the heuristic of the best node (A*, JPS, JPS+, Theta*,
steering lattice, Hybrid A*); for the Field D* searches ``FS_G_START`` (the same slot 0) is the
start's cost-to-goal; the steering lattice adds ``FS_GOAL_G`` (g of the goal node).

Status codes
------------
``state[ST_STATUS]`` after a call:

* ``RUNNING``: set while the loop runs; a kernel never returns with it.
* ``FOUND``: the goal was reached (forward searches: ``ST_NODE`` is the goal; backward searches:
  the start's cost is final).
* ``EXHAUSTED``: the open list ran empty without reaching the goal: there is no path.
* ``LIMIT``: ``todo`` expansions were done; call again to resume.
* ``GROW``: internal, between a search loop and its driver (the open list needs room); an
  adapter never sees it, except from Hybrid A*, whose adapter grows the node arrays, hash and
  heap itself and calls again.

Changing a value here changes compiled kernels in other modules: numba's on-disk cache keys a
kernel on its own source file, so clear ``src/terrapath/_core/__pycache__`` after such a change.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "EXHAUSTED",
    "FOUND",
    "FS_BEST_H",
    "FS_GOAL_G",
    "FS_G_START",
    "GROW",
    "LIMIT",
    "N_FSTATE",
    "N_FSTATE_LATTICE",
    "N_STATE",
    "N_STATE_FIELD",
    "N_STATE_LATTICE",
    "N_STATE_RQ",
    "N_STATE_THETA",
    "OCT",
    "RUNNING",
    "SQRT2",
    "ST_EXPANSIONS",
    "ST_GOAL_DIR",
    "ST_GOAL_PARENT",
    "ST_HEAP_SIZE",
    "ST_NODE",
    "ST_REOPENED",
    "ST_REQUEUED",
    "ST_RQ_LAST",
    "ST_RQ_TOP",
    "ST_STATUS",
    "ST_WALKS",
    "new_state",
]

# ---------------------------------------------------------------------------- status codes
#: ``state[ST_STATUS]`` values (module docstring)
RUNNING = 0
FOUND = 1
EXHAUSTED = 2
LIMIT = 3
GROW = 4

# ---------------------------------------------------------------------------- state slots
#: shared slots of the int64 ``state`` array
ST_HEAP_SIZE = 0
ST_EXPANSIONS = 1
ST_NODE = 2
ST_STATUS = 3
#: length of a state with the shared slots only (A*, JPS, D* Lite, incremental Field D*)
N_STATE = 4

#: radix-queue kernels (JPS+, landmark fields)
ST_RQ_TOP = N_STATE
ST_RQ_LAST = N_STATE + 1
N_STATE_RQ = N_STATE + 2

#: Theta* / Lazy Theta*
ST_WALKS = N_STATE
ST_REQUEUED = N_STATE + 1
N_STATE_THETA = N_STATE + 2

#: steering lattice
ST_GOAL_PARENT = N_STATE
ST_GOAL_DIR = N_STATE + 1
N_STATE_LATTICE = N_STATE + 2

#: one-shot Field D*
ST_REOPENED = N_STATE
N_STATE_FIELD = N_STATE + 1

#: slots of the float64 ``fstate`` array
FS_BEST_H = 0
FS_G_START = 0
FS_GOAL_G = 1
N_FSTATE = 1
N_FSTATE_LATTICE = 2

# ---------------------------------------------------------------------------- constants
SQRT2 = 1.4142135623730951
#: ``sqrt(2) - 1``: the octile distance is ``max(ax, ay) + OCT * min(ax, ay)``
OCT = SQRT2 - 1.0


def new_state(heap_size: int, node: int = -1, *extra: int) -> np.ndarray:
    """A seeded ``state`` array: ``[heap_size, 0 expansions, node, RUNNING, *extra]``.

    Parameters
    ----------
    heap_size : int
        Entries the adapter put in the open list.
    node : int
        The start node (the first best node), or -1 where the kernel has no best node.
    *extra : int
        Initial values of the kernel's own slots, in order from ``N_STATE``.

    Returns
    -------
    int64 array, shape (N_STATE + len(extra),)

    Examples
    --------
    >>> new_state(1, 7).tolist()
    [1, 0, 7, 0]
    >>> s = new_state(1, 5, -1, -1)
    >>> int(s[ST_STATUS]) == RUNNING, int(s[ST_GOAL_DIR])
    (True, -1)
    """
    return np.array([heap_size, 0, node, RUNNING, *extra], dtype=np.int64)
