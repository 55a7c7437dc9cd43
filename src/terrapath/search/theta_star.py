"""Theta* and Lazy Theta*: any-angle search on the corner lattice with exact segment costs.

* A. Nash, K. Daniel, S. Koenig and A. Felner, "Theta*: Any-Angle Path Planning on Grids",
  Journal of Artificial Intelligence Research 39:533-579, 2010.
* A. Nash, S. Koenig and C. Tovey, "Lazy Theta*: Any-Angle Path Planning and Path Length Analysis
  in 3D", AAAI 2010.

The adapter between the public API and the kernels of :mod:`terrapath._core.theta_star`: it
validates the options and the endpoints, converts them to cell units through the
:class:`GridMap` (start and goal are *not* snapped: they join the corner lattice exactly through
the corners of the cells that contain them), keeps per-map buffers between queries, runs the
kernel in chunks so that ``max_time_s`` is honoured, and builds the :class:`PlanResult`.

Costs are those of docs/conventions.md, Cost: every edge and every shortcut costs the exact line
integral of cell cost (:func:`terrapath._core.segment.segment_cost`), the same integral as
``path_cost``, so ``res.cost == path_cost(grid, res.path)``. A shortcut is taken only when it is
not blocked and is not dearer than the lattice alternative, so on weighted terrain the path does
not cut through expensive cells. The heuristic is the Euclidean distance x the map's minimum cell
cost x ``heuristic_weight``; unlike the 2012 report's Theta*, weights above 1 work (and speed the
search up the same way they do for A*). ``heuristic="cost-to-go"`` adds the steering lattice's
obstacle-aware bound (consistent, so the search stays Theta*): on ``seed-field`` it halves the
expansions (6145 -> 3177) for a path 0.01 % dearer; on small random maps the two heuristics' paths
differ by up to about 2 % either way, because Theta*'s answer depends on its expansion order.

Status: Theta* is *not* guaranteed to find the optimal any-angle path (its parents are restricted
to the ancestors' chain; on the Moving AI any-angle benchmarks it is within about 0.1% of the
optimum). ``Status.EXACT`` means "reached the goal with ``heuristic_weight == 1``": the method's
own best answer, as for the other methods; ``Status.APPROXIMATE`` means the goal was reached with
``w > 1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .._core.astar import extract_path
from .._core.heap import heap_new
from .._core.protocol import (
    EXHAUSTED,
    FOUND,
    LIMIT,
    ST_EXPANSIONS,
    ST_NODE,
    ST_REQUEUED,
    ST_STATUS,
    ST_WALKS,
    new_state,
)
from .._core.segment import SNAP_CELLS
from .._core.theta_star import theta_search
from ..config import (
    heuristic_weight_option,
    max_expansions_option,
    max_time_option,
    option,
    validate_options,
)
from ..errors import GoalBlocked, InvalidMap, StartBlocked
from ..maps.endpoints import blocked_message
from ..maps.grid import GridMap
from ..path.metrics import path_cost
from ..path.path import Path
from ..types import PointLike
from ._common import Query, StampedWorkspace, WorkspaceCache, check_point, run_chunked
from .result import PlanResult, Status

if TYPE_CHECKING:
    from ..motion.vehicle import Vehicle
    from .terrain_field import TerrainField

__all__ = [
    "LazyThetaStarOptions",
    "ThetaStarOptions",
    "endpoint_in_cells",
    "plan_lazy_theta_star",
    "plan_theta_star",
]


@dataclass(frozen=True)
class ThetaStarOptions:
    """Options of ``method="theta-star"``.

    Attributes
    ----------
    heuristic_weight : float, default 1.0
        ``w >= 1``; the heuristic (Euclidean distance x minimum cell cost) is multiplied by ``w``.
        ``w > 1`` expands fewer nodes for a possibly dearer path (``Status.APPROXIMATE``).
    max_expansions : int or None
        Stop after this many node expansions (> 0) and return ``Status.TIMEOUT`` with the path to
        the expanded node nearest the goal. ``None``: no limit.
    max_time_s : float or None, default 30.0
        Same, for wall time in seconds (> 0); checked every few thousand expansions; ``None``:
        no limit. The search ends by itself (each corner is expanded at most once), but proving a
        goal unreachable expands every corner, with a line-of-sight walk each: about 13 s for a
        4000 x 4000 map of varied terrain on a loaded 2-core machine and over a minute on an
        open one, where the walks are long. The default budget stops that case and leaves
        every ordinary query, milliseconds to a few seconds, alone (docs/design-notes.md,
        default time budgets).
    heuristic : {"euclidean", "cost-to-go"}, default "euclidean"
        ``"cost-to-go"`` also uses, where it is larger, the steering lattice's obstacle-aware
        cost-to-go bound at the corners (:func:`~terrapath.search.steering_lattice.bound_fields`:
        two corner potentials that fall along any segment by at most its line integral, so the
        heuristic stays consistent and ``w = 1`` stays ``EXACT``). It costs one Dijkstra-like
        pass per (map, goal), cached, and saves expansions where obstacles stand between start
        and goal; the drive's ``incremental`` re-planner keeps it repaired between re-plans.
    """

    heuristic_weight: float = heuristic_weight_option()
    max_expansions: int | None = max_expansions_option()
    max_time_s: float | None = max_time_option(30.0)
    heuristic: str = option(
        "euclidean",
        choices=("euclidean", "cost-to-go"),
        fold_case=True,
        doc="heuristic: Euclidean x least cost, or also the obstacle-aware cost-to-go bound",
    )

    def __post_init__(self) -> None:
        validate_options(self)


@dataclass(frozen=True)
class LazyThetaStarOptions(ThetaStarOptions):
    """Options of ``method="lazy-theta-star"``: the same fields as :class:`ThetaStarOptions`."""


# ---------------------------------------------------------------------------- endpoints
def endpoint_in_cells(grid: GridMap, value: Any, what: str) -> tuple[float, float, int, int]:
    """Validate a start or goal point and express it in cell units.

    A point on the boundary of a free cell is accepted even where the half-open rule of
    :meth:`GridMap.world_to_cell` names a lethal cell (any-angle benchmarks put start and goal on
    cell corners).

    Parameters
    ----------
    grid : GridMap
    value : (float, float)
        The point in world metres.
    what : {"start", "goal"}
        Names the point in error messages.

    Returns
    -------
    (x, y, ix, iy)
        The point in cell units (coordinates within a few ulps of a grid line put on it) and a
        free cell whose closed square contains it (the containing cell when that one is free).

    Raises
    ------
    InvalidParameter, OutOfBounds, StartBlocked, GoalBlocked
    """
    xy = check_point(value, what)
    cx, cy = grid.world_to_cell(*xy, what=what)  # OutOfBounds off the map
    p = grid.world_to_grid(xy)
    scale = max(abs(v) for v in grid.extent)
    tol = max(SNAP_CELLS, grid.metres_to_cells(8.0 * np.finfo(np.float64).eps * scale))
    out = []
    for v in (float(p[0]), float(p[1])):
        r = math.floor(v + 0.5)
        out.append(float(r) if abs(v - r) <= tol else v)
    x, y = out
    if not grid.lethal[cy, cx]:
        return x, y, cx, cy
    fx, fy = math.floor(x), math.floor(y)
    for iy in (fy - 1, fy) if fy == y else (fy,):
        for ix in (fx - 1, fx) if fx == x else (fx,):
            if 0 <= ix < grid.nx and 0 <= iy < grid.ny and not grid.lethal[iy, ix]:
                return x, y, ix, iy
    err = StartBlocked if what == "start" else GoalBlocked
    raise err(blocked_message(grid, xy, what, cell=(cx, cy), note=" and touches no free cell"))


def _corner_range(v: float, hi: int) -> tuple[int, int]:
    """Inclusive range of lattice coordinates of the cells whose closed extent contains ``v``."""
    lo = math.ceil(v) - 1
    top = math.floor(v) + 1
    return max(lo, 0), min(top, hi)


# ---------------------------------------------------------------------------- per-map workspace
def _padded_cost(grid: GridMap) -> np.ndarray:
    """The map's cell costs padded by one lethal cell, flat; shared by threads, never written.

    (Not flagged read-only: the kernels are compiled for writable arrays.)
    """
    ny, nx = grid.shape
    pc = np.full((ny + 2, nx + 2), np.inf)
    pc[1:-1, 1:-1] = grid.cost
    return pc.reshape(-1)


#: Read-only per-map data, shared by every thread (docs/architecture.md, "Threads").
_PADDED = WorkspaceCache(_padded_cost)


class _Workspace(StampedWorkspace):
    """One thread's node buffers for one map, reused between its queries, and the map's shared
    padded costs ``pc``."""

    __slots__ = (
        "NC",
        "W",
        "Wc",
        "bg",
        "bpar",
        "flag",
        "g",
        "grid",
        "heap",
        "parent",
        "pc",
    )

    def __init__(self, grid: GridMap) -> None:
        ny, nx = grid.shape
        self.grid = grid
        self.W = nx + 2
        self.Wc = nx + 3
        self.NC = self.Wc * (ny + 3)
        n = self.NC + 2
        if n >= 2**31 - 1:
            raise InvalidMap(
                f"cost: shape {grid.shape} has too many corners for Theta* (max 2**31 - 3 padded)"
            )
        self.pc: np.ndarray = _PADDED.get(grid)
        # Untouched pages of np.empty/np.zeros cost no memory, so a short query stays small.
        self.g = np.empty(n, dtype=np.float64)
        self.parent = np.empty(n, dtype=np.int32)
        self.stamp = np.zeros(n, dtype=np.uint32)
        self.flag = np.zeros(n, dtype=np.uint8)
        self.bg = np.empty(n, dtype=np.float64)
        self.bpar = np.empty(n, dtype=np.int32)
        self.heap = heap_new(4096)
        self.tag = 0

    def node_xy(
        self, nodes: np.ndarray, s_xy: tuple[float, float], g_xy: tuple[float, float]
    ) -> np.ndarray:
        """Cell-unit coordinates ``(N, 2)`` of nodes (corners, S = NC, G = NC + 1)."""
        nodes = np.asarray(nodes, dtype=np.int64)
        r, c = np.divmod(nodes, self.Wc)
        out = np.stack([c - 1.0, r - 1.0], axis=1)
        out[nodes == self.NC] = s_xy
        out[nodes == self.NC + 1] = g_xy
        return out


_WORKSPACES = WorkspaceCache(_Workspace, per_thread=True)


def _workspace(grid: GridMap) -> _Workspace:
    """The reusable workspace of ``grid`` (see :class:`~terrapath.search._common.WorkspaceCache`)."""
    return _WORKSPACES.get(grid)


def _corner_heuristic(
    grid: GridMap, ws: _Workspace, gx: float, gy: float, w: float, terrain: TerrainField | None
) -> np.ndarray:
    """``w x`` the lattice's cost-to-go bound at every corner node (cell units); 0 at S and G
    (where the Euclidean term then holds), ``inf`` off the map."""
    from .steering_lattice import POINT_GOAL_TOLERANCE_CELLS, bound_fields

    a, bc, _ = bound_fields(grid, gx, gy, POINT_GOAL_TOLERANCE_CELLS, terrain)
    ny, nx = grid.shape
    h = np.full(ws.NC + 2, np.inf)
    h[: ws.NC].reshape(ny + 3, ws.Wc)[1 : ny + 2, 1 : nx + 2] = w * np.maximum(a, bc)
    h[ws.NC :] = 0.0
    return h


# ---------------------------------------------------------------------------- adapters
def _plan(
    q: Query[ThetaStarOptions],
    start: PointLike,
    goal: PointLike,
    heading: float,
    lazy: bool,
    terrain: TerrainField | None = None,
) -> PlanResult:
    grid, opts, method = q.grid, q.options, q.method
    sx, sy, _, _ = endpoint_in_cells(grid, start, "start")
    gx, gy, _, _ = endpoint_in_cells(grid, goal, "goal")
    ws = _workspace(grid)
    ny, nx = grid.shape
    box = np.array(
        [
            *_corner_range(gx, nx),
            *_corner_range(gy, ny),
            *_corner_range(sx, nx),
            *_corner_range(sy, ny),
        ],
        dtype=np.int64,
    )
    w = opts.heuristic_weight
    cmin = grid.min_cost
    terr = None
    if terrain is not None:
        # Direction-dependent segment weights (terrapath._core.terrain_segment); the bound of
        # every weight per unit length is the minimum cost, or the minimum pace for time.
        terr = (terrain.gx, terrain.gy, terrain.speed_mps, terrain.params)
        if terrain.objective == "time":
            cmin = terrain.min_pace_s_per_m
        q.stats["objective_kind"] = terrain.objective
    hscale = w * cmin
    hnode = (
        _corner_heuristic(grid, ws, gx, gy, w, terrain) if opts.heuristic == "cost-to-go" else None
    )
    snode = ws.NC
    tag = ws.next_tag()
    ws.stamp[snode] = tag
    ws.g[snode] = 0.0
    ws.parent[snode] = -1
    ws.flag[snode] = 0
    keys, ties, items = ws.heap
    keys[0], ties[0], items[0] = hscale * math.hypot(gx - sx, gy - sy), 0.0, snode
    state = new_state(1, snode, 0, 0)  # + segment walks, re-queued nodes
    fstate = np.array([np.inf])
    heap = [keys, ties, items]

    def step(todo: int) -> bool:
        heap[:] = theta_search(
            grid.cost,
            ws.pc,
            ws.W,
            ws.Wc,
            sx,
            sy,
            gx,
            gy,
            box,
            hscale,
            cmin,
            lazy,
            ws.g,
            ws.parent,
            ws.stamp,
            ws.flag,
            ws.bg,
            ws.bpar,
            tag,
            *heap,
            state,
            fstate,
            todo,
            terr,
            hnode,
        )
        return state[ST_STATUS] == LIMIT

    limit_hit = run_chunked(
        step, lambda: int(state[ST_EXPANSIONS]), opts.max_expansions, opts.max_time_s, q.t0
    )
    keys, ties, items = heap
    ws.heap = (keys, ties, items)
    expansions = int(state[ST_EXPANSIONS])
    code = int(state[ST_STATUS])
    stats = q.stats
    stats.update(
        heuristic_weight=w,
        segment_walks=int(state[ST_WALKS]),
        start_cells=(sx, sy),
        goal_cells=(gx, gy),
    )
    if lazy:
        stats["requeued"] = int(state[ST_REQUEUED])
    if code == EXHAUSTED:
        return q.no_path(expansions)
    node = int(state[ST_NODE])
    nodes = extract_path(ws.parent, node)
    cells = ws.node_xy(nodes, (sx, sy), (gx, gy))
    keep = np.ones(len(cells), dtype=bool)
    keep[1:] = (np.diff(cells, axis=0) != 0.0).any(axis=1)
    cells = cells[keep]
    xy = grid.grid_to_world(cells)
    xy[0] = check_point(start, "start")
    if code == FOUND:
        xy[-1] = check_point(goal, "goal")
        status = Status.EXACT if w == 1.0 else Status.APPROXIMATE
    else:
        status = Status.TIMEOUT
        stats["limit"] = limit_hit
    stats["g_cells"] = float(ws.g[node])
    if terrain is not None:
        stats["objective"] = float(grid.cells_to_metres(float(ws.g[node])))
    cost = path_cost(grid, xy)
    if not math.isfinite(cost):
        raise RuntimeError(
            f"{method}: the path from {start} to {goal} fails the exact blocking check; "
            "this is a bug in terrapath, please report it"
        )
    path = Path.from_xy(xy, start_yaw=heading)
    return q.found(status, path, cost, expansions)


def plan_theta_star(
    grid: GridMap,
    start: PointLike,
    goal: PointLike,
    options: ThetaStarOptions | None = None,
    *,
    heading: float = 0.0,
    goal_heading: float | None = None,
    vehicle: Vehicle | None = None,
    terrain: TerrainField | None = None,
) -> PlanResult:
    """Plan an any-angle path from ``start`` to ``goal`` with Theta* on the corner lattice.

    Parameters
    ----------
    grid : GridMap
    start, goal : (float, float)
        World coordinates in metres, anywhere on the map outside lethal cells (a point on the
        boundary of a free cell is accepted); not snapped.
    options : ThetaStarOptions, optional
    heading : float
        Start yaw in radians; the yaw of a one-point path.
    goal_heading : float or None
        Ignored (a point path has no heading constraint).
    vehicle : Vehicle or None
        Ignored: Theta* plans for a point. Plan on ``grid.inflate_for(vehicle)`` to keep the body
        clear.
    terrain : TerrainField or None
        Set by ``tp.plan`` on a map with an ``elevation`` layer or for ``objective="time"``:
        every segment weighs the direction-dependent rule in each cell it enters
        (:func:`terrapath._core.terrain_segment.segment_weight`; infeasible pitch or roll is no
        line of sight), the heuristic is Euclidean x the minimum pace in time mode, and
        ``stats["objective"]`` is the search's value (seconds for time).

    Returns
    -------
    PlanResult
        ``path``: polyline (world metres, shape (N, 2)) from exactly ``start`` to exactly ``goal``
        whose inner vertices are cell corners; ``cost`` = ``path_cost(grid, path)`` (cost x
        metres); ``status`` EXACT (``w == 1``), APPROXIMATE (``w > 1``), NO_PATH, or TIMEOUT with
        the path to the expanded node nearest the goal. ``stats``: ``heuristic_weight``,
        ``segment_walks`` (line-of-sight / cost walks), ``g_cells`` (the search's cost in cell
        units), ``start_cells``/``goal_cells`` and, on TIMEOUT, ``limit``.

    Raises
    ------
    OutOfBounds, StartBlocked, GoalBlocked, InvalidParameter
    """
    q = Query.begin("theta-star", grid, options, ThetaStarOptions)
    return _plan(q, start, goal, heading, lazy=False, terrain=terrain)


def plan_lazy_theta_star(
    grid: GridMap,
    start: PointLike,
    goal: PointLike,
    options: LazyThetaStarOptions | None = None,
    *,
    heading: float = 0.0,
    goal_heading: float | None = None,
    vehicle: Vehicle | None = None,
    terrain: TerrainField | None = None,
) -> PlanResult:
    """Plan an any-angle path with Lazy Theta* (line-of-sight checks deferred to expansion).

    Same parameters and result as :func:`plan_theta_star`; ``stats`` also has ``requeued``, the
    number of nodes whose verified cost exceeded their queued key and went back to the queue. On
    uniform maps Lazy Theta* walks far fewer segments than Theta* for about the same path; on
    weighted terrain a deferred shortcut is queued with its lower bound (Euclidean length x the
    minimum cell cost), so more nodes are re-queued and the path can be a little dearer than
    Theta*'s.
    """
    # Any ThetaStarOptions will do (the fields are the same); the default is the lazy class.
    opts = options if options is not None else LazyThetaStarOptions()
    q = Query.begin("lazy-theta-star", grid, opts, ThetaStarOptions)
    return _plan(q, start, goal, heading, lazy=True, terrain=terrain)
