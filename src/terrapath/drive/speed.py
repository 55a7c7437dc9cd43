"""The speed limiter of a :class:`~.session.DriveSession`: terrain, curvature, goal and
obstacle-distance limits on the tracker's target speed.

The limits are :func:`terrapath.drive_time`'s: the terrain speed per cell and the pose factor
of :class:`~terrapath.motion.speed.SpeedModel` (``SpeedOptions.model``), the curvature limit
and the acceleration limits of the vehicle (``SpeedOptions.limits``), evaluated along the
tracked path by :func:`terrapath.path.timing.speed_limits` and braked for ahead of time. The
drive never stops for a limit: where one is 0 (a lethal or too-steep cell) it keeps the
minimum speed; stopping for a blocked path is the failsafe's job.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..maps.slope import horn_gradient, pitch_roll_tan
from ..path.timing import speed_limits
from .options import SpeedOptions
from .tracker import TrackPath

if TYPE_CHECKING:
    from ..maps.grid import GridMap
    from ..motion.vehicle import Vehicle

__all__ = ["SpeedLimiter"]


class SpeedLimiter:
    """Speed limits of the vehicle on its path.

    Parameters
    ----------
    grid : GridMap
        The map (its geometry).
    terrain : ndarray
        Terrain cost per cell (``(ny, nx)``), for ``speed_by_cost`` / ``reference_cost``.
    vehicle : Vehicle
    options : SpeedOptions
    nominal_mps : float
        The nominal speed, m/s.
    proximity_m : float
        How far from the body the obstacle distance is looked for, metres.
    """

    def __init__(
        self,
        grid: GridMap,
        terrain: np.ndarray,
        vehicle: Vehicle,
        options: SpeedOptions,
        nominal_mps: float,
        proximity_m: float,
    ) -> None:
        self.grid = grid
        self.terrain = terrain
        self.vehicle = vehicle
        self.options = options
        self.nominal = nominal_mps
        self.proximity_m = proximity_m
        assert vehicle.rear_overhang_m is not None
        self.front_m = vehicle.length_m - vehicle.rear_overhang_m
        self.body_r = vehicle.circumscribed_radius_m
        #: the vehicle with the drive's acceleration limits (SpeedOptions overrides)
        self.limits = options.limits(vehicle)
        self.model = options.model
        self.decel_mps2 = self.limits.decel_mps2
        #: the least speed the limits keep (the speed model's floor, scaled with the vehicle)
        self.floor_mps = min(self.model.min_speed(self.limits), nominal_mps)
        cell = self.model.terrain_speed(grid, vehicle, cost=terrain)
        self.cell_speed = np.where(cell > 0.0, cell, self.floor_mps)
        self.gradient = (
            horn_gradient(grid.layer("elevation"), grid.resolution)
            if "elevation" in grid.layers
            else None
        )
        self._track: TrackPath | None = None
        self._ahead = np.zeros(0)

    def target(
        self, pose: tuple[float, float, float], track: TrackPath, s_near: float, cap_mps: float
    ) -> float:
        """The target speed at ``pose`` (``s_near`` along ``track``): the nominal speed, the
        terrain's, the limits ahead, the tracker's cap ``cap_mps`` and the braking
        distance to the path's end (not below the speed model's floor)."""
        target = min(
            self.nominal, self.terrain_speed(pose), self.curvature_speed(track, s_near), cap_mps
        )
        d_goal = track.length - s_near
        return min(target, max(math.sqrt(2.0 * self.decel_mps2 * max(d_goal, 0.0)), self.floor_mps))

    def terrain_speed(self, pose: tuple[float, float, float]) -> float:
        """The speed the terrain under ``pose`` allows (the speed model's cell speed, times its
        pose factor for the pose's yaw on a map with elevation)."""
        x, y, yaw = pose
        ix, iy = self.grid.world_to_cells((x, y))
        if not (0 <= ix < self.grid.nx and 0 <= iy < self.grid.ny):
            return self.nominal
        v = float(self.cell_speed[iy, ix])
        if self.gradient is not None:
            tp_, tr_ = pitch_roll_tan(self.gradient[0][iy, ix], self.gradient[1][iy, ix], yaw)
            v *= float(self.model.pose_factor(tp_, tr_, self.limits))
        return max(v, self.floor_mps)

    def track_limits(self, track: TrackPath) -> np.ndarray:
        """The speed limit at each node of ``track`` (:func:`~terrapath.path.timing.speed_limits`
        on its nodes: terrain, pose and curvature; never below the minimum speed)."""
        if track is not self._track:
            lim = speed_limits(
                self.grid,
                track.xy,
                self.limits,
                self.model,
                cost=self.terrain,
                spacing_m=track.spacing_m,
            )
            ahead = np.maximum(lim.limit, self.floor_mps)
            if len(ahead) != len(track.s):  # a track of one point
                ahead = np.full(len(track.s), self.nominal)
            self._track, self._ahead = track, ahead
        return self._ahead

    def curvature_speed(self, track: TrackPath, s_near: float) -> float:
        """Largest speed from which every limit ahead (curvature, terrain, pose) can still be
        met by braking."""
        tp = track
        d2 = 2.0 * self.decel_mps2
        horizon = self.nominal**2 / d2 + 1.0
        a = int(np.searchsorted(tp.s, s_near))
        b = int(np.searchsorted(tp.s, s_near + horizon, side="right"))
        if b <= a:
            return math.inf
        lim = self.track_limits(tp)[a:b]
        allowed = np.sqrt(lim * lim + d2 * np.maximum(tp.s[a:b] - s_near, 0.0))
        return float(allowed.min())

    def obstacle_distance(self, pose: tuple[float, float, float], known: np.ndarray) -> float:
        """Distance from the body centre to the nearest lethal cell of ``known`` (within a
        window of ``proximity_m``)."""
        reach = self.proximity_m + self.body_r
        x, y, yaw = pose
        cx = x + (self.front_m - self.vehicle.length_m / 2.0) * math.cos(yaw)
        cy = y + (self.front_m - self.vehicle.length_m / 2.0) * math.sin(yaw)
        g = self.grid
        gx, gy = g.world_to_grid((cx, cy))
        r = g.metres_to_cells(reach)
        x0, x1 = max(0, math.floor(gx - r)), min(g.nx, math.floor(gx + r) + 1)
        y0, y1 = max(0, math.floor(gy - r)), min(g.ny, math.floor(gy + r) + 1)
        win = np.isinf(known[y0:y1, x0:x1])
        if not win.any():
            return math.inf
        jy, jx = np.nonzero(win)
        ddx = np.maximum(np.maximum(jx + x0 - gx, gx - (jx + x0 + 1)), 0.0)
        ddy = np.maximum(np.maximum(jy + y0 - gy, gy - (jy + y0 + 1)), 0.0)
        half_w = self.vehicle.width_m / 2.0
        return max(0.0, float(g.cells_to_metres(np.hypot(ddx, ddy).min())) - half_w)
