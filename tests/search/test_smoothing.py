"""astar-smooth: cost-aware line-of-sight smoothing never raises cost or clips obstacles."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from terrapath._core.segment import segment_blocked
from terrapath.errors import InvalidParameter, StartBlocked
from terrapath.maps.grid import GridMap
from terrapath.path.metrics import path_cost
from terrapath.search.astar import AStarOptions, plan_astar
from terrapath.search.planner import plan
from terrapath.search.result import Status
from terrapath.search.smoothing import AStarSmoothOptions, plan_astar_smooth, smooth_path_cells


def _random_grid(rng, n=30, lethal=0.25, resolution=1.0):
    c = rng.uniform(1.0, 5.0, (n, n))
    c[rng.random((n, n)) < lethal] = np.inf
    return GridMap(c, resolution=resolution, origin=(2.0, -1.0))


def _free_point(rng, grid):
    while True:
        ix, iy = int(rng.integers(grid.nx)), int(rng.integers(grid.ny))
        if not grid.lethal[iy, ix]:
            x0, y0 = grid.cell_center(ix, iy)
            r = grid.resolution
            return (x0 + rng.uniform(-0.5, 0.5) * r, y0 + rng.uniform(-0.5, 0.5) * r)


def test_never_raises_cost_and_never_clips_obstacles():
    rng = np.random.default_rng(1)
    checked = 0
    for k in range(40):
        grid = _random_grid(rng, lethal=0.3, resolution=0.5 if k % 2 else 1.0)
        s, t = _free_point(rng, grid), _free_point(rng, grid)
        res = plan_astar_smooth(grid, s, t)
        ref = plan_astar(grid, s, t)
        assert res.status is ref.status
        if res.path is None:
            continue
        checked += 1
        assert res.status is Status.EXACT
        xy = res.path.xy
        assert tuple(xy[0]) == pytest.approx(s, abs=1e-12)
        assert tuple(xy[-1]) == pytest.approx(t, abs=1e-12)
        assert res.cost == pytest.approx(path_cost(grid, res.path), rel=1e-12)
        # Never dearer than the A* path it started from (joined to the exact endpoints).
        unsmoothed = np.concatenate([[s], ref.path.xy, [t]])
        assert res.stats["unsmoothed_cost"] == pytest.approx(path_cost(grid, unsmoothed), rel=1e-12)
        assert res.cost <= path_cost(grid, unsmoothed) * (1 + 1e-9)
        assert res.stats["astar_cost"] == pytest.approx(ref.cost, rel=1e-12)
        g = grid.world_to_grid(xy)
        for a, b in itertools.pairwise(g):
            assert not segment_blocked(grid.cost, a[0], a[1], b[0], b[1])
        assert len(xy) <= len(ref.path) + 2
    assert checked >= 20


def test_shortcut_does_not_drive_through_dear_terrain():
    # A cheap L-shaped track round a dear block: line of sight across the block exists, but a
    # cost-blind shortcut would pay 30 per metre.
    c = np.full((20, 20), 30.0)
    c[0:3, :] = 1.0  # south track
    c[:, 17:20] = 1.0  # east track
    grid = GridMap(c)
    res = plan_astar_smooth(grid, (0.5, 1.5), (18.5, 19.5))
    astar = plan_astar(grid, (0.5, 1.5), (18.5, 19.5))
    assert res.cost <= res.stats["unsmoothed_cost"]
    assert res.cost < 1.05 * astar.cost  # stays on the track
    blind = path_cost(grid, [(0.5, 1.5), (18.5, 19.5)])
    assert blind > 10 * res.cost
    assert res.length < astar.length  # it still smoothed the track's corners


def test_does_not_clip_an_inflated_obstacle():
    c = np.ones((30, 30))
    c[10:20, 12:18] = np.inf
    grid = GridMap(c, resolution=0.2).inflate(0.5)
    res = plan_astar_smooth(grid, (0.5, 3.0), (5.5, 3.0))
    assert res.reached_goal
    assert math.isfinite(path_cost(grid, res.path))
    assert len(res.path) < res.stats["astar_points"] + 2


def test_straight_open_map_smooths_to_one_segment():
    grid = GridMap(np.ones((20, 30)))
    res = plan(grid, (0.2, 0.7), (29.6, 13.3), method="astar-smooth")
    assert len(res.path) == 2
    assert res.cost == pytest.approx(math.hypot(29.4, 12.6), rel=1e-12)


def test_smooth_path_cells_is_monotone_in_cost():
    rng = np.random.default_rng(4)
    grid = _random_grid(rng, n=25, lethal=0.0)
    # A random wiggly walk through cell centres (no lethal cells on this map).
    pts = [np.array([0.5, 0.5])]
    while len(pts) < 60:
        step = rng.integers(-1, 2, 2)
        nxt = np.clip(pts[-1] + step, 0.5, 24.5)
        if (nxt != pts[-1]).any():
            pts.append(nxt)
    pts = np.array(pts)
    out = smooth_path_cells(grid, pts, 4)
    assert np.array_equal(out[0], pts[0]) and np.array_equal(out[-1], pts[-1])
    before = path_cost(grid, grid.grid_to_world(pts))
    after = path_cost(grid, grid.grid_to_world(out))
    assert after <= before * (1 + 1e-9)


def test_weight_timeout_and_statuses():
    rng = np.random.default_rng(2)
    grid = _random_grid(rng, n=40, lethal=0.15)
    s, t = (0.6 + 2.0, 0.4 - 1.0), (39.2 + 2.0, 38.9 - 1.0)
    grid = grid.with_cost(np.where(np.arange(40)[None, :] < 2, 1.0, grid.cost))
    r1 = plan_astar_smooth(grid, s, t, AStarSmoothOptions(jump_points="never"))
    assert r1.status is Status.EXACT
    r3 = plan_astar_smooth(grid, s, t, AStarSmoothOptions(heuristic_weight=3.0))
    assert r3.status is Status.APPROXIMATE
    # Bound of weighted A* on the A* stage; smoothing only lowers cost.
    assert r3.cost <= 3.0 * r3.stats["unsmoothed_cost"]
    assert r3.stats["astar_cost"] <= 3.0 * r1.stats["astar_cost"] * (1 + 1e-9)
    rt = plan_astar_smooth(grid, s, t, AStarSmoothOptions(max_expansions=20))
    assert rt.status is Status.TIMEOUT and rt.stats["limit"] == "max_expansions"
    assert tuple(rt.path.xy[0]) == pytest.approx(s)
    assert rt.cost == pytest.approx(path_cost(grid, rt.path), rel=1e-12)
    c = np.ones((6, 6))
    c[:, 3] = np.inf
    rn = plan_astar_smooth(GridMap(c), (0.5, 0.5), (5.5, 5.5))
    assert rn.status is Status.NO_PATH and rn.path is None


def test_start_on_a_corner_beside_a_lethal_cell():
    c = np.ones((5, 5))
    c[2, 2] = np.inf
    grid = GridMap(c)
    # (2, 2) lies in lethal cell (2, 2) by the half-open rule but touches free cells.
    res = plan_astar_smooth(grid, (2.0, 2.0), (4.5, 4.5))
    assert res.reached_goal and tuple(res.path.xy[0]) == (2.0, 2.0)
    assert math.isfinite(res.cost)
    with pytest.raises(StartBlocked, match="start"):
        plan_astar_smooth(grid, (2.5, 2.5), (0.5, 0.5))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"heuristic_wieght": 2.0}, "heuristic_wieght"),
        ({"heuristic_weight": 0.5}, "heuristic_weight"),
        ({"max_expansions": -1}, "max_expansions"),
        ({"smoothing_lookahead": 0}, "smoothing_lookahead"),
        ({"jump_points": "sometimes"}, "jump_points"),
    ],
)
def test_bad_options_name_the_option(kwargs, field):
    grid = GridMap(np.ones((4, 4)))
    with pytest.raises(InvalidParameter, match=field):
        plan(grid, (0.5, 0.5), (3.5, 3.5), method="astar-smooth", **kwargs)


def test_options_carry_the_astar_fields():
    o = AStarSmoothOptions(heuristic_weight=2.0, max_expansions=10, jump_points=False)
    assert o.astar_options() == AStarOptions(
        heuristic_weight=2.0, max_expansions=10, jump_points="never"
    )
