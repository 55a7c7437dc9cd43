"""Path tracking: pure pursuit with the report's adaptive look-ahead, a regulated variant, Stanley.

* Pure pursuit (Coulter, "Implementation of the Pure Pursuit Path Tracking Algorithm",
  CMU-RI-TR-92-01, 1992): steer the rear axle along the circular arc through the look-ahead
  point, curvature ``kappa = 2 y_L / l^2`` (``y_L`` the point's lateral offset in the vehicle
  frame, ``l`` its distance), steering ``delta = atan(L kappa)``. The report's tracker (its
  ``driving_path.m``) picked the path node "nearest + 4 + round(0.2 x distance to the path)" on a
  1 m node path; in metres that is a look-ahead of ``lookahead_m + lookahead_gain x |e|`` along the
  path from the nearest point (4 m + 0.2 |e| with the defaults), ``e`` the cross-track error.
* Regulated pure pursuit (Macenski et al., Autonomous Robots 2023; nav2's
  ``RegulatedPurePursuitController``): the look-ahead scales with the speed ratio (floored at
  ``min_lookahead_m``), so the vehicle tracks tighter when slow, and the speed is regulated down
  on tight pursuit arcs and near known obstacles.
* Stanley (Thrun et al., "Stanley: the robot that won the DARPA Grand Challenge", J. Field
  Robotics 23(9), 2006): ``delta = psi_e + atan(k e / (v + v_soft))`` at the front axle.

Every controller saturates the steering at the vehicle's lock ``+/- max_steer``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from ..motion.vehicle import Vehicle
from ..path.timing import CURVATURE_WINDOW_M, densify, windowed_curvature
from ..types import PointLike, PointsLike, PoseLike
from .options import TrackerOptions

__all__ = ["TrackCommand", "TrackPath", "Tracker", "pure_pursuit_steer", "stanley_steer"]


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class TrackPath:
    """A path prepared for tracking: waypoints with arc length, headings and curvature.

    The polyline is densified so that consecutive nodes are at most ``spacing_m`` apart (its
    vertices are kept). Curvature at a node is the heading change over the arc
    ``[s - h, s + h]`` divided by ``2 h`` (``h = curvature_window_m``), which spreads a
    polyline's corner over the distance a vehicle needs to turn it.

    Parameters
    ----------
    xy : array_like, shape (N, 2)
        Waypoints, world metres (N >= 1).
    spacing_m : float
        Largest node spacing, metres (the map resolution: nodes are the report's 1 m nodes).
    curvature_window_m : float, default 1.0
    """

    def __init__(
        self, xy: PointsLike, spacing_m: float, curvature_window_m: float = CURVATURE_WINDOW_M
    ) -> None:
        p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        if len(p) == 0 or not np.isfinite(p).all():
            raise InvalidParameter(
                f"path: must hold at least one finite point, got shape {p.shape}"
            )
        keep = np.ones(len(p), dtype=bool)
        keep[1:] = np.hypot(*np.diff(p, axis=0).T) > 1e-9
        p = p[keep]
        if len(p) == 1:
            p = np.vstack([p, p + np.array([[1e-6, 0.0]])])
        dense = densify(p, spacing_m)
        self.spacing_m = float(spacing_m)
        self.xy = dense
        d = np.diff(dense, axis=0)
        self.seg_len = np.hypot(d[:, 0], d[:, 1])
        self.s = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.seg_yaw = np.arctan2(d[:, 1], d[:, 0])
        self.length = float(self.s[-1])
        # Curvature over a window of +/- h: the one estimate drive_time uses too.
        self.curvature = windowed_curvature(self.s, self.seg_yaw, self.s, float(curvature_window_m))

    def __len__(self) -> int:
        return len(self.xy)

    def point_at(self, s: float) -> np.ndarray:
        """World point at arc length ``s`` (clipped to the path), shape (2,)."""
        s = min(max(float(s), 0.0), self.length)
        return np.array([np.interp(s, self.s, self.xy[:, 0]), np.interp(s, self.s, self.xy[:, 1])])

    def yaw_at(self, s: float) -> float:
        """Heading of the segment at arc length ``s``, radians."""
        i = int(np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.seg_yaw) - 1))
        return float(self.seg_yaw[i])

    def nearest(
        self, x: float, y: float, hint_s: float | None = None, window_m: float = 8.0
    ) -> tuple[float, float]:
        """Arc length and distance of the point of the path nearest ``(x, y)``.

        With ``hint_s`` only the part ``[hint_s - 2, hint_s + window_m]`` is searched (the
        progress of a tracked vehicle), so that a path passing near itself does not make the
        vehicle jump ahead; the whole path is searched when the window's nearest point is
        further than ``window_m``.

        Returns
        -------
        (s, distance) : (float, float)
            Metres.
        """
        if hint_s is None:
            a, b = 0, len(self.seg_len)
        else:
            a = max(0, int(np.searchsorted(self.s, hint_s - 2.0)) - 1)
            b = min(len(self.seg_len), int(np.searchsorted(self.s, hint_s + window_m)) + 1)
            if b <= a:
                a, b = max(0, b - 1), b
        s, dist = self._nearest_in(x, y, a, b)
        if hint_s is not None and dist > window_m:
            s, dist = self._nearest_in(x, y, 0, len(self.seg_len))
        return s, dist

    def _nearest_in(self, x: float, y: float, a: int, b: int) -> tuple[float, float]:
        p0 = self.xy[a:b]
        d = self.xy[a + 1 : b + 1] - p0
        L2 = np.maximum((d * d).sum(axis=1), 1e-18)
        t = np.clip(((x - p0[:, 0]) * d[:, 0] + (y - p0[:, 1]) * d[:, 1]) / L2, 0.0, 1.0)
        qx = p0[:, 0] + t * d[:, 0] - x
        qy = p0[:, 1] + t * d[:, 1] - y
        dist2 = qx * qx + qy * qy
        k = int(np.argmin(dist2))
        return float(self.s[a + k] + t[k] * self.seg_len[a + k]), float(math.sqrt(dist2[k]))


def pure_pursuit_steer(
    pose: PoseLike, target: PointLike, wheelbase_m: float, max_steer_rad: float
) -> tuple[float, float]:
    """Pure-pursuit steering towards a world ``target`` from rear-axle ``pose`` ``(x, y, yaw)``.

    Returns
    -------
    (steer_rad, curvature_per_m)
        Steering saturated at ``+/- max_steer_rad``; the (unsaturated) pursuit arc's curvature.
    """
    x, y, yaw = pose
    dx, dy = target[0] - x, target[1] - y
    c, s = math.cos(yaw), math.sin(yaw)
    lx, ly = c * dx + s * dy, -s * dx + c * dy  # target in the vehicle frame
    l2 = lx * lx + ly * ly
    kappa = 0.0 if l2 < 1e-12 else 2.0 * ly / l2
    if lx < 0.0 and abs(ly) < 1e-9 * max(1.0, abs(lx)):
        # Straight behind: the arc is degenerate (kappa = 0 would drive away); turn at full lock.
        kappa = math.inf
    steer = math.pi / 2 if math.isinf(kappa) else math.atan(wheelbase_m * kappa)
    return max(-max_steer_rad, min(max_steer_rad, steer)), kappa


def stanley_steer(
    pose: PoseLike,
    path: TrackPath,
    speed_mps: float,
    wheelbase_m: float,
    max_steer_rad: float,
    gain: float,
    softening_mps: float,
    hint_s: float | None = None,
) -> float:
    """Stanley steering (front-axle reference), saturated at ``+/- max_steer_rad``."""
    x, y, yaw = pose
    fx, fy = x + wheelbase_m * math.cos(yaw), y + wheelbase_m * math.sin(yaw)
    s, _ = path.nearest(fx, fy, hint_s)
    q = path.point_at(s)
    # Signed lateral offset of the path from the front axle, > 0 when the path is on the left.
    e_left = -(q[0] - fx) * math.sin(yaw) + (q[1] - fy) * math.cos(yaw)
    steer = _wrap(path.yaw_at(s) - yaw) + math.atan2(gain * e_left, abs(speed_mps) + softening_mps)
    return max(-max_steer_rad, min(max_steer_rad, steer))


@dataclass(frozen=True)
class TrackCommand:
    """One tracker output.

    Attributes
    ----------
    steer_rad : float
        Saturated steering angle, radians.
    s_near : float
        Arc length of the path point nearest the rear axle, metres.
    cross_track_m : float
        Distance from the rear axle to the path, metres.
    lookahead_m : float
        Look-ahead used (0 for Stanley), metres.
    speed_cap_mps : float
        The regulated speed cap (``inf`` when not regulating).
    """

    steer_rad: float
    s_near: float
    cross_track_m: float
    lookahead_m: float
    speed_cap_mps: float


class Tracker:
    """Steering (and, regulated, a speed cap) to follow a :class:`TrackPath`.

    Parameters
    ----------
    vehicle : Vehicle
    options : TrackerOptions
    nominal_mps : float
        Cruise speed the regulated look-ahead and speed caps scale with.
    """

    def __init__(self, vehicle: Vehicle, options: TrackerOptions, nominal_mps: float) -> None:
        self.vehicle = vehicle
        self.options = options
        self.nominal_mps = float(nominal_mps)

    @property
    def floor_speed_mps(self) -> float:
        """The speed below which the look-ahead no longer shrinks: the nominal speed, or for
        ``regulated`` the speed at which its look-ahead reaches ``min_lookahead_m``."""
        o = self.options
        if o.method != "regulated":
            return self.nominal_mps
        return self.nominal_mps * min(1.0, o.min_lookahead_m / o.lookahead_m)

    def command(
        self,
        pose: PoseLike,
        speed_mps: float,
        path: TrackPath,
        hint_s: float | None = None,
        obstacle_distance_m: float = math.inf,
    ) -> TrackCommand:
        """Steering for rear-axle ``pose`` at ``speed_mps`` on ``path``.

        ``obstacle_distance_m`` (distance from the vehicle to the nearest known lethal cell)
        feeds the regulated variant's proximity speed cap.
        """
        o = self.options
        v = self.vehicle
        x, y, _ = pose
        s_near, cte = path.nearest(x, y, hint_s)
        if o.method == "stanley":
            steer = stanley_steer(
                pose,
                path,
                speed_mps,
                v.wheelbase_m,
                v.max_steer_rad,
                o.stanley_gain,
                o.stanley_softening_mps,
                s_near,
            )
            return TrackCommand(steer, s_near, cte, 0.0, math.inf)
        look = o.lookahead_m + o.lookahead_gain * cte
        if o.method == "regulated":
            ratio = min(1.0, abs(speed_mps) / self.nominal_mps) if self.nominal_mps > 0 else 1.0
            look = max(o.min_lookahead_m, look * ratio)
        target = path.point_at(s_near + look)
        # Near the end, aim at the goal itself (extending the look-ahead past it would not help).
        steer, kappa = pure_pursuit_steer(pose, target, v.wheelbase_m, v.max_steer_rad)
        cap = math.inf
        if o.method == "regulated":
            radius = math.inf if kappa == 0.0 else 1.0 / abs(kappa)
            if radius < o.regulated_min_radius_m:
                cap = self.nominal_mps * max(radius / o.regulated_min_radius_m, o.proximity_floor)
            if obstacle_distance_m < o.proximity_m:
                cap = min(
                    cap,
                    self.nominal_mps * max(obstacle_distance_m / o.proximity_m, o.proximity_floor),
                )
        return TrackCommand(steer, s_near, cte, look, cap)
