"""Exact A* with landmarks (ALT) on maps with several cell costs: scipy Dijkstra as the oracle."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

import terrapath.search.astar as A
from reference import grid_graph
from terrapath._core.landmarks import build_weighted_landmarks
from terrapath.maps.grid import GridMap
from terrapath.search.astar import AStarOptions, plan_astar, plan_astar_canonical, prepare_jps
from terrapath.search.result import Status


def random_weighted(rng, walls: bool = False):
    ny, nx = (int(v) for v in rng.integers(6, 30, 2))
    cost = rng.uniform(0.5, 4.0, (ny, nx))
    cost[rng.random((ny, nx)) < rng.uniform(0.0, 0.35)] = np.inf
    if walls:  # a full wall: two components
        cost[:, nx // 2] = np.inf
    return cost


@pytest.mark.parametrize("walls", [False, True])
def test_landmark_queries_equal_scipy_dijkstra(walls):
    """prepare_jps builds the fields on any map; every query then uses them and stays exact."""
    rng = np.random.default_rng(21 + walls)
    used = no_path = 0
    for _ in range(25):
        cost = random_weighted(rng, walls)
        free = np.argwhere(np.isfinite(cost))
        if len(free) < 2:
            continue
        ny, nx = cost.shape
        grid = GridMap(cost, resolution=0.5)
        info = prepare_jps(grid)
        assert info["table_s"] == 0.0 and info["landmark_bytes"] > 0
        G = grid_graph(cost)
        for _ in range(6):
            (ay, ax), (by, bx) = free[rng.integers(len(free))], free[rng.integers(len(free))]
            d = dijkstra(G, directed=False, indices=ay * nx + ax)[by * nx + bx] * 0.5
            res = plan_astar(
                grid, grid.cell_center(int(ax), int(ay)), grid.cell_center(int(bx), int(by))
            )
            assert res.stats["landmarks"] == A.LANDMARKS
            if math.isinf(d):
                assert res.status is Status.NO_PATH and res.path is None
                no_path += 1
                continue
            assert res.status is Status.EXACT
            assert res.cost == pytest.approx(d, rel=1e-9, abs=1e-12)
            used += 1
    assert used > 60
    if walls:
        assert no_path > 5


def test_fields_are_exact_and_far_apart():
    rng = np.random.default_rng(5)
    cost = random_weighted(rng)
    grid = GridMap(cost)
    m = A.map_data(grid)
    L = 4
    lm, cells = build_weighted_landmarks(m.free, m.hcost, m.mask, m.W, L)
    ny, nx = cost.shape
    G = grid_graph(cost)
    for i, c in enumerate(cells):
        iy, ix = divmod(int(c), m.W)
        ref = dijkstra(G, directed=False, indices=(iy - 1) * nx + (ix - 1))
        field = lm[i::L].reshape(m.H, m.W)[1:-1, 1:-1].ravel()
        fin = np.isfinite(ref)
        assert np.allclose(field[fin], ref[fin], rtol=1e-12)
        assert np.array_equal(np.isinf(field), np.isinf(ref))
    assert len(set(cells.tolist())) == L


def test_ski_rental_switches_and_history_free_variants_do_not(monkeypatch):
    monkeypatch.setattr(A, "_WEIGHTED_LANDMARK_S_PER_CELL", 1e-12)
    monkeypatch.setattr(A, "_WEIGHTED_LANDMARK_MIN_CELLS", 0)
    rng = np.random.default_rng(8)
    cost = rng.uniform(1.0, 3.0, (40, 50))
    grid = GridMap(cost)
    a, b = grid.cell_center(1, 1), grid.cell_center(47, 37)
    first = plan_astar(grid, a, b)
    assert "landmarks" not in first.stats  # nothing spent yet: octile heuristic
    second = plan_astar(grid, a, b)
    assert second.stats["landmarks"] == A.LANDMARKS
    assert second.cost == pytest.approx(first.cost, rel=1e-12)
    assert second.expansions < first.expansions
    canon = plan_astar_canonical(grid, a, b)
    rec = plan_astar(grid, a, b, AStarOptions(record_expanded=True))
    heavy = plan_astar(grid, a, b, AStarOptions(heuristic_weight=1.5))
    for r in (canon, rec, heavy):
        assert "landmarks" not in r.stats
    assert canon.cost == pytest.approx(first.cost, rel=1e-12)
    assert len(rec.stats["expanded_xy"]) == first.expansions


def test_threads_building_landmarks_agree(monkeypatch):
    monkeypatch.setattr(A, "_WEIGHTED_LANDMARK_S_PER_CELL", 0.0)
    monkeypatch.setattr(A, "_WEIGHTED_LANDMARK_MIN_CELLS", 0)
    rng = np.random.default_rng(9)
    cost = rng.uniform(1.0, 3.0, (120, 120))
    cost[rng.random(cost.shape) < 0.1] = np.inf
    cost[0, 0] = cost[119, 119] = cost[0, 119] = cost[119, 0] = 1.0
    grid = GridMap(cost)
    pairs = [((0, 0), (119, 119)), ((0, 119), (119, 0)), ((0, 0), (119, 0))] * 3
    serial = [
        plan_astar_canonical(grid, grid.cell_center(*s), grid.cell_center(*g)).cost
        for s, g in pairs
    ]
    out: dict[int, float] = {}

    def work(i, s, g):
        out[i] = plan_astar(grid, grid.cell_center(*s), grid.cell_center(*g)).cost

    threads = [threading.Thread(target=work, args=(i, *p)) for i, p in enumerate(pairs)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i, c in enumerate(serial):
        assert out[i] == pytest.approx(c, rel=1e-9)


def test_small_maps_never_switch_by_themselves():
    rng = np.random.default_rng(4)
    grid = GridMap(rng.uniform(1.0, 3.0, (100, 100)))
    a, b = grid.cell_center(0, 0), grid.cell_center(99, 99)
    runs = [plan_astar(grid, a, b) for _ in range(5)]
    assert all("landmarks" not in r.stats for r in runs)
    assert len({r.expansions for r in runs}) == 1
