"""``astar-smooth``: 8-connected A*, then cost-aware line-of-sight post-smoothing.

Post-smoothing of grid paths ("A* PS") is the baseline of Nash, Daniel, Koenig and Felner,
"Theta*: Any-Angle Path Planning on Grids" (JAIR 2010), and the report's second method. The
report's version took every shortcut with line of sight; on terrain-cost maps that drives
straight through dear cells and, with a coarse sight test, clips inflated obstacles. Here a
shortcut is taken only if it is not blocked (the exact segment test of docs/conventions.md) *and*
its exact line integral is not above the cost of the sub-path it replaces, so smoothing never
raises the path's cost.

Algorithm
---------
1. A* (:func:`terrapath.search.astar.plan_astar_canonical`) between the cells of start and goal
   gives a path through cell centres. It is the A* search that never moves a uniform map on to
   JPS+: the smoothed path depends on which of the equally cheap grid paths A* returns, and
   JPS+ breaks those ties differently, so the same query on the same map always gets the same
   answer, whatever the map served before.
2. The exact start point is put in front of it and the exact goal point behind it. Each lies in
   (the closed square of) the free cell whose centre it joins, so the joining segment is always
   free; the path then begins at the requested start and ends at the requested goal.
3. Corner refinement (:func:`terrapath._core.theta_star.refine_corners`): a grid path turns at
   cell centres, half a cell off the obstacle corners that a shortest path wraps around (in a
   maze of 2-cell corridors that alone costs about 10% of length). Each turning vertex moves to
   the corner of its cell that lowers the cost of its two segments most, if any does.
4. Greedy furthest-reachable shortcutting (:func:`terrapath._core.theta_star.smooth_polyline`):
   from the current anchor, later waypoints are tried in order and the furthest one whose
   shortcut is free and not dearer than the sub-path becomes the next anchor; the scan gives up
   after ``smoothing_lookahead`` rejected waypoints in a row. Steps 3 and 4 alternate for a few
   rounds (until no vertex moves), then a last shortcut pass runs.

Every step keeps the path free (including the pinch-corner vertex rule) and never raises its
cost, so the result costs at most the A* path joined to the exact endpoints
(``stats["unsmoothed_cost"]``).

Status follows A*'s: EXACT or APPROXIMATE (``heuristic_weight > 1``) when the goal is reached
(EXACT refers to the A* search; the smoothed path is no longer the optimum of any graph), NO_PATH,
or TIMEOUT with the smoothed path to the cell A* reached nearest the goal.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._core.terrain_segment import segment_weight
from .._core.theta_star import refine_corners, smooth_polyline
from ..config import (
    heuristic_weight_option,
    max_expansions_option,
    option,
    option_like,
    validate_options,
)
from ..maps.grid import GridMap
from ..path.metrics import path_cost
from ..path.path import Path
from ..types import PointLike
from ._common import Query, check_point
from .astar import AStarOptions, plan_astar_canonical
from .result import PlanResult, Status
from .theta_star import endpoint_in_cells

if TYPE_CHECKING:
    from ..motion.vehicle import Vehicle
    from .terrain_field import TerrainField

__all__ = ["AStarSmoothOptions", "plan_astar_smooth", "smooth_path_cells", "smooth_repaired_path"]

_METHOD = "astar-smooth"
#: Relative slack when comparing a shortcut's cost with the sub-path's (rounding of collinear
#: pieces); a fixed numerical constant, not a tunable.
_REL_TOL = 1e-12
#: Rounds of (move turns onto corners, shortcut) before the final shortcut pass.
_ROUNDS = 3


@dataclass(frozen=True)
class AStarSmoothOptions:
    """Options of ``method="astar-smooth"``.

    Attributes
    ----------
    heuristic_weight : float, default 1.0
        ``w >= 1`` for the A* search (see :class:`~terrapath.search.astar.AStarOptions`).
    max_expansions : int or None
        A* expansion limit (> 0); ``None``: none.
    max_time_s : float or None, default 30.0
        A* wall-time limit in seconds (> 0); ``None``: none. The default is A*'s (see
        ``AStarOptions``: only a map of 10^8 cells or more needs longer).
    jump_points : {"auto", "always", "never"} or bool, default "auto"
        Jump point search for the A* stage (uniform maps only; see ``AStarOptions``).
    smoothing_lookahead : int, default 8
        Waypoints the greedy shortcut scan goes on trying after its last accepted shortcut
        before it stops (>= 1). Larger values find longer shortcuts on weighted terrain at the
        price of more segment walks.
    """

    heuristic_weight: float = heuristic_weight_option()
    max_expansions: int | None = max_expansions_option()
    max_time_s: float | None = option_like(AStarOptions, "max_time_s")
    jump_points: str = option_like(AStarOptions, "jump_points")
    smoothing_lookahead: int = option(8, ge=1)

    def __post_init__(self) -> None:
        validate_options(self)

    def astar_options(self) -> AStarOptions:
        """The options of the A* stage."""
        return AStarOptions(
            heuristic_weight=self.heuristic_weight,
            max_expansions=self.max_expansions,
            max_time_s=self.max_time_s,
            jump_points=self.jump_points,
        )


def _terr(terrain: TerrainField | None) -> tuple[np.ndarray, ...] | None:
    """The kernels' terrain tuple (:mod:`terrapath._core.terrain_segment`), or None."""
    if terrain is None:
        return None
    return (terrain.gx, terrain.gy, terrain.speed_mps, terrain.params)


