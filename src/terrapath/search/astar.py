"""8-connected grid A* (Hart, Nilsson and Raphael 1968), with jump point search on uniform maps.

The adapter between the public API and the numba kernels of :mod:`terrapath._core`: it validates
the options, snaps start and goal to their cells, keeps per-map buffers between queries, runs the
kernel in chunks so that ``max_time_s`` can be honoured, and builds the :class:`PlanResult`.

Graph and costs are those of docs/conventions.md, Cost: cell centres, 8 moves, a diagonal only when
both orthogonal neighbours are free (the Moving AI rule), edge cost = step length x mean of the
two cell costs, which is exactly ``path_cost`` (the line integral) of the segment. The heuristic is
the octile distance x the map's minimum cost, x ``heuristic_weight``: with weight 1 the path is
optimal (``Status.EXACT``); with ``w > 1`` it costs at most ``w`` x the optimum
(``Status.APPROXIMATE``). When every free cell has the same cost the search uses jump point search
(Harabor and Grastien 2011, no-corner-cutting variant), which returns the same optimal cost while
expanding far fewer nodes. A uniform map that serves many exact queries moves on to JPS+
(precomputed jump distances, :mod:`terrapath._core.jps_plus`) and then to JPS+ with a landmark
heuristic (:mod:`terrapath._core.landmarks`), each once the time spent searching the map exceeds
its estimated build cost; :func:`prepare_jps` builds both up front. A map with several cell
costs likewise moves on, once its exact queries have spent the estimated build cost, to a
landmark heuristic over its weighted graph (ALT, :class:`_WeightedLandmarks`), which the octile
bound x min cost is far from on varied terrain. Every variant is exact.

Threads may plan on one map at once (docs/architecture.md, "Threads"): the search buffers are
per thread (:class:`_Workspace`), the map's read-only data and its JPS+ data are shared
(:class:`_MapData`, :class:`_JpsPlus`) and built once.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .._core.astar import (
    astar_search,
    build_move_mask,
    extract_path,
    uniform_cost,
)
from .._core.astar_terrain import astar_search_terrain
from .._core.heap import heap_new
from .._core.jps import extract_jps_path, jps_search
from .._core.jps_plus import (
    MAX_CELLS,
    build_jump_table,
    jps_plus_search,
    jps_plus_start,
    nodes_new,
)
from .._core.landmarks import build_landmarks, build_weighted_landmarks
from .._core.protocol import (
    EXHAUSTED,
    FOUND,
    LIMIT,
    N_FSTATE,
    N_STATE_RQ,
    ST_EXPANSIONS,
    ST_NODE,
    ST_STATUS,
    new_state,
)
from .._core.radix_queue import queue_new
from ..config import (
    heuristic_weight_option,
    max_expansions_option,
    max_time_option,
    option,
    validate_options,
)
from ..errors import InvalidMap, InvalidParameter
from ..maps.grid import GridMap
from ..path.metrics import path_cost
from ..path.path import Path
from ..types import PointLike
from ._common import Query, StampedWorkspace, WorkspaceCache, run_chunked, snap_endpoints
from .result import PlanResult, Status

if TYPE_CHECKING:
    from ..motion.vehicle import Vehicle
    from .terrain_field import TerrainField

__all__ = ["AStarOptions", "plan_astar", "plan_astar_canonical", "prepare_jps"]

_SQRT2 = math.sqrt(2.0)
_JUMP_CHOICES = ("auto", "always", "never")


def jump_points_from_bool(value: object) -> object:
    """``True``/``False`` as the ``jump_points`` choices ``"always"``/``"never"``."""
    if isinstance(value, (bool, np.bool_)):
        return "always" if value else "never"
    return value


#: Largest JPS+ jump table (bytes) a map gets; beyond it JPS scans online. 8 bytes a cell:
#: 256 MiB is a 5790 x 5790 map (a 4000 x 4000 map takes 128 MB).
JPS_PLUS_MAX_BYTES = 1 << 28
#: Landmarks of the JPS+ heuristic, and the largest padded map that gets them (8 bytes per cell
#: and landmark: 32 MB for a 1000 x 1000 map).
LANDMARKS = 4
LANDMARK_MAX_CELLS = 1 << 22
#: Ski-rental estimates of the build costs, seconds per padded cell (measured on the development
#: machine: 6-29 ms for the table and 30-350 ms for 4 landmark fields on the Moving AI maps).
_TABLE_S_PER_CELL = 60e-9
_LANDMARK_S_PER_CELL = 100e-9
_NO_LANDMARKS = np.zeros(0)
#: The same for the weighted landmark fields (one Dijkstra each, :class:`_WeightedLandmarks`):
#: 0.65 s for 4 fields of the 1000 x 1000 terrain map of benchmarks/bench_astar.py.
_WEIGHTED_LANDMARK_S_PER_CELL = 160e-9
#: Smallest padded map whose exact queries move on to landmarks by themselves (about 254 x 254):
#: below it a query takes a few milliseconds, and a small map's answers stay independent of
#: its history. :func:`prepare_jps` builds them on any map.
_WEIGHTED_LANDMARK_MIN_CELLS = 1 << 16


@dataclass(frozen=True)
class AStarOptions:
    """Options of ``method="astar"``.

    Attributes
    ----------
    heuristic_weight : float, default 1.0
        ``w >= 1``; the heuristic is multiplied by ``w``. ``w = 1`` is optimal, ``w > 1`` returns a
        path within ``w`` x the optimal cost, usually after far fewer expansions.
    max_expansions : int or None
        Stop after this many node expansions (> 0) and return ``Status.TIMEOUT`` with the path to
        the expanded node nearest the goal. ``None``: no limit.
    max_time_s : float or None, default 30.0
        Same, for wall time in seconds (> 0); checked every few thousand expansions; ``None``:
        no limit. A* always ends by itself (it expands each cell at most once): proving a goal
        unreachable on a 4000 x 4000 map takes 0.5 s with jump points and about 5 s on varied
        terrain on a loaded 2-core machine, so the default budget stops only searches of maps
        of 10^8 cells and more (docs/design-notes.md, default time budgets).
    jump_points : {"auto", "always", "never"} or bool, default "auto"
        Jump point search. ``"auto"`` uses it when the map is uniform (every free cell has the
        same cost) and ``heuristic_weight == 1``; ``"always"`` requires a uniform map
        (:class:`InvalidParameter` otherwise); ``"never"`` runs plain A*. ``True``/``False`` mean
        ``"always"``/``"never"``.
    record_expanded : bool, default False
        Put the world coordinates (metres, shape (K, 2)) of the centres of the expanded cells in
        ``stats["expanded_xy"]`` (for teaching and debugging: ``terrapath.viz.plot_expanded``).
        The search then runs without the per-map jump tables, which record no closed set.
    """

    heuristic_weight: float = heuristic_weight_option()
    max_expansions: int | None = max_expansions_option()
    max_time_s: float | None = max_time_option(30.0)
    jump_points: str = option(
        "auto",
        choices=_JUMP_CHOICES,
        fold_case=True,
        convert=jump_points_from_bool,
        label="str or bool",
        hint="(or a bool)",
    )
    record_expanded: bool = option(False)

    def __post_init__(self) -> None:
        validate_options(self)


# ---------------------------------------------------------------------------- per-map data
# Threads (docs/architecture.md, "Threads"): what no search writes -- the padded free mask, the
# half-costs, the move mask and the JPS+ data with its ski-rental account -- is one shared
# :class:`_MapData` per map; what a search writes -- g, parents, stamps, the heap, the JPS+
# records and queue -- is one :class:`_Workspace` per map *and thread*.
class _MapData:
    """Read-only data of one map, shared by every thread that plans on it.

    ``hcost`` and ``mask`` are built on first use (two threads may both build them; the arrays
    are equal and the assignment is atomic); ``jps`` is the map's :class:`_JpsPlus`.
    """

    __slots__ = ("H", "W", "_hcost", "_mask", "alt", "free", "grid", "jps", "uniform")

    def __init__(self, grid: GridMap) -> None:
        ny, nx = grid.shape
        self.grid = grid
        self.H, self.W = ny + 2, nx + 2
        if self.H * self.W >= 2**31 - 1:
            raise InvalidMap(
                f"cost: shape {grid.shape} has too many cells for the grid search (max 2**31 - 1 padded)"
            )
        free = np.zeros((self.H, self.W), dtype=np.uint8)
        free[1:-1, 1:-1] = ~grid.lethal
        self.free = free.reshape(-1)
        # grid.is_uniform's answer, without its copy of the free costs (first-query latency).
        self.uniform = bool(
            uniform_cost(
                np.ascontiguousarray(grid.cost).reshape(-1),
                np.ascontiguousarray(grid.lethal).reshape(-1),
            )
        )
        self._hcost: np.ndarray | None = None
        self._mask: np.ndarray | None = None
        self.jps = _JpsPlus(self)
        self.alt = _WeightedLandmarks(self)

    @property
    def hcost(self) -> np.ndarray:
        """Half the cell cost per padded cell (the padding is lethal)."""
        if self._hcost is None:
            h = np.full((self.H, self.W), np.inf)
            np.multiply(self.grid.cost, 0.5, out=h[1:-1, 1:-1])
            self._hcost = h.reshape(-1)
        return self._hcost

    @property
    def mask(self) -> np.ndarray:
        """Allowed moves per padded cell (:func:`terrapath._core.astar.build_move_mask`)."""
        if self._mask is None:
            self._mask = build_move_mask(self.free, self.W, self.H)
        return self._mask


class _SkiRental:
    """A map's account for one-time data (the "ski rental" rule): the search time its queries
    have spent (``spent_s``, added under ``_account``) and the lock that builds the data once
    (``_build``). Subclasses say what the data are and when they are paid for."""

    __slots__ = ("_account", "_build", "m", "spent_s")

    def __init__(self, m: _MapData) -> None:
        self.m = m
        self.spent_s = 0.0
        self._account = threading.Lock()
        self._build = threading.Lock()

    def charge(self, seconds: float) -> None:
        """Add a query's search time to the map's account."""
        with self._account:
            self.spent_s += seconds


class _JpsPlus(_SkiRental):
    """JPS+ data of one uniform map, shared by its threads: jump table, landmarks, ski rental.

    Precomputation is paid for only by maps that are searched enough to recover it (the "ski
    rental" rule, which never costs more than twice the best offline choice): a map's JPS queries
    scan online (:mod:`.._core.jps`) until the time spent in them exceeds the estimated cost of
    the jump table, then use JPS+; once it exceeds the estimated cost of the landmark fields too,
    the heuristic gains :data:`LANDMARKS` differential landmarks. :func:`prepare_jps` builds both
    at once for callers that know a map will serve many queries.

    Each is built once, under a lock: a query that finds another thread building scans online
    meanwhile. ``table`` and ``lm`` are complete before they are stored and never written after.
    """

    __slots__ = ("lm", "table")

    def __init__(self, m: _MapData) -> None:
        super().__init__(m)
        self.table: np.ndarray | None = None
        self.lm: np.ndarray | None = None

    @property
    def n(self) -> int:
        return self.m.H * self.m.W

    def table_fits(self) -> bool:
        return self.n <= MAX_CELLS and 8 * self.n <= JPS_PLUS_MAX_BYTES

    def landmarks_fit(self) -> bool:
        return self.n <= LANDMARK_MAX_CELLS and bool(self.m.free.any())

    def build_table(self, wait: bool = True) -> bool:
        """Build the jump table unless built; False when another thread holds the build
        (``wait=False``) and the table is not there yet."""
        if self.table is None:
            if not self._build.acquire(blocking=wait):
                return False
            try:
                if self.table is None:
                    self.table = build_jump_table(self.m.free, self.m.W, self.m.H)
            finally:
                self._build.release()
        return True

    def build_landmarks(self, wait: bool = True) -> None:
        """Build the landmark fields unless built (skipped while another thread builds)."""
        if self.lm is None and self._build.acquire(blocking=wait):
            try:
                if self.lm is None:
                    self.lm, _cells = build_landmarks(
                        self.m.free, self.m.W, LANDMARKS, *queue_new(4096)
                    )
            finally:
                self._build.release()

    def ready(self) -> bool:
        """Whether this query should run JPS+ (building what the ski-rental rule has paid for)."""
        if self.table is None:
            if not self.table_fits() or self.spent_s < _TABLE_S_PER_CELL * self.n:
                return False
            if not self.build_table(wait=False):
                return False
        if (
            self.lm is None
            and self.landmarks_fit()
            and self.spent_s >= _LANDMARK_S_PER_CELL * LANDMARKS * self.n
        ):
            self.build_landmarks(wait=False)
        return True

    def goal_row(self, t: int) -> tuple[np.ndarray, np.ndarray]:
        """``(lm, lg)`` for a query to flat cell ``t``: empty without landmarks, NaN where unreachable."""
        lm = self.lm
        if lm is None:
            return _NO_LANDMARKS, _NO_LANDMARKS
        lg = lm[t * LANDMARKS : (t + 1) * LANDMARKS].copy()
        lg[~np.isfinite(lg)] = np.nan
        return lm, lg


class _WeightedLandmarks(_SkiRental):
    """Landmark fields of one map with several cell costs, shared by its threads (ALT).

    Exact plain A* on such a map (weight 1) uses the octile x min-cost heuristic, which on
    varied terrain is weak (the optimum costs well above the cheapest cell per metre, so A*
    expands most cells whose f is below it). :data:`LANDMARKS` exact cost fields bound the
    remaining cost far more tightly (the ``lm``/``lg`` arguments of
    :func:`terrapath._core.astar.astar_search`). They cost
    one Dijkstra each, so the ski-rental rule of :class:`_JpsPlus` decides: a map's exact
    queries search with the octile heuristic until their time exceeds the estimated build cost,
    then the fields are built once (under a lock; a query that finds another thread building
    searches without them) and every later exact query uses them. :func:`prepare_jps` builds
    them up front. ``lm`` is complete before it is stored and never written after.
    """

    __slots__ = ("lm",)

    def __init__(self, m: _MapData) -> None:
        super().__init__(m)
        self.lm: np.ndarray | None = None

    def fits(self) -> bool:
        return self.m.H * self.m.W <= LANDMARK_MAX_CELLS and bool(self.m.free.any())

    def build(self, wait: bool = True) -> None:
        """Build the fields unless built (skipped while another thread builds, ``wait=False``)."""
        if self.lm is None and self._build.acquire(blocking=wait):
            try:
                if self.lm is None:
                    m = self.m
                    self.lm, _cells = build_weighted_landmarks(
                        m.free, m.hcost, m.mask, m.W, LANDMARKS
                    )
            finally:
                self._build.release()

    def ready(self) -> bool:
        """Whether this query runs with landmarks (building them once they are paid for)."""
        if self.lm is None:
            n = self.m.H * self.m.W
            if (
                n < _WEIGHTED_LANDMARK_MIN_CELLS
                or not self.fits()
                or self.spent_s < _WEIGHTED_LANDMARK_S_PER_CELL * LANDMARKS * n
            ):
                return False
            self.build(wait=False)
        return self.lm is not None

    def goal_row(self, t: int) -> tuple[np.ndarray, np.ndarray]:
        """``(lm, lg)`` for a query to flat cell ``t`` (NaN where unreachable); needs ``lm``."""
        lm = self.lm
        assert lm is not None
        lg = lm[t * LANDMARKS : (t + 1) * LANDMARKS].copy()
        lg[~np.isfinite(lg)] = np.nan
        return lm, lg


# ---------------------------------------------------------------------------- per-thread buffers
class _BufferPool:
    """The ``g``, ``parent`` and ``stamp`` buffers (with the stamp tag) of dropped workspaces.

    A fresh workspace's buffers are untouched pages, so its first search pays a page fault per
    4 KiB it touches: about 1 ms on a 512 x 512 map and 35 ms on a 1000 x 1000 one, a third to
    a half of a short first query. An application that replaces its map by a new one of the
    same size (a costmap update, a fresh ``GridMap`` per cycle) gets the buffers of the
    workspace that the :class:`WorkspaceCache` evicted instead, pages already mapped. Buffers
    in the pool belong to no workspace (one is put here only when its workspace is
    garbage-collected), and the taker goes on from the stored tag, so stale stamps stay stale.
    At most :data:`_POOL_MAX_SETS` sets and :data:`_POOL_MAX_BYTES` in all are kept, the
    oldest dropped first.
    """

    def __init__(self) -> None:
        # Re-entrant: a workspace collected while this thread holds the lock gives from __del__.
        self._lock = threading.RLock()
        self._sets: list[tuple[np.ndarray, np.ndarray, np.ndarray, int]] = []

    def give(self, g: np.ndarray, parent: np.ndarray, stamp: np.ndarray, tag: int) -> None:
        nbytes = g.nbytes + parent.nbytes + stamp.nbytes
        if nbytes > _POOL_MAX_BYTES:
            return
        with self._lock:
            self._sets.append((g, parent, stamp, tag))
            while len(self._sets) > _POOL_MAX_SETS or (
                sum(a.nbytes + b.nbytes + c.nbytes for a, b, c, _ in self._sets) > _POOL_MAX_BYTES
            ):
                self._sets.pop(0)

    def take(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int] | None:
        """A set of ``n``-cell buffers, most recently given first, or None."""
        with self._lock:
            for i in range(len(self._sets) - 1, -1, -1):
                if self._sets[i][0].shape[0] == n:
                    return self._sets.pop(i)
        return None

    def clear(self) -> None:
        with self._lock:
            self._sets.clear()


#: Limits of :class:`_BufferPool` (16 bytes a cell: 4 sets of a 2048 x 2048 map fit).
_POOL_MAX_SETS = 4
_POOL_MAX_BYTES = 1 << 28
_POOL = _BufferPool()


class _Workspace(StampedWorkspace):
    """One thread's search buffers for one map, reused between its queries; ``m`` is the map's
    shared :class:`_MapData` (``free``, ``hcost``, ``mask``, ``uniform`` and ``jps`` read it).

    ``g``, ``parent`` and the heap are only valid where ``stamp`` carries the current query's
    tags, so a new query costs O(1) set-up instead of clearing N cells. The JPS+ records,
    ``seen`` bytes and radix queue are allocated on this thread's first JPS+ query.
    """

    __slots__ = (
        "H",
        "W",
        "g",
        "grid",
        "heap",
        "jnodes",
        "jqueue",
        "jseen",
        "jtag",
        "m",
        "parent",
    )

    def __init__(self, grid: GridMap) -> None:
        self.m: _MapData = _MAPS.get(grid)
        self.grid = grid
        self.H, self.W = self.m.H, self.m.W
        n = self.H * self.W
        pooled = _POOL.take(n)
        if pooled is not None:
            self.g, self.parent, self.stamp, self.tag = pooled
        else:
            # Untouched pages of np.empty/np.zeros cost no memory, so a short query on a big
            # map stays small.
            self.g = np.empty(n, dtype=np.float64)
            self.parent = np.empty(n, dtype=np.int32)
            self.stamp = np.zeros(n, dtype=np.uint32)
            self.tag = 0
        self.heap = heap_new(4096)
        self.jnodes: np.ndarray | None = None
        self.jseen: np.ndarray | None = None
        self.jqueue: tuple[np.ndarray, ...] | None = None
        self.jtag = 0

    def __del__(self) -> None:
        # Hand the search buffers to the next workspace of a map of this size (_BufferPool).
        try:
            _POOL.give(self.g, self.parent, self.stamp, self.tag)
        except Exception:
            pass  # interpreter shutdown (module globals gone): nothing to hand over

    @property
    def free(self) -> np.ndarray:
        return self.m.free

    @property
    def uniform(self) -> bool:
        return self.m.uniform

    @property
    def hcost(self) -> np.ndarray:
        """Half the cell cost per padded cell (shared, see :class:`_MapData`)."""
        return self.m.hcost

    @property
    def mask(self) -> np.ndarray:
        return self.m.mask

    @property
    def jps(self) -> _JpsPlus:
        """The map's shared JPS+ data (:class:`_JpsPlus`)."""
        return self.m.jps

    def next_jps_tag(self) -> int:
        """Open tag of a new JPS+ query (closed is tag + 1), cycling 2..254 in the byte ``jseen``;
        allocates this thread's JPS+ buffers on first use."""
        if self.jseen is None:
            n = self.H * self.W
            self.jnodes = nodes_new(n)
            self.jseen = np.zeros(n, dtype=np.uint8)
            self.jqueue = queue_new(4096)
        self.jtag += 2
        if self.jtag > 254:
            self.jseen.fill(0)
            self.jtag = 2
        return self.jtag

    def flat(self, ix: int, iy: int) -> int:
        return (iy + 1) * self.W + ix + 1

    def cells(self, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        iy, ix = np.divmod(np.asarray(flat, dtype=np.int64), self.W)
        return ix - 1, iy - 1


def prepare_jps(grid: GridMap) -> dict[str, float]:
    """Build the JPS+ data of a uniform map now instead of on demand.

    For applications that will run many exact queries on one map: afterwards every JPS query on
    ``grid`` uses JPS+ with landmarks (where the map's size allows; see :data:`JPS_PLUS_MAX_BYTES`
    and :data:`LANDMARK_MAX_CELLS`). On a map with several cell costs it builds the landmark
    fields of exact plain A* instead (:class:`_WeightedLandmarks`; ``table_s`` stays 0). The
    data are shared by every thread that plans on ``grid``.

    Returns
    -------
    dict
        ``table_s`` and ``landmarks_s`` (seconds spent building, 0 if not built) and
        ``table_bytes`` and ``landmark_bytes`` (memory held).
    """
    out = {"table_s": 0.0, "landmarks_s": 0.0, "table_bytes": 0.0, "landmark_bytes": 0.0}
    m = workspace(grid).m
    if not m.uniform:
        if m.alt.lm is None and m.alt.fits():
            t0 = time.perf_counter()
            m.alt.build()
            out["landmarks_s"] = time.perf_counter() - t0
        out["landmark_bytes"] = float(m.alt.lm.nbytes) if m.alt.lm is not None else 0.0
        return out
    jp = m.jps
    if jp.table is None and jp.table_fits():
        t0 = time.perf_counter()
        jp.build_table()
        out["table_s"] = time.perf_counter() - t0
    if jp.table is not None and jp.lm is None and jp.landmarks_fit():
        t0 = time.perf_counter()
        jp.build_landmarks()
        out["landmarks_s"] = time.perf_counter() - t0
    out["table_bytes"] = float(jp.table.nbytes) if jp.table is not None else 0.0
    out["landmark_bytes"] = float(jp.lm.nbytes) if jp.lm is not None else 0.0
    return out


_MAPS = WorkspaceCache(_MapData)
_WORKSPACES = WorkspaceCache(_Workspace, per_thread=True)


def map_data(grid: GridMap) -> _MapData:
    """The shared read-only data of ``grid`` (padded ``free``, ``hcost``, ``mask``, ``W``, ``H``)."""
    m: _MapData = _MAPS.get(grid)
    return m


def workspace(grid: GridMap) -> _Workspace:
    """This thread's reusable workspace of ``grid`` (:class:`~terrapath.search._common.WorkspaceCache`).

    Its ``m`` is the map's shared data, looked up again here so that it stays the most recent
    entry of the shared cache while the map is in use (and follows a rebuilt entry).
    """
    ws: _Workspace = _WORKSPACES.get(grid)
    m = _MAPS.get(grid)
    if ws.m is not m:
        ws.m = m
    return ws


def _octile(ax: int, ay: int, bx: int, by: int) -> float:
    dx, dy = abs(ax - bx), abs(ay - by)
    return max(dx, dy) + (_SQRT2 - 1.0) * min(dx, dy)


# ---------------------------------------------------------------------------- search steps
def _use_jump_points(grid: GridMap, ws: _Workspace, opts: AStarOptions) -> bool:
    """Whether this query runs jump point search (``jump_points`` and the map's uniformity)."""
    if opts.jump_points == "always":
        if not ws.uniform:
            raise InvalidParameter(
                "jump_points: 'always' needs a uniform-cost map (every free cell the same cost), "
                f"got costs from {grid.min_cost:g} to {float(grid.cost[~grid.lethal].max()):g}"
            )
        return True
    return opts.jump_points == "auto" and ws.uniform and opts.heuristic_weight == 1.0


def _jps_plus_ready(jp: _JpsPlus | None, opts: AStarOptions) -> bool:
    """Whether a JPS query runs JPS+ (the map has paid for its table, see :class:`_JpsPlus`).

    The radix queue of JPS+ needs monotone keys, which a weighted heuristic breaks, so ``w > 1``
    (and a map's first queries) scan online with the binary heap; JPS+ records no closed set, so
    ``record_expanded`` does too.
    """
    return (
        jp is not None and opts.heuristic_weight == 1.0 and not opts.record_expanded and jp.ready()
    )


def _seed_heap(ws: _Workspace, s: int, h0: float) -> tuple[int, np.ndarray, np.ndarray]:
    """Open the start ``s`` (key ``h0``) in the binary heap: ``(tag, state, fstate)``."""
    tag = ws.next_tag()
    ws.stamp[s] = tag
    ws.g[s] = 0.0
    ws.parent[s] = -1
    keys, ties, items = ws.heap
    keys[0], ties[0], items[0] = h0, 0.0, s
    return tag, new_state(1, s), np.array([np.inf])


def _seed_jps_plus(ws: _Workspace, s: int, t: int) -> tuple[int, np.ndarray, np.ndarray]:
    """Open the start ``s`` in this thread's JPS+ radix queue: ``(tag, state, fstate)``."""
    tag = ws.next_jps_tag()
    assert ws.jqueue is not None  # allocated by next_jps_tag()
    rk, rg, ri, rn, heads = ws.jqueue
    state = np.zeros(N_STATE_RQ, dtype=np.int64)
    fstate = np.zeros(N_FSTATE)
    jps_plus_start(s, t, ws.W, ws.jnodes, ws.jseen, tag, rk, rg, ri, rn, heads, state, fstate)
    return tag, state, fstate


def _run_heap(
    q: Query[AStarOptions],
    ws: _Workspace,
    use_jps: bool,
    t: int,
    tag: int,
    state: np.ndarray,
    fstate: np.ndarray,
    landmarks: tuple[np.ndarray, np.ndarray] | None = None,
) -> str | None:
    """Run A* (or online JPS) to the goal ``t`` in chunks; returns the limit that stopped it.

    ``landmarks`` (plain exact A* only): ``(lm, lg)`` of :meth:`_WeightedLandmarks.goal_row`.
    """
    opts = q.options
    w = opts.heuristic_weight
    heap = list(ws.heap)
    if use_jps:

        def step(todo: int) -> bool:
            heap[:] = jps_search(
                ws.free, ws.W, t, w, ws.g, ws.parent, ws.stamp, tag, *heap, state, fstate, todo
            )
            return state[ST_STATUS] == LIMIT
    else:
        hcost, mask, hscale = ws.hcost, ws.mask, w * q.grid.min_cost
        lm, lg = landmarks if landmarks is not None else (_NO_LANDMARKS, _NO_LANDMARKS)

        def step(todo: int) -> bool:
            heap[:] = astar_search(
                hcost,
                mask,
                ws.W,
                t,
                hscale,
                lm,
                lg,
                ws.g,
                ws.parent,
                ws.stamp,
                tag,
                *heap,
                state,
                fstate,
                todo,
            )
            return state[ST_STATUS] == LIMIT

    limit_hit = run_chunked(
        step, lambda: int(state[ST_EXPANSIONS]), opts.max_expansions, opts.max_time_s, q.t0
    )
    ws.heap = (heap[0], heap[1], heap[2])
    return limit_hit


def _run_jps_plus(
    q: Query[AStarOptions],
    ws: _Workspace,
    table: np.ndarray,
    t: int,
    tag: int,
    state: np.ndarray,
    fstate: np.ndarray,
    landmarks: tuple[np.ndarray, np.ndarray],
) -> str | None:
    """Run JPS+ to the goal ``t`` in chunks; returns the limit that stopped it."""
    opts = q.options
    free, W, nodes, seen = ws.free, ws.W, ws.jnodes, ws.jseen
    lm, lg = landmarks
    assert ws.jqueue is not None
    rk, rg, ri, rn, heads = ws.jqueue
    radix = [rk, rg, ri, rn]

    def step(todo: int) -> bool:
        radix[:] = jps_plus_search(
            free, table, W, t, nodes, seen, tag, *radix, heads, state, fstate, todo, lm, lg
        )
        return state[ST_STATUS] == LIMIT

    limit_hit = run_chunked(
        step, lambda: int(state[ST_EXPANSIONS]), opts.max_expansions, opts.max_time_s, q.t0
    )
    ws.jqueue = (radix[0], radix[1], radix[2], radix[3], heads)
    return limit_hit


def _extract_cells(ws: _Workspace, jps_plus: bool, use_jps: bool, node: int) -> tuple[Any, float]:
    """Flat cells of the path from the start to ``node`` and its cost in cell units."""
    if jps_plus:
        nodes = ws.jnodes
        assert nodes is not None
        cells = extract_jps_path(nodes["parent"], node, ws.W)
        return cells, float(nodes["g"][node]) * ws.grid.min_cost
    if use_jps:
        return extract_jps_path(ws.parent, node, ws.W), float(ws.g[node]) * ws.grid.min_cost
    return extract_path(ws.parent, node), float(ws.g[node])


# ---------------------------------------------------------------------------- adapter
def plan_astar(
    grid: GridMap,
    start: PointLike,
    goal: PointLike,
    options: AStarOptions | None = None,
    *,
    heading: float = 0.0,
    goal_heading: float | None = None,
    vehicle: Vehicle | None = None,
    terrain: TerrainField | None = None,
) -> PlanResult:
    """Plan an 8-connected cell path from ``start`` to ``goal`` with A* (or jump point search).

    Parameters
    ----------
    grid : GridMap
    start, goal : (float, float)
        World coordinates in metres; each snaps to the cell that contains it.
    options : AStarOptions, optional
    heading : float
        Start yaw in radians; the yaw of a one-point path (start and goal in one cell).
    goal_heading : float or None
        Ignored (a cell path has no heading constraint).
    vehicle : Vehicle or None
        Ignored: A* plans for a point. Plan on ``grid.inflate_for(vehicle)`` to keep the body clear.
    terrain : TerrainField or None
        Set by ``tp.plan`` on a map with an ``elevation`` layer or for ``objective="time"``:
        each move weighs ``0.5 L (w(a, d) + w(b, d))`` with the direction-dependent weight
        (:mod:`terrapath._core.astar_terrain`); moves whose pitch or roll exceeds the limits in
        either cell are not taken. No jump points. ``stats["objective"]`` is the search's value
        (cost x metres, or seconds for time), ``stats["objective_kind"]`` says which.

    Returns
    -------
    PlanResult
        ``path`` through the centres of the visited cells (world metres, shape (N, 2));
        ``cost`` = ``path_cost(grid, path)`` in cost x metres; ``stats`` holds
        ``jump_points`` (bool), ``jps_plus`` (bool: precomputed jump distances used),
        ``landmarks`` (with ``jps_plus``, or plain exact A* on a map with several costs:
        landmarks in the heuristic), ``heuristic_weight``,
        ``start_cell``, ``goal_cell`` and, on ``TIMEOUT``, ``limit`` (which limit stopped the
        search).

    Raises
    ------
    OutOfBounds, StartBlocked, GoalBlocked
        Start or goal off the map or in a lethal cell.
    InvalidParameter
        ``jump_points="always"`` on a map whose free cells do not all have the same cost.

    Notes
    -----
    On a uniform map the cost is the same whichever jump point variant runs, but the path may
    be another of the equally cheap ones once the map has moved on to JPS+ (or to landmarks):
    among optimal paths the variants break ties differently. :func:`plan_astar_canonical`
    never switches. Safe to call from several threads on one ``grid`` (docs/architecture.md,
    "Threads").
    """
    q = Query.begin("astar", grid, options, AStarOptions)
    return _plan(q, start, goal, heading, terrain, allow_jps_plus=True)


def plan_astar_canonical(
    grid: GridMap,
    start: PointLike,
    goal: PointLike,
    options: AStarOptions | None = None,
    *,
    heading: float = 0.0,
    terrain: TerrainField | None = None,
) -> PlanResult:
    """:func:`plan_astar` whose path depends only on the map and the query, not on its history.

    The same search as ``plan_astar`` except that a uniform map always scans online (JPS, or
    plain A* with ``jump_points="never"``) and never uses the JPS+ data that earlier queries may
    have paid for, so the tie-break among equally cheap paths never changes. ``astar-smooth``
    smooths this path: its answer must not depend on which variant ran before.
    """
    q = Query.begin("astar", grid, options, AStarOptions)
    return _plan(q, start, goal, heading, terrain, allow_jps_plus=False)


def _plan(
    q: Query[AStarOptions],
    start: PointLike,
    goal: PointLike,
    heading: float,
    terrain: TerrainField | None,
    *,
    allow_jps_plus: bool,
) -> PlanResult:
    grid = q.grid
    sx, sy, gx, gy = snap_endpoints(grid, start, goal)
    ws = workspace(grid)
    if terrain is not None:
        return _plan_terrain(q, ws, terrain, sx, sy, gx, gy, heading)
    use_jps = _use_jump_points(grid, ws, q.options)
    jp = ws.jps if use_jps and allow_jps_plus else None
    jps_plus = _jps_plus_ready(jp, q.options)
    opts = q.options
    # Landmarks on a map with several costs: exact plain A* only, and (as JPS+) not for the
    # canonical path nor a recorded closed set, which must not depend on the map's history.
    alt = (
        ws.m.alt
        if allow_jps_plus
        and not use_jps
        and not ws.uniform
        and opts.heuristic_weight == 1.0
        and not opts.record_expanded
        else None
    )
    q.stats.update(
        jump_points=use_jps,
        heuristic_weight=q.options.heuristic_weight,
        start_cell=(sx, sy),
        goal_cell=(gx, gy),
        jps_plus=jps_plus,
    )
    s, t = ws.flat(sx, sy), ws.flat(gx, gy)
    h0 = _octile(sx, sy, gx, gy)
    tag, state, limit_hit = _search(q, ws, use_jps, jps_plus, s, t, h0, jp, alt)
    return _result(q, ws, use_jps, jps_plus, tag, state, limit_hit, heading)


def _search(
    q: Query[AStarOptions],
    ws: _Workspace,
    use_jps: bool,
    jps_plus: bool,
    s: int,
    t: int,
    octile: float,
    jp: _JpsPlus | None,
    alt: _WeightedLandmarks | None = None,
) -> tuple[int, np.ndarray, str | None]:
    """Seed the queue with ``s`` and run the chosen variant to ``t``: ``(tag, state, limit)``.

    ``octile`` is the start's octile distance to the goal in cells. With ``jp`` (a JPS query
    that may use JPS+) the search time counts towards building the map's JPS+ data (the
    ski-rental rule of :class:`_JpsPlus`); with ``alt`` (an exact plain A* query on a map with
    several costs) towards its landmark fields (:class:`_WeightedLandmarks`), and the query
    uses them once they are built.
    """
    w = q.options.heuristic_weight
    if jps_plus:
        assert jp is not None and jp.table is not None  # jp.ready()
        landmarks = jp.goal_row(t)
        q.stats["landmarks"] = landmarks[1].shape[0]
        tag, state, fstate = _seed_jps_plus(ws, s, t)
        ts = time.perf_counter()
        limit_hit = _run_jps_plus(q, ws, jp.table, t, tag, state, fstate, landmarks)
    elif alt is not None and alt.ready():
        q.stats["landmarks"] = LANDMARKS
        # The start's key only orders the first pop; the kernel computes every other one.
        tag, state, fstate = _seed_heap(ws, s, octile * ws.grid.min_cost)
        ts = time.perf_counter()
        limit_hit = _run_heap(q, ws, False, t, tag, state, fstate, alt.goal_row(t))
        alt = None  # built: nothing left to pay for
    else:
        tag, state, fstate = _seed_heap(ws, s, octile * (w if use_jps else w * ws.grid.min_cost))
        ts = time.perf_counter()
        limit_hit = _run_heap(q, ws, use_jps, t, tag, state, fstate)
    if jp is not None:
        jp.charge(time.perf_counter() - ts)
    if alt is not None:
        alt.charge(time.perf_counter() - ts)
    return tag, state, limit_hit


def _result(
    q: Query[AStarOptions],
    ws: _Workspace,
    use_jps: bool,
    jps_plus: bool,
    tag: int,
    state: np.ndarray,
    limit_hit: str | None,
    heading: float,
) -> PlanResult:
    """No path, the path to the goal, or (a limit hit) the path to the best cell reached."""
    grid, opts = q.grid, q.options
    expansions = int(state[ST_EXPANSIONS])
    code = int(state[ST_STATUS])
    if opts.record_expanded:
        ex, ey = ws.cells(np.flatnonzero(ws.stamp == tag + 1))
        q.stats["expanded_xy"] = grid.cells_to_world(ex, ey).reshape(-1, 2)
    if code == EXHAUSTED:
        return q.no_path(expansions)
    cells, cost_cells = _extract_cells(ws, jps_plus, use_jps, int(state[ST_NODE]))
    ix, iy = ws.cells(cells)
    path = Path.from_xy(grid.cells_to_world(ix, iy), start_yaw=heading)
    if code == FOUND:
        status = Status.EXACT if opts.heuristic_weight == 1.0 else Status.APPROXIMATE
    else:
        status = Status.TIMEOUT
        q.stats["limit"] = limit_hit
        q.stats["reached_cell"] = (int(ix[-1]), int(iy[-1]))
    return q.found(status, path, grid.cells_to_metres(cost_cells), expansions)


# ---------------------------------------------------------------------------- terrain
def _plan_terrain(
    q: Query[AStarOptions],
    ws: _Workspace,
    terrain: TerrainField,
    sx: int,
    sy: int,
    gx: int,
    gy: int,
    heading: float,
) -> PlanResult:
    """A* with the direction-dependent weights of ``terrain`` (slopes, the time objective).

    The heuristic scale is a lower bound of every weight: the map's minimum cost (cost mode:
    a feasible weight is the cost) or the minimum pace ``1 / top speed`` (time mode), so
    ``EXACT`` keeps its meaning for the 8-connected graph of this time model.
    """
    grid, opts = q.grid, q.options
    if opts.jump_points == "always":
        raise InvalidParameter(
            "jump_points: 'always' needs a uniform-cost map without slopes; "
            f"this query has objective {terrain.objective!r} on a map with elevation "
            f"{'elevation' in grid.layers}"
        )
    w = opts.heuristic_weight
    lower = terrain.min_pace_s_per_m if terrain.objective == "time" else grid.min_cost
    hscale = w * lower
    q.stats.update(
        jump_points=False,
        heuristic_weight=w,
        start_cell=(sx, sy),
        goal_cell=(gx, gy),
        jps_plus=False,
        objective_kind=terrain.objective,
    )
    s, t = ws.flat(sx, sy), ws.flat(gx, gy)
    tag, state, fstate = _seed_heap(ws, s, hscale * _octile(sx, sy, gx, gy))
    heap = list(ws.heap)
    mask = ws.mask
    tgx, tgy, tc, tv, tpar = terrain.gx, terrain.gy, terrain.cost, terrain.speed_mps, terrain.params

    def step(todo: int) -> bool:
        heap[:] = astar_search_terrain(
            mask, ws.W, t, hscale, ws.g, ws.parent, ws.stamp, tag, *heap, state, fstate, todo,
            tgx, tgy, tc, tv, tpar,
        )  # fmt: skip
        return state[ST_STATUS] == LIMIT

    limit_hit = run_chunked(
        step, lambda: int(state[ST_EXPANSIONS]), opts.max_expansions, opts.max_time_s, q.t0
    )
    ws.heap = (heap[0], heap[1], heap[2])
    expansions = int(state[ST_EXPANSIONS])
    code = int(state[ST_STATUS])
    if opts.record_expanded:
        ex, ey = ws.cells(np.flatnonzero(ws.stamp == tag + 1))
        q.stats["expanded_xy"] = grid.cells_to_world(ex, ey).reshape(-1, 2)
    if code == EXHAUSTED:
        return q.no_path(expansions, objective=math.inf)
    node = int(state[ST_NODE])
    ix, iy = ws.cells(extract_path(ws.parent, node))
    xy = grid.cells_to_world(ix, iy).reshape(-1, 2)
    path = Path.from_xy(xy, start_yaw=heading)
    q.stats["objective"] = float(grid.cells_to_metres(float(ws.g[node])))
    if code == FOUND:
        status = Status.EXACT if w == 1.0 else Status.APPROXIMATE
    else:
        status = Status.TIMEOUT
        q.stats["limit"] = limit_hit
        q.stats["reached_cell"] = (int(ix[-1]), int(iy[-1]))
    return q.found(status, path, path_cost(grid, xy), expansions)
