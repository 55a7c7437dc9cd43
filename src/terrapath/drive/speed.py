"""The speed limiter of a :class:`~.session.DriveSession`: terrain, curvature, goal and
obstacle-distance limits on the tracker's target speed."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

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

    def target(
        self, pose: tuple[float, float, float], track: TrackPath, s_near: float, cap_mps: float
    ) -> float:
        """The target speed at ``pose`` (``s_near`` along ``track``): the nominal speed, the
        terrain's, the curvature limit ahead, the tracker's cap ``cap_mps`` and the braking
        distance to the path's end (not below ``min_speed_mps``)."""
        o = self.options
        target = min(
            self.nominal, self.terrain_speed(pose), self.curvature_speed(track, s_near), cap_mps
        )
        d_goal = track.length - s_near
        return min(target, max(math.sqrt(2.0 * o.decel_mps2 * max(d_goal, 0.0)), o.min_speed_mps))

    def terrain_speed(self, pose: tuple[float, float, float]) -> float:
        """The speed the terrain under ``pose`` allows."""
        o = self.options
        x, y, _ = pose
        ix, iy = self.grid.world_to_cells((x, y))
        if not (0 <= ix < self.grid.nx and 0 <= iy < self.grid.ny):
            return self.nominal
        c = float(self.terrain[iy, ix])
        if o.speed_by_cost is not None:
            for k, v in o.speed_by_cost.items():
                if abs(k - c) <= 1e-9 * max(1.0, abs(c)):
                    return v
        if o.reference_cost is None:
            return self.nominal
        return max(o.min_speed_mps, self.nominal * min(1.0, o.reference_cost / c))

    def curvature_speed(self, track: TrackPath, s_near: float) -> float:
        """Largest speed from which every curvature limit ahead can still be met by braking."""
        o = self.options
        tp = track
        horizon = self.nominal**2 / (2.0 * o.decel_mps2) + 1.0
        a = int(np.searchsorted(tp.s, s_near))
        b = int(np.searchsorted(tp.s, s_near + horizon, side="right"))
        if b <= a:
            return math.inf
        kap = np.maximum(tp.curvature[a:b], 1e-9)
        allowed = np.sqrt(
            o.lateral_accel_mps2 / kap + 2.0 * o.decel_mps2 * np.maximum(tp.s[a:b] - s_near, 0.0)
        )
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
