"""Re-planners used while driving: ``local`` (the report's update_path), ``full``, ``incremental``.

Every re-planner plans on the *planning map*: the known map inflated by a safety radius
(:class:`PlanningMap`; the vehicle's inscribed radius plus a tracking margin for point-robot
methods, the margin alone for car-like ones), kept up to date cell by cell as the sensor reports
changes. It only uses the public planners: :func:`terrapath.search.planner.plan` and
:class:`terrapath.search.dstar_lite.IncrementalPlanner`.

* ``local`` -- the report's ``update_path`` / ``obstacle_scan``: scan the path ahead for the first
  blocked point (entry) and the first free point after it (exit), re-plan from a point
  ``buffer_nodes`` nodes before the entry to one ``buffer_nodes`` after the exit (nodes are path
  waypoints one cell apart, so the buffer is ``buffer_nodes x resolution`` metres of path), or to
  the goal when that point is within ``goal_nodes`` nodes of it, and splice the new section in.
  A spliced section is part of the path like any other, so it is re-planned again when a later
  obstacle blocks it (the report's Figure 14 c). When the vehicle is already inside the buffer,
  the section starts at the vehicle's pose. A local failure falls back to a full re-plan.
* ``full`` -- re-plan from the vehicle's pose to the goal.
* ``incremental`` -- D* Lite / incremental Field D* from the vehicle's pose, fed the changed cells.

Car-like methods (``steering-lattice``, ``hybrid-astar``) get the start heading (the vehicle's
yaw, or the path's heading at the buffer point) and, for a local section, the path's heading at
the re-entry point as the goal heading.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config import options_from
from ..errors import GoalBlocked, OutOfBounds, StartBlocked, TerrapathError
from ..maps.costmap import inflate
from ..maps.grid import GridMap
from ..path.metrics import first_blocked
from ..search.planner import plan
from ..search.registry import CAR_LIKE_METHODS, get_method
from ..types import PointLike
from .failure import FailureKind, ReplanFailure
from .options import ReplanOptions, check_replanner
from .tracker import TrackPath

if TYPE_CHECKING:
    from ..scenarios.loader import Scenario

__all__ = [
    "FullReplanner",
    "IncrementalReplanner",
    "LocalReplanner",
    "PlanningMap",
    "ReplanJob",
    "ReplanOutcome",
    "find_blocked",
    "make_replanner",
    "same_section",
]


# ---------------------------------------------------------------------- the planning map
class PlanningMap:
    """The known map inflated by ``radius_m``, updated incrementally.

    Cells within ``radius_m`` plus one cell of the goal keep their known cost (unless known
    lethal), so that an obstacle seen beside the goal does not close it by inflation alone.

    Parameters
    ----------
    grid : GridMap
        Geometry (and the known map at the start).
    known_cost : ndarray (ny, nx)
        The known cost per metre (``inf`` lethal); the array is read, not kept.
    radius_m : float
        Inflation radius, metres (>= 0).
    goal_xy : (float, float)
    """

    def __init__(
        self, grid: GridMap, known_cost: np.ndarray, radius_m: float, goal_xy: tuple[float, float]
    ) -> None:
        self.geometry = grid
        self.radius_m = float(radius_m)
        self.known = np.array(known_cost, dtype=np.float64)
        self._pad = math.ceil(grid.metres_to_cells(self.radius_m)) + 1
        self._goal_disc = self.disc(goal_xy)
        self.cost = self._inflate_window(0, grid.ny, 0, grid.nx)
        self.lethal = np.isinf(self.cost)

    def disc(self, xy: tuple[float, float]) -> tuple[slice, slice, np.ndarray]:
        """Window and mask of the cells whose centre is within ``radius_m`` + 1 cell of ``xy``."""
        g = self.geometry
        gx, gy = g.world_to_grid(xy)
        r = g.metres_to_cells(self.radius_m) + 1.0
        x0, x1 = max(0, math.floor(gx - r)), min(g.nx, math.floor(gx + r) + 1)
        y0, y1 = max(0, math.floor(gy - r)), min(g.ny, math.floor(gy + r) + 1)
        ix = np.arange(x0, x1) + 0.5 - gx
        iy = np.arange(y0, y1) + 0.5 - gy
        mask = ix[None, :] ** 2 + iy[:, None] ** 2 <= r * r
        return slice(y0, y1), slice(x0, x1), mask

    def _restore(
        self,
        cost: np.ndarray,
        disc: tuple[slice, slice, np.ndarray],
        known: np.ndarray,
        y0: int = 0,
        x0: int = 0,
    ) -> None:
        """Put known (finite) costs back inside ``disc`` on ``cost``, a window at ``(y0, x0)``."""
        ys, xs, mask = disc
        ny, nx = cost.shape
        a, b = max(ys.start, y0), min(ys.stop, y0 + ny)
        c, d = max(xs.start, x0), min(xs.stop, x0 + nx)
        if a >= b or c >= d:
            return
        m = mask[a - ys.start : b - ys.start, c - xs.start : d - xs.start]
        k = known[a:b, c:d]
        sub = cost[a - y0 : b - y0, c - x0 : d - x0]
        sub[m] = k[m]

    def _inflate_window(self, y0: int, y1: int, x0: int, x1: int) -> np.ndarray:
        """Planning cost on rows ``y0:y1``, columns ``x0:x1`` (from a padded window)."""
        g, p = self.geometry, self._pad
        a, b = max(0, y0 - p), min(g.ny, y1 + p)
        c, d = max(0, x0 - p), min(g.nx, x1 + p)
        # The map border counts as an obstacle: a ring of lethal cells outside the map keeps
        # planned paths (and so the body) on the map.
        ps, pn, pw, pe = int(a == 0), int(b == g.ny), int(c == 0), int(d == g.nx)
        sub = np.pad(self.known[a:b, c:d], ((ps, pn), (pw, pe)), constant_values=np.inf)
        a1, c1 = a - ps, c - pw
        infl = inflate(GridMap(sub, resolution=g.resolution), self.radius_m).cost
        out = np.array(infl[y0 - a1 : y1 - a1, x0 - c1 : x1 - c1])
        self._restore(out, self._goal_disc, self.known, y0, x0)
        return out

    def apply(self, cells: np.ndarray, costs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Apply known-map changes; return the planning cells ``(K, 2)`` and costs that changed."""
        if len(cells) == 0:
            return np.zeros((0, 2), np.int64), np.zeros(0)
        self.known[cells[:, 1], cells[:, 0]] = costs
        g, p = self.geometry, self._pad
        x0, x1 = max(0, int(cells[:, 0].min()) - p), min(g.nx, int(cells[:, 0].max()) + p + 1)
        y0, y1 = max(0, int(cells[:, 1].min()) - p), min(g.ny, int(cells[:, 1].max()) + p + 1)
        new = self._inflate_window(y0, y1, x0, x1)
        old = self.cost[y0:y1, x0:x1]
        diff = ~((new == old) | (np.isinf(new) & np.isinf(old)))
        if not diff.any():
            return np.zeros((0, 2), np.int64), np.zeros(0)
        jy, jx = np.nonzero(diff)
        old[diff] = new[diff]
        self.lethal[y0:y1, x0:x1] = np.isinf(old)
        return np.stack([jx + x0, jy + y0], axis=-1).astype(np.int64), new[diff]

    def grid(self) -> GridMap:
        """The planning map now, as a :class:`GridMap` (a snapshot)."""
        return self.geometry.with_cost(self.cost)

    def snapshot(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the planning and known cost arrays (for a re-plan in another thread)."""
        return self.cost.copy(), self.known.copy()

    def grid_from(
        self,
        snapshot: tuple[np.ndarray, np.ndarray],
        start_xy: PointLike | None = None,
        start_yaw: float | None = None,
        turn_radius_m: float = 0.0,
    ) -> GridMap:
        """A planning :class:`GridMap` from a snapshot, with the start's disc back at known costs.

        The vehicle may stand within the inflation radius of an obstacle (it saw the obstacle
        late, or started there); the cells around it that are known free stay usable. With
        ``start_yaw`` and ``turn_radius_m`` the start's :meth:`kinematic_mask` is made lethal.
        """
        cost, known = snapshot
        if start_xy is not None:
            cost = cost.copy()
            self._restore(cost, self.disc((float(start_xy[0]), float(start_xy[1]))), known)
            if start_yaw is not None and turn_radius_m > 0.0:
                cells = self.kinematic_mask(start_xy, start_yaw, turn_radius_m)
                cost[cells[:, 1], cells[:, 0]] = np.inf
        return self.geometry.with_cost(cost)

    def kinematic_mask(self, xy: PointLike, yaw: float, turn_radius_m: float) -> np.ndarray:
        """Cells ``(K, 2)`` a car at ``(xy, yaw)`` cannot drive to directly.

        A point-robot planner ignores the heading, so from a moving vehicle it may return a path
        that turns on the spot. Blocking, for that one query, the cells whose centre lies inside
        either turning circle (radius ``turn_radius_m``, tangent to the heading at ``xy``) or
        behind the vehicle within that radius makes the path leave ahead and turn no tighter
        than the vehicle can, approximately. The start's own cell is never blocked.
        """
        g = self.geometry
        x, y = float(xy[0]), float(xy[1])
        r = turn_radius_m
        gx, gy = g.world_to_grid((x, y))
        rc = g.metres_to_cells(2.0 * r) + 1.0
        x0, x1 = max(0, math.floor(gx - rc)), min(g.nx, math.floor(gx + rc) + 1)
        y0, y1 = max(0, math.floor(gy - rc)), min(g.ny, math.floor(gy + rc) + 1)
        ix, iy = np.meshgrid(np.arange(x0, x1), np.arange(y0, y1))
        cx, cy = g.cells_to_world(ix, iy)[..., 0], g.cells_to_world(ix, iy)[..., 1]
        c, s = math.cos(yaw), math.sin(yaw)
        fwd = (cx - x) * c + (cy - y) * s
        left = -(cx - x) * s + (cy - y) * c
        in_left = fwd**2 + (left - r) ** 2 < r * r
        in_right = fwd**2 + (left + r) ** 2 < r * r
        behind = (fwd < -0.5 * g.resolution) & (fwd**2 + left**2 < r * r)
        mask = in_left | in_right | behind
        sx, sy = g.world_to_cells((x, y))
        mask &= ~((ix == sx) & (iy == sy))
        return np.stack([ix[mask], iy[mask]], axis=-1).astype(np.int64)


def find_blocked(
    path: TrackPath,
    s_from: float,
    lethal: np.ndarray,
    grid: GridMap,
    known_lethal: np.ndarray,
    exempt_xy: tuple[float, float],
    exempt_radius_m: float,
) -> tuple[float, float | None] | None:
    """The first blocked stretch of ``path`` after arc length ``s_from`` (the report's obstacle_scan).

    "Blocked" is decided by :func:`terrapath.path.metrics.first_blocked` on the planning map:
    the rule of ``path_cost`` (docs/conventions.md, Cost), so a path the planner returned as
    finite on that map is not blocked here, an edge beside one lethal cell included. The
    vehicle's own surroundings are exempt as they are for planning
    (:meth:`PlanningMap.grid_from`): known-free cells whose centre lies within
    ``exempt_radius_m`` of ``exempt_xy`` count as free even where the inflation made them lethal.

    Parameters
    ----------
    path : TrackPath
    s_from : float
        Arc length (metres) from which to look: the vehicle's progress.
    lethal : ndarray (ny, nx)
        The planning map: its float64 costs (``inf`` lethal, :attr:`PlanningMap.cost`) or its
        boolean lethal mask.
    grid : GridMap
        The map's geometry.
    known_lethal : ndarray of bool (ny, nx)
        Lethal cells of the known (not inflated) map.
    exempt_xy : (float, float)
    exempt_radius_m : float

    Returns
    -------
    (s_in, s_out) or None
        Arc lengths (metres) where the path enters the blocked part and where it is free again
        (``s_out`` None when it stays blocked to the end); None when the path ahead is clear.
    """
    if s_from >= path.length:
        return None
    cost = _exempt_surroundings(lethal, grid, known_lethal, exempt_xy, exempt_radius_m)
    return first_blocked(grid, path.xy, s_from, cost=cost, arc_length=path.s)


def _exempt_surroundings(
    lethal: np.ndarray,
    grid: GridMap,
    known_lethal: np.ndarray,
    xy: tuple[float, float],
    radius_m: float,
) -> np.ndarray:
    """``lethal`` (costs or mask) with the known-free cells whose centre is within ``radius_m`` of
    ``xy`` made free: the array itself if there are none, else a copy."""
    gx, gy = grid.world_to_grid(xy)
    r = grid.metres_to_cells(radius_m)
    x0, x1 = max(0, math.floor(gx - r)), min(grid.nx, math.floor(gx + r) + 1)
    y0, y1 = max(0, math.floor(gy - r)), min(grid.ny, math.floor(gy + r) + 1)
    if x0 >= x1 or y0 >= y1:
        return lethal
    ix = np.arange(x0, x1) + 0.5 - gx
    iy = np.arange(y0, y1) + 0.5 - gy
    win = lethal[y0:y1, x0:x1]
    win_lethal = win if win.dtype == np.bool_ else np.isinf(win)
    free = win_lethal & ~known_lethal[y0:y1, x0:x1]
    free &= ix[None, :] ** 2 + iy[:, None] ** 2 <= r * r
    if not free.any():
        return lethal
    out = np.array(lethal)
    out[y0:y1, x0:x1][free] = False if out.dtype == np.bool_ else 1.0
    return out


# ---------------------------------------------------------------------- jobs and outcomes
@dataclass
class ReplanJob:
    """Everything a re-plan needs, frozen at request time (it may run in a worker thread).

    Attributes
    ----------
    reason : str
        ``"blocked"`` (the local re-planner re-plans the blocked section), or another request
        (``"retry"`` after a rejected path, ``"off-course"``...: a full re-plan for ``local``).
    pose : (float, float, float)
        Vehicle rear-axle pose at the request.
    path : TrackPath
        The path being followed.
    s_vehicle : float
        Progress along it, metres.
    blocked : (float, float or None) or None
        The blocked stretch (``find_blocked``).
    snapshot : (ndarray, ndarray)
        Planning and known cost arrays.
    updates : list of (ndarray (K, 2), ndarray (K,))
        Planning-map changes since the previous job (for the incremental planner).
    """

    reason: str
    pose: tuple[float, float, float]
    path: TrackPath
    s_vehicle: float
    blocked: tuple[float, float | None] | None
    snapshot: tuple[np.ndarray, np.ndarray]
    updates: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)


@dataclass
class ReplanOutcome:
    """What a re-plan produced.

    Attributes
    ----------
    xy : ndarray (N, 2) or None
        The new path to follow (from the vehicle's surroundings to the goal); None on failure.
    status : str
        Planning status of the last query.
    elapsed_s : float
        Measured wall time, seconds.
    method : str
        The planning method that ran (``"steering-lattice"``...).
    failure : ReplanFailure or None
        Why there is no path (None on success); kind ``goal-blocked`` when the goal itself is
        lethal on the known map.
    replanner : str
        The re-planner that was asked (``"local"``, ``"full"``, ``"incremental"``).
    fallback : str
        ``"full"`` when that re-planner's own step failed and a full re-plan of the same method
        from the vehicle's pose produced this outcome instead; ``""`` otherwise.
    fallback_failure : ReplanFailure or None
        Why it fell back (None without a fallback).
    """

    xy: np.ndarray | None
    status: str
    elapsed_s: float
    method: str
    failure: ReplanFailure | None = None
    replanner: str = ""
    fallback: str = ""
    fallback_failure: ReplanFailure | None = None

    @property
    def reason(self) -> str:
        """The failure's message (empty on success)."""
        return "" if self.failure is None else self.failure.message

    @property
    def goal_blocked(self) -> bool:
        """Whether the failure is that the goal is covered by an obstacle."""
        return self.failure is not None and self.failure.kind is FailureKind.GOAL_BLOCKED

    @property
    def fallback_reason(self) -> str:
        """The fallback's message (empty without a fallback)."""
        return "" if self.fallback_failure is None else self.fallback_failure.message


class _Base:
    """Shared planning helpers of the re-planners."""

    name = "base"

    def __init__(self, scenario: Scenario, planning: PlanningMap, options: ReplanOptions) -> None:
        self.scenario = scenario
        self.planning = planning
        self.options = options
        self.method = options.method or scenario.planner.method
        self.record = get_method(self.method, "replan.method")
        check_replanner(self.method, self.name, options.incremental_method)
        self.car_like = self.method in CAR_LIKE_METHODS
        self.plan_options = (
            dict(scenario.planner.options) if self.method == scenario.planner.method else {}
        )
        self.goal = (float(scenario.goal[0]), float(scenario.goal[1]))
        self.node_m = planning.geometry.resolution

    def _query(
        self,
        grid: GridMap,
        start: PointLike,
        goal: PointLike,
        heading: float,
        goal_heading: float | None,
        max_time_s: float | None = None,
    ) -> tuple[Any, ReplanFailure | None]:
        """``plan`` on ``grid``; returns (PlanResult or None, failure or None).

        ``max_time_s`` (seconds) bounds the search's wall time; a search it stops fails with
        kind ``budget``.
        """
        opts = dict(self.plan_options)
        if max_time_s is not None:
            opts["max_time_s"] = max_time_s
        xy0 = (float(start[0]), float(start[1]))
        try:
            res = plan(
                grid,
                start,
                goal,
                self.method,
                heading=heading,
                goal_heading=goal_heading,
                vehicle=self.scenario.vehicle,
                inflate_m=0.0,  # the planning map is inflated already (PlanningMap)
                **opts,
            )
        except GoalBlocked as exc:
            return None, ReplanFailure(FailureKind.GOAL_BLOCKED, f"goal blocked: {exc}", xy0)
        except StartBlocked as exc:
            return None, ReplanFailure(FailureKind.START_BLOCKED, str(exc), xy0)
        except OutOfBounds as exc:
            return None, ReplanFailure(FailureKind.OUT_OF_BOUNDS, str(exc), xy0)
        if not res.reached_goal or res.path is None:
            stats = res.stats if isinstance(res.stats, dict) else {}
            kind = FailureKind.BUDGET if stats.get("limit") == "max_time_s" else FailureKind.NO_PATH
            return res, ReplanFailure(
                kind,
                f"no path from ({start[0]:.1f}, {start[1]:.1f}) to ({goal[0]:.1f}, {goal[1]:.1f}): "
                f"{res.status}",
                xy0,
            )
        return res, None

    def _turn_radius(self) -> float:
        return (
            0.0
            if self.car_like or not self.options.kinematic_start
            else self.scenario.vehicle.min_turn_radius
        )

    def _masked_query(
        self,
        job: ReplanJob,
        start: PointLike,
        heading: float,
        goal: PointLike,
        goal_heading: float | None,
        max_time_s: float | None = None,
    ) -> tuple[Any, ReplanFailure | None]:
        """Query with the start's kinematic mask; without it if that finds no path (not after
        a blocked goal, nor after a spent ``max_time_s`` budget)."""
        r = self._turn_radius()
        grid = self.planning.grid_from(job.snapshot, start, heading, r)
        res, why = self._query(grid, start, goal, heading, goal_heading, max_time_s)
        final = (FailureKind.GOAL_BLOCKED, FailureKind.BUDGET)
        if why is not None and r > 0.0 and why.kind not in final:
            grid = self.planning.grid_from(job.snapshot, start)
            res, why = self._query(grid, start, goal, heading, goal_heading, max_time_s)
        return res, why

    def full_from(self, job: ReplanJob, fallback: ReplanFailure | None = None) -> ReplanOutcome:
        """Plan with the method from the vehicle's pose to the goal on the job's snapshot.

        With ``fallback`` this full re-plan stands in for the re-planner's own step, which
        failed for that reason; the outcome records it as a fallback.
        """
        t0 = time.perf_counter()
        x, y, yaw = job.pose
        res, why = self._masked_query(job, (x, y), yaw, self.goal, self.scenario.goal_heading)
        elapsed = time.perf_counter() - t0
        status = "no_path" if res is None else str(res.status)
        out = ReplanOutcome(
            None,
            status,
            elapsed,
            self.method,
            replanner=self.name,
            fallback="full" if fallback is not None else "",
            fallback_failure=fallback,
        )
        if why is not None:
            out.failure = self._goal_failure(job, why)
        else:
            out.xy = _prepend((x, y), res.path.xy)
        return out

    def _goal_failure(self, job: ReplanJob, why: ReplanFailure) -> ReplanFailure:
        """``why``, of kind ``goal-blocked`` when the goal is lethal on the known map."""
        if why.kind is not FailureKind.GOAL_BLOCKED and self._goal_lethal(job):
            return ReplanFailure(FailureKind.GOAL_BLOCKED, why.message, why.where_xy)
        return why

    def _goal_lethal(self, job: ReplanJob) -> bool:
        ix, iy = self.planning.geometry.world_to_cell(*self.goal)
        return bool(np.isinf(job.snapshot[1][iy, ix]))

    def initial(self, job: ReplanJob) -> ReplanOutcome:
        """The initial plan, from the start pose."""
        return self.full_from(job)

    def replan(self, job: ReplanJob) -> ReplanOutcome:  # pragma: no cover - abstract
        raise NotImplementedError


def _departs_ahead(
    xy: np.ndarray, start: tuple[float, float], yaw: float, turn_radius_m: float
) -> bool:
    """Whether a path from ``start`` heads within 45 degrees of ``yaw`` 1.5 turning radii along."""
    p = _prepend(start, xy)
    d = np.hypot(*np.diff(p, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(d)])
    at = min(1.5 * turn_radius_m, s[-1])
    if at <= 1e-9:
        return True
    px, py = np.interp(at, s, p[:, 0]), np.interp(at, s, p[:, 1])
    ang = math.atan2(py - start[1], px - start[0]) - yaw
    return abs((ang + math.pi) % (2.0 * math.pi) - math.pi) <= math.pi / 4.0


def _drop_repeats(xy: np.ndarray) -> np.ndarray:
    keep = np.ones(len(xy), dtype=bool)
    keep[1:] = np.hypot(*np.diff(xy, axis=0).T) > 1e-9
    return xy[keep]


def _prepend(xy0: tuple[float, float], path_xy: np.ndarray) -> np.ndarray:
    p = np.asarray(path_xy, dtype=np.float64)
    if math.hypot(p[0, 0] - xy0[0], p[0, 1] - xy0[1]) < 1e-9:
        return p.copy()
    return np.vstack([[xy0], p])


class FullReplanner(_Base):
    """Re-plan from the vehicle's current pose to the goal."""

    name = "full"

    def replan(self, job: ReplanJob) -> ReplanOutcome:
        return self.full_from(job)


class LocalReplanner(_Base):
    """The report's update_path: re-plan the blocked section between buffer points and splice it."""

    name = "local"

    def section(self, job: ReplanJob) -> tuple[float | None, float | None]:
        """Arc lengths ``(a, b)`` of the section to re-plan: ``a`` None = from the vehicle, ``b``
        None = to the goal."""
        assert job.blocked is not None
        path = job.path
        s_in, s_out = job.blocked
        buffer_m = self.options.buffer_nodes * self.node_m
        leave_s = s_in - buffer_m  # where the re-planned section leaves the path
        a = None if leave_s <= job.s_vehicle + 0.5 * self.node_m else leave_s
        if s_out is None:
            return a, None
        b = s_out + buffer_m
        # The re-entry point must be free on the planning map: slide it forward until it is.
        lethal = np.isinf(job.snapshot[0])
        g = self.planning.geometry
        while b < path.length:
            px, py = path.point_at(b)
            ix, iy = g.world_to_cells((px, py))
            if 0 <= ix < g.nx and 0 <= iy < g.ny and not lethal[iy, ix]:
                break
            b += 0.5 * self.node_m
        if path.length - b <= self.options.goal_nodes * self.node_m:
            return a, None
        return a, b

    def replan(self, job: ReplanJob) -> ReplanOutcome:
        if job.reason != "blocked" or job.blocked is None:
            return self.full_from(job)  # off course (or no blocked stretch): plan the whole way
        t0 = time.perf_counter()
        path = job.path
        a, b = self.section(job)
        x, y, yaw = job.pose
        if a is None:
            start, heading = (x, y), yaw
        else:
            start, heading = tuple(path.point_at(a)), path.yaw_at(a)
        if b is None:
            goal, goal_heading = self.goal, self.scenario.goal_heading
        else:
            goal, goal_heading = (
                tuple(path.point_at(b)),
                (path.yaw_at(b) if self.car_like else None),
            )
        budget = self.options.max_time_s
        res, why = self._masked_query(
            job, start, heading, goal, goal_heading, None if budget is None else 0.5 * budget
        )
        if why is None:
            xy = self.splice(job, a, b, res.path.xy)
            why = self.check_section(job, a, b, res.path.xy, xy)
        if why is not None:
            # No usable way round locally: try the whole way from the vehicle before giving up.
            out = self.full_from(job, why.with_message(f"local section: {why.message}"))
            out.elapsed_s = time.perf_counter() - t0
            return out
        elapsed = time.perf_counter() - t0
        return ReplanOutcome(xy, str(res.status), elapsed, self.method, replanner=self.name)

    def splice(
        self, job: ReplanJob, a: float | None, b: float | None, sec: np.ndarray
    ) -> np.ndarray:
        """[vehicle's point on the path] + old path to ``a`` + ``sec`` + old path after ``b``.

        The section may start and end at cell centres (grid planners snap): the old path's
        nodes within a cell of ``a`` and ``b`` are dropped, so the joints never double back.
        """
        path, s_v = job.path, job.s_vehicle
        if a is not None:
            keep = (path.s > s_v) & (path.s < a - self.node_m)
            parts = [path.point_at(s_v)[None, :], path.xy[keep]]
        else:
            parts = [np.array([[job.pose[0], job.pose[1]]])]
        parts.append(sec)
        if b is not None:
            parts.append(path.xy[path.s > b + self.node_m])
        return _drop_repeats(np.vstack(parts))

    def check_section(
        self,
        job: ReplanJob,
        a: float | None,
        b: float | None,
        sec: np.ndarray,
        xy: np.ndarray,
    ) -> ReplanFailure | None:
        """Why the spliced path ``xy`` is no good, or None.

        ``repeated``: the section ``sec`` is the old path's stretch between ``a`` and ``b`` again
        (:func:`same_section` within half a cell; re-planning would loop). ``rejected``: the path checker
        (:func:`find_blocked`, on the job's snapshot) finds ``xy`` blocked.
        """
        path = job.path
        s0 = job.s_vehicle if a is None else a
        s1 = path.length if b is None else b
        old = path.xy[(path.s >= s0) & (path.s <= s1)]
        old = np.vstack([path.point_at(s0)[None, :], old, path.point_at(s1)[None, :]])
        if same_section(sec, old, 0.5 * self.node_m):
            return ReplanFailure(
                FailureKind.REPEATED,
                "the re-planned section is the blocked one again",
                (float(sec[0, 0]), float(sec[0, 1])),
            )
        g = self.planning.geometry
        hit = find_blocked(
            TrackPath(xy, g.resolution),
            0.0,
            job.snapshot[0],
            g,
            np.isinf(job.snapshot[1]),
            (job.pose[0], job.pose[1]),
            self.planning.radius_m + g.resolution,
        )
        if hit is None:
            return None
        where = TrackPath(xy, g.resolution).point_at(hit[0])
        return ReplanFailure(
            FailureKind.REJECTED,
            f"the spliced path is blocked at ({where[0]:.1f}, {where[1]:.1f})",
            (float(where[0]), float(where[1])),
        )


def same_section(a_xy: np.ndarray, b_xy: np.ndarray, tol_m: float) -> bool:
    """Whether two polylines are the same path: Hausdorff distance below ``tol_m``.

    Both are resampled every quarter of ``tol_m``; the distance is between the samples.

    >>> line = np.array([[0.0, 0.0], [10.0, 0.0]])
    >>> same_section(line, line + [0.0, 0.4], 1.0), same_section(line, line + [0.0, 1.5], 1.0)
    (True, False)
    """
    pa, pb = _resample(a_xy, 0.25 * tol_m), _resample(b_xy, 0.25 * tol_m)
    d = np.hypot(pa[:, None, 0] - pb[None, :, 0], pa[:, None, 1] - pb[None, :, 1])
    return bool(max(d.min(axis=1).max(), d.min(axis=0).max()) < tol_m)


def _resample(xy: np.ndarray, step_m: float) -> np.ndarray:
    """Points along the polyline ``xy`` every ``step_m`` metres (its ends included)."""
    p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return p
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    at = np.append(np.arange(0.0, s[-1], step_m), s[-1])
    return np.stack([np.interp(at, s, p[:, 0]), np.interp(at, s, p[:, 1])], axis=-1)


class IncrementalReplanner(_Base):
    """The method's incremental planner from the vehicle's pose (the registry's ``incremental``).

    D* Lite for ``astar``, incremental Field D* for ``field-dstar``, and for ``astar-smooth``
    D* Lite's repaired path followed by the method's own shortcut step (the registry's
    ``repair``, :func:`terrapath.search.smoothing.smooth_repaired_path`). The planner keeps its
    search between re-plans and is told only the changed planning cells. A method without an
    incremental planner raises :class:`InvalidParameter` unless the caller names one with
    ``ReplanOptions.incremental_method``; the re-plans are then that planner's, and their
    ``method`` says so.
    """

    name = "incremental"

    def __init__(self, scenario: Scenario, planning: PlanningMap, options: ReplanOptions) -> None:
        super().__init__(scenario, planning, options)
        from ..search.dstar_lite import IncrementalPlanner

        own = self.record.incremental
        method = options.incremental_method or own
        assert method is not None  # check_replanner in _Base rejected the combination
        self.inc_method = method
        # The planning method that runs: this method when its own incremental planner repairs
        # it, else the incremental planner the caller asked for.
        self.ran = self.method if method == own else method
        self._repair = self.record.repair() if method == own and self.record.repair else None
        w = self.plan_options.get("heuristic_weight", 1.0) if self.method == method else 1.0
        self.inc = IncrementalPlanner(
            planning.grid(), goal=self.goal, method=method, heuristic_weight=w
        )

    def _post(self, job: ReplanJob, xy: np.ndarray, start: tuple[float, float]) -> np.ndarray:
        """The method's own post-processing of the repaired path (none for astar, field-dstar)."""
        if self._repair is None:
            return xy
        grid = self._planned_grid(job)
        opts: Any = options_from(self.record.options_class(), self.plan_options, "planner")
        return self._repair(grid, xy, start, self.goal, opts)

    def _run(self, job: ReplanJob) -> ReplanOutcome:
        t0 = time.perf_counter()
        for cells, costs in job.updates:
            self.inc.update(cells, costs)
        x, y, yaw = job.pose
        self._masked = None
        try:
            res = self._plan_masked(job, x, y, yaw)
        except StartBlocked as exc:
            # The vehicle stands within the inflation of an obstacle: one plain query of the
            # method with its surroundings freed (the incremental search cannot start in a
            # lethal cell).
            why = ReplanFailure(
                FailureKind.START_BLOCKED, f"incremental start blocked: {exc}", (x, y)
            )
            out = self.full_from(job, why)
            out.elapsed_s = time.perf_counter() - t0
            return out
        except TerrapathError as exc:
            kind = FailureKind.GOAL_BLOCKED if isinstance(exc, GoalBlocked) else FailureKind.NO_PATH
            return ReplanOutcome(
                None,
                "no_path",
                time.perf_counter() - t0,
                self.ran,
                self._goal_failure(job, ReplanFailure(kind, str(exc), (x, y))),
                replanner=self.name,
            )
        if not res.reached_goal or res.path is None:
            msg = res.stats.get("reason", "") if isinstance(res.stats, dict) else ""
            msg = msg or f"no path from ({x:.1f}, {y:.1f}) to the goal: {res.status}"
            elapsed = time.perf_counter() - t0
            return ReplanOutcome(
                None,
                str(res.status),
                elapsed,
                self.ran,
                self._goal_failure(job, ReplanFailure(FailureKind.NO_PATH, msg, (x, y))),
                replanner=self.name,
            )
        xy = _prepend((x, y), self._post(job, res.path.xy, (x, y)))
        elapsed = time.perf_counter() - t0
        return ReplanOutcome(xy, str(res.status), elapsed, self.ran, replanner=self.name)

    def _plan_masked(self, job: ReplanJob, x: float, y: float, yaw: float) -> Any:
        """``inc.plan``; with the start's kinematic mask when that path leaves sideways or back.

        The mask goes in as a temporary update: its cells are set lethal, the plan is made, and
        they are set back, so the search stays exact for the map. That repair costs several
        times a plain re-plan, so it is only paid when the plain path departs more than 45
        degrees off the heading (measured at 1.5 turning radii along it: the chord of the
        tightest turn the vehicle can make there is about 43 degrees off).
        """
        r = self._turn_radius()
        first = self.inc.plan((x, y))
        if r <= 0.0 or not first.reached_goal:
            return first
        assert first.path is not None  # a result that reaches the goal has a path
        if _departs_ahead(first.path.xy, (x, y), yaw, r):
            return first
        cells = self.planning.kinematic_mask((x, y), yaw, r)
        cost = job.snapshot[0]
        keep = np.isfinite(cost[cells[:, 1], cells[:, 0]]) if len(cells) else np.zeros(0, bool)
        cells = cells[keep]
        if len(cells) == 0:
            return self.inc.plan((x, y))
        saved = cost[cells[:, 1], cells[:, 0]].copy()
        self.inc.update(cells, np.full(len(cells), np.inf))
        try:
            res = self.inc.plan((x, y))
        finally:
            self.inc.update(cells, saved)
        if not res.reached_goal:
            return first
        self._masked = cells
        return res

    #: The kinematic-mask cells of the last plan, when its path was planned with them.
    _masked: np.ndarray | None = None

    def _planned_grid(self, job: ReplanJob) -> GridMap:
        """The map the incremental planner's last path was found on (the mask included)."""
        cost = job.snapshot[0]
        if self._masked is not None:
            cost = cost.copy()
            cost[self._masked[:, 1], self._masked[:, 0]] = np.inf
        return self.planning.geometry.with_cost(cost)

    def initial(self, job: ReplanJob) -> ReplanOutcome:
        return self._run(job)

    def replan(self, job: ReplanJob) -> ReplanOutcome:
        return self._run(job)


class _RepairedField:
    """The field a method's heuristic reads (:class:`~terrapath.search.registry.
    HeuristicRepair`), repaired to the map of each query and put where the search reads it."""

    def __init__(self, repair: Any, grid: GridMap, goal: tuple[float, float], options: Any) -> None:
        self.kind = repair.field
        self.point_goal = repair.point_goal
        self.goal = goal
        if self.kind == "cost-to-go":
            from ..search.dstar_lite import IncrementalCostToGo

            self.engine: Any = IncrementalCostToGo(grid, goal)
        else:
            from ..search.lattice_bound import IncrementalLatticeBound
            from ..search.steering_lattice import POINT_GOAL_TOLERANCE_CELLS

            tol = POINT_GOAL_TOLERANCE_CELLS if self.point_goal else options.goal_tolerance_cells
            self.tol = float(tol)
            self.engine = IncrementalLatticeBound(grid, goal, self.tol)

    def hand_over(self, grid: GridMap, base: GridMap | None = None) -> int:
        """Repair the field for ``base`` (default ``grid``) and put it where the method's search
        on ``grid`` reads it; returns the repair's expansions.

        ``base`` is the query's map without the start's kinematic mask: the mask only raises
        costs, so the field of the map without it stays a consistent lower bound for the masked
        search, and the repair does not rebuild the region behind the vehicle at every query.
        """
        self.engine.sync(grid if base is None else base)
        if self.kind == "cost-to-go":
            from ..search.heuristics import remember_cost_to_go

            remember_cost_to_go(grid, self.goal, self.engine.field)
            return int(self.engine.expansions)
        from ..search.steering_lattice import remember_bound_fields
        from ..search.theta_star import endpoint_in_cells

        if self.point_goal:  # the goal in cell units exactly as Theta* computes it
            gx, gy, _, _ = endpoint_in_cells(grid, self.goal, "goal")
        else:
            gx, gy = (float(v) for v in grid.world_to_grid(self.goal))
        cells = (gx, gy)
        remember_bound_fields(grid, cells, self.tol, self.engine.fields)
        return int(self.engine.expansions)


class RepairedHeuristicReplanner(_Base):
    """``incremental`` for a method whose obstacle-aware heuristic reads a field to the goal.

    Between re-plans the field is repaired, not recomputed (LPA* over the cells that changed
    on the map each query plans on): the 8-connected cost-to-go of Hybrid A*'s
    ``obstacle_heuristic="full"``
    (:class:`~terrapath.search.dstar_lite.IncrementalCostToGo`) or the steering lattice's
    cost-to-go bound (:class:`~terrapath.search.lattice_bound.IncrementalLatticeBound`), which
    is also Theta*'s and Lazy Theta*'s ``heuristic="cost-to-go"``. Each
    re-plan then runs the method's own search from the vehicle's pose with that field as its
    heuristic (the registry's ``repaired_heuristic`` says which field and the options that make
    the method read it). ``stats["heuristic_repair_expansions"]`` counts the repair's work.
    """

    name = "incremental"

    def __init__(self, scenario: Scenario, planning: PlanningMap, options: ReplanOptions) -> None:
        super().__init__(scenario, planning, options)
        repair = self.record.repaired_heuristic
        assert repair is not None  # make_replanner chose this class
        self.plan_options = {**self.plan_options, **repair.options}
        opts: Any = options_from(self.record.options_class(), self.plan_options, "planner")
        self.field = _RepairedField(repair, planning.grid(), self.goal, opts)

    def _query(
        self,
        grid: GridMap,
        start: PointLike,
        goal: PointLike,
        heading: float,
        goal_heading: float | None,
        max_time_s: float | None = None,
    ) -> tuple[Any, ReplanFailure | None]:
        work = self.field.hand_over(grid, self._base)
        res, why = super()._query(grid, start, goal, heading, goal_heading, max_time_s)
        if res is not None and isinstance(res.stats, dict):
            res.stats["heuristic_repair_expansions"] = work
        return res, why

    #: The query's map without the start's kinematic mask (set by :meth:`_masked_query`).
    _base: GridMap | None = None

    def _masked_query(
        self,
        job: ReplanJob,
        start: PointLike,
        heading: float,
        goal: PointLike,
        goal_heading: float | None,
        max_time_s: float | None = None,
    ) -> tuple[Any, ReplanFailure | None]:
        self._base = self.planning.grid_from(job.snapshot, start)
        try:
            return super()._masked_query(job, start, heading, goal, goal_heading, max_time_s)
        finally:
            self._base = None

    def replan(self, job: ReplanJob) -> ReplanOutcome:
        return self.full_from(job)


_REPLANNERS = {"local": LocalReplanner, "full": FullReplanner, "incremental": IncrementalReplanner}


def make_replanner(
    name: str, scenario: Scenario, planning: PlanningMap, options: ReplanOptions
) -> _Base:
    """The re-planner called ``name`` (``"local"``, ``"full"`` or ``"incremental"``).

    ``incremental`` is the method's own incremental planner where it has one (or the one
    ``options.incremental_method`` names), else the repaired-heuristic re-planner.
    """
    if name == "incremental" and options.incremental_method is None:
        record = get_method(options.method or scenario.planner.method, "replan.method")
        if record.incremental is None and record.repaired_heuristic is not None:
            return RepairedHeuristicReplanner(scenario, planning, options)
    return _REPLANNERS[name](scenario, planning, options)
