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

The module is light (no numba, no pydantic) so that the scenario loader can validate a
``drive:`` section with it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..config import (
    check_finite,
    check_int_range,
    check_optional_positive,
    check_positive,
    check_range,
    options_from,
)
from ..errors import InvalidParameter

__all__ = [
    "OPTION_GROUPS",
    "REPLANNERS",
    "DriveOptions",
    "ReplanOptions",
    "RouletteOptions",
    "SensorOptions",
    "SpeedOptions",
    "TrackerOptions",
    "validate_drive_section",
]

#: Names accepted by ``drive(replanner=...)``.
REPLANNERS = ("local", "full", "incremental")


def _check_bool(name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise InvalidParameter(f"{name}: must be true or false, got {value!r}")
    return value


def _check_choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise InvalidParameter(f"{name}: must be one of {', '.join(choices)}, got {value!r}")
    return value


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

    range_m: float = 10.0
    fov_deg: float = 120.0
    mount_offset_m: float = 0.0

    def __post_init__(self) -> None:
        _set(self, "range_m", check_positive("range_m", self.range_m))
        fov = check_positive("fov_deg", self.fov_deg)
        if fov > 360.0:
            raise InvalidParameter(f"fov_deg: must be in (0, 360], got {self.fov_deg!r}")
        _set(self, "fov_deg", fov)
        _set(self, "mount_offset_m", check_finite("mount_offset_m", self.mount_offset_m))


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

    chance: int | None = None
    near_path: bool = True
    min_ahead_m: float = 8.0
    max_ahead_m: float | None = None
    min_size_m: float = 1.0
    max_size_m: float = 3.0
    clearance_m: float = 4.0
    max_obstacles: int | None = 5

    def __post_init__(self) -> None:
        if self.chance is not None:
            _set(self, "chance", check_int_range("chance", self.chance, 2))
        _check_bool("near_path", self.near_path)
        _set(self, "min_ahead_m", check_range("min_ahead_m", self.min_ahead_m, 0.0))
        mx = check_optional_positive("max_ahead_m", self.max_ahead_m)
        if mx is not None and mx < self.min_ahead_m:
            raise InvalidParameter(
                f"max_ahead_m: must be >= min_ahead_m ({self.min_ahead_m}), got {mx!r}"
            )
        _set(self, "max_ahead_m", mx)
        _set(self, "min_size_m", check_positive("min_size_m", self.min_size_m))
        hi = check_positive("max_size_m", self.max_size_m)
        if hi < self.min_size_m:
            raise InvalidParameter(
                f"max_size_m: must be >= min_size_m ({self.min_size_m}), got {hi!r}"
            )
        _set(self, "max_size_m", hi)
        _set(self, "clearance_m", check_range("clearance_m", self.clearance_m, 0.0))
        if self.max_obstacles is not None:
            _set(self, "max_obstacles", check_int_range("max_obstacles", self.max_obstacles, 0))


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

    method: str = "regulated"
    lookahead_m: float = 4.0
    lookahead_gain: float = 0.2
    min_lookahead_m: float = 1.5
    regulated_min_radius_m: float = 4.0
    proximity_m: float = 1.5
    proximity_floor: float = 0.4
    stanley_gain: float = 1.5
    stanley_softening_mps: float = 0.5

    def __post_init__(self) -> None:
        _check_choice("method", self.method, TRACKERS)
        _set(self, "lookahead_m", check_positive("lookahead_m", self.lookahead_m))
        _set(self, "lookahead_gain", check_range("lookahead_gain", self.lookahead_gain, 0.0))
        lo = check_positive("min_lookahead_m", self.min_lookahead_m)
        if lo > self.lookahead_m:
            raise InvalidParameter(
                f"min_lookahead_m: must be <= lookahead_m ({self.lookahead_m}), got {lo!r}"
            )
        _set(self, "min_lookahead_m", lo)
        _set(
            self,
            "regulated_min_radius_m",
            check_range("regulated_min_radius_m", self.regulated_min_radius_m, 0.0),
        )
        _set(self, "proximity_m", check_range("proximity_m", self.proximity_m, 0.0))
        pf = check_positive("proximity_floor", self.proximity_floor)
        if pf > 1.0:
            raise InvalidParameter(
                f"proximity_floor: must be in (0, 1], got {self.proximity_floor!r}"
            )
        _set(self, "proximity_floor", pf)
        _set(self, "stanley_gain", check_range("stanley_gain", self.stanley_gain, 0.0))
        _set(
            self,
            "stanley_softening_mps",
            check_positive("stanley_softening_mps", self.stanley_softening_mps),
        )


@dataclass(frozen=True)
class SpeedOptions:
    """Speed limits from terrain and curvature, and the acceleration limits.

    Speed on terrain of cost ``c`` (the scenario's terrain cost before obstacle fields) is
    ``nominal x min(1, reference_cost / c)``, floored at ``min_speed_mps``, unless
    ``speed_by_cost`` lists that cost (per terrain class: with class terrain every class has
    one cost, e.g. ``{5: 2.235, 10: 1.8, 15: 1.2}`` for tarmac, grass, gravel). Curvature
    ``kappa`` of the path ahead limits the speed to ``sqrt(lateral_accel_mps2 / kappa)``, with
    braking at ``decel_mps2`` planned ahead of each limit.

    Attributes
    ----------
    nominal_mps : float or None, default None
        Cruise speed; ``None``: the vehicle's ``speed_mps`` (the report: 5 mph = 2.235 m/s).
    reference_cost : float or None, default 2.0
        Terrain cost up to which the nominal speed holds; ``None`` disables the terrain limit.
    min_speed_mps : float, default 0.3
        Floor of the terrain limit (> 0).
    speed_by_cost : mapping or None
        Terrain cost -> speed (m/s) for class terrain (overrides the formula where it matches).
    lateral_accel_mps2 : float, default 1.0
        Lateral acceleration limit ``a_lat`` (> 0).
    accel_mps2, decel_mps2 : float, default 0.8 and 1.5
        Longitudinal limits in normal driving (> 0).
    """

    nominal_mps: float | None = None
    reference_cost: float | None = 2.0
    min_speed_mps: float = 0.3
    speed_by_cost: Mapping[float, float] | None = None
    lateral_accel_mps2: float = 1.0
    accel_mps2: float = 0.8
    decel_mps2: float = 1.5

    def __post_init__(self) -> None:
        _set(self, "nominal_mps", check_optional_positive("nominal_mps", self.nominal_mps))
        _set(self, "reference_cost", check_optional_positive("reference_cost", self.reference_cost))
        _set(self, "min_speed_mps", check_positive("min_speed_mps", self.min_speed_mps))
        if self.speed_by_cost is not None:
            if not isinstance(self.speed_by_cost, Mapping):
                raise InvalidParameter(
                    f"speed_by_cost: must be a mapping cost -> speed_mps, got {type(self.speed_by_cost).__name__}"
                )
            table = {}
            for k, v in self.speed_by_cost.items():
                table[check_positive("speed_by_cost key", k)] = check_positive(
                    f"speed_by_cost[{k!r}]", v
                )
            _set(self, "speed_by_cost", table)
        for name in ("lateral_accel_mps2", "accel_mps2", "decel_mps2"):
            _set(self, name, check_positive(name, getattr(self, name)))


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
        Method of the incremental re-planner; ``None``: ``field-dstar`` when the scenario's
        planner is ``field-dstar``, else ``astar``.
    method : str or None, default None
        Planning method of the local and full re-planners (and the initial plan); ``None``: the
        scenario's ``planner.method``.
    kinematic_start : bool, default True
        For point-robot planners, block (for that query only) the cells inside the vehicle's
        two turning circles and behind it at the start of each query, so that a re-planned path
        leaves ahead of the vehicle and turns no tighter than it can (see
        ``PlanningMap.kinematic_mask``).
    """

    buffer_nodes: int = 5
    goal_nodes: int = 15
    safety_margin_m: float = 0.4
    incremental_method: str | None = None
    method: str | None = None
    kinematic_start: bool = True

    def __post_init__(self) -> None:
        _check_bool("kinematic_start", self.kinematic_start)
        _set(self, "buffer_nodes", check_int_range("buffer_nodes", self.buffer_nodes, 0))
        _set(self, "goal_nodes", check_int_range("goal_nodes", self.goal_nodes, 0))
        _set(self, "safety_margin_m", check_range("safety_margin_m", self.safety_margin_m, 0.0))
        if self.incremental_method is not None:
            _check_choice("incremental_method", self.incremental_method, ("astar", "field-dstar"))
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
        Re-plan in a worker thread while the vehicle keeps driving (section 8.3).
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
        After this many recoveries the drive ends ``unreachable`` (stuck).
    """

    dt_s: float = 0.1
    max_time_s: float = 300.0
    goal_tolerance_m: float = 1.0
    off_course_threshold_m: float = 2.0
    threaded: bool = True
    latency_model: str | None = None
    latency_s: float = 0.0
    failsafe_decel_mps2: float = 3.0
    failsafe_margin_m: float = 1.0
    max_replans: int = 500
    recovery_backup_m: float = 2.0
    recovery_speed_mps: float = 0.5
    max_recoveries: int = 5

    def __post_init__(self) -> None:
        _set(self, "dt_s", check_positive("dt_s", self.dt_s))
        _set(self, "max_time_s", check_positive("max_time_s", self.max_time_s))
        _set(self, "goal_tolerance_m", check_positive("goal_tolerance_m", self.goal_tolerance_m))
        _set(
            self,
            "off_course_threshold_m",
            check_positive("off_course_threshold_m", self.off_course_threshold_m),
        )
        _check_bool("threaded", self.threaded)
        if self.latency_model is not None:
            _check_choice("latency_model", self.latency_model, LATENCY_MODELS)
        _set(self, "latency_s", check_range("latency_s", self.latency_s, 0.0))
        _set(
            self,
            "failsafe_decel_mps2",
            check_positive("failsafe_decel_mps2", self.failsafe_decel_mps2),
        )
        _set(
            self, "failsafe_margin_m", check_range("failsafe_margin_m", self.failsafe_margin_m, 0.0)
        )
        _set(self, "max_replans", check_int_range("max_replans", self.max_replans, 1))
        _set(
            self, "recovery_backup_m", check_range("recovery_backup_m", self.recovery_backup_m, 0.0)
        )
        _set(
            self,
            "recovery_speed_mps",
            check_positive("recovery_speed_mps", self.recovery_speed_mps),
        )
        _set(self, "max_recoveries", check_int_range("max_recoveries", self.max_recoveries, 0))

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


def build_group(cls: type, value: Any, context: str) -> Any:
    """Options ``cls`` from an instance, a mapping or None; errors are prefixed by ``context``.

    Raises
    ------
    InvalidParameter
        ``"<context>.<field>: must be ..."`` or ``"<context>: unknown option ..."``.
    """
    try:
        return options_from(cls, value, context)
    except InvalidParameter as exc:
        msg = str(exc)
        if msg.startswith(f"{context}:"):
            raise
        raise InvalidParameter(f"{context}.{msg}") from None


def validate_drive_section(
    section: Mapping[str, Any] | None, context: str = "drive"
) -> dict[str, Any]:
    """Check a scenario's ``drive:`` section; return it split into option objects.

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
    data = dict(section or {})
    if section is not None and not isinstance(section, Mapping):
        raise InvalidParameter(f"{context}: must be a mapping, got {type(section).__name__}")
    out: dict[str, Any] = {"replanner": data.pop("replanner", None), "seed": data.pop("seed", None)}
    if out["replanner"] is not None:
        _check_choice(f"{context}.replanner", out["replanner"], REPLANNERS)
    if out["seed"] is not None:
        out["seed"] = check_int_range(f"{context}.seed", out["seed"], 0)
    for key, cls in OPTION_GROUPS.items():
        out[key] = build_group(cls, data.pop(key, None), f"{context}.{key}")
    fields = {f.name for f in dataclasses.fields(DriveOptions)}
    unknown = sorted(set(data) - fields)
    if unknown:
        valid = sorted({"replanner", "seed", *OPTION_GROUPS, *fields})
        raise InvalidParameter(
            f"{context}.{unknown[0]}: unknown key; expected one of {', '.join(valid)}"
        )
    out["options"] = build_group(DriveOptions, data, context)
    return out
