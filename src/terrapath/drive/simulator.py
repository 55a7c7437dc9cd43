"""The on-line drive: follow the plan, see obstacles, re-plan while driving (the report's driving.m).

:func:`drive` simulates the vehicle at a fixed time step on the kinematic bicycle model
(:func:`terrapath.motion.kinematics.bicycle_step`, the same model the car-like planners use).
It owns the true world, the simulated sensor, the bicycle model and the collision check; what
the vehicle knows and decides (steps 2 to 5) is a :class:`~.session.DriveSession`, the loop a
real vehicle calls, whose stages the simulator calls each step. Each step:

1. moving obstacles move and the obstacle roulette may drop a new obstacle (true map);
2. the sensor updates the known map on the cells in view; the planning map (the known map
   inflated by the safety radius) follows cell by cell;
3. the path *ahead* of the vehicle is scanned for blocked cells (obstacles on the driven part are
   ignored); a blocked path, or a cross-track error over ``off_course_threshold_m`` (report 8.5),
   requests a re-plan;
4. a re-plan runs in a worker thread (``concurrent.futures.ThreadPoolExecutor`` with one worker)
   while the vehicle keeps following the old path: the new path is adopted after the re-plan's
   latency in simulated time -- its measured wall time by default -- part-way through a step if
   need be (the report's section 8.3);
5. the tracker steers; the speed is limited by terrain, by the curvature of the path ahead
   (``v <= sqrt(a_lat / kappa)``, braking planned ahead), by the regulated tracker and by the
   approach to the goal; a failsafe brakes to a stop when the blocked part of the path is within
   the stopping distance and no new path is ready yet, and the vehicle resumes when one is;
   the moving obstacles seen are tracked and the speed is capped (down to a stop, or a backing
   away) so that the body keeps out of their predicted swept region
   (:class:`_MovingObstacleMonitor`);
6. the vehicle moves on the bicycle model, its speed changing at the commanded rate until it
   reaches the target; the body rectangle is checked exactly against the *true* map (known,
   hidden, roulette and moving obstacles) as a swept body: at the step's end and, when the
   step moves the vehicle farther than ``sweep_m`` (half the body's smaller side, at most half
   a cell), at poses that far apart along the way, from each of which the sensor also looks;
   so no wall fits between two checked poses whatever ``dt_s``. A collision ends the drive
   (outcome ``collision``, at the first checked pose that touches), except a moving
   obstacle walking into the vehicle -- one that would have touched the body had the vehicle
   not moved over the step, i.e. the vehicle standing or moving out of its way --, which is
   counted in ``DriveLog.collisions_caused_by_others`` while the vehicle holds still until it
   has gone.

The drive ends ``reached`` within ``goal_tolerance_m`` of the goal, ``unreachable`` (with the
reason) when no path to the goal exists on the known map -- an obstacle on the goal included --,
``timeout`` after ``max_time_s``.

Threads and determinism: with ``threaded=False`` and the ``zero`` or ``fixed`` latency model the
drive depends on the wall clock only through the searches' time limits (a method's
``max_time_s``, a local re-plan's budget); ``DriveOptions.deterministic`` (on in the test suite
and in sweeps) also replaces those by expansion counts, so the drive is a pure function of the
scenario, the options and the seed. With ``threaded=True`` the measured latency is
nondeterministic too. The planning kernels are compiled ``nogil``, so the
search itself runs beside the simulation; the adapters' Python parts still take turns with it.
Since a re-plan (about a millisecond) is much shorter than a time step (0.1 s), the simulation
adopts the new path at the step where it is due, which is what true parallelism would give.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InvalidParameter
from ..maps.grid import GridMap
from ..motion.kinematics import bicycle_step
from ..motion.primitives import OrientedFootprints, body_overlaps_lethal, oriented_footprints
from ..types import ScenarioLike
from .failure import FailureKind, ReplanFailure
from .log import DriveLog, json_ready
from .options import (
    DriveOptions,
    ReplanOptions,
    RouletteOptions,
    SensorOptions,
    SpeedOptions,
    TrackerOptions,
)
from .sensor import (
    ObstacleTracker,
    Roulette,
    Sensor,
    World,
    body_disc_gap,
    moving_obstacles_of,
    path_conflict,
    rear_strip_gap,
)
from .tracker import TrackPath

if TYPE_CHECKING:
    from ..motion.vehicle import Vehicle
    from .session import Command, DriveSetup

__all__ = ["drive"]


@functools.lru_cache(maxsize=8)
def _footprints(vehicle: Vehicle, resolution_m: float) -> OrientedFootprints:
    return oriented_footprints(vehicle, resolution_m)


class _MovingObstacleMonitor:
    """Keeps the body out of the region the seen moving obstacles may sweep (a safety monitor).

    It tracks the moving obstacles the sensor reports (:class:`~.sensor.ObstacleTracker`) and
    predicts their swept region over the vehicle's stopping time plus
    ``DriveOptions.predict_margin_s``. When the path ahead of the body's front, within the
    distance needed to stop from the nominal speed, comes within the body's half width plus
    ``moving_clearance_m`` of that region, :meth:`speed_cap` limits the speed so that the
    vehicle can still stop ``failsafe_margin_m`` short of it (0: brake now). The stretch beside
    the body is not checked: an obstacle closing in from the side or behind is left behind by
    driving on, not by stopping in its way.

    Parameters
    ----------
    opts : DriveOptions
    decel_mps2 : float
        The normal braking limit (the vehicle's, or the drive's ``speed.decel_mps2``).
    nominal_mps : float
        Cruise speed, m/s.
    front_m : float
        Rear axle to the front of the body, metres.
    half_width_m : float
        Half the body's width, metres.
    resolution_m : float
        Map resolution (the path is sampled every quarter cell), metres.
    """

    def __init__(
        self,
        opts: DriveOptions,
        decel_mps2: float,
        nominal_mps: float,
        front_m: float,
        half_width_m: float,
        resolution_m: float,
    ) -> None:
        self.opts = opts
        self.tracker = ObstacleTracker()
        self.front_m = front_m
        self.clearance_m = half_width_m + opts.moving_clearance_m
        self.step_m = 0.25 * resolution_m
        # How far ahead to look: enough to stop from the nominal speed at the normal deceleration.
        self.scan_m = (
            nominal_mps**2 / (2.0 * decel_mps2) + nominal_mps * opts.dt_s + opts.failsafe_margin_m
        )
        self.decel = decel_mps2
        self.yielding = False  # an episode of yielding is under way (for the events)
        self.held_since: float | None = None  # standstill forced by a moving obstacle, since
        self.clear_since: float | None = None
        self.conflict: tuple[float, np.ndarray] | None = None  # (arc length, discs) last found
        self.waits = 0  # failed re-plans waited out in a row (wait_for_way)
        self.retry_at = -math.inf  # no "blocked" re-plan request before this time

    def observe(self, t: float, detections: Any) -> None:
        """Feed the sensor's moving-obstacle detections of time ``t``."""
        self.tracker.observe(t, detections)

    def speed_cap(self, t: float, v: float, track: TrackPath, s_near: float) -> float | None:
        """Largest speed that keeps the vehicle out of the predicted region; None if unlimited.

        ``0.0`` means "brake to a stop now" (at ``failsafe_decel_mps2``).
        """
        self.conflict = None
        if not self.tracker.tracks:
            return None
        o = self.opts
        a = o.failsafe_decel_mps2
        discs = self.tracker.predict(t, abs(v) / a + o.predict_margin_s)
        s0 = s_near + self.front_m
        s_c = path_conflict(
            track.xy, track.s, s0, s0 + self.scan_m, discs, self.clearance_m, self.step_m
        )
        if s_c is None:
            return None
        self.conflict = (s_c - s0, discs)  # distance ahead of the body's front
        d = s_c - s0 - o.failsafe_margin_m
        stop = v * v / (2.0 * a) + v * o.dt_s
        if d <= stop:
            return 0.0
        return math.sqrt(2.0 * self.decel * d)

    def events(self, t: float, cap: float | None, v: float) -> list[tuple[str, dict[str, Any]]]:
        """The events of this step: ``moving-obstacle-yield`` when an episode begins (the first
        conflict), ``moving-obstacle-clear`` after one second without a conflict."""
        out: list[tuple[str, dict[str, Any]]] = []
        if cap is not None:
            self.clear_since = None
            if not self.yielding:
                self.yielding = True
                assert self.conflict is not None
                out.append(
                    (
                        "moving-obstacle-yield",
                        {
                            "distance_m": self.conflict[0],
                            "speed_mps": v,
                            "tracks": [
                                {
                                    "id": k.id,
                                    "xy": list(k.position_at(t)),
                                    "velocity_mps": list(k.velocity_mps),
                                }
                                for k in self.tracker.tracks
                            ],
                        },
                    )
                )
        elif self.yielding:
            if self.clear_since is None:
                self.clear_since = t
            elif t - self.clear_since >= 1.0:
                self.yielding = False
                out.append(("moving-obstacle-clear", {}))
        return out

    def should_back_away(
        self, t: float, pose: tuple[float, float, float], vehicle: Vehicle
    ) -> bool:
        """Whether the standing vehicle should back out of a tracked obstacle's way.

        Over the time to back up ``recovery_backup_m`` at ``recovery_speed_mps`` plus
        ``predict_margin_s``, the body (the exact rectangle) is compared, instant by instant,
        with each obstacle's predicted disc then: yes when standing still lets an obstacle come
        within ``moving_clearance_m`` and backing up keeps a wider gap (backing up along the
        obstacle's own way, for example, does not), and the ground the body's rear edge backs
        onto at each instant (:func:`~.sensor.rear_strip_gap`) keeps ``moving_clearance_m``
        from every disc then: an obstacle last seen beside or behind the vehicle may be
        anywhere in its grown disc, and backing into that region is driving into it blind.
        """
        if not self.tracker.tracks:
            return False
        o = self.opts
        t_back = o.recovery_backup_m / o.recovery_speed_mps
        stay, back, onto = math.inf, math.inf, math.inf
        d_was = 0.0
        for tau in np.arange(0.0, t_back + o.predict_margin_s + 1e-9, 0.25):
            discs = self.tracker.discs_at(t, t + tau)
            d = min(tau, t_back) * o.recovery_speed_mps
            behind = bicycle_step(pose, 0.0, -d, vehicle.wheelbase_m) if d > 0 else pose
            stay = min(stay, float(body_disc_gap(pose, vehicle, discs).min()))
            back = min(back, float(body_disc_gap(behind, vehicle, discs).min()))
            if d > d_was:  # the ground the rear edge backs onto since the last instant
                onto = min(onto, float(rear_strip_gap(pose, vehicle, d, discs, d_was).min()))
                d_was = d
        return stay < o.moving_clearance_m and back > stay + 0.1 and onto > o.moving_clearance_m

    def backing_clear(self, t: float, pose: tuple[float, float, float], vehicle: Vehicle) -> bool:
        """Whether backing on is still safe: over the next second, the ground the back-up
        moves the body onto (:func:`~.sensor.rear_strip_gap`) keeps ``moving_clearance_m``
        from every tracked obstacle's predicted disc, and the body backing up keeps that gap
        too or a wider one than standing would. Re-checked at every step of a back-up, since
        the sensor looks forward and an obstacle the vehicle backs towards is tracked only by
        its prediction (a disc that grows while it is out of view)."""
        if not self.tracker.tracks:
            return True
        o = self.opts
        d_was = 0.0
        for tau in (0.25, 0.5, 1.0):
            discs = self.tracker.discs_at(t, t + tau)
            d = tau * o.recovery_speed_mps
            onto = float(rear_strip_gap(pose, vehicle, d, discs, d_was).min())
            d_was = d
            if onto < o.moving_clearance_m:
                return False
            behind = bicycle_step(pose, 0.0, -d, vehicle.wheelbase_m)
            back = float(body_disc_gap(behind, vehicle, discs).min())
            if back < o.moving_clearance_m and back < float(
                body_disc_gap(pose, vehicle, discs).min()
            ):
                return False
        return True

    #: Consecutive failed re-plans waited out for moving obstacles before the drive gives up.
    MAX_WAITS = 5

    def wait_for_way(self, t: float, xy: Any) -> bool:
        """Whether to wait out a failed re-plan: a tracked obstacle is within ``scan_m`` plus
        its radius of the vehicle (its seen cells may be what closes the way), and fewer than
        :attr:`MAX_WAITS` such waits ran in a row. Sets :attr:`retry_at` to ``yield_replan_s``
        from now."""
        if self.waits >= self.MAX_WAITS:
            return False
        near = any(
            math.dist(k.position_at(t), (float(xy[0]), float(xy[1])))
            <= k.radius_m + self.scan_m + self.front_m + self.clearance_m
            for k in self.tracker.tracks
        )
        if not near:
            return False
        self.waits += 1
        self.retry_at = t + self.opts.yield_replan_s
        return True

    def wants_replan(self, t: float, cap: float | None, v: float) -> bool:
        """Whether a standstill forced by a moving obstacle has lasted ``yield_replan_s``."""
        if cap != 0.0 or abs(v) >= max(self.opts.standstill_mps, 1e-6):
            self.held_since = None
            return False
        if self.held_since is None:
            self.held_since = t
            return False
        if t - self.held_since >= self.opts.yield_replan_s:
            self.held_since = t  # at most one request per yield_replan_s
            return True
        return False


