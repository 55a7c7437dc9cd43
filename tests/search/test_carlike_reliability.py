"""Car-like planners: no false success, the right errors, bounded set-up (issue 13).

The rule every result keeps: a status other than NO_PATH / TIMEOUT means a path that starts at
the start and ends at the goal within the method's documented tolerance (``Query.found`` checks
it); a lethal goal is a GoalBlocked naming the goal; a table whose size would explode is refused
before it is built; the set-up of a new map and goal counts against ``max_time_s``; the caches
are safe when threads plan on one map at once.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

import terrapath as tp
from terrapath._core import footprint as F
from terrapath._core.curves import bicycle_step, wrap_angle
from terrapath._core.steering_lattice import lattice_heuristic_fields
from terrapath.errors import GoalBlocked, InvalidParameter, StartBlocked
from terrapath.maps.grid import GridMap
from terrapath.motion.primitives import arc_primitives, oriented_footprints
from terrapath.motion.vehicle import Vehicle, as_vehicle
from terrapath.search import hybrid_astar as H
from terrapath.search import steering_lattice as S
from terrapath.search._common import Query
from terrapath.search.planner import plan_scenario
from terrapath.search.result import Status

CAR_LIKE = ("hybrid-astar", "steering-lattice")


def _ends_ok(res: tp.PlanResult, start: tuple[float, float], goal: tuple[float, float]) -> None:
    """The rule of a result that reaches the goal, checked from outside."""
    assert res.path is not None
    xy = res.path.xy
    assert math.dist(xy[0], start) < 1e-6
    tol = res.stats["goal_tolerance_m"]
    assert math.dist(xy[-1], goal) <= tol + 1e-6


# ---------------------------------------------------------------------------- 1. false success
def test_tiny_steering_limit_is_no_false_success():
    # 0.1 deg of steering: a 498 m turning radius, primitives 87 m long. The default goal
    # tolerance was half of one (43 m): the start "reached" a goal 20 m away, cost 0.
    grid = GridMap(np.ones((200, 200)), resolution=0.5)
    car = Vehicle(max_steer_deg=0.1)
    for goal in ((30.0, 12.0), (40.0, 40.0)):
        res = tp.plan(grid, (10.0, 10.0), goal, "hybrid-astar", vehicle=car, max_time_s=5.0)
        assert res.stats["goal_tolerance_m"] <= max(grid.resolution, car.length_m / 2) + 1e-9
        if res.reached_goal:
            _ends_ok(res, (10.0, 10.0), goal)
            assert res.length > 0.0
        else:
            assert res.status in (Status.NO_PATH, Status.TIMEOUT)
    # Straight ahead it can drive: an analytic shot ends exactly on the goal.
    ahead = tp.plan(grid, (10.0, 10.0), (60.0, 10.0), "hybrid-astar", vehicle=car)
    assert ahead.reached_goal
    _ends_ok(ahead, (10.0, 10.0), (60.0, 10.0))
    assert ahead.length == pytest.approx(50.0, abs=0.01)


def test_default_goal_tolerance_is_unchanged_for_ordinary_vehicles():
    scn = tp.load_scenario("seed-field")
    res = plan_scenario(scn, "hybrid-astar", analytic_expansion=False, smooth=False)
    prim = res.stats["primitive_length_m"]
    assert res.stats["goal_tolerance_m"] == pytest.approx(0.5 * prim)
    _ends_ok(res, scn.start, scn.goal)


def test_query_found_refuses_a_path_off_the_goal():
    grid = GridMap(np.ones((10, 10)))
    q = Query.begin("probe", grid, None, dict)
    q.expect_endpoints((1.0, 1.0), (8.0, 8.0), 0.5)
    far = tp.Path.from_xy([[1.0, 1.0], [5.0, 5.0]])
    with pytest.raises(RuntimeError, match="bug in terrapath"):
        q.found(Status.APPROXIMATE, far, 8.0, 1)
    wrong_start = tp.Path.from_xy([[2.0, 1.0], [8.0, 8.2]])
    with pytest.raises(RuntimeError, match="starts 1 m from the start"):
        q.found(Status.EXACT, wrong_start, 8.0, 1)
    # A TIMEOUT's partial path leads towards the goal only; within tolerance is a success.
    assert q.found(Status.TIMEOUT, far, 8.0, 1).status is Status.TIMEOUT
    near = tp.Path.from_xy([[1.0, 1.0], [8.0, 8.4]])
    assert q.found(Status.EXACT, near, 8.0, 1).reached_goal


@pytest.mark.parametrize("method", CAR_LIKE)
def test_carlike_results_start_at_start_and_end_within_tolerance(method):
    for name in ("seed-field", "maze-yard", "u-turn"):
        scn = tp.load_scenario(name)
        res = plan_scenario(scn, method)
        assert res.reached_goal, (name, res.summary())
        _ends_ok(res, scn.start, scn.goal)


def test_lattice_reports_its_goal_tolerance():
    grid = GridMap(np.ones((20, 20)), resolution=1.5)
    res = tp.plan(grid, (2.0, 2.0), (25.1, 23.3), "steering-lattice")
    assert res.stats["goal_tolerance_m"] == pytest.approx(0.75)
    assert res.stats["goal_distance_m"] <= res.stats["goal_tolerance_m"] + 1e-9
    tight = tp.plan(grid, (2.0, 2.0), (25.1, 23.3), "steering-lattice", goal_tolerance_cells=0.2)
    assert tight.stats["goal_distance_m"] <= 0.3 + 1e-9


# ---------------------------------------------------------------------------- 2. errors
def test_lethal_goal_is_goal_blocked_even_when_the_start_body_collides():
    cost = np.ones((60, 60))
    cost[40:44, 40:44] = np.inf
    grid = GridMap(cost, resolution=0.5)
    # The start's body leaves the map (heading west at the edge); the goal point is lethal.
    for gh in (None, 0.0):
        with pytest.raises(GoalBlocked, match=r"goal: \(21, 21\) m lies in lethal cell"):
            tp.plan(
                grid, (0.3, 5.0), (21.0, 21.0), "hybrid-astar", heading=math.pi, goal_heading=gh
            )
    with pytest.raises(StartBlocked, match="start"):
        tp.plan(grid, (0.3, 5.0), (10.0, 10.0), "hybrid-astar", heading=math.pi)
    with pytest.raises(StartBlocked, match=r"start: \(20.5, 20.5\) m lies in lethal cell"):
        tp.plan(grid, (20.5, 20.5), (21.0, 21.0), "hybrid-astar")
    # The goal's body cannot stand anywhere beside the block: every heading collides.
    cost2 = np.ones((60, 60))
    cost2[:, 30] = np.inf
    cost2[:, 32] = np.inf
    with pytest.raises(GoalBlocked, match="every heading"):
        tp.plan(GridMap(cost2, resolution=0.5), (5.0, 5.0), (15.75, 15.0), "hybrid-astar")


def test_vehicle_given_by_name_or_refused():
    grid = GridMap(np.ones((40, 40)), resolution=0.5)
    car = tp.vehicle_preset("car")
    assert as_vehicle("car") == car and as_vehicle(None) is None
    res = tp.plan(
        grid, (3.0, 3.0), (15.0, 12.0), "steering-lattice", vehicle="car",
        max_heading_change_deg=None,
    )  # fmt: skip
    lim = S.heading_change_limit_deg(car.min_turn_radius, 0.5)
    assert res.stats["max_heading_change_deg"] == pytest.approx(lim)
    hyb = tp.plan(grid, (3.0, 3.0), (15.0, 12.0), "hybrid-astar", vehicle="car")
    assert hyb.stats["turn_radius_m"] == pytest.approx(car.min_turn_radius)
    for bad in (3, "tank", {"length_m": 2.0}):
        for method in ("steering-lattice", "hybrid-astar", "astar"):
            with pytest.raises(InvalidParameter, match="vehicle"):
                tp.plan(grid, (3.0, 3.0), (15.0, 12.0), method, vehicle=bad)
    with pytest.raises(InvalidParameter, match="vehicle"):  # the adapter called directly
        S.plan_steering_lattice(grid, (3.0, 3.0), (15.0, 12.0), vehicle=3)  # type: ignore[arg-type]


def test_point_methods_plan_for_the_vehicle_body():
    cost = np.ones((40, 40))
    cost[10:30, 20] = np.inf
    grid = GridMap(cost)
    wide = Vehicle(length_m=1200.0, width_m=1000.0, wheelbase_m=1.0)
    for method in ("astar", "theta-star", "steering-lattice"):
        with pytest.raises(StartBlocked, match="only after inflation by 500 m"):
            tp.plan(grid, (5.5, 20.5), (35.5, 20.5), method, vehicle=wide)
    quad = Vehicle(length_m=2.0, width_m=1.2, wheelbase_m=1.2)  # 0.6 m: the edge neighbours
    res = tp.plan(grid, (5.5, 20.5), (35.5, 20.5), "astar", vehicle=quad)
    same = tp.plan(grid.inflate_for(quad), (5.5, 20.5), (35.5, 20.5), "astar")
    assert res.cost == pytest.approx(same.cost) and np.array_equal(res.path.xy, same.path.xy)
    assert res.cost > plain_cost(grid)
    # A map inflated already (plan_scenario's) is not inflated again; inflate_m=0 plans as given.
    again = tp.plan(grid.inflate_for(quad), (5.5, 20.5), (35.5, 20.5), "astar", vehicle=quad)
    assert again.cost == pytest.approx(same.cost)
    raw = tp.plan(grid, (5.5, 20.5), (35.5, 20.5), "astar", vehicle=wide, inflate_m=0.0)
    assert raw.cost == pytest.approx(plain_cost(grid))


def plain_cost(grid: GridMap) -> float:
    return tp.plan(grid, (5.5, 20.5), (35.5, 20.5), "astar").cost


# ---------------------------------------------------------------------------- 5. bounds
def test_tiny_steering_lock_is_refused_before_allocating():
    grid = GridMap(np.ones((200, 200)), resolution=0.5)
    t0 = time.perf_counter()
    with pytest.raises(InvalidParameter, match=r"MiB, more than the limit of 1024 MiB"):
        tp.plan(grid, (10, 10), (80, 80), "hybrid-astar", vehicle=Vehicle(max_steer_deg=1e-6))
    assert time.perf_counter() - t0 < 5.0
    with pytest.raises(InvalidParameter, match="max_steer_deg=1e-06"):
        arc_primitives(Vehicle(max_steer_deg=1e-6), 0.5)
    # The limit is an option: the quad's tables are small, a tiny limit refuses them too.
    with pytest.raises(InvalidParameter, match=r"footprint table|samples"):
        tp.plan(grid, (10, 10), (80, 80), "hybrid-astar", max_table_mib=0.01)
    assert tp.plan(grid, (10, 10), (30, 30), "hybrid-astar", max_table_mib=64).reached_goal


def test_big_bodies_fail_or_plan_in_bounded_time():
    cost = np.ones((200, 200))
    cost[100:104, 60:140] = np.inf
    grid = GridMap(cost, resolution=0.5)
    for length in (20.0, 40.0):
        body = Vehicle(length_m=length, width_m=length / 2, wheelbase_m=0.6 * length)
        t0 = time.perf_counter()
        with pytest.raises(StartBlocked, match="footprint"):  # the body overlaps the wall
            tp.plan(grid, (40.0, 46.0), (80.0, 90.0), "hybrid-astar", vehicle=body)
        assert time.perf_counter() - t0 < 1.0  # no table was built for it
    body = Vehicle(length_m=20.0, width_m=8.0, wheelbase_m=12.0)
    t0 = time.perf_counter()
    tp.plan(grid, (20.0, 20.0), (80.0, 20.0), "hybrid-astar", vehicle=body, max_time_s=2.0)
    assert time.perf_counter() - t0 < 30.0  # 7 s of tables alone before; about 0.3 s now


def _reference_mask(rear, front, hw, nh, ns, nsh, margin, eps):
    """Every cell of the bounding square tested (the table build before it was sped up)."""
    rc = math.sqrt(max(front, -rear) ** 2 + hw * hw)
    M = math.ceil(rc + margin + eps) + 2
    mask = np.zeros((nh, ns, ns, 2 * M + 1, 2 * M + 1), dtype=bool)
    D, h = 2 * math.pi / nh, 1.0 / ns
    e = D / nsh
    for k in range(nh):
        for j in range(nsh):
            th = k * D - 0.5 * D + (j + 0.5) * e
            c, s = math.cos(th), math.sin(th)
            for sy in range(ns):
                for sx in range(ns):
                    a, b = sx * h, sy * h
                    for cy in range(-M, M + 1):
                        for cx in range(-M, M + 1):
                            d = F._rect_box_dist(
                                c,
                                s,
                                rear,
                                front,
                                hw,
                                cx - a - h,
                                cx + 1 - a,
                                cy - b - h,
                                cy + 1 - b,
                            )
                            mask[k, sy, sx, cy + M, cx + M] |= d <= margin + eps
    return mask, M


@pytest.mark.parametrize(
    "body",
    [
        (-0.3, 1.1, 0.37, 8, 4, 3, 0.01),
        (-1.0, 3.5, 1.2, 6, 2, 2, 0.05),
        (-0.1, 0.2, 0.05, 4, 3, 1, 0.0),
    ],
)
def test_footprint_mask_equals_the_exhaustive_build(body):
    fast, m1 = F.build_footprint_mask(*body, 1e-9)
    slow, m2 = _reference_mask(*body, 1e-9)
    assert m1 == m2 and np.array_equal(fast, slow)


def test_arc_samples_equal_the_bicycle_model():
    v = Vehicle()
    prims = arc_primitives(v, 0.25, 12, 3, reverse=True)
    nh, P, S_, _ = prims.samples.shape
    length = float(prims.length_cells[0])
    for k in range(nh):
        for p in range(P):
            for j in range(S_):
                want = bicycle_step(
                    0.0, 0.0, wrap_angle(k * 2 * math.pi / nh), prims.steer_rad[p],
                    int(prims.direction[p]) * length * (j + 1) / S_, v.wheelbase_m / 0.25,
                )  # fmt: skip
                # compiled as one loop the rounding may differ by an ulp (yaw pi or -pi)
                x, y, yaw = prims.samples[k, p, j]
                assert (x, y) == pytest.approx(want[:2], rel=1e-13, abs=1e-13)
                assert abs(wrap_angle(yaw - want[2])) < 1e-12


def test_footprint_table_size_is_checked_first():
    big = Vehicle(length_m=120.0, width_m=110.0, wheelbase_m=72.0)  # 1.2 GiB of table
    t0 = time.perf_counter()
    with pytest.raises(InvalidParameter, match=r"footprint table .* MiB"):
        oriented_footprints(big, 1.0)
    assert time.perf_counter() - t0 < 1.0
    assert oriented_footprints(Vehicle(), 0.25, max_bytes=1 << 24).n_headings == 72


# ---------------------------------------------------------------------------- 5. set-up time
def test_lattice_field_setup_counts_against_max_time():
    rng = np.random.default_rng(3)
    grid = GridMap(1.0 + rng.random((1500, 1500)), resolution=0.5)
    tp.plan(GridMap(np.ones((30, 30))), (2, 2), (12, 12), "steering-lattice")  # kernels loaded
    limit = 0.05
    t0 = time.perf_counter()
    res = tp.plan(grid, (10.0, 10.0), (30.0, 30.0), "steering-lattice", max_time_s=limit)
    took = time.perf_counter() - t0
    assert res.status is Status.TIMEOUT and res.stats["limit"] == "max_time_s"
    assert "setup_s" in res.stats and res.path is None
    assert took < 2 * limit + 0.6  # O(map) arrays of 2.25 M corners; the fields took 2-3 s
    # The progress is kept: repeated short queries finish the fields, then plan.
    for _ in range(200):
        res = tp.plan(grid, (10.0, 10.0), (30.0, 30.0), "steering-lattice", max_time_s=0.2)
        if "setup_s" not in res.stats:
            break
    assert "setup_s" not in res.stats  # the fields are done ...
    res = tp.plan(grid, (10.0, 10.0), (30.0, 30.0), "steering-lattice")  # ... and the search runs
    assert res.reached_goal and "setup_s" not in res.stats
    gx, gy = (float(v) for v in grid.world_to_grid((30.0, 30.0)))
    done = S._bound_fields(grid, gx, gy, 0.5)
    fresh = lattice_heuristic_fields(grid.cost, gx, gy, 0.5)
    assert all(np.array_equal(a, b) for a, b in zip(done, fresh, strict=True))


def test_hybrid_backward_setup_counts_against_max_time():
    cost = np.ones((2000, 2000))
    cost[0:1990, 1000] = np.inf  # the lazy backward search must go round the wall
    grid = GridMap(cost, resolution=0.5)
    tp.plan(GridMap(np.ones((60, 60)), 0.5), (3, 3), (20, 20), "hybrid-astar")
    start, goal = (10.0, 10.0), (990.0, 10.0)
    t0 = time.perf_counter()
    res = tp.plan(grid, start, goal, "hybrid-astar", max_time_s=0.1)
    took = time.perf_counter() - t0
    assert res.status is Status.TIMEOUT and "setup_s" in res.stats and res.path is None
    assert took < 2 * 0.1 + 0.8  # O(map) workspaces; the backward search alone took seconds
    first = res.stats["heuristic_expansions"]
    res2 = tp.plan(grid, start, goal, "hybrid-astar", max_time_s=0.1)
    assert res2.stats["heuristic_expansions"] > first  # resumed, not restarted


# ---------------------------------------------------------------------------- 6. threads
def _fingerprint(res: tp.PlanResult) -> tuple:
    xy = None if res.path is None else np.round(res.path.xy, 9).tobytes()
    return res.status, round(res.cost, 9), xy


@pytest.mark.parametrize("method", CAR_LIKE)
def test_four_threads_on_one_new_map_equal_serial(method):
    rng = np.random.default_rng(11)
    cost = 1.0 + 2.0 * rng.random((120, 120))
    cost[30:90, 60] = np.inf
    queries = [((5.0 + i, 5.0), (50.0 + (i % 3), 40.0 + i)) for i in range(8)]
    serial_map = GridMap(cost.copy(), resolution=0.5)
    limits = {"max_time_s": None, "max_expansions": 200_000}  # no clock: deterministic
    want = [_fingerprint(tp.plan(serial_map, s, g, method, **limits)) for s, g in queries]
    shared = GridMap(cost.copy(), resolution=0.5)  # new: fields and tables built under threads
    got: dict[int, list] = {}
    errors: list[BaseException] = []

    def work(t: int) -> None:
        try:
            got[t] = [_fingerprint(tp.plan(shared, s, g, method, **limits)) for s, g in queries]
        except BaseException as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(t,)) for t in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors
    for t in range(4):
        assert got[t] == want


def test_a_put_bound_is_seen_by_every_thread():
    # The drive's incremental re-planner puts repaired fields and plans in its own thread;
    # the lattice's field cache is shared, so a put from any thread is read by all.
    grid = GridMap(np.ones((40, 40)), resolution=0.5)
    goal = (15.0, 15.0)
    gx, gy = (float(v) for v in grid.world_to_grid(goal))
    zeros = tuple(np.zeros_like(f) for f in lattice_heuristic_fields(grid.cost, gx, gy, 0.5))
    S.remember_bound_fields(grid, (gx, gy), 0.5, zeros)  # type: ignore[arg-type]
    out: list[float] = []
    th = threading.Thread(
        target=lambda: out.append(
            tp.plan(grid, (2.0, 2.0), goal, "steering-lattice").stats["heuristic_at_start"]
        )
    )
    th.start()
    th.join()
    assert out and out[0] < 5.0  # the zero fields (plus the turn bound), not the real ones (18+)
    assert H._BACKWARD._per_thread and S._WORKSPACES._per_thread and not S._FIELDS._per_thread
