"""Field D*: interpolated any-angle planning on the corner lattice (Ferguson and Stentz 2006).

D. Ferguson and A. Stentz, "The Field D* Algorithm for Improved Path Planning and Replanning in
Uniform and Non-Uniform Cost Environments", Journal of Field Robotics 23(2), 2006.

The adapter between the public API and the kernels of :mod:`terrapath._core.field_dstar`: it
validates the options and endpoints, converts them to cell units through the :class:`GridMap`
(start and goal are *not* snapped to cells: they join the corner lattice exactly through the cells
that contain them), keeps per-map buffers between queries, runs the backward search in chunks so
that ``max_time_s`` is honoured, extracts the path by interpolated descent from the start and
builds the :class:`PlanResult`.

Nodes are cell corners; a node's cost-to-goal is the minimum over the 8 cell edges around it of
the closed-form cost of crossing the adjacent cell to a point of that edge, with the cost-to-goal
interpolated linearly along the edge. The reported ``cost`` is the exact line integral of cell cost
along the extracted polyline (``path_cost``), which differs slightly from the interpolated
``stats["g_start"]``. A returned path never enters a lethal cell, runs between two lethal cells or
squeezes through a corner shared by two diagonally touching lethal cells (docs/conventions.md):
the adapter checks it with the exact segment kernel and raises rather than return a blocked path.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._core.field_dstar import (
    EXTRACT_OK,
    extract_path,
    search,
    seed_goal,
    start_cost,
    usable_nodes,
)
from .._core.protocol import (
    EXHAUSTED,
    FOUND,
    FS_G_START,
    LIMIT,
    ST_EXPANSIONS,
    ST_STATUS,
    new_state,
)
from ..config import (
    heuristic_weight_option,
    max_expansions_option,
    max_time_option,
    validate_options,
)
from ..errors import GoalBlocked, InvalidMap, StartBlocked
from ..maps.endpoints import blocked_message
from ..maps.grid import GridMap
from ..path.metrics import path_cost
from ..path.path import Path
from ..types import PointLike
from ._common import Query, WorkspaceCache, check_point, run_chunked
from .result import PlanResult, Status

if TYPE_CHECKING:
    from ..motion.vehicle import Vehicle
    from .terrain_field import TerrainField

__all__ = [
    "FieldDStarOptions",
    "check_touches_free",
    "padded_point",
    "plan_field_dstar",
    "touches_free",
]

_METHOD = "field-dstar"
_INV_SQRT2 = 1.0 / math.sqrt(2.0)
#: start/goal coordinates (cell units) this close to a grid line are put on it, as the segment
#: kernel does, so that a point meant to lie on an edge or a corner joins the lattice there.
_SNAP_CELLS = 1e-9


@dataclass(frozen=True)
class FieldDStarOptions:
    """Options of ``method="field-dstar"``.

    Attributes
    ----------
    heuristic_weight : float, default 1.0
        ``w >= 1``: the search's heuristic is ``w`` x the Euclidean distance to the start x the
        map's minimum cell cost / sqrt(2) (the largest factor that keeps the interpolated search's
        keys monotone, see :mod:`terrapath._core.field_dstar`). ``w = 1`` gives the method's
        optimum under interpolation (``Status.EXACT``); ``w > 1`` expands fewer nodes for a
        possibly dearer path (``Status.APPROXIMATE``).
    max_expansions : int or None
        Stop after this many node expansions (> 0) and return ``Status.TIMEOUT``. ``None``: no
        limit.
    max_time_s : float or None, default 30.0
        Same, for wall time in seconds (> 0); checked every few thousand expansions; ``None``:
        no limit. The search ends by itself on any map (its nodes are the cells' corners):
        proving a goal unreachable on a 4000 x 4000 map of varied terrain takes about 10 s on
        a loaded 2-core machine, so the default budget stops only searches of far larger maps
        (docs/design-notes.md, default time budgets).
    """

    heuristic_weight: float = heuristic_weight_option()
    max_expansions: int | None = max_expansions_option()
    max_time_s: float | None = max_time_option(30.0)

    def __post_init__(self) -> None:
        validate_options(self)


# ---------------------------------------------------------------------------- per-map workspace
def _corner_arrays(grid: GridMap) -> tuple[np.ndarray, np.ndarray]:
    """``(cell, usable)``: the padded flat cell costs and usable corners of ``grid``, shared by
    every thread that plans on the map and never written (docs/architecture.md, "Threads")."""
    ny, nx = grid.shape
    WN, HN = nx + 3, ny + 3
    if WN * HN >= 2**31 - 1:
        raise InvalidMap(
            f"cost: shape {grid.shape} has too many corners for Field D* (max 2**31 - 1 padded)"
        )
    cell = np.full((HN, WN), np.inf)
    cell[1 : ny + 1, 1 : nx + 1] = grid.cost
    flat = cell.reshape(-1)
    return flat, usable_nodes(flat, WN, HN)


_CORNERS = WorkspaceCache(_corner_arrays)


class _Workspace:
    """One thread's node buffers for one map (reused between its queries) and the map's shared
    padded cell costs and usable nodes.

    Nodes and cells share the row stride ``WN = nx + 3`` (:mod:`terrapath._core.field_dstar`).
    """

    __slots__ = ("HN", "WN", "cell", "g", "grid", "heap", "rhs", "usable")

    # Untouched pages of np.empty cost no memory: the heap arrays only ever hold the open nodes.

    def __init__(self, grid: GridMap) -> None:
        ny, nx = grid.shape
        self.grid = grid
        self.WN, self.HN = nx + 3, ny + 3
        n = self.WN * self.HN
        self.cell, self.usable = _CORNERS.get(grid)
        self.g = np.empty(n, dtype=np.float64)
        self.rhs = np.empty(n, dtype=np.float64)
        self.heap = (
            np.empty(n, dtype=np.float64),
            np.empty(n, dtype=np.float64),
            np.empty(n, dtype=np.int32),
            np.empty(n, dtype=np.int32),
        )


_WORKSPACES = WorkspaceCache(_Workspace, per_thread=True)


def _workspace(grid: GridMap) -> _Workspace:
    """The reusable workspace of ``grid`` (see :class:`~terrapath.search._common.WorkspaceCache`)."""
    return _WORKSPACES.get(grid)


def padded_point(grid: GridMap, xy: tuple[float, float]) -> tuple[float, float]:
    """World metres -> padded cell units (real corner (X, Y) is (X + 1, Y + 1)), snapped to lines.

    The lattice of the Field D* kernels (one-shot and incremental) has a one-cell lethal border.

    >>> import numpy as np
    >>> padded_point(GridMap(np.ones((4, 4)), resolution=0.5), (1.0, 0.25))
    (3.0, 1.5)
    """
    p = grid.world_to_grid(xy)
    out = []
    for v in (float(p[0]), float(p[1])):
        r = math.floor(v + 0.5)
        out.append((r if abs(v - r) <= _SNAP_CELLS else v) + 1.0)
    return out[0], out[1]


def touches_free(cell: np.ndarray, wn: int, px: float, py: float) -> bool:
    """Whether some free cell's closed square contains the padded point ``(px, py)``.

    ``cell`` holds the padded flat cell costs (row stride ``wn``, ``inf`` for lethal).
    """
    i0, j0 = math.floor(px), math.floor(py)
    xs = (i0 - 1, i0) if i0 == px else (i0,)
    ys = (j0 - 1, j0) if j0 == py else (j0,)
    return any(math.isfinite(cell[j * wn + i]) for j in ys for i in xs)


def check_touches_free(
    cell: np.ndarray,
    wn: int,
    px: float,
    py: float,
    xy: tuple[float, float],
    cell_ix: tuple[int, int],
    what: str,
    err: type,
    *,
    grid: GridMap,
) -> None:
    """Raise ``err`` unless :func:`touches_free` (the point ``xy``, in cell ``cell_ix``).

    A corner-lattice planner takes points on cell edges and corners as they are (the Anya and
    Polyanya benchmarks put start and goal on corners), so a point on the boundary of a free cell
    is not blocked even where the half-open rule of ``GridMap.world_to_cell`` names a lethal cell.
    The message (:func:`~terrapath.maps.endpoints.blocked_message`) gives the nearest point that
    is free on ``cell`` (the planner's current map) and whether ``grid`` was inflated.
    """
    if not touches_free(cell, wn, px, py):
        now = np.isinf(cell.reshape(-1, wn)[1 : grid.ny + 1, 1 : grid.nx + 1])
        raise err(
            blocked_message(
                grid, xy, what, cell=cell_ix, note=" and touches no free cell", lethal=now
            )
        )


# ---------------------------------------------------------------------------- adapter
def plan_field_dstar(
    grid: GridMap,
    start: PointLike,
    goal: PointLike,
    options: FieldDStarOptions | None = None,
    *,
    heading: float = 0.0,
    goal_heading: float | None = None,
    vehicle: Vehicle | None = None,
    terrain: TerrainField | None = None,
) -> PlanResult:
    """Plan an any-angle path from ``start`` to ``goal`` with Field D*.

    Parameters
    ----------
    grid : GridMap
    start, goal : (float, float)
        World coordinates in metres, anywhere on the map (not snapped to cells).
    options : FieldDStarOptions, optional
    heading : float
        Start yaw in radians; the yaw of the path's first waypoint if it has only one.
    goal_heading : float or None
        Ignored (the interpolated search has no heading).
    vehicle : Vehicle or None
        Ignored: Field D* plans for a point. Plan on ``grid.inflate_for(vehicle)`` to keep the
        body clear.

    Returns
    -------
    PlanResult
        ``path``: polyline from ``start`` to ``goal`` in world metres, shape (N, 2), whose inner
        waypoints lie on cell edges or corners; ``cost`` = ``path_cost(grid, path)``;
        ``stats``: ``g_start`` (the interpolated cost-to-goal at the start, cost x metres),
        ``heuristic_weight`` and, on ``TIMEOUT``, ``limit``. A ``TIMEOUT``
        has no path: the search runs backward from the goal, so nothing joins the start yet.

    Raises
    ------
    OutOfBounds, StartBlocked, GoalBlocked
        Start or goal off the map, or inside lethal cells (a point on the boundary of a free cell
        is accepted).
    InvalidParameter
        A start or goal that is not a pair of finite numbers.
    RuntimeError
        If the extracted path fails the exact blocking check (a bug: please report it).

    Notes
    -----
    With ``terrain`` (set by ``tp.plan`` on a map with an ``elevation`` layer or for
    ``objective="time"``) Field D* plans on its isotropic form (:func:`isotropic_weights`):
    one weight per cell, the cost (or, for time, ``1 / terrain speed`` in s/m), and lethal
    every cell whose slope exceeds the smaller of the pitch and roll limits, or is unknown.
    Every path it returns is then feasible in any heading; it may miss routes that need a
    heading-dependent traverse (docs/design-notes.md). ``stats["objective"]`` is the path's
    integral of that weight (seconds for time); the status is that of the isotropic search
    (``EXACT`` with ``heuristic_weight == 1``).
    """
    if terrain is not None:
        return _plan_isotropic(grid, start, goal, options, heading, terrain)
    q = Query.begin(_METHOD, grid, options, FieldDStarOptions)
    opts = q.options
    s_xy = check_point(start, "start")
    g_xy = check_point(goal, "goal")
    s_cell = grid.world_to_cell(*s_xy, what="start")  # OutOfBounds off the map
    g_cell = grid.world_to_cell(*g_xy, what="goal")
    sx, sy = padded_point(grid, s_xy)
    gx, gy = padded_point(grid, g_xy)
    ws = _workspace(grid)
    check_touches_free(ws.cell, ws.WN, sx, sy, s_xy, s_cell, "start", StartBlocked, grid=grid)
    check_touches_free(ws.cell, ws.WN, gx, gy, g_xy, g_cell, "goal", GoalBlocked, grid=grid)
    w = opts.heuristic_weight
    # The heuristic is w x min_cost x Euclidean distance / sqrt(2): with the full Euclidean
    # lower bound the keys are not monotone under interpolation (a node's value needs *both* ends
    # of an edge settled first) and the search re-expands nodes by the million; the 1/sqrt(2)
    # factor restores monotone keys (see terrapath._core.field_dstar), so with w = 1 each node's
    # value is final when it is expanded and settled nodes need no re-evaluation. With w > 1
    # settled nodes are not re-opened either (weighted A*).
    hw = w * grid.min_cost * _INV_SQRT2
    g, rhs = ws.g, ws.rhs
    g.fill(np.inf)
    rhs.fill(np.inf)
    keys, ties, items, pos = ws.heap
    size = seed_goal(ws.cell, ws.usable, ws.WN, gx, gy, sx, sy, hw, rhs, keys, ties, items, pos)
    state = new_state(size, -1, 0)  # no best node; + re-expansions
    fstate = np.array([start_cost(ws.cell, g, ws.WN, sx, sy, gx, gy)])

    def step(todo: int) -> bool:
        search(
            ws.cell,
            ws.usable,
            ws.WN,
            sx,
            sy,
            gx,
            gy,
            hw,
            False,
            g,
            rhs,
            keys,
            ties,
            items,
            pos,
            state,
            fstate,
            todo,
        )
        return state[ST_STATUS] == LIMIT

    limit_hit = run_chunked(
        step, lambda: int(state[ST_EXPANSIONS]), opts.max_expansions, opts.max_time_s, q.t0
    )
    expansions = int(state[ST_EXPANSIONS])
    g_start = float(grid.cells_to_metres(float(fstate[FS_G_START])))
    q.stats.update(heuristic_weight=w, g_start=g_start)
    code = int(state[ST_STATUS])
    if code == EXHAUSTED:
        return q.no_path(expansions)
    if code == LIMIT:
        return q.timeout(expansions, limit_hit)
    assert code == FOUND
    max_steps = 4 * ws.WN * ws.HN + 16
    ecode, xs, ys, n, _ = extract_path(ws.cell, g, ws.WN, sx, sy, gx, gy, max_steps)
    if ecode != EXTRACT_OK:
        raise RuntimeError(
            f"field-dstar: path extraction failed (code {ecode}) from start {s_xy} to goal {g_xy} "
            "after the search reached the start; this is a bug in terrapath, please report it"
        )
    cells = np.stack([xs[:n] - 1.0, ys[:n] - 1.0], axis=1)
    xy = grid.grid_to_world(cells)
    xy[0] = s_xy
    xy[-1] = g_xy
    keep = np.ones(len(xy), dtype=bool)
    keep[1:] = (np.diff(xy, axis=0) != 0.0).any(axis=1)
    xy = xy[keep]
    cost = path_cost(grid, xy)
    if not math.isfinite(cost):
        raise RuntimeError(
            f"field-dstar: the extracted path from {s_xy} to {g_xy} fails the exact blocking check "
            "(it would cross a lethal cell or a pinch corner); this is a bug in terrapath, please report it"
        )
    path = Path.from_xy(xy, start_yaw=heading)
    status = Status.EXACT if w == 1.0 else Status.APPROXIMATE
    return q.found(status, path, cost, expansions)


# ---------------------------------------------------------------------------- terrain
def isotropic_weights(grid: GridMap, terrain: TerrainField) -> np.ndarray:
    """Field D*'s one weight per cell for a terrain field (cost per metre, or s/m for time).

    The interpolation across a cell needs a weight that does not depend on the direction, so
    the slope enters conservatively: a cell whose slope (Horn's ``|grad z|``) exceeds
    ``min(max tan pitch, max tan roll)`` -- or is unknown -- is lethal, and every other cell is
    passable in every heading. Time: ``1 / terrain speed`` (the slowdown on a climb is not
    modelled; the time objective of the other grid methods is).

    Examples
    --------
    >>> import terrapath as tp
    >>> from terrapath.search.terrain_field import terrain_field
    >>> x = np.arange(4.0)
    >>> z = np.add.outer(0.0 * x, np.array([0.0, 0.0, 1.0, 2.0]))   # flat, then a 45 deg slope
    >>> grid = tp.GridMap(np.ones((4, 4))).with_layers(elevation=z)
    >>> isotropic_weights(grid, terrain_field(grid, tp.Vehicle(), None, "cost"))[0].tolist()
    [1.0, inf, inf, inf]
    """
    limit = min(terrain.vehicle.max_tan_pitch, terrain.vehicle.max_tan_roll)
    with np.errstate(invalid="ignore", divide="ignore"):
        slope = np.hypot(terrain.gx, terrain.gy)
        steep = ~(slope <= limit + 1e-12)  # NaN (unknown) is steep
        if terrain.objective == "time":
            w = np.where(terrain.speed_mps > 0.0, 1.0 / terrain.speed_mps, np.inf)
        else:
            w = np.array(terrain.cost, dtype=np.float64)
    return np.where(steep, np.inf, w)


def _plan_isotropic(
    grid: GridMap,
    start: PointLike,
    goal: PointLike,
    options: FieldDStarOptions | None,
    heading: float,
    terrain: TerrainField,
) -> PlanResult:
    """Field D* on :func:`isotropic_weights`; cost is the line integral on ``grid`` itself."""
    t0 = time.perf_counter()
    derived = GridMap(isotropic_weights(grid, terrain), grid.resolution, grid.origin)
    res = plan_field_dstar(derived, start, goal, options, heading=heading)
    stats = dict(res.stats, objective_kind=terrain.objective, isotropic=True)
    cost = math.inf
    if res.path is not None:
        stats["objective"] = path_cost(derived, res.path.xy)
        cost = path_cost(grid, res.path.xy)
    else:
        stats["objective"] = math.inf
    return dataclasses.replace(res, cost=cost, stats=stats, elapsed_s=time.perf_counter() - t0)