class _Drive:
    """One simulated drive (see :func:`drive`): the true world, the simulated sensor and
    obstacle roulette, the bicycle model, the collision check and the trajectory record, around
    the :class:`~.session.DriveSession` that plans, checks, re-plans and steers."""

    def __init__(self, setup: DriveSetup) -> None:
        from .session import DriveSession

        scenario = setup.scenario
        self.scn = scenario
        self.opts = setup.options
        self.speed_opts = setup.speed
        self.replanner_name = setup.replanner
        self.seed = setup.seed
        self.vehicle = scenario.vehicle
        self.grid: GridMap = scenario.grid
        self.res = self.grid.resolution
        self.world = World(self.grid, scenario.hidden_obstacles, moving_obstacles_of(scenario))
        self.session = DriveSession.from_setup(setup)
        self.sensor = Sensor(self.grid, setup.sensor)
        self.roulette = Roulette(setup.roulette, setup.seed)
        self.body_r = self.vehicle.circumscribed_radius_m
        # the simulated vehicle
        self.pose = (float(scenario.start[0]), float(scenario.start[1]), float(scenario.heading))
        self.v = 0.0
        self.t = 0.0
        self.distance = 0.0
        self.collisions = 0
        self.collisions_by_others = 0
        self.in_contact = False  # a moving obstacle touches the vehicle
        self.contact_cleared_at = -math.inf  # when the last such contact ended
        self.rec: dict[str, list[float]] = {
            k: [] for k in ("t", "x", "y", "yaw", "v", "steer", "cte")
        }
        self._truth_version = -1
        # The swept body: the vehicle moves at most this far between two collision checks, so
        # that consecutive body rectangles overlap and no wall fits between them, whatever
        # dt_s (half the body's smaller side, and at most half a cell).
        self.sweep_m = 0.5 * min(self.vehicle.length_m, self.vehicle.width_m, self.res)
        self._seen: list[tuple[np.ndarray, np.ndarray]] = []  # in view at the sub-poses
        self._contact_from: tuple[float, float, float] | None = None

    def event(self, kind: str, **data: Any) -> None:
        """An event of the simulation, in the session's event list (one time line)."""
        self.session.t = self.t
        self.session.event(kind, **data)

    def _sync(self) -> None:
        """Tell the session the vehicle's state now."""
        self.session._set(self.t, self.pose, self.v)

    def command(self) -> Command:
        """The session's command for the state now."""
        self._sync()
        self.session.in_contact = self.in_contact
        cmd = self.session.command()
        if cmd.reset_speed:
            self.v = 0.0
        return cmd

    # ------------------------------------------------------------------ the true world
    def collides(self) -> bool:
        """Exact test of the body rectangle against the true map now."""
        g = self.grid
        x, y, _ = self.pose
        gx, gy = g.world_to_grid((x, y))
        r = g.metres_to_cells(self.body_r) + 1.0
        x0, x1 = math.floor(gx - r), math.floor(gx + r) + 1
        y0, y1 = math.floor(gy - r), math.floor(gy + r) + 1
        if x0 < 0 or y0 < 0 or x1 > g.nx or y1 > g.ny:
            return self._exact(self.world.true_lethal())
        win = self.world.static_lethal[y0:y1, x0:x1] | self.world.moving_lethal[y0:y1, x0:x1]
        if not win.any():
            return False
        return self._exact(self.world.true_lethal())

    def _exact(self, lethal: np.ndarray, pose: tuple[float, float, float] | None = None) -> bool:
        if self._truth_version != self.world.version or self._truth is None:
            self._truth = self.grid.with_cost(np.where(lethal, np.inf, 1.0))
            self._truth_version = self.world.version
        return body_overlaps_lethal(self._truth, self.vehicle, self.pose if pose is None else pose)

    _truth: GridMap | None = None

    #: Seconds after a contact with a moving obstacle ends within which a new contact is the
    #: same encounter (counted once in ``collisions_caused_by_others``).
    CONTACT_GAP_S = 1.0

    def hit_by_other(self, pose_start: tuple[float, float, float]) -> bool:
        """Whether the collision now is one a moving obstacle caused, not one the vehicle drove
        into: the body touches no static obstacle (only moving ones), and it would touch them
        too had it not moved over this step -- its body at the step's start pose meets the
        moving obstacles where they are now. A vehicle standing still, or backing away from an
        animal that walks on into it, is hit; a vehicle that closes the gap itself is not."""
        if not self.world.moving:
            return False
        key = len(self.world.extra)
        if self._static is None or self._static[0] != key:
            self._static = (
                key,
                self.grid.with_cost(np.where(self.world.static_lethal, np.inf, 1.0)),
            )
        if body_overlaps_lethal(self._static[1], self.vehicle, self.pose):
            return False
        return self._exact(self.world.true_lethal(), pose_start)

    _static: tuple[int, GridMap] | None = None

    def sense(self, s_near: float) -> tuple[list[Any], np.ndarray, np.ndarray]:
        """The roulette's new obstacle, then the simulated sensor: the moving obstacles in view
        and the known-map changes (the session's detections of this step)."""
        w = self.world
        track = self.session.track
        if self.roulette.active and track is not None:
            ob = self.roulette.spin(
                self.grid, track.xy, track.s, s_near, self.pose[:2], self.body_r
            )
            if ob is not None:
                w.add_obstacle(ob)
                self.event("roulette", center=list(ob.center), size_m=ob.size)
        ix, iy = self.sensor.visible_cells(self.pose)
        moving = w.moving_detections(ix, iy)
        if self._seen:
            # and what came into view on the way through the last step (the swept body's
            # poses, :meth:`integrate`): a sensor that runs all the time misses no wall
            seen = np.unique(
                np.concatenate([jy * self.grid.nx + jx for jx, jy in (*self._seen, (ix, iy))])
            )
            self._seen = []
            ix, iy = seen % self.grid.nx, seen // self.grid.nx
        cells, costs = w.sense(ix, iy)
        return moving, cells, costs

    # ------------------------------------------------------------------ motion
    def integrate(self, duration: float, cmd: Command) -> bool:
        """Move the simulated vehicle for ``duration`` seconds under ``cmd``.

        The motion is checked as a swept body: when the vehicle moves more than
        :attr:`sweep_m` in the step, the body is checked against the true map at poses at most
        that far apart along the way (the moving obstacles where they are then), and the
        sensor looks from each of them. At the first contact, or at the first pose within the
        goal tolerance, the vehicle stops there and this returns True (``self.t`` is then that
        pose's time); else False, with the vehicle at the step's end pose.
        """
        if duration <= 0.0:
            return False
        s = self.session
        steer, target, decel = cmd.steer_rad, cmd.speed_mps, cmd.decel_mps2
        wb = self.vehicle.wheelbase_m
        start, t0 = self.pose, self.t
        if target < 0.0:
            # Recovery: reverse at constant low speed (straight, or at the commanded steering of
            # a recovery's turn) while the known map allows it.
            dist = min(-target * duration, s.recovery_left)
            n = self._n_sub(dist)
            poses = [bicycle_step(start, steer, -dist * k / n, wb) for k in range(1, n + 1)]
            if dist <= 0.0 or any(s.reverse_blocked(p) for p in poses):
                s.recovery_left = 0.0
            else:
                for k, pose in enumerate(poses[:-1], start=1):
                    if self._stop_at(
                        pose, t0 + dist * k / n / -target, poses[k - 2] if k > 1 else start
                    ):
                        d = dist * k / n
                        self.distance += d
                        s.recovery_left -= d
                        self.v = target
                        return True
                self.pose = poses[-1]
                self.distance += dist
                s.recovery_left -= dist
                self.v = -target if s.recovery_left > 1e-9 else 0.0
                self.v = -self.v
            if s.recovery_left <= 1e-9:
                self.v = 0.0
                self._sync()
                s.end_backup(self.pose)
            return False
        v0 = self.v
        # The speed changes at the commanded rate (accel_mps2 up, decel down) until it reaches
        # the target, then holds: a stop within a long step takes the braking distance.
        dv = target - v0
        rate = s.speed.limits.accel_mps2 if dv > 0.0 else decel
        t_r = min(abs(dv) / rate, duration) if rate > 0.0 else duration
        a = math.copysign(rate, dv) if dv != 0.0 else 0.0
        v1 = v0 + a * t_r

        def along(tau: float) -> float:  # distance driven tau seconds into the step
            if tau <= t_r:
                return v0 * tau + 0.5 * a * tau * tau
            return v0 * t_r + 0.5 * a * t_r * t_r + v1 * (tau - t_r)

        dist = along(duration)
        if dist > 0.0:
            n = self._n_sub(max(v0, v1) * duration)
            prev = start
            for k in range(1, n):
                tau = duration * k / n
                d = along(tau)
                pose = bicycle_step(start, steer, d, wb)
                if self._stop_at(pose, t0 + tau, prev):
                    self.distance += d
                    s.recovery.drove_forward(d)
                    self.v = max(0.0, v0 + a * min(tau, t_r))
                    return True
                prev = pose
            self.pose = bicycle_step(start, steer, dist, wb)
            self.distance += dist
            s.recovery.drove_forward(dist)
        self.v = max(0.0, v1)
        return False

    def _n_sub(self, dist: float) -> int:
        """Pieces of a motion of ``dist`` metres that keep each within :attr:`sweep_m`."""
        return max(1, math.ceil(dist / self.sweep_m - 1e-9))

    def _stop_at(
        self, pose: tuple[float, float, float], t: float, prev: tuple[float, float, float]
    ) -> bool:
        """A pose on the way through a step (see :meth:`integrate`): the sensor looks from it,
        and True (the vehicle there, at time ``t``) when the body meets the true map or the
        pose is within the goal tolerance; ``prev`` is the pose checked before it (the start
        pose of :meth:`hit_by_other`)."""
        self._seen.append(self.sensor.visible_cells(pose))
        self.world.move_to(t)
        saved, self.pose = self.pose, pose
        if self.collides() or self.session.at_goal(pose):
            self.t = t
            self._contact_from = prev
            return True
        self.pose = saved
        return False

    # ------------------------------------------------------------------ the loop
    def run(self, progress: Callable[[float], None] | None = None) -> DriveLog:
        o = self.opts
        s = self.session
        every = max(1, round(1.0 / o.dt_s))  # progress reports once per simulated second
        if not s._start(self.pose, 0.0):
            assert s.failure is not None
            return self.finish("unreachable", s.failure)
        self.world.move_to(0.0)
        n_steps = math.ceil(o.max_time_s / o.dt_s - 1e-9)
        try:
            for k in range(n_steps + 1):
                self.t = k * o.dt_s
                if progress is not None and k % every == 0:
                    progress(self.t)
                self._sync()
                s_near, cte = s.locate(self.pose)
                moving, cells, costs = self.sense(s_near)
                s.sense(moving, cells, costs, s_near)
                why = s.check(s_near, cte)
                if why is not None:
                    return self.finish("unreachable", why)
                if k == n_steps:
                    self.record(0.0, cte)
                    return self.finish(
                        "timeout", f"goal not reached within max_time_s = {o.max_time_s:g} s"
                    )
                remaining = o.dt_s
                pose_start = self.pose
                cmd = self.command()
                if s.stuck is not None:
                    self.record(0.0, cmd.cross_track_m)
                    return self.finish("unreachable", s.stuck)
                self.record(cmd.steer_rad, cmd.cross_track_m)
                self._contact_from = None
                stopped = False  # at a contact or the goal on the way (the swept body)
                if s.pending is not None:
                    ready = s.ready_at(self.t + remaining)
                    if ready is not None:
                        first_part = min(max(ready - self.t, 0.0), remaining)
                        stopped = self.integrate(first_part, cmd)
                        if not stopped:
                            remaining -= first_part
                            self.t += first_part
                            self._sync()
                            why = s.adopt_ready(max(ready, self.t))
                            if why is not None:
                                return self.finish("unreachable", why)
                            cmd = self.command()
                if not stopped and not self.integrate(remaining, cmd):
                    self.t = (k + 1) * o.dt_s
                    self.world.move_to(self.t)
                if self._contact_from is not None:
                    pose_start = self._contact_from
                contact = self.collides()
                if contact and self.hit_by_other(pose_start):
                    # A moving obstacle walked into the vehicle (standing, or moving out of its
                    # way): counted apart, and the drive goes on (the vehicle holds still until
                    # the contact ends).
                    if not self.in_contact:
                        # A contact within CONTACT_GAP_S of the last one's end is the same
                        # encounter (cell-resolution contacts flicker as the animal passes).
                        if self.t - self.contact_cleared_at > self.CONTACT_GAP_S:
                            self.collisions_by_others += 1
                        self.event("hit-by-moving-obstacle", x=self.pose[0], y=self.pose[1])
                    self.in_contact = True
                elif contact:
                    self.collisions += 1
                    self.record(0.0, s.locate(self.pose)[1])
                    return self.finish(
                        "collision",
                        f"the body met an obstacle at ({self.pose[0]:.2f}, "
                        f"{self.pose[1]:.2f}) m, t = {self.t:.1f} s",
                    )
                elif self.in_contact:
                    self.in_contact = False
                    self.contact_cleared_at = self.t
                    self.event("contact-cleared")
                if s.at_goal(self.pose):
                    self.record(0.0, s.locate(self.pose)[1])
                    return self.finish("reached", "")
            raise AssertionError("unreachable loop end")  # pragma: no cover
        finally:
            s.close()

    def record(self, steer: float, cte: float) -> None:
        r = self.rec
        r["t"].append(self.t)
        r["x"].append(self.pose[0])
        r["y"].append(self.pose[1])
        r["yaw"].append(self.pose[2])
        r["v"].append(self.v)
        r["steer"].append(steer)
        r["cte"].append(cte)

    def finish(self, outcome: str, why: ReplanFailure | str) -> DriveLog:
        """End the drive: the :class:`DriveLog` (``why``: the typed failure, or a message that
        gets the outcome's default kind; ``""`` when reached)."""
        if not self.rec["t"]:
            self.record(0.0, 0.0)
        failure = _failure_of(outcome, why)
        reason = "" if failure is None else failure.message
        extra = {} if failure is None else {"reason": reason, "failure_kind": failure.kind.value}
        self.event(outcome, **extra)
        r = self.rec
        s = self.session
        return DriveLog(
            outcome=outcome,
            reason=reason,
            failure=failure,
            collisions=self.collisions,
            collisions_caused_by_others=self.collisions_by_others,
            drive_time_s=float(self.t),
            distance_m=float(self.distance),
            times=np.array(r["t"]),
            poses=np.stack([r["x"], r["y"], r["yaw"]], axis=-1),
            speeds=np.array(r["v"]),
            steering=np.array(r["steer"]),
            cross_track_error=np.array(r["cte"]),
            replans=s.replans,
            events=s.events,
            paths=s.paths,
            map_changes=s.changes,
            true_grid=self.world.true_grid(),
            scenario=getattr(self.scn, "name", ""),
            replanner=self.replanner_name,
            seed=self.seed,
            options=json_ready(s.options_record),
        )


