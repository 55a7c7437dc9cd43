"""What the vehicle sees: a range-and-bearing sensor, the obstacle roulette and moving obstacles.

* :class:`Sensor` -- a cell is in view when its centre lies within ``range_m`` of the sensor and
  within ``fov_deg / 2`` of the heading. Only the cells of a hidden obstacle that are in view are
  revealed: a large obstacle is learnt piece by piece as it comes into view (the report's section
  8.1 case). Occlusion is not modelled: the sensor sees every cell in its cone.
* :class:`Roulette` -- the report's ``obstacle_roulette``: at each step, with probability
  ``1 / chance``, a square obstacle appears; with ``near_path`` its centre lies on the path ahead
  (the report: nodes 8 to N - 8 of the path). Seeded with ``numpy.random.default_rng(seed)``.
* :class:`MovingObstacle` -- an obstacle translated along a constant velocity or along waypoints
  at a speed (the report's section 8.4 "moving animal").
* :class:`World` -- the true map (static obstacles plus the moving ones now) and the known map.
  The known map only changes where the sensor looks: cells in view that are lethal become
  lethal, cells in view that are free go back to their map cost. So a moving obstacle leaves only
  its last-seen cells, never a wall along its track (the report's 8.4, "overwrite the previous
  obstacle").
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InvalidParameter
from ..maps.grid import GridMap
from ..maps.obstacles import (
    EllipseObstacle,
    LineObstacle,
    Obstacle,
    PointObstacle,
    PolygonObstacle,
    RectangleObstacle,
    rasterize_all,
)
from .options import RouletteOptions, SensorOptions

if TYPE_CHECKING:
    from ..scenarios.loader import Scenario

__all__ = ["MovingObstacle", "Roulette", "Sensor", "World", "moving_obstacles_of"]


class Sensor:
    """Field-of-view geometry of the obstacle sensor on a map.

    Parameters
    ----------
    grid : GridMap
        Gives the geometry (cells, resolution, origin).
    options : SensorOptions
    """

    def __init__(self, grid: GridMap, options: SensorOptions) -> None:
        self.grid = grid
        self.options = options
        self._half_fov = math.radians(options.fov_deg) / 2.0
        self._r_cells = grid.metres_to_cells(options.range_m)

    def origin(self, pose: Sequence[float]) -> tuple[float, float]:
        """Sensor position (metres) for rear-axle pose ``(x, y, yaw)``."""
        x, y, yaw = pose
        m = self.options.mount_offset_m
        return (x + m * math.cos(yaw), y + m * math.sin(yaw))

    def visible_cells(self, pose: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """Cells in view from ``pose``: arrays ``(ix, iy)`` of on-map cell indices."""
        g = self.grid
        sx, sy = self.origin(pose)
        yaw = float(pose[2])
        gx, gy = g.world_to_grid((sx, sy))
        r = self._r_cells
        ix = np.arange(max(0, math.floor(gx - r)), min(g.nx, math.floor(gx + r) + 1))
        iy = np.arange(max(0, math.floor(gy - r)), min(g.ny, math.floor(gy + r) + 1))
        if ix.size == 0 or iy.size == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        dx = (ix + 0.5 - gx)[None, :]
        dy = (iy + 0.5 - gy)[:, None]
        inside = dx * dx + dy * dy <= r * r
        if self._half_fov < math.pi:
            bearing = np.arctan2(dy, dx) - yaw
            off = np.abs((bearing + math.pi) % (2.0 * math.pi) - math.pi)
            inside &= off <= self._half_fov
        jy, jx = np.nonzero(inside)
        return ix[jx].astype(np.int64), iy[jy].astype(np.int64)

    def sees(self, pose: Sequence[float], xy: Sequence[float]) -> bool:
        """Whether the cell holding world point ``xy`` is in view from ``pose``."""
        cx, cy = self.grid.world_to_cell(float(xy[0]), float(xy[1]))
        ix, iy = self.visible_cells(pose)
        return bool(np.any((ix == cx) & (iy == cy)))

    def cone_outline(self, pose: Sequence[float], n: int = 24) -> np.ndarray:
        """Outline of the field of view, shape (n + 2, 2) world metres (for plotting)."""
        sx, sy = self.origin(pose)
        yaw = float(pose[2])
        a = np.linspace(yaw - self._half_fov, yaw + self._half_fov, n)
        r = self.options.range_m
        arc = np.stack([sx + r * np.cos(a), sy + r * np.sin(a)], axis=-1)
        return np.vstack([[sx, sy], arc, [sx, sy]])


#: The shapes placed by their ``center`` (every shape but the polygon).
_CENTRED = (EllipseObstacle, LineObstacle, PointObstacle, RectangleObstacle)


def _translate(ob: Obstacle, dx: float, dy: float) -> Obstacle:
    if isinstance(ob, PolygonObstacle):
        return PolygonObstacle(tuple((x + dx, y + dy) for x, y in ob.points))
    assert isinstance(ob, _CENTRED)
    cx, cy = ob.center
    return dataclasses.replace(ob, center=(cx + dx, cy + dy))


def _anchor(ob: Obstacle) -> tuple[float, float]:
    if isinstance(ob, PolygonObstacle):
        return (float(ob.points[0][0]), float(ob.points[0][1]))
    assert isinstance(ob, _CENTRED)
    return (float(ob.center[0]), float(ob.center[1]))


@dataclass(frozen=True)
class MovingObstacle:
    """An obstacle that moves: its shape translated along a trajectory.

    The anchor is the shape's ``center`` (a polygon's first vertex). Either ``velocity_mps``
    ``(vx, vy)`` (straight on, forever) or ``waypoints`` (anchor positions after the start one)
    at ``speed_mps``; at the last waypoint it stops, or with ``loop`` returns to the start and
    goes round again.

    Attributes
    ----------
    shape : Obstacle
        The obstacle at time 0.
    velocity_mps : (float, float) or None
    waypoints : tuple of (float, float)
    speed_mps : float or None
    loop : bool
    """

    shape: Obstacle
    velocity_mps: tuple[float, float] | None = None
    waypoints: tuple[tuple[float, float], ...] = ()
    speed_mps: float | None = None
    loop: bool = False

    def __post_init__(self) -> None:
        if (self.velocity_mps is None) == (not self.waypoints):
            raise InvalidParameter("moving obstacle: give exactly one of velocity_mps or waypoints")
        if self.waypoints and not (self.speed_mps is not None and self.speed_mps > 0):
            raise InvalidParameter(
                f"moving obstacle: speed_mps: must be > 0 with waypoints, got {self.speed_mps!r}"
            )

    @classmethod
    def from_entry(
        cls, entry: Mapping[str, Any], where: str = "moving_obstacles"
    ) -> MovingObstacle:
        """From a scenario's validated ``moving_obstacles`` entry (a mapping)."""
        from ..scenarios.loader import obstacle_from_mapping

        shape_keys = {
            k: v
            for k, v in entry.items()
            if k not in ("velocity_mps", "waypoints", "speed_mps", "loop")
        }
        ob = obstacle_from_mapping(shape_keys, where)
        vel = entry.get("velocity_mps")
        wps = entry.get("waypoints") or ()
        return cls(
            shape=ob,
            velocity_mps=None if vel is None else (float(vel[0]), float(vel[1])),
            waypoints=tuple((float(p[0]), float(p[1])) for p in wps),
            speed_mps=entry.get("speed_mps"),
            loop=bool(entry.get("loop", False)),
        )

    def anchor_at(self, t: float) -> tuple[float, float]:
        """Anchor position (metres) at time ``t`` (seconds)."""
        x0, y0 = _anchor(self.shape)
        if self.velocity_mps is not None:
            return (x0 + self.velocity_mps[0] * t, y0 + self.velocity_mps[1] * t)
        pts = np.array([(x0, y0), *self.waypoints], dtype=np.float64)
        if self.loop:
            pts = np.vstack([pts, pts[:1]])
        seg = np.hypot(*np.diff(pts, axis=0).T)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        assert self.speed_mps is not None
        d = self.speed_mps * t
        if self.loop and s[-1] > 0:
            d = d % s[-1]
        d = min(d, s[-1])
        return (float(np.interp(d, s, pts[:, 0])), float(np.interp(d, s, pts[:, 1])))

    def at(self, t: float) -> Obstacle:
        """The obstacle at time ``t``."""
        x0, y0 = _anchor(self.shape)
        x, y = self.anchor_at(t)
        return _translate(self.shape, x - x0, y - y0)


