"""Incremental Field D* (IncrementalPlanner, method="field-dstar"): equal to a fresh Field D*."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from terrapath._core import field_dstar_incremental as FI
from terrapath._core.field_dstar import usable_nodes
from terrapath.errors import GoalBlocked, OutOfBounds, StartBlocked
from terrapath.maps.grid import GridMap
from terrapath.path.metrics import path_cost
from terrapath.search.dstar_lite import IncrementalPlanner
from terrapath.search.field_dstar import plan_field_dstar
from terrapath.search.result import Status

METHOD = "field-dstar"


def _assert_same(inc, res, start, goal, same_path=True):
    """Cost, interpolated start cost and (as measured, always) the path equal a fresh plan's."""
    grid = inc.grid
    fresh = plan_field_dstar(grid, start, goal)
    if fresh.status == Status.NO_PATH:
        assert res.status == Status.NO_PATH
        return fresh
    assert res.status == Status.EXACT
    assert res.cost == pytest.approx(fresh.cost, rel=1e-9, abs=1e-12)
    assert res.stats["g_start"] == pytest.approx(fresh.stats["g_start"], rel=1e-9, abs=1e-12)
    assert path_cost(grid, res.path) == pytest.approx(res.cost, rel=1e-9, abs=1e-12)
    np.testing.assert_allclose(res.path.xy[0], start)
    np.testing.assert_allclose(res.path.xy[-1], goal)
    if same_path:
        assert res.path.xy.shape == fresh.path.xy.shape
        np.testing.assert_allclose(res.path.xy, fresh.path.xy, rtol=0, atol=1e-9)
    return fresh


def _sequence(seed, n=40, steps=10):
    rng = np.random.default_rng(seed)
    cost = rng.uniform(1.0, 3.0, (n, n))
    cost[rng.random((n, n)) < 0.1] = np.inf
    goal = tuple(rng.uniform(1, n - 1, 2))
    if seed % 5 == 0:
        goal = tuple(np.round(goal))  # on a lattice node
    start = rng.uniform(1, n - 1, 2)
    for p in (goal, start):
        cost[int(p[1]), int(p[0])] = 2.0
    inc = IncrementalPlanner(GridMap(cost), goal=goal, method=METHOD)
    res = inc.plan(start)
    _assert_same(inc, res, start, goal)
    for _ in range(steps):
        kind = int(rng.integers(0, 6))
        k = int(rng.integers(1, 25))
        if kind == 5 and res.path is not None and len(res.path.xy) > 4:
            centre = np.floor(res.path.xy[int(rng.integers(2, len(res.path.xy)))]).astype(int)
        elif kind == 4:
            centre = np.floor(goal).astype(int)
        else:
            centre = rng.integers(0, n, 2)
        cells = np.clip(centre + rng.integers(-3, 4, (k, 2)), 0, n - 1)
        if kind in (0, 5):
            costs = np.full(k, np.inf)
        elif kind == 1:
            costs = rng.uniform(1.0, 3.0, k)
        elif kind == 2:
            costs = rng.uniform(3.0, 10.0, k)
        elif kind == 3:
            costs = rng.uniform(0.3, 1.0, k) if rng.random() < 0.1 else rng.uniform(1.0, 1.5, k)
        else:
            costs = np.where(rng.random(k) < 0.5, np.inf, rng.uniform(1.0, 3.0, k))
        inc.update(cells, costs)
        if res.path is not None and len(res.path.xy) > 2:
            # Drive: somewhere along the first leg of the path (inner points lie on cell edges).
            a, b = res.path.xy[0], res.path.xy[1]
            start = a + rng.uniform(0.2, 1.0) * (b - a)
        try:
            res = inc.plan(start)
        except StartBlocked:
            sc = inc.grid.world_to_cell(*start)
            inc.update([sc], 2.0)
            res = inc.plan(start)
        if res.status == Status.NO_PATH and res.stats["reason"] == "goal blocked":
            with pytest.raises(GoalBlocked):
                plan_field_dstar(inc.grid, start, goal)
            continue
        _assert_same(inc, res, start, goal)
    return inc


@pytest.mark.parametrize("block", range(5))
def test_random_update_sequences_equal_fresh_field_dstar(block):
    # 50 sequences of 10 updates on 40 x 40 weighted maps.
    for seed in range(10 * block, 10 * block + 10):
        _sequence(seed)


def test_lattice_repairs_match_full_rebuilds():
    # usable flags (windowed repair) and the goal seeds equal a from-scratch computation.
    for seed in (1, 2):
        inc = _sequence(seed, n=30, steps=6)
        e = inc._engine
        np.testing.assert_array_equal(e.usable, usable_nodes(e.cell, e.WN, e.HN))
        seed_now = np.full_like(e.seed, np.inf)
        FI.compute_seed(
            e.cell, e.usable, e.WN, e.gx, e.gy, seed_now, np.empty(len(e.seed), dtype=np.int32)
        )
        np.testing.assert_array_equal(e.seed, seed_now)
        ny, nx = inc.grid.shape
        cell = np.full((ny + 3, nx + 3), np.inf)
        cell[1 : ny + 1, 1 : nx + 1] = inc.grid.cost
        np.testing.assert_array_equal(e.cell, cell.reshape(-1))


