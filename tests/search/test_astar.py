"""Grid A* / jump point search: costs against scipy's Dijkstra, hand grids, limits and errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from reference import grid_graph, reference_astar
from terrapath.errors import GoalBlocked, InvalidParameter, OutOfBounds, StartBlocked
from terrapath.maps.grid import GridMap
from terrapath.search.astar import AStarOptions, plan_astar
from terrapath.search.heuristics import cost_to_go
from terrapath.search.planner import plan
from terrapath.search.result import Status

SQRT2 = math.sqrt(2.0)

try:
    from terrapath.path.metrics import path_cost
except ImportError:  # pragma: no cover - written by another module owner
    path_cost = None


def centre(cell):
    return (cell[0] + 0.5, cell[1] + 0.5)


def check_valid(grid: GridMap, res) -> None:
    """Each step 8-connected, on free cells, a diagonal only with both orthogonal cells free."""
    cells = np.floor(grid.world_to_grid(res.path.xy)).astype(int)
    lethal = grid.lethal
    assert not lethal[cells[:, 1], cells[:, 0]].any()
    d = np.diff(cells, axis=0)
    assert (np.abs(d).max(axis=1) == 1).all() if len(d) else True
    for (x, y), (dx, dy) in zip(cells[:-1], d, strict=True):
        if dx and dy:
            assert not lethal[y, x + dx] and not lethal[y + dy, x]


def random_map(rng, uniform: bool):
    ny, nx = (int(v) for v in rng.integers(4, 22, 2))
    cost = np.full((ny, nx), 2.5) if uniform else rng.uniform(0.5, 4.0, (ny, nx))
    cost[rng.random((ny, nx)) < rng.uniform(0.0, 0.4)] = np.inf
    return cost


@pytest.mark.parametrize("uniform", [False, True])
def test_cost_equals_scipy_dijkstra(uniform):
    rng = np.random.default_rng(11 if uniform else 12)
    checked = 0
    for _ in range(40):
        cost = random_map(rng, uniform)
        free = np.argwhere(np.isfinite(cost))
        if len(free) < 2:
            continue
        ny, nx = cost.shape
        grid = GridMap(cost, resolution=0.5, origin=(3.0, -2.0))
        G = grid_graph(cost)
        for _ in range(4):
            (ay, ax), (by, bx) = free[rng.integers(len(free))], free[rng.integers(len(free))]
            d = dijkstra(G, directed=False, indices=ay * nx + ax)[by * nx + bx] * 0.5
            start = grid.cell_center(int(ax), int(ay))
            goal = grid.cell_center(int(bx), int(by))
            for jp in ("auto", "never"):
                res = plan_astar(grid, start, goal, AStarOptions(jump_points=jp))
                if math.isinf(d):
                    assert res.status is Status.NO_PATH and res.path is None
                    assert math.isinf(res.cost) and math.isinf(res.length)
                    continue
                assert res.status is Status.EXACT
                assert res.cost == pytest.approx(d, rel=1e-9, abs=1e-12)
                assert res.stats["jump_points"] is (uniform and jp == "auto")
                assert res.path.start == pytest.approx(start) and res.path.end == pytest.approx(
                    goal
                )
                check_valid(grid, res)
                if path_cost is not None:
                    assert path_cost(grid, res.path) == pytest.approx(res.cost, rel=1e-9, abs=1e-12)
                checked += 1
    assert checked > 100


def test_reference_astar_agrees_with_kernel():
    rng = np.random.default_rng(3)
    for _ in range(25):
        cost = random_map(rng, uniform=False)
        free = np.argwhere(np.isfinite(cost))
        if len(free) < 2:
            continue
        grid = GridMap(cost)
        (ay, ax), (by, bx) = free[rng.integers(len(free))], free[rng.integers(len(free))]
        ref, ref_path = reference_astar(cost, (int(ax), int(ay)), (int(bx), int(by)))
        res = plan_astar(grid, centre((ax, ay)), centre((bx, by)))
        if ref_path is None:
            assert res.status is Status.NO_PATH
        else:
            assert res.cost == pytest.approx(ref, rel=1e-9)
            assert ref_path[0] == (ax, ay) and ref_path[-1] == (bx, by)


def test_hand_checked_grids():
    # Straight row of cost 2: 4 steps x 2.
    assert plan(GridMap(np.full((1, 5), 2.0)), (0.5, 0.5), (4.5, 0.5)).cost == pytest.approx(8.0)
    # Pure diagonal on a 3x3 of ones: 2 sqrt(2).
    res = plan(GridMap(np.ones((3, 3))), (0.5, 0.5), (2.5, 2.5), jump_points="never")
    assert res.cost == pytest.approx(2 * SQRT2) and len(res.path) == 3
    # Mean of the two cells: 1 -> 3 costs (1 + 3) / 2.
    assert plan(GridMap([[1.0, 3.0]]), (0.5, 0.5), (1.5, 0.5)).cost == pytest.approx(2.0)
    # Corner rule: the diagonal (0,0)->(1,1) is forbidden when (1,0) is lethal; go round via (0,1).
    c = np.ones((2, 2))
    c[0, 1] = np.inf
    res = plan(GridMap(c), (0.5, 0.5), (1.5, 1.5))
    assert res.cost == pytest.approx(2.0)
    np.testing.assert_allclose(res.path.xy, [[0.5, 0.5], [0.5, 1.5], [1.5, 1.5]])
    # A cheap detour beats a straight expensive strip: 3 wide, middle row cost 10.
    c = np.ones((3, 3))
    c[0, 1] = 10.0
    assert plan(GridMap(c), (0.5, 0.5), (2.5, 0.5)).cost == pytest.approx(2 * SQRT2)
    # Resolution scales the cost: 1 step of 0.25 m at cost 4.
    assert plan(
        GridMap([[4.0, 4.0]], resolution=0.25), (0.1, 0.1), (0.4, 0.1)
    ).cost == pytest.approx(1.0)
    # Start and goal in the same cell.
    res = plan(GridMap(np.ones((3, 3))), (0.2, 0.2), (0.7, 0.9), heading=1.0)
    assert res.status is Status.EXACT and res.cost == 0.0 and len(res.path) == 1
    assert res.path.yaw[0] == pytest.approx(1.0)


def test_no_path_and_diagonal_gap():
    c = np.ones((5, 5))
    c[:, 2] = np.inf
    res = plan(GridMap(c), (0.5, 0.5), (4.5, 4.5))
    assert res.status is Status.NO_PATH and res.path is None and math.isinf(res.cost)
    # Two lethal cells touching at a corner close the gap (no squeezing between them).
    c = np.ones((2, 2))
    c[0, 1] = c[1, 0] = np.inf
    for jp in ("auto", "never"):
        assert plan(GridMap(c), (0.5, 0.5), (1.5, 1.5), jump_points=jp).status is Status.NO_PATH


def test_weighted_within_bound():
    rng = np.random.default_rng(5)
    cost = rng.uniform(1.0, 5.0, (40, 40))
    cost[rng.random((40, 40)) < 0.2] = np.inf
    cost[0, 0] = cost[39, 39] = 1.0
    grid = GridMap(cost)
    opt = plan(grid, (0.5, 0.5), (39.5, 39.5))
    assert opt.status is Status.EXACT
    for w in (1.5, 3.0, 10.0):
        res = plan(grid, (0.5, 0.5), (39.5, 39.5), heuristic_weight=w)
        assert res.status is Status.APPROXIMATE and res.stats["heuristic_weight"] == w
        assert opt.cost - 1e-9 <= res.cost <= w * opt.cost + 1e-9
        assert res.expansions <= opt.expansions
        check_valid(grid, res)
    # Weighted A* on a uniform map: plain A* under "auto", JPS under "always"; both within w.
    u = np.where(np.isinf(cost), np.inf, 1.0)
    ug = GridMap(u)
    uopt = plan(ug, (0.5, 0.5), (39.5, 39.5)).cost
    for jp in ("auto", "always"):
        res = plan(ug, (0.5, 0.5), (39.5, 39.5), heuristic_weight=2.0, jump_points=jp)
        assert res.stats["jump_points"] is (jp == "always")
        assert uopt - 1e-9 <= res.cost <= 2.0 * uopt + 1e-9


def test_timeout_returns_path_to_nearest_expanded_node():
    grid = GridMap(np.random.default_rng(0).uniform(1.0, 2.0, (60, 60)))
    full = plan(grid, (0.5, 0.5), (59.5, 59.5))
    res = plan(grid, (0.5, 0.5), (59.5, 59.5), max_expansions=50)
    assert (
        res.status is Status.TIMEOUT
        and res.expansions == 50
        and res.stats["limit"] == "max_expansions"
    )
    assert res.path is not None and res.path.start == (0.5, 0.5)
    check_valid(grid, res)
    end = np.floor(res.path.xy[-1]).astype(int)
    assert tuple(end) == res.stats["reached_cell"] and tuple(end) != (59, 59)
    # The partial path's cost is still its line integral, and it is an optimal path to its end.
    sub = plan(grid, (0.5, 0.5), tuple(res.path.xy[-1]))
    assert res.cost == pytest.approx(sub.cost, rel=1e-9)
    if path_cost is not None:
        assert path_cost(grid, res.path) == pytest.approx(res.cost, rel=1e-9)
    assert res.expansions < full.expansions
    # Expansion budget equal to what the search needs: still found.
    assert (
        plan(grid, (0.5, 0.5), (59.5, 59.5), max_expansions=full.expansions).status is Status.EXACT
    )
    # Wall-clock limit on a search far too big for it.
    big = GridMap(np.random.default_rng(1).uniform(1.0, 3.0, (800, 800)))
    plan(big, (0.5, 0.5), (1.5, 1.5))  # compile / allocate first
    res = plan(big, (0.5, 0.5), (799.5, 799.5), max_time_s=0.002)
    assert res.status is Status.TIMEOUT and res.stats["limit"] == "max_time_s"
    assert res.elapsed_s < 0.5 and res.path is not None
    # JPS honours limits too.
    res = plan(GridMap(np.ones((50, 50))), (0.5, 0.5), (49.5, 0.5), max_expansions=1)
    assert res.status is Status.TIMEOUT and res.stats["jump_points"]


def test_buffers_reused_between_queries_do_not_leak_state():
    rng = np.random.default_rng(9)
    cost = rng.uniform(1.0, 3.0, (30, 30))
    cost[rng.random((30, 30)) < 0.25] = np.inf
    cost[0, 0] = cost[29, 29] = cost[0, 29] = 1.0
    grid = GridMap(cost)
    first = [plan(grid, (0.5, 0.5), g).cost for g in ((29.5, 29.5), (29.5, 0.5))]
    plan(grid, (0.5, 0.5), (29.5, 29.5), max_expansions=5)  # an interrupted query in between
    again = [plan(grid, (0.5, 0.5), g).cost for g in ((29.5, 29.5), (29.5, 0.5))]
    assert first == again
    fresh = GridMap(cost)
    assert [plan(fresh, (0.5, 0.5), g).cost for g in ((29.5, 29.5), (29.5, 0.5))] == first


def test_heap_grows_on_a_large_open_search():
    grid = GridMap(np.random.default_rng(2).uniform(1.0, 9.0, (300, 300)))
    res = plan(grid, (0.5, 0.5), (299.5, 299.5))
    ref, _ = reference_astar(np.asarray(grid.cost), (0, 0), (299, 299))
    assert res.cost == pytest.approx(ref, rel=1e-9)


def test_errors_and_options():
    c = np.ones((5, 5))
    c[2, 2] = np.inf
    grid = GridMap(c)
    with pytest.raises(StartBlocked, match="start"):
        plan(grid, (2.5, 2.5), (0.5, 0.5))
    with pytest.raises(GoalBlocked, match="goal"):
        plan(grid, (0.5, 0.5), (2.5, 2.5))
    with pytest.raises(OutOfBounds, match="goal"):
        plan(grid, (0.5, 0.5), (7.5, 0.5))
    with pytest.raises(InvalidParameter, match="heuristic_weight"):
        AStarOptions(heuristic_weight=0.5)
    with pytest.raises(InvalidParameter, match="max_expansions"):
        AStarOptions(max_expansions=0)
    with pytest.raises(InvalidParameter, match="max_time_s"):
        AStarOptions(max_time_s=-1.0)
    with pytest.raises(InvalidParameter, match="jump_points"):
        AStarOptions(jump_points="sometimes")
    with pytest.raises(InvalidParameter, match="jump_points"):
        plan(GridMap([[1.0, 2.0]]), (0.5, 0.5), (1.5, 0.5), jump_points="always")
    assert AStarOptions(jump_points=True).jump_points == "always"
    assert AStarOptions(jump_points=False).jump_points == "never"
    with pytest.raises(InvalidParameter, match="heuristic_wieght"):
        plan(grid, (0.5, 0.5), (4.5, 4.5), heuristic_wieght=2.0)


def test_cost_to_go_matches_dijkstra_and_astar():
    rng = np.random.default_rng(4)
    cost = rng.uniform(1.0, 4.0, (15, 18))
    cost[rng.random((15, 18)) < 0.2] = np.inf
    cost[7, 9] = 1.0
    grid = GridMap(cost, resolution=2.0)
    field = cost_to_go(grid, grid.cell_center(9, 7))
    assert field.shape == (15, 18) and not field.flags.writeable
    d = dijkstra(grid_graph(cost), directed=False, indices=7 * 18 + 9).reshape(15, 18) * 2.0
    np.testing.assert_allclose(field, d, rtol=1e-9)
    assert cost_to_go(grid, grid.cell_center(9, 7)) is field  # cached
    for iy, ix in np.argwhere(np.isfinite(field))[::17]:
        res = plan(grid, grid.cell_center(int(ix), int(iy)), grid.cell_center(9, 7))
        assert res.cost == pytest.approx(field[iy, ix], rel=1e-9)


def test_record_expanded_lists_the_closed_cells():
    import numpy as np

    from terrapath.maps.grid import GridMap
    from terrapath.search.astar import AStarOptions, plan_astar

    cost = np.ones((30, 30))
    cost[5:25, 15] = np.inf
    grid = GridMap(cost, resolution=0.5, origin=(10.0, 20.0))
    for jp in ("never", "always"):
        res = plan_astar(
            grid, (11.0, 30.0), (24.0, 30.0), AStarOptions(record_expanded=True, jump_points=jp)
        )
        ex = res.stats["expanded_xy"]
        assert ex.shape == (res.expansions, 2)
        # every expanded point is a free cell centre, and the start cell was expanded first of all
        cells = grid.world_to_cells(ex)
        assert not grid.lethal[cells[:, 1], cells[:, 0]].any()
        assert any(np.allclose(p, res.path.xy[0]) for p in ex)
    assert "expanded_xy" not in plan_astar(grid, (11.0, 30.0), (24.0, 30.0)).stats
