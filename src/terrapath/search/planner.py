"""``tp.plan``: validate the query once, then call the method's adapter from the registry.

The methods and their capabilities live in :mod:`terrapath.search.registry`; an adapter follows
the :class:`~terrapath.search._common.Adapter` protocol and may assume that ``plan`` has checked
the map, built its options and made the headings finite floats.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

from ..config import options_from
from ..errors import InvalidParameter
from ..maps.grid import GridMap
from ..motion.vehicle import as_vehicle
from ..types import PointLike
from ._common import check_reaches
from .registry import (
    BODY_CHECKING_METHODS,
    CAR_LIKE_METHODS,
    METHODS,
    available_methods,
    get_method,
)
from .result import PlanResult

if TYPE_CHECKING:
    from ..motion.speed import SpeedModel
    from ..motion.vehicle import Vehicle
    from ..scenarios.loader import Scenario

__all__ = [
    "BODY_CHECKING_METHODS",
    "CAR_LIKE_METHODS",
    "METHODS",
    "available_methods",
    "method_options",
    "plan",
    "plan_scenario",
]


def method_options(method: str) -> type:
    """The frozen options dataclass of ``method``."""
    return get_method(method).options_class()


def plan(
    grid: GridMap,
    start: PointLike,
    goal: PointLike,
    method: str = "astar",
    *,
    heading: float = 0.0,
    goal_heading: float | None = None,
    vehicle: Vehicle | None = None,
    options: Any = None,
    objective: str = "cost",
    speed: SpeedModel | None = None,
    inflate_m: float | None = None,
    **kwargs: Any,
) -> PlanResult:
    """Plan a path from ``start`` to ``goal`` (world metres) on ``grid``.

    Parameters
    ----------
    grid : GridMap
    start, goal : (float, float)
        World coordinates in metres.
    method : str
        One of :func:`available_methods`, e.g. ``"astar"``.
    heading : float
        Start yaw in radians (CCW from +x); used by car-like methods.
    goal_heading : float or None
        Goal yaw in radians, or ``None`` for any.
    vehicle : Vehicle, str or None
        Used by car-like methods, and for the pitch and roll limits on a map with an
        ``elevation`` layer (default: the reference quad bike); a string names a preset
        (:func:`~terrapath.motion.presets.vehicle_preset`: ``"car"``, ``"quad-bike"``...). A
        method that plans for a point (every method but ``hybrid-astar``, which checks the
        whole footprint) plans on the map inflated by the vehicle's inscribed radius when a
        vehicle is given, as :func:`plan_scenario` does (see ``inflate_m``).
    inflate_m : float or None
        The radius (metres, >= 0) ``grid`` is inflated by (:meth:`GridMap.inflate`) before
        planning, for every method; ``0`` plans on ``grid`` as given (a map inflated
        elsewhere, as the drive's planning map). ``None`` (default): for a point-body method
        given a vehicle, its inscribed radius, less what ``grid`` already records of
        inflation (a map from :meth:`GridMap.inflate` / :meth:`GridMap.inflate_for`, as
        :func:`plan_scenario` passes, is not inflated again); else none. Cost and drive time
        stay those of ``grid`` (inflation only marks cells lethal).
    objective : {"cost", "time"}
        ``"cost"`` (default) minimises the line integral of cell cost; ``"time"`` the drive
        time of the method's time model (``speed``, the vehicle's limits). On a map with an
        ``elevation`` layer every pose stays within the vehicle's pitch and roll limits with
        either objective.
    speed : SpeedModel or None
        The terrain and slope speed limits of the time objective (default ``SpeedModel()``).
    options : options dataclass or mapping, optional
        The method's options; keyword arguments override single fields
        (``plan(grid, s, g, heuristic_weight=2.0)``).

    Returns
    -------
    PlanResult

    Raises
    ------
    InvalidParameter
        Unknown method, unknown or out-of-range option, a vehicle that is neither a
        :class:`Vehicle` nor a preset's name.
    OutOfBounds, StartBlocked, GoalBlocked
        Start or goal off the map or in a lethal cell (of the inflated map, for a point-body
        method given a vehicle: the message says by how much it was inflated).

    Examples
    --------
    >>> import numpy as np, terrapath as tp
    >>> grid = tp.GridMap(np.ones((10, 10)))
    >>> res = tp.plan(grid, (0.5, 0.5), (9.5, 0.5))
    >>> res.status.value, round(res.cost, 6)
    ('exact', 9.0)
    """
    if not isinstance(grid, GridMap):
        raise InvalidParameter(f"grid: must be a terrapath.GridMap, got {type(grid).__name__}")
    record = get_method(method)
    fn, opt_cls = record.load()
    opts = options_from(opt_cls, options, f"plan(method={method!r})", **kwargs)
    vehicle = as_vehicle(vehicle)
    source = grid
    if inflate_m is not None or not record.checks_body:
        grid = _inflated_for_body(grid, None if record.checks_body else vehicle, inflate_m)
    try:
        h = float(heading)
    except (TypeError, ValueError):
        raise InvalidParameter(f"heading: must be a number in radians, got {heading!r}") from None
    if not math.isfinite(h):
        raise InvalidParameter(f"heading: must be finite, got {heading!r}")
    gh = None
    if goal_heading is not None:
        try:
            gh = float(goal_heading)
        except (TypeError, ValueError):
            raise InvalidParameter(
                f"goal_heading: must be a number in radians or None, got {goal_heading!r}"
            ) from None
        if not math.isfinite(gh):
            raise InvalidParameter(f"goal_heading: must be finite, got {goal_heading!r}")
    from .terrain_field import terrain_field  # numba-compiled pieces: import on first plan

    field = terrain_field(grid, vehicle, speed, objective)
    if field is None:
        res = fn(grid, start, goal, opts, heading=h, goal_heading=gh, vehicle=vehicle)
        check_reaches(res, grid, start, goal)
        return with_drive_time(res, source, vehicle, speed)
    if not record.terrain:
        why = "the time objective" if field.objective == "time" else "a map with an elevation layer"
        have = [m for m in available_methods() if get_method(m).terrain]
        raise InvalidParameter(
            f"method: {method!r} cannot plan for {why} (the vehicle's pitch and roll limits); "
            f"methods that can: {', '.join(have) or 'none yet'}"
        )
    res = fn(grid, start, goal, opts, heading=h, goal_heading=gh, vehicle=vehicle, terrain=field)
    check_reaches(res, grid, start, goal)
    return with_drive_time(res, source, vehicle, speed)


def _inflated_for_body(grid: GridMap, vehicle: Vehicle | None, inflate_m: float | None) -> GridMap:
    """The map a point-body method plans on: ``grid`` inflated for the body (``plan``'s
    ``inflate_m``; :meth:`GridMap.inflate` keeps the result, so a map planned again hits)."""
    from ..config import check_range
    from ..maps.endpoints import inflation_source

    if inflate_m is not None:
        r = check_range("inflate_m", inflate_m, 0.0)
        return grid if r == 0.0 else grid.inflate(r)
    if vehicle is None:
        return grid
    done = sum(inflation_source(grid)[1])
    need = vehicle.inscribed_radius_m
    if done >= need * (1.0 - 1e-9):
        return grid
    return grid.inflate(need - done) if done > 0.0 else grid.inflate_for(vehicle)


def with_drive_time(
    res: PlanResult, grid: GridMap, vehicle: Vehicle | None, speed: SpeedModel | None
) -> PlanResult:
    """``res`` with ``drive_time_s`` from :func:`terrapath.drive_time` of its path (with the
    plan's vehicle and speed model), computed when first read; ``nan`` without a path."""
    path = res.path
    if path is None:
        return res

    def timing() -> float:
        from ..path.timing import drive_time

        return drive_time(grid, path, vehicle, speed).total_s

    return dataclasses.replace(res, timing=timing)


def plan_scenario(
    scenario: Scenario,
    method: str | None = None,
    *,
    objective: str = "cost",
    speed: SpeedModel | None = None,
    inflate_m: float | None = None,
    **options: Any,
) -> PlanResult:
    """Plan a :class:`~terrapath.Scenario` with its own start, goal, headings and vehicle.

    ``inflate_m`` (metres, >= 0) replaces the default inflation: every method, hybrid-astar
    included, then plans on the map inflated by this radius (``terrapath plan --inflate``).

    ``method`` defaults to the scenario's ``planner.method``; the scenario's planner options apply
    when the method is the scenario's own, and keyword ``options`` override them. Methods that do
    not check the body (all but hybrid-astar) plan on the map inflated by the vehicle's inscribed
    radius (docs/conventions.md, Inflation);
    the reported cost is the same line integral on the original map, since inflation only marks
    cells lethal. ``objective`` and ``speed`` are :func:`plan`'s (with the scenario's vehicle);
    without ``speed`` the scenario's own model (``Scenario.speed_model``, its ``drive.speed``
    section) is planned for and times ``drive_time_s``, so a plan and a drive agree.
    """
    if speed is None:
        speed = getattr(scenario, "speed_model", None)
    planner = scenario.planner
    name = method or planner.method
    opts = dict(planner.options) if name == planner.method else {}
    opts.update(options)
    body = get_method(name).checks_body
    if inflate_m is not None:
        from ..config import check_range

        grid = scenario.grid.inflate(check_range("inflate_m", inflate_m, 0.0))
    else:
        grid = scenario.grid if body else scenario.grid.inflate_for(scenario.vehicle)
    return plan(
        grid,
        scenario.start,
        scenario.goal,
        name,
        heading=scenario.heading,
        goal_heading=scenario.goal_heading,
        vehicle=scenario.vehicle,
        objective=objective,
        speed=speed,
        inflate_m=0.0,  # inflated above (or not at all, for a body-checking method)
        options=opts,  # a mapping: a key that is no option of the method is named in the error
    )
