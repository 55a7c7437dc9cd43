"""The on-line drive: follow the plan, see obstacles, re-plan while driving (the report's driving.m).

:func:`drive` simulates the vehicle at a fixed time step on the kinematic bicycle model
(:func:`terrapath.motion.kinematics.bicycle_step`, the same model the car-like planners use).
Each step:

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
6. the body rectangle is checked exactly against the *true* map (known, hidden, roulette and
   moving obstacles); a collision ends the drive (outcome ``collision``), except a moving
   obstacle walking into the standing vehicle, which is counted in
   ``DriveLog.collisions_caused_by_others`` while the vehicle holds still until it has gone.

The drive ends ``reached`` within ``goal_tolerance_m`` of the goal, ``unreachable`` (with the
reason) when no path to the goal exists on the known map -- an obstacle on the goal included --,
``timeout`` after ``max_time_s``.

Threads and determinism: with ``threaded=False`` and the ``zero`` or ``fixed`` latency model the
drive is a pure function of the scenario, the options and the seed. With ``threaded=True`` the
only nondeterminism is the measured latency. The planning kernels are compiled ``nogil``, so the
search itself runs beside the simulation; the adapters' Python parts still take turns with it.
Since a re-plan (about a millisecond) is much shorter than a time step (0.1 s), the simulation
adopts the new path at the step where it is due, which is what true parallelism would give.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import time
from collections.abc import Callable, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config import check_int_range
from ..errors import InvalidParameter
from ..maps.grid import GridMap
from ..motion.kinematics import bicycle_step
from ..motion.primitives import OrientedFootprints, body_overlaps_lethal, oriented_footprints
from ..search.registry import get_method
from ..types import ScenarioLike
from .failure import FailureKind, ReplanFailure
from .log import DriveLog, ReplanRecord, json_ready
from .options import (
    OPTION_GROUPS,
    REPLANNERS,
    DriveOptions,
    ReplanOptions,
    RouletteOptions,
    SensorOptions,
    SpeedOptions,
    TrackerOptions,
    build_group,
    check_replanner,
    default_replanner,
    validate_drive_section,
)
from .recovery import RecoveryBudget, goal_connected
from .replan import PlanningMap, ReplanJob, ReplanOutcome, find_blocked, make_replanner
from .sensor import (
    ObstacleTracker,
    Roulette,
    Sensor,
    World,
    body_disc_gap,
    moving_obstacles_of,
    path_conflict,
)
from .tracker import Tracker, TrackPath

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

    from ..motion.vehicle import Vehicle
    from ..scenarios.loader import Scenario

__all__ = ["drive"]


@functools.lru_cache(maxsize=8)
def _footprints(vehicle: Vehicle, resolution_m: float) -> OrientedFootprints:
    return oriented_footprints(vehicle, resolution_m)


def _merge(cls: type, section_value: Any, user: Any, context: str) -> Any:
    """Options from the scenario's section overridden by the caller's (instance wins wholesale)."""
    if user is None:
        return section_value
    if isinstance(user, cls):
        return user
    if isinstance(user, Mapping):
        base = {f.name: getattr(section_value, f.name) for f in dataclasses.fields(cls)}
        base.update(user)
        return (
            build_group(cls, base, context)
            if set(user) <= set(base)
            else build_group(cls, dict(user), context)
        )
    raise InvalidParameter(
        f"{context}: must be a {cls.__name__} or a mapping, got {type(user).__name__}"
    )


class _Pending:
    """A re-plan in flight: the future (or the synchronous outcome) and when it was asked."""

    def __init__(
        self, job: ReplanJob, t_req: float, future: Future | None, outcome: ReplanOutcome | None
    ) -> None:
        self.job = job
        self.t_req = t_req
        self.future = future
        self.outcome = outcome
        self.wall0 = time.perf_counter()

    def result(self) -> ReplanOutcome:
        if self.outcome is None:
            assert self.future is not None
            self.outcome = self.future.result()
        return self.outcome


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
    speed : SpeedOptions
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
        speed: SpeedOptions,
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
            nominal_mps**2 / (2.0 * speed.decel_mps2)
            + nominal_mps * opts.dt_s
            + opts.failsafe_margin_m
        )
        self.decel = speed.decel_mps2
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
        obstacle's own way, for example, does not).
        """
        if not self.tracker.tracks:
            return False
        o = self.opts
        t_back = o.recovery_backup_m / o.recovery_speed_mps
        stay, back = math.inf, math.inf
        for tau in np.arange(0.0, t_back + o.predict_margin_s + 1e-9, 0.25):
            discs = self.tracker.discs_at(t, t + tau)
            d = min(tau, t_back) * o.recovery_speed_mps
            behind = bicycle_step(pose, 0.0, -d, vehicle.wheelbase_m) if d > 0 else pose
            stay = min(stay, float(body_disc_gap(pose, vehicle, discs).min()))
            back = min(back, float(body_disc_gap(behind, vehicle, discs).min()))
        return stay < o.moving_clearance_m and back > stay + 0.1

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
    """One simulated drive (see :func:`drive`)."""

    def __init__(
        self,
        scenario: Scenario,
        replanner: str,
        seed: int,
        opts: DriveOptions,
        sensor: SensorOptions,
        roulette: RouletteOptions,
        tracker: TrackerOptions,
        speed: SpeedOptions,
        replan: ReplanOptions,
    ) -> None:
        self.scn = scenario
        self.opts = opts
        self.speed_opts = speed
        self.replanner_name = replanner
        self.seed = seed
        self.vehicle = scenario.vehicle
        self.grid: GridMap = scenario.grid
        self.res = self.grid.resolution
        self.nominal = speed.nominal_mps or self.vehicle.speed_mps
        self.latency_model = opts.effective_latency_model
        self.world = World(self.grid, scenario.hidden_obstacles, moving_obstacles_of(scenario))
        method = replan.method or scenario.planner.method
        radius = replan.safety_margin_m + (
            0.0 if get_method(method).checks_body else self.vehicle.inscribed_radius_m
        )
        self.planning = PlanningMap(self.grid, self.world.known_cost, radius, scenario.goal)
        self.sensor = Sensor(self.grid, sensor)
        self.roulette = Roulette(roulette, seed)
        self.tracker = Tracker(self.vehicle, tracker, self.nominal)
        self.replanner = make_replanner(replanner, scenario, self.planning, replan)
        assert self.vehicle.rear_overhang_m is not None
        self.front_m = self.vehicle.length_m - self.vehicle.rear_overhang_m
        self.body_r = self.vehicle.circumscribed_radius_m
        # Conservative footprint tables (numba) for the collision monitor's many checks; the
        # honest collision count against the true map uses the exact checker.
        self.footprints = _footprints(self.vehicle, self.res)
        self.terrain = np.asarray(scenario.terrain)
        groups: tuple[DataclassInstance, ...] = (sensor, roulette, tracker, speed, replan)
        self.options_record = {
            "drive": dataclasses.asdict(opts),
            **{k: dataclasses.asdict(v) for k, v in zip(OPTION_GROUPS, groups, strict=True)},
        }
        # state
        self.pose = (float(scenario.start[0]), float(scenario.start[1]), float(scenario.heading))
        self.v = 0.0
        self.t = 0.0
        self.hint: float | None = None
        self.track: TrackPath | None = None
        self.blocked: tuple[float, float | None] | None = None
        self.pending: _Pending | None = None
        self.braking = False
        self.stopping = False
        self.recovery_left = 0.0
        # Recovery manoeuvres at one place (a new series once the vehicle drove on).
        self.recovery = RecoveryBudget(
            opts.max_recoveries, 2.0 * opts.recovery_backup_m + self.vehicle.length_m
        )
        self.recover_for: str | None = None  # a failed re-plan waiting for its back-up
        self.stuck: ReplanFailure | None = None
        self.rejected = 0  # re-plans in a row whose path the checker rejected (max_tries)
        self.max_tries = replan.max_tries
        self.updates: list[tuple[np.ndarray, np.ndarray]] = []
        self.replans: list[ReplanRecord] = []
        self.events: list[dict[str, Any]] = []
        self.paths: list[tuple[float, np.ndarray]] = []
        self.changes: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.rec: dict[str, list[float]] = {
            k: [] for k in ("t", "x", "y", "yaw", "v", "steer", "cte")
        }
        self.distance = 0.0
        self.collisions = 0
        self.collisions_by_others = 0
        self.in_contact = False  # a moving obstacle touches the standing vehicle
        self.moving = _MovingObstacleMonitor(
            opts, speed, self.nominal, self.front_m, self.vehicle.width_m / 2.0, self.res
        )
        self._truth_version = -1
        self._dirty = True
        self.executor: ThreadPoolExecutor | None = None

    # ------------------------------------------------------------------ helpers
    def event(self, kind: str, **data: Any) -> None:
        self.events.append(json_ready({"time": round(self.t, 9), "kind": kind, **data}))

    def job(self, reason: str, s_vehicle: float) -> ReplanJob:
        assert self.track is not None
        updates, self.updates = self.updates, []
        return ReplanJob(
            reason,
            self.pose,
            self.track,
            s_vehicle,
            self.blocked,
            self.planning.snapshot(),
            updates,
        )

    def adopt(self, xy: np.ndarray) -> None:
        self.track = TrackPath(xy, self.res)
        self.hint = None
        self._dirty = True
        self.paths.append((self.t, np.array(self.track.xy if len(xy) > 4000 else xy)))

    def terrain_speed(self) -> float:
        o = self.speed_opts
        x, y, _ = self.pose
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

    def curvature_speed(self, s_near: float) -> float:
        """Largest speed from which every curvature limit ahead can still be met by braking."""
        o = self.speed_opts
        tp = self.track
        assert tp is not None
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

    def obstacle_distance(self) -> float:
        """Distance from the body centre to the nearest known lethal cell (within a window)."""
        reach = self.tracker.options.proximity_m + self.body_r
        x, y, yaw = self.pose
        cx = x + (self.front_m - self.vehicle.length_m / 2.0) * math.cos(yaw)
        cy = y + (self.front_m - self.vehicle.length_m / 2.0) * math.sin(yaw)
        g = self.grid
        gx, gy = g.world_to_grid((cx, cy))
        r = g.metres_to_cells(reach)
        x0, x1 = max(0, math.floor(gx - r)), min(g.nx, math.floor(gx + r) + 1)
        y0, y1 = max(0, math.floor(gy - r)), min(g.ny, math.floor(gy + r) + 1)
        win = np.isinf(self.planning.known[y0:y1, x0:x1])
        if not win.any():
            return math.inf
        jy, jx = np.nonzero(win)
        ddx = np.maximum(np.maximum(jx + x0 - gx, gx - (jx + x0 + 1)), 0.0)
        ddy = np.maximum(np.maximum(jy + y0 - gy, gy - (jy + y0 + 1)), 0.0)
        half_w = self.vehicle.width_m / 2.0
        return max(0.0, float(g.cells_to_metres(np.hypot(ddx, ddy).min())) - half_w)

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

    def _exact(self, lethal: np.ndarray) -> bool:
        if self._truth_version != self.world.version or self._truth is None:
            self._truth = self.grid.with_cost(np.where(lethal, np.inf, 1.0))
            self._truth_version = self.world.version
        return body_overlaps_lethal(self._truth, self.vehicle, self.pose)

    _truth: GridMap | None = None

    def emergency(self) -> bool:
        """Collision monitor: would tracking the path for the stopping distance hit a known obstacle?

        Rolls the tracker forward on the bicycle model (at the current speed) for the stopping
        distance at the failsafe deceleration plus ``failsafe_margin_m``, checking the body
        exactly against the known map. A point-robot path that the car cannot follow (a turn
        tighter than its lock, a late view of a large obstacle) is caught here before the body
        touches anything.
        """
        o = self.opts
        reach = (
            self.v * self.v / (2.0 * o.failsafe_decel_mps2) + o.failsafe_margin_m + self.v * o.dt_s
        )
        g = self.grid
        x, y, _ = self.pose
        gx, gy = g.world_to_grid((x, y))
        r = g.metres_to_cells(reach + self.body_r) + 1.0
        x0, x1 = max(0, math.floor(gx - r)), min(g.nx, math.floor(gx + r) + 1)
        y0, y1 = max(0, math.floor(gy - r)), min(g.ny, math.floor(gy + r) + 1)
        at_edge = x0 == 0 or y0 == 0 or x1 == g.nx or y1 == g.ny  # off-map counts as an obstacle
        if not at_edge and not np.isinf(self.planning.known[y0:y1, x0:x1]).any():
            return False
        if self._known_grid is None:
            self._known_grid = self.grid.with_cost(self.planning.known)
        assert self.track is not None
        pose, hint, done = self.pose, self.hint, 0.0
        step = 0.25 * self.res
        v = max(self.v, 0.5)
        steer = 0.0
        k = 0
        while done < reach:
            if k % 2 == 0:  # steer anew every half cell, check every quarter cell
                cmd = self.tracker.command(pose, v, self.track, hint)
                hint, steer = cmd.s_near, cmd.steer_rad
            pose = bicycle_step(pose, steer, step, self.vehicle.wheelbase_m)
            done += step
            k += 1
            if self.footprints.collides(self._known_grid, pose):
                return True
        return False

    _known_grid: GridMap | None = None

    def keep_clear_of_moving(self, s_near: float) -> float | None:
        """Speed cap from the moving-obstacle monitor (None: none), with its events and, after
        a standstill of ``yield_replan_s``, a re-plan request (reason ``moving-obstacle``)."""
        assert self.track is not None
        cap = self.moving.speed_cap(self.t, self.v, self.track, s_near)
        for kind, data in self.moving.events(self.t, cap, self.v):
            self.event(kind, **data)
        if self.moving.wants_replan(self.t, cap, self.v) and self.pending is None:
            self.event("moving-obstacle-replan")
            self.request("moving-obstacle", s_near)
        return cap

    def hit_by_other(self, v_start: float) -> bool:
        """Whether the collision now is one a moving obstacle caused: the vehicle stood (nearly)
        still over the step and its body touches no static obstacle (only moving ones)."""
        lim = self.opts.standstill_mps
        if max(abs(v_start), abs(self.v)) >= lim or not self.world.moving:
            return False
        key = len(self.world.extra)
        if self._static is None or self._static[0] != key:
            self._static = (
                key,
                self.grid.with_cost(np.where(self.world.static_lethal, np.inf, 1.0)),
            )
        return not body_overlaps_lethal(self._static[1], self.vehicle, self.pose)

    _static: tuple[int, GridMap] | None = None

    # ------------------------------------------------------------------ re-planning
    def request(self, reason: str, s_near: float) -> None:
        """Start a re-plan (in the worker thread when threaded). After a rejected path the
        next ``blocked`` request is a ``retry``, which the local re-planner plans in full."""
        if reason == "blocked" and self.rejected:
            reason = "retry"
        job = self.job(reason, s_near)
        if self.executor is not None:
            self.pending = _Pending(
                job, self.t, self.executor.submit(self.replanner.replan, job), None
            )
        else:
            self.pending = _Pending(job, self.t, None, self.replanner.replan(job))

    def rejects(self, job: ReplanJob, xy: np.ndarray) -> ReplanFailure | None:
        """Why the path checker rejects ``xy``, a re-plan's path for ``job``, or None.

        The check is :func:`~.replan.find_blocked` on the job's own snapshot (the map the
        path was planned on, the vehicle's surroundings at the request exempt, as for
        planning): a path blocked there would be re-planned again at once, and again -- a
        loop. A path blocked only by what the sensor saw since is adopted and re-planned as
        usual.
        """
        track = TrackPath(xy, self.res)
        cost, known = job.snapshot
        hit = find_blocked(
            track,
            0.0,
            cost,
            self.grid,
            np.isinf(known),
            job.pose[:2],
            self.planning.radius_m + self.res,
        )
        if hit is None:
            return None
        px, py = (float(c) for c in track.point_at(hit[0]))
        return ReplanFailure(
            FailureKind.REJECTED,
            f"the {job.reason} re-plan's path is blocked at ({px:.1f}, {py:.1f}) m on the map "
            "it was planned on",
            (px, py),
        )

    def reject(self, why: ReplanFailure) -> ReplanFailure | None:
        """Count a rejected re-plan (the old path stays); the failure that ends the drive after
        ``max_tries`` of them in a row, else None (the next try is a full re-plan)."""
        self.rejected += 1
        self.event(
            "replan-rejected",
            failure_kind=why.kind.value,
            reason=why.message,
            tries=self.rejected,
            max_tries=self.max_tries,
        )
        if self.rejected < self.max_tries:
            return None
        return ReplanFailure(
            FailureKind.REPLAN_LOOP,
            f"{self.rejected} re-plans in a row returned a path the path checker rejects "
            f"(the last: {why.message}); stopped",
            why.where_xy,
        )

    def ready_at(self, until: float) -> float | None:
        """Simulated time the pending re-plan's path is available, if it is by ``until``."""
        p = self.pending
        assert p is not None
        if self.latency_model == "zero":
            p.result()
            return p.t_req
        if self.latency_model == "fixed":
            due = p.t_req + self.opts.latency_s
            if due > until:
                return None
            p.result()
            return due
        if p.outcome is None and (p.future is None or not p.future.done()):
            # Still running: its latency is at least the wall time so far.
            if p.t_req + (time.perf_counter() - p.wall0) > until:
                return None
        return p.t_req + p.result().elapsed_s

    def finish_replan(self, ready: float) -> ReplanFailure | None:
        """Adopt the pending re-plan's outcome; returns the failure that ends the drive, if any.

        A path that the path checker rejects on the map it was planned on (:meth:`rejects`) is
        not adopted; :meth:`reject` counts it and, after ``ReplanOptions.max_tries`` in a row,
        stops the drive (kind ``replan-loop``).
        """
        p = self.pending
        assert p is not None
        out = p.result()
        self.pending = None
        rejected = None if out.xy is None else self.rejects(p.job, out.xy)
        failure = out.failure if rejected is None else rejected
        self.replans.append(
            ReplanRecord(
                p.t_req,
                out.elapsed_s,
                ready - p.t_req,
                out.method,
                p.job.reason,
                out.status,
                out.replanner,
                out.fallback,
                out.fallback_reason,
                "" if out.fallback_failure is None else out.fallback_failure.kind.value,
                "" if failure is None else failure.kind.value,
            )
        )
        if out.fallback_failure is not None:
            self.event(
                "replan-fallback",
                replanner=out.replanner,
                fallback=out.fallback,
                failure_kind=out.fallback_failure.kind.value,
                reason=out.fallback_reason,
            )
        if rejected is not None:
            return self.reject(rejected)
        if out.xy is None:
            if not out.goal_blocked and self.moving.wait_for_way(self.t, self.pose[:2]):
                # A moving obstacle's cells may close the way for a while: hold and try again.
                self.event(
                    "replan-failed-waiting", reason=out.reason, retry_at=self.moving.retry_at
                )
                return None
            if not out.goal_blocked and self.recover_from_pose(out.reason):
                return None
            return out.failure or ReplanFailure(
                FailureKind.NO_PATH, "no path to the goal on the known map", self.pose[:2]
            )
        self.rejected = 0
        self.moving.waits = 0
        self.adopt(out.xy)
        if self.braking:
            self.braking = False
            self.event("failsafe-resume")
        return None

    def recover_from_pose(self, reason: str) -> bool:
        """After a car-like method found no path from the pose: back up, then re-plan.

        The method's search runs from the vehicle's heading; facing a wall or in a pocket
        narrower than its turns it has no forward way although the goal is still connected to
        the vehicle on the planning map (:func:`~.recovery.goal_connected`). Then the vehicle
        brakes to a stop, backs up straight ``recovery_backup_m`` and re-plans with the same
        method (events ``replan-failed-recovery`` and ``recovery``), at most ``max_recoveries``
        times in a row (:class:`~.recovery.RecoveryBudget`). Returns whether it does so.
        """
        if not getattr(self.replanner, "car_like", False):
            return False
        if self.recover_for is not None:
            return True  # a back-up is already due (this re-plan ran while stopping)
        grid = self.planning.grid_from(self.planning.snapshot(), self.pose[:2])
        if not goal_connected(grid, self.pose[:2], self.scn.goal):
            return False
        if not self.recovery.available():
            self.event("recovery-exhausted", reason=reason, recoveries=self.recovery.used)
            return False
        self.recover_for = reason
        self.event("replan-failed-recovery", reason=reason, x=self.pose[0], y=self.pose[1])
        return True

    def back_up_for_replan(self) -> bool:
        """Once stopped, start the back-up :meth:`recover_from_pose` asked for."""
        if self.recover_for is None or self.v >= 0.3 or self.pending is not None:
            return False
        self.recover_for = None
        self.recovery.take()
        self.recovery_left = self.opts.recovery_backup_m
        self.event("recovery", x=self.pose[0], y=self.pose[1], after="replan-failed")
        self.v = 0.0
        return True

    # ------------------------------------------------------------------ motion
    def control(self) -> tuple[float, float, float, float]:
        """Steering, target speed, deceleration limit and cross-track error for the state now."""
        assert self.track is not None
        o = self.speed_opts
        cmd = self.tracker.command(
            self.pose,
            self.v,
            self.track,
            self.hint,
            self.obstacle_distance() if self.tracker.options.method == "regulated" else math.inf,
        )
        self.hint = cmd.s_near
        target = min(
            self.nominal, self.terrain_speed(), self.curvature_speed(cmd.s_near), cmd.speed_cap_mps
        )
        d_goal = self.track.length - cmd.s_near
        target = min(target, max(math.sqrt(2.0 * o.decel_mps2 * max(d_goal, 0.0)), o.min_speed_mps))
        decel = o.decel_mps2
        if self.in_contact:  # a moving obstacle touches the body: stay still until it has gone
            return cmd.steer_rad, 0.0, self.opts.failsafe_decel_mps2, cmd.cross_track_m
        if self.recovery_left > 0.0:
            return (
                0.0,
                -self.opts.recovery_speed_mps,
                self.opts.failsafe_decel_mps2,
                cmd.cross_track_m,
            )
        if self.recover_for is not None:
            # A failed re-plan from this pose: stop, then back up and re-plan.
            if self.back_up_for_replan():
                o_ = self.opts
                return 0.0, -o_.recovery_speed_mps, o_.failsafe_decel_mps2, cmd.cross_track_m
            return cmd.steer_rad, 0.0, self.opts.failsafe_decel_mps2, cmd.cross_track_m
        cap = self.keep_clear_of_moving(cmd.s_near)
        if cap is not None:
            if (
                cap <= 0.0
                and self.v < 0.3
                and self.pending is None
                and self.moving.should_back_away(self.t, self.pose, self.vehicle)
            ):
                # Standing in the obstacle's way: back out of it (not counted as a recovery).
                self.recovery_left = self.opts.recovery_backup_m
                self.event("moving-obstacle-evade", x=self.pose[0], y=self.pose[1])
                return (
                    0.0,
                    -self.opts.recovery_speed_mps,
                    self.opts.failsafe_decel_mps2,
                    cmd.cross_track_m,
                )
            if cap <= 0.0:
                target, decel = 0.0, self.opts.failsafe_decel_mps2
            else:
                target = min(target, cap)
        if self.emergency():
            # Held for a moving obstacle: wait for it to pass rather than back up.
            if self.v < 0.3 and self.pending is None and cap is None:
                # Stopped and still unable to go on: back up straight, then re-plan (a recovery
                # behaviour, like nav2's BackUp); give up after max_recoveries.
                if not self.recovery.available():
                    self.stuck = ReplanFailure(
                        FailureKind.STUCK,
                        f"stuck at ({self.pose[0]:.1f}, {self.pose[1]:.1f}) m: no drivable way on "
                        f"after {self.recovery.used} recoveries",
                        self.pose[:2],
                    )
                else:
                    self.recovery.take()
                    self.recovery_left = self.opts.recovery_backup_m
                    self.event("recovery", x=self.pose[0], y=self.pose[1])
                    self.v = 0.0
                    return (
                        0.0,
                        -self.opts.recovery_speed_mps,
                        self.opts.failsafe_decel_mps2,
                        cmd.cross_track_m,
                    )
            if not self.stopping:
                self.stopping = True
                self.event("emergency-stop", speed_mps=self.v)
                if self.pending is None:
                    self.request("emergency", cmd.s_near)
            return cmd.steer_rad, 0.0, self.opts.failsafe_decel_mps2, cmd.cross_track_m
        self.stopping = False
        if self.blocked is not None:
            # Failsafe (report 8.3): stop the body before the blocked part unless a path is ready.
            d_b = self.blocked[0] - cmd.s_near - self.front_m - self.opts.failsafe_margin_m
            a = self.opts.failsafe_decel_mps2
            stop = self.v * self.v / (2.0 * a) + self.v * self.opts.dt_s
            if d_b <= stop:
                if not self.braking:
                    self.braking = True
                    self.event("failsafe-brake", distance_m=max(d_b, 0.0), speed_mps=self.v)
                target, decel = 0.0, a
            else:
                target = min(target, math.sqrt(2.0 * a * d_b))
        return cmd.steer_rad, target, decel, cmd.cross_track_m

    def integrate(self, duration: float, steer: float, target: float, decel: float) -> None:
        if duration <= 0.0:
            return
        o = self.speed_opts
        if target < 0.0:
            # Recovery: reverse straight at constant low speed while the known map allows it.
            dist = min(-target * duration, self.recovery_left)
            pose = bicycle_step(self.pose, 0.0, -dist, self.vehicle.wheelbase_m)
            if self._known_grid is None:
                self._known_grid = self.grid.with_cost(self.planning.known)
            if dist <= 0.0 or body_overlaps_lethal(self._known_grid, self.vehicle, pose):
                self.recovery_left = 0.0
            else:
                self.pose = pose
                self.distance += dist
                self.recovery_left -= dist
                self.v = -target if self.recovery_left > 1e-9 else 0.0
                self.v = -self.v
            if self.recovery_left <= 1e-9:
                self.recovery_left = 0.0
                self.v = 0.0
                self._dirty = True
                if self.pending is None:
                    assert self.track is not None
                    self.request("recovery", self.track.nearest(*self.pose[:2])[0])
            return
        dv = target - self.v
        v1 = self.v + max(-decel * duration, min(o.accel_mps2 * duration, dv))
        dist = 0.5 * (self.v + v1) * duration
        if dist > 0.0:
            self.pose = bicycle_step(self.pose, steer, dist, self.vehicle.wheelbase_m)
            self.distance += dist
            self.recovery.drove_forward(dist)
        self.v = max(0.0, v1)

    # ------------------------------------------------------------------ the loop
    def sense_and_scan(self, s_near: float) -> None:
        w = self.world
        if self.roulette.active and self.track is not None:
            ob = self.roulette.spin(
                self.grid, self.track.xy, self.track.s, s_near, self.pose[:2], self.body_r
            )
            if ob is not None:
                w.add_obstacle(ob)
                self.event("roulette", center=list(ob.center), size_m=ob.size)
        ix, iy = self.sensor.visible_cells(self.pose)
        self.moving.observe(self.t, w.moving_detections(ix, iy))
        cells, costs = w.sense(ix, iy)
        if len(cells):
            self.changes.append((self.t, cells, costs))
            self._known_grid = None
            pc, pk = self.planning.apply(cells, costs)
            if len(pc):
                if self.replanner_name == "incremental":
                    self.updates.append((pc, pk))
                self._dirty = True
        if self._dirty or self.blocked is not None:
            assert self.track is not None
            self.blocked = find_blocked(
                self.track,
                s_near,
                self.planning.cost,
                self.grid,
                w.known_lethal,
                self.pose[:2],
                self.planning.radius_m + self.res,
            )
            self._dirty = False

    def run(self, progress: Callable[[float], None] | None = None) -> DriveLog:
        o = self.opts
        every = max(1, round(1.0 / o.dt_s))  # progress reports once per simulated second
        start_job = ReplanJob(
            "initial",
            self.pose,
            TrackPath([self.pose[:2]], self.res),
            0.0,
            None,
            self.planning.snapshot(),
        )
        first = self.replanner.initial(start_job)
        self.event(
            "initial-plan",
            method=first.method,
            replanner=first.replanner,
            status=first.status,
            elapsed_s=first.elapsed_s,
        )
        if first.xy is None:
            msg = f"no initial path: {first.reason}"
            return self.finish(
                "unreachable", msg if first.failure is None else first.failure.with_message(msg)
            )
        self.adopt(first.xy)
        self.world.move_to(0.0)
        goal = self.scn.goal
        gix, giy = self.grid.world_to_cell(*goal)
        n_steps = math.ceil(o.max_time_s / o.dt_s - 1e-9)
        if o.threaded:
            self.executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="terrapath-replan")
        try:
            for k in range(n_steps + 1):
                self.t = k * o.dt_s
                if progress is not None and k % every == 0:
                    progress(self.t)
                assert self.track is not None
                s_near, cte = self.track.nearest(self.pose[0], self.pose[1], self.hint)
                self.sense_and_scan(s_near)
                if np.isinf(self.planning.known[giy, gix]):
                    return self.finish(
                        "unreachable",
                        ReplanFailure(
                            FailureKind.GOAL_BLOCKED,
                            f"goal ({goal[0]:g}, {goal[1]:g}) m is covered by an obstacle "
                            f"(seen at t = {self.t:.1f} s)",
                            (float(goal[0]), float(goal[1])),
                        ),
                    )
                if self.pending is None and self.recover_for is None:
                    if len(self.replans) >= o.max_replans:
                        return self.finish(
                            "unreachable",
                            ReplanFailure(
                                FailureKind.REPLAN_LIMIT,
                                f"gave up after {o.max_replans} re-plans",
                                self.pose[:2],
                            ),
                        )
                    if self.blocked is not None and self.t >= self.moving.retry_at:
                        self.request("blocked", s_near)
                    elif cte > o.off_course_threshold_m:
                        self.event("off-course", cross_track_m=cte)
                        self.request("off-course", s_near)
                if k == n_steps:
                    self.record(0.0, cte)
                    return self.finish(
                        "timeout", f"goal not reached within max_time_s = {o.max_time_s:g} s"
                    )
                remaining = o.dt_s
                v_start = self.v
                steer, target, decel, cte = self.control()
                if self.stuck is not None:
                    self.record(0.0, cte)
                    return self.finish("unreachable", self.stuck)
                self.record(steer, cte)
                if self.pending is not None:
                    ready = self.ready_at(self.t + remaining)
                    if ready is not None:
                        first_part = min(max(ready - self.t, 0.0), remaining)
                        self.integrate(first_part, steer, target, decel)
                        remaining -= first_part
                        self.t += first_part
                        why = self.finish_replan(max(ready, self.t))
                        if why is not None:
                            return self.finish("unreachable", why)
                        self.blocked = find_blocked(
                            self.track,
                            self.track.nearest(*self.pose[:2])[0],
                            self.planning.cost,
                            self.grid,
                            self.world.known_lethal,
                            self.pose[:2],
                            self.planning.radius_m + self.res,
                        )
                        steer, target, decel, _ = self.control()
                self.integrate(remaining, steer, target, decel)
                self.t = (k + 1) * o.dt_s
                self.world.move_to(self.t)
                contact = self.collides()
                if contact and self.hit_by_other(v_start):
                    # A moving obstacle walked into the standing vehicle: counted apart, and the
                    # drive goes on (the vehicle holds still until the contact ends).
                    if not self.in_contact:
                        self.collisions_by_others += 1
                        self.event("hit-by-moving-obstacle", x=self.pose[0], y=self.pose[1])
                    self.in_contact = True
                elif contact:
                    self.collisions += 1
                    self.record(0.0, self.track.nearest(*self.pose[:2], self.hint)[1])
                    return self.finish(
                        "collision",
                        f"the body met an obstacle at ({self.pose[0]:.2f}, "
                        f"{self.pose[1]:.2f}) m, t = {self.t:.1f} s",
                    )
                elif self.in_contact:
                    self.in_contact = False
                    self.event("contact-cleared")
                if math.hypot(self.pose[0] - goal[0], self.pose[1] - goal[1]) <= o.goal_tolerance_m:
                    self.record(0.0, self.track.nearest(*self.pose[:2], self.hint)[1])
                    return self.finish("reached", "")
            raise AssertionError("unreachable loop end")  # pragma: no cover
        finally:
            if self.executor is not None:
                self.executor.shutdown(wait=True, cancel_futures=True)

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
            replans=self.replans,
            events=self.events,
            paths=self.paths,
            map_changes=self.changes,
            true_grid=self.world.true_grid(),
            scenario=getattr(self.scn, "name", ""),
            replanner=self.replanner_name,
            seed=self.seed,
            options=json_ready(self.options_record),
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


