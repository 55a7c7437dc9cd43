"""Search heuristics: the exact cost-to-go field of the 8-connected grid (Dijkstra 1959).

:func:`cost_to_go` runs one Dijkstra search from the goal over the same graph as grid A*
(:mod:`terrapath.search.astar`), so ``cost_to_go(grid, goal)[iy, ix]`` is the optimal A* cost from
cell ``(ix, iy)`` to the goal. It is an admissible, consistent and obstacle-aware heuristic for
searches whose steps cost at least the grid path's (Hybrid A* uses it that way).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._core.dijkstra import dijkstra_field
from ..maps.grid import GridMap
from ..types import PointLike
from ._common import WorkspaceCache, check_point
from .astar import map_data

if TYPE_CHECKING:
    from .terrain_field import TerrainField

__all__ = ["cost_to_go", "min_pace", "remember_cost_to_go"]


def _new_field(grid: GridMap, gx: int, gy: int) -> np.ndarray:
    """One Dijkstra search from the goal cell ``(gx, gy)`` over A*'s graph (read-only result)."""
    m = map_data(grid)
    dist = dijkstra_field(m.hcost, m.mask, m.W, (gy + 1) * m.W + gx + 1)
    field = grid.cells_to_metres(np.ascontiguousarray(dist.reshape(m.H, m.W)[1:-1, 1:-1]))
    field.flags.writeable = False
    return field


#: The few most recent fields per (map, goal cell): read-only once built, so shared by every
#: thread (docs/architecture.md, "Threads").
_FIELDS = WorkspaceCache(_new_field, size=4)


def cost_to_go(grid: GridMap, goal_xy: PointLike) -> np.ndarray:
    """Optimal 8-connected path cost from every cell to the goal's cell.

    Parameters
    ----------
    grid : GridMap
    goal_xy : (float, float)
        Goal in world metres; it snaps to its cell.

    Returns
    -------
    ndarray, shape (ny, nx), read-only
        Cost in world units (cost per metre x metres) of the cheapest no-corner-cutting
        8-connected path from each cell centre to the goal cell's centre; ``inf`` where the goal is
        unreachable or the cell is lethal. The few most recent fields are cached per
        ``(grid identity, goal cell)``.

    Raises
    ------
    OutOfBounds, GoalBlocked
        Goal off the map or in a lethal cell.
    """
    from ..errors import GoalBlocked

    gxy = check_point(goal_xy, "goal")
    gx, gy = grid.world_to_cell(*gxy, what="goal")
    if grid.lethal[gy, gx]:
        from ..maps.endpoints import blocked_message

        raise GoalBlocked(blocked_message(grid, gxy, "goal", cell=(gx, gy)))
    field: np.ndarray = _FIELDS.get(grid, gx, gy)
    return field


def remember_cost_to_go(grid: GridMap, goal_xy: PointLike, field: np.ndarray) -> None:
    """Hand :func:`cost_to_go` a field computed elsewhere for ``(grid, goal)``.

    The drive's ``incremental`` re-planner repairs the field between re-plans
    (:class:`~terrapath.search.dstar_lite.IncrementalCostToGo`, equal to a fresh
    :func:`cost_to_go` of the same map) and remembers it for the map it plans on, so the
    method's own search reads the repaired field instead of running Dijkstra again.
    """
    gxy = check_point(goal_xy, "goal")
    cell = grid.world_to_cell(*gxy, what="goal")
    f = np.asarray(field, dtype=np.float64)
    if f.shape != grid.shape:
        from ..errors import InvalidParameter

        raise InvalidParameter(f"field: must have the map's shape {grid.shape}, got {f.shape}")
    _FIELDS.put(grid, (int(cell[0]), int(cell[1])), f)


def min_pace(field: TerrainField) -> np.ndarray:
    """Least seconds per metre of each cell in any heading, under ``field``'s time model.

    ``1 / terrain speed`` (every time weight of :func:`terrapath._core.attitude.weight_at` and
    every curvature floor is at least that), ``inf`` on lethal cells and on cells too steep to
    cross in any heading (slope above ``vehicle.max_tan_slope``, or unknown). A cost per metre
    for a cost-to-go in seconds (the car-like methods' time heuristics): every path's time is at
    least its line integral.

    >>> import numpy as np, terrapath as tp
    >>> from terrapath.search.terrain_field import terrain_field
    >>> f = terrain_field(tp.GridMap(np.ones((2, 2))), tp.Vehicle(), tp.SpeedModel(), "time")
    >>> min_pace(f).round(4).tolist()
    [[0.4474, 0.4474], [0.4474, 0.4474]]
    """
    lim = field.vehicle.max_tan_slope
    with np.errstate(invalid="ignore", divide="ignore"):
        ok = (field.speed_mps > 0.0) & (np.hypot(field.gx, field.gy) <= lim + 1e-12)
        pace = np.where(ok, 1.0 / field.speed_mps, np.inf)
    return np.ascontiguousarray(pace)
