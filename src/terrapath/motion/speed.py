"""The speed model: how fast the vehicle may go on each cell, in each heading.

One frozen options class, :class:`SpeedModel`, holds the terrain and slope part of the speed
limit (docs/conventions.md, Elevation, slope and time); the body's own limits (pitch, roll, lateral acceleration,
acceleration and braking) live on :class:`~terrapath.motion.vehicle.Vehicle`. Everything that
needs a speed -- the drive-time profile, the time objective of the planners, the simulated
drive's speed limiter -- asks these two objects, so they agree by construction.

The limit at a pose is ``top x terrain(cell) x slope_factor(tan pitch)``:

* ``terrain(cell)`` in ``(0, 1]``: ``speed_by_class[terrain_class] / top`` where the map has a
  ``terrain_class`` layer and the table names its class; else ``speed_by_cost[cost] / top``
  where that table names the cell's cost; else ``min(1, reference_cost / cost)``
  (``reference_cost=None``: 1), floored at ``min_speed / top``. Lethal cells: 0. The floor
  ``min_speed`` is ``min_speed_mps`` where given, else :data:`MIN_SPEED_FRACTION` of the top
  speed (the report's quad bike: 0.3 m/s of 2.235; a TurtleBot3 Burger: 0.0295 of 0.22), so
  it scales with the vehicle.
* ``slope_factor``: climbing loses ``uphill_slowdown`` of the speed at the vehicle's max pitch,
  linearly in ``tan pitch`` (descending, ``downhill_slowdown``); beyond max pitch, 0.

>>> import numpy as np, terrapath as tp
>>> m = SpeedModel(reference_cost=None)
>>> v = tp.Vehicle()
>>> round(m.top_speed(v), 3), float(m.slope_factor(v.max_tan_pitch, v))
(2.235, 0.5)
>>> float(m.slope_factor(-0.5 * v.max_tan_pitch, v)), float(m.slope_factor(2.0, v))
(0.85, 0.0)
>>> grid = tp.GridMap(np.array([[1.0, 4.0, np.inf]]))
>>> SpeedModel(reference_cost=2.0).terrain_speed(grid, v).round(3).tolist()
[[2.235, 1.118, 0.0]]
>>> round(m.min_speed(v), 3), round(m.min_speed(tp.vehicle_preset("turtlebot3")), 4)
(0.3, 0.0295)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config import check_positive, option, validate_options
from ..errors import InvalidParameter
from .vehicle import Vehicle

if TYPE_CHECKING:
    from ..maps.grid import GridMap

__all__ = ["MIN_SPEED_FRACTION", "SpeedModel"]

#: The terrain limit's floor as a fraction of the top speed, where ``min_speed_mps`` is not
#: given: the report's quad bike's 0.3 m/s of its 2.235 m/s (5 mph).
MIN_SPEED_FRACTION = 0.3 / 2.235
_REF_MIN_MPS, _REF_TOP_MPS = 0.3, 2.235  # (computed as 0.3 x top / 2.235: exactly 0.3 at 2.235)


def _speed_table(name: str, table: Any, key_kind: type) -> dict[Any, float] | None:
    if table is None:
        return None
    if not isinstance(table, Mapping):
        raise InvalidParameter(
            f"{name}: must be a mapping {'class' if key_kind is int else 'cost'} -> speed_mps, got {type(table).__name__}"
        )
    out: dict[Any, float] = {}
    for k, v in table.items():
        if key_kind is int:
            if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
                raise InvalidParameter(f"{name}: keys must be integer terrain classes, got {k!r}")
            key: Any = int(k)
        else:
            key = check_positive(f"{name} key", k)
        out[key] = check_positive(f"{name}[{k!r}]", v)
    return out


@dataclass(frozen=True)
class SpeedModel:
    """Terrain and slope speed limits (see the module docstring for the rule).

    Attributes
    ----------
    top_speed_mps : float or None, default None
        Top speed; ``None``: the vehicle's ``speed_mps`` (the report's 5 mph = 2.235 m/s).
    reference_cost : float or None, default 2.0
        Cost per metre up to which the top speed holds (speed falls as ``reference / cost``
        above it); ``None``: cost does not limit the speed.
    min_speed_mps : float or None, default None
        Floor of the terrain limit on passable cells (> 0), m/s; ``None``:
        :data:`MIN_SPEED_FRACTION` of the top speed (0.3 m/s for the quad bike), so that a
        small robot's floor is not above its top speed (:meth:`min_speed`).
    speed_by_cost : mapping float -> float, or None
        Cell cost -> speed (m/s), overriding the formula for those costs (class terrain made
        with one cost per class, e.g. the report's tarmac 5 / grass 10 / gravel 15).
    speed_by_class : mapping int -> float, or None
        ``terrain_class`` layer value -> speed (m/s); wins over the cost where both apply.
    uphill_slowdown, downhill_slowdown : float, default 0.5 and 0.3
        Fraction of the speed lost at the vehicle's max pitch climbing / descending, in [0, 1).
    """

    top_speed_mps: float | None = option(None, gt=0)
    reference_cost: float | None = option(2.0, gt=0, optional=True)
    min_speed_mps: float | None = option(None, gt=0)
    speed_by_cost: Mapping[float, float] | None = option(None, kind=object, label="mapping")
    speed_by_class: Mapping[int, float] | None = option(None, kind=object, label="mapping")
    uphill_slowdown: float = option(0.5, ge=0.0, lt=1.0)
    downhill_slowdown: float = option(0.3, ge=0.0, lt=1.0)

    def __post_init__(self) -> None:
        validate_options(self)
        object.__setattr__(
            self, "speed_by_cost", _speed_table("speed_by_cost", self.speed_by_cost, float)
        )
        object.__setattr__(
            self, "speed_by_class", _speed_table("speed_by_class", self.speed_by_class, int)
        )

    def top_speed(self, vehicle: Vehicle) -> float:
        """The top speed in m/s (this model's, or the vehicle's)."""
        return float(self.top_speed_mps if self.top_speed_mps is not None else vehicle.speed_mps)

    def min_speed(self, vehicle: Vehicle) -> float:
        """The floor of the terrain limit in m/s: ``min_speed_mps``, or
        :data:`MIN_SPEED_FRACTION` of :meth:`top_speed`; never above the top speed."""
        top = self.top_speed(vehicle)
        if self.min_speed_mps is None:
            return _REF_MIN_MPS * (top / _REF_TOP_MPS)
        return min(float(self.min_speed_mps), top)

    def terrain_speed(
        self, grid: GridMap, vehicle: Vehicle, cost: np.ndarray | None = None
    ) -> np.ndarray:
        """Speed limit per cell from terrain alone, m/s, shape (ny, nx); 0 on lethal cells.

        ``cost`` replaces the map's cost (e.g. the terrain before obstacle fields were added).
        """
        top = self.top_speed(vehicle)
        c = grid.cost if cost is None else np.asarray(cost, dtype=np.float64)
        with np.errstate(divide="ignore"):
            frac = (
                np.ones_like(c)
                if self.reference_cost is None
                else np.minimum(1.0, self.reference_cost / c)
            )
        v = np.maximum(top * frac, self.min_speed(vehicle))
        if self.speed_by_cost:
            for k, s in self.speed_by_cost.items():
                v = np.where(c == k, s, v)
        if self.speed_by_class and "terrain_class" in grid.layers:
            tc = grid.layers["terrain_class"]
            for k, s in self.speed_by_class.items():
                v = np.where(tc == k, s, v)
        v = np.minimum(v, top)
        return np.where(np.isinf(c), 0.0, v)

    def slope_factor(self, tan_pitch: Any, vehicle: Vehicle) -> Any:
        """Speed factor in [0, 1] for a motion pitched ``tan_pitch`` (positive: climbing).

        Linear in the tangent up to the vehicle's max pitch, 0 beyond it (infeasible).
        """
        t = np.asarray(tan_pitch, dtype=np.float64)
        limit = vehicle.max_tan_pitch
        frac = np.abs(t) / limit
        loss = np.where(t >= 0.0, self.uphill_slowdown, self.downhill_slowdown) * np.minimum(
            frac, 1.0
        )
        out = np.where(frac <= 1.0 + 1e-12, 1.0 - loss, 0.0)
        return out if out.ndim else float(out)

    def pose_factor(self, tan_pitch: Any, tan_roll: Any, vehicle: Vehicle) -> Any:
        """:meth:`slope_factor`, and 0 where the pose breaks the vehicle's attitude limits.

        The one speed-and-feasibility rule of a pose on a slope (docs/conventions.md, Elevation, slope and time): the
        time objective's pace tables, :func:`~terrapath.drive_time` and the feasibility tests
        all use it.
        """
        out = np.where(
            vehicle.attitude_ok(tan_pitch, tan_roll), self.slope_factor(tan_pitch, vehicle), 0.0
        )
        return out if out.ndim else float(out)