def moving_obstacles_of(scenario: Scenario) -> list[MovingObstacle]:
    """The scenario's ``moving_obstacles`` as :class:`MovingObstacle` objects."""
    return [
        MovingObstacle.from_entry(e, f"moving_obstacles[{i}]")
        for i, e in enumerate(scenario.moving_obstacles)
    ]


class Roulette:
    """The report's obstacle roulette (see the module docstring).

    Parameters
    ----------
    options : RouletteOptions
    seed : int
        Seed of ``numpy.random.default_rng``: the same seed gives the same obstacles.
    """

    def __init__(self, options: RouletteOptions, seed: int) -> None:
        self.options = options
        self.rng = np.random.default_rng(seed)
        self.count = 0

    @property
    def active(self) -> bool:
        o = self.options
        return o.chance is not None and (o.max_obstacles is None or self.count < o.max_obstacles)

    def spin(
        self,
        grid: GridMap,
        path_xy: np.ndarray | None,
        path_s: np.ndarray | None,
        s_vehicle: float,
        vehicle_xy: Sequence[float],
        body_radius_m: float,
    ) -> RectangleObstacle | None:
        """One pull of the trigger: a new obstacle, or None.

        Parameters
        ----------
        grid : GridMap
            The map (geometry only).
        path_xy, path_s : ndarray (N, 2) and (N,)
            The path being followed and its arc length (for ``near_path``).
        s_vehicle : float
            The vehicle's progress along the path, metres.
        vehicle_xy : (float, float)
            The vehicle's reference point, metres.
        body_radius_m : float
            Radius about that point holding the body; no obstacle appears within
            ``body_radius_m + clearance_m`` of it.
        """
        o = self.options
        if not self.active:
            return None
        assert o.chance is not None
        if self.rng.integers(o.chance) != 0:  # the chamber with the round: probability 1 / chance
            return None
        size = float(self.rng.uniform(o.min_size_m, o.max_size_m))
        if o.near_path and path_xy is not None and path_s is not None and len(path_s) > 1:
            lo = s_vehicle + o.min_ahead_m
            hi = path_s[-1] - o.min_ahead_m
            if o.max_ahead_m is not None:
                hi = min(hi, s_vehicle + o.max_ahead_m)
            if hi < lo:
                return None
            s = float(self.rng.uniform(lo, hi))
            centre = (
                float(np.interp(s, path_s, path_xy[:, 0])),
                float(np.interp(s, path_s, path_xy[:, 1])),
            )
        else:
            xmin, xmax, ymin, ymax = grid.extent
            centre = (float(self.rng.uniform(xmin, xmax)), float(self.rng.uniform(ymin, ymax)))
        ob = RectangleObstacle(centre, size, 1.0)
        # Never drop an obstacle on or right next to the vehicle (that would not be a detection).
        near = math.hypot(
            max(abs(centre[0] - vehicle_xy[0]) - size, 0.0),
            max(abs(centre[1] - vehicle_xy[1]) - size, 0.0),
        )
        if near < body_radius_m + o.clearance_m:
            return None
        self.count += 1
        return ob