def test_walled_off_then_recovers():
    cost = np.random.default_rng(1).uniform(1, 2, (30, 30))
    goal, start = (25.2, 15.7), (3.3, 14.1)
    inc = IncrementalPlanner(GridMap(cost), goal=goal, method=METHOD)
    assert inc.plan(start).status == Status.EXACT
    wall = np.array([[15, y] for y in range(30)])
    inc.update(wall, np.inf)
    res = inc.plan(start)
    assert res.status == Status.NO_PATH and res.stats["reason"] == "goal unreachable"
    inc.update(wall[20:22], 1.2)
    res = inc.plan(start)
    _assert_same(inc, res, start, goal)


def test_goal_blocked_is_an_outcome_and_recovers():
    grid = GridMap(np.random.default_rng(2).uniform(1, 2, (20, 20)))
    goal = (15.4, 15.6)
    inc = IncrementalPlanner(grid, goal=goal, method=METHOD)
    before = inc.plan((2.5, 2.5))
    inc.update([[15, 15]], np.inf)
    res = inc.plan((2.5, 2.5))
    assert res.status == Status.NO_PATH and res.stats["reason"] == "goal blocked"
    inc.update([[15, 15]], grid.cost[15, 15])
    res = inc.plan((2.5, 2.5))
    assert res.cost == pytest.approx(before.cost, rel=1e-12)
    _assert_same(inc, res, (2.5, 2.5), goal)


def test_goal_on_a_corner_stays_reachable_while_one_cell_is_free():
    grid = GridMap(np.full((12, 12), 1.5))
    goal = (6.0, 6.0)  # the corner of 4 cells
    inc = IncrementalPlanner(grid, goal=goal, method=METHOD)
    inc.update([[5, 5], [6, 6], [5, 6]], np.inf)
    res = inc.plan((1.5, 1.5))
    _assert_same(inc, res, (1.5, 1.5), goal)
    inc.update([[6, 5]], np.inf)
    assert inc.plan((1.5, 1.5)).stats["reason"] == "goal blocked"


def test_small_change_expands_a_small_fraction_of_a_fresh_plan():
    n = 300
    grid = GridMap(np.random.default_rng(5).uniform(1.0, 3.0, (n, n)))
    start, goal = (10.3, 10.6), (289.5, 289.2)
    inc = IncrementalPlanner(grid, goal=goal, method=METHOD)
    res = inc.plan(start)
    xy = res.path.xy
    d = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    pos = xy[np.searchsorted(d, 5.0)]  # drove about 5 m
    c = np.floor(xy[np.searchsorted(d, 15.0)]).astype(int)  # obstacle about 10 m ahead
    inc.update(
        np.array([[c[0] + dx, c[1] + dy] for dx in range(-1, 2) for dy in range(-1, 2)]), np.inf
    )
    res = inc.plan(pos)
    fresh = _assert_same(inc, res, pos, goal)
    assert res.expansions < 0.3 * fresh.expansions
    assert res.expansions < 0.05 * fresh.expansions


def test_bad_input():
    cost = np.full((10, 10), 1.5)
    cost[3, 3] = np.inf
    grid = GridMap(cost)
    with pytest.raises(OutOfBounds, match="goal"):
        IncrementalPlanner(grid, goal=(5, 12), method=METHOD)
    with pytest.raises(GoalBlocked, match="goal"):
        IncrementalPlanner(grid, goal=(3.5, 3.5), method=METHOD)
    inc = IncrementalPlanner(grid, goal=(8.5, 8.5), method=METHOD)
    with pytest.raises(StartBlocked, match="start"):
        inc.plan((3.5, 3.5))
    with pytest.raises(OutOfBounds, match="start"):
        inc.plan((5.0, -0.5))
    # A start on the boundary of the lethal cell touches free cells: accepted, as plan_field_dstar.
    res = inc.plan((3.0, 3.5))
    _assert_same(inc, res, (3.0, 3.5), (8.5, 8.5))


def test_runs_without_jit(run_without_jit):
    code = """
import json, numpy as np
from terrapath.maps.grid import GridMap
from terrapath.search.dstar_lite import IncrementalPlanner
from terrapath.search.field_dstar import plan_field_dstar
rng = np.random.default_rng(0)
grid = GridMap(rng.uniform(1, 3, (10, 10)))
inc = IncrementalPlanner(grid, goal=(8.3, 8.6), method="field-dstar")
inc.plan((1.2, 1.7))
inc.update([[4, 4], [4, 5], [5, 4]], np.inf)
r = inc.plan((2.0, 2.5))
f = plan_field_dstar(inc.grid, (2.0, 2.5), (8.3, 8.6))
print(json.dumps([r.cost, f.cost, r.stats["g_start"], f.stats["g_start"]]))
"""
    stdout = run_without_jit(code, timeout_s=300)
    rc, fc, rg, fg = json.loads(stdout.strip().splitlines()[-1])
    assert (
        math.isfinite(rc)
        and rc == pytest.approx(fc, rel=1e-9)
        and rg == pytest.approx(fg, rel=1e-9)
    )
