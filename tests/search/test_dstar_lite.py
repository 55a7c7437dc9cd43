"""D* Lite (IncrementalPlanner, method="astar"): equal to a fresh A* after any changes."""

from __future__ import annotations

import json
import math
import threading

import numpy as np
import pytest

from terrapath._core import dstar_lite as DL
from terrapath._core.astar import build_move_mask
from terrapath._core.heap import heap_new
from terrapath.errors import GoalBlocked, InvalidMap, InvalidParameter, OutOfBounds, StartBlocked
from terrapath.maps.grid import GridMap
from terrapath.path.metrics import path_cost
from terrapath.search.astar import AStarOptions, plan_astar
from terrapath.search.dstar_lite import IncrementalPlanner
from terrapath.search.result import Status

PLAIN = AStarOptions(jump_points="never")  # the oracle: plain A* (its cost equals JPS's)


def _fresh(grid, start, goal):
    return plan_astar(grid, start, goal, PLAIN)


def _check_cell_path(grid, res, start, goal):
    """An 8-connected path of free cell centres from the start's cell to the goal's."""
    xy = res.path.xy
    cells = grid.world_to_cells(xy)
    assert tuple(cells[0]) == grid.world_to_cell(*start)
    assert tuple(cells[-1]) == grid.world_to_cell(*goal)
    np.testing.assert_allclose(xy, grid.cells_to_world(cells[:, 0], cells[:, 1]))
    if len(cells) > 1:
        steps = np.abs(np.diff(cells, axis=0))
        assert steps.max() == 1 and steps.sum(axis=1).min() >= 1
    assert not grid.lethal[cells[:, 1], cells[:, 0]].any()


def _assert_same(inc, res, start, goal):
    grid = inc.grid
    fresh = _fresh(grid, start, goal)
    if fresh.status == Status.NO_PATH:
        assert res.status == Status.NO_PATH
        return fresh
    assert res.status == Status.EXACT
    assert res.cost == pytest.approx(fresh.cost, rel=1e-9)
    assert path_cost(grid, res.path) == pytest.approx(res.cost, rel=1e-9)
    _check_cell_path(grid, res, start, goal)
    return fresh


# ---------------------------------------------------------------------------- random sequences
def _random_sequence(seed, method, fresh_check, n=40, steps=10):
    """Random map, goal and start; 10 updates of every kind while the start drives the path."""
    rng = np.random.default_rng(seed)
    cost = rng.uniform(1.0, 3.0, (n, n))
    cost[rng.random((n, n)) < 0.1] = np.inf
    goal_cell = rng.integers(1, n - 1, 2)
    start_cell = rng.integers(1, n - 1, 2)
    cost[goal_cell[1], goal_cell[0]] = 2.0
    cost[start_cell[1], start_cell[0]] = 2.0
    if method == "astar":
        goal = tuple(goal_cell + 0.5)
        start = start_cell + 0.5
    else:
        goal = tuple(goal_cell + rng.uniform(0, 1, 2))
        start = start_cell + rng.uniform(0, 1, 2)
    inc = IncrementalPlanner(GridMap(cost), goal=goal, method=method)
    res = inc.plan(start)
    fresh_check(inc, res, start, goal)
    kinds = []
    for _ in range(steps):
        kind = int(rng.integers(0, 6))
        kinds.append(kind)
        k = int(rng.integers(1, 25))
        if kind == 5 and res.path is not None and len(res.path.xy) > 6:
            # An obstacle on the path a few cells ahead, as a sensor would see it.
            centre = np.floor(res.path.xy[int(rng.integers(3, min(12, len(res.path.xy))))]).astype(
                int
            )
        elif kind == 4:
            centre = np.floor(goal).astype(int)  # around the goal (it may become blocked)
        else:
            centre = rng.integers(0, n, 2)
        cells = np.clip(centre + rng.integers(-3, 4, (k, 2)), 0, n - 1)
        if kind in (0, 5):
            costs = np.full(k, np.inf)  # new obstacles
        elif kind == 1:
            costs = rng.uniform(1.0, 3.0, k)  # cleared (free again)
        elif kind == 2:
            costs = rng.uniform(3.0, 10.0, k)  # dearer
        elif kind == 3:
            # cheaper; now and then below the map's minimum (the heuristic scale): a rebuild
            costs = rng.uniform(0.3, 1.0, k) if rng.random() < 0.1 else rng.uniform(1.0, 1.5, k)
        else:
            costs = np.where(rng.random(k) < 0.5, np.inf, rng.uniform(1.0, 3.0, k))
        inc.update(cells, costs)
        if res.path is not None and len(res.path.xy) > 3:
            start = res.path.xy[int(rng.integers(1, 4))]  # drive along the path
        sc = inc.grid.world_to_cell(*start)
        if inc.grid.lethal[sc[1], sc[0]]:
            with pytest.raises(StartBlocked):
                inc.plan(start)
            inc.update([sc], 2.0)
        res = inc.plan(start)
        if res.status == Status.NO_PATH and res.stats["reason"] == "goal blocked":
            gc = inc.grid.world_to_cell(*goal)
            assert inc.grid.lethal[gc[1], gc[0]]
            continue
        fresh_check(inc, res, start, goal)
    return kinds


