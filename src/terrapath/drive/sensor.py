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
* :class:`ObstacleTracker` -- what the vehicle knows of the moving obstacles: the sensor's
  detections of them (:meth:`World.moving_detections`, cells in view only) matched into tracks,
  a least-squares constant-velocity estimate per track, and the region each may sweep over a
  horizon as a chain of discs (:meth:`ObstacleTracker.predict`, :func:`path_conflict`).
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
    from ..motion.vehicle import Vehicle
    from ..scenarios.loader import Scenario

__all__ = [
    "Detection",
    "MovingObstacle",
    "ObstacleTracker",
    "Roulette",
    "Sensor",
    "Track",
    "World",
    "body_disc_gap",
    "detections_from_cells",
    "moving_obstacles_of",
    "path_conflict",
    "rear_strip_gap",
]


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

    def moving_detections(self, ix: np.ndarray, iy: np.ndarray) -> list[Detection]:
        """The moving obstacles in view: cells ``(ix, iy)`` in view that a moving obstacle covers
        now (and no static one), grouped per obstacle (:func:`detections_from_cells`).

        This is the sensor's object detection (a camera telling an animal from a rock); only
        cells in view count, so a partly seen obstacle gives a partial detection.
        """
        if ix.size == 0 or not self.moving:
            return []
        sel = self.moving_lethal[iy, ix] & ~self.static_lethal[iy, ix]
        return detections_from_cells(self.grid, ix[sel], iy[sel])

    def true_grid(self) -> GridMap:
        """The map with every obstacle that was ever present lethal."""
        return self.grid.with_cost(np.where(self.ever_lethal, np.inf, self.base_cost))


# ---------------------------------------------------------------------- moving obstacles seen
@dataclass(frozen=True)
class Detection:
    """One sighting of a moving obstacle: a disc that covers the cells seen.

    Attributes
    ----------
    xy : (float, float)
        Centre, world metres.
    radius_m : float
        Radius of a disc holding every seen cell of the obstacle, metres (>= 0).
    """

    xy: tuple[float, float]
    radius_m: float


def detections_from_cells(grid: GridMap, ix: np.ndarray, iy: np.ndarray) -> list[Detection]:
    """Group seen cells into obstacles (8-connected) and give each as a :class:`Detection`.

    The centre is the mean of the group's cell centres; the radius reaches the farthest
    corner of any of its cells, so that the disc covers every cell the obstacle was seen in.

    Parameters
    ----------
    grid : GridMap
        Geometry.
    ix, iy : ndarray of int
        The seen cells (on the map).

    Examples
    --------
    >>> g = GridMap(np.ones((10, 10)))
    >>> [d.xy for d in detections_from_cells(g, np.array([2, 3, 7]), np.array([2, 2, 8]))]
    [(3.0, 2.5), (7.5, 8.5)]
    """
    from scipy import ndimage

    ix, iy = np.asarray(ix, np.int64), np.asarray(iy, np.int64)
    if ix.size == 0:
        return []
    x0, y0 = int(ix.min()), int(iy.min())
    mask = np.zeros((int(iy.max()) - y0 + 1, int(ix.max()) - x0 + 1), dtype=bool)
    mask[iy - y0, ix - x0] = True
    labels, n = ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))
    out = []
    lab = labels[iy - y0, ix - x0]
    for k in range(1, n + 1):
        sel = lab == k
        cx, cy = ix[sel] + 0.5, iy[sel] + 0.5  # cell centres, grid units
        mx, my = float(cx.mean()), float(cy.mean())
        reach = float(np.hypot(np.abs(cx - mx) + 0.5, np.abs(cy - my) + 0.5).max())
        wx, wy = grid.grid_to_world((mx, my))
        out.append(Detection((float(wx), float(wy)), float(grid.cells_to_metres(reach))))
    return out


