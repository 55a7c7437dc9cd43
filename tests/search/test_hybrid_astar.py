"""Hybrid A*: optimality against exact Dubins/Reeds-Shepp curves, kinematic and footprint invariants,
goal heading modes, limits, heuristics and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terrapath.errors import GoalBlocked, InvalidParameter, OutOfBounds, StartBlocked
from terrapath.maps.grid import GridMap
from terrapath.motion.dubins import dubins_distance
from terrapath.motion.primitives import body_overlaps_lethal
from terrapath.motion.reeds_shepp import reeds_shepp_distance
from terrapath.motion.vehicle import Vehicle
from terrapath.path.metrics import path_cost
from terrapath.scenarios import load_scenario
from terrapath.search import hybrid_astar as HA
from terrapath.search.heuristics import cost_to_go
from terrapath.search.hybrid_astar import HybridAStarOptions, plan_hybrid_astar
from terrapath.search.hybrid_smoother import max_run_curvature
from terrapath.search.result import Status

CAR = Vehicle()
R = CAR.min_turn_radius


def _assert_feasible(grid, path, vehicle=CAR):
    """Curvature within 1/R (+2%) on every same-direction run and no body overlap at any pose."""
    assert max_run_curvature(path) <= 1.02 / vehicle.min_turn_radius
    for (x, y), yaw in zip(path.xy, path.yaw, strict=True):
        assert not body_overlaps_lethal(grid, vehicle, (x, y, yaw)), (x, y, yaw)


def _length_opts(model, **kw):
    """Options whose objective is plain length on a uniform map (every penalty neutral)."""
    return HybridAStarOptions(
        motion_model=model,
        smooth=False,
        non_straight_penalty=1.0,
        steer_change_penalty=1.0,
        reverse_penalty=1.0,
        gear_change_penalty_m=0.0,
        **kw,
    )


def _random_pose(rng, lo, hi):
    return (
        float(rng.uniform(lo, hi)),
        float(rng.uniform(lo, hi)),
        float(rng.uniform(-math.pi, math.pi)),
    )


# ------------------------------------------------------------------------------ exact curves
@pytest.mark.parametrize("model", ["dubins", "reeds-shepp"])
def test_open_field_matches_exact_curve(model):
    grid = GridMap(np.ones((50, 50)), 1.0)
    dist = dubins_distance if model == "dubins" else reeds_shepp_distance
    rng = np.random.default_rng(3)
    try:
        import ompl.base as ob
    except ImportError:  # pragma: no cover - the OMPL check is optional
        ob = None
    for _ in range(6):
        s = _random_pose(rng, 12, 38)
        g = _random_pose(rng, 12, 38)
        res = plan_hybrid_astar(
            grid, s[:2], g[:2], _length_opts(model), heading=s[2], goal_heading=g[2]
        )
        assert res.status is Status.APPROXIMATE
        d = dist(s, g, R)
        if ob is not None:
            space = ob.DubinsStateSpace(R) if model == "dubins" else ob.ReedsSheppStateSpace(R)
            a, b = space.allocState(), space.allocState()
            a.setXY(*s[:2])
            a.setYaw(s[2])
            b.setXY(*g[:2])
            b.setYaw(g[2])
            assert space.distance(a, b) == pytest.approx(d, rel=1e-9)
        curve = res.stats["curve_length_m"]
        assert curve >= d * (1 - 1e-9)  # shorter than the optimum would break the steering limit
        assert curve <= 1.03 * d
        # the polyline of samples is a little shorter than the arcs it samples
        assert d * (1 - 0.01) <= res.length <= curve + 1e-9
        assert np.allclose(res.path.xy[-1], g[:2], atol=1e-6)
        assert abs(math.remainder(res.path.yaw[-1] - g[2], 2 * math.pi)) < 1e-6
        assert res.cost == pytest.approx(path_cost(grid, res.path))
        _assert_feasible(grid, res.path)


@pytest.mark.parametrize("model", ["dubins", "reeds-shepp"])
def test_search_without_long_shots_stays_near_optimal(model):
    """With shots only near the goal, the primitive chain itself must be near the optimal curve."""
    grid = GridMap(np.ones((40, 60)), 1.0)
    s, g = (8.0, 20.0, 0.0), (50.0, 24.0, 0.5)
    opts = _length_opts(model, analytic_max_length_m=6.0, heuristic_weight=1.0)
    res = plan_hybrid_astar(grid, s[:2], g[:2], opts, heading=s[2], goal_heading=g[2])
    d = (dubins_distance if model == "dubins" else reeds_shepp_distance)(s, g, R)
    assert res.status is Status.APPROXIMATE and res.expansions > 10
    assert d * (1 - 1e-9) <= res.stats["curve_length_m"] <= 1.03 * d
    _assert_feasible(grid, res.path)


# ------------------------------------------------------------------------------ invariants
def _obstacle_map(rng, n=40, res=1.0):
    cost = rng.uniform(1.0, 3.0, (n, n))
    for _ in range(10):
        x0, y0 = rng.integers(0, n - 4, 2)
        w, h = rng.integers(1, 5, 2)
        cost[y0 : y0 + h, x0 : x0 + w] = np.inf
    return GridMap(cost, res)


@pytest.mark.parametrize("model", ["dubins", "reeds-shepp"])
@pytest.mark.parametrize("smooth", [False, True])
def test_random_obstacle_maps_feasible(model, smooth):
    rng = np.random.default_rng(11 if smooth else 12)
    done = 0
    for _ in range(20):
        grid = _obstacle_map(rng)
        s = _random_pose(rng, 3, 37)
        g = _random_pose(rng, 3, 37)
        if body_overlaps_lethal(grid, CAR, s) or body_overlaps_lethal(grid, CAR, g):
            continue
        res = plan_hybrid_astar(
            grid,
            s[:2],
            g[:2],
            HybridAStarOptions(motion_model=model, smooth=smooth, max_expansions=20000),
            heading=s[2],
            goal_heading=g[2],
        )
        if res.path is None:
            assert res.status is Status.NO_PATH
            continue
        done += 1
        assert (
            np.allclose(res.path.xy[0], s[:2])
            and abs(math.remainder(res.path.yaw[0] - s[2], 2 * math.pi)) < 1e-9
        )
        assert res.cost == pytest.approx(path_cost(grid, res.path)) and math.isfinite(res.cost)
        _assert_feasible(grid, res.path)
        if model == "dubins":
            assert (res.path.direction == 1).all()
        assert res.stats["n_cusps"] == int((np.diff(res.path.direction.astype(int)) != 0).sum())
    assert done >= 8


def test_seed_field_and_u_turn():
    scn = load_scenario("seed-field")
    for model in ("dubins", "reeds-shepp"):
        res = plan_hybrid_astar(
            scn.grid,
            scn.start,
            scn.goal,
            HybridAStarOptions(motion_model=model),
            heading=scn.heading,
            goal_heading=scn.goal_heading,
            vehicle=scn.vehicle,
        )
        assert res.reached_goal
        assert np.linalg.norm(res.path.xy[-1] - np.array(scn.goal)) <= 0.75
        _assert_feasible(scn.grid, res.path, scn.vehicle)
    uturn = load_scenario("u-turn")
    kw = dict(heading=uturn.heading, goal_heading=uturn.goal_heading, vehicle=uturn.vehicle)
    # The scenario's goal (5 m past the wall, heading north) leaves room for a forward loop.
    fwd = plan_hybrid_astar(uturn.grid, uturn.start, uturn.goal, HybridAStarOptions(), **kw)
    assert fwd.reached_goal and (fwd.path.direction == 1).all()
    _assert_feasible(uturn.grid, fwd.path, uturn.vehicle)
    # 3 m past the wall, arriving north leaves the body 3 cm above it at the bottom of the tightest
    # final arc: less than the footprint table's slack, so forward only a clear NO_PATH is right,
    # while with reverse a path with a cusp exists.
    tight = (uturn.goal[0], 23.5)
    fwd = plan_hybrid_astar(uturn.grid, uturn.start, tight, HybridAStarOptions(), **kw)
    assert fwd.status in (Status.APPROXIMATE, Status.NO_PATH)
    if fwd.path is not None:
        _assert_feasible(uturn.grid, fwd.path, uturn.vehicle)
    loop = plan_hybrid_astar(
        uturn.grid,
        uturn.start,
        tight,
        heading=uturn.heading,
        goal_heading=None,
        vehicle=uturn.vehicle,
    )
    assert loop.reached_goal and loop.stats["n_cusps"] == 0 and (loop.path.direction == 1).all()
    _assert_feasible(uturn.grid, loop.path, uturn.vehicle)
    rs = plan_hybrid_astar(
        uturn.grid, uturn.start, tight, HybridAStarOptions(motion_model="reeds-shepp"), **kw
    )
    assert rs.reached_goal and rs.stats["n_cusps"] >= 1
    assert (rs.path.direction == -1).any()
    _assert_feasible(uturn.grid, rs.path, uturn.vehicle)


def test_three_point_turn_in_a_corridor():
    """Facing a dead end in a corridor too narrow to loop: only reversing (a cusp) turns round."""
    cost = np.full((12, 40), np.inf)
    cost[3:9, 1:39] = 1.0  # a 6 m wide corridor (the turning circle needs 4.2 m plus the body)
    grid = GridMap(cost, 1.0)
    opts = HybridAStarOptions(motion_model="reeds-shepp", max_expansions=100000)
    res = plan_hybrid_astar(grid, (20.0, 6.0), (10.0, 6.0), opts, heading=0.0, goal_heading=math.pi)
    assert res.reached_goal and res.stats["n_cusps"] >= 1
    _assert_feasible(grid, res.path)
    fwd = plan_hybrid_astar(
        grid,
        (20.0, 6.0),
        (10.0, 6.0),
        HybridAStarOptions(max_expansions=100000),
        heading=0.0,
        goal_heading=math.pi,
    )
    if fwd.path is not None:  # a forward loop, if one fits, must still be feasible
        _assert_feasible(grid, fwd.path)


# ------------------------------------------------------------------------------ goal heading modes
def test_goal_heading_modes():
    grid = GridMap(np.ones((40, 40)), 1.0)
    s, g = (10.0, 10.0), (28.0, 26.0)
    fixed = plan_hybrid_astar(grid, s, g, heading=0.0, goal_heading=1.0)
    assert abs(math.remainder(fixed.path.yaw[-1] - 1.0, 2 * math.pi)) < 1e-6
    assert fixed.stats["goal_heading_mode"] == "fixed"
    either = plan_hybrid_astar(
        grid, s, g, HybridAStarOptions(goal_heading_mode="either"), heading=0.0, goal_heading=-2.5
    )
    end = either.path.yaw[-1]
    assert (
        min(
            abs(math.remainder(end + 2.5, 2 * math.pi)),
            abs(math.remainder(end + 2.5 - math.pi, 2 * math.pi)),
        )
        < 1e-6
    )
    # the "either" path is no longer than the better of the two fixed ones
    f1 = plan_hybrid_astar(grid, s, g, heading=0.0, goal_heading=-2.5)
    f2 = plan_hybrid_astar(grid, s, g, heading=0.0, goal_heading=-2.5 + math.pi)
    assert (
        either.stats["curve_length_m"]
        <= min(f1.stats["curve_length_m"], f2.stats["curve_length_m"]) + 1e-6
    )
    anyh = plan_hybrid_astar(grid, s, g, heading=0.0, goal_heading=None)
    assert anyh.stats["goal_heading_mode"] == "any" and anyh.reached_goal
    assert np.linalg.norm(anyh.path.xy[-1] - np.array(g)) <= 0.75
    assert anyh.stats["curve_length_m"] <= fixed.stats["curve_length_m"] + 1e-6
    with pytest.raises(InvalidParameter, match="goal_heading"):
        plan_hybrid_astar(
            grid,
            s,
            g,
            HybridAStarOptions(goal_heading_mode="fixed"),
            heading=0.0,
            goal_heading=None,
        )


def test_goal_by_tolerance_without_analytic_expansion():
    grid = GridMap(np.ones((40, 40)), 1.0)
    gyaw = math.radians(
        80.0
    )  # on the primitives' heading lattice (20 degrees at 1 m cells, 5 steers)
    opts = HybridAStarOptions(analytic_expansion=False, goal_tolerance_m=0.75, smooth=False)
    res = plan_hybrid_astar(grid, (8.0, 8.0), (26.0, 30.0), opts, heading=0.0, goal_heading=gyaw)
    assert (
        res.reached_goal
        and res.stats["reached"] == "tolerance"
        and not res.stats["analytic_shot_used"]
    )
    assert np.linalg.norm(res.path.xy[-1] - np.array([26.0, 30.0])) <= 0.75 + 1e-9
    assert abs(math.remainder(res.path.yaw[-1] - gyaw, 2 * math.pi)) <= math.radians(5.0) + 1e-9
    _assert_feasible(grid, res.path)


# ------------------------------------------------------------------------------ limits
def test_timeout_returns_partial_path_and_no_path():
    scn = load_scenario("seed-field")
    res = plan_hybrid_astar(
        scn.grid,
        scn.start,
        scn.goal,
        HybridAStarOptions(max_expansions=30, analytic_expansion=False),
        heading=scn.heading,
    )
    assert res.status is Status.TIMEOUT and res.stats["limit"] == "max_expansions"
    assert res.expansions == 30 and res.path is not None and len(res.path) > 1
    assert np.allclose(res.path.xy[0], scn.start)
    _assert_feasible(scn.grid, res.path)
    timed = plan_hybrid_astar(
        scn.grid,
        scn.start,
        scn.goal,
        HybridAStarOptions(max_time_s=0.003, analytic_expansion=False, heuristic_weight=1.0),
        heading=scn.heading,
    )
    assert timed.status in (Status.TIMEOUT, Status.APPROXIMATE) and timed.path is not None
    if timed.status is Status.TIMEOUT:
        assert timed.stats["limit"] == "max_time_s"
    # a walled-in goal: the grid cost-to-go proves it unreachable before any expansion
    cost = np.ones((30, 30))
    cost[15:26, 15] = cost[15:26, 25] = cost[15, 15:26] = cost[25, 15:26] = np.inf
    grid = GridMap(cost, 1.0)
    res = plan_hybrid_astar(grid, (5.0, 5.0), (20.5, 20.5), heading=0.0, goal_heading=0.0)
    assert res.status is Status.NO_PATH and res.path is None and math.isinf(res.cost)
    none = plan_hybrid_astar(
        grid,
        (5.0, 5.0),
        (20.5, 20.5),
        HybridAStarOptions(obstacle_heuristic="none", analytic_expansion=False),
        heading=0.0,
        goal_heading=0.0,
    )
    assert none.status is Status.NO_PATH and none.expansions > 100


# ------------------------------------------------------------------------------ heuristic
def test_lazy_cost_to_go_equals_full_field_and_all_modes_plan():
    scn = load_scenario("seed-field")
    grid = scn.grid
    HA._BACKWARD.clear()
    res = {}
    for mode in ("lazy", "full", "none"):
        res[mode] = plan_hybrid_astar(
            grid,
            scn.start,
            scn.goal,
            HybridAStarOptions(obstacle_heuristic=mode, max_expansions=200000),
            heading=scn.heading,
        )
        assert res[mode].reached_goal
        _assert_feasible(grid, res[mode].path)
    assert res["lazy"].stats["objective"] == pytest.approx(res["full"].stats["objective"])
    ws = HA.workspace(grid)
    entry = HA._BACKWARD.get(grid, ws.flat(*grid.world_to_cell(*scn.goal)))
    closed = entry.bstamp.reshape(ws.H, ws.W)[1:-1, 1:-1] == 2
    lazy = entry.bg.reshape(ws.H, ws.W)[1:-1, 1:-1][closed] * grid.resolution
    full = cost_to_go(grid, scn.goal)[closed]
    assert closed.sum() > 100 and np.allclose(lazy, full, rtol=1e-12)
    assert closed.sum() < grid.cost.size  # lazily: not the whole map


# ------------------------------------------------------------------------------ bad input
def test_bad_input():
    cost = np.ones((20, 20))
    cost[10, 10] = np.inf
    grid = GridMap(cost, 1.0)
    # the start cell is free but the body (1.055 m ahead of the rear axle) reaches the lethal cell
    with pytest.raises(StartBlocked, match="footprint"):
        plan_hybrid_astar(grid, (9.5, 10.5), (3.0, 3.0), heading=0.0, goal_heading=0.0)
    with pytest.raises(GoalBlocked, match="footprint"):
        plan_hybrid_astar(grid, (3.0, 3.0), (9.5, 10.5), heading=0.0, goal_heading=0.0)
    with pytest.raises(StartBlocked, match="footprint"):
        plan_hybrid_astar(
            grid, (0.1, 5.0), (3.0, 3.0), heading=0.0, goal_heading=0.0
        )  # body off the map
    with pytest.raises(OutOfBounds):
        plan_hybrid_astar(grid, (30.0, 5.0), (3.0, 3.0))
    for kw, name in (
        ({"n_steer": 4}, "n_steer"),
        ({"n_headings": 3}, "n_headings"),
        ({"motion_model": "bicycle"}, "motion_model"),
        ({"reverse_penalty": 0.5}, "reverse_penalty"),
        ({"heuristic_weight": 0.9}, "heuristic_weight"),
        ({"goal_heading_mode": "north"}, "goal_heading_mode"),
        ({"obstacle_heuristic": "fast"}, "obstacle_heuristic"),
        ({"max_time_s": 0}, "max_time_s"),
        ({"smooth": "yes"}, "smooth"),
        ({"gear_change_penalty_m": -1}, "gear_change"),
        ({"motion_model": "reeds-shepp", "reverse": False}, "reverse"),
    ):
        with pytest.raises(InvalidParameter, match=name):
            HybridAStarOptions(**kw)
    assert HybridAStarOptions(reverse=True).motion_model == "reeds-shepp"
    # cells too coarse for the 2.1 m turning circle: planned with the least radius they hold
    coarse = plan_hybrid_astar(GridMap(np.ones((10, 10)), 4.0), (5.0, 5.0), (30.0, 30.0))
    assert coarse.reached_goal and coarse.stats["turn_radius_m"] == pytest.approx(2.0 * 2**0.5)
    with pytest.raises(InvalidParameter, match="vehicle"):
        plan_hybrid_astar(grid, (3.0, 3.0), (15.0, 15.0), vehicle="quad")


def test_runs_without_jit(run_without_jit):
    code = (
        "import math, numpy as np\n"
        "from terrapath.maps.grid import GridMap\n"
        "from terrapath.search.hybrid_astar import HybridAStarOptions, plan_hybrid_astar\n"
        "from terrapath.search.hybrid_smoother import max_run_curvature\n"
        "c = np.ones((14, 14)); c[5:9, 7] = np.inf\n"
        "g = GridMap(c, 1.0)\n"
        "for m in ('dubins', 'reeds-shepp'):\n"
        "    r = plan_hybrid_astar(g, (3.0, 7.0), (11.0, 7.0), HybridAStarOptions(motion_model=m, n_headings=24,\n"
        "                          analytic_max_length_m=6.0), heading=0.0, goal_heading=0.0)\n"
        "    assert r.reached_goal, r\n"
        "    assert max_run_curvature(r.path) <= 1.02 / 2.1\n"
        "print('ok')\n"
    )
    assert "ok" in run_without_jit(code, timeout_s=240)


# ------------------------------------------------------------------------------ tail latency
def _nav2_like_map():
    """benchmarks/bench_hybrid_astar.py's nav2-384 map: 384 x 384 at 0.25 m, five lethal blocks."""
    n = 384
    cost = np.ones((n, n))
    cost[n // 2 - 48 : n // 2 + 48, n // 2 - 48 : n // 2 + 48] = np.inf
    for cx, cy, h in ((70, 80, 14), (300, 90, 20), (90, 300, 18), (290, 310, 12)):
        cost[cy - h : cy + h, cx - h : cx + h] = np.inf
    return GridMap(cost, resolution=0.25)


def test_dubins_words_reach_the_goal_and_bound_every_shot():
    """Every word the shots try ends on the goal pose, and none is shorter than the exact Dubins
    distance (the curve term of the heuristic stays a lower bound of every shot)."""
    from terrapath._core import curves as C

    rng = np.random.default_rng(3)
    for _ in range(300):
        a, b = _random_pose(rng, -10.0, 10.0), _random_pose(rng, -10.0, 10.0)
        total, tpq = C.dubins_words(*a, *b, R)
        exact = dubins_distance(a, b, R)
        finite = np.isfinite(total)
        assert finite.any()
        assert R * total[finite].min() == pytest.approx(exact, rel=1e-9, abs=1e-9)
        for w in np.flatnonzero(finite):
            poses, length = C.dubins_word_sample(*a, tpq[w], int(w), R, 0.05)
            assert length >= exact - 1e-9
            assert np.allclose(poses[-1, :2], b[:2], atol=1e-6)
            assert abs(math.remainder(poses[-1, 2] - b[2], 2 * math.pi)) < 1e-6


def test_bounded_grid_term_is_a_lower_bound_of_the_cost_to_go():
    """``obstacle_heuristic="bounded"``: the lazy search's bound never exceeds the exact grid
    cost-to-go (the full field), equals it where the search closed the cell, and, with the
    curve term, stays below the exact Dubins / Reeds-Shepp distance on an open map."""
    K = HA.K
    scn = load_scenario("seed-field")
    for grid, goal in ((scn.grid, scn.goal), (_nav2_like_map(), (80.0, 80.0))):
        rng = np.random.default_rng(5)
        full = grid.metres_to_cells(cost_to_go(grid, goal))
        ws = HA.workspace(grid)
        for _ in range(3):
            start = tuple(float(v) for v in rng.uniform(2.0, np.array(grid.size_m) - 2.0))
            HA._BACKWARD.clear()
            bw = HA._backward(
                grid, ws.flat(*grid.world_to_cell(*goal)), ws.flat(*grid.world_to_cell(*start))
            )
            keys, ties, items = bw.heap
            K.backward_advance(
                ws.hcost, ws.mask, ws.W, bw.target, grid.min_cost, bw.bg, bw.bstamp,
                keys, ties, items, bw.bstate, bw.target, 1 << 40,
            )  # fmt: skip
            for _ in range(400):
                cx, cy = int(rng.integers(grid.nx)), int(rng.integers(grid.ny))
                q = (cy + 1) * ws.W + cx + 1
                v = K.backward_bound(
                    ws.W, bw.target, grid.min_cost, bw.bg, bw.bstamp, keys, bw.bstate, q
                )
                if np.isinf(full[cy, cx]):
                    continue
                assert v <= full[cy, cx] * (1 + 1e-12) + 1e-9
                if bw.bstamp[q] == 2:
                    assert v == pytest.approx(full[cy, cx], rel=1e-12)
    # the grid term as the kernel forms it (scaled, less the offsets from the cell centres) is
    # below the exact Dubins and Reeds-Shepp distances on an open map: so is max(curve, grid)
    grid = GridMap(np.ones((160, 160)), 0.25)
    ws = HA.workspace(grid)
    rng = np.random.default_rng(8)
    r_cells = grid.metres_to_cells(R)
    scale = HybridAStarOptions().obstacle_heuristic_scale
    for _ in range(4):
        goal = _random_pose(rng, 3.0, 37.0)
        start = _random_pose(rng, 3.0, 37.0)
        HA._BACKWARD.clear()
        gcell = grid.world_to_cell(*goal[:2])
        bw = HA._backward(grid, ws.flat(*gcell), ws.flat(*grid.world_to_cell(*start[:2])))
        keys, ties, items = bw.heap
        K.backward_advance(
            ws.hcost, ws.mask, ws.W, bw.target, grid.min_cost, bw.bg, bw.bstamp,
            keys, ties, items, bw.bstate, bw.target, 1 << 40,
        )  # fmt: skip
        g_c = grid.world_to_grid(goal[:2])
        goal_off = math.hypot(g_c[0] - (gcell[0] + 0.5), g_c[1] - (gcell[1] + 0.5))
        for _ in range(300):
            pose = _random_pose(rng, 1.0, 39.0)
            p_c = grid.world_to_grid(pose[:2])
            cx, cy = int(p_c[0]), int(p_c[1])
            v = K.backward_bound(
                ws.W, bw.target, 1.0, bw.bg, bw.bstamp, keys, bw.bstate, (cy + 1) * ws.W + cx + 1
            )
            off = math.hypot(p_c[0] - (cx + 0.5), p_c[1] - (cy + 0.5))
            h2d = scale * v - (off + goal_off)
            for exact in (dubins_distance, reeds_shepp_distance):
                d = exact((*p_c, pose[2]), (*g_c, goal[2]), r_cells)
                assert h2d <= d + 1e-9


def test_lazy_backward_search_goes_straight_to_the_start():
    """Tie-broken keys: closing a start 300 cells off at an odd angle expands about the cells on
    the way (it expanded the whole parallelogram between them, ~23000 cells, before)."""
    grid = GridMap(np.ones((384, 384)), 0.25)
    ws = HA.workspace(grid)
    HA._BACKWARD.clear()
    bw = HA._backward(grid, ws.flat(330, 200), ws.flat(20, 30))
    keys, ties, items = bw.heap
    HA.K.backward_advance(
        ws.hcost, ws.mask, ws.W, bw.target, grid.min_cost, bw.bg, bw.bstamp,
        keys, ties, items, bw.bstate, bw.target, 1 << 40,
    )  # fmt: skip
    assert int(bw.bstate[HA.K.B_EXP]) < 3 * 310


def test_clearance_shortcut_gives_the_table_answer():
    """A pose in a cell whose Chebyshev clearance exceeds the table's reach is free by the table
    too (the shortcut changes no answer), and the clearance is the brute-force distance."""
    from terrapath._core import hybrid_astar as K
    from terrapath.search.hybrid_smoother import footprints_for

    rng = np.random.default_rng(11)
    lethal = rng.random((90, 70)) < 0.004
    clear = K.clearance(lethal)
    ring = np.ones((92, 72), dtype=bool)
    ring[1:-1, 1:-1] = lethal
    ys, xs = np.nonzero(ring)
    for i in range(0, 90, 3):
        for j in range(0, 70, 3):
            d = np.maximum(np.abs(ys - (i + 1)), np.abs(xs - (j + 1))).min()
            assert clear[i, j] == min(d, 255)
    fps = footprints_for(CAR, 0.25, 72)
    reach = HA._footprint_reach(fps)
    n_free = 0
    for _ in range(3000):
        x, y, yaw = rng.uniform(0, 70), rng.uniform(0, 90), rng.uniform(-math.pi, math.pi)
        if K._known_free(clear, x, y, reach):
            n_free += 1
            assert not K.footprint_collides(
                lethal, x, y, yaw, fps.n_headings, fps.n_sub, fps.start, fps.dx, fps.dy
            )
    assert n_free > 100


@pytest.mark.parametrize(
    ("start", "goal", "heading", "goal_heading"),
    [
        # benchmarks/bench_hybrid_astar.py's nav2-384 queries 17 and 8: goal poses that must
        # be approached from behind a block (the shortest shot is blocked from everywhere the
        # grid term leads first)
        (
            (14.62241473268923, 72.01732410643397),
            (82.43586479117265, 20.75543128485719),
            0.462701177028495,
            0.8717917478817432,
        ),
        (
            (34.98723993211608, 49.71886378463911),
            (71.87226449506703, 84.82613825914952),
            -2.192440367508469,
            2.72325435759274,
        ),
    ],
)
def test_awkward_goal_pose_is_not_a_flood(start, goal, heading, goal_heading):
    """Every Dubins word is tried (shortest first): the search ends where a longer word round
    the block is free instead of expanding the goal's surroundings (10-200x fewer expansions
    than shooting the shortest curve only), with a feasible path ending on the goal pose."""
    grid = _nav2_like_map()
    res = {}
    for all_words in (True, False):
        HA._BACKWARD.clear()
        res[all_words] = plan_hybrid_astar(
            grid, start, goal, HybridAStarOptions(analytic_all_words=all_words),
            heading=heading, goal_heading=goal_heading,
        )  # fmt: skip
        assert res[all_words].reached_goal and res[all_words].stats["reached"] == "analytic"
    assert res[True].expansions * 10 < res[False].expansions
    _assert_feasible(grid, res[True].path)
    # no worse a path for it: within 10 % of the shortest-shot one
    assert res[True].stats["curve_length_m"] <= 1.1 * res[False].stats["curve_length_m"]