@pytest.mark.parametrize("block", range(5))
def test_random_update_sequences_equal_fresh_astar(block):
    # 50 sequences of 10 updates on 40 x 40 weighted maps (10 seeds per parametrised case).
    for seed in range(10 * block, 10 * block + 10):
        _random_sequence(seed, "astar", _assert_same)


def test_uniform_map_ties_with_a_moving_start():
    # On uniform ground many keys tie exactly, and k_m makes them differ by rounding: a stale
    # node tying with the start must still be repaired (this once broke the path extraction).
    grid = GridMap(np.ones((30, 30)))
    goal = (27.5, 27.5)
    inc = IncrementalPlanner(grid, goal=goal)
    start = np.array([2.5, 2.5])
    res = inc.plan(start)
    rng = np.random.default_rng(3)
    for _ in range(12):
        if len(res.path.xy) < 8:
            break
        start = res.path.xy[2]
        c = np.floor(res.path.xy[int(rng.integers(4, 8))]).astype(int)
        inc.update(np.clip(c + np.array([[0, 0], [1, 0], [0, 1], [1, 1]]), 0, 29), np.inf)
        res = inc.plan(start)
        _assert_same(inc, res, start, goal)


def test_walled_off_then_recovers():
    cost = np.random.default_rng(1).uniform(1, 2, (30, 30))
    inc = IncrementalPlanner(GridMap(cost), goal=(25.5, 15.5))
    start = (3.5, 15.5)
    assert inc.plan(start).status == Status.EXACT
    wall = np.array([[15, y] for y in range(30)])
    inc.update(wall, np.inf)
    res = inc.plan(start)
    assert res.status == Status.NO_PATH and res.path is None and math.isinf(res.cost)
    assert res.stats["reason"] == "goal unreachable"
    inc.update(wall[10:12], 1.5)  # a gap opens
    res = inc.plan(start)
    _assert_same(inc, res, start, (25.5, 15.5))
    assert 15 + 0.5 in res.path.xy[:, 0]


def test_goal_blocked_is_an_outcome_and_recovers():
    grid = GridMap(np.random.default_rng(2).uniform(1, 2, (20, 20)))
    goal = (15.5, 15.5)
    inc = IncrementalPlanner(grid, goal=goal)
    before = inc.plan((2.5, 2.5))
    inc.update([[15, 15]], np.inf)
    res = inc.plan((3.5, 3.5))
    assert res.status == Status.NO_PATH and res.stats["reason"] == "goal blocked"
    inc.update([[15, 15]], grid.cost[15, 15])
    res = inc.plan((2.5, 2.5))
    assert res.cost == pytest.approx(before.cost, rel=1e-12)
    _assert_same(inc, res, (2.5, 2.5), goal)


def test_lowering_below_the_minimum_rebuilds_and_stays_exact():
    grid = GridMap(np.random.default_rng(4).uniform(2, 3, (25, 25)))
    inc = IncrementalPlanner(grid, goal=(20.5, 20.5))
    assert inc.plan((2.5, 2.5)).stats["rebuilt"]
    inc.update([[5, 5], [6, 6]], 5.0)
    assert not inc.plan((2.5, 2.5)).stats["rebuilt"]
    inc.update(np.array([[x, x] for x in range(3, 20)]), 0.5)  # a cheap diagonal road
    res = inc.plan((2.5, 2.5))
    assert res.stats["rebuilt"]
    _assert_same(inc, res, (2.5, 2.5), (20.5, 20.5))


