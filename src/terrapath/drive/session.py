"""The on-line driving loop a real vehicle calls: :class:`DriveSession`.

A session holds what the vehicle knows and decides: the known map and the planning map (the
known map inflated by the safety radius), the path it follows, the re-planner and its worker
thread, the path checker, the failsafe and the collision monitor on the known map, the moving
obstacle monitor, the pose recovery and the tracker with its speed limits. Each call of
:meth:`DriveSession.update` takes the vehicle's pose and what its sensors saw, and returns the
path to follow and a steering/speed command (:class:`SessionStep`).

:func:`terrapath.drive` is a simulator around this same class: it owns the true world, the
simulated sensor, the bicycle model and the collision check against the true map, and calls the
session's stages each time step (:mod:`.simulator`), so the simulated and the real loop share
every line of re-planning, safety and tracking code.

Detections are given in the grid's terms: ``(cells, costs)`` arrays -- cells ``(K, 2)`` as
``(ix, iy)`` grid indices and their new cost per metre (``inf``: lethal; a finite cost clears a
cell) --, or obstacle shapes (:class:`terrapath.maps.obstacles.Obstacle`, world metres), which
make the cells they cover lethal. Moving obstacles are reported apart, as
:class:`~terrapath.drive.sensor.Detection` discs in world metres.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config import check_int_range
from ..errors import InvalidParameter
from ..maps.grid import GridMap
from ..search.registry import get_method
from .failure import FailureKind, ReplanFailure
from .log import ReplanRecord
from .options import (
    OPTION_GROUPS,
    REPLANNERS,
    DriveOptions,
    ReplanOptions,
    RouletteOptions,
    SensorOptions,
    SpeedOptions,
    TrackerOptions,
    validate_drive_section,
)
from .recorder import Recorder
from .recovery import RecoveryBudget
from .replan import PlanningMap, ReplanJob, find_blocked, make_replanner
from .safety import SafetyMonitor
from .scheduler import ReplanScheduler
from .speed import SpeedLimiter
from .tracker import Tracker, TrackPath

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

    from ..motion.vehicle import Vehicle
    from ..path.path import Path
    from ..scenarios.loader import Scenario
    from .sensor import Detection

__all__ = ["STATUSES", "Command", "DriveSession", "SessionStep"]

#: Values of :attr:`SessionStep.status`.
STATUSES = ("driving", "reached", "unreachable")


@dataclasses.dataclass(frozen=True)
class Command:
    """What the vehicle should do until the next update.

    Attributes
    ----------
    steer_rad : float
        Front-wheel steering angle, rad (positive: left).
    speed_mps : float
        Target speed, m/s; negative: back up straight at ``-speed_mps`` (a recovery), for at
        most ``reverse_m`` metres.
    decel_mps2 : float
        Largest deceleration to use on the way to ``speed_mps``, m/s^2.
    cross_track_m : float
        Distance from the path, metres.
    reverse_m : float
        Metres left to back up (0 when driving forward).
    reset_speed : bool
        The session takes the (nearly) standing vehicle as stopped before it backs up.
    """

    steer_rad: float
    speed_mps: float
    decel_mps2: float
    cross_track_m: float = 0.0
    reverse_m: float = 0.0
    reset_speed: bool = False

    @property
    def brake(self) -> bool:
        """Whether the command is a stop (target speed 0)."""
        return self.speed_mps == 0.0


@dataclasses.dataclass(frozen=True)
class SessionStep:
    """The answer of :meth:`DriveSession.update`.

    Attributes
    ----------
    time_s : float
        The update's time, seconds.
    status : {"driving", "reached", "unreachable"}
    command : Command
        Steering and speed (a stop once the status is not ``driving``).
    path : Path or None
        The path followed now (None before a first path).
    replans : tuple of ReplanRecord
        The re-plans that finished in this update (adopted, rejected or failed).
    failure : ReplanFailure or None
        Why the session gave up (status ``unreachable``).
    """

    time_s: float
    status: str
    command: Command
    path: Path | None
    replans: tuple[ReplanRecord, ...] = ()
    failure: ReplanFailure | None = None


def merge_group(cls: type, section_value: Any, user: Any, context: str) -> Any:
    """Options from the scenario's section overridden by the caller's (instance wins wholesale)."""
    from .options import build_group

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


def method_and_replanner(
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
    from .options import check_replanner, default_replanner

    if method is not None:
        get_method(method, "method")
        replan = dataclasses.replace(replan, method=method)
    name = replan.method or scenario.planner.method
    get_method(name, "replan.method" if replan.method else "planner.method")
    inc = replan.incremental_method
    # D* Lite and incremental Field D* ignore the pitch and roll limits, so on a map with an
    # elevation layer `incremental` can drive a method only through a repaired heuristic.
    blind = "elevation" in scenario.grid.layers and (
        inc is not None or get_method(name).incremental is not None
    )
    if replanner is not None:
        chosen = check_replanner(name, replanner, inc, "replanner")
        if blind and chosen == "incremental":
            raise InvalidParameter(
                f"replanner: 'incremental' cannot drive method {name!r} on a map with an "
                "elevation layer (its incremental planner, D* Lite / incremental Field D*, "
                "ignores the pitch and roll limits); expected 'full' or 'local'"
            )
        return replan, chosen, ""
    if section_replanner is None:
        chosen = default_replanner(name)
        if blind and chosen == "incremental":
            return (
                replan,
                "full",
                (
                    f"method {name!r} on a map with an elevation layer: its incremental planner "
                    "ignores the pitch and roll limits, so the default re-planner is 'full'"
                ),
            )
        return replan, chosen, ""
    own = name == scenario.planner.method
    if not (blind and section_replanner == "incremental") and (
        own or section_replanner in get_method(name).replanners or inc is not None
    ):
        return replan, check_replanner(name, section_replanner, inc, "drive.replanner"), ""
    chosen = "full" if blind else default_replanner(name)
    note = (
        f"the scenario's drive.replanner {section_replanner!r} cannot drive method {name!r}"
        f"{' on a map with an elevation layer' if blind else ''}; "
        f"using the re-planner {chosen!r}"
    )
    return replan, chosen, note


@dataclasses.dataclass(frozen=True)
class DriveSetup:
    """A drive's checked configuration (shared by :func:`terrapath.drive` and
    :class:`DriveSession`): the scenario, the re-planner, the seed, the option groups and the
    note on a re-planner default (empty if none)."""

    scenario: Scenario
    replanner: str
    seed: int
    options: DriveOptions
    sensor: SensorOptions
    roulette: RouletteOptions
    tracker: TrackerOptions
    speed: SpeedOptions
    replan: ReplanOptions
    note: str = ""


def _scenario_of(
    source: Any,
    goal: Any,
    vehicle: Vehicle | None,
    start_pose: Sequence[float] | None,
    method: str | None,
) -> Scenario:
    """The scenario of a session: a loaded one, a name / path, or one made around a GridMap."""
    if isinstance(source, GridMap):
        from ..maps.obstacles import FieldOptions
        from ..motion.vehicle import Vehicle as _Vehicle
        from ..scenarios.loader import PlannerConfig
        from ..scenarios.loader import Scenario as _Scenario

        if goal is None:
            raise InvalidParameter("goal: a session on a GridMap needs a goal (x, y) in metres")
        gx, gy = _xy("goal", goal)
        x0, y0, yaw0 = _pose("start_pose", start_pose) if start_pose is not None else (gx, gy, 0.0)
        cost = np.asarray(source.cost)
        return _Scenario(
            name="",
            source="",
            grid=source,
            start=(x0, y0),
            goal=(gx, gy),
            heading=yaw0,
            goal_heading=None,
            vehicle=vehicle if vehicle is not None else _Vehicle(),
            planner=PlannerConfig(method or "astar"),
            obstacles=(),
            field=FieldOptions(),
            terrain=np.where(np.isinf(cost), 1.0, cost),
            field_cost=np.zeros(cost.shape),
        )
    if isinstance(source, (str, os.PathLike)):  # a name, or any object with __fspath__
        from ..scenarios import load_scenario

        source = load_scenario(source)
    if not hasattr(source, "grid") or not hasattr(source, "vehicle"):
        raise InvalidParameter(
            "scenario: must be a Scenario, a built-in name, a path or a GridMap, got "
            f"{type(source).__name__}"
        )
    changes: dict[str, Any] = {}
    if goal is not None:
        changes["goal"] = _xy("goal", goal)
    if vehicle is not None:
        changes["vehicle"] = vehicle
    if start_pose is not None:
        x0, y0, yaw0 = _pose("start_pose", start_pose)
        changes.update(start=(x0, y0), heading=yaw0)
    return dataclasses.replace(source, **changes) if changes else source


def _xy(name: str, value: Any) -> tuple[float, float]:
    try:
        x, y = (float(c) for c in value)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{name}: must be (x, y) in metres, got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InvalidParameter(f"{name}: must be finite (x, y) in metres, got {value!r}")
    return x, y


def _pose(name: str, value: Any) -> tuple[float, float, float]:
    try:
        x, y, yaw = (float(c) for c in value)
    except (TypeError, ValueError):
        raise InvalidParameter(
            f"{name}: must be (x, y, yaw) in metres and radians, got {value!r}"
        ) from None
    if not all(math.isfinite(c) for c in (x, y, yaw)):
        raise InvalidParameter(f"{name}: must be finite (x, y, yaw), got {value!r}")
    return x, y, yaw


def resolve_setup(
    scenario: Scenario,
    replanner: str | None,
    seed: int | None,
    method: str | None,
    groups_in: Mapping[str, Any],
    options: Any,
    drive_options: Mapping[str, Any],
) -> DriveSetup:
    """Check a drive's arguments against the scenario's ``drive:`` section (see
    :func:`terrapath.drive` for their meaning) and merge them into a :class:`DriveSetup`."""
    # What neither the section nor the caller gives scales with the vehicle (one place:
    # drive.options.vehicle_defaults; the quad bike's are the dataclasses' defaults).
    section = validate_drive_section(
        getattr(scenario, "drive", None),
        "drive",
        vehicle=scenario.vehicle,
        resolution_m=scenario.grid.resolution,
    )
    if replanner is not None and (not isinstance(replanner, str) or replanner not in REPLANNERS):
        raise InvalidParameter(
            f"replanner: must be one of {', '.join(REPLANNERS)}, got {replanner!r}"
        )
    seed_v = seed if seed is not None else (section["seed"] if section["seed"] is not None else 0)
    seed_v = check_int_range("seed", seed_v, 0)
    groups = {}
    groups_in = dict(groups_in)
    from ..motion.speed import SpeedModel

    if isinstance(groups_in.get("speed"), SpeedModel):  # the planner's model drives too
        groups_in["speed"] = SpeedOptions.from_model(groups_in["speed"])
    for key in ("sensor", "roulette", "tracker", "speed", "replan"):
        groups[key] = merge_group(OPTION_GROUPS[key], section[key], groups_in.get(key), key)
    # the record shows the acceleration limits in force (the vehicle's unless overridden)
    groups["speed"] = groups["speed"].resolved(scenario.vehicle)
    groups["replan"], name, note = method_and_replanner(
        scenario, method, replanner, section["replanner"], groups["replan"]
    )
    base_opts = merge_group(DriveOptions, section["options"], options, "options")
    if drive_options:
        base_opts = merge_group(DriveOptions, base_opts, drive_options, "drive")
    return DriveSetup(scenario, name, seed_v, base_opts, note=note, **groups)


class DriveSession:
    """The on-line loop of one vehicle: known map, re-planning, safety and tracking.

    Feed it the vehicle's pose and what the sensors saw, as often as the control loop runs;
    each :meth:`update` returns the path to follow and a steering/speed command. Re-planning
    runs in a worker thread (``threaded=True``, the default) or inline, with the re-planners,
    fallbacks, path checker, failsafe, recovery and moving-obstacle monitor of
    :func:`terrapath.drive` (which simulates a vehicle around this same class). Every numba
    kernel the session may call is compiled at construction (:mod:`.warmup`).

    Parameters
    ----------
    scenario_or_grid : Scenario, str, path or GridMap
        A loaded scenario, a built-in name / YAML path, or a map (then ``goal`` is needed).
        The map is the known map at the start; a scenario's hidden obstacles are ignored (the
        sensors find them).
    goal : (float, float), optional
        Goal, world metres (default: the scenario's).
    method : str, optional
        Planning method (default: ``replan.method``, else the scenario's ``planner.method``,
        ``"astar"`` on a bare map).
    replanner : {"incremental", "local", "full"}, optional
        Default: the scenario's ``drive.replanner``, else the method's default re-planner.
    vehicle : Vehicle, optional
        Default: the scenario's, or ``Vehicle()`` on a bare map.
    start_pose : (x, y, yaw), optional
        Where the first plan starts (metres, rad). Given, the first path is planned at once;
        else at the first :meth:`update`, from the pose given there.
    sensor, roulette, tracker, speed, replan, options, **drive_options
        The option groups of :func:`terrapath.drive` (``roulette`` and the sensor's geometry
        only matter to the simulator).

    Examples
    --------
    >>> import numpy as np
    >>> from terrapath import GridMap
    >>> from terrapath.drive.session import DriveSession
    >>> s = DriveSession(GridMap(np.ones((20, 40))), goal=(35.0, 10.0), threaded=False)
    >>> step = s.update((5.0, 10.0, 0.0), speed_mps=0.0, time_s=0.0)
    >>> step.status, step.path is not None, bool(step.command.speed_mps > 0)
    ('driving', True, True)
    >>> s.close()
    """

    def __init__(
        self,
        scenario_or_grid: Any,
        goal: Sequence[float] | None = None,
        *,
        method: str | None = None,
        replanner: str | None = None,
        vehicle: Vehicle | None = None,
        start_pose: Sequence[float] | None = None,
        sensor: SensorOptions | Mapping[str, Any] | None = None,
        roulette: RouletteOptions | Mapping[str, Any] | None = None,
        tracker: TrackerOptions | Mapping[str, Any] | None = None,
        speed: SpeedOptions | Mapping[str, Any] | None = None,
        replan: ReplanOptions | Mapping[str, Any] | None = None,
        options: DriveOptions | Mapping[str, Any] | None = None,
        **drive_options: Any,
    ) -> None:
        scenario = _scenario_of(scenario_or_grid, goal, vehicle, start_pose, method)
        groups = {
            "sensor": sensor,
            "roulette": roulette,
            "tracker": tracker,
            "speed": speed,
            "replan": replan,
        }
        setup = resolve_setup(scenario, replanner, None, method, groups, options, drive_options)
        self._build(setup)
        self._wall0 = time.perf_counter()
        if start_pose is not None:
            self._start(self.pose, 0.0)

    @classmethod
    def from_setup(cls, setup: DriveSetup) -> DriveSession:
        """A session of a checked :class:`DriveSetup` (what :func:`terrapath.drive` uses)."""
        self = cls.__new__(cls)
        self._build(setup)
        self._wall0 = time.perf_counter()
        return self

    def _build(self, setup: DriveSetup) -> None:
        scenario, opts, speed, replan = setup.scenario, setup.options, setup.speed, setup.replan
        self.scn = scenario
        self.setup = setup
        self.opts = opts
        self.speed_opts = speed
        self.replanner_name = setup.replanner
        self.vehicle = scenario.vehicle
        self.grid: GridMap = scenario.grid
        self.res = self.grid.resolution
        self.nominal = speed.nominal_mps or self.vehicle.speed_mps
        self.latency_model = opts.effective_latency_model
        method = replan.method or scenario.planner.method
        radius = replan.safety_margin_m + (
            replan.inflate_m
            if replan.inflate_m is not None
            else 0.0
            if get_method(method).checks_body
            else self.vehicle.inscribed_radius_m
        )
        self.planning = PlanningMap(self.grid, self.grid.cost, radius, scenario.goal)
        self.tracker = Tracker(self.vehicle, setup.tracker, self.nominal)
        self.replanner = make_replanner(setup.replanner, scenario, self.planning, replan)
        assert self.vehicle.rear_overhang_m is not None
        self.front_m = self.vehicle.length_m - self.vehicle.rear_overhang_m
        self.body_r = self.vehicle.circumscribed_radius_m
        # Conservative footprint tables (numba) for the collision monitor's many checks.
        from .simulator import _footprints, _MovingObstacleMonitor

        self.footprints = _footprints(self.vehicle, self.res)
        self.terrain = np.asarray(scenario.terrain)
        groups: tuple[DataclassInstance, ...] = (
            setup.sensor,
            setup.roulette,
            setup.tracker,
            speed,
            replan,
        )
        self.recorder = Recorder(
            {
                "drive": dataclasses.asdict(opts),
                **{k: dataclasses.asdict(v) for k, v in zip(OPTION_GROUPS, groups, strict=True)},
            }
        )
        self.speed = SpeedLimiter(
            self.grid,
            self.terrain,
            self.vehicle,
            speed,
            self.nominal,
            self.tracker.options.proximity_m,
        )
        self.safety = SafetyMonitor(
            opts,
            self.grid,
            self.vehicle,
            self.tracker,
            self.footprints,
            self.event,
            slow_mps=self.speed.floor_mps,
        )
        self.scheduler = ReplanScheduler(
            self.replanner,
            opts,
            self.latency_model,
            replan.max_tries,
            self.planning,
            self.grid,
            self.event,
        )
        # state: the vehicle as last reported, and what the session decided
        self.pose = (float(scenario.start[0]), float(scenario.start[1]), float(scenario.heading))
        self.v = 0.0
        self.t = 0.0
        self.hint: float | None = None
        self.track: TrackPath | None = None
        self.blocked: tuple[float, float | None] | None = None
        self.in_contact = False  # a moving obstacle touches the standing vehicle
        self.moving = _MovingObstacleMonitor(
            opts,
            self.speed.decel_mps2,
            self.nominal,
            self.front_m,
            self.vehicle.width_m / 2.0,
            self.res,
        )
        self._dirty = True
        self.status = "driving"
        self.failure: ReplanFailure | None = None
        self._path_obj: Path | None = None
        self._last: tuple[float, tuple[float, float, float]] | None = None
        if setup.note:
            self.event("replanner-default", reason=setup.note)
        self._warm_kernels()

    # ------------------------------------------------------------------ the public loop
    # What the collaborators hold, under the names the simulator and callers use.
    @property
    def replans(self) -> list[ReplanRecord]:
        """The finished re-plans (:class:`~.log.ReplanRecord`), in order."""
        return self.recorder.replans

    @property
    def events(self) -> list[dict[str, Any]]:
        """The session's events (JSON-ready dicts with ``time`` and ``kind``)."""
        return self.recorder.events

    @property
    def paths(self) -> list[tuple[float, np.ndarray]]:
        """The paths followed, with the time each was adopted."""
        return self.recorder.paths

    @property
    def changes(self) -> list[tuple[float, np.ndarray, np.ndarray]]:
        """The known-map changes: time, cells ``(ix, iy)`` and their new costs."""
        return self.recorder.changes

    @property
    def options_record(self) -> dict[str, Any]:
        """The drive's option groups as plain dicts."""
        return self.recorder.options_record

    @property
    def pending(self) -> Any:
        """The re-plan in flight, or None."""
        return self.scheduler.pending

    @property
    def recovery(self) -> RecoveryBudget:
        """The recovery budget (:class:`~.recovery.RecoveryBudget`)."""
        return self.safety.recovery

    @property
    def recovery_left(self) -> float:
        """Metres left to back up (0 when driving forward)."""
        return self.safety.recovery_left

    @recovery_left.setter
    def recovery_left(self, value: float) -> None:
        self.safety.recovery_left = value

    @property
    def stuck(self) -> ReplanFailure | None:
        """The failure of a vehicle that cannot back up any more, or None."""
        return self.safety.stuck

    @property
    def path(self) -> Path | None:
        """The path followed now (a :class:`terrapath.Path`), or None before the first plan."""
        if self.track is None:
            return None
        if self._path_obj is None:
            from ..path.path import Path as _Path

            self._path_obj = _Path.from_xy(self.track.xy)
        return self._path_obj

    def update(
        self,
        pose: Sequence[float],
        *,
        speed_mps: float | None = None,
        detections: Any = None,
        moving: Sequence[Detection] = (),
        time_s: float | None = None,
        contact: bool = False,
    ) -> SessionStep:
        """One control cycle: take in the pose and the detections, return path and command.

        Parameters
        ----------
        pose : (x, y, yaw)
            The rear axle's pose, world metres and rad.
        speed_mps : float, optional
            Measured speed (negative when backing up); default: from the last pose and time.
        detections : (cells, costs) or sequence of Obstacle, optional
            What the sensors saw since the last update: ``cells`` ``(K, 2)`` grid indices
            ``(ix, iy)`` with their new cost per metre (``inf`` lethal, a finite cost clears
            a cell), or obstacle shapes in world metres (their cells become lethal).
        moving : sequence of Detection, optional
            The moving obstacles seen now (discs, world metres), for the moving-obstacle
            monitor.
        time_s : float, optional
            The time of the pose, seconds; default: wall time since the session was made.
        contact : bool, default False
            A moving obstacle touches the body (the vehicle then holds still).

        Returns
        -------
        SessionStep
            Status, command, the current path and the re-plans that finished now.

        Raises
        ------
        InvalidParameter
            A malformed pose, time or detection (the message names the field).
        """
        x, y, yaw = _pose("pose", pose)
        t = time.perf_counter() - self._wall0 if time_s is None else float(time_s)
        if not math.isfinite(t):
            raise InvalidParameter(f"time_s: must be a finite number of seconds, got {time_s!r}")
        if speed_mps is None:
            if self._last is None or t <= self._last[0]:
                v = 0.0
            else:
                v = math.dist(self._last[1][:2], (x, y)) / (t - self._last[0])
        else:
            v = float(speed_mps)
        cells, costs = self._detected_cells(detections)
        n_rec = len(self.replans)
        if self.status != "driving":
            return self._step(t, Command(0.0, 0.0, self.opts.failsafe_decel_mps2), n_rec)
        self._odometry((x, y, yaw))
        self._last = (t, (x, y, yaw))
        self._set(t, (x, y, yaw), v)
        self.in_contact = bool(contact)
        if self.track is None and not self._start(self.pose, t):
            return self._step(t, Command(0.0, 0.0, self.opts.failsafe_decel_mps2), n_rec)
        if self.at_goal(self.pose):
            self.status = "reached"
            self.event("reached")
            return self._step(t, Command(0.0, 0.0, self.opts.failsafe_decel_mps2), n_rec)
        s_near, cte = self.locate(self.pose)
        self.sense(list(moving), cells, costs, s_near)
        why = self.check(s_near, cte)
        cmd = None if why is not None else self.command()
        if why is None and self.stuck is not None:
            why = self.stuck
        if why is None and self.pending is not None:
            ready = self.ready_at(t)
            if ready is not None:
                why = self.adopt_ready(max(ready, t))
                if why is None:
                    cmd = self.command()
        if why is not None:
            self.give_up(why)
            cmd = Command(0.0, 0.0, self.opts.failsafe_decel_mps2)
        assert cmd is not None
        return self._step(t, cmd, n_rec)

    def close(self) -> None:
        """Stop the re-planning worker thread (waits for a re-plan in flight)."""
        self.scheduler.close()

    def __enter__(self) -> DriveSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _step(self, t: float, cmd: Command, n_rec: int) -> SessionStep:
        return SessionStep(
            t, self.status, cmd, self.path, tuple(self.replans[n_rec:]), self.failure
        )

    def give_up(self, why: ReplanFailure) -> None:
        """End the session: status ``unreachable`` with the typed failure."""
        self.status = "unreachable"
        self.failure = why

    def _detected_cells(self, detections: Any) -> tuple[np.ndarray, np.ndarray]:
        """The known-map changes in ``detections`` (only cells whose cost changes)."""
        g = self.grid
        if detections is None:
            return np.zeros((0, 2), np.int64), np.zeros(0)
        if (
            isinstance(detections, tuple)
            and len(detections) == 2
            and not hasattr(detections[0], "rasterize")
        ):
            cells = np.asarray(detections[0], dtype=np.int64).reshape(-1, 2)
            costs = np.asarray(detections[1], dtype=np.float64).reshape(-1)
            if len(costs) != len(cells):
                raise InvalidParameter(
                    f"detections: {len(cells)} cells but {len(costs)} costs; expected one "
                    "cost per (ix, iy) cell"
                )
            if len(cells) and (
                cells.min() < 0 or cells[:, 0].max() >= g.nx or cells[:, 1].max() >= g.ny
            ):
                raise InvalidParameter(
                    f"detections: cells must lie on the {g.nx} x {g.ny} grid, got indices "
                    f"from {cells.min()} to {cells.max()}"
                )
            if np.isnan(costs).any() or (costs <= 0).any():
                raise InvalidParameter("detections: costs must be > 0 per metre (inf: lethal)")
        else:
            obs = [detections] if hasattr(detections, "rasterize") else list(detections)
            mask = np.zeros(g.shape, dtype=bool)
            for ob in obs:
                if not hasattr(ob, "rasterize"):
                    raise InvalidParameter(
                        "detections: must be (cells, costs) arrays or Obstacle shapes, got "
                        f"{type(ob).__name__}"
                    )
                mask |= ob.rasterize(g)
            iy, ix = np.nonzero(mask)
            cells = np.stack([ix, iy], axis=-1).astype(np.int64)
            costs = np.full(len(cells), np.inf)
        old = self.planning.known[cells[:, 1], cells[:, 0]]
        changed = ~((costs == old) | (np.isinf(costs) & np.isinf(old)))
        return cells[changed], costs[changed]

    def _odometry(self, pose: tuple[float, float, float]) -> None:
        """Book the way driven since the last update (a real vehicle's loop)."""
        if self._last is None:
            return
        dist = math.dist(self._last[1][:2], pose[:2])
        if self.recovery_left > 0.0:
            self.recovery_left -= dist
            if self.recovery_left <= 1e-9:
                self.end_backup(pose)
        elif dist > 0.0:
            self.recovery.drove_forward(dist)

    # ------------------------------------------------------------------ the stages
    # The simulator calls these in the order of its time step; update() calls them for a
    # real vehicle.
    def _set(self, t: float, pose: tuple[float, float, float], v: float) -> None:
        self.t, self.pose, self.v = t, pose, v

    def _start(self, pose: tuple[float, float, float], t: float) -> bool:
        """The first plan from ``pose``; False (and status ``unreachable``) if none."""
        self._set(t, pose, self.v)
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
            self.give_up(
                ReplanFailure(FailureKind.NO_PATH, msg)
                if first.failure is None
                else first.failure.with_message(msg)
            )
            return False
        self.adopt(first.xy)
        return True

    def at_goal(self, pose: Sequence[float]) -> bool:
        """Whether ``pose`` is within ``goal_tolerance_m`` of the goal."""
        goal = self.scn.goal
        return math.hypot(pose[0] - goal[0], pose[1] - goal[1]) <= self.opts.goal_tolerance_m

    def locate(self, pose: Sequence[float]) -> tuple[float, float]:
        """Arc length of the nearest point of the path and the cross-track error there."""
        assert self.track is not None
        return self.track.nearest(pose[0], pose[1], self.hint)

    def sense(
        self,
        moving: Sequence[Detection],
        cells: np.ndarray,
        costs: np.ndarray,
        s_near: float,
    ) -> None:
        """Take in the detections: track the moving obstacles, update the known and planning
        maps, and scan the path ahead for blocked cells."""
        self.moving.observe(self.t, moving)
        if len(cells):
            self.recorder.change(self.t, cells, costs)
            self.safety.forget_known()
            pc, pk = self.planning.apply(cells, costs)
            if len(pc):
                if self.replanner_name == "incremental":
                    self.scheduler.updates.append((pc, pk))
                self._dirty = True
        if self._dirty or self.blocked is not None:
            self.scan(s_near)
            self._dirty = False

    def scan(self, s_near: float) -> None:
        """The path checker on the path ahead of ``s_near`` (:func:`~.replan.find_blocked`)."""
        assert self.track is not None
        self.blocked = find_blocked(
            self.track,
            s_near,
            self.planning.cost,
            self.grid,
            np.isinf(self.planning.known),
            self.pose[:2],
            self.planning.radius_m + self.res,
        )

    def check(self, s_near: float, cte: float) -> ReplanFailure | None:
        """The goal covered, the re-plan limit, and the re-plan requests (a blocked path, off
        course); returns the failure that ends the drive, if any."""
        goal = self.scn.goal
        gix, giy = self.grid.world_to_cell(*goal)
        o = self.opts
        if np.isinf(self.planning.known[giy, gix]):
            return ReplanFailure(
                FailureKind.GOAL_BLOCKED,
                f"goal ({goal[0]:g}, {goal[1]:g}) m is covered by an obstacle "
                f"(seen at t = {self.t:.1f} s)",
                (float(goal[0]), float(goal[1])),
            )
        if self.pending is None and self.safety.recover_for is None:
            if len(self.replans) >= o.max_replans:
                return ReplanFailure(
                    FailureKind.REPLAN_LIMIT,
                    f"gave up after {o.max_replans} re-plans",
                    self.pose[:2],
                )
            if self.blocked is not None and self.t >= self.moving.retry_at:
                self.request("blocked", s_near)
            elif cte > o.off_course_threshold_m:
                self.event("off-course", cross_track_m=cte)
                self.request("off-course", s_near)
        return None

    def command(self) -> Command:
        """The steering and speed command for the state now (see :meth:`control`)."""
        v0 = self.v
        steer, target, decel, cte = self.control()
        return Command(
            steer,
            target,
            decel,
            cte,
            self.recovery_left if target < 0.0 else 0.0,
            target < 0.0 and self.v == 0.0 and v0 != 0.0,
        )

    def adopt_ready(self, ready: float) -> ReplanFailure | None:
        """Adopt the pending re-plan's outcome (due at ``ready``) and check the path ahead
        again; the failure that ends the drive, if any."""
        why = self.finish_replan(ready)
        if why is not None:
            return why
        assert self.track is not None
        self.blocked = find_blocked(
            self.track,
            self.track.nearest(*self.pose[:2])[0],
            self.planning.cost,
            self.grid,
            np.isinf(self.planning.known),
            self.pose[:2],
            self.planning.radius_m + self.res,
        )
        return None

    def reverse_blocked(self, pose: tuple[float, float, float]) -> bool:
        """Whether the body at ``pose`` (backing up) overlaps a known obstacle."""
        return self.safety.reverse_blocked(pose, self.planning.known)

    def end_backup(self, pose: tuple[float, float, float]) -> None:
        """A back-up is over (done or blocked): re-plan from ``pose`` (reason ``recovery``)."""
        self.recovery_left = 0.0
        self._dirty = True
        if self.pending is None:
            assert self.track is not None
            self.pose = pose
            self.request("recovery", self.track.nearest(*pose[:2])[0])

    def _warm_kernels(self) -> None:
        """Compile every kernel the session will call before its clock starts.

        The method (with its planner options), re-planner and incremental planner, and the
        methods its re-planner may fall back to (a ``fallback_methods`` attribute, if it has
        one), so that no re-plan's measured latency includes numba compilation
        (:mod:`.warmup`; once per process).
        """
        from .warmup import warm_for_drive

        rp = self.replanner
        warm_for_drive(
            str(getattr(rp, "method", self.scn.planner.method)),
            self.replanner_name,
            incremental=getattr(rp, "inc_method", None),
            fallback_methods=tuple(getattr(rp, "fallback_methods", ())),
            options=getattr(rp, "plan_options", None),
            terrain="elevation" in self.scn.grid.layers,
        )

    # ------------------------------------------------------------------ helpers
    def event(self, kind: str, **data: Any) -> None:
        """Log an event at the session's time (:class:`~.recorder.Recorder`)."""
        self.recorder.event(self.t, kind, **data)

    def job(self, reason: str, s_vehicle: float) -> ReplanJob:
        assert self.track is not None
        updates = self.scheduler.take_updates()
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
        self.recorder.path(self.t, xy, self.track.xy)
        self._path_obj = None

    def emergency(self) -> bool:
        """Collision monitor on the known map (:meth:`.safety.SafetyMonitor.emergency`)."""
        assert self.track is not None
        return self.safety.emergency(self.pose, self.v, self.track, self.hint, self.planning.known)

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

    # ------------------------------------------------------------------ re-planning
    def request(self, reason: str, s_near: float) -> None:
        """Start a re-plan (in the worker thread when threaded). After a rejected path the
        next ``blocked`` request is a ``retry``, which the local re-planner plans in full."""
        reason = self.scheduler.reason_for(reason)
        self.scheduler.submit(self.job(reason, s_near), self.t)

    def ready_at(self, until: float) -> float | None:
        """Simulated time the pending re-plan's path is available, if it is by ``until``."""
        return self.scheduler.ready_at(until)

    def finish_replan(self, ready: float) -> ReplanFailure | None:
        """Adopt the pending re-plan's outcome; returns the failure that ends the drive, if any.

        A path that the path checker rejects on the map it was planned on
        (:meth:`.scheduler.ReplanScheduler.rejects`) is not adopted; the scheduler counts it
        and, after ``ReplanOptions.max_tries`` in a row, stops the drive (kind ``replan-loop``).
        """
        sch = self.scheduler
        p, out = sch.take()
        rejected = None if out.xy is None else sch.rejects(p.job, out.xy)
        failure = out.failure if rejected is None else rejected
        self.recorder.replan(
            p.t_req, ready, p.job.reason, out, "" if failure is None else failure.kind.value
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
            return sch.reject(rejected)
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
        sch.rejected = 0
        self.moving.waits = 0
        self.adopt(out.xy)
        self.safety.resume()
        return None

    def recover_from_pose(self, reason: str) -> bool:
        """After a car-like method found no path from the pose: back up, then re-plan
        (:meth:`.safety.SafetyMonitor.recover_from_pose`). Returns whether it does so."""
        return self.safety.recover_from_pose(
            reason,
            bool(getattr(self.replanner, "car_like", False)),
            self.pose,
            self.scn.goal,
            self.planning,
        )

    def back_up_for_replan(self) -> bool:
        """Once stopped, start the back-up :meth:`recover_from_pose` asked for."""
        if not self.safety.back_up_for_replan(self.v, self.pending is None, self.pose):
            return False
        self.v = 0.0
        return True

    # ------------------------------------------------------------------ motion
    def control(self) -> tuple[float, float, float, float]:
        """Steering, target speed, deceleration limit and cross-track error for the state now."""
        assert self.track is not None
        o = self.opts
        sf = self.safety
        cmd = self.tracker.command(
            self.pose,
            self.v,
            self.track,
            self.hint,
            self.speed.obstacle_distance(self.pose, self.planning.known)
            if self.tracker.options.method == "regulated"
            else math.inf,
        )
        self.hint = cmd.s_near
        target = self.speed.target(self.pose, self.track, cmd.s_near, cmd.speed_cap_mps)
        decel = self.speed.decel_mps2
        stop = (cmd.steer_rad, 0.0, o.failsafe_decel_mps2, cmd.cross_track_m)
        # A recovery back-up reverses with the tracker's steering mirrored (the start of a
        # three-point turn: each forward try and back-up turn the same way), or straight while a
        # moving obstacle is tracked (the back-up checks of _MovingObstacleMonitor are straight).
        straight = bool(self.moving.tracker.tracks)
        back = (
            0.0 if straight else sf.backup_steer,
            -o.recovery_speed_mps,
            o.failsafe_decel_mps2,
            cmd.cross_track_m,
        )
        turn = (0.0 if straight else -cmd.steer_rad, *back[1:])
        if self.in_contact:  # a moving obstacle touches the body: stay still until it has gone
            if sf.recovery_left > 0.0:  # and never resume a back-up towards where it went
                sf.recovery_left = 0.0
                self.event("backup-cancelled", reason="contact with a moving obstacle")
            return stop
        if sf.recovery_left > 0.0:
            if self.moving.backing_clear(self.t, self.pose, self.vehicle):
                return back
            sf.recovery_left = 0.0
            self.event("backup-cancelled", reason="a tracked moving obstacle behind")
            return stop
        if sf.recover_for is not None:
            # A failed re-plan from this pose: stop, then back up and re-plan.
            if not self.back_up_for_replan():
                return stop
            sf.backup_steer = turn[0]
            return turn
        cap = self.keep_clear_of_moving(cmd.s_near)
        if cap is not None:
            if (
                cap <= 0.0
                and self.v < self.speed.floor_mps
                and self.pending is None
                and self.moving.should_back_away(self.t, self.pose, self.vehicle)
            ):
                # Standing in the obstacle's way: back out of it (not counted as a recovery).
                sf.evade(self.pose)  # straight back (the moving obstacle is tracked)
                sf.backup_steer = 0.0
                return (0.0, *back[1:])
            if cap <= 0.0:
                target, decel = 0.0, o.failsafe_decel_mps2
            else:
                target = min(target, cap)
        if self.emergency():
            # Held for a moving obstacle: wait for it to pass rather than back up.
            if self.v < self.speed.floor_mps and self.pending is None and cap is None:
                # Stopped and still unable to go on: back up (turning), then re-plan (a recovery
                # behaviour, like nav2's BackUp); give up after max_recoveries.
                if sf.back_up_or_give_up(self.pose):
                    self.v = 0.0
                    sf.backup_steer = turn[0]
                    return turn
            if sf.emergency_stop(self.v) and self.pending is None:
                self.request("emergency", cmd.s_near)
            return stop
        sf.stopping = False
        if self.blocked is not None:
            # Failsafe (report 8.3): stop the body before the blocked part unless a path is ready.
            target, decel = sf.failsafe(
                self.blocked[0] - cmd.s_near - self.front_m, self.v, target, decel
            )
        return cmd.steer_rad, target, decel, cmd.cross_track_m
