"""``method="steering-lattice"``: the 2012 report's steering-limited interpolated search, done right.

The report's final planner (Whittington 2012, section 4.3, after Ferguson and Stentz's Field D*
interpolation) expands from the current point the points on the square one cell out from it (the
border of the 3 x 3 block centred on the point) at steps of ``1 / delta`` cell, ``8 delta``
successors, and keeps only those whose step heading is within the steering limit of the current
heading; a turn penalty (its "steering weight") is added to the cost. It reached the goal by a
"jump" that ignored the steering limit (its Figures 21-23). Here:

* every step, the first (from the start heading) and the last included, obeys the limit: the
  goal is reached only by a step landing within ``goal_tolerance_cells`` of it (and, when a goal
  heading is given, heading within ``goal_heading_tolerance_deg`` of it); there is no jump, and
  when no such path exists the status is ``NO_PATH``;
* costs are the exact line integral of cell cost along each step (docs/conventions.md, Cost), so
  ``res.cost`` is ``path_cost(grid, res.path)``; the turn penalties are part of the search's
  objective (``res.stats["objective"]``) only;
* the closed set is over ``(cell, heading bin)`` buckets with the best continuous state kept per
  bucket, as in Hybrid A* (Dolgov, Thrun, Montemerlo and Diebel 2010), so the search is finite
  and fast (the kernel is :mod:`terrapath._core.steering_lattice`).

The successor headings are those of the points ``(a, b) / delta`` with ``max(|a|, |b|) = delta``
on the square. They are *not* uniformly spaced in angle: with ``delta = 6`` the 48 headings are
``atan(m / 6)`` apart, 9.46 deg next to an axis and 5.19 deg next to a diagonal (7.5 deg on
average, the report's "45 / delta"). Step lengths range from 1 cell (axis) to sqrt(2) cells
(diagonal). A per-step heading limit ``theta`` means a minimum turning radius of
``L / (2 sin(theta / 2))`` over a chord ``L``: 2.56 cells for the default 22.5 deg and a one-cell
step.


Heuristic and speed
-------------------
The search is A* over ``(point, heading)`` states with ``f = g + w h``. The default heuristic
(``heuristic="cost-to-go"``) is the sum of two lower bounds, each consistent for its part of the
step cost, so the sum is admissible and consistent:

* **Line integral.** A function ``phi`` that is continuous and, on every triangle of a mesh
  inside each free cell, linear with gradient norm at most that cell's cost per unit length
  falls along any segment by at most the segment's line integral (along a cell edge the
  tangential derivative is shared, so the cheaper cell bounds it, as docs/conventions.md, Cost
  counts it); with ``phi <= 0`` on the goal disc it is a consistent lower bound of the cost to
  the goal. Two such potentials are computed per (map, goal) with one Dijkstra search each and
  cached (:func:`terrapath._core.steering_lattice.lattice_heuristic_fields`): **A**, corners
  only, cells split along a diagonal, a side weighing ``min(cost of its cells) / sqrt 2`` (so
  both gradient components are at most ``c / sqrt 2``; the L1 metric / sqrt 2, exact along
  diagonals); **B**, corners and centres, four triangles per cell, sides at the cheaper cell's
  cost and half diagonals at half the cell's (``|gx| + |gy| <= c``; the L-infinity metric,
  exact along axes). ``h`` uses the larger, at least ``cos 22.5 deg = 0.924`` of the true cost
  in a uniform field, and never below ``min cost x distance``: 153.8 at the start of
  ``seed-field`` against 112.6 for the Euclidean bound, for an optimal objective of 207.6.
  The fields take about 2 ms for a 100 x 100 map; a point cut off from the goal gets ``inf``
  and is pruned (a sound NO_PATH).
* **Turn penalties.** The remaining path's step vectors sum to the chord to its end point, so
  some step heads within the arc spanned by the others that contains the chord direction: the
  path turns at least the angle between the current heading and the nearest chord direction to
  the goal disc (``turn_bound``).

On ``seed-field`` (``benchmarks/bench_steering_lattice.py``) ``w = 1`` needs 85k expansions
with this heuristic (220k with the Euclidean one): the turn penalties and the meandering of the
cheapest path over the random 1-3 terrain leave a 26 % gap that no position-only bound
closes, and even the exact heading-free lattice cost-to-go would leave 13 %. The default is
therefore weighted A* with ``w = 1.4`` (Pohl 1970): the objective is at most ``w`` x the
``w = 1`` optimum of the same search graph (bucket pruning, shared by both, makes ``w = 1``
itself optimal only over the states it keeps; two admissible heuristics can end 1 % apart on
small random maps), measured +3.4 % on ``seed-field`` in 1.65k expansions (about 2 ms), where
the Euclidean heuristic needs ``w = 2`` for +4.4 %. ``SteeringLatticeOptions.optimal()`` (``w = 1``)
gives the ``EXACT`` plan."""

from __future__ import annotations

import dataclasses
import functools
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .._core.heap import heap_new
from .._core.protocol import (
    EXHAUSTED,
    FOUND,
    FS_GOAL_G,
    LIMIT,
    N_FSTATE_LATTICE,
    N_STATE_LATTICE,
    ST_EXPANSIONS,
    ST_GOAL_DIR,
    ST_GOAL_PARENT,
    ST_NODE,
    ST_STATUS,
    new_state,
)
from .._core.steering_lattice import (
    _SQRT1_2,
    _goal_cells,
    centre_values,
    corner_run,
    corner_seed,
    corner_weights,
    extract_lattice_path,
    lattice_heuristic_at,
    lattice_search,
    turn_bound,
)
from ..config import (
    check_int_range,
    check_positive,
    heuristic_weight_option,
    max_expansions_option,
    max_time_option,
    option,
    validate_options,
)
from ..errors import InvalidMap, InvalidParameter
from ..maps.grid import GridMap
from ..motion.vehicle import as_vehicle
from ..path.metrics import path_cost
from ..path.path import Path
from ..types import PointLike, PointsLike
from ._common import (
    Query,
    StampedWorkspace,
    WorkspaceCache,
    check_point,
    run_chunked,
    snap_endpoints,
)
from .result import PlanResult, Status

if TYPE_CHECKING:
    from ..motion.vehicle import Vehicle
    from .terrain_field import TerrainField

__all__ = [
    "SteeringLatticeOptions",
    "heading_change_limit_deg",
    "lattice_cost_to_go_bound",
    "lattice_directions",
    "plan_steering_lattice",
    "turn_penalty_from_steering_weight",
]