class Track:
    """One tracked moving obstacle: its sightings and a constant-velocity fit.

    Attributes
    ----------
    id : int
        Track number (in order of first sighting).
    times, xy : list
        Sighting times (seconds) and centres (metres), oldest first, within the fit window.
    radius_m : float
        Largest radius of the sightings in the window, metres.
    velocity_mps : (float, float)
        Least-squares velocity over the window (0 until the sightings span ``min_span_s``).
    last_seen : float
        Time of the latest sighting, seconds.
    """

    def __init__(self, id: int, t: float, det: Detection) -> None:
        self.id = id
        self.times: list[float] = [t]
        self.xy: list[tuple[float, float]] = [det.xy]
        self.radii: list[float] = [det.radius_m]
        self.first_seen = t
        self.last_seen = t
        self.velocity_mps = (0.0, 0.0)
        self.fitted = False
        self._origin = det.xy  # the fit's position at t = last_seen

    @property
    def radius_m(self) -> float:
        return max(self.radii)

    def add(
        self, t: float, det: Detection, window_s: float, min_span_s: float, memory_s: float
    ) -> None:
        """Record a sighting at ``t`` and refit the velocity over the last ``window_s``."""
        self.times.append(t)
        self.xy.append(det.xy)
        self.radii.append(det.radius_m)
        while self.times[0] < t - window_s:
            del self.times[0], self.xy[0], self.radii[0]
        self.last_seen = t
        self.fit(min_span_s, memory_s)

    def fit(self, min_span_s: float, memory_s: float) -> None:
        """Weighted least-squares line ``p(t) = p0 + v (t - last_seen)`` through the sightings.

        A sighting ``a`` seconds old weighs ``exp(-a / memory_s)``, so that a turn shows in the
        estimate within about ``memory_s``.
        """
        ts = np.asarray(self.times) - self.last_seen
        p = np.asarray(self.xy, dtype=np.float64)
        if len(ts) < 2 or ts[-1] - ts[0] < min_span_s:
            self.velocity_mps, self.fitted = (0.0, 0.0), False
            self._origin = (float(p[-1, 0]), float(p[-1, 1]))
            return
        w = np.sqrt(np.exp(ts / memory_s)) if memory_s > 0 else np.ones_like(ts)
        A = np.stack([np.ones_like(ts), ts], axis=-1) * w[:, None]
        coef, *_ = np.linalg.lstsq(A, p * w[:, None], rcond=None)
        self._origin = (float(coef[0, 0]), float(coef[0, 1]))
        self.velocity_mps = (float(coef[1, 0]), float(coef[1, 1]))
        self.fitted = True

    def position_at(self, t: float) -> tuple[float, float]:
        """Predicted centre at time ``t`` (seconds), constant velocity."""
        dt = t - self.last_seen
        return (
            self._origin[0] + self.velocity_mps[0] * dt,
            self._origin[1] + self.velocity_mps[1] * dt,
        )

    @property
    def speed_mps(self) -> float:
        return math.hypot(*self.velocity_mps)