#: The failure kind of a drive that ends with ``outcome`` and only a message.
_OUTCOME_KINDS = {
    "unreachable": FailureKind.NO_PATH,
    "timeout": FailureKind.TIME_LIMIT,
    "collision": FailureKind.COLLISION,
}


def _failure_of(outcome: str, why: ReplanFailure | str) -> ReplanFailure | None:
    """The typed failure a drive ends with: ``why`` itself, or a message typed by the outcome
    (None when the goal was reached)."""
    if isinstance(why, ReplanFailure):
        return why
    if outcome == "reached" and not why:
        return None
    return ReplanFailure(_OUTCOME_KINDS.get(outcome, FailureKind.NO_PATH), why)


def drive(
    scenario: ScenarioLike,
    replanner: str | None = None,
    seed: int | None = None,
    *,
    method: str | None = None,
    sensor: SensorOptions | Mapping[str, Any] | None = None,
    roulette: RouletteOptions | Mapping[str, Any] | None = None,
    tracker: TrackerOptions | Mapping[str, Any] | None = None,
    speed: SpeedOptions | Mapping[str, Any] | None = None,
    replan: ReplanOptions | Mapping[str, Any] | None = None,
    options: DriveOptions | Mapping[str, Any] | None = None,
    progress: Callable[[float], None] | None = None,
    **drive_options: Any,
) -> DriveLog:
    """Drive a scenario: track the plan, discover obstacles, re-plan while driving.

    Every plan of the drive (the initial one and each re-plan) uses ``method``; no re-planner
    ever substitutes another method (``DriveLog.replans[i].method`` is the method that ran).

    Parameters
    ----------
    scenario : Scenario or str
        A loaded scenario, or a built-in name / YAML path for ``load_scenario``. Its
        ``hidden_obstacles`` and ``moving_obstacles`` are the unknown obstacles; its ``drive:``
        section gives defaults for everything below.
    replanner : {"incremental", "local", "full"}, optional
        Default: the scenario's ``drive.replanner``, else the method's default re-planner
        (``incremental`` where the method has an incremental planner, else ``full``; the
        registry's ``Method.replanners`` lists what each method supports).
    method : str, optional
        The planning method; default: ``replan.method``, else the scenario's ``planner.method``
        (whose options apply when it is the same method).
    seed : int, optional
        Seed of the obstacle roulette (``numpy.random.default_rng``). Default: the scenario's
        ``drive.seed``, else 0.
    sensor, roulette, tracker, speed, replan : options dataclass or mapping, optional
        :class:`~terrapath.drive.options.SensorOptions`, ``RouletteOptions``, ``TrackerOptions``,
        ``SpeedOptions``, ``ReplanOptions``; a mapping overrides single fields of the scenario's.
    options : DriveOptions or mapping, optional
    progress : callable, optional
        Called with the simulated time in seconds once per simulated second (the CLI's progress
        bar); it must be cheap and must not raise.
    **drive_options
        Single :class:`~terrapath.drive.options.DriveOptions` fields (``dt_s=0.05``,
        ``threaded=False``...).

    Returns
    -------
    DriveLog
        Outcome (``reached``, ``unreachable``, ``timeout``, ``collision``), the trajectory, the
        re-plans and events, and the true map.

    Raises
    ------
    InvalidParameter
        Unknown re-planner or method, a re-planner the method does not support (naming the
        method and the re-planners that do), unknown option key or bad value (the message
        names the field).

    Examples
    --------
    >>> from terrapath.drive.simulator import drive
    >>> log = drive("seed-field-hidden", replanner="local", threaded=False)   # doctest: +SKIP
    >>> log.outcome, log.collisions                                          # doctest: +SKIP
    ('reached', 0)
    """
    if isinstance(scenario, (str, os.PathLike)):  # a name, or any object with __fspath__
        from ..scenarios import load_scenario

        scenario = load_scenario(scenario)
    if not hasattr(scenario, "grid") or not hasattr(scenario, "vehicle"):
        raise InvalidParameter(
            f"scenario: must be a Scenario, a built-in name or a path, got {type(scenario).__name__}"
        )
    from .session import resolve_setup

    groups = {"sensor": sensor, "roulette": roulette, "tracker": tracker, "speed": speed}
    setup = resolve_setup(
        scenario, replanner, seed, method, {**groups, "replan": replan}, options, drive_options
    )
    return _Drive(deterministic_setup(setup, options, drive_options)).run(progress)