_HEURISTICS = ("cost-to-go", "euclidean")
_TWO_PI = 2.0 * math.pi
#: Angles are compared with this slack (radians) so that a limit equal to a lattice angle counts.
_ANGLE_EPS = 1e-12


def turn_penalty_from_steering_weight(steering_weight_deg: float) -> float:
    """The report's steering weight ``k`` as a penalty per radian turned.

    The report adds ``(degrees turned) / k`` to the cost of a step, so the penalty is
    ``180 / (pi k)`` cost x metres per radian (3.82 for the report's ``k = 15``).
    """
    k = check_positive("steering_weight_deg", steering_weight_deg)
    return 180.0 / (math.pi * k)


def heading_change_limit_deg(min_turn_radius_m: float, chord_m: float) -> float:
    """Heading change, degrees, over a chord of ``chord_m`` on a circle of ``min_turn_radius_m``.

    ``2 asin(L / (2 R))`` (180 deg once the chord reaches the diameter). For the report's quad
    (R = 2.1 m) and a 1 m step this is 27.5 deg; the report itself limited each step to the
    22.5 deg steering lock, which is stricter.
    """
    r = check_positive("min_turn_radius_m", min_turn_radius_m)
    L = check_positive("chord_m", chord_m)
    return math.degrees(2.0 * math.asin(min(1.0, L / (2.0 * r))))


@dataclass(frozen=True)
class SteeringLatticeOptions:
    """Options of ``method="steering-lattice"``.

    Attributes
    ----------
    delta : int, default 6
        Interpolation factor (>= 1): successors lie on the square one cell out from the current
        point at steps of ``1 / delta`` cell, ``8 delta`` headings. The report's tuned value 6 gives
        48 headings (7.5 deg apart on average; see the module docstring for the real spacing).
        ``delta`` must suit the steering limit (the report's Figure 24): the headings next to an
        axis heading are ``atan(1 / delta)`` away, so with ``delta <= 2`` and a 22.5 deg limit a
        state heading along an axis can only go straight on.
    max_heading_change_deg : float or None, default 22.5
        Steering limit per step, degrees in (0, 180]: the heading of each step may differ from the
        previous one (from the start heading for the first step) by at most this much. The
        default is the report's (its quad's 22.5 deg steering lock applied per 1-cell step; the
        implied minimum turning radius is 2.56 cells). ``None`` derives it from the vehicle:
        :func:`heading_change_limit_deg` of its ``min_turn_radius`` over one cell (the shortest
        step), so that no step turns tighter than the vehicle can (27.5 deg for the reference
        quad on 1 m cells; the reference :class:`~terrapath.Vehicle` when none is given).
    turn_penalty_per_rad : float, default 3.8197 (= 180 / (15 pi))
        Cost added per radian of heading change, in cost x metres (the units of ``res.cost``),
        >= 0. The default is the report's steering weight 15 (cost ``(degrees turned) / 15``);
        see :func:`turn_penalty_from_steering_weight`. 0 gives the cheapest drivable path.
    heuristic_weight : float, default 1.4
        ``w >= 1``: the search orders states by ``g + w h`` (weighted A*, Pohl 1970). ``w = 1``
        is optimal over the lattice (up to bucket pruning; status ``EXACT``); ``w > 1`` returns
        an objective at most ``w`` times that (status ``APPROXIMATE``) and is much faster. The
        default 1.4 is the smallest round weight that plans ``seed-field`` in a few ms (1.65k
        expansions vs 85k at ``w = 1``; objective +3.4 %, at most +4.7 % on the other
        benchmark queries); see the module docstring. The report used 20 (with the Euclidean
        heuristic; paths up to 20 x costlier). :meth:`optimal` sets ``w = 1``.
    heuristic : {"cost-to-go", "euclidean"}, default "cost-to-go"
        ``"cost-to-go"``: an obstacle- and terrain-aware lower bound on the remaining line
        integral (two piecewise-linear potentials from Dijkstra searches, computed once per map
        and goal and cached) plus a lower bound on the remaining turn penalties; admissible and
        consistent (proof in the module docstring). ``"euclidean"``: the distance to the goal disc
        x the map's minimum cost (no per-goal set-up; much weaker on varied terrain).
    n_heading_bins : int or None, default None
        Heading bins of the closed set. ``None``: one bin per successor heading (``8 delta``;
        exact, since the headings are not uniformly spaced). An integer in [1, 4096] uses
        uniform bins of ``360 / n`` deg instead (fewer bins prune more and search faster; two
        lattice headings in one bin share its bucket).
    goal_tolerance_cells : float, default 0.5
        The last step must land within this distance (cells, > 0) of the goal. Reaching it needs
        lattice points that close: ``delta >= 2`` always has them. The path ends at that
        landing point, not on the goal itself (a final step onto the goal would break the
        steering limit): ``stats["goal_tolerance_m"]`` is this tolerance in metres and
        ``stats["goal_distance_m"]`` how far from the goal the path ends (0.5 m typical on
        1 m cells). Lower it (with a larger ``delta``) for a closer end.
    goal_heading_tolerance_deg : float, default 10.0
        When ``goal_heading`` is given, the heading of the last step must be within this many
        degrees of it ([0, 180]). Neighbouring lattice headings are up to ``atan(1 / delta)``
        apart (9.46 deg for ``delta = 6``, next to an axis), so a tolerance under half that gap
        may leave no usable heading.
    max_expansions : int or None
        Stop after this many state expansions (> 0) with ``Status.TIMEOUT`` and the path to the
        expanded state nearest the goal. ``None``: no limit.
    max_time_s : float or None, default 20.0
        The same for wall time in seconds (> 0), checked between chunks of expansions;
        ``None``: no limit. The states are (cell, heading bin) buckets, 48 per cell by default:
        a goal that no steering-limited path reaches on a big map (a heading it cannot arrive
        at, a gap it cannot turn into) would expand them all, about 8 x 10^8 on a 4000 x 4000
        map, so the search needs a budget of its own. The budget counts the first query's
        cost-to-go fields, 2 ms on the 100 m built-in maps but about 9 s on a 4000 x 4000 map
        on a loaded 2-core machine; the slowest query of
        ``benchmarks/bench_steering_lattice.py`` takes 0.2 s (docs/design-notes.md, default
        time budgets).
    """

    delta: int = option(6, ge=1, le=64)
    max_heading_change_deg: float | None = option(22.5, gt=0, le=180, optional=True)
    turn_penalty_per_rad: float = option(180.0 / (15.0 * math.pi), ge=0.0)
    heuristic_weight: float = heuristic_weight_option(1.4)
    n_heading_bins: int | None = option(None, kind=int, ge=1, le=4096)
    goal_tolerance_cells: float = option(0.5, gt=0)
    goal_heading_tolerance_deg: float = option(10.0, ge=0.0, le=180.0)
    max_expansions: int | None = max_expansions_option()
    max_time_s: float | None = max_time_option(20.0)
    heuristic: str = option("cost-to-go", choices=_HEURISTICS)

    def __post_init__(self) -> None:
        validate_options(self)

    @classmethod
    def optimal(cls, **overrides: Any) -> SteeringLatticeOptions:
        """The default settings with ``heuristic_weight = 1`` (optimal, ``Status.EXACT``; slower)."""
        base: dict[str, Any] = {"heuristic_weight": 1.0}
        base.update(overrides)
        return cls(**base)

    @classmethod
    def report(cls, **overrides: Any) -> SteeringLatticeOptions:
        """The report's tuned settings: delta 6, Euclidean heuristic weight 20, steering weight 15."""
        base: dict[str, Any] = {
            "delta": 6,
            "heuristic": "euclidean",
            "heuristic_weight": 20.0,
            "turn_penalty_per_rad": turn_penalty_from_steering_weight(15.0),
        }
        base.update(overrides)
        return cls(**base)


