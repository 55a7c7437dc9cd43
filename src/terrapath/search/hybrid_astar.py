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
integral of DESIGN.md section 2) of the returned, possibly smoothed, path; the penalised objective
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
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from .._core import hybrid_astar as K
from .._core.curves import wrap_angle
from .._core.footprint import footprint_collides
from .._core.heap import heap_grow, heap_new
from ..config import (
    check_finite,
    check_int_range,
    check_optional_positive,
    check_positive,
    check_range,
)
from ..errors import GoalBlocked, InvalidParameter, StartBlocked
from ..maps.grid import GridMap
from ..motion.primitives import ArcPrimitives, arc_primitives, body_overlaps_lethal
from ..motion.vehicle import Vehicle
from ..path.metrics import path_cost
from ..path.path import Path
from ._common import check_point
from .astar import workspace
from .heuristics import cost_to_go
from .hybrid_smoother import footprints_for, smooth_hybrid_path
from .result import PlanResult, Status

__all__ = ["HybridAStarOptions", "plan_hybrid_astar"]

_MODELS = ("dubins", "reeds-shepp")
_GOAL_MODES = ("auto", "fixed", "either", "any")
_H2D = ("lazy", "full", "none")
_UNLIMITED = 1 << 62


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
    obstacle_heuristic : {"lazy", "full", "none"}, default "lazy"
        Grid cost-to-go term of the heuristic: a backward A* from the goal resumed on demand
        (same values as ``cost_to_go``, computed only where the search looks), the full
        ``cost_to_go`` field, or none (curve term only).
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
        heuristic (>= 1); ``None`` accepts any collision-free shot (Dolgov et al.).
    goal_tolerance_m : float or None
        A state within this distance of the goal (and heading tolerance) ends the search;
        ``None``: half a primitive's length.
    goal_heading_tolerance_deg : float, default 5.0
        Heading tolerance of that test, degrees in [0, 180].
    goal_heading_mode : {"auto", "fixed", "either", "any"}, default "auto"
        See the module docstring.
    max_expansions : int or None
        Stop after this many expansions (``Status.TIMEOUT`` with the best partial path).
    max_time_s : float or None
        Same for wall time, seconds.
    smooth : bool, default True
        Smooth the path (:func:`terrapath.search.hybrid_smoother.smooth_hybrid_path`).
    """

    n_headings: int = 72
    n_steer: int = 5
    motion_model: str = "dubins"
    reverse: bool | None = None
    chord_cells: float = math.sqrt(2.0)
    sample_step_cells: float = 0.5
    non_straight_penalty: float = 1.05
    steer_change_penalty: float = 1.05
    reverse_penalty: float = 2.0
    gear_change_penalty_m: float = 3.0
    heuristic_weight: float = 1.5
    obstacle_heuristic: str = "lazy"
    obstacle_heuristic_scale: float = math.cos(math.pi / 8.0)
    analytic_expansion: bool = True
    analytic_expansion_ratio: float = 3.5
    analytic_max_length_m: float | None = None
    analytic_cost_ratio: float | None = 2.0
    goal_tolerance_m: float | None = None
    goal_heading_tolerance_deg: float = 5.0
    goal_heading_mode: str = "auto"
    max_expansions: int | None = None
    max_time_s: float | None = None
    smooth: bool = True

    def __post_init__(self) -> None:
        def setf(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        setf("n_headings", check_int_range("n_headings", self.n_headings, 8, 720))
        n_steer = check_int_range("n_steer", self.n_steer, 3, 101)
        if n_steer % 2 == 0:
            raise InvalidParameter(
                f"n_steer: must be odd (straight included), got {self.n_steer!r}"
            )
        setf("n_steer", n_steer)
        model = self.motion_model
        if not isinstance(model, str) or model.lower() not in _MODELS:
            raise InvalidParameter(
                f"motion_model: must be one of {', '.join(_MODELS)}, got {model!r}"
            )
        model = model.lower()
        if self.reverse is not None:
            if not isinstance(self.reverse, (bool, np.bool_)):
                raise InvalidParameter(f"reverse: must be a bool or None, got {self.reverse!r}")
            want = "reeds-shepp" if self.reverse else "dubins"
            if model != want and self.motion_model != "dubins":
                raise InvalidParameter(
                    f"reverse: {self.reverse!r} contradicts motion_model={self.motion_model!r}"
                )
            model = want
            setf("reverse", bool(self.reverse))
        setf("motion_model", model)
        setf("chord_cells", check_range("chord_cells", self.chord_cells, math.sqrt(2.0) - 1e-12))
        setf(
            "sample_step_cells",
            check_range("sample_step_cells", self.sample_step_cells, 0.01, 10.0),
        )
        for name in (
            "non_straight_penalty",
            "steer_change_penalty",
            "reverse_penalty",
            "heuristic_weight",
        ):
            setf(name, check_range(name, getattr(self, name), 1.0))
        setf(
            "gear_change_penalty_m",
            check_range("gear_change_penalty_m", self.gear_change_penalty_m, 0.0),
        )
        h2d = self.obstacle_heuristic
        if not isinstance(h2d, str) or h2d.lower() not in _H2D:
            raise InvalidParameter(
                f"obstacle_heuristic: must be one of {', '.join(_H2D)}, got {h2d!r}"
            )
        setf("obstacle_heuristic", h2d.lower())
        scale = check_range("obstacle_heuristic_scale", self.obstacle_heuristic_scale, 0.0, 1.0)
        if scale <= 0.0:
            raise InvalidParameter(
                f"obstacle_heuristic_scale: must be in (0, 1], got {self.obstacle_heuristic_scale!r}"
            )
        setf("obstacle_heuristic_scale", scale)
        for name in ("analytic_expansion", "smooth"):
            v = getattr(self, name)
            if not isinstance(v, (bool, np.bool_)):
                raise InvalidParameter(f"{name}: must be a bool, got {v!r}")
            setf(name, bool(v))
        setf(
            "analytic_expansion_ratio",
            check_positive("analytic_expansion_ratio", self.analytic_expansion_ratio),
        )
        setf(
            "analytic_max_length_m",
            check_optional_positive("analytic_max_length_m", self.analytic_max_length_m),
        )
        if self.analytic_cost_ratio is not None:
            setf(
                "analytic_cost_ratio",
                check_range("analytic_cost_ratio", self.analytic_cost_ratio, 1.0),
            )
        setf("goal_tolerance_m", check_optional_positive("goal_tolerance_m", self.goal_tolerance_m))
        setf(
            "goal_heading_tolerance_deg",
            check_range("goal_heading_tolerance_deg", self.goal_heading_tolerance_deg, 0.0, 180.0),
        )
        mode = self.goal_heading_mode
        if not isinstance(mode, str) or mode.lower() not in _GOAL_MODES:
            raise InvalidParameter(
                f"goal_heading_mode: must be one of {', '.join(_GOAL_MODES)}, got {mode!r}"
            )
        setf("goal_heading_mode", mode.lower())
        if self.max_expansions is not None:
            setf("max_expansions", check_int_range("max_expansions", self.max_expansions, 1))
        setf("max_time_s", check_optional_positive("max_time_s", self.max_time_s))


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
) -> ArcPrimitives:
    return arc_primitives(
        vehicle, resolution, n_headings, n_steer, chord, reverse, sample_step_cells=step
    )


class _Backward:
    """State of the lazy backward A* from one goal cell on one map (padded arrays)."""

    __slots__ = ("bg", "bstamp", "bstate", "goal", "grid", "heap", "target")

    def __init__(self, grid: GridMap, goal_flat: int, target_flat: int, n: int) -> None:
        self.grid = grid
        self.goal = goal_flat
        self.target = target_flat
        # untouched pages of np.empty / np.zeros cost no memory: a short search on a big map stays small
        self.bg = np.empty(n, dtype=np.float64)
        self.bstamp = np.zeros(n, dtype=np.uint8)
        keys, ties, items = heap_new(4096)
        self.bg[goal_flat] = 0.0
        self.bstamp[goal_flat] = 1
        keys[0], ties[0], items[0] = 0.0, 0.0, goal_flat
        self.heap = (keys, ties, items)
        self.bstate = np.array([1, K.RUNNING, 0], dtype=np.int64)


_BACKWARD: list[_Backward] = []
_BACKWARD_SIZE = 4


def _backward(grid: GridMap, goal_flat: int, target_flat: int, n: int) -> _Backward:
    for i, b in enumerate(_BACKWARD):
        if b.grid is grid and b.goal == goal_flat:
            if i:
                _BACKWARD.insert(0, _BACKWARD.pop(i))
            return b
    b = _Backward(grid, goal_flat, target_flat, n)
    _BACKWARD.insert(0, b)
    del _BACKWARD[_BACKWARD_SIZE:]
    return b


# ---------------------------------------------------------------------------- helpers
def _heading(value: Any, name: str) -> float:
    v = check_finite(name, value)
    return float(wrap_angle(v))


def _pose_text(x: float, y: float, yaw: float) -> str:
    return f"({x:g}, {y:g}, {yaw:.4g} rad)"


def _count_cusps(direction: np.ndarray) -> int:
    return int((np.diff(direction.astype(np.int64)) != 0).sum()) if len(direction) > 1 else 0


# ---------------------------------------------------------------------------- adapter
def plan_hybrid_astar(
    grid: GridMap,
    start: Any,
    goal: Any,
    options: HybridAStarOptions | None = None,
    *,
    heading: float = 0.0,
    goal_heading: float | None = None,
    vehicle: Vehicle | None = None,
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
    vehicle : Vehicle, optional
        Body and steering (default ``Vehicle()``, the report's quad bike).

    Returns
    -------
    PlanResult
        ``path``: sampled poses (world metres, yaw, direction +1/-1 per sample; cusps are
        samples); ``cost`` = ``path_cost(grid, path)``; ``stats``: ``expansions``,
        ``analytic_shot_used``, ``n_cusps``, ``objective`` (penalised search cost, world units),
        ``reached`` ("analytic" / "tolerance"), ``motion_model``, ``goal_heading_mode``,
        ``primitive_length_m``, ``curve_length_m`` (exact arc length of the unsmoothed path:
        primitives plus shot; ``path.length`` is that of the sampled polyline, a little shorter),
        ``shots_tried``, ``heuristic_expansions`` and, on TIMEOUT, ``limit``.

    Raises
    ------
    StartBlocked, GoalBlocked
        The vehicle's footprint at the start (goal) pose overlaps a lethal cell or leaves the map.
    OutOfBounds
        Start or goal off the map.
    InvalidParameter
        Bad options, vehicle or headings (e.g. ``goal_heading_mode="fixed"`` without a heading).
    """
    t0 = time.perf_counter()
    opts = options if options is not None else HybridAStarOptions()
    if not isinstance(opts, HybridAStarOptions):
        raise InvalidParameter(f"options: must be a HybridAStarOptions, got {type(opts).__name__}")
    if not isinstance(grid, GridMap):
        raise InvalidParameter(f"grid: must be a GridMap, got {type(grid).__name__}")
    veh = Vehicle() if vehicle is None else vehicle
    if not isinstance(veh, Vehicle):
        raise InvalidParameter(f"vehicle: must be a Vehicle, got {type(veh).__name__}")
    sxy = check_point(start, "start")
    gxy = check_point(goal, "goal")
    grid.world_to_cell(*sxy, what="start")
    gcell = grid.world_to_cell(*gxy, what="goal")
    yaw0 = _heading(heading, "heading")
    mode = opts.goal_heading_mode
    if mode == "auto":
        mode = "any" if goal_heading is None else "fixed"
    if mode in ("fixed", "either") and goal_heading is None:
        raise InvalidParameter(
            f"goal_heading: goal_heading_mode={mode!r} needs a goal heading, got None"
        )
    gyaw = _heading(goal_heading, "goal_heading") if goal_heading is not None else 0.0
    gyaw2 = float(wrap_angle(gyaw + math.pi))
    rs = opts.motion_model == "reeds-shepp"
    nh = opts.n_headings
    res_m = grid.resolution

    radius_cells = grid.metres_to_cells(veh.min_turn_radius)
    if 2.0 * radius_cells < opts.chord_cells:
        raise InvalidParameter(
            f"chord_cells: {opts.chord_cells:g} cells is longer than the turning circle's diameter "
            f"({2.0 * radius_cells:.3f} cells at {res_m:g} m); use a finer map"
        )
    prims = _primitives(veh, res_m, nh, opts.n_steer, opts.chord_cells, rs, opts.sample_step_cells)
    fps = footprints_for(veh, res_m, nh)

    # start and goal: the exact body test (the search's own table is slightly conservative, so a
    # pose the table finds free is free, and only the others need the exact test)
    def body_hits(x: float, y: float, yaw: float) -> bool:
        gx_, gy_ = grid.world_to_grid((x, y))
        if not footprint_collides(
            grid.lethal,
            float(gx_),
            float(gy_),
            yaw,
            fps.n_headings,
            fps.n_sub,
            fps.start,
            fps.dx,
            fps.dy,
        ):
            return False
        return body_overlaps_lethal(grid, veh, (x, y, yaw))

    if body_hits(sxy[0], sxy[1], yaw0):
        raise StartBlocked(
            f"start: the vehicle footprint at pose {_pose_text(sxy[0], sxy[1], yaw0)} collides with a "
            "lethal cell or leaves the map"
        )
    if mode == "fixed":
        goal_free = not body_hits(gxy[0], gxy[1], gyaw)
    elif mode == "either":
        goal_free = not (body_hits(gxy[0], gxy[1], gyaw) and body_hits(gxy[0], gxy[1], gyaw2))
    else:
        g_c = grid.world_to_grid(gxy)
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
        what = {
            "fixed": f"pose {_pose_text(gxy[0], gxy[1], gyaw)}",
            "either": "both goal headings",
            "any": "every heading",
        }[mode]
        raise GoalBlocked(
            f"goal: the vehicle footprint at ({gxy[0]:g}, {gxy[1]:g}) m collides with a lethal cell or "
            f"leaves the map at {what}"
        )

    # primitives rotated by the start heading's offset from its bin centre (kernel docstring)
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
    P = prims.n_primitives
    length_cells = float(prims.length_cells[0])

    s_c = grid.world_to_grid(sxy)
    g_c = grid.world_to_grid(gxy)
    minc = grid.min_cost
    tol_cells = (
        0.5 * length_cells
        if opts.goal_tolerance_m is None
        else grid.metres_to_cells(opts.goal_tolerance_m)
    )
    fp = np.zeros(K.N_PARAMS)
    fp[K.P_GX], fp[K.P_GY], fp[K.P_GYAW], fp[K.P_GYAW2] = g_c[0], g_c[1], gyaw, gyaw2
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
    fp[K.P_GOAL_OFF] = math.hypot(g_c[0] - (gcell[0] + 0.5), g_c[1] - (gcell[1] + 0.5))
    fp[K.P_STEP] = opts.sample_step_cells
    fp[K.P_DELTA] = delta

    ws = workspace(grid)
    scell = grid.world_to_cell(*sxy, what="start")
    h2d_mode = {"none": 0, "lazy": 1, "full": 2}[opts.obstacle_heuristic]
    ip = np.zeros(K.N_IPARAMS, dtype=np.int64)
    ip[K.I_MODE] = {"fixed": 0, "either": 1, "any": 2}[mode]
    ip[K.I_RS] = int(rs)
    ip[K.I_ANALYTIC] = int(opts.analytic_expansion)
    ip[K.I_H2D] = h2d_mode
    ip[K.I_W] = ws.W
    ip[K.I_TARGET] = ws.flat(*scell)
    ip[K.I_STRAIGHT] = opts.n_steer // 2

    if h2d_mode == 1:
        bw = _backward(grid, ws.flat(*gcell), ws.flat(*scell), ws.H * ws.W)
        hfield = np.zeros(1)
        hcost, bmask = ws.hcost, ws.mask
    else:
        bw = _Backward(grid, 0, 0, 1)
        hcost, bmask = np.zeros(1), np.zeros(1, dtype=np.uint8)
        if h2d_mode == 2:
            hfield = np.ascontiguousarray(cost_to_go(grid, gxy)).reshape(-1) / res_m
        else:
            hfield = np.zeros(1)
    ip[K.I_TARGET] = bw.target if h2d_mode == 1 else ip[K.I_TARGET]

    # nodes, buckets, open list
    cap = 4096
    nxs, nys, ngs, nfs, nhs = (np.empty(cap) for _ in range(5))
    nks = np.empty(cap, dtype=np.int64)
    npar = np.empty(cap, dtype=np.int32)
    nprim = np.empty(cap, dtype=np.int32)
    nclosed = np.zeros(cap, dtype=np.uint8)
    hkeys, hvals = K.hash_new(4 * cap)
    keys, ties, items = heap_new(cap)
    bkeys, bties, bitems = bw.heap

    # the start node
    cost2 = grid.cost
    h0 = float(K._h_curve(float(s_c[0]), float(s_c[1]), yaw0, fp, ip)) * minc
    if h2d_mode:
        sc0, sc1 = scell
        if h2d_mode == 1:
            v, bkeys, bties, bitems = K.backward_value(
                hcost,
                bmask,
                ws.W,
                bw.target,
                minc,
                bw.bg,
                bw.bstamp,
                bkeys,
                bties,
                bitems,
                bw.bstate,
                ws.flat(sc0, sc1),
            )
        else:
            v = hfield[sc1 * grid.nx + sc0]
        off = math.hypot(s_c[0] - (sc0 + 0.5), s_c[1] - (sc1 + 0.5))
        h0 = max(h0, opts.obstacle_heuristic_scale * float(v) - minc * (off + fp[K.P_GOAL_OFF]))
    nxs[0], nys[0], nks[0], ngs[0], nhs[0] = s_c[0], s_c[1], k0, 0.0, h0
    nfs[0] = opts.heuristic_weight * h0
    npar[0], nprim[0], nclosed[0] = -1, -1, 0
    state = np.zeros(K.N_STATE, dtype=np.int64)
    fstate = np.zeros(K.N_FSTATE)
    stats: dict[str, Any] = {
        "motion_model": opts.motion_model,
        "goal_heading_mode": mode,
        "primitive_length_m": float(grid.cells_to_metres(length_cells)),
        "heuristic_weight": opts.heuristic_weight,
        "obstacle_heuristic": opts.obstacle_heuristic,
    }
    if math.isinf(h0):
        bw.heap = (bkeys, bties, bitems)
        stats.update(expansions=0, analytic_shot_used=False, n_cusps=0, objective=math.inf)
        return PlanResult(
            Status.NO_PATH,
            None,
            math.inf,
            math.inf,
            0,
            time.perf_counter() - t0,
            "hybrid-astar",
            stats,
        )
    keys[0], ties[0], items[0] = nfs[0], 0.0, 0
    state[K.S_HEAP], state[K.S_NODES], state[K.S_BEST], state[K.S_HASH] = 1, 1, 0, 1
    slot = int(K._slot(hkeys, np.int64((int(s_c[1]) * grid.nx + int(s_c[0])) * nh + k0)))
    hkeys[slot] = (int(s_c[1]) * grid.nx + int(s_c[0])) * nh + k0
    hvals[slot] = 0

    max_exp = opts.max_expansions if opts.max_expansions is not None else _UNLIMITED
    deadline = None if opts.max_time_s is None else t0 + opts.max_time_s
    chunk = 64
    limit_hit = None
    while True:
        todo = max_exp - int(state[K.S_EXP])
        if deadline is not None:
            todo = min(todo, chunk)
        tk = time.perf_counter()
        exp_before = int(state[K.S_EXP])
        bkeys, bties, bitems = K.hybrid_search(
            cost2,
            grid.lethal,
            pdx,
            pdy,
            prims.dbin,
            prims.steer_index,
            prims.direction,
            samp,
            fps.n_headings,
            fps.n_sub,
            fps.start,
            fps.dx,
            fps.dy,
            fp,
            ip,
            hcost,
            bmask,
            hfield,
            nxs,
            nys,
            nks,
            ngs,
            nfs,
            nhs,
            npar,
            nprim,
            nclosed,
            hkeys,
            hvals,
            keys,
            ties,
            items,
            bw.bg,
            bw.bstamp,
            bkeys,
            bties,
            bitems,
            bw.bstate,
            state,
            fstate,
            todo,
        )
        st = int(state[K.S_STATUS])
        if st == K.GROW:
            n_nodes = int(state[K.S_NODES])
            if n_nodes + P > len(nxs):
                new = 2 * len(nxs)
                nxs, nys, ngs, nfs, nhs = (
                    np.concatenate([a, np.empty(new - len(a))]) for a in (nxs, nys, ngs, nfs, nhs)
                )
                nks = np.concatenate([nks, np.empty(new - len(nks), dtype=np.int64)])
                npar = np.concatenate([npar, np.empty(new - len(npar), dtype=np.int32)])
                nprim = np.concatenate([nprim, np.empty(new - len(nprim), dtype=np.int32)])
                nclosed = np.concatenate([nclosed, np.zeros(new - len(nclosed), dtype=np.uint8)])
            if 2 * (int(state[K.S_HASH]) + P) > len(hkeys):
                hkeys, hvals = K.hash_rehash(hkeys, hvals, 2 * len(hkeys))
            if int(state[K.S_HEAP]) + P + 1 > len(keys):
                keys, ties, items = heap_grow(keys, ties, items, int(state[K.S_HEAP]))
            continue
        if st != K.LIMIT:
            break
        if state[K.S_EXP] >= max_exp:
            limit_hit = "max_expansions"
            break
        now = time.perf_counter()
        if deadline is not None and now >= deadline:
            limit_hit = "max_time_s"
            break
        if deadline is not None:
            # aim the next chunk at a quarter of the remaining time at the measured rate, growing
            # at most twofold (expansions get dearer near the goal, where shots are tried often)
            done = max(int(state[K.S_EXP]) - exp_before, 1)
            rate = done / max(now - tk, 1e-6)
            chunk = int(min(max(rate * (deadline - now) * 0.25, 16), 2 * chunk, 1 << 16))
    bw.heap = (bkeys, bties, bitems)
    expansions = int(state[K.S_EXP])
    stats["expansions"] = expansions
    stats["shots_tried"] = int(state[K.S_SHOTS])
    stats["heuristic_expansions"] = int(bw.bstate[K.B_EXP]) if h2d_mode == 1 else 0
    if st == K.EXHAUSTED:
        stats.update(analytic_shot_used=False, n_cusps=0, objective=math.inf)
        return PlanResult(
            Status.NO_PATH,
            None,
            math.inf,
            math.inf,
            expansions,
            time.perf_counter() - t0,
            "hybrid-astar",
            stats,
        )
    found = st == K.FOUND
    node = int(state[K.S_FOUND]) if found else int(state[K.S_BEST])
    poses, dirs = K.extract_poses(
        nxs, nys, nks, npar, nprim, samp, prims.direction, node, delta, nh
    )
    objective = float(ngs[node])
    shot = found and int(state[K.S_REACHED]) == K.REACHED_SHOT
    n_search = len(poses)
    curve_cells = (n_search - 1) // samp.shape[2] * length_cells
    if shot:
        sp, sd, shot_len = K.shot_poses(
            float(nxs[node]),
            float(nys[node]),
            float(wrap_angle(nks[node] * D + delta)),
            float(g_c[0]),
            float(g_c[1]),
            float(fstate[K.F_SHOT_YAW]),
            radius_cells,
            opts.sample_step_cells,
            rs,
        )
        if n_search == 1:
            dirs[0] = sd[0]
        poses = np.concatenate([poses, sp[1:]])
        dirs = np.concatenate([dirs, sd[1:]])
        objective += float(fstate[K.F_SHOT_COST])
        curve_cells += float(shot_len)
    xy = grid.grid_to_world(poses[:, :2])
    path = Path(xy, poses[:, 2], dirs)
    if opts.smooth and n_search >= 5:
        # the primitive chain is smoothed; the analytic tail is already a shortest bounded-curvature
        # curve and stays as it is (the junction pose and its neighbour do not move)
        head = smooth_hybrid_path(
            grid, Path(xy[:n_search], poses[:n_search, 2], dirs[:n_search]), veh, footprints=fps
        )
        path = Path(
            np.concatenate([head.xy, xy[n_search:]]),
            np.concatenate([head.yaw, poses[n_search:, 2]]),
            dirs,
        )
    stats["analytic_shot_used"] = bool(shot)
    stats["n_cusps"] = _count_cusps(path.direction)
    stats["objective"] = float(grid.cells_to_metres(objective))
    stats["curve_length_m"] = float(grid.cells_to_metres(curve_cells))
    if found:
        status = Status.APPROXIMATE
        stats["reached"] = "analytic" if shot else "tolerance"
    else:
        status = Status.TIMEOUT
        stats["limit"] = limit_hit
    return PlanResult(
        status,
        path,
        path_cost(grid, path),
        path.length,
        expansions,
        time.perf_counter() - t0,
        "hybrid-astar",
        stats,
    )
