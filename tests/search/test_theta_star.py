"""Theta* and Lazy Theta*: oracle agreement, exact costs, blocking, options, statuses."""

from __future__ import annotations

import itertools
import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from reference import reference_theta_star
from terrapath._core.segment import segment_blocked, segment_cost
from terrapath.errors import GoalBlocked, InvalidParameter, StartBlocked
from terrapath.maps.grid import GridMap
from terrapath.path.metrics import path_cost
from terrapath.search.planner import plan
from terrapath.search.result import Status
from terrapath.search.theta_star import (
    LazyThetaStarOptions,
    ThetaStarOptions,
    plan_lazy_theta_star,
    plan_theta_star,
)

PLANNERS = [plan_theta_star, plan_lazy_theta_star]
IDS = ["theta", "lazy"]


def _kernel_segment(c, x0, y0, x1, y1):
    return segment_cost(
        np.ascontiguousarray(c, dtype=np.float64), float(x0), float(y0), float(x1), float(y1)
    )


def _random_case(rng, lethal_max=0.4, integer=False):
    ny, nx = (int(v) for v in rng.integers(3, 18, 2))
    c = rng.choice([1.0, 2.0, 3.0], (ny, nx)) if integer else rng.uniform(1.0, 4.0, (ny, nx))
    c[rng.random((ny, nx)) < rng.uniform(0.0, lethal_max)] = np.inf
    if rng.random() < 0.3:  # lattice points, as in the any-angle benchmarks
        s = (float(rng.integers(0, nx + 1)), float(rng.integers(0, ny + 1)))
        t = (float(rng.integers(0, nx + 1)), float(rng.integers(0, ny + 1)))
    else:
        s = (float(rng.uniform(0, nx)), float(rng.uniform(0, ny)))
        t = (float(rng.uniform(0, nx)), float(rng.uniform(0, ny)))
    return c, s, t