def test_small_change_expands_a_small_fraction_of_a_fresh_plan():
    n = 300
    rng = np.random.default_rng(5)
    grid = GridMap(rng.uniform(1.0, 3.0, (n, n)))
    start, goal = (10.5, 10.5), (289.5, 289.5)
    inc = IncrementalPlanner(grid, goal=goal)
    res = inc.plan(start)
    # The vehicle drove 5 cells; an obstacle appears on the path 10 cells ahead of it.
    pos = res.path.xy[5]
    c = np.floor(res.path.xy[15]).astype(int)
    cells = np.array([[c[0] + dx, c[1] + dy] for dx in range(-1, 2) for dy in range(-1, 2)])
    inc.update(cells, np.inf)
    res = inc.plan(pos)
    fresh = _assert_same(inc, res, pos, goal)
    assert res.expansions < 0.3 * fresh.expansions
    assert res.expansions < 0.05 * fresh.expansions  # measured: well under 1 %


def test_mask_repair_matches_a_full_rebuild():
    # The windowed move-mask repair equals build_move_mask on the whole map, for compact
    # changes (one window) and scattered ones (a window per cell).
    rng = np.random.default_rng(6)
    grid = GridMap(rng.uniform(1, 2, (30, 40)))
    inc = IncrementalPlanner(grid, goal=(35.5, 25.5))
    inc.plan((1.5, 1.5))
    for k in (3, 40, 200):
        cells = np.stack([rng.integers(0, 40, k), rng.integers(0, 30, k)], axis=1)
        inc.update(cells, np.where(rng.random(k) < 0.6, np.inf, 1.5))
        e = inc._engine
        np.testing.assert_array_equal(e.mask, build_move_mask(e.free, e.W, e.H))
        free = np.zeros((32, 42), dtype=np.uint8)
        free[1:-1, 1:-1] = ~inc.grid.lethal
        np.testing.assert_array_equal(e.free, free.reshape(-1))


def test_queue_compact_keeps_exactly_the_current_entries():
    keys, ties, items = heap_new(64)
    n = 20
    kc1, kc2, inq = np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.uint8)
    size = 0
    rng = np.random.default_rng(7)
    for _ in range(60):
        v = int(rng.integers(0, n))
        size = DL.queue_push(
            keys,
            ties,
            items,
            size,
            v,
            float(rng.integers(0, 10)),
            float(rng.integers(0, 3)),
            kc1,
            kc2,
            inq,
        )
    inq[::3] = 0  # removed from U
    size = DL.queue_compact(keys, ties, items, size, kc1, kc2, inq)
    assert sorted(items[:size].tolist()) == sorted(np.flatnonzero(inq).tolist())
    popped = []
    while size:
        size = DL.drop_stale(keys, ties, items, size, kc1, kc2, inq)
        if not size:
            break
        popped.append((keys[0], -ties[0]))
        inq[items[0]] = 0
    assert popped == sorted(popped)


# ---------------------------------------------------------------------------- API and errors
def test_grid_snapshot_and_update_semantics():
    cost = np.full((10, 10), 2.0)
    grid = GridMap(cost)
    inc = IncrementalPlanner(grid, goal=(8.5, 8.5))
    assert inc.grid is grid and inc.method == "astar" and inc.goal == (8.5, 8.5)
    assert inc.update([[1, 2], [1, 2], [3, 4]], [5.0, np.inf, 7.0]) == 2  # last entry wins
    snap = inc.grid
    assert math.isinf(snap.cost[2, 1]) and snap.cost[4, 3] == 7.0
    assert not snap.cost.flags.writeable
    assert grid.cost[2, 1] == 2.0  # the original map is untouched
    assert inc.update([[3, 4]], 7.0) == 0  # no change
    assert inc.grid is snap
    assert inc.update(np.empty((0, 2), dtype=int), []) == 0
    assert inc.update([5, 5], 3.0) == 1  # one pair, scalar cost


