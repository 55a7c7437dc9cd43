"""Incremental re-planning to a fixed goal: D* Lite and incremental Field D*.

* ``method="astar"``: D* Lite (S. Koenig and M. Likhachev, "D* Lite", AAAI 2002; the optimised
  version with the key modifier ``k_m``) on the graph of terrapath's A* (:mod:`.astar`): cell
  centres, 8 moves, the Moving AI corner rule, edge cost = length x mean of the two cell costs.
  Start and goal snap to their cells as in :func:`~terrapath.search.astar.plan_astar`.
* ``method="field-dstar"``: incremental Field D* (D. Ferguson and A. Stentz, "The Field D*
  Algorithm for Improved Path Planning and Replanning in Uniform and Non-Uniform Cost
  Environments", J. Field Robotics 23(2), 2006): D* Lite over the interpolated node costs of
  :mod:`.field_dstar`, the planner of the Mars Exploration Rovers. Start and goal are not snapped.

Both search backward from the goal, so a change near the vehicle (where a sensor sees it) only
repairs the cost-to-goal values between the change and the vehicle. The kernels live in
:mod:`terrapath._core.dstar_lite` and :mod:`terrapath._core.field_dstar_incremental`; this module
validates, keeps the map arrays and the search state, and builds the :class:`PlanResult`.

Guarantees
----------
After any sequence of :meth:`IncrementalPlanner.update` calls and start moves, ``plan(start)``
returns the cost a fresh ``plan_astar`` / ``plan_field_dstar`` on the updated map returns (the
tests check it to a relative 1e-9; for Field D* the extracted path is the same too, because the
repaired node values that the extraction reads are the ones a fresh search computes). The
heuristic must be consistent, so ``heuristic_weight`` is 1. Its scale is the smallest cell cost
the planner has seen since its state was last built (/ sqrt(2) for Field D*, see
:mod:`terrapath._core.field_dstar`); costs that rise keep it admissible
and consistent, but an update that introduces a cost below it would not, so the next ``plan``
then rebuilds the search from scratch with the new minimum (``stats["rebuilt"]``).

A goal cell that becomes lethal is an outcome on-line, not bad input: ``plan`` returns
``Status.NO_PATH`` with ``stats["reason"] == "goal blocked"`` (and ``"goal unreachable"`` when
the goal is walled off); the search state is kept and recovers when the cells are freed. A start
in a lethal cell raises :class:`StartBlocked`, as ``tp.plan`` does.

Threads
-------
The kernels release the GIL, so a worker thread can re-plan while another thread simulates. One
planner is one mutable search (its costs, queue and values): its public calls (``update``,
``plan``, ``grid``; ``IncrementalCostToGo``'s ``update``, ``sync``, ``field``) take the
planner's lock, so two threads that share a planner take turns instead of corrupting it. Two
planners, or ``tp.plan`` on the planner's map, run concurrently (docs/architecture.md,
"Threads").
"""

from __future__ import annotations

import functools
import math
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

from .._core import dstar_lite as DL
from .._core import field_dstar_incremental as FI
from .._core.astar import build_move_mask
from .._core.field_dstar import EXTRACT_OK, extract_path, start_cost, start_margin, usable_nodes
from .._core.heap import heap_new
from .._core.protocol import EXHAUSTED, ST_EXPANSIONS, ST_HEAP_SIZE, ST_STATUS, new_state
from .._core.segment import SNAP_CELLS, polyline_cost
from ..config import check_range
from ..errors import GoalBlocked, InvalidMap, InvalidParameter, StartBlocked
from ..maps.endpoints import blocked_message
from ..maps.grid import GridMap
from ..path.path import Path
from ..types import PointLike
from ._common import Query, check_point
from .field_dstar import check_touches_free, padded_point, touches_free
from .registry import INCREMENTAL_METHODS
from .result import PlanResult, Status