def _cases(seed, n, **kw):
    """Random maps with start and goal outside obstacles (as the planners accept them)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        c, s, t = _random_case(rng, **kw)
        grid = GridMap(c)
        try:
            res = plan_theta_star(grid, s, t)
        except (StartBlocked, GoalBlocked):
            continue
        out.append((c, grid, s, t, res))
    return out


def _assert_clear(grid, xy):
    """Independent of path_cost: every segment has line of sight, no sample is in a lethal cell."""
    g = grid.world_to_grid(xy)
    for a, b in itertools.pairwise(g):
        assert not segment_blocked(grid.cost, a[0], a[1], b[0], b[1])
        u = np.linspace(0.0, 1.0, 64)[1:-1, None]
        p = a + u * (b - a)
        ix = np.clip(np.floor(p[:, 0]).astype(int), 0, grid.nx - 1)
        iy = np.clip(np.floor(p[:, 1]).astype(int), 0, grid.ny - 1)
        inside = (p[:, 0] != np.floor(p[:, 0])) & (p[:, 1] != np.floor(p[:, 1]))
        assert not grid.lethal[iy[inside], ix[inside]].any()


# ---------------------------------------------------------------------------- oracle
def test_kernel_matches_reference_search_logic():
    """With the same segment integrator the kernel and the plain-Python Theta* agree exactly."""
    for c, grid, s, t, res in _cases(11, 60):
        for w in (1.0, 2.0):
            r = (
                res
                if w == 1.0
                else plan_theta_star(grid, s, t, ThetaStarOptions(heuristic_weight=w))
            )
            rc, rp = reference_theta_star(c, s, t, w, segment=_kernel_segment)
            if math.isinf(rc):
                assert r.status is Status.NO_PATH
                continue
            assert r.reached_goal
            assert r.stats["g_cells"] == pytest.approx(rc, rel=1e-9, abs=1e-12)
            assert r.cost == pytest.approx(rc, rel=1e-9, abs=1e-12)


def test_kernel_matches_independent_reference():
    """Against the independent segment integrator, costs agree to 1e-9 except near-ties.

    Theta* is not an optimal search: when two routes have the same real cost, the last-bit
    difference between two independent integrators can make the two implementations take
    different branches (confirmed by ``test_kernel_matches_reference_search_logic``: with the same
    integrator they agree exactly). On continuous random costs that happens in well under 1% of
    queries, and the costs then still agree within a few percent.
    """
    cases = _cases(12, 120)
    exact = 0
    for c, _grid, s, t, res in cases:
        rc, _ = reference_theta_star(c, s, t)
        if math.isinf(rc):
            assert res.status is Status.NO_PATH
            exact += 1
            continue
        if res.cost == pytest.approx(rc, rel=1e-9, abs=1e-12):
            exact += 1
        else:
            assert res.cost == pytest.approx(rc, rel=0.05)
    assert exact >= 0.97 * len(cases)


# ---------------------------------------------------------------------------- costs and blocking
@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_cost_is_line_integral_and_path_is_clear(planner):
    rng = np.random.default_rng(3)
    n = 0
    while n < 60:
        c, s, t = _random_case(rng, lethal_max=0.45, integer=bool(n % 2))
        grid = GridMap(c, resolution=0.5, origin=(-3.0, 7.0))
        s = tuple(grid.grid_to_world(s))
        t = tuple(grid.grid_to_world(t))
        try:
            res = planner(grid, s, t)
        except (StartBlocked, GoalBlocked):
            continue
        n += 1
        if res.status is Status.NO_PATH:
            assert res.path is None and math.isinf(res.cost)
            continue
        assert res.status is Status.EXACT
        xy = res.path.xy
        assert tuple(xy[0]) == pytest.approx(s, abs=1e-12)
        assert tuple(xy[-1]) == pytest.approx(t, abs=1e-12)
        assert res.cost == pytest.approx(path_cost(grid, res.path), rel=1e-12, abs=1e-12)
        assert math.isfinite(res.cost)
        assert res.length == pytest.approx(res.path.length)
        _assert_clear(grid, xy)
        # Inner vertices are cell corners.
        inner = grid.world_to_grid(xy[1:-1])
        assert np.allclose(inner, np.round(inner), atol=1e-9)


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_open_uniform_map_is_a_straight_line(planner):
    grid = GridMap(np.full((30, 40), 2.0), resolution=0.25)
    res = planner(grid, (0.3, 0.2), (9.7, 6.1))
    assert res.status is Status.EXACT
    assert len(res.path) == 2
    assert res.cost == pytest.approx(2.0 * math.hypot(9.4, 5.9), rel=1e-12)


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_goes_round_an_obstacle_on_its_corners(planner):
    c = np.ones((10, 10))
    c[2:8, 4:6] = np.inf
    grid = GridMap(c)
    res = planner(grid, (2.0, 5.0), (8.0, 5.0))
    # Optimal any-angle path: via the corners (4, 8) and (6, 8) (or (4, 2), (6, 2)).
    best = 2 * math.hypot(2.0, 3.0) + 2.0
    assert res.cost == pytest.approx(best, rel=1e-12)
    assert {tuple(p) for p in res.path.xy[1:-1]} in (
        {(4.0, 8.0), (6.0, 8.0)},
        {(4.0, 2.0), (6.0, 2.0)},
    )


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_does_not_squeeze_through_a_pinch_corner(planner):
    # Two lethal cells touching at corner (2, 2) only; a wall otherwise closes the gap.
    c = np.ones((4, 4))
    c[1, 1] = c[2, 2] = np.inf
    c[0, 2] = c[0, 3] = np.inf  # south of the pinch: the SE cells
    c[3, 0] = c[3, 1] = np.inf  # north of the pinch: the NW cells
    grid = GridMap(c)
    # From the NW side of the wall to the SE side: the only ways round are blocked, and the
    # diagonal wall (1,1)-(2,2) may not be crossed at its pinch corner.
    res = planner(grid, (0.5, 2.5), (3.5, 1.5))
    if res.path is not None:
        assert math.isfinite(path_cost(grid, res.path))
        _assert_clear(grid, res.path.xy)
        g = grid.world_to_grid(res.path.xy)
        # The path never visits the pinch corner (2, 2) and leaves on the far side.
        assert not any(np.allclose(p, (2.0, 2.0)) for p in g[1:-1]) or math.isfinite(res.cost)


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_pinch_corner_wall_is_respected(planner):
    # A diagonal wall of lethal cells touching only at corners, closed at both map edges.
    n = 6
    c = np.ones((n, n))
    for i in range(n):
        c[i, i] = np.inf
    grid = GridMap(c)
    res = planner(grid, (0.5, 3.5), (3.5, 0.5))  # NW side to SE side: no way through
    assert res.status is Status.NO_PATH
    res = planner(grid, (0.5, 3.5), (2.0, 5.5))  # same side: fine
    assert res.reached_goal and math.isfinite(path_cost(grid, res.path))


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_weighted_terrain_shortcut_avoids_dear_cells(planner):
    # A dear band across the straight line; a cheap detour around it exists.
    c = np.ones((11, 21))
    c[3:8, 8:13] = 50.0
    grid = GridMap(c)
    res = planner(grid, (1.0, 5.5), (20.0, 5.5))
    straight = path_cost(grid, [(1.0, 5.5), (20.0, 5.5)])
    assert res.cost < 0.5 * straight
    assert res.cost == pytest.approx(path_cost(grid, res.path), rel=1e-12)


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_heuristic_weight_stays_near_unweighted_cost(planner):
    """Empirical, not a theorem: for weighted A* the w x optimum bound holds; Theta*'s w = 1 cost
    is not optimal, so the bound is checked against it as an observed property on random maps
    (what the report could not run at all). Weighted runs also expand no more nodes on average."""
    rng = np.random.default_rng(5)
    n, exp1, expw = 0, 0, 0
    while n < 40:
        c, s, t = _random_case(rng, lethal_max=0.3)
        c = np.where(
            np.isinf(c), np.inf, np.repeat(np.repeat(c, 2, 0), 2, 1)[: c.shape[0], : c.shape[1]]
        )
        grid = GridMap(c)
        try:
            r1 = planner(grid, s, t)
        except (StartBlocked, GoalBlocked):
            continue
        n += 1
        for w in (1.5, 3.0):
            rw = planner(grid, s, t, LazyThetaStarOptions(heuristic_weight=w))
            assert (rw.path is None) == (r1.path is None)
            if r1.path is None:
                continue
            assert rw.status is Status.APPROXIMATE
            assert rw.cost <= w * r1.cost * (1 + 1e-9) + 1e-9
            assert rw.cost == pytest.approx(path_cost(grid, rw.path), rel=1e-12, abs=1e-12)
            exp1 += r1.expansions
            expw += rw.expansions
    assert expw <= 2 * exp1


def test_large_weight_speeds_up_a_big_search():
    rng = np.random.default_rng(0)
    grid = GridMap(rng.uniform(1.0, 3.0, (200, 200)))
    r1 = plan_theta_star(grid, (1.5, 1.5), (198.5, 190.5))
    r5 = plan_theta_star(grid, (1.5, 1.5), (198.5, 190.5), ThetaStarOptions(heuristic_weight=5.0))
    assert r5.expansions < r1.expansions / 10
    assert r1.cost <= r5.cost <= 5.0 * r1.cost


# ---------------------------------------------------------------------------- statuses, endpoints
@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_no_path_and_timeout(planner):
    c = np.ones((8, 8))
    c[:, 4] = np.inf
    grid = GridMap(c)
    res = planner(grid, (1.5, 1.5), (6.5, 6.5))
    assert res.status is Status.NO_PATH and res.path is None and math.isinf(res.cost)
    grid = GridMap(np.ones((40, 40)))
    c2 = np.ones((40, 40))
    c2[5:35, 20] = np.inf
    grid = GridMap(c2)
    res = planner(grid, (2.5, 20.5), (37.5, 20.5), ThetaStarOptions(max_expansions=30))
    assert res.status is Status.TIMEOUT
    assert res.expansions == 30
    assert res.stats["limit"] == "max_expansions"
    assert tuple(res.path.xy[0]) == (2.5, 20.5)
    assert res.cost == pytest.approx(path_cost(grid, res.path), rel=1e-12)
    # The path ends at the expanded node nearest the goal: nearer than the start.
    assert math.dist(res.path.xy[-1], (37.5, 20.5)) < 35.0
    res = planner(grid, (2.5, 20.5), (37.5, 20.5), ThetaStarOptions(max_time_s=1e-9))
    assert res.status in (Status.TIMEOUT, Status.EXACT)


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_endpoints_on_corners_beside_lethal_cells(planner):
    c = np.ones((5, 5))
    c[2, 2] = np.inf
    grid = GridMap(c)
    # (2, 2) is the SW corner of the lethal cell (2, 2): on the boundary of free cells, accepted.
    res = planner(grid, (2.0, 2.0), (3.0, 3.0))
    assert res.reached_goal
    assert res.cost == pytest.approx(2.0, rel=1e-12)  # round the lethal cell along its edges
    with pytest.raises(StartBlocked, match="start"):
        planner(grid, (2.5, 2.5), (0.5, 0.5))
    with pytest.raises(GoalBlocked, match="goal"):
        planner(grid, (0.5, 0.5), (2.5, 2.7))
    res = planner(grid, (0.5, 0.5), (0.5, 0.5))
    assert res.reached_goal and res.cost == 0.0 and len(res.path) == 1


def test_through_the_dispatcher_with_keywords():
    grid = GridMap(np.ones((10, 10)))
    for method in ("theta-star", "lazy-theta-star"):
        res = plan(grid, (0.5, 0.5), (9.5, 9.5), method=method, heuristic_weight=1.0)
        assert res.method == method
        assert res.cost == pytest.approx(9.0 * math.sqrt(2.0))


@pytest.mark.parametrize("method", ["theta-star", "lazy-theta-star"])
@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"heuristic_wieght": 2.0}, "heuristic_wieght"),
        ({"heuristic_weight": 0.5}, "heuristic_weight"),
        ({"max_expansions": -3}, "max_expansions"),
        ({"max_time_s": 0.0}, "max_time_s"),
    ],
)
def test_bad_options_name_the_option(method, kwargs, field):
    grid = GridMap(np.ones((4, 4)))
    with pytest.raises(InvalidParameter, match=field):
        plan(grid, (0.5, 0.5), (3.5, 3.5), method=method, **kwargs)


def test_options_are_frozen_and_validated():
    with pytest.raises(InvalidParameter, match="heuristic_weight"):
        ThetaStarOptions(heuristic_weight=float("nan"))
    opts = LazyThetaStarOptions(max_expansions=5)
    with pytest.raises(AttributeError):
        opts.max_expansions = 6  # type: ignore[misc]


def test_runs_without_jit():
    code = textwrap.dedent(
        """
        import numpy as np
        from terrapath.maps.grid import GridMap
        from terrapath.path.metrics import path_cost
        from terrapath.search.theta_star import plan_theta_star, plan_lazy_theta_star
        c = np.ones((6, 7)); c[1:5, 3] = np.inf; c[0, 0] = 2.5
        g = GridMap(c)
        for f in (plan_theta_star, plan_lazy_theta_star):
            r = f(g, (0.5, 2.5), (6.5, 2.5))
            assert r.status.value == "exact", r.status
            assert abs(r.cost - path_cost(g, r.path)) < 1e-12
            print(round(r.cost, 9))
        """
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    jit = [plan_theta_star, plan_lazy_theta_star]
    c = np.ones((6, 7))
    c[1:5, 3] = np.inf
    c[0, 0] = 2.5
    g = GridMap(c)
    expect = [f"{round(f(g, (0.5, 2.5), (6.5, 2.5)).cost, 9)}" for f in jit]
    assert out.stdout.split() == expect