def _method_and_replanner(
    scenario: Scenario,
    method: Any,
    replanner: str | None,
    section_replanner: str | None,
    replan: ReplanOptions,
) -> tuple[ReplanOptions, str, str]:
    """The drive's planning method (into ``replan.method``), its checked re-planner, and a note.

    ``method`` wins over ``replan.method``, which wins over the scenario's ``planner.method``;
    the re-planner is the caller's, else the scenario's ``drive.replanner``, else the method's
    default (:func:`~terrapath.drive.options.default_replanner`). The scenario's
    ``drive.replanner`` is a default for the scenario's own method: when the caller chose
    another method that it cannot drive, the method's default re-planner drives instead, and
    the note (logged as a ``replanner-default`` event) says so.
    """
    if method is not None:
        get_method(method, "method")
        replan = dataclasses.replace(replan, method=method)
    name = replan.method or scenario.planner.method
    get_method(name, "replan.method" if replan.method else "planner.method")
    inc = replan.incremental_method
    if replanner is not None:
        return replan, check_replanner(name, replanner, inc, "replanner"), ""
    if section_replanner is None:
        return replan, default_replanner(name), ""
    own = name == scenario.planner.method
    if own or section_replanner in get_method(name).replanners or inc is not None:
        return replan, check_replanner(name, section_replanner, inc, "drive.replanner"), ""
    chosen = default_replanner(name)
    note = (
        f"the scenario's drive.replanner {section_replanner!r} cannot drive method {name!r}; "
        f"using its default re-planner {chosen!r}"
    )
    return replan, chosen, note


