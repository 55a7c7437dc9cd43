"""Search heuristics: the exact cost-to-go field of the 8-connected grid (Dijkstra 1959).

:func:`cost_to_go` runs one Dijkstra search from the goal over the same graph as grid A*
(:mod:`terrapath.search.astar`), so ``cost_to_go(grid, goal)[iy, ix]`` is the optimal A* cost from
cell ``(ix, iy)`` to the goal. It is an admissible, consistent and obstacle-aware heuristic for
searches whose steps cost at least the grid path's (Hybrid A* uses it that way).
"""

from __future__ import annotations

import numpy as np

from .._core.dijkstra import dijkstra_field
from ..maps.grid import GridMap
from ..types import PointLike
from ._common import check_point
from .astar import workspace

__all__ = ["cost_to_go"]

_FIELDS: list[tuple[GridMap, tuple[int, int], np.ndarray]] = []
_FIELDS_SIZE = 4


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
        raise GoalBlocked(
            f"goal: ({gxy[0]:g}, {gxy[1]:g}) m lies in lethal cell (ix={gx}, iy={gy})"
        )
    for g, cell, field in _FIELDS:
        if g is grid and cell == (gx, gy):
            return field
    ws = workspace(grid)
    dist = dijkstra_field(ws.hcost, ws.mask, ws.W, ws.flat(gx, gy))
    field = grid.cells_to_metres(np.ascontiguousarray(dist.reshape(ws.H, ws.W)[1:-1, 1:-1]))
    field.flags.writeable = False
    _FIELDS.insert(0, (grid, (gx, gy), field))
    del _FIELDS[_FIELDS_SIZE:]
    return field
