"""Recovery of a drive that cannot go on from where the vehicle stands.

Two cases end in the same bounded manoeuvre -- brake to a stop, back up straight for
``recovery_backup_m`` (nav2's ``BackUp``), then re-plan with the drive's own method:

* the collision monitor stops the vehicle and no re-planned path lets it go on;
* a car-like method (``steering-lattice``, ``hybrid-astar``) finds no path from the vehicle's
  pose although the goal is still connected to it on the planning map: the pose (facing a wall,
  in a pocket narrower than a turn) leaves no forward way, a few metres back there is one.

:class:`RecoveryBudget` bounds the manoeuvres *per place*: at most ``max_recoveries`` in a row,
the count starting again once the vehicle has driven forward ``reset_after_m`` since the last
one (it got away). :func:`goal_connected` tells a pose problem from a closed map.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from ..maps.grid import GridMap

__all__ = ["RecoveryBudget", "goal_connected"]

_EIGHT = np.ones((3, 3), dtype=bool)


class RecoveryBudget:
    """At most ``max_recoveries`` recovery manoeuvres in a row at one place.

    Parameters
    ----------
    max_recoveries : int
        Manoeuvres allowed before the drive gives up (>= 0).
    reset_after_m : float
        Forward driving after the last manoeuvre, metres, after which the count starts again.

    Examples
    --------
    >>> b = RecoveryBudget(2, reset_after_m=5.0)
    >>> b.take(), b.take(), b.available()
    (1, 2, False)
    >>> b.drove_forward(3.0); b.available()
    False
    >>> b.drove_forward(2.5); b.available(), b.used, b.total
    (True, 0, 2)
    """

    def __init__(self, max_recoveries: int, reset_after_m: float) -> None:
        self.max_recoveries = int(max_recoveries)
        self.reset_after_m = float(reset_after_m)
        self.used = 0  # in the current series
        self.total = 0  # over the drive
        self._forward_m = 0.0

    def available(self) -> bool:
        """Whether another manoeuvre is allowed here."""
        return self.used < self.max_recoveries

    def take(self) -> int:
        """Count one manoeuvre; returns its number in the current series."""
        self.used += 1
        self.total += 1
        self._forward_m = 0.0
        return self.used

    def drove_forward(self, metres: float) -> None:
        """The vehicle drove ``metres`` forward; a series ends after ``reset_after_m``."""
        if self.used == 0:
            return
        self._forward_m += metres
        if self._forward_m >= self.reset_after_m:
            self.used = 0


def goal_connected(
    grid: GridMap, start_xy: tuple[float, float], goal_xy: tuple[float, float]
) -> bool:
    """Whether the cells of ``start_xy`` and ``goal_xy`` are joined by free (finite-cost) cells.

    Eight-connected, heading ignored: a necessary condition for any path on ``grid``, so a
    failed car-like query on a connected map is a problem of the pose, not of the map.

    Parameters
    ----------
    grid : GridMap
        The planning map (``inf`` lethal).
    start_xy, goal_xy : (float, float)
        World metres.

    Examples
    --------
    >>> import numpy as np
    >>> from terrapath.maps.grid import GridMap
    >>> cost = np.ones((3, 5)); cost[:, 2] = np.inf
    >>> goal_connected(GridMap(cost), (0.5, 1.5), (4.5, 1.5))
    False
    >>> cost[0, 2] = 1.0
    >>> goal_connected(GridMap(cost), (0.5, 1.5), (4.5, 1.5))
    True
    """
    free = np.isfinite(np.asarray(grid.cost))
    sx, sy = grid.world_to_cell(*start_xy)
    gx, gy = grid.world_to_cell(*goal_xy)
    if not (free[sy, sx] and free[gy, gx]):
        return False
    labels, _ = ndimage.label(free, structure=_EIGHT)
    return bool(labels[sy, sx] == labels[gy, gx])