#: Environment variable that turns ``DriveOptions.deterministic=None`` on (the test suite's).
DETERMINISTIC_ENV = "TERRAPATH_DETERMINISTIC"


def deterministic_setup(
    setup: DriveSetup, options: Any = None, drive_options: Mapping[str, Any] | None = None
) -> DriveSetup:
    """``setup`` made deterministic when ``DriveOptions.deterministic`` says so (see there).

    A deterministic drive runs its re-plans inline with the ``zero`` (or ``fixed``) latency
    model, and every search of it with ``max_time_s=None`` and ``max_expansions`` at most
    ``deterministic_expansions``; the local re-planner's wall-time budget is dropped. ``None``
    follows :data:`DETERMINISTIC_ENV` unless the caller (``options`` or ``drive_options``)
    asked for ``threaded=True`` or ``latency_model="measured"``.
    """
    o = setup.options
    on = o.deterministic
    if on is None:
        asked: dict[str, Any] = {}
        for src in (options, drive_options):
            if isinstance(src, Mapping):
                asked.update(src)
        wall = asked.get("threaded") is True or asked.get("latency_model") == "measured"
        on = os.environ.get(DETERMINISTIC_ENV, "") in ("1", "true", "yes") and not wall
    if not on:
        return dataclasses.replace(setup, options=dataclasses.replace(o, deterministic=False))
    if o.latency_model == "measured":
        raise InvalidParameter(
            "latency_model: a deterministic drive cannot use the measured latency; "
            "expected 'zero' or 'fixed', got 'measured'"
        )
    opts = dataclasses.replace(
        o, deterministic=True, threaded=False, latency_model=o.latency_model or "zero"
    )
    scn = setup.scenario
    method = setup.replan.method or scn.planner.method
    planner_opts = dict(scn.planner.options) if method == scn.planner.method else {}
    cap = planner_opts.get("max_expansions")
    n = opts.deterministic_expansions
    if cap is not None:
        n = min(int(cap), n)
    planner_opts.update(max_time_s=None, max_expansions=n)
    planner = dataclasses.replace(scn.planner, method=method, options=planner_opts)
    return dataclasses.replace(
        setup,
        scenario=dataclasses.replace(scn, planner=planner),
        options=opts,
        replan=dataclasses.replace(setup.replan, max_time_s=None),
    )