class ObstacleTracker:
    """Tracks of the moving obstacles the sensor has seen, and their predicted swept region.

    Each step's detections (:class:`Detection`, from the sensor's cone only) are matched to the
    tracks by nearest predicted centre within a gate; an unmatched detection starts a track,
    and a track not seen for ``timeout_s`` is dropped. A track's velocity is the least-squares
    slope of its centres over the last ``window_s`` (so cell quantisation averages out), used
    once the sightings span ``min_span_s`` (before that the track is taken as standing, with
    the larger spread ``max_speed_mps``), and capped at ``max_speed_mps``.

    The prediction over a horizon is a chain of discs along the constant-velocity track whose
    radius grows with the time since the last sighting (``spread_mps``, plus, for the time it
    has been out of view, its estimated speed but at least ``max_speed_mps / 2``, since it may
    have turned): the region the obstacle may sweep over that horizon.

    Parameters
    ----------
    window_s : float, default 3.0
        Fit window, seconds.
    min_span_s : float, default 1.0
        Least time span of sightings before the velocity is trusted, seconds.
    max_speed_mps : float, default 1.5
        Fastest obstacle assumed, m/s: caps the estimate, sets the gate and the spread of a
        young track.
    spread_mps : float, default 0.2
        Growth rate of the predicted radius once the velocity is fitted, m/s.
    timeout_s : float, default 4.0
        A track unseen this long is dropped, seconds.
    memory_s : float, default 1.0
        Time constant of the fit's weights (recent sightings count more), seconds; 0 weighs
        the window evenly.

    Examples
    --------
    >>> tr = ObstacleTracker()
    >>> for k in range(21):                        # a walk east at 0.5 m/s, seen every 0.1 s
    ...     tr.observe(0.1 * k, [Detection((10.0 + 0.05 * k, 5.0), 1.0)])
    >>> [round(v, 6) for v in tr.tracks[0].velocity_mps]
    [0.5, 0.0]
    >>> [round(c, 6) for c in tr.tracks[0].position_at(4.0)]
    [12.0, 5.0]
    """

    def __init__(
        self,
        window_s: float = 3.0,
        min_span_s: float = 1.0,
        max_speed_mps: float = 1.5,
        spread_mps: float = 0.2,
        timeout_s: float = 4.0,
        memory_s: float = 1.0,
    ) -> None:
        for name, v in (
            ("window_s", window_s),
            ("min_span_s", min_span_s),
            ("max_speed_mps", max_speed_mps),
            ("spread_mps", spread_mps),
            ("timeout_s", timeout_s),
            ("memory_s", memory_s),
        ):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise InvalidParameter(path=(name,), value=v, expected="a finite number >= 0")
        self.window_s = float(window_s)
        self.min_span_s = float(min_span_s)
        self.max_speed_mps = float(max_speed_mps)
        self.spread_mps = float(spread_mps)
        self.timeout_s = float(timeout_s)
        self.memory_s = float(memory_s)
        self.tracks: list[Track] = []
        self._next_id = 0

    def observe(self, t: float, detections: Sequence[Detection]) -> None:
        """Add the detections of time ``t`` (seconds): match, start and drop tracks."""
        self.tracks = [k for k in self.tracks if t - k.last_seen <= self.timeout_s]
        free = list(self.tracks)
        pairs = []
        for j, d in enumerate(detections):
            for k in free:
                c = k.position_at(t)
                gap = math.hypot(d.xy[0] - c[0], d.xy[1] - c[1])
                gate = k.radius_m + d.radius_m + self.max_speed_mps * (t - k.last_seen) + 0.5
                if gap <= gate:
                    pairs.append((gap, j, k))
        pairs.sort(key=lambda p: p[0])
        used: set[int] = set()
        taken: set[int] = set()
        for _, j, k in pairs:
            if j in used or k.id in taken:
                continue
            used.add(j)
            taken.add(k.id)
            k.add(t, detections[j], self.window_s, self.min_span_s, self.memory_s)
        for j, d in enumerate(detections):
            if j not in used:
                self.tracks.append(Track(self._next_id, t, d))
                self._next_id += 1
        for k in self.tracks:  # cap the speed estimate
            sp = k.speed_mps
            if sp > self.max_speed_mps:
                f = self.max_speed_mps / sp
                k.velocity_mps = (k.velocity_mps[0] * f, k.velocity_mps[1] * f)

    def discs_at(self, t_now: float, t: float) -> np.ndarray:
        """One disc per track: where each may be at time ``t``, predicted at ``t_now``.

        Returns
        -------
        ndarray, shape (K, 3)
            ``(x, y, radius)``, metres (the disc of :meth:`predict` for ``tau = t - t_now``).
        """
        out = []
        for k in self.tracks:
            x, y = k.position_at(t)
            out.append((x, y, self._radius(k, t_now, t - t_now)))
        return np.array(out, dtype=np.float64).reshape(-1, 3)

    def _radius(self, k: Track, t: float, tau: float) -> float:
        spread = self.spread_mps if k.fitted else self.max_speed_mps
        unseen = max(t - k.last_seen, 0.0)
        turn = max(k.speed_mps, 0.5 * self.max_speed_mps)  # it may have turned unseen
        return k.radius_m + spread * (unseen + tau) + turn * unseen

    def predict(self, t: float, horizon_s: float) -> np.ndarray:
        """Discs that hold every tracked obstacle from ``t`` to ``t + horizon_s``.

        Returns
        -------
        ndarray, shape (K, 3)
            ``(x, y, radius)`` in metres; consecutive discs of a track overlap, so their union
            is the swept region. Empty (0, 3) without tracks.
        """
        out = []
        h = max(float(horizon_s), 0.0)
        for k in self.tracks:
            dist = k.speed_mps * h
            n = max(1, math.ceil(dist / max(0.5 * k.radius_m, 1e-3))) + 1
            for tau in np.linspace(0.0, h, n):
                x, y = k.position_at(t + tau)
                out.append((x, y, self._radius(k, t, float(tau))))
        return np.array(out, dtype=np.float64).reshape(-1, 3)