__all__ = ["INCREMENTAL_METHODS", "IncrementalCostToGo", "IncrementalPlanner"]

_UNLIMITED = 1 << 62
_INV_SQRT2 = 1.0 / math.sqrt(2.0)
_OCT = math.sqrt(2.0) - 1.0


_F = TypeVar("_F", bound=Callable[..., Any])


def _locked(fn: _F) -> _F:
    """Run the method under its object's ``_lock`` (module docstring, Threads)."""

    @functools.wraps(fn)
    def call(self: Any, *args: Any, **kwargs: Any) -> Any:
        with self._lock:
            return fn(self, *args, **kwargs)

    return call  # type: ignore[return-value]


def _query(method: str, grid: GridMap) -> Query[None]:
    """A :class:`Query` for one ``plan`` call (the incremental planners have no options class)."""
    return Query(method, grid, None, time.perf_counter())


class IncrementalPlanner:
    """Re-plan to a fixed goal as the map changes and the start moves, reusing the search.

    Parameters
    ----------
    grid : GridMap
        The map known at the start; the planner keeps its own copy of the costs.
    goal : (float, float)
        World metres.
    method : {"astar", "field-dstar"}
        D* Lite on the 8-connected cell graph, or incremental Field D* on the corner lattice.
    heuristic_weight : float, default 1.0
        Must be 1.0 (kept for the signature of ``tp.plan``): D* Lite's repairs and path
        extraction need a consistent heuristic; an inflated one would need Anytime D*
        (Likhachev et al. 2005).

    Raises
    ------
    InvalidParameter
        ``grid`` not a GridMap, unknown ``method``, a weight other than 1, or a bad goal.
    OutOfBounds, GoalBlocked
        Goal off the map or in a lethal cell.

    Notes
    -----
    ``grid`` is an immutable snapshot of the current costs, built on first access after each
    :meth:`update` (an O(cells) copy). Calls from several threads take turns (module
    docstring, Threads).

    Examples
    --------
    >>> import numpy as np
    >>> from terrapath.maps.grid import GridMap
    >>> inc = IncrementalPlanner(GridMap(np.ones((20, 20))), goal=(18.5, 18.5))
    >>> round(inc.plan((1.5, 1.5)).cost, 3)
    24.042
    >>> inc.update([[5, 5], [6, 6]], np.inf)
    2
    >>> round(inc.plan((2.5, 1.5)).cost, 3)
    24.213
    """

    def __init__(
        self,
        grid: GridMap,
        goal: PointLike,
        method: str = "astar",
        heuristic_weight: float = 1.0,
    ) -> None:
        if not isinstance(grid, GridMap):
            raise InvalidParameter(f"grid: must be a GridMap, got {type(grid).__name__}")
        if not isinstance(method, str) or method not in INCREMENTAL_METHODS:
            raise InvalidParameter(
                f"method: must be one of {', '.join(INCREMENTAL_METHODS)}, got {method!r}"
            )
        self._w = check_range("heuristic_weight", heuristic_weight, 1.0)
        if self._w != 1.0:
            # D* Lite's repairs and its greedy path extraction need a consistent heuristic; an
            # inflated one leaves nodes on the extracted path inconsistent after a change (the
            # measured failure mode), which only Anytime D*'s extra bookkeeping repairs.
            raise InvalidParameter(
                f"heuristic_weight: the incremental planner needs 1.0 (a consistent heuristic), got {heuristic_weight!r}"
            )
        self._lock = threading.RLock()
        self._method = method
        self._goal = check_point(goal, "goal")
        self._geometry = grid
        self._cost = np.array(grid.cost, dtype=np.float64)  # private, mutable
        self._snapshot: GridMap | None = grid
        self._hmin = grid.min_cost
        self._engine = _DStarLite(self) if method == "astar" else _FieldDStar(self)

    # ------------------------------------------------------------------ properties
    @property
    @_locked
    def grid(self) -> GridMap:
        """The current map (an immutable snapshot, rebuilt lazily after :meth:`update`)."""
        if self._snapshot is None:
            g = self._geometry
            self._snapshot = GridMap(self._cost, g.resolution, g.origin, crs=g.crs)
        return self._snapshot

    @property
    def goal(self) -> tuple[float, float]:
        """The goal, world metres."""
        return self._goal

    @property
    def method(self) -> str:
        return self._method

    @property
    def heuristic_weight(self) -> float:
        return self._w

    # ------------------------------------------------------------------ API
    @_locked
    def update(self, cells: Any, costs: Any) -> int:
        """Change the cost of some cells.

        Parameters
        ----------
        cells : array_like of int, shape (K, 2)
            ``(ix, iy)`` of each cell (a single pair is accepted).
        costs : float or array_like, shape (K,)
            New cost per metre of each cell: finite > 0, or ``+inf`` for lethal. A scalar applies
            to every cell. When a cell is listed twice, the last entry wins.

        Returns
        -------
        int
            How many cells actually changed cost.

        Raises
        ------
        InvalidParameter
            ``cells`` not integers of shape (K, 2), or a cell off the map (naming its index).
        InvalidMap
            A cost that is NaN, zero, negative or ``-inf`` (naming its index), or ``costs`` of
            the wrong shape.
        """
        arr = np.asarray(cells)
        if arr.ndim == 1 and arr.shape[0] == 2:
            arr = arr.reshape(1, 2)
        if arr.size == 0:
            arr = arr.reshape(0, 2)
        if arr.ndim != 2 or arr.shape[1] != 2:
            raise InvalidParameter(
                f"cells: must have shape (K, 2) of (ix, iy), got shape {arr.shape}"
            )
        if arr.size and not (np.issubdtype(arr.dtype, np.integer) and arr.dtype != np.bool_):
            raise InvalidParameter(
                f"cells: must be integer (ix, iy) cell indices, got dtype {arr.dtype}"
            )
        arr = arr.astype(np.int64, copy=False)
        k = arr.shape[0]
        try:
            c = np.asarray(costs, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidMap(
                f"costs: must be numbers (cost per metre), got {type(costs).__name__}"
            ) from None
        if c.ndim == 0:
            c = np.full(k, float(c))
        if c.shape != (k,):
            raise InvalidMap(f"costs: must have shape ({k},) to match cells, got shape {c.shape}")
        ny, nx = self._cost.shape
        ix, iy = arr[:, 0], arr[:, 1]
        off = (ix < 0) | (ix >= nx) | (iy < 0) | (iy >= ny)
        if off.any():
            i = int(np.argmax(off))
            raise InvalidParameter(
                f"cells[{i}]: (ix={int(ix[i])}, iy={int(iy[i])}) is outside the map "
                f"(0 <= ix < {nx}, 0 <= iy < {ny})"
            )
        bad = ~(c > 0.0)  # NaN, zero and negative (including -inf)
        if bad.any():
            i = int(np.argmax(bad))
            raise InvalidMap(
                f"costs[{i}]: must be finite > 0 or +inf (lethal), got {float(c[i])!r}"
            )
        if k == 0:
            return 0
        # Last entry wins for repeated cells; keep only real changes.
        flat = iy * nx + ix
        rev_u, rev_i = np.unique(flat[::-1], return_index=True)
        last = k - 1 - rev_i
        flat, c = rev_u, c[last]
        cur = self._cost.reshape(-1)
        changed = cur[flat] != c
        flat, c = flat[changed], c[changed]
        if flat.size == 0:
            return 0
        cur[flat] = c
        self._snapshot = None
        finite = c[np.isfinite(c)]
        if finite.size and float(finite.min()) < self._hmin:
            # A cost below the heuristic scale would make the heuristic inadmissible.
            self._hmin = float(finite.min())
            self._engine.invalidate()
        self._engine.update(flat // nx, flat % nx, c)
        return int(flat.size)

    @_locked
    def plan(self, start: PointLike, *, heading: float = 0.0) -> PlanResult:
        """Plan from ``start`` to the goal on the current map, reusing the previous search.

        Parameters
        ----------
        start : (float, float)
            World metres (the vehicle's position).
        heading : float
            Start yaw in radians, for the path's first waypoint.

        Returns
        -------
        PlanResult
            As ``tp.plan`` for the method. ``expansions`` counts this call's work only;
            ``stats``: ``heuristic_weight``, ``incremental`` (True), ``rebuilt`` (this call
            searched from scratch), ``start_cell``/``goal_cell`` (astar) or ``g_start``
            (field-dstar), and ``reason`` when ``NO_PATH``.

        Raises
        ------
        OutOfBounds, StartBlocked, InvalidParameter
            Start off the map, in a lethal cell, or not a pair of finite numbers; or a map with
            an ``elevation`` layer (see below).

        Notes
        -----
        D* Lite and incremental Field D* repair isotropic cell costs: they do not know the
        pitch and roll limits, so on a map with an ``elevation`` layer they would plan over
        slopes the vehicle cannot take. They refuse to plan there (a cost-to-go field over the
        cell costs stays a valid lower bound and is still offered); ``tp.plan`` or the drive's
        ``full`` and ``local`` re-planners plan on slopes.
        """
        if "elevation" in self._geometry.layers:
            raise InvalidParameter(
                "grid: has an 'elevation' layer, which the incremental planner cannot plan on "
                "(it ignores the pitch and roll limits); expected a map without elevation, or "
                "tp.plan / the 'full' or 'local' re-planner on this one"
            )
        return self._engine.plan(start, heading)

    def __repr__(self) -> str:
        return f"IncrementalPlanner(method={self._method!r}, goal={self._goal}, grid={self.grid!r})"


# ---------------------------------------------------------------------------- D* Lite
class _DStarLite:
    """The padded arrays of :mod:`terrapath._core.astar` plus D* Lite's state."""

    def __init__(self, owner: IncrementalPlanner) -> None:
        self.o = owner
        grid = owner._geometry
        ny, nx = grid.shape
        self.H, self.W = ny + 2, nx + 2
        n = self.H * self.W
        if n >= 2**31 - 1:
            raise InvalidMap(
                f"cost: shape {grid.shape} has too many cells for D* Lite (max 2**31 - 1 padded)"
            )
        free = np.zeros((self.H, self.W), dtype=np.uint8)
        free[1:-1, 1:-1] = ~grid.lethal
        self.free = free.reshape(-1)
        h = np.full((self.H, self.W), np.inf)
        np.multiply(grid.cost, 0.5, out=h[1:-1, 1:-1])
        self.hcost = h.reshape(-1)
        self.mask = build_move_mask(self.free, self.W, self.H)
        gx, gy = grid.world_to_cell(*owner._goal, what="goal")
        if grid.lethal[gy, gx]:
            raise GoalBlocked(blocked_message(grid, owner._goal, "goal", cell=(gx, gy)))
        self.goal_cell = (gx, gy)
        self.goal = self.flat(gx, gy)
        self.g = np.empty(n)
        self.rhs = np.empty(n)
        self.kc1 = np.empty(n)
        self.kc2 = np.empty(n)
        self.inq = np.zeros(n, dtype=np.uint8)
        self.heap = heap_new(4096)
        self.size = 0
        self.searched = False
        self.hscale = 0.0
        self.km = 0.0
        self.last = -1

    def flat(self, ix: int, iy: int) -> int:
        return (iy + 1) * self.W + ix + 1

    def invalidate(self) -> None:
        self.searched = False

    def update(self, iy: np.ndarray, ix: np.ndarray, costs: np.ndarray) -> None:
        cells = (iy + 1) * self.W + ix + 1
        half = costs * 0.5
        keys, ties, items = self.heap
        if self.searched:
            keys, ties, items, self.size = DL.queue_reserve(
                keys, ties, items, self.size, self.kc1, self.kc2, self.inq, 9 * len(cells) + 16
            )
        self.size = DL.update_cells(
            self.hcost,
            self.free,
            self.mask,
            self.W,
            self.H,
            cells,
            half,
            self.goal,
            max(self.last, 0),
            self.hscale,
            self.km,
            self.searched,
            self.g,
            self.rhs,
            self.kc1,
            self.kc2,
            self.inq,
            keys,
            ties,
            items,
            self.size,
        )
        self.heap = (keys, ties, items)

    def _octile(self, p: int, q: int) -> float:
        py, px = divmod(p, self.W)
        qy, qx = divmod(q, self.W)
        dx, dy = abs(px - qx), abs(py - qy)
        return max(dx, dy) + _OCT * min(dx, dy)

    def plan(self, start: PointLike, heading: float) -> PlanResult:
        o = self.o
        grid = o._geometry
        q = _query("astar", grid)
        s_xy = check_point(start, "start")
        sx, sy = grid.world_to_cell(*s_xy, what="start")
        if self.free[self.flat(sx, sy)] == 0:
            now = self.free.reshape(self.H, self.W)[1:-1, 1:-1] == 0  # the updated map's lethal
            raise StartBlocked(blocked_message(grid, s_xy, "start", cell=(sx, sy), lethal=now))
        s = self.flat(sx, sy)
        stats = q.stats
        stats.update(
            heuristic_weight=o._w,
            incremental=True,
            rebuilt=False,
            jump_points=False,
            start_cell=(sx, sy),
            goal_cell=self.goal_cell,
        )
        if self.free[self.goal] == 0:
            return q.no_path(0, reason="goal blocked")
        keys, ties, items = self.heap
        if not self.searched:
            self.g.fill(np.inf)
            self.rhs.fill(np.inf)
            self.inq.fill(0)
            self.hscale = o._w * o._hmin
            self.km = 0.0
            self.last = s
            self.size = DL.seed(
                self.goal,
                s,
                self.W,
                self.hscale,
                self.g,
                self.rhs,
                self.kc1,
                self.kc2,
                self.inq,
                keys,
                ties,
                items,
            )
            self.searched = True
            stats["rebuilt"] = True
        elif s != self.last:
            self.km += self.hscale * self._octile(self.last, s)
            self.last = s
        state = new_state(self.size)
        keys, ties, items = DL.search(
            self.hcost,
            self.mask,
            self.W,
            s,
            self.goal,
            self.hscale,
            self.km,
            self.g,
            self.rhs,
            self.kc1,
            self.kc2,
            self.inq,
            keys,
            ties,
            items,
            state,
            _UNLIMITED,
        )
        self.heap = (keys, ties, items)
        self.size = int(state[ST_HEAP_SIZE])
        expansions = int(state[ST_EXPANSIONS])
        if int(state[ST_STATUS]) == EXHAUSTED:
            return q.no_path(expansions, reason="goal unreachable")
        code, nodes, n, cost_cells = DL.extract(
            self.hcost, self.mask, self.W, s, self.goal, self.g, self.H * self.W
        )
        if code != DL.EXTRACT_OK:
            raise RuntimeError(
                f"astar (D* Lite): path extraction failed from {s_xy} after the search reached the start; "
                "this is a bug in terrapath, please report it"
            )
        iy, ix = np.divmod(nodes[:n], self.W)
        path = Path.from_xy(grid.cells_to_world(ix - 1, iy - 1), start_yaw=heading)
        stats["g_start"] = float(grid.cells_to_metres(float(self.rhs[s])))
        return q.found(Status.EXACT, path, grid.cells_to_metres(cost_cells), expansions)

    def full_field(self) -> tuple[np.ndarray, int]:
        """Repair every node (zero heuristic, no start: the queue runs empty); the field and
        the repair's expansions."""
        grid = self.o._geometry
        keys, ties, items = self.heap
        start = 0  # a padding corner: never free, its key is infinite
        if not self.searched:
            self.g.fill(np.inf)
            self.rhs.fill(np.inf)
            self.inq.fill(0)
            self.hscale, self.km, self.last = 0.0, 0.0, start
            self.size = DL.seed(
                self.goal, start, self.W, 0.0, self.g, self.rhs, self.kc1, self.kc2,
                self.inq, keys, ties, items,
            )  # fmt: skip
            self.searched = True
        state = new_state(self.size)
        if self.free[self.goal]:
            keys, ties, items = DL.search(
                self.hcost, self.mask, self.W, start, self.goal, 0.0, 0.0, self.g, self.rhs,
                self.kc1, self.kc2, self.inq, keys, ties, items, state, _UNLIMITED,
            )  # fmt: skip
            self.heap = (keys, ties, items)
            self.size = int(state[ST_HEAP_SIZE])
        expansions = int(state[ST_EXPANSIONS])
        g = self.rhs.reshape(self.H, self.W)[1:-1, 1:-1]
        if not self.free[self.goal]:
            g = np.full(grid.shape, np.inf)
        field = np.ascontiguousarray(grid.cells_to_metres(g))
        field[self.free.reshape(self.H, self.W)[1:-1, 1:-1] == 0] = np.inf
        field.flags.writeable = False
        return field, expansions


# ---------------------------------------------------------------------------- cost-to-go
class IncrementalCostToGo:
    """The 8-connected cost-to-go field to a fixed goal, repaired as the map changes.

    The field is :func:`terrapath.search.heuristics.cost_to_go`'s -- the optimal cost of A*'s
    graph from every cell to the goal cell, world units -- kept up to date by the D* Lite
    kernels run as LPA* with a zero heuristic and no start (a padding node, whose key is
    infinite), so every repair runs until the queue is empty and every node is consistent.
    A change of a few cells then costs work near the cells whose cost-to-go it changes, not a
    new Dijkstra search. The drive's ``incremental`` re-planner hands the field to methods whose
    obstacle-aware heuristic is that cost-to-go (the registry's ``repaired_heuristic``), then
    runs the method's own search from the pose.

    Parameters
    ----------
    grid : GridMap
        The map at the start.
    goal : (float, float)
        World metres.

    Examples
    --------
    >>> import numpy as np
    >>> from terrapath.maps.grid import GridMap
    >>> from terrapath.search.heuristics import cost_to_go
    >>> ctg = IncrementalCostToGo(GridMap(np.ones((8, 8))), goal=(6.5, 6.5))
    >>> wall = np.ones((8, 8)); wall[4, :6] = np.inf
    >>> ctg.sync(GridMap(wall))
    6
    >>> bool(np.array_equal(ctg.field, cost_to_go(GridMap(wall), (6.5, 6.5))))
    True
    """

    def __init__(self, grid: GridMap, goal: PointLike) -> None:
        self._inc = IncrementalPlanner(grid, goal, "astar")
        self._inc._hmin = 0.0  # a zero heuristic: no cost can fall below it, no rebuilds
        engine = self._inc._engine
        assert isinstance(engine, _DStarLite)
        self._engine: _DStarLite = engine
        self._field: np.ndarray | None = None
        self.expansions = 0  # of the last repair (for the re-planner's stats)
        self._lock = self._inc._lock  # one lock for the field and its planner (reentrant)

    @property
    def grid(self) -> GridMap:
        """The map the field is (or will be, on the next read) repaired for."""
        return self._inc.grid

    @_locked
    def update(self, cells: Any, costs: Any) -> int:
        """Change some cells' costs (as :meth:`IncrementalPlanner.update`); returns how many."""
        n = self._inc.update(cells, costs)
        if n:
            self._field = None
        return n

    @_locked
    def sync(self, grid: GridMap) -> int:
        """Make the field's map equal ``grid`` (same shape) by updating the cells that differ."""
        cur = self._inc._cost
        if grid.shape != cur.shape:
            raise InvalidParameter(
                f"grid: must have the field's shape {cur.shape}, got {grid.shape}"
            )
        iy, ix = np.nonzero(grid.cost != cur)
        if ix.size == 0:
            return 0
        return self.update(np.stack([ix, iy], axis=1), grid.cost[iy, ix])

    @property
    @_locked
    def field(self) -> np.ndarray:
        """Cost-to-go per cell, world units, shape (ny, nx), read-only; ``inf`` where the goal is
        unreachable or the cell (or the goal) is lethal."""
        if self._field is None:
            self._field, self.expansions = self._engine.full_field()
        return self._field


# ---------------------------------------------------------------------------- Field D*
class _FieldDStar:
    """The padded corner-lattice arrays of :mod:`terrapath._core.field_dstar` plus D* Lite's state."""

    def __init__(self, owner: IncrementalPlanner) -> None:
        self.o = owner
        grid = owner._geometry
        ny, nx = grid.shape
        self.WN, self.HN = nx + 3, ny + 3
        n = self.WN * self.HN
        if n >= 2**31 - 1:
            raise InvalidMap(
                f"cost: shape {grid.shape} has too many corners for Field D* (max 2**31 - 1 padded)"
            )
        cell = np.full((self.HN, self.WN), np.inf)
        cell[1 : ny + 1, 1 : nx + 1] = grid.cost
        self.cell = cell.reshape(-1)
        self.usable = usable_nodes(self.cell, self.WN, self.HN)
        g_cell = grid.world_to_cell(*owner._goal, what="goal")
        self.gx, self.gy = padded_point(grid, owner._goal)
        gxy, wn = (self.gx, self.gy), self.WN
        check_touches_free(self.cell, wn, *gxy, owner._goal, g_cell, "goal", GoalBlocked, grid=grid)
        self.g = np.empty(n)
        self.rhs = np.empty(n)
        self.kc1 = np.empty(n)
        self.kc2 = np.empty(n)
        self.inq = np.zeros(n, dtype=np.uint8)
        self.seed = np.full(n, np.inf)
        self.pos = np.empty(n, dtype=np.int32)
        FI.compute_seed(self.cell, self.usable, self.WN, self.gx, self.gy, self.seed, self.pos)
        self.heap = heap_new(4096)
        self.size = 0
        self.searched = False
        self.hw = 0.0
        self.km = 0.0
        self.last = (self.gx, self.gy)

    def invalidate(self) -> None:
        self.searched = False

    def update(self, iy: np.ndarray, ix: np.ndarray, costs: np.ndarray) -> None:
        cells = (iy + 1) * self.WN + ix + 1
        keys, ties, items = self.heap
        if self.searched:
            keys, ties, items, self.size = DL.queue_reserve(
                keys, ties, items, self.size, self.kc1, self.kc2, self.inq, 16 * len(cells) + 32
            )
        self.size = FI.update_cells(
            self.cell,
            self.usable,
            self.seed,
            self.pos,
            self.WN,
            self.HN,
            cells,
            costs,
            self.gx,
            self.gy,
            self.last[0],
            self.last[1],
            self.hw,
            self.km,
            self.searched,
            self.g,
            self.rhs,
            self.kc1,
            self.kc2,
            self.inq,
            keys,
            ties,
            items,
            self.size,
        )
        self.heap = (keys, ties, items)

    def plan(self, start: PointLike, heading: float) -> PlanResult:
        o = self.o
        grid = o._geometry
        q = _query("field-dstar", grid)
        s_xy = check_point(start, "start")
        s_cell = grid.world_to_cell(*s_xy, what="start")
        sx, sy = padded_point(grid, s_xy)
        check_touches_free(
            self.cell, self.WN, sx, sy, s_xy, s_cell, "start", StartBlocked, grid=grid
        )
        stats = q.stats
        stats.update(heuristic_weight=o._w, incremental=True, rebuilt=False)
        if not touches_free(self.cell, self.WN, self.gx, self.gy):
            return q.no_path(0, reason="goal blocked")
        keys, ties, items = self.heap
        if not self.searched:
            self.g.fill(np.inf)
            self.rhs.fill(np.inf)
            self.inq.fill(0)
            self.hw = o._w * o._hmin * _INV_SQRT2
            self.km = 0.0
            self.last = (sx, sy)
            self.size = FI.queue_goal(
                self.cell,
                self.usable,
                self.seed,
                self.WN,
                self.gx,
                self.gy,
                sx,
                sy,
                self.hw,
                self.km,
                self.g,
                self.rhs,
                self.kc1,
                self.kc2,
                self.inq,
                keys,
                ties,
                items,
                0,
            )
            self.searched = True
            stats["rebuilt"] = True
        elif (sx, sy) != self.last:
            self.km += self.hw * math.hypot(sx - self.last[0], sy - self.last[1])
            self.last = (sx, sy)
        margin = start_margin(self.cell, self.WN, sx, sy, self.hw)
        state = new_state(self.size)
        fstate = np.array([start_cost(self.cell, self.g, self.WN, sx, sy, self.gx, self.gy)])
        keys, ties, items = FI.search(
            self.cell,
            self.usable,
            self.seed,
            self.WN,
            sx,
            sy,
            self.gx,
            self.gy,
            self.hw,
            self.km,
            margin,
            self.g,
            self.rhs,
            self.kc1,
            self.kc2,
            self.inq,
            keys,
            ties,
            items,
            state,
            fstate,
            _UNLIMITED,
        )
        self.heap = (keys, ties, items)
        self.size = int(state[ST_HEAP_SIZE])
        expansions = int(state[ST_EXPANSIONS])
        g_start = float(start_cost(self.cell, self.g, self.WN, sx, sy, self.gx, self.gy))
        stats["g_start"] = float(grid.cells_to_metres(g_start))
        if int(state[ST_STATUS]) == EXHAUSTED or not math.isfinite(g_start):
            return q.no_path(expansions, reason="goal unreachable")
        max_steps = 4 * self.WN * self.HN + 16
        ecode, xs, ys, n, _ = extract_path(
            self.cell, self.g, self.WN, sx, sy, self.gx, self.gy, max_steps
        )
        if ecode != EXTRACT_OK:
            raise RuntimeError(
                f"field-dstar (incremental): path extraction failed (code {ecode}) from start {s_xy} "
                f"to goal {o._goal}; this is a bug in terrapath, please report it"
            )
        # As plan_field_dstar: waypoints to world metres, exact endpoints, no repeated points.
        xy = grid.grid_to_world(np.stack([xs[:n] - 1.0, ys[:n] - 1.0], axis=1))
        xy[0] = s_xy
        xy[-1] = o._goal
        keep = np.ones(len(xy), dtype=bool)
        keep[1:] = (np.diff(xy, axis=0) != 0.0).any(axis=1)
        xy = xy[keep]
        # path_cost on the current costs without building a GridMap snapshot (O(cells)).
        gc = grid.world_to_lattice(xy, reader_snap_cells=SNAP_CELLS)
        cost_cells = polyline_cost(
            self.o._cost, np.ascontiguousarray(gc[:, 0]), np.ascontiguousarray(gc[:, 1])
        )
        if not math.isfinite(cost_cells):
            raise RuntimeError(
                f"field-dstar (incremental): the extracted path from {s_xy} fails the exact blocking check; "
                "this is a bug in terrapath, please report it"
            )
        path = Path.from_xy(xy, start_yaw=heading)
        return q.found(Status.EXACT, path, grid.cells_to_metres(cost_cells), expansions)