# ---------------------------------------------------------------------------- lattice tables
def _wrap(a: Any) -> Any:
    """Angles normalised to [-pi, pi)."""
    return (np.asarray(a, dtype=np.float64) + math.pi) % _TWO_PI - math.pi


def lattice_directions(delta: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ``8 delta`` successor offsets and their headings.

    Returns
    -------
    off : int32 ndarray, shape (8 delta, 2)
        Offsets ``(a, b)`` in units of ``1 / delta`` cell, ``max(|a|, |b|) == delta``, sorted by
        heading (counter-clockwise from -pi).
    heading : float64 ndarray, shape (8 delta,)
        Heading of each step, radians in [-pi, pi).
    length : float64 ndarray, shape (8 delta,)
        Step length, cells (1 to sqrt(2)).
    """
    d = check_int_range("delta", delta, 1, 64)
    pts = [(a, b) for a in range(-d, d + 1) for b in range(-d, d + 1) if max(abs(a), abs(b)) == d]
    off = np.array(pts, dtype=np.int32)
    heading = _wrap(np.arctan2(off[:, 1], off[:, 0]))
    order = np.argsort(heading, kind="stable")
    off, heading = off[order], heading[order]
    length = np.hypot(off[:, 0], off[:, 1]) / d
    return off, heading, length


@functools.lru_cache(maxsize=32)
def _direction_tables(
    delta: int, limit_rad: float, n_bins: int | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Per-direction tables that do not depend on the query (cached).

    Returns ``(off_i, off_j, heading, allowed, dturn, dir_bin, nbins)``: ``allowed`` (n, n) says
    which direction may follow which, ``dturn`` (n, n) is the absolute heading change (rad).
    """
    off, heading, _ = lattice_directions(delta)
    dturn = np.abs(_wrap(heading[None, :] - heading[:, None]))
    allowed = dturn <= limit_rad + _ANGLE_EPS
    if n_bins is None:
        dir_bin = np.arange(len(heading), dtype=np.int32)
        nbins = len(heading)
    else:
        dir_bin = _uniform_bin(heading, n_bins)
        nbins = n_bins
    tables = (
        np.ascontiguousarray(off[:, 0]),
        np.ascontiguousarray(off[:, 1]),
        heading,
        allowed,
        dturn,
        dir_bin,
        nbins,
    )
    for t in tables[:-1]:
        t.flags.writeable = False
    return tables


def _uniform_bin(heading: Any, n_bins: int) -> np.ndarray:
    """Uniform heading bin (width 2 pi / n, centred on multiples of it) of each heading."""
    w = _TWO_PI / n_bins
    return (np.floor((np.asarray(heading) + math.pi) / w + 0.5).astype(np.int64) % n_bins).astype(
        np.int32
    )


# ---------------------------------------------------------------------------- per-map workspace
class _Workspace(StampedWorkspace):
    """Per-bucket arrays of one map and bin count, reused between queries (stamped like A*'s)."""

    __slots__ = ("bdir", "g", "grid", "heap", "li", "lj", "nbins", "parent")

    def __init__(self, grid: GridMap, nbins: int) -> None:
        n = grid.nx * grid.ny * nbins
        if n >= 2**31 - 2:
            raise InvalidMap(
                f"cost: shape {grid.shape} x {nbins} heading bins is too many states for the "
                "steering lattice (max 2**31 - 2); use fewer n_heading_bins"
            )
        self.grid = grid
        self.nbins = nbins
        # Untouched pages of np.empty/np.zeros cost no memory.
        self.g = np.empty(n, dtype=np.float64)
        self.li = np.empty(n, dtype=np.int32)
        self.lj = np.empty(n, dtype=np.int32)
        self.bdir = np.empty(n, dtype=np.int32)
        self.parent = np.empty(n, dtype=np.int32)
        self.stamp = np.zeros(n, dtype=np.uint32)
        self.heap = heap_new(8192)
        self.tag = 0


_WORKSPACES = WorkspaceCache(_Workspace, per_thread=True)


def _workspace(grid: GridMap, nbins: int) -> _Workspace:
    """The reusable workspace of ``grid`` (see :class:`~terrapath.search._common.WorkspaceCache`)."""
    return _WORKSPACES.get(grid, nbins)


_EMPTY2 = np.zeros((1, 1))


Fields = tuple[np.ndarray, np.ndarray, np.ndarray]


class _FieldJob:
    """:func:`~terrapath._core.steering_lattice.lattice_heuristic_fields`, resumable: its two
    corner Dijkstra searches run in chunks of heap pops between clock checks (the same values)."""

    def __init__(self, cost: np.ndarray, gx: float, gy: float, goal_tol: float) -> None:
        self.cost = np.ascontiguousarray(cost, dtype=np.float64)
        self.seed = _goal_cells(self.cost, gx, gy, goal_tol)
        self.corners: list[np.ndarray] = []  # finished potentials: A, then B's corners
        self._begin(_SQRT1_2, 0.0)

    def _begin(self, side: float, diag: float) -> None:
        ny, nx = self.cost.shape
        self.W, n = nx + 1, (nx + 1) * (ny + 1)
        self.weights = corner_weights(self.cost, side, diag)
        self.diag = diag > 0.0
        self.dist = np.full(n, np.inf)
        keys, ties, items = heap_new(n + 64)
        self.size = int(corner_seed(self.seed, self.dist, keys, ties, items))
        self.heap = (keys, ties, items)

    def run(self, deadline: float | None) -> bool:
        """Advance until done (True) or ``deadline`` (a ``perf_counter`` time) passes (False)."""
        chunk = 1 << 15
        while len(self.corners) < 2:
            tk = time.perf_counter()
            size, *heap = corner_run(
                *self.weights, self.diag, self.W, self.dist, *self.heap, self.size,
                1 << 62 if deadline is None else chunk,
            )  # fmt: skip
            self.size, self.heap = int(size), (heap[0], heap[1], heap[2])
            if self.size == 0:
                ny, nx = self.cost.shape
                self.corners.append(self.dist.reshape(ny + 1, nx + 1))
                if len(self.corners) == 1:
                    self._begin(1.0, 1.0)
                continue
            if deadline is not None:
                now = time.perf_counter()
                if now >= deadline:
                    return False
                rate = chunk / max(now - tk, 1e-6)
                chunk = int(min(max(0.5 * rate * (deadline - now), 1024), 1 << 24))
        return True

    def fields(self) -> Fields:
        a, bc = self.corners
        out = (a, bc, centre_values(self.cost, self.seed, bc))
        for f in out:
            f.flags.writeable = False
        return out


class _BoundEntry:
    """The cost-to-go bound of one (map, goal, tolerance): shared by every thread, computed
    once, under a lock, in chunks that a query's deadline can stop (the next query resumes).

    ``cost`` is a function returning the cost per cell unit the bound is over (the map's
    cost, or the least pace per cell for the time objective), called when work begins.
    """

    def __init__(
        self, cost: Callable[[], np.ndarray], gx: float, gy: float, tol: float, ready: Any = None
    ) -> None:
        self._cost, self._goal = cost, (gx, gy, tol)
        self._lock = threading.Lock()
        self._job: _FieldJob | None = None
        self.value: Fields | None = ready

    def get(self, deadline: float | None = None) -> Fields | None:
        """The fields, or None when ``deadline`` passed before they were done."""
        if self.value is not None:
            return self.value
        wait = -1.0 if deadline is None else max(deadline - time.perf_counter(), 0.0)
        if not self._lock.acquire(timeout=wait):
            return None  # another thread is computing them and the time is up
        try:
            if self.value is None:
                if self._job is None:
                    self._job = _FieldJob(self._cost(), *self._goal)
                if not self._job.run(deadline):
                    return None
                self.value, self._job = self._job.fields(), None
            return self.value
        finally:
            self._lock.release()


def _new_fields(grid: GridMap, gx: float, gy: float, goal_tol: float) -> _BoundEntry:
    return _BoundEntry(lambda: grid.cost, gx, gy, goal_tol)


#: The bound's fields by (map, goal in cells, goal tolerance), most recently used first: entries
#: shared by every thread (each computes under its own lock; complete fields are read-only).
_FIELDS = WorkspaceCache(_new_fields, size=4)


def _bound_fields(grid: GridMap, gx: float, gy: float, goal_tol: float) -> Fields:
    """The vertex values of the cost-to-go bound for one (map, goal, tolerance), cached."""
    entry: _BoundEntry = _FIELDS.get(grid, gx, gy, goal_tol)
    fields = entry.get()
    assert fields is not None  # no deadline
    return fields


def remember_bound_fields(
    grid: GridMap,
    goal_cells: tuple[float, float],
    goal_tolerance_cells: float,
    fields: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> None:
    """Hand the cost-to-go bound of ``(grid, goal, tolerance)`` computed elsewhere to the cache
    the lattice (and Theta*'s ``heuristic="cost-to-go"``) read.

    ``goal_cells`` is the goal in cell units exactly as the searching adapter computes it (the
    cache key); ``fields`` as :func:`~terrapath._core.steering_lattice.lattice_heuristic_fields`
    returns them. The drive's ``incremental`` re-planner repairs them between re-plans
    (:class:`~terrapath.search.lattice_bound.IncrementalLatticeBound`) and puts them here for the
    map the next search plans on.
    """
    gx, gy = (float(v) for v in goal_cells)
    tol = float(goal_tolerance_cells)
    _FIELDS.put(grid, (gx, gy, tol), _BoundEntry(lambda: grid.cost, gx, gy, tol, ready=fields))


def lattice_cost_to_go_bound(
    grid: GridMap,
    goal: PointLike,
    points: PointsLike | PointLike,
    goal_tolerance_cells: float = 0.5,
) -> np.ndarray:
    """The ``"cost-to-go"`` heuristic: a lower bound on the cost from points to the goal disc.

    Parameters
    ----------
    grid : GridMap
    goal : (float, float)
        Goal, world metres.
    points : array_like, shape (N, 2) or (2,)
        World metres.
    goal_tolerance_cells : float
        Radius of the goal disc, cells.

    Returns
    -------
    float64 ndarray, shape (N,) or ()
        Cost x metres (the units of ``res.cost``): at most the line integral of cost of *any*
        path from the point to the disc (straight segments or not, turn penalties ignored), and
        consistent (it falls by at most the line integral along any segment); ``inf`` where
        lethal cells cut the point off from the goal. The bound is the larger of two
        piecewise-linear potentials (:func:`terrapath._core.steering_lattice.lattice_heuristic_fields`).
    """
    tol = check_positive("goal_tolerance_cells", goal_tolerance_cells)
    g_xy = check_point(goal, "goal")
    gx, gy = (float(v) for v in grid.world_to_grid(g_xy))
    fa, fbc, fbm = _bound_fields(grid, gx, gy, tol)
    pts = np.asarray(points, dtype=np.float64)
    cells = np.atleast_2d(grid.world_to_grid(pts.reshape(-1, 2)))
    out = np.array([lattice_heuristic_at(fa, fbc, fbm, float(x), float(y)) for x, y in cells])
    out = grid.cells_to_metres(1.0) * out
    return out.reshape(pts.shape[:-1])


def _limit_deg(opts: SteeringLatticeOptions, grid: GridMap, vehicle: Vehicle | None) -> float:
    if opts.max_heading_change_deg is not None:
        return float(opts.max_heading_change_deg)
    if vehicle is None:
        from ..motion.vehicle import Vehicle

        vehicle = Vehicle()
    radius = getattr(vehicle, "min_turn_radius", None)
    if radius is None:
        raise InvalidParameter(
            f"vehicle: must have a min_turn_radius (a terrapath.Vehicle) to derive "
            f"max_heading_change_deg, got {type(vehicle).__name__}"
        )
    return heading_change_limit_deg(radius, grid.resolution)


# ---------------------------------------------------------------------------- query set-up
@dataclass(frozen=True)
class _Lattice:
    """The successor tables of one query: the direction tables plus a row for the start.

    Row ``d < n_dirs`` of ``succ`` / ``succ_n`` / ``turn_cost`` lists the directions that may
    follow a step in direction ``d``; row ``n_dirs`` those that may leave the start.
    """

    delta: int
    limit_deg: float
    limit_rad: float
    off_i: np.ndarray  # (n_dirs,) step offsets, 1 / delta cell
    off_j: np.ndarray
    theta: np.ndarray  # (n_dirs,) step headings, radians
    nbins: int
    succ: np.ndarray  # (n_dirs + 1, max_succ) allowed successor directions, left-packed
    succ_n: np.ndarray  # (n_dirs + 1,) how many
    turn_cost: np.ndarray  # (n_dirs + 1, max_succ) turn penalty of each, cells x cost
    dir_bin: np.ndarray  # (n_dirs + 1,) heading bin of each row's state
    start_bin: int
    goal_ok: np.ndarray  # (n_dirs,) 1 where a last step in that direction meets the goal heading
    step_min: np.ndarray  # (n_dirs,) least cost of a step (for the kernel's early bucket test)
    penalty_cells: float  # turn penalty per radian, cells x cost

    @property
    def n_dirs(self) -> int:
        """Successor directions (``8 delta``)."""
        return int(self.theta.shape[0])


def _lattice(
    grid: GridMap,
    opts: SteeringLatticeOptions,
    vehicle: Vehicle | None,
    start_yaw: float,
    goal_heading: float | None,
) -> _Lattice:
    """The cached direction tables of ``delta`` and the limit, with the start's row added."""
    delta = opts.delta
    lim_deg = _limit_deg(opts, grid, vehicle)
    lim = math.radians(lim_deg)
    off_i, off_j, theta, allowed, dturn, dir_bin_d, nbins = _direction_tables(
        delta, lim, opts.n_heading_bins
    )
    # Successor table: row d < n_dirs for a state reached in direction d, row n_dirs for the start.
    start_turn = np.abs(_wrap(theta - start_yaw))
    start_allowed = start_turn <= lim + _ANGLE_EPS
    allowed_all = np.vstack([allowed, start_allowed[None, :]])
    turn_all = np.vstack([dturn, start_turn[None, :]])
    succ_n = allowed_all.sum(axis=1).astype(np.int32)
    max_succ = max(int(succ_n.max()), 1)
    # Row-wise indices of the allowed directions, left-packed (stable: ascending heading).
    order = np.argsort(~allowed_all, axis=1, kind="stable")[:, :max_succ]
    succ = np.ascontiguousarray(order.astype(np.int32))
    penalty_cells = grid.metres_to_cells(opts.turn_penalty_per_rad)
    turn_cost = np.take_along_axis(turn_all, order, axis=1) * penalty_cells
    turn_cost[np.arange(max_succ)[None, :] >= succ_n[:, None]] = 0.0
    turn_cost = np.ascontiguousarray(turn_cost)
    if opts.n_heading_bins is None:
        start_bin = int(np.argmin(start_turn))
    else:
        start_bin = int(_uniform_bin(start_yaw, nbins))
    dir_bin = np.append(dir_bin_d, np.int32(start_bin)).astype(np.int32)
    if goal_heading is None:
        goal_ok = np.ones(theta.shape[0], dtype=np.uint8)
    else:
        tol = math.radians(opts.goal_heading_tolerance_deg)
        goal_ok = (np.abs(_wrap(theta - goal_heading)) <= tol + _ANGLE_EPS).astype(np.uint8)
    # The cheapest a step can be, with a margin for rounding.
    step_min = np.hypot(off_i, off_j) / delta * (grid.min_cost * (1.0 - 1e-9))
    return _Lattice(
        delta, lim_deg, lim, off_i, off_j, theta, nbins, succ, succ_n, turn_cost, dir_bin,
        start_bin, goal_ok, step_min, penalty_cells,
    )  # fmt: skip


# ---------------------------------------------------------------------------- slope and time
@dataclass(frozen=True)
class _Terrain:
    """What a query on sloped terrain or for time adds: the kernel's ``terr`` tuple and scales."""

    field: TerrainField
    kernel: tuple[Any, ...]  # (gx, gy, speed, params, dir_cs, pace_floor, bix, biy, blen)
    time: bool
    wmin: float  # least weight per cell unit of length (the distance heuristic's scale)


def _terrain_lattice(
    grid: GridMap, lat: _Lattice, field: TerrainField, start_yaw: float
) -> tuple[_Lattice, _Terrain]:
    """The query's tables for ``field``: attitude at every step, and for time the pace floors.

    Time objective: a step's weight per metre is at least ``1 / v_curv``, ``v_curv = min(top,
    sqrt(a_lat / kappa))`` with ``kappa`` = its heading change / its length (metres); the turn
    penalties are dropped (the curvature limit is what a turn costs in time), and the early
    bucket test's least step cost uses the least pace ``1 / top``.
    """
    time_obj = field.objective == "time"
    theta, succ = lat.theta, lat.succ
    row_yaw = np.append(theta, start_yaw)  # the heading of each successor row's state
    valid = np.arange(succ.shape[1])[None, :] < lat.succ_n[:, None]
    floor = np.zeros(succ.shape)
    wmin = grid.min_cost
    if time_obj:
        wmin = field.min_pace_s_per_m
        step_cells = np.hypot(lat.off_i, lat.off_j) / lat.delta
        turn = np.abs(_wrap(theta[succ] - row_yaw[:, None]))
        kappa = turn / grid.cells_to_metres(step_cells)[succ]
        floor = np.maximum(wmin, np.sqrt(kappa / field.vehicle.lateral_accel_mps2))
        floor[~valid] = 0.0
        lat = dataclasses.replace(
            lat,
            turn_cost=np.zeros_like(lat.turn_cost),
            penalty_cells=0.0,
            step_min=step_cells * (wmin * (1.0 - 1e-9)),
        )
    cs = np.ascontiguousarray(np.stack([np.cos(theta), np.sin(theta)], axis=1))
    kernel = (
        field.gx, field.gy, field.speed_mps, field.params, cs, np.ascontiguousarray(floor),
        np.empty(16, dtype=np.int64), np.empty(16, dtype=np.int64), np.empty(16),
    )  # fmt: skip
    return lat, _Terrain(field, kernel, time_obj, wmin)


def _new_time_fields(
    grid: GridMap, gx: float, gy: float, goal_tol: float, vehicle: Any, speed: Any
) -> _BoundEntry:
    def pace() -> np.ndarray:
        from .heuristics import min_pace
        from .terrain_field import terrain_field

        field = terrain_field(grid, vehicle, speed, "time")
        assert field is not None
        return min_pace(field)

    return _BoundEntry(pace, gx, gy, goal_tol)


#: The time objective's bound fields (over the least pace per cell, seconds), by (map, goal,
#: tolerance, vehicle, speed model).
_TIME_FIELDS = WorkspaceCache(_new_time_fields, size=4)


#: Goal-disc radius (cells) of the bound when the goal is a point (Theta*'s): the potentials are
#: 0 on the one to four cells whose closed square holds it.
POINT_GOAL_TOLERANCE_CELLS = 1e-6


def bound_fields(
    grid: GridMap,
    gx: float,
    gy: float,
    goal_tol: float,
    terrain: TerrainField | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cost-to-go bound of ``(grid, goal, tolerance)``: over the cell costs, or over the
    least pace per cell under ``terrain``'s time objective (cached per map).

    The potentials fall along any segment by at most its line integral of the (least) weight,
    so they bound the cost (or time) to the goal disc of every path, any-angle ones included:
    Theta*'s ``heuristic="cost-to-go"`` reads them at the corners.
    """
    if terrain is not None and terrain.objective == "time":
        entry: _BoundEntry = _TIME_FIELDS.get(
            grid, gx, gy, goal_tol, terrain.vehicle, terrain.speed
        )
        out = entry.get()
        assert out is not None  # no deadline
        return out
    return _bound_fields(grid, gx, gy, goal_tol)


def _heading_error_deg(yaw: float, goal_heading: float) -> float:
    """Absolute heading difference, degrees."""
    return math.degrees(abs(float(_wrap(yaw - goal_heading))))


def _already_there(
    grid: GridMap,
    opts: SteeringLatticeOptions,
    s_xy: tuple[float, float],
    g_xy: tuple[float, float],
    start_yaw: float,
    goal_heading: float | None,
) -> bool:
    """Whether the start already meets the goal test (within tolerance, heading included)."""
    start_goal_m = math.hypot(s_xy[0] - g_xy[0], s_xy[1] - g_xy[1])
    return grid.metres_to_cells(start_goal_m) <= opts.goal_tolerance_cells and (
        goal_heading is None
        or _heading_error_deg(start_yaw, goal_heading) <= opts.goal_heading_tolerance_deg + 1e-9
    )


# ---------------------------------------------------------------------------- the search
class _Search:
    """One query's search: its tables, the map's workspace, the open list and the kernel state.

    :meth:`step` is the ``step`` callback of :func:`~terrapath.search._common.run_chunked`.
    """

    def __init__(
        self,
        grid: GridMap,
        opts: SteeringLatticeOptions,
        lat: _Lattice,
        s_cells: tuple[float, float],
        g_cells: tuple[float, float],
        terr: _Terrain | None = None,
    ) -> None:
        self.grid, self.lat, self.terr = grid, lat, terr
        self.sx, self.sy = s_cells
        self.gx, self.gy = g_cells
        self.w = opts.heuristic_weight
        self.goal_tol = opts.goal_tolerance_cells
        self.hscale = self.w * (grid.min_cost if terr is None else terr.wmin)
        self.use_field = opts.heuristic == "cost-to-go"
        self.fields = (_EMPTY2, _EMPTY2, _EMPTY2)
        self.ws = _workspace(grid, lat.nbins)
        self.tag = self.ws.next_tag()
        self.heap = self.ws.heap
        self.state = np.zeros(N_STATE_LATTICE, dtype=np.int64)  # set by seed()
        self.fstate = np.full(N_FSTATE_LATTICE, np.inf)

    def seed(
        self,
        start_goal_m: float,
        start_yaw: float,
        stats: dict[str, Any],
        deadline: float | None = None,
    ) -> bool:
        """Open the start's bucket with key ``w h`` (``stats`` gets the heuristic's figures).

        False when ``deadline`` (a ``perf_counter`` time) passed before the cost-to-go fields
        were ready (their progress is kept for the next query): nothing is opened then.
        """
        grid, lat, ws = self.grid, self.lat, self.ws
        ny, nx = grid.shape
        cx = min(max(math.floor(self.sx), 0), nx - 1)
        cy = min(max(math.floor(self.sy), 0), ny - 1)
        b0 = (cy * nx + cx) * lat.nbins + lat.start_bin
        ws.stamp[b0] = self.tag
        ws.g[b0] = 0.0
        ws.li[b0] = 0
        ws.lj[b0] = 0
        ws.bdir[b0] = lat.n_dirs
        ws.parent[b0] = -1
        h0 = self.hscale * max(grid.metres_to_cells(start_goal_m) - self.goal_tol, 0.0)
        if self.use_field:
            tf = time.perf_counter()
            if self.terr is not None and self.terr.time:
                f = self.terr.field
                entry: _BoundEntry = _TIME_FIELDS.get(
                    grid, self.gx, self.gy, self.goal_tol, f.vehicle, f.speed
                )
            else:
                entry = _FIELDS.get(grid, self.gx, self.gy, self.goal_tol)
            fields = entry.get(deadline)
            stats["heuristic_field_s"] = time.perf_counter() - tf
            if fields is None:
                return False
            self.fields = fields
            dx, dy = self.gx - self.sx, self.gy - self.sy
            hf = float(lattice_heuristic_at(*self.fields, self.sx, self.sy))
            hf += float(
                turn_bound(dx, dy, math.hypot(dx, dy), start_yaw, self.goal_tol, lat.penalty_cells)
            )
            stats["heuristic_at_start"] = float(grid.cells_to_metres(hf))
            h0 = max(h0, self.w * hf)
        keys, ties, items = self.heap
        keys[0], ties[0], items[0] = h0, 0.0, b0
        self.state = new_state(1, b0, -1, -1)  # + goal parent bucket, goal direction
        return True

    def expansions(self) -> int:
        """Expansions so far."""
        return int(self.state[ST_EXPANSIONS])

    def step(self, todo: int) -> bool:
        """Run at most ``todo`` expansions; True when the kernel stopped only at that limit."""
        lat, ws = self.lat, self.ws
        self.heap = lattice_search(
            self.grid.cost, self.sx, self.sy, lat.delta, lat.off_i, lat.off_j, lat.step_min,
            lat.dir_bin, lat.nbins, lat.succ, lat.succ_n, lat.turn_cost, lat.goal_ok,
            self.gx, self.gy, self.goal_tol, self.hscale, self.w, int(self.use_field),
            *self.fields, lat.theta, lat.penalty_cells,
            ws.g, ws.li, ws.lj, ws.bdir, ws.parent, ws.stamp, self.tag,
            *self.heap, self.state, self.fstate, todo,
            None if self.terr is None else self.terr.kernel,
        )  # fmt: skip
        return self.state[ST_STATUS] == LIMIT

    def finish(self) -> None:
        """Keep the (possibly grown) heap arrays in the workspace for the next query."""
        self.ws.heap = self.heap

    def lattice_path(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """``(gi, gj, gd, objective)``: lattice offsets (1 / delta cell) and step directions from
        the start to the goal (FOUND, the landing step included) or to the best state (TIMEOUT),
        and the objective of that state (cells x cost)."""
        ws, lat, state = self.ws, self.lat, self.state
        found = int(state[ST_STATUS]) == FOUND
        node = int(state[ST_GOAL_PARENT]) if found else int(state[ST_NODE])
        gi, gj, gd = extract_lattice_path(ws.parent, ws.li, ws.lj, ws.bdir, node)
        if not found:
            return gi, gj, gd, float(ws.g[node])
        k = int(state[ST_GOAL_DIR])
        gi = np.append(gi, gi[-1] + lat.off_i[k])
        gj = np.append(gj, gj[-1] + lat.off_j[k])
        gd = np.append(gd, k)
        return gi, gj, gd, float(self.fstate[FS_GOAL_G])


def _world_poses(
    grid: GridMap, search: _Search, s_xy: tuple[float, float], start_yaw: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """``(xy, yaw, objective)``: the path's points in world metres (from exactly ``s_xy``), the
    heading of the step reaching each, and its objective (cost x metres)."""
    gi, gj, gd, objective_cells = search.lattice_path()
    delta, theta = float(search.lat.delta), search.lat.theta
    cells_xy = np.stack([search.sx + gi / delta, search.sy + gj / delta], axis=1)
    xy = grid.grid_to_world(cells_xy)
    xy[0] = s_xy  # exactly the caller's start, not its round trip through cell units
    yaw = np.empty(len(gd))
    yaw[0] = start_yaw
    yaw[1:] = theta[gd[1:]]
    return xy, yaw, float(grid.cells_to_metres(objective_cells))


def _path_stats(
    opts: SteeringLatticeOptions,
    xy: np.ndarray,
    yaw: np.ndarray,
    objective: float,
    g_xy: tuple[float, float],
    goal_heading: float | None,
) -> dict[str, float]:
    """``objective``, ``turn_penalty``, ``goal_distance_m`` and ``goal_heading_error_deg``."""
    stats = {
        "objective": objective,
        "turn_penalty": float(opts.turn_penalty_per_rad * np.abs(_wrap(np.diff(yaw))).sum()),
        "goal_distance_m": float(math.hypot(xy[-1, 0] - g_xy[0], xy[-1, 1] - g_xy[1])),
    }
    if goal_heading is not None:
        stats["goal_heading_error_deg"] = _heading_error_deg(float(yaw[-1]), goal_heading)
    return stats


def _no_path_reason(
    expansions: int, opts: SteeringLatticeOptions, lim_deg: float, goal_heading: float | None
) -> str:
    """Why an exhausted search found nothing, in words."""
    return (
        f"every reachable (cell, heading) state ({expansions}) was expanded without a step that "
        f"lands within {opts.goal_tolerance_cells:g} cells of the goal"
        + (
            ""
            if goal_heading is None
            else f" heading within {opts.goal_heading_tolerance_deg:g} deg of goal_heading"
        )
        + f" while turning at most {lim_deg:g} deg per step"
    )


# ---------------------------------------------------------------------------- adapter
def plan_steering_lattice(
    grid: GridMap,
    start: PointLike,
    goal: PointLike,
    options: SteeringLatticeOptions | None = None,
    *,
    heading: float = 0.0,
    goal_heading: float | None = None,
    vehicle: Vehicle | None = None,
    terrain: TerrainField | None = None,
) -> PlanResult:
    """Plan a steering-limited path over the report's interpolated lattice.

    Parameters
    ----------
    grid : GridMap
        The map; the vehicle is treated as a point (plan on an inflated map to keep the body
        clear).
    start, goal : (float, float)
        World coordinates, metres. Not snapped: the path starts exactly at ``start`` and ends
        within ``goal_tolerance_cells`` of ``goal``.
    options : SteeringLatticeOptions, optional
    heading : float
        Start yaw, radians (CCW from +x): the first step turns at most the steering limit from it.
    goal_heading : float or None
        Goal yaw, radians; when given the last step's heading must be within
        ``goal_heading_tolerance_deg`` of it. ``None``: any heading.
    vehicle : Vehicle, str or None
        Only used when ``max_heading_change_deg`` is ``None`` (the limit is then derived from its
        minimum turning radius); a string names a preset (``"car"``), anything else that is not
        a :class:`~terrapath.Vehicle` raises ``InvalidParameter``. The body is not checked: the
        map should be inflated for it (``tp.plan`` does so when given a vehicle).
    terrain : TerrainField or None
        Set by ``tp.plan`` on a map with an ``elevation`` layer or for ``objective="time"``:
        every piece of every step, in the cell it crosses, must keep the pitch and roll (of the
        step's heading) within the vehicle's limits
        (:func:`terrapath._core.terrain_moves.segment_terrain`). With the cost objective the
        step costs stay the line integral; with time they are seconds, each piece's pace at
        least ``1 / v_curv`` of the step's curvature (heading change / length), the turn
        penalties are not used and the heuristic is in seconds (distance x ``1 / top`` speed,
        and the cost-to-go bound over the least pace per cell, :func:`heuristics.min_pace`), so
        ``EXACT`` at ``w = 1`` keeps its meaning. ``stats["objective_kind"]`` names the
        objective.

    Returns
    -------
    PlanResult
        ``path``: the lattice points from ``start`` to the landing point of the last step (world
        metres, shape (N, 2)), ``yaw`` the heading of the step reaching each point (the start
        heading at the first), ``direction`` all +1. ``cost`` = ``path_cost(grid, path)`` (the
        line integral, no turn penalties); ``status`` is ``EXACT`` with ``heuristic_weight == 1``
        (optimal over this lattice up to the pruning of one state per (cell, heading bin)
        bucket), ``APPROXIMATE`` with ``w > 1`` (objective at most ``w`` x that),
        ``NO_PATH`` when every reachable bucket was expanded without a feasible landing step
        (or the cost-to-go bound shows the goal unreachable), ``TIMEOUT`` when a limit stopped
        the search (the path then leads to the expanded state of least heuristic). ``stats`` holds
        ``objective`` (the search's cost including turn penalties, cost x metres),
        ``turn_penalty`` (its penalty part), ``max_heading_change_deg`` (the limit used),
        ``min_turn_radius_m`` (the radius the limit implies over a one-cell step), ``delta``,
        ``n_directions``, ``n_heading_bins``, ``heuristic``, ``heuristic_weight``,
        ``suboptimality_bound`` (``w``: the objective is at most this x the optimum),
        ``heuristic_at_start`` and ``heuristic_field_s`` (cost-to-go only: the bound at the
        start, cost x metres, and the seconds spent getting the cached fields), ``goal_distance_m``
        (at most ``goal_tolerance_m``, the tolerance in metres), ``goal_heading_error_deg``
        (when a goal heading is given) and on ``TIMEOUT`` ``limit`` (and ``setup_s`` when the
        limit struck while the cost-to-go fields of a new map and goal were being computed:
        they are computed in chunks against ``max_time_s`` and kept for the next query).

    Raises
    ------
    OutOfBounds, StartBlocked, GoalBlocked
        Start or goal off the map or in a lethal cell.
    InvalidParameter
        Bad options, or a vehicle without a ``min_turn_radius`` when the limit is derived from it.
    """
    q = Query.begin("steering-lattice", grid, options, SteeringLatticeOptions)
    opts = q.options
    vehicle = as_vehicle(vehicle)  # a preset's name, or InvalidParameter naming the type
    # 1. endpoints (not snapped) and the query's successor tables
    snap_endpoints(grid, start, goal)  # validates both (OutOfBounds, StartBlocked, GoalBlocked)
    s_xy, g_xy = check_point(start, "start"), check_point(goal, "goal")
    tol_m = float(grid.cells_to_metres(opts.goal_tolerance_cells))
    q.expect_endpoints(s_xy, g_xy, tol_m)
    start_yaw = float(_wrap(heading))
    lat = _lattice(grid, opts, vehicle, start_yaw, goal_heading)
    terr = None
    if terrain is not None:
        lat, terr = _terrain_lattice(grid, lat, terrain, start_yaw)
        q.stats["objective_kind"] = terrain.objective
    w, lim = opts.heuristic_weight, lat.limit_rad
    q.stats.update(
        delta=lat.delta,
        n_directions=lat.n_dirs,
        n_heading_bins=lat.nbins,
        max_heading_change_deg=lat.limit_deg,
        min_turn_radius_m=grid.cells_to_metres(1.0 / (2.0 * math.sin(lim / 2.0)))
        if lim < math.pi
        else 0.0,
        heuristic_weight=w,
        heuristic=opts.heuristic,
        suboptimality_bound=w,
        turn_penalty_per_rad=opts.turn_penalty_per_rad,
        goal_tolerance_m=tol_m,
    )
    status = Status.EXACT if w == 1.0 else Status.APPROXIMATE
    start_goal_m = math.hypot(s_xy[0] - g_xy[0], s_xy[1] - g_xy[1])
    # 2. already there: a path of one pose (no step needed, none taken)
    if _already_there(grid, opts, s_xy, g_xy, start_yaw, goal_heading):
        path = Path(np.array([s_xy]), np.array([start_yaw]), np.ones(1, dtype=np.int8))
        q.stats.update(objective=0.0, turn_penalty=0.0, goal_distance_m=start_goal_m)
        if goal_heading is not None:
            q.stats["goal_heading_error_deg"] = _heading_error_deg(start_yaw, goal_heading)
        return q.found(status, path, 0.0, 0, length=0.0)
    # 3. seed and search in chunks (so that max_time_s is honoured)
    sx, sy = (float(v) for v in grid.world_to_grid(s_xy))
    gx, gy = (float(v) for v in grid.world_to_grid(g_xy))
    search = _Search(grid, opts, lat, (sx, sy), (gx, gy), terr)
    # The set-up counts against max_time_s: the cost-to-go fields of a new (map, goal) are
    # computed in chunks between clock checks (and kept, done or not, for the next query).
    deadline = None if opts.max_time_s is None else q.t0 + opts.max_time_s
    if not search.seed(start_goal_m, start_yaw, q.stats, deadline):
        search.finish()
        return q.timeout(0, "max_time_s", setup_s=q.elapsed_s())
    limit = run_chunked(
        search.step, search.expansions, opts.max_expansions, opts.max_time_s, q.t0, min_chunk=256
    )
    search.finish()
    expansions = search.expansions()
    if int(search.state[ST_STATUS]) == EXHAUSTED:
        reason = _no_path_reason(expansions, opts, lat.limit_deg, goal_heading)
        return q.no_path(expansions, reason=reason)
    # 4. the path (FOUND or TIMEOUT) and its result
    xy, yaw, objective = _world_poses(grid, search, s_xy, start_yaw)
    path = Path(xy, yaw, np.ones(len(yaw), dtype=np.int8))
    q.stats.update(_path_stats(opts, xy, yaw, objective, g_xy, goal_heading))
    if terr is not None and terr.time:
        q.stats.update(turn_penalty=0.0, turn_penalty_per_rad=0.0)  # not part of the time
    if int(search.state[ST_STATUS]) != FOUND:
        status = Status.TIMEOUT
        q.stats["limit"] = limit
    return q.found(status, path, path_cost(grid, path), expansions)