def path_conflict(
    path_xy: np.ndarray,
    path_s: np.ndarray,
    s_from: float,
    s_to: float,
    discs: np.ndarray,
    clearance_m: float,
    step_m: float,
) -> float | None:
    """First arc length in ``[s_from, s_to]`` where the path comes within reach of a disc.

    A path point conflicts with disc ``(x, y, r)`` when it lies within ``r + clearance_m`` of
    its centre (``clearance_m``: the body's half width plus a margin).

    Parameters
    ----------
    path_xy, path_s : ndarray (N, 2) and (N,)
        The path's points and their arc length, metres.
    s_from, s_to : float
        The stretch to check, metres.
    discs : ndarray (K, 3)
        ``(x, y, radius)`` from :meth:`ObstacleTracker.predict`.
    clearance_m : float
    step_m : float
        Sampling step along the path, metres.

    Returns
    -------
    float or None
        The arc length of the first conflict, or None.

    Examples
    --------
    >>> xy = np.array([[0.0, 0.0], [10.0, 0.0]]); s = np.array([0.0, 10.0])
    >>> path_conflict(xy, s, 0.0, 10.0, np.array([[6.0, 1.0, 0.5]]), 0.5, 0.25)
    6.0
    """
    if len(discs) == 0 or s_to <= s_from or len(path_s) < 2:
        return None
    s_to = min(s_to, float(path_s[-1]))
    if s_to <= s_from:
        return None
    s = np.append(np.arange(s_from, s_to, step_m), s_to)
    x = np.interp(s, path_s, path_xy[:, 0])
    y = np.interp(s, path_s, path_xy[:, 1])
    reach = discs[:, 2] + clearance_m
    d2 = (x[:, None] - discs[None, :, 0]) ** 2 + (y[:, None] - discs[None, :, 1]) ** 2
    hit = (d2 <= reach[None, :] ** 2).any(axis=1)
    if not hit.any():
        return None
    return float(s[int(np.argmax(hit))])


def body_disc_gap(pose: Sequence[float], vehicle: Vehicle, discs: np.ndarray) -> np.ndarray:
    """Gap (metres) between the vehicle's body rectangle at ``pose`` and each disc.

    Parameters
    ----------
    pose : (float, float, float)
        Rear-axle pose ``(x, y, yaw)``.
    vehicle : Vehicle
        Its body: ``[-rear_overhang_m, length_m - rear_overhang_m]`` along the heading,
        ``+/- width_m / 2`` across.
    discs : ndarray (K, 3)
        ``(x, y, radius)``.

    Returns
    -------
    ndarray (K,)
        Distance from the rectangle to each disc (negative: they overlap); ``[inf]`` without
        discs.

    Examples
    --------
    >>> from terrapath.motion.vehicle import Vehicle
    >>> car = Vehicle(length_m=2.0, width_m=1.0, wheelbase_m=1.0, rear_overhang_m=0.5)
    >>> body_disc_gap((0.0, 0.0, 0.0), car, np.array([[3.5, 0.0, 1.0], [0.0, 2.0, 0.5]])).tolist()
    [1.0, 1.0]
    """
    assert vehicle.rear_overhang_m is not None
    half_l = vehicle.length_m / 2.0
    return _rect_disc_gap(pose, half_l - vehicle.rear_overhang_m, half_l, vehicle.width_m, discs)


def rear_strip_gap(
    pose: Sequence[float],
    vehicle: Vehicle,
    back_m: float,
    discs: np.ndarray,
    from_m: float = 0.0,
) -> np.ndarray:
    """Gap (metres) between each disc and the ground a straight back-up moves the body onto.

    The strip is the body's width, behind the body's rear edge at ``pose``, from ``from_m`` to
    ``back_m`` metres behind it: the ground the rear edge reaches between backing ``from_m``
    and ``back_m`` (the body itself is already on the ground ahead of it).

    Examples
    --------
    >>> from terrapath.motion.vehicle import Vehicle
    >>> car = Vehicle(length_m=2.0, width_m=1.0, wheelbase_m=1.0, rear_overhang_m=0.5)
    >>> rear_strip_gap((0.0, 0.0, 0.0), car, 1.0, np.array([[-3.0, 0.0, 0.5]])).tolist()
    [1.0]
    """
    assert vehicle.rear_overhang_m is not None
    a, b = max(float(from_m), 0.0), max(float(back_m), 0.0)
    half = 0.5 * max(b - a, 0.0)
    off = -vehicle.rear_overhang_m - a - half
    return _rect_disc_gap(pose, off, half, vehicle.width_m, discs)


def _rect_disc_gap(
    pose: Sequence[float], off_m: float, half_l: float, width_m: float, discs: np.ndarray
) -> np.ndarray:
    """Gap from a rectangle ``2 half_l`` x ``width_m`` centred ``off_m`` ahead of the rear axle
    at ``pose`` (along its heading) to each disc (negative: they overlap); ``[inf]`` without
    discs."""
    if len(discs) == 0:
        return np.array([math.inf])
    x, y, yaw = (float(v) for v in pose)
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = discs[:, 0] - (x + off_m * c), discs[:, 1] - (y + off_m * s)
    lx, ly = np.abs(c * dx + s * dy), np.abs(-s * dx + c * dy)
    gx = np.maximum(lx - half_l, 0.0)
    gy = np.maximum(ly - width_m / 2.0, 0.0)
    return np.hypot(gx, gy) - discs[:, 2]
