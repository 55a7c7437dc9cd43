"""Options of the on-line drive simulation: one frozen dataclass per component.

Each group can be given to :func:`terrapath.drive.simulator.drive` as its dataclass or as a plain
mapping (as in a scenario's ``drive:`` section); unknown keys raise
:class:`~terrapath.errors.InvalidParameter` naming the key. Defaults live here and nowhere else.

The groups and the report (Whittington 2012) facts they carry:

* :class:`SensorOptions` -- the camera: 10 m range and 120 degree field of view by default.
* :class:`RouletteOptions` -- the report's ``obstacle_roulette``: a new obstacle with probability
  ``1 / chance`` per step, optionally on the path ahead (``near_path``).
* :class:`TrackerOptions` -- pure pursuit with the report's adaptive look-ahead ("nearest point
  + 4 points + 0.2 x distance to the path", nodes 1 m apart): expressed in metres it is
  ``lookahead_m + lookahead_gain x cross_track_m`` along the path from the nearest point
  (4 m + 0.2 x the cross-track distance with the defaults).
* :class:`SpeedOptions` -- terrain and curvature speed limits.
* :class:`ReplanOptions` -- the local re-planner's 5-node buffer and 15-node goal snap (nodes are
  path waypoints spaced one map cell apart, so 5 m and 15 m at the reference resolution), and the
  planning safety margin.
* :class:`DriveOptions` -- time step, limits, failsafe and threading.

The defaults are the quad bike's; a drive of another vehicle scales the distances and speeds
named in :data:`SCALED_BY_SIZE` / :data:`SCALED_BY_SPEED` to it (:func:`vehicle_defaults`)
unless the scenario or the caller gives them.

The module is light (no numba, no pydantic) so that the scenario loader can validate a
``drive:`` section with it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..config import (
    Name,
    Spec,
    as_path,
    check_int_range,
    option,
    options_from,
    validate_options,
)
from ..errors import InvalidParameter
from ..search.registry import INCREMENTAL_METHODS, get_method

if TYPE_CHECKING:
    from ..motion.speed import SpeedModel
    from ..motion.vehicle import Vehicle

__all__ = [
    "OPTION_GROUPS",
    "REPLANNERS",
    "DriveOptions",
    "ReplanOptions",
    "RouletteOptions",
    "SensorOptions",
    "SpeedOptions",
    "TrackerOptions",
    "check_replanner",
    "default_replanner",
    "validate_drive_section",
    "vehicle_defaults",
]

#: Names accepted by ``drive(replanner=...)``.
REPLANNERS = ("local", "full", "incremental")
_REPLANNER = Spec(str, choices=REPLANNERS)


def default_replanner(method: str) -> str:
    """The re-planner a drive of ``method`` uses when neither the caller nor the scenario names one.

    ``incremental`` where the method has an incremental planner of its own (the registry's
    ``Method.default_replanner``), else ``full``.

    >>> default_replanner("astar"), default_replanner("steering-lattice")
    ('incremental', 'full')
    """
    return get_method(method).default_replanner


def check_replanner(
    method: str, replanner: Any, incremental_method: str | None = None, what: str = "replanner"
) -> str:
    """``replanner`` checked against what ``method`` supports (the registry); returns it.

    ``incremental_method`` (:attr:`ReplanOptions.incremental_method`) is the caller's explicit
    choice of incremental planner, which makes ``incremental`` valid for any method.

    Raises
    ------
    InvalidParameter
        An unknown re-planner, or one ``method`` does not support (naming the method and the
        re-planners that support it).

    >>> check_replanner("theta-star", "incremental")
    'incremental'
    >>> check_replanner("theta-star", "anytime")
    Traceback (most recent call last):
    ...
    terrapath.errors.InvalidParameter: replanner: must be one of local, full, incremental, got 'anytime'
    """
    name = _REPLANNER.check(what, replanner)
    record = get_method(method)
    if name in record.replanners or (name == "incremental" and incremental_method is not None):
        return name
    raise InvalidParameter(
        f"{what}: {name!r} cannot drive method {method!r} (it has no incremental planner); "
        f"its re-planners are {', '.join(record.replanners)} (or set "
        f"replan.incremental_method to re-plan with D* Lite / Field D* instead)"
    )


def _set(obj: Any, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class SensorOptions:
    """The obstacle sensor (the report's camera detection).

    Attributes
    ----------
    range_m : float, default 10.0
        Cells whose centre lies within this distance of the sensor are seen (> 0).
    fov_deg : float, default 120.0
        Full horizontal field of view, degrees, centred on the heading, in (0, 360].
    mount_offset_m : float, default 0.0
        Sensor position ahead of the rear axle along the heading, metres.
    """

    range_m: float = option(10.0, gt=0)
    fov_deg: float = option(120.0, gt=0, le=360)
    mount_offset_m: float = option(0.0)

    def __post_init__(self) -> None:
        validate_options(self)


@dataclass(frozen=True)
class RouletteOptions:
    """The report's obstacle roulette: random obstacles appearing while driving.

    Attributes
    ----------
    chance : int or None, default None
        A new obstacle appears with probability ``1 / chance`` at each time step (>= 2);
        ``None`` disables the roulette.
    near_path : bool, default True
        Place the obstacle centre on the path ahead (the report's ``near_path``), else uniformly
        on the map.
    min_ahead_m, max_ahead_m : float, default 8.0 and None
        On the path ahead, how far (arc length, metres) from the vehicle the centre may lie;
        ``None``: up to the path's end less ``min_ahead_m`` (the report: nodes 8 to N - 8).
    min_size_m, max_size_m : float, default 1.0 and 3.0
        Half-size of the square obstacle (a ``rectangle``), metres, uniform in this range (the
        report: a whole number of nodes from 1 to 5).
    clearance_m : float, default 4.0
        An obstacle never appears within this distance (metres) of the vehicle's body.
    max_obstacles : int or None, default 5
        Stop after this many roulette obstacles.
    """

    chance: int | None = option(None, kind=int, ge=2)
    near_path: bool = option(True)
    min_ahead_m: float = option(8.0, ge=0.0)
    max_ahead_m: float | None = option(None, gt=0)
    min_size_m: float = option(1.0, gt=0)
    max_size_m: float = option(3.0, gt=0)
    clearance_m: float = option(4.0, ge=0.0)
    max_obstacles: int | None = option(5, kind=int, ge=0, optional=True)

    def __post_init__(self) -> None:
        validate_options(self)
        mx = self.max_ahead_m
        if mx is not None and mx < self.min_ahead_m:
            raise InvalidParameter(
                path=("max_ahead_m",), value=mx, expected=f">= min_ahead_m ({self.min_ahead_m})"
            )
        if self.max_size_m < self.min_size_m:
            raise InvalidParameter(
                path=("max_size_m",),
                value=self.max_size_m,
                expected=f">= min_size_m ({self.min_size_m})",
            )


TRACKERS = ("pure-pursuit", "regulated", "stanley")


@dataclass(frozen=True)
class TrackerOptions:
    """The path tracker.

    Attributes
    ----------
    method : {"regulated", "pure-pursuit", "stanley"}, default "regulated"
        ``pure-pursuit``: the report's adaptive look-ahead. ``regulated``: the same look-ahead
        scaled by the speed ratio ``v / v_nominal`` (floored at ``min_lookahead_m``) and speed
        regulation on curvature and obstacle proximity, after nav2's Regulated Pure Pursuit
        (Macenski, Singh, Martin and Gines, "Regulated Pure Pursuit for Robot Path Tracking",
        Autonomous Robots 2023). ``stanley``: Thrun et al.'s front-axle controller (Stanley, the
        2005 DARPA Grand Challenge winner).
    lookahead_m : float, default 4.0
        Base look-ahead along the path from the nearest point: the report's 4 nodes of 1 m.
    lookahead_gain : float, default 0.2
        Extra look-ahead per metre of cross-track distance (the report's 0.2).
    min_lookahead_m : float, default 1.5
        Floor of the regulated look-ahead, metres.
    regulated_min_radius_m : float, default 4.0
        Regulated: slow down when the pursuit arc's radius is below this (metres):
        ``v <= v_nominal x max(R / regulated_min_radius_m, proximity_floor)``.
    proximity_m : float, default 1.5
        Regulated: slow down when the vehicle is closer than this (metres) to a known lethal
        cell: ``v <= v_nominal x max(d / proximity_m, proximity_floor)``.
    proximity_floor : float, default 0.4
        Regulated: least fraction of the nominal speed kept by either cap, in (0, 1].
    stanley_gain : float, default 1.5
        Stanley: cross-track gain ``k`` in ``delta = psi_e + atan(k e / (v + v_soft))``.
    stanley_softening_mps : float, default 0.5
        Stanley: ``v_soft`` (> 0), m/s.
    """

    method: str = option("regulated", choices=TRACKERS)
    lookahead_m: float = option(4.0, gt=0)
    lookahead_gain: float = option(0.2, ge=0.0)
    min_lookahead_m: float = option(1.5, gt=0)
    regulated_min_radius_m: float = option(4.0, ge=0.0)
    proximity_m: float = option(1.5, ge=0.0)
    proximity_floor: float = option(0.4, gt=0, le=1)
    stanley_gain: float = option(1.5, ge=0.0)
    stanley_softening_mps: float = option(0.5, gt=0)

    def __post_init__(self) -> None:
        validate_options(self)
        if self.min_lookahead_m > self.lookahead_m:
            raise InvalidParameter(
                path=("min_lookahead_m",),
                value=self.min_lookahead_m,
                expected=f"<= lookahead_m ({self.lookahead_m})",
            )


@dataclass(frozen=True)
class SpeedOptions:
    """The drive's speed limits: a :class:`~terrapath.motion.speed.SpeedModel` and the
    vehicle's acceleration limits, in the drive's option group (``drive.speed:``).

    The terrain fields are the speed model's (:attr:`model` builds it; ``nominal_mps`` is its
    ``top_speed_mps``): speed on terrain of cost ``c`` (the scenario's terrain cost before
    obstacle fields) is ``nominal x min(1, reference_cost / c)``, floored at
    ``min_speed_mps`` (by default a fixed fraction of the top speed), unless ``speed_by_cost`` lists that cost (per terrain class: with class
    terrain every class has one cost, e.g. ``{5: 2.235, 10: 1.8, 15: 1.2}`` for tarmac, grass,
    gravel) or ``speed_by_class`` the cell's ``terrain_class``; on a map with elevation the
    pitch and roll of the pose scale it (``uphill_slowdown`` / ``downhill_slowdown``).
    Curvature ``kappa`` of the path ahead limits the speed to ``sqrt(a_lat / kappa)``, with
    braking planned ahead of each limit. The acceleration limits are the vehicle's
    (:class:`~terrapath.motion.vehicle.Vehicle`) unless given here (:meth:`limits`), so the
    drive and :func:`terrapath.drive_time` read one model.

    Attributes
    ----------
    nominal_mps : float or None, default None
        Cruise speed; ``None``: the vehicle's ``speed_mps`` (the report: 5 mph = 2.235 m/s).
    reference_cost : float or None, default 2.0
        Terrain cost up to which the nominal speed holds; ``None`` disables the terrain limit.
    min_speed_mps : float or None, default None
        Floor of the terrain limit and of the approach to the goal (> 0), m/s; ``None``:
        ``motion.speed.MIN_SPEED_FRACTION`` of the top speed (0.3 m/s for the quad bike's
        2.235 m/s, 0.03 m/s for a TurtleBot3 Burger's 0.22), so it scales with the vehicle.
    speed_by_cost : mapping or None
        Terrain cost -> speed (m/s) for class terrain (overrides the formula where it matches).
    speed_by_class : mapping or None
        ``terrain_class`` -> speed (m/s); wins over the cost where both apply.
    uphill_slowdown, downhill_slowdown : float, default 0.5 and 0.3
        Fraction of the speed lost at the vehicle's max pitch, climbing / descending.
    lateral_accel_mps2 : float or None, default None
        Lateral acceleration limit ``a_lat`` (> 0); ``None``: the vehicle's (1.0).
    accel_mps2, decel_mps2 : float or None, default None
        Longitudinal limits in normal driving (> 0); ``None``: the vehicle's (0.8 and 1.5).
    """

    nominal_mps: float | None = option(None, gt=0)
    reference_cost: float | None = option(2.0, gt=0, optional=True)
    min_speed_mps: float | None = option(None, gt=0)
    speed_by_cost: Mapping[float, float] | None = option(None, kind=object, label="mapping")
    speed_by_class: Mapping[int, float] | None = option(None, kind=object, label="mapping")
    uphill_slowdown: float = option(0.5, ge=0.0, lt=1.0)
    downhill_slowdown: float = option(0.3, ge=0.0, lt=1.0)
    lateral_accel_mps2: float | None = option(None, gt=0)
    accel_mps2: float | None = option(None, gt=0)
    decel_mps2: float | None = option(None, gt=0)

    def __post_init__(self) -> None:
        validate_options(self)
        from ..motion.speed import SpeedModel

        # The model checks the fields they share (the speed tables included): one rule.
        model = SpeedModel(
            top_speed_mps=self.nominal_mps,
            reference_cost=self.reference_cost,
            min_speed_mps=self.min_speed_mps,
            speed_by_cost=self.speed_by_cost,
            speed_by_class=self.speed_by_class,
            uphill_slowdown=self.uphill_slowdown,
            downhill_slowdown=self.downhill_slowdown,
        )
        _set(self, "speed_by_cost", model.speed_by_cost)
        _set(self, "speed_by_class", model.speed_by_class)
        _set(self, "_model", model)

    @property
    def model(self) -> SpeedModel:
        """The :class:`~terrapath.motion.speed.SpeedModel` of these options."""
        return self._model  # type: ignore[attr-defined]

    @classmethod
    def from_model(cls, model: SpeedModel, **limits: float | None) -> SpeedOptions:
        """Options that drive with ``model`` (and, optionally, acceleration overrides)."""
        return cls(
            nominal_mps=model.top_speed_mps,
            reference_cost=model.reference_cost,
            min_speed_mps=model.min_speed_mps,
            speed_by_cost=model.speed_by_cost,
            speed_by_class=model.speed_by_class,
            uphill_slowdown=model.uphill_slowdown,
            downhill_slowdown=model.downhill_slowdown,
            **limits,
        )

    def limits(self, vehicle: Vehicle) -> Vehicle:
        """``vehicle`` with the acceleration limits these options override."""
        over = {
            k: getattr(self, k)
            for k in ("lateral_accel_mps2", "accel_mps2", "decel_mps2")
            if getattr(self, k) is not None
        }
        return dataclasses.replace(vehicle, **over) if over else vehicle

    def resolved(self, vehicle: Vehicle) -> SpeedOptions:
        """These options with every ``None`` limit filled in from ``vehicle`` (for the record)."""
        v = self.limits(vehicle)
        return dataclasses.replace(
            self,
            min_speed_mps=self.model.min_speed(v),
            lateral_accel_mps2=v.lateral_accel_mps2,
            accel_mps2=v.accel_mps2,
            decel_mps2=v.decel_mps2,
        )


@dataclass(frozen=True)
class ReplanOptions:
    """Re-planner settings.

    Attributes
    ----------
    buffer_nodes : int, default 5
        The local re-planner re-plans between points this many path nodes before the entry into
        and after the exit from the blocked part (the report's 5-node buffer). Path nodes are
        spaced one map cell apart (``buffer_nodes x resolution`` metres: 5 m at 1 m cells).
    goal_nodes : int, default 15
        When the exit point plus buffer is within this many nodes of the goal, re-plan to the
        goal instead (the report's 15 nodes).
    safety_margin_m : float, default 0.4
        Point-robot planners plan on the known map inflated by the vehicle's inscribed radius
        plus this tracking margin (metres), so that the body, which cuts corners and swings out
        while it tracks a cell path, keeps clear of obstacles. Car-like planners plan on the map
        inflated by the margin alone (they check the body themselves).
    incremental_method : {"astar", "field-dstar"} or None, default None
        Incremental planner of the ``incremental`` re-planner; ``None``: the drive's method's
        own (the registry's ``Method.incremental``: D* Lite for ``astar`` and ``astar-smooth``,
        which then applies its shortcut step, incremental Field D* for ``field-dstar``). A
        method without one cannot be driven by ``incremental`` unless this names one, and then
        the re-plans are that planner's (``DriveLog.replans[i].method`` says so).
    method : str or None, default None
        Planning method of the drive (the initial plan and every re-plan); ``None``: the
        scenario's ``planner.method``. Without a re-planner named by the caller or the
        scenario's ``drive.replanner``, a drive uses ``incremental`` where the method supports
        it and ``full`` otherwise (:func:`default_replanner`).
    kinematic_start : bool, default True
        For point-robot planners, block (for that query only) the cells inside the vehicle's
        two turning circles and behind it at the start of each query, so that a re-planned path
        leaves ahead of the vehicle and turns no tighter than it can (see
        ``PlanningMap.kinematic_mask``).
    max_tries : int, default 3
        Re-plans in a row (1 to 50) whose path the path checker rejects -- it crosses a blocked
        cell of the planning map when it is to be adopted, or a local section came back as the
        one it replaces -- before the drive stops, ending ``unreachable`` with failure kind
        ``replan-loop``. After a rejected path the next try is a full re-plan (for ``local``).
    max_time_s : float or None, default 0.5
        On-line budget of one local re-plan, seconds (the report's 0.5 s): the local section's
        search may take half of it; a section search it stops falls back to a full re-plan of
        the same method from the vehicle's pose (logged as a fallback of kind ``budget``).
        ``None``: no budget.
    inflate_m : float or None, default None
        Replaces the vehicle's part of the planning map's inflation radius (its inscribed radius
        for point-robot planners, 0 for car-like ones) by this radius in metres for every
        method, as ``plan_scenario(inflate_m=...)`` does; ``safety_margin_m`` is still added
        (``terrapath drive --inflate``). ``None``: the vehicle's.
    """

    buffer_nodes: int = option(5, ge=0)
    goal_nodes: int = option(15, ge=0)
    safety_margin_m: float = option(0.4, ge=0.0)
    incremental_method: str | None = option(None, choices=INCREMENTAL_METHODS)
    method: str | None = option(None, kind=object, label="method name")
    kinematic_start: bool = option(True)
    max_tries: int = option(3, ge=1, le=50)
    max_time_s: float | None = option(0.5, gt=0.0, optional=True, unit="s")
    inflate_m: float | None = option(None, ge=0.0, unit="m")

    def __post_init__(self) -> None:
        validate_options(self)
        if self.method is not None and (not isinstance(self.method, str) or not self.method):
            raise InvalidParameter(f"method: must be a planning method name, got {self.method!r}")


LATENCY_MODELS = ("measured", "zero", "fixed")


@dataclass(frozen=True)
class DriveOptions:
    """Simulation settings.

    Attributes
    ----------
    dt_s : float, default 0.1
        Fixed time step, seconds (> 0).
    max_time_s : float, default 300.0
        Simulated time limit; the drive ends ``timeout`` after it.
    goal_tolerance_m : float, default 1.0
        The drive ends ``reached`` when the rear axle is this close to the goal.
    off_course_threshold_m : float, default 2.0
        Re-plan from the current pose when the cross-track error exceeds this (the report's
        section 8.5).
    threaded : bool, default True
        Re-plan in a worker thread while the vehicle keeps driving (the report's section 8.3).
    latency_model : {"measured", "zero", "fixed"} or None, default None
        Simulated time a re-plan takes: its measured wall time, none, or ``latency_s``;
        ``None``: ``measured`` when threaded, else ``zero`` (fully deterministic).
    latency_s : float, default 0.0
        The fixed latency, seconds (>= 0), for ``latency_model="fixed"`` (a slow planner).
    failsafe_decel_mps2 : float, default 3.0
        Braking deceleration of the failsafe stop (> 0).
    failsafe_margin_m : float, default 1.0
        The failsafe stops the body this far (metres) before the blocked part of the path.
    max_replans : int, default 500
        Safety limit: the drive ends ``unreachable`` after this many re-plans.
    recovery_backup_m : float, default 2.0
        When the collision monitor holds the vehicle at a standstill (the path ahead cannot be
        tracked without touching a known obstacle), it backs up straight this far (metres, if the
        known map allows) and re-plans.
    recovery_speed_mps : float, default 0.5
        Reversing speed of the recovery (> 0).
    max_recoveries : int, default 5
        After this many recoveries in a row at one place the drive ends ``unreachable``
        (stuck); the count starts again once the vehicle has driven forward
        ``2 * recovery_backup_m + length_m`` since the last one (``drive.recovery``).
    predict_margin_s : float, default 2.0
        Moving obstacles: the tracked obstacles' swept region is predicted over the vehicle's
        stopping time (speed / ``failsafe_decel_mps2``) plus this margin, seconds; the vehicle
        slows or stops so that its body stays out of it.
    moving_clearance_m : float, default 0.3
        Moving obstacles: extra gap kept between the body and their predicted region, metres.
    yield_replan_s : float, default 3.0
        Moving obstacles: after this long held at a standstill by one, re-plan (the re-plan
        goes round its seen cells), seconds.
    standstill_mps : float, default 0.1
        A collision with a moving obstacle while the vehicle is slower than this (m/s) is one
        the obstacle caused (``DriveLog.collisions_caused_by_others``), not a drive into it.
    deterministic : bool or None, default None
        A rerun with the same scenario, options and seed gives the same log (poses, re-plans,
        events; only the measured ``elapsed_s`` differ): re-plans run inline whatever
        ``threaded`` says, their latency is ``zero`` (or ``fixed``; ``measured`` is refused),
        and no search is stopped by wall time -- every query of the drive runs with
        ``max_time_s=None`` and at most ``deterministic_expansions`` expansions, and a local
        re-plan's ``ReplanOptions.max_time_s`` budget is not applied. ``None``: on when the
        environment variable ``TERRAPATH_DETERMINISTIC`` is ``1`` (the test suite sets it)
        and the caller asked neither ``threaded=True`` nor ``latency_model="measured"``,
        else off. Sweeps drive deterministically. Only :func:`terrapath.drive` reads it (a
        real vehicle's :class:`~terrapath.drive.session.DriveSession` runs on wall time).
    deterministic_expansions : int, default 1000000
        A deterministic drive's budget of one search, in expansions (>= 1): the stand-in for
        the wall-time limits; a search it stops is a failed re-plan like a spent time budget.
    """

    dt_s: float = option(0.1, gt=0)
    max_time_s: float = option(300.0, gt=0)
    goal_tolerance_m: float = option(1.0, gt=0)
    off_course_threshold_m: float = option(2.0, gt=0)
    threaded: bool = option(True)
    latency_model: str | None = option(None, choices=LATENCY_MODELS)
    latency_s: float = option(0.0, ge=0.0)
    failsafe_decel_mps2: float = option(3.0, gt=0)
    failsafe_margin_m: float = option(1.0, ge=0.0)
    max_replans: int = option(500, ge=1)
    recovery_backup_m: float = option(2.0, ge=0.0)
    recovery_speed_mps: float = option(0.5, gt=0)
    max_recoveries: int = option(5, ge=0)
    predict_margin_s: float = option(2.0, ge=0.0)
    moving_clearance_m: float = option(0.3, ge=0.0)
    yield_replan_s: float = option(3.0, gt=0)
    standstill_mps: float = option(0.1, ge=0.0)
    deterministic: bool | None = option(None, kind=bool, optional=True)
    deterministic_expansions: int = option(1_000_000, ge=1)

    def __post_init__(self) -> None:
        validate_options(self)

    @property
    def effective_latency_model(self) -> str:
        """The latency model in force (``latency_model`` or its default)."""
        if self.latency_model is not None:
            return self.latency_model
        return "measured" if self.threaded else "zero"


#: ``drive:`` section key -> options class of that group.
OPTION_GROUPS: dict[str, type] = {
    "sensor": SensorOptions,
    "roulette": RouletteOptions,
    "tracker": TrackerOptions,
    "speed": SpeedOptions,
    "replan": ReplanOptions,
}


def build_group(cls: type, value: Any, context: Name) -> Any:
    """Options ``cls`` from an instance, a mapping or None; errors are re-rooted at ``context``.

    ``context`` is a dotted name (``"drive.sensor"``) or a path of keys (``("drive",)``; ``()``
    leaves the errors at the group's own fields).

    Raises
    ------
    InvalidParameter
        ``"<context>.<field>: must be ..."`` or ``"<context>: unknown option ..."``.
    """
    try:
        return options_from(cls, value, ())
    except InvalidParameter as exc:
        raise exc.within(*as_path(context)) from None


#: The body size (metres, ``max(length_m, width_m)``) and top speed (m/s) at which the drive's
#: distance and speed defaults are the dataclasses' own: the report's quad bike.
REFERENCE_BODY_M = 1.24
REFERENCE_SPEED_MPS = 2.235

#: The defaults that scale with the vehicle (:func:`vehicle_defaults`): option group (``drive``
#: for :class:`DriveOptions`) -> fields in metres, scaled by the body size ...
SCALED_BY_SIZE: Mapping[str, tuple[str, ...]] = {
    "sensor": ("range_m",),
    "roulette": ("min_ahead_m", "min_size_m", "max_size_m", "clearance_m"),
    "tracker": ("lookahead_m", "min_lookahead_m", "regulated_min_radius_m", "proximity_m"),
    "replan": ("safety_margin_m",),
    "drive": (
        "goal_tolerance_m",
        "off_course_threshold_m",
        "failsafe_margin_m",
        "recovery_backup_m",
        "moving_clearance_m",
    ),
}
#: ... and fields in m/s, scaled by the top speed.
SCALED_BY_SPEED: Mapping[str, tuple[str, ...]] = {"drive": ("recovery_speed_mps", "standstill_mps")}


def vehicle_defaults(
    vehicle: Vehicle, resolution_m: float | None = None
) -> dict[str, dict[str, float]]:
    """The drive's defaults for ``vehicle``: the one place where they scale with the vehicle.

    Each field of :data:`SCALED_BY_SIZE` is its dataclass default times
    ``max(length_m, width_m) / REFERENCE_BODY_M``, each of :data:`SCALED_BY_SPEED` times
    ``speed_mps / REFERENCE_SPEED_MPS``; for the quad bike (``Vehicle()``) both factors are 1,
    so its defaults are the dataclasses' exactly (0.4 m safety margin, 4 m look-ahead, 10 m
    sensor range, 1 m goal tolerance). A value the scenario's ``drive:`` section or the caller
    gives is never scaled.

    On a map of ``resolution_m``, the safety margin is at least three times the collision
    monitor's position slack, ``min(resolution_m, 0.125 m)`` (its footprints are exact to
    within a sub-cell square of at most 0.125 m: ``motion.primitives.oriented_footprints``),
    as the quad bike's 0.4 m is on its maps (3.2 times): a small robot on a 0.05 m map keeps
    0.15 m, else the monitor sees the body touch the walls its path hugs and stops it.

    Returns
    -------
    dict
        ``{"sensor": {"range_m": ...}, ..., "drive": {"goal_tolerance_m": ...}}``.

    Examples
    --------
    >>> from terrapath.motion.presets import vehicle_preset
    >>> d = vehicle_defaults(vehicle_preset("quad-bike"))
    >>> d["sensor"]["range_m"], d["tracker"]["lookahead_m"], d["drive"]["goal_tolerance_m"]
    (10.0, 4.0, 1.0)
    >>> d = vehicle_defaults(vehicle_preset("turtlebot3"))   # 0.178 m wide: 0.1435 x
    >>> round(d["tracker"]["lookahead_m"], 3), round(d["drive"]["goal_tolerance_m"], 3)
    (0.574, 0.144)
    """
    size = max(vehicle.length_m, vehicle.width_m) / REFERENCE_BODY_M
    speed = vehicle.speed_mps / REFERENCE_SPEED_MPS
    classes = {**OPTION_GROUPS, "drive": DriveOptions}
    out: dict[str, dict[str, float]] = {}
    for table, k in ((SCALED_BY_SIZE, size), (SCALED_BY_SPEED, speed)):
        for group, names in table.items():
            defaults: dict[str, Any] = {
                f.name: f.default for f in dataclasses.fields(classes[group])
            }
            out.setdefault(group, {}).update({n: float(defaults[n]) * k for n in names})
    if resolution_m is not None:
        floor = 3.0 * min(float(resolution_m), 0.125)
        out["replan"]["safety_margin_m"] = max(out["replan"]["safety_margin_m"], floor)
    return out


def _over_defaults(defaults: Mapping[str, float] | None, given: Any) -> Any:
    """``given`` (a group's section value) on top of the vehicle's ``defaults``."""
    if not defaults or (given is not None and not isinstance(given, Mapping)):
        return given  # no scaling, or an options instance: used as it is
    return {**defaults, **(given or {})}


def validate_drive_section(
    section: Mapping[str, Any] | None,
    context: Name = "drive",
    vehicle: Vehicle | None = None,
    resolution_m: float | None = None,
) -> dict[str, Any]:
    """Check a scenario's ``drive:`` section; return it split into option objects.

    With ``vehicle``, what the section leaves out defaults to :func:`vehicle_defaults` (for
    a map of ``resolution_m``).

    The section holds ``replanner`` and ``seed``, the :class:`DriveOptions` fields at top level,
    and one sub-mapping per group of :data:`OPTION_GROUPS`::

        drive: {replanner: local, dt_s: 0.1, sensor: {range_m: 8}, roulette: {chance: 200}}

    Returns
    -------
    dict
        ``{"replanner": str or None, "seed": int or None, "options": DriveOptions,
        "sensor": SensorOptions, ...}``.

    Raises
    ------
    InvalidParameter
        Naming the path, e.g. ``drive.sensor.range_m: must be > 0, got -1``.
    """
    at = as_path(context) if context else ()
    if section is not None and not isinstance(section, Mapping):
        raise InvalidParameter(f"must be a mapping, got {type(section).__name__}", path=at)
    data = dict(section or {})
    out: dict[str, Any] = {"replanner": data.pop("replanner", None), "seed": data.pop("seed", None)}
    if out["replanner"] is not None:
        out["replanner"] = _REPLANNER.check((*at, "replanner"), out["replanner"])
    if out["seed"] is not None:
        out["seed"] = check_int_range((*at, "seed"), out["seed"], 0)
    scaled = vehicle_defaults(vehicle, resolution_m) if vehicle is not None else {}
    for key, cls in OPTION_GROUPS.items():
        out[key] = build_group(
            cls, _over_defaults(scaled.get(key), data.pop(key, None)), (*at, key)
        )
    fields = {f.name for f in dataclasses.fields(DriveOptions)}
    unknown = sorted(set(data) - fields)
    if unknown:
        valid = sorted({"replanner", "seed", *OPTION_GROUPS, *fields})
        raise InvalidParameter(
            f"unknown key; expected one of {', '.join(valid)}", path=(*at, unknown[0])
        )
    out["options"] = build_group(DriveOptions, {**scaled.get("drive", {}), **data}, at)
    return out