class World:
    """True and known maps during a drive.

    Parameters
    ----------
    grid : GridMap
        The scenario's map (terrain, fields and known obstacles): the known map at the start.
    hidden : sequence of Obstacle
        Static obstacles present but unknown.
    moving : sequence of MovingObstacle
    """

    def __init__(
        self, grid: GridMap, hidden: Sequence[Obstacle] = (), moving: Sequence[MovingObstacle] = ()
    ) -> None:
        self.grid = grid
        self.base_cost = np.array(grid.cost)
        self.known_cost = self.base_cost.copy()
        self.static_lethal = np.isinf(self.base_cost) | rasterize_all(grid, hidden)
        self.moving = list(moving)
        self.moving_lethal = np.zeros(grid.shape, dtype=bool)
        self.ever_lethal = self.static_lethal.copy()
        self.version = 0  # bumps whenever the true map changes
        self.extra: list[Obstacle] = []

    @property
    def known_lethal(self) -> np.ndarray:
        return np.isinf(self.known_cost)

    def true_lethal(self) -> np.ndarray:
        """Lethal cells of the true map now, shape (ny, nx)."""
        return self.static_lethal | self.moving_lethal

    def add_obstacle(self, ob: Obstacle) -> np.ndarray:
        """Make a new static obstacle present (roulette); returns its mask."""
        mask = ob.rasterize(self.grid)
        self.static_lethal |= mask
        self.ever_lethal |= mask
        self.extra.append(ob)
        self.version += 1
        return mask

    def move_to(self, t: float) -> None:
        """Place the moving obstacles at time ``t``."""
        if not self.moving:
            return
        mask = rasterize_all(self.grid, [m.at(t) for m in self.moving])
        if not np.array_equal(mask, self.moving_lethal):
            self.moving_lethal = mask
            self.ever_lethal |= mask
            self.version += 1

    def sense(self, ix: np.ndarray, iy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Update the known map on the cells in view; return the changed cells and costs.

        Returns
        -------
        cells : ndarray (K, 2) int64
            ``(ix, iy)`` of the known cells that changed.
        costs : ndarray (K,)
            Their new cost per metre (``inf`` = seen lethal, else the map's cost again).
        """
        if ix.size == 0:
            return np.zeros((0, 2), np.int64), np.zeros(0)
        truth = self.static_lethal[iy, ix] | self.moving_lethal[iy, ix]
        new = np.where(truth, np.inf, self.base_cost[iy, ix])
        old = self.known_cost[iy, ix]
        changed = ~((new == old) | (np.isinf(new) & np.isinf(old)))
        if not changed.any():
            return np.zeros((0, 2), np.int64), np.zeros(0)
        cx, cy, c = ix[changed], iy[changed], new[changed]
        self.known_cost[cy, cx] = c
        return np.stack([cx, cy], axis=-1), c

    def true_grid(self) -> GridMap:
        """The map with every obstacle that was ever present lethal."""
        return self.grid.with_cost(np.where(self.ever_lethal, np.inf, self.base_cost))