def _weight_cells(grid: GridMap, terr: tuple[np.ndarray, ...], pts: np.ndarray) -> float:
    """Integral of the direction-dependent weight along a polyline in cell units (cell units)."""
    return float(
        sum(
            segment_weight(grid.cost, *terr, float(a[0]), float(a[1]), float(b[0]), float(b[1]))
            for a, b in itertools.pairwise(pts)
        )
    )


def smooth_path_cells(
    grid: GridMap,
    cells: np.ndarray,
    lookahead: int = 8,
    terrain: TerrainField | None = None,
) -> np.ndarray:
    """Cost-aware line-of-sight smoothing of a polyline given in cell units.

    Parameters
    ----------
    grid : GridMap
    cells : ndarray, shape (N, 2)
        Vertices in cell units (``GridMap.world_to_grid``).
    lookahead : int
        See :attr:`AStarSmoothOptions.smoothing_lookahead`.
    terrain : TerrainField or None
        With a terrain field the costs compared are the direction-dependent segment weights
        (:func:`terrapath._core.terrain_segment.segment_weight`): a shortcut or corner move is
        taken only when it is feasible (pitch and roll within the limits in every cell it
        enters) and not worse under those weights.

    Returns
    -------
    ndarray, shape (M, 2)
        The kept vertices, first and last included; its ``path_cost`` (with ``terrain``: its
        weight integral) is at most the input's.
    """
    c = np.array(cells, dtype=np.float64).reshape(-1, 2)
    xs, ys = np.ascontiguousarray(c[:, 0]), np.ascontiguousarray(c[:, 1])
    terr = _terr(terrain)
    for _ in range(_ROUNDS):
        if refine_corners(grid.cost, xs, ys, terr) == 0:
            break
        keep = smooth_polyline(grid.cost, xs, ys, int(lookahead), _REL_TOL, terr)
        xs, ys = xs[keep], ys[keep]
    keep = smooth_polyline(grid.cost, xs, ys, int(lookahead), _REL_TOL, terr)
    return np.stack([xs[keep], ys[keep]], axis=1)


def _join_endpoints(
    grid: GridMap,
    centres_xy: np.ndarray,
    start_cells: PointLike | None,
    goal_cells: PointLike | None,
) -> np.ndarray:
    """Step 2: the exact start (and goal) put around a cell-centre path; cell units, no repeats."""
    parts = [grid.world_to_grid(np.asarray(centres_xy, np.float64))]
    if start_cells is not None:
        parts.insert(0, np.array([start_cells]))
    if goal_cells is not None:
        parts.append(np.array([goal_cells]))
    pts = np.concatenate(parts)
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = (np.diff(pts, axis=0) != 0.0).any(axis=1)
    return pts[keep]


def smooth_repaired_path(
    grid: GridMap,
    xy: np.ndarray,
    start: PointLike,
    goal: PointLike,
    options: AStarSmoothOptions | None = None,
) -> np.ndarray:
    """``astar-smooth``'s post-processing applied to a grid path found by another search.

    The steps 2 to 4 of :func:`plan_astar_smooth` (exact endpoints joined, corner refinement,
    cost-aware shortcuts) on a path through cell centres, such as the path D* Lite
    (``tp.IncrementalPlanner(method="astar")``) repairs while driving: that path and the A*
    stage's have the same cost, so the result is an ``astar-smooth`` path.

    Parameters
    ----------
    grid : GridMap
        The map the path was planned on.
    xy : ndarray, shape (N, 2)
        Cell-centre path in world metres, from the cell of ``start`` to the cell of ``goal``.
    start, goal : (float, float)
        The exact endpoints, world metres, inside (the closed squares of) the first and last
        cells of ``xy``.
    options : AStarSmoothOptions, optional
        Its ``smoothing_lookahead`` is used.

    Returns
    -------
    ndarray, shape (M, 2)
        World metres from exactly ``start`` to exactly ``goal``; its ``path_cost`` is at most
        that of ``xy`` with the endpoints joined.

    Examples
    --------
    >>> g = GridMap(np.ones((5, 5)))
    >>> smooth_repaired_path(g, [[0.5, 0.5], [1.5, 1.5], [2.5, 1.5], [3.5, 1.5]],
    ...                      (0.5, 0.5), (3.5, 1.5)).tolist()
    [[0.5, 0.5], [3.5, 1.5]]
    """
    opts = options if options is not None else AStarSmoothOptions()
    s_xy, g_xy = check_point(start, "start"), check_point(goal, "goal")
    pts = _join_endpoints(grid, xy, grid.world_to_grid(s_xy), grid.world_to_grid(g_xy))
    out = grid.grid_to_world(smooth_path_cells(grid, pts, opts.smoothing_lookahead))
    out[0], out[-1] = s_xy, g_xy
    return out


