"""Hybrid A* for car-like vehicles (Dolgov, Thrun, Montemerlo and Diebel 2008/2010).

D. Dolgov, S. Thrun, M. Montemerlo and J. Diebel, "Path planning for autonomous vehicles in
unknown semi-structured environments", International Journal of Robotics Research 29(5), 2010;
practical penalties and the analytic-expansion schedule follow ROS 2 nav2's Smac Hybrid-A* planner.

The adapter validates, converts to cells through :class:`GridMap`, builds (and caches) the arc
primitives and oriented-footprint tables of :mod:`terrapath.motion.primitives`, runs the kernel
:mod:`terrapath._core.hybrid_astar` in chunks (so ``max_time_s`` is honoured) and builds the
:class:`PlanResult`. The kernel's docstring gives the search itself: continuous states in
(cell, heading bin) buckets, arc primitives forward only (``motion_model="dubins"``) or also in
reverse (``"reeds-shepp"``), the full rectangle checked at every sampled pose, terrain line
integral x penalties, ``h = max(curve length x least cost, grid cost-to-go)``, analytic
Dubins/Reeds-Shepp shots to the goal.

Goal heading modes (``goal_heading_mode``)
-------------------------------------------
``"fixed"``: the goal pose ``(goal, goal_heading)``; ``"either"``: ``goal_heading`` or
``goal_heading + pi`` (either way round, e.g. a parking bay); ``"any"``: any heading. An analytic
shot to an "any" goal goes to the heading, among the bearing to the goal, the state's own heading
and 12 evenly spaced headings, with the shortest curve. A state also reaches the goal when it lies
within ``goal_tolerance_m`` (and, unless "any", within ``goal_heading_tolerance_deg`` of a goal
heading); the path then ends at that state. ``"auto"`` (default): "fixed" when ``goal_heading`` is
given, "any" when it is ``None``.

Status and cost
---------------
Hybrid A* is not optimal (the bucket pruning drops states that an exact search would keep), so a
path that reaches the goal is ``Status.APPROXIMATE``; ``stats["reached"]`` says whether by an
analytic shot (ending exactly on the goal pose) or by the tolerance. ``TIMEOUT`` returns the path to
the expanded state with the smallest heuristic; ``NO_PATH`` means the search space (at this
resolution and with these primitives) was exhausted. ``res.cost`` is ``path_cost`` (the line
integral of docs/conventions.md) of the returned, possibly smoothed, path; the penalised objective
of the search is ``stats["objective"]``.

Heuristic admissibility
-----------------------
The curve term is a lower bound of the remaining cost (every edge costs at least its length x the
least cell cost; penalties are >= 1). The grid term is the 8-connected cost-to-go from the goal
cell's centre (:func:`terrapath.search.heuristics.cost_to_go`, or the same values from a lazy
backward A*): an 8-connected path can be up to ``1 / cos(pi/8)`` (8.2%) longer than a straight
line, and a state and the goal lie off their cell centres, so the term is scaled by
``obstacle_heuristic_scale`` (default ``cos(pi/8)``) and lowered by the least cost x the two
offsets. That makes it admissible on uniform-cost maps; on varied terrain a continuous curve can
thread cheap cells that no grid path follows, so there it is an estimate (the search is not
optimal either way).

Time objective
--------------
With ``objective="time"`` a primitive costs its seconds (docs/design-notes.md, the car-like
methods on slopes and for time), including the ramps from rest at the start and to rest at
the goal that ``tp.drive_time`` applies, so ``stats["objective"]`` of an unsmoothed path that
ends by a shot is within about 1 % of its profile (one that ends by the goal tolerance has no
braking ramp: a few percent below). The heuristic (distance at top speed, grid cost-to-go over the
least pace) is admissible but ignores the slope's slowdown, so a shot is not accepted by
``analytic_cost_ratio``: it becomes the incumbent, and the search ends when no open state's
key ``g + w h`` is below the incumbent's time (kernel docstring, Analytic expansion). A
``max_expansions`` / ``max_time_s`` limit after a shot returns the incumbent (``APPROXIMATE``,
with ``stats["limit"]``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from .._core import hybrid_astar as K
from .._core.astar import build_move_mask
from .._core.curves import wrap_angle
from .._core.dijkstra import dijkstra_field
from .._core.footprint import footprint_collides
from .._core.heap import heap_grow, heap_new
from .._core.protocol import new_state
from .._core.terrain_moves import first_infeasible_pose
from ..config import (
    heuristic_weight_option,
    max_expansions_option,
    max_time_option,
    option,
    validate_options,
)
from ..errors import GoalBlocked, InvalidParameter, StartBlocked
from ..maps.endpoints import format_m, format_xy  # metres in fixed point, never 8.935e+06
from ..maps.grid import GridMap
from ..motion.primitives import (
    ArcPrimitives,
    OrientedFootprints,
    arc_primitives,
    body_overlaps_lethal,
    check_body_cells,
)
from ..motion.vehicle import Vehicle, as_vehicle
from ..path.metrics import path_cost
from ..path.path import Path
from ..types import PointLike
from ._common import Query, WorkspaceCache, check_point, run_chunked, snap_endpoints
from .astar import workspace
from .heuristics import cost_to_go, min_pace
from .hybrid_smoother import footprints_for, smooth_hybrid_path
from .result import PlanResult, Status

if TYPE_CHECKING:
    from .terrain_field import TerrainField

__all__ = ["HybridAStarOptions", "plan_hybrid_astar"]

_MODELS = ("dubins", "reeds-shepp")
_GOAL_MODES = ("auto", "fixed", "either", "any")
_H2D = ("bounded", "lazy", "full", "none")
#: ``obstacle_heuristic="bounded"``: the cells (Chebyshev) round the start cell whose grid term is
#: the lazy search's bound (:func:`terrapath._core.hybrid_astar.backward_bound`), not resumed
#: for: a turning circle's diameter (where a car turns round), at least / at most these
_H2D_NEAR = 4
_H2D_NEAR_MAX = 64


@dataclass(frozen=True)
class HybridAStarOptions:
    """Options of ``method="hybrid-astar"``.

    Attributes
    ----------
    n_headings : int, default 72
        Heading bins of the search buckets and footprint tables (5 degrees each), 8-720.
    n_steer : int, default 5
        Steering angles of the arc primitives, odd, >= 3 (hard left, straight, hard right...).
    motion_model : {"dubins", "reeds-shepp"}, default "dubins"
        Forward only, or forward and reverse (3-point turns, cusps).
    reverse : bool or None
        Shorthand: ``True`` means ``"reeds-shepp"``, ``False`` ``"dubins"``; ``None`` (default)
        leaves ``motion_model`` as given (a contradiction raises).
    chord_cells : float, default sqrt(2)
        Least chord of the sharpest primitive arc, cells (>= sqrt(2)).
    sample_step_cells : float, default 0.5
        Largest spacing of footprint checks along primitives and shots, cells.
    non_straight_penalty : float, default 1.05
        Cost factor (>= 1) of a turning arc.
    steer_change_penalty : float, default 1.05
        Cost factor (>= 1) of a primitive whose steering differs from its parent's.
    reverse_penalty : float, default 2.0
        Cost factor (>= 1) of driving in reverse.
    gear_change_penalty_m : float, default 3.0
        Added cost of each change of driving direction (cusp), expressed as metres of driving on
        the cheapest terrain (>= 0).
    heuristic_weight : float, default 1.5
        ``w >= 1`` multiplies the heuristic. Hybrid A* is not optimal at any weight (bucket
        pruning); with ``w = 1`` it explores every state cheaper than the penalised optimum, which
        on fine maps (0.25 m cells) costs 10-100x more time for paths a few percent shorter.
    obstacle_heuristic : {"bounded", "lazy", "full", "none"}, default "bounded"
        Grid cost-to-go term of the heuristic: ``"lazy"``, a backward A* from the goal resumed
        on demand (same values as ``cost_to_go``, computed only where the search looks);
        ``"bounded"``, the same, except that within a turning circle's diameter of the start
        cell a cell the backward search has not closed gets its lower bound (least open key
        minus the octile distance to the start) instead of resuming it (closing the cells
        beside and behind the start cost thousands of backward expansions per query, most of
        an easy query's time); the full ``cost_to_go`` field; or none (curve term only).
    obstacle_heuristic_scale : float, default cos(pi/8)
        Factor in (0, 1] on the grid cost-to-go (module docstring).
    analytic_expansion : bool, default True
        Try Dubins/Reeds-Shepp shots to the goal.
    analytic_expansion_ratio : float, default 3.5
        A shot is tried every ``max(1, floor(d / (ratio x R)))`` expansions, ``d`` the straight
        distance to the goal, ``R`` the turning radius (> 0): every expansion within ``ratio x R``.
    analytic_max_length_m : float or None
        Shots longer than this (metres) are not tried; ``None``: no limit.
    analytic_cost_ratio : float or None, default 2.0
        Accept a collision-free shot only if its penalised cost is at most this x the state's
        heuristic (>= 1); ``None`` accepts any collision-free shot (Dolgov et al.). Not used
        with ``objective="time"``, where a shot is an incumbent (module docstring).
    analytic_all_words : bool, default True
        A Dubins shot to a "fixed" or "either" goal tries every Dubins word (LSL, RSR, LSR,
        RSL, RLR, LRL) to each goal heading, shortest first, and takes the first that is
        collision-free and within ``analytic_cost_ratio``: where the shortest curve to an
        awkward goal pose (one that faces an obstacle, or must be approached from behind one)
        is blocked, a longer word round the other side often is not, and the search ends
        there instead of flooding the goal's surroundings. ``False``: the shortest curve only
        (nav2, OMPL). Reeds-Shepp and "any" goals always shoot the shortest curve.
    goal_tolerance_m : float or None
        A state within this distance of the goal (and heading tolerance) ends the search;
        ``None``: half a primitive's length, at most one cell or half the body's length,
        whichever is larger (a vehicle that can hardly steer has primitives tens of metres
        long: half of one is no tolerance). ``stats["goal_tolerance_m"]`` is the one used;
        a path that reaches the goal ends within it (exactly on the goal pose after an
        analytic shot).
    goal_heading_tolerance_deg : float, default 5.0
        Heading tolerance of that test, degrees in [0, 180].
    goal_heading_mode : {"auto", "fixed", "either", "any"}, default "auto"
        See the module docstring.
    max_expansions : int or None
        Stop after this many expansions (``Status.TIMEOUT`` with the best partial path).
    max_time_s : float or None, default 10.0
        Same for wall time, seconds; ``None``: no limit. Hybrid A*'s states are (cell, heading
        bin) buckets, 72 per cell: a goal the body cannot reach (a gap narrower than the
        vehicle that the grid heuristic passes) would expand all of them, about 10^9 on a 4000
        x 4000 map, for hours. nav2's Smac Hybrid-A* planner stops at 5 s
        (``max_planning_time``); the default here is 10 s because the slowest query of
        ``benchmarks/bench_hybrid_astar.py`` takes 2.4 s on a loaded 2-core machine (the
        median is 15 ms) (docs/design-notes.md, default time budgets).
    smooth : bool, default True
        Smooth the path (:func:`terrapath.search.hybrid_smoother.smooth_hybrid_path`).
    max_table_mib : float, default 1024
        The most memory, MiB (> 0), the arc primitives' samples or the footprint table may
        take; their size is computed from the vehicle, the map's resolution and these options
        before anything is built, and a larger one is refused with ``InvalidParameter`` (a
        steering lock of 1e-6 degrees makes primitives thousands of kilometres long, 140 GiB
        of samples). Raise it for a big body on fine cells.
    """

    n_headings: int = option(72, ge=8, le=720)
    n_steer: int = option(5, ge=3, le=101)
    motion_model: str = option("dubins", choices=_MODELS, fold_case=True)
    reverse: bool | None = option(None, kind=bool)
    chord_cells: float = option(math.sqrt(2.0), ge=math.sqrt(2.0) - 1e-12)
    sample_step_cells: float = option(0.5, ge=0.01, le=10.0)
    non_straight_penalty: float = option(1.05, ge=1.0)
    steer_change_penalty: float = option(1.05, ge=1.0)
    reverse_penalty: float = option(2.0, ge=1.0)
    gear_change_penalty_m: float = option(3.0, ge=0.0)
    heuristic_weight: float = heuristic_weight_option(1.5)
    obstacle_heuristic: str = option("bounded", choices=_H2D, fold_case=True)
    obstacle_heuristic_scale: float = option(math.cos(math.pi / 8.0), gt=0, le=1)
    analytic_expansion: bool = option(True)
    analytic_expansion_ratio: float = option(3.5, gt=0)
    analytic_max_length_m: float | None = option(None, gt=0)
    analytic_cost_ratio: float | None = option(2.0, ge=1.0, optional=True)
    analytic_all_words: bool = option(True)
    goal_tolerance_m: float | None = option(None, gt=0)
    goal_heading_tolerance_deg: float = option(5.0, ge=0.0, le=180.0)
    goal_heading_mode: str = option("auto", choices=_GOAL_MODES, fold_case=True)
    max_expansions: int | None = max_expansions_option()
    max_time_s: float | None = max_time_option(10.0)
    smooth: bool = option(True)
    max_table_mib: float = option(1024.0, gt=0)

    def __post_init__(self) -> None:
        given = validate_options(self)
        if self.n_steer % 2 == 0:
            raise InvalidParameter(
                f"n_steer: must be odd (straight included), got {given['n_steer']!r}"
            )
        if self.reverse is not None:
            want = "reeds-shepp" if self.reverse else "dubins"
            if self.motion_model != want and given["motion_model"] != "dubins":
                raise InvalidParameter(
                    f"reverse: {given['reverse']!r} contradicts "
                    f"motion_model={given['motion_model']!r}"
                )
            object.__setattr__(self, "motion_model", want)


# ---------------------------------------------------------------------------- cached tables
@lru_cache(maxsize=16)
def _primitives(
    vehicle: Vehicle,
    resolution: float,
    n_headings: int,
    n_steer: int,
    chord: float,
    reverse: bool,
    step: float,
    max_bytes: int,
) -> ArcPrimitives:
    return arc_primitives(
        vehicle,
        resolution,
        n_headings,
        n_steer,
        chord,
        reverse,
        sample_step_cells=step,
        max_bytes=max_bytes,
    )


class _Backward:
    """State of the lazy backward A* from one goal cell on one map (padded arrays of ``n`` cells).

    ``target`` is the padded cell its search is ordered towards: the start cell of the query that
    built it (any target gives the same, exact, values of the cells it closes).
    """

    __slots__ = ("bg", "bstamp", "bstate", "heap", "target")

    def __init__(self, n: int, goal_flat: int, target_flat: int = -1) -> None:
        self.target = target_flat
        # untouched pages of np.empty / np.zeros cost no memory: a short search on a big map stays small
        self.bg = np.empty(n, dtype=np.float64)
        self.bstamp = np.zeros(n, dtype=np.uint8)
        keys, ties, items = heap_new(4096)
        self.bg[goal_flat] = 0.0
        self.bstamp[goal_flat] = 1
        keys[0], ties[0], items[0] = 0.0, 0.0, goal_flat
        self.heap = (keys, ties, items)
        self.bstate = new_state(1)


def _new_backward(grid: GridMap, goal_flat: int) -> _Backward:
    ws = workspace(grid)
    return _Backward(ws.H * ws.W, goal_flat)


#: Lazy backward searches by (map, padded goal cell), most recently used first.
_BACKWARD = WorkspaceCache(_new_backward, size=4, per_thread=True)


def _backward(grid: GridMap, goal_flat: int, target_flat: int) -> _Backward:
    """The cached lazy backward A* of ``(grid, goal_flat)``; a new one aims at ``target_flat``."""
    bw = _BACKWARD.get(grid, goal_flat)
    if bw.target < 0:
        bw.target = target_flat
    return bw


def _new_clearance(grid: GridMap) -> np.ndarray:
    """Chebyshev cells from each cell to the nearest lethal or off-map cell, at most 255
    (:func:`terrapath._core.hybrid_astar.clearance`; uint8, one byte a cell, about 10 ns a cell
    to build; read-only once built, shared by threads)."""
    out: np.ndarray = K.clearance(np.ascontiguousarray(grid.lethal))
    out.flags.writeable = False
    return out


#: Clearance per map (:func:`_new_clearance`), shared read-only by every thread.
_CLEARANCE = WorkspaceCache(_new_clearance, size=4)


def _footprint_reach(fps: OrientedFootprints) -> float:
    """The farthest cell (Chebyshev, from the pose's cell) that any row of the table tests."""
    if len(fps.dx) == 0:
        return 0.0
    return float(max(np.abs(fps.dx).max(), np.abs(fps.dy).max()))


# ---------------------------------------------------------------------------- query set-up
@dataclass(frozen=True)
class _Poses:
    """Start and goal of one query: world points, cells, wrapped headings, goal heading mode."""

    start: tuple[float, float]
    goal: tuple[float, float]
    start_cell: tuple[int, int]
    goal_cell: tuple[int, int]
    yaw: float
    goal_yaw: float  # 0.0 when there is no goal heading
    goal_yaw2: float  # goal_yaw + pi (the other way round, for "either")
    mode: str  # "fixed", "either" or "any"


def _poses(
    grid: GridMap,
    start: PointLike,
    goal: PointLike,
    heading: float,
    goal_heading: float | None,
    mode: str,
) -> _Poses:
    """Check the endpoints (finite, on the map) and resolve the goal heading mode."""
    sxy = check_point(start, "start")
    gxy = check_point(goal, "goal")
    scell = grid.world_to_cell(*sxy, what="start")
    gcell = grid.world_to_cell(*gxy, what="goal")
    if mode == "auto":
        mode = "any" if goal_heading is None else "fixed"
    if mode in ("fixed", "either") and goal_heading is None:
        raise InvalidParameter(
            f"goal_heading: goal_heading_mode={mode!r} needs a goal heading, got None"
        )
    gyaw = float(wrap_angle(goal_heading)) if goal_heading is not None else 0.0
    return _Poses(
        sxy,
        gxy,
        scell,
        gcell,
        float(wrap_angle(heading)),
        gyaw,
        float(wrap_angle(gyaw + math.pi)),
        mode,
    )


def _fit_vehicle(grid: GridMap, veh: Vehicle, opts: HybridAStarOptions) -> Vehicle:
    """The vehicle as the search plans for it on ``grid``, checked before any table is built.

    A body more than ``MAX_BODY_CELLS`` cells long or wide is refused
    (:func:`~terrapath.motion.primitives.check_body_cells`). A turning circle narrower than the
    primitives' least chord (``chord_cells``; a small robot on a coarse map) has no arc the
    lattice can hold: the search then plans with the turning radius raised to half that chord,
    a wider arc that the vehicle can drive, and ``stats["turn_radius_m"]`` says so.
    """
    check_body_cells(veh, grid.resolution)
    least = grid.cells_to_metres(0.5 * opts.chord_cells) * (1.0 + 1e-9)
    if veh.min_turn_radius >= least:
        return veh
    return replace(veh, max_steer_deg=math.degrees(math.atan(veh.wheelbase_m / least)))


def _tables(
    grid: GridMap, veh: Vehicle, opts: HybridAStarOptions
) -> tuple[ArcPrimitives, OrientedFootprints, float]:
    """The (cached) arc primitives and footprint tables, and the turning radius in cells."""
    radius_cells = grid.metres_to_cells(veh.min_turn_radius)
    if 2.0 * radius_cells < opts.chord_cells:
        raise InvalidParameter(
            f"chord_cells: {opts.chord_cells:g} cells is longer than the turning circle's diameter "
            f"({2.0 * radius_cells:.3f} cells at {grid.resolution:g} m); use a finer map"
        )
    rs = opts.motion_model == "reeds-shepp"
    nh = opts.n_headings
    limit = int(opts.max_table_mib * 2**20)
    prims = _primitives(
        veh, grid.resolution, nh, opts.n_steer, opts.chord_cells, rs, opts.sample_step_cells, limit
    )
    return prims, footprints_for(veh, grid.resolution, nh, max_bytes=limit), radius_cells


def _body_hits(
    grid: GridMap, veh: Vehicle, fps: OrientedFootprints, x: float, y: float, yaw: float
) -> bool:
    """The exact body test at a world pose (the search's table is slightly conservative, so a pose
    the table finds free is free, and only the others need the exact test)."""
    gx, gy = grid.world_to_grid((x, y))
    if not footprint_collides(
        grid.lethal, float(gx), float(gy), yaw, fps.n_headings, fps.n_sub, fps.start, fps.dx, fps.dy
    ):
        return False
    return body_overlaps_lethal(grid, veh, (x, y, yaw))


def _disc_clear(grid: GridMap, veh: Vehicle, x: float, y: float) -> bool:
    """Whether no lethal or off-map cell meets the square around the body's circumscribed
    circle at ``(x, y)``: then the body is free at every heading (one slice of the map)."""
    rc = grid.metres_to_cells(veh.circumscribed_radius_m)
    gx, gy = (float(v) for v in grid.world_to_grid((x, y)))
    x0, x1 = math.floor(gx - rc), math.floor(gx + rc)
    y0, y1 = math.floor(gy - rc), math.floor(gy + rc)
    if x0 < 0 or y0 < 0 or x1 >= grid.nx or y1 >= grid.ny:
        return False
    return not bool(grid.lethal[y0 : y1 + 1, x0 : x1 + 1].any())


def _check_body_exact(grid: GridMap, veh: Vehicle, p: _Poses, nh: int) -> None:
    """:func:`_check_body` with the exact body test, before any table is built.

    A body that cannot stand at the start or at any goal pose fails here at once, however
    big (the footprint tables of a 100 m body take long to build, and are not needed to say
    it does not fit). The points themselves were checked before (every method's message).
    """
    (sx, sy), (gx, gy) = p.start, p.goal
    if not _disc_clear(grid, veh, sx, sy) and body_overlaps_lethal(grid, veh, (sx, sy, p.yaw)):
        raise StartBlocked(
            f"start: the vehicle footprint at pose {_pose_text(sx, sy, p.yaw)} collides with a "
            "lethal cell or leaves the map"
        )
    if _disc_clear(grid, veh, gx, gy):
        return
    if p.mode == "fixed":
        yaws = [p.goal_yaw]
    elif p.mode == "either":
        yaws = [p.goal_yaw, p.goal_yaw2]
    else:
        yaws = [2.0 * math.pi * k / nh for k in range(nh)]
    if all(body_overlaps_lethal(grid, veh, (gx, gy, yaw)) for yaw in yaws):
        _goal_blocked(p)


def _goal_blocked(p: _Poses) -> None:
    gx, gy = p.goal
    what = {
        "fixed": f"pose {_pose_text(gx, gy, p.goal_yaw)}",
        "either": "both goal headings",
        "any": "every heading",
    }[p.mode]
    raise GoalBlocked(
        f"goal: the vehicle footprint at {format_xy(gx, gy)} collides with a lethal cell or "
        f"leaves the map at {what}"
    )


def _check_body(grid: GridMap, veh: Vehicle, fps: OrientedFootprints, p: _Poses, nh: int) -> None:
    """Raise StartBlocked / GoalBlocked when the body cannot stand at the start / any goal pose."""
    (sx, sy), (gx, gy) = p.start, p.goal
    if _body_hits(grid, veh, fps, sx, sy, p.yaw):
        raise StartBlocked(
            f"start: the vehicle footprint at pose {_pose_text(sx, sy, p.yaw)} collides with a "
            "lethal cell or leaves the map"
        )
    if p.mode == "fixed":
        goal_free = not _body_hits(grid, veh, fps, gx, gy, p.goal_yaw)
    elif p.mode == "either":
        goal_free = not (
            _body_hits(grid, veh, fps, gx, gy, p.goal_yaw)
            and _body_hits(grid, veh, fps, gx, gy, p.goal_yaw2)
        )
    else:
        g_c = grid.world_to_grid(p.goal)
        goal_free = any(
            not footprint_collides(
                grid.lethal,
                float(g_c[0]),
                float(g_c[1]),
                2.0 * math.pi * k / nh,
                fps.n_headings,
                fps.n_sub,
                fps.start,
                fps.dx,
                fps.dy,
            )
            for k in range(nh)
        )
    if not goal_free:
        _goal_blocked(p)


@dataclass(frozen=True)
class _Rotated:
    """The primitives rotated by the start heading's offset ``delta`` from its bin ``k0``."""

    k0: int
    delta: float
    samples: np.ndarray  # (n_headings, P, S, 3) sample poses (dx, dy, yaw)
    dx: np.ndarray  # (n_headings, P) end offsets
    dy: np.ndarray


def _rotate(prims: ArcPrimitives, yaw0: float, nh: int) -> _Rotated:
    """Rotate the primitives so that every node keeps the start's offset (kernel docstring)."""
    D = 2.0 * math.pi / nh
    k0 = math.floor(yaw0 / D + 0.5) % nh
    delta = float(wrap_angle(yaw0 - k0 * D))
    samp = np.array(prims.samples)
    c, s = math.cos(delta), math.sin(delta)
    sx_, sy_ = samp[..., 0].copy(), samp[..., 1].copy()
    samp[..., 0] = c * sx_ - s * sy_
    samp[..., 1] = s * sx_ + c * sy_
    samp[..., 2] = (samp[..., 2] + delta + math.pi) % (2.0 * math.pi) - math.pi
    pdx = np.ascontiguousarray(samp[:, :, -1, 0])
    pdy = np.ascontiguousarray(samp[:, :, -1, 1])
    return _Rotated(k0, delta, samp, pdx, pdy)


@dataclass(frozen=True)
class _GridTerm:
    """Source of the heuristic's grid cost-to-go term (``mode``: 0 none, 1 lazy, 2 full field)."""

    mode: int
    backward: _Backward  # the lazy search (a dummy unless mode 1)
    hcost: np.ndarray
    bmask: np.ndarray
    hfield: np.ndarray


def _grid_term(grid: GridMap, opts: HybridAStarOptions, p: _Poses, ws: Any) -> _GridTerm:
    """The lazy backward search (cached per map and goal), the full field, or nothing."""
    mode = {"none": 0, "lazy": 1, "full": 2, "bounded": 3}[opts.obstacle_heuristic]
    if mode in (1, 3):
        bw = _backward(grid, ws.flat(*p.goal_cell), ws.flat(*p.start_cell))
        return _GridTerm(mode, bw, ws.hcost, ws.mask, np.zeros(1))
    if mode == 2:
        hfield = grid.metres_to_cells(np.ascontiguousarray(cost_to_go(grid, p.goal)).reshape(-1))
    else:
        hfield = np.zeros(1)
    return _GridTerm(mode, _Backward(1, 0, 0), np.zeros(1), np.zeros(1, dtype=np.uint8), hfield)


def _new_time_term(
    grid: GridMap, goal_flat: int, target_flat: int, vehicle: Vehicle, speed: Any, full: bool
) -> _GridTerm:
    """The grid term in seconds: the 8-connected cost-to-go over the least pace per cell."""
    from .terrain_field import terrain_field

    field = terrain_field(grid, vehicle, speed, "time")
    assert field is not None
    ws = workspace(grid)
    pace = min_pace(field)
    h = np.full((ws.H, ws.W), np.inf)
    h[1:-1, 1:-1] = 0.5 * pace
    free = np.zeros((ws.H, ws.W), dtype=np.uint8)
    free[1:-1, 1:-1] = np.isfinite(pace)
    hcost = h.reshape(-1)
    mask = build_move_mask(free.reshape(-1), ws.W, ws.H)
    if full:
        dist = dijkstra_field(hcost, mask, ws.W, goal_flat).reshape(ws.H, ws.W)[1:-1, 1:-1]
        return _GridTerm(
            2, _Backward(1, 0, 0), np.zeros(1), mask, np.ascontiguousarray(dist).reshape(-1)
        )
    return _GridTerm(1, _Backward(ws.H * ws.W, goal_flat, target_flat), hcost, mask, np.zeros(1))


#: Time-objective grid terms by (map, padded goal cell, target, vehicle, speed model, full).
_TIME_TERMS = WorkspaceCache(_new_time_term, size=4, per_thread=True)


def _time_grid_term(
    grid: GridMap, opts: HybridAStarOptions, p: _Poses, ws: Any, field: TerrainField
) -> _GridTerm:
    """:func:`_grid_term` for the time objective (cached per map, goal, vehicle and speed)."""
    if opts.obstacle_heuristic == "none":
        return _grid_term(grid, opts, p, ws)
    full = opts.obstacle_heuristic == "full"
    target = -1 if full else ws.flat(*p.start_cell)
    goal_flat = ws.flat(*p.goal_cell)
    term: _GridTerm = _TIME_TERMS.get(grid, goal_flat, target, field.vehicle, field.speed, full)
    return term


def _terrain_inputs(
    grid: GridMap, prims: ArcPrimitives, rot: _Rotated, field: TerrainField, radius_cells: float
) -> tuple[Any, ...]:
    """The kernel's ``terr`` tuple (:func:`terrapath._core.hybrid_astar.hybrid_search`)."""
    travel = rot.samples[..., 2] + np.where(prims.direction < 0, math.pi, 0.0)[None, :, None]
    pcs = np.ascontiguousarray(np.stack([np.cos(travel), np.sin(travel)], axis=-1))
    pace0 = field.min_pace_s_per_m
    a_lat = field.vehicle.lateral_accel_mps2
    length_m = grid.cells_to_metres(prims.length_cells)
    kappa = np.abs(prims.dyaw) / length_m
    ppace = np.maximum(pace0, np.sqrt(kappa / a_lat))
    if field.objective != "time":
        ppace = np.zeros_like(ppace)
    # the chord arriving at each sample, from the previous one (the primitive's start at j = 0)
    pts = rot.samples[..., :2]
    prev = np.concatenate([np.zeros_like(pts[:, :, :1]), pts[:, :, :-1]], axis=2)
    d = pts - prev
    ccs = np.ascontiguousarray(d / np.maximum(np.hypot(d[..., 0], d[..., 1]), 1e-300)[..., None])
    shot_pace = max(pace0, math.sqrt(1.0 / grid.cells_to_metres(radius_cells) / a_lat))
    scratch = (np.empty(64, dtype=np.int64), np.empty(64, dtype=np.int64), np.empty(64))
    # the ramps from rest at the start and to rest at the goal (time objective): a chord s
    # cells from the point of rest takes at least its time at sqrt(2 a s), which binds within
    # top^2 / (2 a) of it
    ramps = (0.0, 0.0, 0.0, 0.0)
    if field.objective == "time":
        r, top = grid.resolution, field.top_speed_mps
        acc, dec = field.vehicle.accel_mps2, field.vehicle.decel_mps2
        ramps = (
            math.sqrt(2.0 / (acc * r)), math.sqrt(2.0 / (dec * r)),
            top * top / (2.0 * acc * r), top * top / (2.0 * dec * r),
        )  # fmt: skip
    return (
        field.gx, field.gy, field.speed_mps, field.params, pcs, np.ascontiguousarray(ppace), ccs,
        shot_pace, pace0, *scratch, *ramps, float(prims.length_cells[0]),
    )  # fmt: skip


def _goal_tolerance_cells(
    grid: GridMap, opts: HybridAStarOptions, prims: ArcPrimitives, veh: Vehicle
) -> float:
    """``goal_tolerance_m`` in cells; by default half a primitive, at most one cell or half the
    body's length (whichever is larger)."""
    if opts.goal_tolerance_m is not None:
        return float(grid.metres_to_cells(opts.goal_tolerance_m))
    cap = max(1.0, grid.metres_to_cells(0.5 * veh.length_m))
    return min(0.5 * float(prims.length_cells[0]), cap)


def _kernel_params(
    grid: GridMap,
    opts: HybridAStarOptions,
    p: _Poses,
    prims: ArcPrimitives,
    rot: _Rotated,
    radius_cells: float,
    ws: Any,
    term: _GridTerm,
    veh: Vehicle,
) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's scalar parameters ``fp`` (float, ``K.P_*``) and ``ip`` (int, ``K.I_*``)."""
    tol_cells = _goal_tolerance_cells(grid, opts, prims, veh)
    g_c = grid.world_to_grid(p.goal)
    gcx, gcy = p.goal_cell
    minc = grid.min_cost
    fp = np.zeros(K.N_PARAMS)
    fp[K.P_GX], fp[K.P_GY], fp[K.P_GYAW], fp[K.P_GYAW2] = g_c[0], g_c[1], p.goal_yaw, p.goal_yaw2
    fp[K.P_TOL] = tol_cells
    fp[K.P_TOL_YAW] = math.radians(opts.goal_heading_tolerance_deg)
    fp[K.P_RADIUS] = radius_cells
    fp[K.P_MINC] = minc
    fp[K.P_W] = opts.heuristic_weight
    fp[K.P_NONSTRAIGHT] = opts.non_straight_penalty
    fp[K.P_STEERCHANGE] = opts.steer_change_penalty
    fp[K.P_REVERSE] = opts.reverse_penalty
    fp[K.P_GEAR] = grid.metres_to_cells(opts.gear_change_penalty_m) * minc
    fp[K.P_RATIO] = opts.analytic_expansion_ratio
    fp[K.P_MAXLEN] = (
        0.0
        if opts.analytic_max_length_m is None
        else grid.metres_to_cells(opts.analytic_max_length_m)
    )
    fp[K.P_COSTRATIO] = 0.0 if opts.analytic_cost_ratio is None else opts.analytic_cost_ratio
    fp[K.P_H2D_SCALE] = opts.obstacle_heuristic_scale
    fp[K.P_GOAL_OFF] = math.hypot(g_c[0] - (gcx + 0.5), g_c[1] - (gcy + 0.5))
    fp[K.P_STEP] = opts.sample_step_cells
    fp[K.P_DELTA] = rot.delta
    fp[K.P_PRIM_REACH] = float(np.abs(rot.samples[..., :2]).max())
    ip = np.zeros(K.N_IPARAMS, dtype=np.int64)
    ip[K.I_MODE] = {"fixed": 0, "either": 1, "any": 2}[p.mode]
    ip[K.I_RS] = int(opts.motion_model == "reeds-shepp")
    ip[K.I_ANALYTIC] = int(opts.analytic_expansion)
    ip[K.I_H2D] = term.mode
    ip[K.I_W] = ws.W
    ip[K.I_TARGET] = term.backward.target if term.mode in (1, 3) else ws.flat(*p.start_cell)
    ip[K.I_STRAIGHT] = opts.n_steer // 2
    ip[K.I_ALL_WORDS] = int(opts.analytic_all_words)
    ip[K.I_H2D_NEAR] = min(max(_H2D_NEAR, math.ceil(2.0 * radius_cells)), _H2D_NEAR_MAX)
    return fp, ip


# ---------------------------------------------------------------------------- the search
class _Search:
    """One query's search: the kernel's inputs, its growing node/hash/heap arrays and its state.

    :meth:`step` is the ``step`` callback of :func:`~terrapath.search._common.run_chunked`: it
    runs the kernel and grows the arrays whenever the kernel stops with ``GROW``.
    """

    def __init__(
        self,
        grid: GridMap,
        prims: ArcPrimitives,
        rot: _Rotated,
        fps: OrientedFootprints,
        fp: np.ndarray,
        ip: np.ndarray,
        term: _GridTerm,
        ws: Any,
        cap: int = 4096,
        terr: tuple[Any, ...] | None = None,
    ) -> None:
        self.grid, self.fp, self.ip, self.term, self.ws = grid, fp, ip, term, ws
        self.terr = terr  # the kernel's terrain tuple (None: the plain search)
        self.n_primitives = prims.n_primitives
        self.n_headings = prims.n_headings
        # the kernel's inputs that do not change during the query, in its argument order
        self.inputs = (
            grid.cost, grid.lethal, _CLEARANCE.get(grid), rot.dx, rot.dy, prims.dbin, prims.steer_index,
            prims.direction, rot.samples, fps.n_headings, fps.n_sub, fps.start, fps.dx, fps.dy,
            fp, ip, term.hcost, term.bmask, term.hfield,
        )  # fmt: skip
        self.x, self.y, self.g, self.f, self.h = (np.empty(cap) for _ in range(5))
        self.k = np.empty(cap, dtype=np.int64)
        self.parent = np.empty(cap, dtype=np.int32)
        self.prim = np.empty(cap, dtype=np.int32)
        self.closed = np.zeros(cap, dtype=np.uint8)
        self.hkeys, self.hvals = K.hash_new(4 * cap)
        self.heap = heap_new(cap)
        self.bheap = term.backward.heap
        self.state = np.zeros(K.N_STATE, dtype=np.int64)
        self.fstate = np.zeros(K.N_FSTATE)

    def warm_start(self, cell: tuple[int, int], deadline: float | None) -> bool:
        """Run the lazy backward search until ``cell`` is closed, in chunks between clock
        checks; False when ``deadline`` (a ``perf_counter`` time) passed first. Also False
        when the set-up before it already used the time."""
        if deadline is not None and time.perf_counter() >= deadline:
            return False
        if self.term.mode not in (1, 3):
            return True
        bw, ws = self.term.backward, self.ws
        query = ws.flat(*cell)
        minc = float(self.fp[K.P_MINC])
        chunk = 1 << 14
        while True:
            tk = time.perf_counter()
            done, keys, ties, items = K.backward_advance(
                self.term.hcost, self.term.bmask, ws.W, bw.target, minc, bw.bg, bw.bstamp,
                *self.bheap, bw.bstate, query, chunk,
            )  # fmt: skip
            self.bheap = (keys, ties, items)
            if done:
                return True
            if deadline is None:
                chunk = 1 << 22
                continue
            now = time.perf_counter()
            if now >= deadline:
                return False
            rate = chunk / max(now - tk, 1e-6)
            chunk = int(min(max(0.5 * rate * (deadline - now), 1024), 1 << 22))

    def start_heuristic(self, xy: np.ndarray, yaw: float, cell: tuple[int, int]) -> float:
        """Unweighted ``h`` of the start pose (cell units x cost), as the kernel computes it."""
        fp = self.fp
        minc = float(fp[K.P_MINC])  # the least cost per cell unit (or pace, for time)
        h = float(K.curve_heuristic(float(xy[0]), float(xy[1]), yaw, fp, self.ip)) * minc
        if self.term.mode == 0:
            return h
        cx, cy = cell
        if self.term.mode in (1, 3):
            bw, ws = self.term.backward, self.ws
            v, bkeys, bties, bitems = K.backward_value(
                self.term.hcost, self.term.bmask, ws.W, bw.target, minc, bw.bg, bw.bstamp,
                *self.bheap, bw.bstate, ws.flat(cx, cy),
            )  # fmt: skip
            self.bheap = (bkeys, bties, bitems)
        else:
            v = self.term.hfield[cy * self.grid.nx + cx]
        off = math.hypot(xy[0] - (cx + 0.5), xy[1] - (cy + 0.5))
        return max(h, fp[K.P_H2D_SCALE] * float(v) - minc * (off + fp[K.P_GOAL_OFF]))

    def seed(self, xy: np.ndarray, k0: int, h0: float) -> None:
        """Node 0 is the start: open, in the heap and in its bucket."""
        self.x[0], self.y[0], self.k[0], self.g[0], self.h[0] = xy[0], xy[1], k0, 0.0, h0
        self.f[0] = self.fp[K.P_W] * h0
        self.parent[0], self.prim[0], self.closed[0] = -1, -1, 0
        keys, ties, items = self.heap
        keys[0], ties[0], items[0] = self.f[0], 0.0, 0
        st = self.state
        st[K.S_HEAP], st[K.S_NODES], st[K.S_BEST], st[K.S_HASH] = 1, 1, 0, 1
        bucket = (int(xy[1]) * self.grid.nx + int(xy[0])) * self.n_headings + k0
        slot = int(K.hash_slot(self.hkeys, np.int64(bucket)))
        self.hkeys[slot] = bucket
        self.hvals[slot] = 0

    def expansions(self) -> int:
        """Expansions so far."""
        return int(self.state[K.S_EXP])

    def step(self, todo: int) -> bool:
        """Run at most ``todo`` expansions; True when the kernel stopped only at that limit."""
        stop = self.expansions() + todo
        while True:
            bw = self.term.backward
            self.bheap = K.hybrid_search(
                *self.inputs,
                self.x, self.y, self.k, self.g, self.f, self.h, self.parent, self.prim,
                self.closed, self.hkeys, self.hvals, *self.heap,
                bw.bg, bw.bstamp, *self.bheap, bw.bstate,
                self.state, self.fstate, stop - self.expansions(), self.terr,
            )  # fmt: skip
            status = int(self.state[K.S_STATUS])
            if status != K.GROW:
                return status == K.LIMIT
            self._grow()

    def _grow(self) -> None:
        """Double whichever of the node arrays, bucket hash and heap lacks room for a successor set."""
        P, st = self.n_primitives, self.state
        if int(st[K.S_NODES]) + P > len(self.x):
            new = 2 * len(self.x)
            self.x, self.y, self.g, self.f, self.h = (
                np.concatenate([a, np.empty(new - len(a))])
                for a in (self.x, self.y, self.g, self.f, self.h)
            )
            self.k = np.concatenate([self.k, np.empty(new - len(self.k), dtype=np.int64)])
            self.parent = np.concatenate([self.parent, np.empty(new - len(self.parent), np.int32)])
            self.prim = np.concatenate([self.prim, np.empty(new - len(self.prim), np.int32)])
            self.closed = np.concatenate([self.closed, np.zeros(new - len(self.closed), np.uint8)])
        if 2 * (int(st[K.S_HASH]) + P) > len(self.hkeys):
            self.hkeys, self.hvals = K.hash_rehash(self.hkeys, self.hvals, 2 * len(self.hkeys))
        if int(st[K.S_HEAP]) + P + 1 > len(self.heap[0]):
            self.heap = heap_grow(*self.heap, int(st[K.S_HEAP]))

    def finish(self) -> None:
        """Keep the lazy backward search's (possibly grown) heap for the next query."""
        self.term.backward.heap = self.bheap

    def take_incumbent(self) -> None:
        """After a limit: end at the incumbent shot (time objective), if the search has one."""
        st, fs = self.state, self.fstate
        if int(st[K.S_STATUS]) == K.LIMIT and int(st[K.S_INC]) > 0:
            st[K.S_STATUS], st[K.S_FOUND] = K.FOUND, int(st[K.S_INC]) - 1
            st[K.S_REACHED] = K.REACHED_SHOT
            fs[K.F_SHOT_YAW], fs[K.F_SHOT_COST] = fs[K.F_INC_YAW], fs[K.F_INC_SHOT]
            fs[K.F_SHOT_WORD] = fs[K.F_INC_WORD]


# ---------------------------------------------------------------------------- the path
@dataclass(frozen=True)
class _Raw:
    """The unsmoothed path of the search: sampled poses (cells), and what it cost."""

    poses: np.ndarray  # (N, 3) x, y (cells), yaw
    dirs: np.ndarray  # (N,) +1 / -1
    n_search: int  # poses of the primitive chain; the analytic shot (if any) follows
    objective: float  # penalised cost, cells x cost
    curve_cells: float  # exact arc length of primitives plus shot, cells
    shot: bool


def _extract(
    search: _Search,
    prims: ArcPrimitives,
    rot: _Rotated,
    p: _Poses,
    opts: HybridAStarOptions,
    radius_cells: float,
) -> _Raw:
    """The poses to the goal (FOUND) or to the state of least heuristic (TIMEOUT)."""
    st, nh = search.state, opts.n_headings
    found = int(st[K.S_STATUS]) == K.FOUND
    node = int(st[K.S_FOUND]) if found else int(st[K.S_BEST])
    poses, dirs = K.extract_poses(
        search.x, search.y, search.k, search.parent, search.prim, rot.samples, prims.direction,
        node, rot.delta, nh,
    )  # fmt: skip
    objective = float(search.g[node])
    shot = found and int(st[K.S_REACHED]) == K.REACHED_SHOT
    n_search = len(poses)
    curve_cells = (n_search - 1) // rot.samples.shape[2] * float(prims.length_cells[0])
    if shot:
        g_c = search.grid.world_to_grid(p.goal)
        sp, sd, shot_len = K.shot_poses(
            float(search.x[node]),
            float(search.y[node]),
            float(wrap_angle(search.k[node] * (2.0 * math.pi / nh) + rot.delta)),
            float(g_c[0]),
            float(g_c[1]),
            float(search.fstate[K.F_SHOT_YAW]),
            radius_cells,
            opts.sample_step_cells,
            opts.motion_model == "reeds-shepp",
            int(search.fstate[K.F_SHOT_WORD]),
        )
        if n_search == 1:
            dirs[0] = sd[0]
        poses = np.concatenate([poses, sp[1:]])
        dirs = np.concatenate([dirs, sd[1:]])
        objective += float(search.fstate[K.F_SHOT_COST])
        curve_cells += float(shot_len)
    return _Raw(poses, dirs, n_search, objective, curve_cells, shot)


def _world_path(
    grid: GridMap, raw: _Raw, veh: Vehicle, fps: OrientedFootprints, smooth: bool
) -> Path:
    """The path in world metres, its primitive chain smoothed when asked (and long enough).

    The analytic tail is already a shortest bounded-curvature curve and stays as it is (the
    junction pose and its neighbour do not move).
    """
    xy = grid.grid_to_world(raw.poses[:, :2])
    yaw, n = raw.poses[:, 2], raw.n_search
    if not (smooth and n >= 5):
        return Path(xy, yaw, raw.dirs)
    head = smooth_hybrid_path(grid, Path(xy[:n], yaw[:n], raw.dirs[:n]), veh, footprints=fps)
    return Path(np.concatenate([head.xy, xy[n:]]), np.concatenate([head.yaw, yaw[n:]]), raw.dirs)


# ---------------------------------------------------------------------------- helpers
def _vehicle(vehicle: Vehicle | str | None) -> Vehicle:
    veh = as_vehicle(vehicle)  # a preset's name, or InvalidParameter naming the type
    return Vehicle() if veh is None else veh


def _pose_text(x: float, y: float, yaw: float) -> str:
    return f"({format_m(x)} m, {format_m(y)} m, {yaw:.4g} rad)"


def _attitude_ok(grid: GridMap, path: Path, field: TerrainField) -> bool:
    """Whether every pose of ``path`` after the start (its yaw, in its cell) and every chord
    keeps pitch and roll within limits (:func:`first_infeasible_pose`)."""
    c = grid.world_to_grid(path.xy)
    i = first_infeasible_pose(
        field.cost, field.gx, field.gy, field.speed_mps, field.params,
        np.ascontiguousarray(c[:, 0]), np.ascontiguousarray(c[:, 1]),
        np.ascontiguousarray(path.yaw, dtype=np.float64),
        np.ascontiguousarray(path.direction, dtype=np.int8),
    )  # fmt: skip
    return int(i) < 0


def _count_cusps(direction: np.ndarray) -> int:
    return int((np.diff(direction.astype(np.int64)) != 0).sum()) if len(direction) > 1 else 0


#: Chunk schedule under ``max_time_s``: expansions are dear (and dearer near the goal, where shots
#: are tried often), so start small, aim at a quarter of the remaining time and at most double.
_CHUNKS: dict[str, Any] = {
    "first_chunk": 64,
    "min_chunk": 16,
    "max_chunk": 1 << 16,
    "time_share": 0.25,
    "max_growth": 2.0,
}


# ---------------------------------------------------------------------------- adapter
def plan_hybrid_astar(
    grid: GridMap,
    start: PointLike,
    goal: PointLike,
    options: HybridAStarOptions | None = None,
    *,
    heading: float = 0.0,
    goal_heading: float | None = None,
    vehicle: Vehicle | None = None,
    terrain: TerrainField | None = None,
) -> PlanResult:
    """Plan a kinematically feasible path for a car-like vehicle with Hybrid A*.

    Parameters
    ----------
    grid : GridMap
    start, goal : (float, float)
        Rear-axle positions in world metres.
    options : HybridAStarOptions, optional
    heading : float
        Start yaw, radians (CCW from +x).
    goal_heading : float or None
        Goal yaw, radians; ``None`` for any heading (see ``goal_heading_mode``).
    vehicle : Vehicle or str, optional
        Body and steering (default ``Vehicle()``, the report's quad bike); a string names a
        preset (``"car"``).

    Returns
    -------
    PlanResult
        ``path``: sampled poses (world metres, yaw, direction +1/-1 per sample; cusps are
        samples); ``cost`` = ``path_cost(grid, path)``; ``stats``: ``expansions``,
        ``analytic_shot_used``, ``n_cusps``, ``objective`` (penalised search cost, world units),
        ``reached`` ("analytic" / "tolerance"), ``motion_model``, ``goal_heading_mode``,
        ``primitive_length_m``, ``curve_length_m`` (exact arc length of the unsmoothed path:
        primitives plus shot; ``path.length`` is that of the sampled polyline, a little shorter),
        ``shots_tried``, ``heuristic_expansions``, ``turn_radius_m`` (the turning radius
        planned with: the vehicle's, or half of ``chord_cells`` where the cells are too coarse
        for it), ``goal_tolerance_m`` (a path that reaches the goal ends within it) and, on
        TIMEOUT, ``limit`` (with ``setup_s`` when the time ran out before the search began:
        the tables of a new vehicle or map, or the lazy backward search up to the start,
        which runs in chunks against ``max_time_s`` and is kept for the next query).

    Raises
    ------
    StartBlocked, GoalBlocked
        The start (goal) point lies in a lethal cell (every method's message), or the
        vehicle's footprint at the start (goal) pose overlaps a lethal cell or leaves the map;
        the points first, then the bodies, so a lethal goal is named as such whatever the
        start. The bodies are tested exactly before any table is built.
    OutOfBounds
        Start or goal off the map.
    InvalidParameter
        Bad options or vehicle, ``goal_heading_mode="fixed"`` (or ``"either"``) without a goal
        heading, a body more than ``MAX_BODY_CELLS`` (128) cells long or wide on this map
        (:func:`~terrapath.motion.primitives.check_body_cells`), or primitives or a footprint
        table larger than ``max_table_mib`` (both checked before any table is built).
    """
    q = Query.begin("hybrid-astar", grid, options, HybridAStarOptions)
    opts = q.options
    veh = _fit_vehicle(grid, _vehicle(vehicle), opts)  # before any table: the body in cells
    q.stats["turn_radius_m"] = veh.min_turn_radius
    # 1. endpoints (the points, then the exact body), tables, and the body on the tables
    p = _poses(grid, start, goal, heading, goal_heading, opts.goal_heading_mode)
    snap_endpoints(grid, p.start, p.goal)  # a lethal point: every method's message
    _check_body_exact(grid, veh, p, opts.n_headings)
    prims, fps, radius_cells = _tables(grid, veh, opts)
    _check_body(grid, veh, fps, p, opts.n_headings)
    tol_m = float(grid.cells_to_metres(_goal_tolerance_cells(grid, opts, prims, veh)))
    q.stats["goal_tolerance_m"] = tol_m
    q.expect_endpoints(p.start, p.goal, tol_m)
    # 2. the kernel's parameters and the source of the heuristic's grid term
    rot = _rotate(prims, p.yaw, opts.n_headings)
    ws = workspace(grid)
    time_obj = terrain is not None and terrain.objective == "time"
    if time_obj:
        assert terrain is not None
        term = _time_grid_term(grid, opts, p, ws, terrain)
    else:
        term = _grid_term(grid, opts, p, ws)
    fp, ip = _kernel_params(grid, opts, p, prims, rot, radius_cells, ws, term, veh)
    fp[K.P_REACH] = _footprint_reach(fps)
    terr = None
    if terrain is not None:
        terr = _terrain_inputs(grid, prims, rot, terrain, radius_cells)
        q.stats["objective_kind"] = terrain.objective
    if time_obj:
        # Seconds: the heuristic's scale is the least pace; no steering penalties (the
        # curvature speed limit is what a turn costs); reversing and cusps keep theirs.
        pace = terrain.min_pace_s_per_m  # type: ignore[union-attr]
        fp[K.P_MINC] = pace
        fp[K.P_NONSTRAIGHT] = fp[K.P_STEERCHANGE] = 1.0
        fp[K.P_GEAR] = grid.metres_to_cells(opts.gear_change_penalty_m) * pace
        # A shot is an incumbent, not the end: the time heuristic ignores the slope's
        # slowdown, so "cost <= ratio x h" accepted shots far slower than the search's best
        # (module docstring, Time objective); the cost ratio has no use then.
        ip[K.I_INCUMBENT] = 1
        fp[K.P_COSTRATIO] = 0.0
    # 3. seed the start node (an infinite heuristic proves the goal unreachable)
    search = _Search(grid, prims, rot, fps, fp, ip, term, ws, terr=terr)
    s_c = grid.world_to_grid(p.start)
    q.stats.update(
        motion_model=opts.motion_model,
        goal_heading_mode=p.mode,
        primitive_length_m=float(grid.cells_to_metres(float(prims.length_cells[0]))),
        heuristic_weight=opts.heuristic_weight,
        obstacle_heuristic=opts.obstacle_heuristic,
    )
    # The set-up counts against max_time_s: the tables and fields of a new map, and the lazy
    # backward search up to the start (the one lookup that may cross the whole map) in chunks.
    deadline = None if opts.max_time_s is None else q.t0 + opts.max_time_s
    if not search.warm_start(p.start_cell, deadline):
        search.finish()  # keep the backward search's progress for the next query
        return q.timeout(
            0,
            "max_time_s",
            setup_s=q.elapsed_s(),
            heuristic_expansions=int(term.backward.bstate[K.B_EXP]),
        )
    h0 = search.start_heuristic(s_c, p.yaw, p.start_cell)
    if math.isinf(h0):
        search.finish()
        q.stats["expansions"] = 0
        return q.no_path(0, analytic_shot_used=False, n_cusps=0, objective=math.inf)
    search.seed(s_c, rot.k0, h0)
    # 4. search in chunks (so that max_time_s is honoured)
    limit = run_chunked(
        search.step, search.expansions, opts.max_expansions, opts.max_time_s, q.t0, **_CHUNKS
    )
    search.finish()
    if limit is not None:
        search.take_incumbent()  # a limit stopped the search after a shot: that is the path
    expansions = search.expansions()
    q.stats.update(
        expansions=expansions,
        shots_tried=int(search.state[K.S_SHOTS]),
        heuristic_expansions=(int(term.backward.bstate[K.B_EXP]) if term.mode in (1, 3) else 0),
    )
    if int(search.state[K.S_STATUS]) == K.EXHAUSTED:
        return q.no_path(expansions, analytic_shot_used=False, n_cusps=0, objective=math.inf)
    # 5. the path: extracted, smoothed, and its result
    raw = _extract(search, prims, rot, p, opts, radius_cells)
    path = _world_path(grid, raw, veh, fps, opts.smooth)
    if terrain is not None and opts.smooth and not _attitude_ok(grid, path, terrain):
        path = _world_path(grid, raw, veh, fps, False)  # the smoother broke a pitch/roll limit
        q.stats["smoothing_reverted"] = True
    found = int(search.state[K.S_STATUS]) == K.FOUND
    ending: dict[str, Any] = {"limit": limit} if limit is not None else {}
    if found:
        ending["reached"] = "analytic" if raw.shot else "tolerance"
    return q.found(
        Status.APPROXIMATE if found else Status.TIMEOUT,
        path,
        path_cost(grid, path),
        expansions,
        analytic_shot_used=bool(raw.shot),
        n_cusps=_count_cusps(path.direction),
        objective=float(grid.cells_to_metres(raw.objective)),
        curve_length_m=float(grid.cells_to_metres(raw.curve_cells)),
        **ending,
    )
