"""Shared adapter steps: validate endpoints and snap them to cells, time a query."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import GoalBlocked, InvalidParameter, StartBlocked
from ..maps.grid import GridMap

__all__ = ["StampedWorkspace", "WorkspaceCache", "check_point", "run_chunked", "snap_endpoints"]

#: "No limit" for the expansion counters of the kernels (an int64 they never reach).
_UNLIMITED = 1 << 62


def check_point(value: Any, what: str) -> tuple[float, float]:
    """``value`` as a finite ``(x, y)`` pair of floats, or :class:`InvalidParameter`."""
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{what}: must be a pair (x, y) in metres, got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InvalidParameter(f"{what}: must be finite, got {value!r}")
    return x, y


def snap_endpoints(grid: GridMap, start: Any, goal: Any) -> tuple[int, int, int, int]:
    """Cells ``(sx, sy, gx, gy)`` of start and goal; raises if off the map or lethal."""
    s = check_point(start, "start")
    g = check_point(goal, "goal")
    sx, sy = grid.world_to_cell(*s, what="start")
    gx, gy = grid.world_to_cell(*g, what="goal")
    if grid.lethal[sy, sx]:
        raise StartBlocked(f"start: ({s[0]:g}, {s[1]:g}) m lies in lethal cell (ix={sx}, iy={sy})")
    if grid.lethal[gy, gx]:
        raise GoalBlocked(f"goal: ({g[0]:g}, {g[1]:g}) m lies in lethal cell (ix={gx}, iy={gy})")
    return sx, sy, gx, gy


def run_chunked(
    step: Callable[[int], bool],
    expansions: Callable[[], int],
    max_expansions: int | None,
    max_time_s: float | None,
    t0: float,
    *,
    min_chunk: int = 1024,
) -> str | None:
    """Drive a resumable search kernel until it ends or a limit is hit.

    The kernels of ``_core`` stop after a given number of expansions and can be resumed, so that
    the adapter can honour ``max_time_s`` (numba cannot read the clock cheaply) and grow buffers
    between chunks. ``step(todo)`` runs the kernel for at most ``todo`` expansions and returns
    True when it stopped only because it used them up; ``expansions()`` is the running total.

    Returns
    -------
    str or None
        ``"max_expansions"`` or ``"max_time_s"`` when that limit stopped the search, else None.
    """
    max_exp = max_expansions if max_expansions is not None else _UNLIMITED
    deadline = None if max_time_s is None else t0 + max_time_s
    chunk = 4096
    while True:
        todo = max_exp - expansions()
        if deadline is not None:
            todo = min(todo, chunk)
        tk = time.perf_counter()
        if not step(todo):
            return None
        if expansions() >= max_exp:
            return "max_expansions"
        now = time.perf_counter()
        if deadline is not None:
            if now >= deadline:
                return "max_time_s"
            # Aim the next chunk at about half the remaining time at the measured rate.
            rate = chunk / max(now - tk, 1e-6)
            chunk = int(min(max(rate * (deadline - now) * 0.5, min_chunk), 1 << 20))


class WorkspaceCache:
    """Per-map search buffers kept between queries, most recently used first.

    An adapter's workspace holds padded arrays and stamp buffers for one map so that a new query
    costs O(1) set-up. Entries are keyed by the map's identity (a :class:`GridMap` is immutable)
    plus any extra key (e.g. the number of heading bins); the ``size`` most recent are kept.
    Workspaces are not shared safely between threads planning on the same map at once.
    """

    def __init__(self, factory: Callable[..., Any], size: int = 2) -> None:
        self._factory = factory
        self._size = size
        self._items: list[tuple[GridMap, tuple[Any, ...], Any]] = []

    def get(self, grid: GridMap, *key: Any) -> Any:
        """The workspace of ``(grid, *key)``, built by ``factory(grid, *key)`` if missing."""
        for i, (g, k, ws) in enumerate(self._items):
            if g is grid and k == key:
                if i:
                    self._items.insert(0, self._items.pop(i))
                return ws
        ws = self._factory(grid, *key)
        self._items.insert(0, (grid, key, ws))
        del self._items[self._size :]
        return ws


class StampedWorkspace:
    """Base of the adapters' workspaces: per-query tags in a ``uint32`` ``stamp`` array.

    A cell (or node, or bucket) is open in the current query when ``stamp == tag`` and closed
    when ``stamp == tag + 1``; anything else is stale, so a new query costs O(1) set-up instead of
    clearing every array. Subclasses set ``stamp`` and ``tag = 0`` in ``__init__``.
    """

    __slots__ = ()
    stamp: np.ndarray
    tag: int

    def next_tag(self) -> int:
        """Open tag of a new query (closed is tag + 1); stamps are cleared on wrap-around."""
        self.tag += 2
        if self.tag >= 2**32 - 2:
            self.stamp.fill(0)
            self.tag = 2
        return self.tag