def test_bad_input():
    grid = GridMap(np.ones((10, 10)) * 1.5)
    with pytest.raises(InvalidParameter, match="grid"):
        IncrementalPlanner(np.ones((5, 5)), goal=(1, 1))
    with pytest.raises(InvalidParameter, match="method"):
        IncrementalPlanner(grid, goal=(1, 1), method="theta-star")
    with pytest.raises(InvalidParameter, match="heuristic_weight"):
        IncrementalPlanner(grid, goal=(1, 1), heuristic_weight=2.0)
    with pytest.raises(InvalidParameter, match="heuristic_weight"):
        IncrementalPlanner(grid, goal=(1, 1), heuristic_weight=0.5)
    with pytest.raises(OutOfBounds, match="goal"):
        IncrementalPlanner(grid, goal=(11, 1))
    lethal = np.ones((10, 10))
    lethal[3, 3] = np.inf
    with pytest.raises(GoalBlocked, match="goal"):
        IncrementalPlanner(GridMap(lethal), goal=(3.5, 3.5))
    inc = IncrementalPlanner(GridMap(lethal), goal=(8.5, 8.5))
    with pytest.raises(OutOfBounds, match="start"):
        inc.plan((-1.0, 2.0))
    with pytest.raises(StartBlocked, match="start"):
        inc.plan((3.5, 3.5))
    with pytest.raises(InvalidParameter, match="start"):
        inc.plan("here")
    with pytest.raises(InvalidParameter, match=r"cells\[2\].*ix=10"):
        inc.update([[0, 0], [1, 1], [10, 0]], 2.0)
    with pytest.raises(InvalidParameter, match=r"cells\[0\].*iy=-1"):
        inc.update([[0, -1]], 2.0)
    with pytest.raises(InvalidParameter, match="shape"):
        inc.update([[0, 0, 0]], 2.0)
    with pytest.raises(InvalidParameter, match="integer"):
        inc.update([[0.5, 1.0]], 2.0)
    with pytest.raises(InvalidMap, match=r"costs\[1\].*nan"):
        inc.update([[0, 0], [1, 1]], [2.0, np.nan])
    with pytest.raises(InvalidMap, match=r"costs\[0\]"):
        inc.update([[0, 0]], [-1.0])
    with pytest.raises(InvalidMap, match=r"costs\[0\]"):
        inc.update([[0, 0]], [0.0])
    with pytest.raises(InvalidMap, match="shape"):
        inc.update([[0, 0], [1, 1]], [2.0, 3.0, 4.0])
    assert inc.grid.cost[0, 0] == 1.0  # a rejected update changes nothing


def test_update_before_the_first_plan():
    grid = GridMap(np.random.default_rng(8).uniform(1, 2, (20, 20)))
    inc = IncrementalPlanner(grid, goal=(18.5, 18.5))
    inc.update(np.array([[x, 10] for x in range(2, 20)]), np.inf)
    res = inc.plan((1.5, 1.5))
    _assert_same(inc, res, (1.5, 1.5), (18.5, 18.5))


def test_start_at_goal():
    grid = GridMap(np.full((8, 8), 2.0))
    res = IncrementalPlanner(grid, goal=(4.5, 4.5)).plan((4.2, 4.7))
    assert res.status == Status.EXACT and res.cost == 0.0 and len(res.path.xy) == 1


def test_kernels_release_the_gil_and_threads_can_replan():
    for fn in (DL.search, DL.update_cells, DL.extract, DL.queue_reserve):
        if hasattr(fn, "targetoptions"):  # a numba dispatcher (not under NUMBA_DISABLE_JIT)
            assert fn.targetoptions.get("nogil") is True
    # One planner per thread (a planner itself must not be shared between threads).
    out = {}

    def work(i):
        grid = GridMap(np.random.default_rng(i).uniform(1, 3, (60, 60)))
        inc = IncrementalPlanner(grid, goal=(55.5, 55.5))
        inc.plan((2.5, 2.5))
        inc.update(np.array([[x, 30] for x in range(0, 50)]), np.inf)
        out[i] = (inc.plan((3.5, 2.5)).cost, _fresh(inc.grid, (3.5, 2.5), (55.5, 55.5)).cost)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in out.values():
        assert a == pytest.approx(b, rel=1e-9)


def test_runs_without_jit(run_without_jit):
    code = """
import json, numpy as np
from terrapath.maps.grid import GridMap
from terrapath.search.dstar_lite import IncrementalPlanner
from terrapath.search.astar import plan_astar, AStarOptions
rng = np.random.default_rng(0)
grid = GridMap(rng.uniform(1, 3, (12, 12)))
inc = IncrementalPlanner(grid, goal=(10.5, 10.5))
a = inc.plan((1.5, 1.5)).cost
inc.update([[5, 5], [5, 6], [6, 5], [6, 6]], np.inf)
b = inc.plan((2.5, 2.5)).cost
f = plan_astar(inc.grid, (2.5, 2.5), (10.5, 10.5), AStarOptions(jump_points="never")).cost
print(json.dumps([a, b, f]))
"""
    stdout = run_without_jit(code, timeout_s=300)
    a, b, f = json.loads(stdout.strip().splitlines()[-1])
    assert b == pytest.approx(f, rel=1e-9) and b >= a - 3.0
