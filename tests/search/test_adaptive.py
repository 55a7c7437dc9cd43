"""The adaptive planner (framed quadtree): costs against scipy's Dijkstra and fine-grid A*,
blocked and unreachable cases, pinch corners, limits, the decomposition and its cache.

Every path is checked independently of the planner: it visits free cells only, each step is an
8-connected move, no diagonal passes a lethal cell (the Moving AI rule of docs/conventions.md,
Cost), and its ``path_cost`` is the reported cost.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

import terrapath as tp
from reference import grid_graph
from terrapath.errors import GoalBlocked, InvalidParameter, OutOfBounds, StartBlocked
from terrapath.maps.grid import GridMap
from terrapath.search import adaptive as AD
from terrapath.search.adaptive import AdaptiveOptions, decomposition, plan_adaptive
from terrapath.search.result import Status

SQRT2 = math.sqrt(2.0)
LEAVES = (1, 2, 8, 64)


def check_path(grid: GridMap, res) -> None:
    """The independent check of the module docstring."""
    cells = np.floor(grid.world_to_grid(res.path.xy)).astype(int)
    lethal = grid.lethal
    assert not lethal[cells[:, 1], cells[:, 0]].any(), "enters a lethal cell"
    d = np.diff(cells, axis=0)
    if len(d):
        assert (np.abs(d).max(axis=1) == 1).all(), "a step that is no 8-connected move"
    for (x, y), (dx, dy) in zip(cells[:-1], d, strict=True):
        if dx and dy:
            assert not lethal[y, x + dx] and not lethal[y + dy, x], "cuts a pinch corner"
    assert tp.path_cost(grid, res.path) == pytest.approx(res.cost, rel=1e-12, abs=1e-12)


def random_map(rng, kind: str) -> np.ndarray:
    """Small maps of four kinds: uniform, weighted blocks, random lethal cells, a maze."""
    ny, nx = (int(v) for v in rng.integers(6, 30, 2))
    if kind == "uniform":
        cost = np.full((ny, nx), float(rng.uniform(0.5, 3.0)))
    elif kind == "blocks":
        cost = np.ones((ny, nx))
        for _ in range(6):
            x, y = rng.integers(0, nx), rng.integers(0, ny)
            w, h = rng.integers(1, 16, 2)
            cost[y : y + h, x : x + w] = rng.choice([0.5, 2.0, 4.0, 9.0])
    elif kind == "lethal":
        cost = rng.choice([1.0, 3.0], (ny, nx))
        cost[rng.random((ny, nx)) < rng.uniform(0.05, 0.4)] = np.inf
        return cost
    else:  # a maze: rooms at odd cells, walls between them with random doors
        cost = np.full((ny, nx), 1.5)
        cost[::2, ::2] = np.inf
        cost[::2, 1::2] = np.where(rng.random(cost[::2, 1::2].shape) < 0.55, np.inf, 1.5)
        cost[1::2, ::2] = np.where(rng.random(cost[1::2, ::2].shape) < 0.55, np.inf, 1.5)
        return cost
    cost[rng.random((ny, nx)) < rng.uniform(0.0, 0.15)] = np.inf
    return cost


@pytest.mark.parametrize("kind", ["uniform", "blocks", "lethal", "maze"])
def test_cost_equals_scipy_dijkstra(kind):
    rng = np.random.default_rng({"uniform": 1, "blocks": 2, "lethal": 3, "maze": 4}[kind])
    checked = no_path = 0
    for _ in range(12):
        cost = random_map(rng, kind)
        free = np.argwhere(np.isfinite(cost))
        if len(free) < 2:
            continue
        ny, nx = cost.shape
        grid = GridMap(cost, resolution=0.37, origin=(-3.1, 7.25))  # odd resolution and origin
        G = grid_graph(cost)
        for _ in range(3):
            (ay, ax), (by, bx) = free[rng.integers(len(free), size=2)]
            d = dijkstra(G, directed=False, indices=ay * nx + ax)[by * nx + bx] * 0.37
            start = grid.cell_center(int(ax), int(ay))
            goal = grid.cell_center(int(bx), int(by))
            for leaf in LEAVES:
                res = tp.plan(grid, start, goal, "adaptive", max_leaf_cells=leaf)
                if math.isinf(d):
                    assert res.status is Status.NO_PATH and res.path is None
                    assert math.isinf(res.cost)
                    no_path += 1
                    continue
                assert res.status is Status.EXACT
                assert res.cost == pytest.approx(d, rel=1e-9, abs=1e-12)
                assert res.path.start == pytest.approx(start)
                assert res.path.end == pytest.approx(goal)
                check_path(grid, res)
                checked += 1
    assert checked > 30  # queries x leaf sizes with a path
    if kind in ("lethal", "maze"):
        assert no_path > 0


def _blocky(n: int, seed: int) -> np.ndarray:
    """Large uniform blocks of four costs, lethal rectangles and a rough (per-cell) patch."""
    rng = np.random.default_rng(seed)
    cost = np.ones((n, n))
    for _ in range(12):
        x, y = rng.integers(0, n, 2)
        w, h = rng.integers(8, n // 2, 2)
        cost[y : y + h, x : x + w] = rng.choice([1.0, 1.5, 2.5, 4.0])
    for _ in range(10):
        x, y = rng.integers(0, n, 2)
        w, h = rng.integers(2, n // 8, 2)
        cost[y : y + h, x : x + w] = np.inf
    x, y = rng.integers(0, n - 20, 2)
    cost[y : y + 20, x : x + 20] = rng.uniform(1.0, 3.0, (20, 20))
    return cost


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_cost_equals_fine_grid_astar_on_large_blocks(seed):
    n = 150
    cost = _blocky(n, seed)
    grid = GridMap(cost, resolution=2.0, origin=(100.0, -50.0))
    free = np.argwhere(np.isfinite(cost))
    rng = np.random.default_rng(seed)
    for _ in range(6):
        (ay, ax), (by, bx) = free[rng.integers(len(free), size=2)]
        s, g = grid.cell_center(int(ax), int(ay)), grid.cell_center(int(bx), int(by))
        ref = tp.plan(grid, s, g, "astar", jump_points="never")
        for leaf in (16, 64, 256):
            res = tp.plan(grid, s, g, "adaptive", max_leaf_cells=leaf)
            assert res.status is ref.status
            if ref.path is None:
                continue
            assert res.cost == pytest.approx(ref.cost, rel=1e-9)
            check_path(grid, res)
            if leaf == 64 and ref.expansions > 2000:
                assert res.expansions < ref.expansions  # the leaves are crossed in one edge


def test_endpoints_inside_one_leaf_that_is_cheaper_to_leave():
    """Start and goal inside one dear leaf with a cheap ring round it: the best path leaves
    the leaf and comes back (so a leaf's shortcut is not always its cells' best path)."""
    cost = np.ones((34, 34))
    cost[1:33, 1:33] = 50.0  # one 32 x 32 leaf of cost 50 inside a ring of cost 1
    grid = GridMap(cost)
    s, g = (2.5, 16.5), (31.5, 16.5)  # cells (2, 16) and (31, 16): near the west and east sides
    res = tp.plan(grid, s, g, "adaptive", max_leaf_cells=32)
    G = grid_graph(cost)
    d = dijkstra(G, directed=False, indices=16 * 34 + 2)[16 * 34 + 31]
    assert res.cost == pytest.approx(d, rel=1e-12)
    assert res.cost < 50.0 * 29  # cheaper than straight across
    check_path(grid, res)
    # start and goal in the same interior cell; in the same leaf, near each other
    one = tp.plan(grid, (10.2, 10.7), (10.9, 10.1), "adaptive", heading=0.5)
    assert one.status is Status.EXACT and one.cost == 0.0 and len(one.path) == 1
    assert one.path.yaw[0] == pytest.approx(0.5)
    near = tp.plan(grid, (10.5, 10.5), (14.5, 12.5), "adaptive")
    assert near.cost == pytest.approx(50.0 * (2 + 2 * SQRT2))
    check_path(grid, near)


def test_blocked_endpoints_and_off_the_map():
    cost = np.ones((8, 8))
    cost[2, 3] = np.inf
    grid = GridMap(cost)
    with pytest.raises(StartBlocked, match="start"):
        tp.plan(grid, (3.5, 2.5), (7.5, 7.5), "adaptive")
    with pytest.raises(GoalBlocked, match="goal"):
        tp.plan(grid, (0.5, 0.5), (3.5, 2.5), "adaptive")
    with pytest.raises(OutOfBounds, match="goal"):
        tp.plan(grid, (0.5, 0.5), (9.5, 2.5), "adaptive")


def test_no_path_and_pinch_corners():
    c = np.ones((6, 6))
    c[:, 3] = np.inf
    res = tp.plan(GridMap(c), (0.5, 0.5), (5.5, 5.5), "adaptive")
    assert res.status is Status.NO_PATH and res.path is None and math.isinf(res.cost)
    # A wall with one gap where two lethal cells touch at a corner: no squeezing through.
    c = np.ones((8, 8))
    c[:4, 4] = np.inf
    c[4:, 3] = np.inf  # (4, 3) and (3, 4) touch diagonally: the pinch
    for leaf in LEAVES:
        res = tp.plan(GridMap(c), (0.5, 0.5), (7.5, 0.5), "adaptive", max_leaf_cells=leaf)
        assert res.status is Status.NO_PATH
    # The corner rule between leaves: one lethal cell beside a diagonal makes the path go round.
    c = np.ones((16, 16))
    c[8, 7] = np.inf
    grid = GridMap(c)
    for leaf in LEAVES:
        res = tp.plan(grid, (7.5, 7.5), (8.5, 8.5), "adaptive", max_leaf_cells=leaf)
        assert res.cost == pytest.approx(2.0)
        check_path(grid, res)


def test_decomposition_covers_every_free_cell_once_with_uniform_leaves():
    cost = _blocky(100, 7)
    grid = GridMap(cost)
    for leaf in (1, 4, 32, 128):
        info = decomposition(grid, leaf)
        t = AD._TREES.get(grid, leaf)
        cover = np.zeros(cost.shape, dtype=int)
        first = 0
        for x0, y0, s, c, q0, q1, _b0, _nb in t.leaves.tolist():
            x0, y0, s = int(x0), int(y0), int(s)
            assert s <= leaf and x0 % s == 0 and y0 % s == 0  # aligned quadtree blocks
            block = cost[y0 : y0 + s, x0 : x0 + s]
            assert block.shape == (s, s) and (block == c).all() and math.isfinite(c)
            cover[y0 : y0 + s, x0 : x0 + s] += 1
            assert q0 == first and q1 - q0 == (1 if s == 1 else 4 * s - 4)  # its border nodes
            first = int(q1)
        assert (cover == np.isfinite(cost)).all()
        assert info["nodes"] == first == t.n_nodes and info["leaves"] == t.n_leaves
        # every node is a border cell of its leaf, found back from its cell
        for q in np.random.default_rng(0).integers(0, t.n_nodes, 200):
            x, y, L = int(t.node_x[q]), int(t.node_y[q]), int(t.node_leaf[q])
            x0, y0, s = (int(v) for v in t.leaves[L, :3])
            assert x in (x0, x0 + s - 1) or y in (y0, y0 + s - 1)
            assert t.locate(x, y) == (q, L)
        # an interior cell is found in its leaf
        big = np.flatnonzero(t.leaves[:, 2] >= 4)
        if len(big):
            L = int(big[0])
            x0, y0 = (int(v) for v in t.leaves[L, :2])
            assert t.locate(x0 + 1, y0 + 2) == (-1, L)
    assert info["cells"] == np.isfinite(cost).sum() and info["bytes"] > 0


def test_the_decomposition_is_kept_and_set_up_counts_in_the_budget():
    cost = _blocky(120, 5)
    grid = GridMap(cost)
    s, g = (0.5, 0.5), (119.5, 119.5)
    cost[0, 0] = cost[119, 119] = 1.0
    grid = GridMap(cost)
    first = tp.plan(grid, s, g, "adaptive")
    again = tp.plan(grid, s, g, "adaptive")
    assert first.stats["setup_s"] > 0.0 and again.stats["setup_s"] == 0.0
    assert again.cost == first.cost and again.expansions == first.expansions
    # A budget the set-up alone exceeds ends the query before any search (the bands built
    # are kept, so a later query goes on from there).
    big = GridMap(np.add.outer(np.arange(3000) // 7 % 3, np.arange(3000) // 5 % 2) + 1.0)
    res = tp.plan(big, (0.5, 0.5), (2999.5, 2999.5), "adaptive", max_time_s=1e-4)
    assert res.status is Status.TIMEOUT and res.stats["limit"] == "max_time_s"
    assert res.path is None and res.expansions == 0
    tree = AD._TREES.get(big, 128)
    assert not tree.done and tree.next_row >= 0
    res = tp.plan(big, (0.5, 0.5), (2999.5, 2999.5), "adaptive", max_time_s=None)
    assert res.status is Status.EXACT and tree.done
    AD._TREES.clear()
    AD._WORKSPACES.clear()


def test_limits_and_weighted_search():
    rng = np.random.default_rng(0)
    cost = np.repeat(np.repeat(rng.choice([1.0, 2.0, 3.0], (6, 6)), 16, 0), 16, 1)
    grid = GridMap(cost)
    s, g = (0.5, 0.5), (95.5, 95.5)
    opt = tp.plan(grid, s, g, "adaptive")
    assert opt.status is Status.EXACT
    assert opt.cost == pytest.approx(tp.plan(grid, s, g, "astar").cost, rel=1e-12)
    res = tp.plan(grid, s, g, "adaptive", max_expansions=20)
    assert res.status is Status.TIMEOUT and res.stats["limit"] == "max_expansions"
    assert res.expansions == 20 and res.path is not None and res.path.start == s
    check_path(grid, res)
    for w in (1.5, 4.0):
        res = tp.plan(grid, s, g, "adaptive", heuristic_weight=w)
        assert res.status is Status.APPROXIMATE
        assert opt.cost - 1e-9 <= res.cost <= w * opt.cost + 1e-9
        check_path(grid, res)


def test_options_are_checked():
    assert AdaptiveOptions().max_time_s == 30.0 and AdaptiveOptions().max_leaf_cells == 128
    with pytest.raises(InvalidParameter, match="max_leaf_cells: must be a power of two"):
        AdaptiveOptions(max_leaf_cells=48)
    with pytest.raises(InvalidParameter, match="max_leaf_cells"):
        AdaptiveOptions(max_leaf_cells=2048)
    with pytest.raises(InvalidParameter, match="max_leaf_cells"):
        tp.plan(GridMap(np.ones((4, 4))), (0.5, 0.5), (3.5, 3.5), "adaptive", max_leaf_cells=0)
    res = plan_adaptive(GridMap(np.ones((4, 4))), (0.5, 0.5), (3.5, 3.5))  # options=None
    assert res.status is Status.EXACT and res.cost == pytest.approx(3 * SQRT2)


def test_terrain_queries_run_the_fine_grid_terrain_search():
    iy, ix = np.mgrid[0:30, 0:30]
    grid = GridMap(np.ones((30, 30)), layers={"elevation": 0.05 * ix + 0.02 * iy})
    s, g = (1.5, 1.5), (28.5, 27.5)
    for objective in ("cost", "time"):
        ref = tp.plan(grid, s, g, "astar", objective=objective)
        res = tp.plan(grid, s, g, "adaptive", objective=objective)
        assert res.stats["fine_grid"] is True and res.status is ref.status
        assert res.cost == pytest.approx(ref.cost, rel=1e-12)
        assert res.stats["objective"] == pytest.approx(ref.stats["objective"], rel=1e-12)
        assert res.stats["objective_kind"] == objective