def _warm_kernels(sim: _Drive) -> None:
    """Compile every kernel the drive will call before its simulated clock starts.

    The drive's method (with its planner options), re-planner and incremental planner, and the
    methods its re-planner may fall back to (a ``fallback_methods`` attribute, if it has one),
    so that no re-plan's measured latency includes numba compilation (:mod:`.warmup`; once per
    process).
    """
    from .warmup import warm_for_drive

    rp = sim.replanner
    warm_for_drive(
        str(getattr(rp, "method", sim.scn.planner.method)),
        sim.replanner_name,
        incremental=getattr(rp, "inc_method", None),
        fallback_methods=tuple(getattr(rp, "fallback_methods", ())),
        options=getattr(rp, "plan_options", None),
    )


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
    section = validate_drive_section(getattr(scenario, "drive", None), "drive")
    if replanner is not None and (not isinstance(replanner, str) or replanner not in REPLANNERS):
        raise InvalidParameter(
            f"replanner: must be one of {', '.join(REPLANNERS)}, got {replanner!r}"
        )
    seed_v = seed if seed is not None else (section["seed"] if section["seed"] is not None else 0)
    seed_v = check_int_range("seed", seed_v, 0)
    groups = {}
    for key, user in (
        ("sensor", sensor),
        ("roulette", roulette),
        ("tracker", tracker),
        ("speed", speed),
        ("replan", replan),
    ):
        groups[key] = _merge(OPTION_GROUPS[key], section[key], user, key)
    groups["replan"], name, note = _method_and_replanner(
        scenario, method, replanner, section["replanner"], groups["replan"]
    )
    base_opts = _merge(DriveOptions, section["options"], options, "options")
    if drive_options:
        base_opts = _merge(DriveOptions, base_opts, drive_options, "drive")
    sim = _Drive(
        scenario,
        name,
        seed_v,
        base_opts,
        groups["sensor"],
        groups["roulette"],
        groups["tracker"],
        groups["speed"],
        groups["replan"],
    )
    if note:
        sim.event("replanner-default", reason=note)
    _warm_kernels(sim)
    return sim.run(progress)