def plan_astar_smooth(
    grid: GridMap,
    start: PointLike,
    goal: PointLike,
    options: AStarSmoothOptions | None = None,
    *,
    heading: float = 0.0,
    goal_heading: float | None = None,
    vehicle: Vehicle | None = None,
    terrain: TerrainField | None = None,
) -> PlanResult:
    """Plan with A* and smooth the path by cost-aware line-of-sight shortcuts.

    Parameters
    ----------
    grid : GridMap
    start, goal : (float, float)
        World coordinates in metres; a point on the boundary of a free cell is accepted (A* then
        starts from that free cell).
    options : AStarSmoothOptions, optional
    heading : float
        Start yaw in radians; the yaw of a one-point path.
    goal_heading, vehicle
        Ignored (a point planner; plan on ``grid.inflate_for(vehicle)`` to keep the body clear).
    terrain : TerrainField or None
        Set by ``tp.plan`` (slopes, ``objective="time"``): A* with the direction-dependent
        weights, then shortcuts only where feasible and not worse under the same weights.
        An exact endpoint whose join to its cell centre breaks the attitude limits is left out
        (``stats["exact_endpoints"]`` False). ``stats["objective"]``: the smoothed path's
        weight integral (seconds for time), ``stats["astar_objective"]`` the A* stage's.

    Returns
    -------
    PlanResult
        ``path`` from exactly ``start`` to exactly ``goal`` (world metres, shape (N, 2));
        ``cost`` = ``path_cost(grid, path)``; ``expansions`` of the A* stage; ``stats``:
        ``astar_cost`` (A*'s cell-centre path), ``unsmoothed_cost`` (that path with the exact
        endpoints joined: smoothing never exceeds it), ``astar_points``, ``jump_points``,
        ``heuristic_weight`` and, on TIMEOUT, ``limit``.

    Raises
    ------
    OutOfBounds, StartBlocked, GoalBlocked, InvalidParameter
    """
    q = Query.begin(_METHOD, grid, options, AStarSmoothOptions)
    opts = q.options
    s_xy = check_point(start, "start")
    g_xy = check_point(goal, "goal")
    sx, sy, six, siy = endpoint_in_cells(grid, s_xy, "start")
    gx, gy, gix, giy = endpoint_in_cells(grid, g_xy, "goal")
    res = plan_astar_canonical(
        grid,
        grid.cell_center(six, siy),
        grid.cell_center(gix, giy),
        opts.astar_options(),
        heading=heading,
        terrain=terrain,
    )
    stats = q.stats
    stats.update(res.stats)
    stats["astar_cost"] = res.cost
    if res.path is None:  # NO_PATH (an A* TIMEOUT keeps the path to its best cell)
        return q.no_path(res.expansions)
    join_s: PointLike | None = (sx, sy)
    join_g: PointLike | None = None if res.status is Status.TIMEOUT else (gx, gy)
    terr = _terr(terrain)
    if terr is not None:
        # An exact endpoint joins its cell centre only where that short segment is feasible
        # (its heading may break the pitch or roll limit); else the path ends at the centre.
        c0 = grid.world_to_grid(res.path.xy[[0, -1]])
        if not math.isfinite(_weight_cells(grid, terr, np.array([(sx, sy), c0[0]]))):
            join_s = None
        if join_g is not None and not math.isfinite(
            _weight_cells(grid, terr, np.array([c0[1], (gx, gy)]))
        ):
            join_g = None
        stats["exact_endpoints"] = join_s is not None and join_g is not None
        stats["astar_objective"] = res.stats["objective"]
    pts = _join_endpoints(grid, res.path.xy, join_s, join_g)
    stats["astar_points"] = len(res.path)
    stats["unsmoothed_cost"] = path_cost(grid, grid.grid_to_world(pts))
    cells_out = smooth_path_cells(grid, pts, opts.smoothing_lookahead, terrain)
    xy = grid.grid_to_world(cells_out)
    if join_s is not None:
        xy[0] = s_xy
    if join_g is not None:
        xy[-1] = g_xy
    if terr is not None:
        stats["objective"] = float(grid.cells_to_metres(_weight_cells(grid, terr, cells_out)))
    cost = path_cost(grid, xy)
    if not math.isfinite(cost):
        raise RuntimeError(
            f"{_METHOD}: the smoothed path from {s_xy} to {g_xy} fails the exact blocking check; "
            "this is a bug in terrapath, please report it"
        )
    path = Path.from_xy(xy, start_yaw=heading)
    status = (
        res.status
        if res.status is not Status.EXACT or opts.heuristic_weight == 1.0
        else Status.APPROXIMATE
    )
    return q.found(status, path, cost, res.expansions)
