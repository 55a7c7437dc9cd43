"""What every adapter shares: the :class:`Adapter` protocol, the :class:`Query` that times a query
and builds its :class:`PlanResult`, endpoint checks, the chunked kernel driver and per-map buffers.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypeVar

import numpy as np

from ..errors import GoalBlocked, InvalidParameter, StartBlocked
from ..maps.endpoints import blocked_message
from ..maps.grid import GridMap
from ..path.path import Path
from ..types import PointLike
from .result import PlanResult, Status

if TYPE_CHECKING:
    from ..motion.vehicle import Vehicle
    from .terrain_field import TerrainField

__all__ = [
    "Adapter",
    "Query",
    "StampedWorkspace",
    "WorkspaceCache",
    "check_point",
    "clamp_expansions",
    "run_chunked",
    "snap_endpoints",
]

#: "No limit" for the expansion counters of the kernels (an int64 they never reach).
_UNLIMITED = 1 << 62


class Adapter(Protocol):
    """What every method's adapter is: ``tp.plan`` calls it after validating its arguments.

    ``plan`` has already checked ``grid`` (a :class:`GridMap`), built ``options`` (an instance of
    the method's options class), and turned ``heading`` / ``goal_heading`` into finite floats (or
    ``None``); an adapter does not check them again. ``plan`` passes ``terrain`` (a
    :class:`~terrapath.search.terrain_field.TerrainField`) only to methods whose registry record
    says ``terrain=True``, and only when the query needs one (an elevation layer, or the time
    objective). It checks its own endpoints (each method
    places them differently: snapped to a cell, on the corner lattice, or as a pose) and returns a
    :class:`PlanResult` built through a :class:`Query`. Adapters called directly (not through
    ``plan``) accept ``options=None`` for the defaults.
    """

    def __call__(
        self,
        grid: GridMap,
        start: PointLike,
        goal: PointLike,
        options: Any = None,
        *,
        heading: float = 0.0,
        goal_heading: float | None = None,
        vehicle: Vehicle | None = None,
        terrain: TerrainField | None = None,
    ) -> PlanResult: ...


OptionsT = TypeVar("OptionsT")


@dataclass
class Query(Generic[OptionsT]):
    """One planning query: its method, map, options, clock and the results it can end in.

    Every adapter begins with :meth:`begin` (the options default and type check, the clock) and
    ends with one of :meth:`no_path`, :meth:`found` (a path: ``EXACT``, ``APPROXIMATE`` or a
    ``TIMEOUT`` with a partial path) or :meth:`timeout` (a limit hit before any path), so that the
    fields of :class:`PlanResult` are filled in one place. ``stats`` collects the method's extras
    as the query runs.

    >>> import numpy as np
    >>> from terrapath.maps.grid import GridMap
    >>> q = Query.begin("astar", GridMap(np.ones((2, 2))), None, dict)
    >>> r = q.no_path(0, reason="walled in")
    >>> r.status.value, r.cost, r.stats["reason"]
    ('no_path', inf, 'walled in')
    """

    method: str
    grid: GridMap
    options: OptionsT
    t0: float
    stats: dict[str, Any] = field(default_factory=dict)
    #: ``(start, goal, goal tolerance m)`` once :meth:`expect_endpoints` is called.
    endpoints: tuple[tuple[float, float], tuple[float, float], float] | None = None

    @classmethod
    def begin(
        cls, method: str, grid: GridMap, options: OptionsT | None, options_cls: type[OptionsT]
    ) -> Query[OptionsT]:
        """Start the clock; ``options`` defaults to ``options_cls()`` and must be one."""
        t0 = time.perf_counter()
        opts = options if options is not None else options_cls()
        if not isinstance(opts, options_cls):
            raise InvalidParameter(
                f"options: must be a {options_cls.__name__}, got {type(opts).__name__}"
            )
        return cls(method, grid, opts, t0)

    def elapsed_s(self) -> float:
        """Seconds since :meth:`begin`."""
        return time.perf_counter() - self.t0

    def no_path(self, expansions: int, **stats: Any) -> PlanResult:
        """``NO_PATH``: the search proved the goal unreachable."""
        return self._empty(Status.NO_PATH, expansions, stats)

    def timeout(self, expansions: int, limit: str | None, **stats: Any) -> PlanResult:
        """``TIMEOUT`` with no path at all (``limit`` names the limit that stopped the search)."""
        return self._empty(Status.TIMEOUT, expansions, {"limit": limit, **stats})

    def expect_endpoints(
        self, start: tuple[float, float], goal: tuple[float, float], goal_tolerance_m: float
    ) -> None:
        """Declare the query's start and goal (world metres) and the method's documented goal
        tolerance: :meth:`found` then checks every ``EXACT`` / ``APPROXIMATE`` path against them.
        """
        self.endpoints = (
            (float(start[0]), float(start[1])),
            (float(goal[0]), float(goal[1])),
            float(goal_tolerance_m),
        )

    def found(
        self,
        status: Status,
        path: Path,
        cost: float,
        expansions: int,
        *,
        length: float | None = None,
        **stats: Any,
    ) -> PlanResult:
        """A path: ``cost`` is its exact line integral; ``length`` defaults to ``path.length``.

        The rule of every status but ``NO_PATH`` / ``TIMEOUT``: the path starts at the start and
        ends at the goal within the method's tolerance (:meth:`expect_endpoints`). A result that
        breaks it is a bug, raised here rather than returned as a success.
        """
        if self.endpoints is not None and status in (Status.EXACT, Status.APPROXIMATE):
            _check_endpoints(self.method, status, path, *self.endpoints)
        self.stats.update(stats)
        return PlanResult(
            status,
            path,
            float(cost),
            path.length if length is None else float(length),
            int(expansions),
            self.elapsed_s(),
            self.method,
            self.stats,
        )

    def _empty(self, status: Status, expansions: int, stats: dict[str, Any]) -> PlanResult:
        self.stats.update(stats)
        return PlanResult(
            status,
            None,
            math.inf,
            math.inf,
            int(expansions),
            self.elapsed_s(),
            self.method,
            self.stats,
        )


def _check_endpoints(
    method: str,
    status: Status,
    path: Path,
    start: tuple[float, float],
    goal: tuple[float, float],
    tol_m: float,
) -> None:
    """Raise when a path reported as reaching the goal does not start at the start or does not
    end within ``tol_m`` of the goal (a slack of 1e-6 m, more far from the origin, for rounding).
    """
    xy = np.asarray(path.xy, dtype=np.float64)
    slack = 1e-6 + 1e-12 * max(abs(start[0]), abs(start[1]), abs(goal[0]), abs(goal[1]))
    d0 = math.hypot(xy[0, 0] - start[0], xy[0, 1] - start[1]) if len(xy) else math.inf
    d1 = math.hypot(xy[-1, 0] - goal[0], xy[-1, 1] - goal[1]) if len(xy) else math.inf
    if d0 <= slack and d1 <= tol_m + slack:
        return
    raise RuntimeError(
        f"{method}: a {status.value} path must start at the start and end within {tol_m:.6g} m "
        f"of the goal; it starts {d0:.6g} m from the start and ends {d1:.6g} m from the goal "
        "(this is a bug in terrapath)"
    )


def check_reaches(res: PlanResult, grid: GridMap, start: PointLike, goal: PointLike) -> None:
    """The rule of every status but ``NO_PATH`` / ``TIMEOUT``, checked by :func:`terrapath.plan`
    for every method: the path starts at the start and ends at the goal.

    An end may instead be the centre of its point's cell (grid A* and the adaptive planner snap
    the endpoints to their cells), and the goal end may lie within ``stats["goal_tolerance_m"]``
    where the method reports one (the car-like methods). A result that breaks the rule is a bug,
    raised (``RuntimeError``) rather than returned as a success.
    """
    if res.status not in (Status.EXACT, Status.APPROXIMATE) or res.path is None:
        return
    xy = np.asarray(res.path.xy, dtype=np.float64)
    s, g = check_point(start, "start"), check_point(goal, "goal")
    slack = 1e-6 + 1e-12 * max(abs(s[0]), abs(s[1]), abs(g[0]), abs(g[1]))

    def off(end: np.ndarray, p: tuple[float, float]) -> float:
        centre = grid.cell_center(*grid.world_to_cell(p[0], p[1]))
        return min(
            math.hypot(end[0] - p[0], end[1] - p[1]),
            math.hypot(end[0] - centre[0], end[1] - centre[1]),
        )

    d0 = off(xy[0], s) if len(xy) else math.inf
    d1 = off(xy[-1], g) if len(xy) else math.inf
    tol = float(res.stats.get("goal_tolerance_m", 0.0) or 0.0)
    if d0 <= slack and d1 <= tol + slack:
        return
    raise RuntimeError(
        f"{res.method}: a {res.status.value} path must start at the start and end within "
        f"{tol:.6g} m of the goal (or at their cells' centres); it starts {d0:.6g} m from the "
        f"start and ends {d1:.6g} m from the goal (this is a bug in terrapath)"
    )


def check_point(value: Any, what: str) -> tuple[float, float]:
    """``value`` as a finite ``(x, y)`` pair of floats, or :class:`InvalidParameter`."""
    from ..errors import format_value  # one line, plain numbers: never numpy's array(...)

    try:
        if isinstance(value, (str, bytes)):
            raise TypeError("a string is not a point")
        items = tuple(value)
        if any(isinstance(v, (str, bytes)) for v in items):
            raise TypeError("a string is not a coordinate")  # float("1") would accept it
        x, y = (float(v) for v in items)
    except (TypeError, ValueError):
        raise InvalidParameter(
            f"{what}: must be a pair (x, y) in metres, got {format_value(value)}"
        ) from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InvalidParameter(f"{what}: must be finite, got {format_value(value)}")
    return x, y


def snap_endpoints(grid: GridMap, start: PointLike, goal: PointLike) -> tuple[int, int, int, int]:
    """Cells ``(sx, sy, gx, gy)`` of start and goal; raises if off the map or lethal."""
    s = check_point(start, "start")
    g = check_point(goal, "goal")
    sx, sy = grid.world_to_cell(*s, what="start")
    gx, gy = grid.world_to_cell(*g, what="goal")
    if grid.lethal[sy, sx]:
        raise StartBlocked(blocked_message(grid, s, "start", cell=(sx, sy)))
    if grid.lethal[gy, gx]:
        raise GoalBlocked(blocked_message(grid, g, "goal", cell=(gx, gy)))
    return sx, sy, gx, gy


def clamp_expansions(max_expansions: int | None) -> int:
    """``max_expansions`` as the int64 budget the kernels count against (``None``: unlimited).

    The one place a user's expansion limit meets the kernels' int64 counters: any larger value
    (``2**70``) means the same as no limit, so it is clamped instead of overflowing.

    >>> clamp_expansions(None) == clamp_expansions(2**70) == 1 << 62
    True
    """
    if max_expansions is None:
        return _UNLIMITED
    return min(int(max_expansions), _UNLIMITED)


#: The chunk schedule's reference budget: a budget this long or longer starts with the full
#: ``first_chunk``; a shorter one with a proportionally smaller first chunk (at least
#: ``min_chunk``), so that no first chunk runs for a large share of a short budget.
_FULL_FIRST_CHUNK_S = 0.25


def run_chunked(
    step: Callable[[int], bool],
    expansions: Callable[[], int],
    max_expansions: int | None,
    max_time_s: float | None,
    t0: float,
    *,
    min_chunk: int = 64,
    first_chunk: int = 4096,
    max_chunk: int = 1 << 20,
    time_share: float = 0.5,
    max_growth: float | None = 8.0,
) -> str | None:
    """Drive a resumable search kernel until it ends or a limit is hit.

    The kernels of ``_core`` stop after a given number of expansions and can be resumed, so that
    the adapter can honour ``max_time_s`` (numba cannot read the clock cheaply) and grow buffers
    between chunks. ``step(todo)`` runs the kernel for at most ``todo`` expansions and returns
    True when it stopped only because it used them up; ``expansions()`` is the running total.

    ``t0`` is the query's start (:meth:`Query.begin`): its set-up counts inside ``max_time_s``.
    A budget that set-up has already used up still runs one expansion (so the kernel's state
    is a valid stopped search) and returns ``"max_time_s"``. ``max_expansions`` is clamped to
    the kernels' int64 range (:func:`clamp_expansions`).

    Parameters
    ----------
    min_chunk, first_chunk, max_chunk, time_share, max_growth
        The chunk schedule, used only with ``max_time_s``: the first chunk is ``first_chunk``
        expansions, scaled down for a budget shorter than 0.25 s (at least ``min_chunk``);
        each next one aims at ``time_share`` of the remaining time at the rate just measured,
        clipped to ``[min_chunk, max_chunk]`` and (unless ``None``) to ``max_growth`` times the
        previous chunk. Without ``max_time_s`` one call runs up to ``max_expansions``.

    Returns
    -------
    str or None
        ``"max_expansions"`` or ``"max_time_s"`` when that limit stopped the search, else None.
    """
    max_exp = clamp_expansions(max_expansions)
    deadline = None if max_time_s is None else t0 + max_time_s
    chunk = first_chunk
    if deadline is not None:
        left = deadline - time.perf_counter()
        if left <= 0.0:
            chunk = 1
        elif left < _FULL_FIRST_CHUNK_S:
            chunk = max(min(min_chunk, first_chunk), int(first_chunk * left / _FULL_FIRST_CHUNK_S))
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
            # Aim the next chunk at a share of the remaining time at the measured rate.
            rate = todo / max(now - tk, 1e-6)
            nxt = min(max(rate * (deadline - now) * time_share, min_chunk), max_chunk)
            if max_growth is not None:
                nxt = min(nxt, max(max_growth * todo, min_chunk))
            chunk = max(int(nxt), 1)


class WorkspaceCache:
    """Per-map data kept between queries, most recently used first; safe to use from threads.

    An adapter's workspace holds padded arrays and stamp buffers for one map so that a new query
    costs O(1) set-up. Entries are keyed by the map's identity (a :class:`GridMap` is immutable)
    plus any extra key (e.g. the number of heading bins); the ``size`` most recent are kept.

    Thread rule (``docs/architecture.md``, "Threads"): an entry that a search *writes* (stamps,
    parents, queues, a lazily extended backward search) is made with ``per_thread=True``, so
    each thread has its own entries and two threads planning on one map never share search
    state. An entry that is only *read* once built (a heuristic field, a jump table) is shared
    by every thread; it must be complete and read-only before it is stored. The list itself is
    guarded by a lock, which costs well under a microsecond when uncontended; a factory runs
    outside the lock, so two threads may both build a missing shared entry (the second one
    stored wins; both are equal).
    """

    def __init__(self, factory: Callable[..., Any], size: int = 2, *, per_thread: bool = False):
        self._factory = factory
        self._size = size
        self._per_thread = per_thread
        self._lock = threading.Lock()
        self._shared: list[tuple[GridMap, tuple[Any, ...], Any]] = []
        self._local = threading.local()

    def _items(self) -> list[tuple[GridMap, tuple[Any, ...], Any]]:
        if not self._per_thread:
            return self._shared
        items: list[tuple[GridMap, tuple[Any, ...], Any]] | None = getattr(
            self._local, "items", None
        )
        if items is None:
            items = self._local.items = []
        return items

    def get(self, grid: GridMap, *key: Any) -> Any:
        """The workspace of ``(grid, *key)``, built by ``factory(grid, *key)`` if missing."""
        items = self._items()
        with self._lock:
            for i, (g, k, ws) in enumerate(items):
                if g is grid and k == key:
                    if i:
                        items.insert(0, items.pop(i))
                    return ws
        ws = self._factory(grid, *key)
        self._store(items, grid, key, ws)
        return ws

    def put(self, grid: GridMap, key: tuple[Any, ...], value: Any) -> None:
        """Hand the cache the entry of ``(grid, *key)`` computed elsewhere (most recent first).

        The drive's ``incremental`` re-planner keeps a method's heuristic field repaired and puts
        it here for the map the method is about to plan on.
        """
        self._store(self._items(), grid, key, value)

    def _store(self, items: list[Any], grid: GridMap, key: tuple[Any, ...], value: Any) -> None:
        with self._lock:
            items[:] = [(g, k, v) for g, k, v in items if not (g is grid and k == key)]
            items.insert(0, (grid, key, value))
            del items[self._size :]

    def clear(self) -> None:
        """Drop every entry of this thread, and the shared ones (e.g. to time a query's set-up)."""
        with self._lock:
            self._items().clear()


class StampedWorkspace:
    """Base of the adapters' workspaces: per-query tags in a ``uint32`` ``stamp`` array.

    A cell (or node, or bucket) is open in the current query when ``stamp == tag`` and closed
    when ``stamp == tag + 1``; anything else is stale, so a new query costs O(1) set-up instead of
    clearing every array. Subclasses set ``stamp`` and ``tag = 0`` in ``__init__``.
    """

    __slots__ = ("stamp", "tag")
    stamp: np.ndarray
    tag: int

    def next_tag(self) -> int:
        """Open tag of a new query (closed is tag + 1); stamps are cleared on wrap-around."""
        self.tag += 2
        if self.tag >= 2**32 - 2:
            self.stamp.fill(0)
            self.tag = 2
        return self.tag
