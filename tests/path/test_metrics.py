"""PathMetrics and its functions: heading change, Menger curvature, clearance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terrapath.maps.grid import GridMap
from terrapath.path.metrics import PathMetrics, clearance, curvature, heading_changes, path_cost
from terrapath.path.path import Path


def test_right_angle_turn():
    xy = [[0.0, 0.0], [2.0, 0.0], [2.0, 3.0]]
    dh = heading_changes(xy)
    np.testing.assert_allclose(dh, [math.pi / 2])
    m = PathMetrics.of(xy)
    assert m.n_points == 3
    assert m.length_m == pytest.approx(5.0)
    assert m.max_heading_change_rad == pytest.approx(math.pi / 2)
    assert m.max_heading_change_deg == pytest.approx(90.0)
    # The circle through (0,0), (2,0), (2,3) has the hypotenuse sqrt(13) as diameter.
    assert m.max_curvature == pytest.approx(2 / math.sqrt(13))
    assert m.cost is None and m.min_clearance_m is None
    # A right turn is negative.
    assert heading_changes([[0, 0], [1, 0], [1, -1]])[0] == pytest.approx(-math.pi / 2)
    assert curvature([[0, 0], [1, 0], [1, -1]])[0] < 0


def test_circle_arc_curvature():
    r = 7.5
    a = np.linspace(0.0, 2.0, 25)
    xy = np.c_[r * np.cos(a) + 3.0, r * np.sin(a) - 1.0]  # counter-clockwise
    k = curvature(xy)
    assert k.shape == (23,)
    np.testing.assert_allclose(k, 1.0 / r, rtol=1e-9)
    np.testing.assert_allclose(heading_changes(xy), a[1] - a[0], rtol=1e-9)
    np.testing.assert_allclose(curvature(xy[::-1]), -1.0 / r, rtol=1e-9)


def test_straight_and_repeated_points():
    xy = [[0, 0], [1, 1], [1, 1], [2, 2], [5, 5]]
    np.testing.assert_allclose(heading_changes(xy), [0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(curvature(xy), [0.0, 0.0], atol=1e-15)
    m = PathMetrics.of(xy)
    assert m.n_points == 5
    assert m.max_heading_change_rad == pytest.approx(0.0, abs=1e-15)
    assert heading_changes([[0, 0], [1, 0]]).shape == (0,)
    assert PathMetrics.of([[1.0, 2.0]]).length_m == 0.0
    # A reversal onto the same line is a cusp of pi.
    assert abs(heading_changes([[0, 0], [1, 0], [0, 0]])[0]) == pytest.approx(math.pi)


def test_path_metrics_through_path_and_grid():
    cost = np.full((10, 10), 2.0)
    cost[4:6, 6] = np.inf  # a wall segment at x in [6, 7] m, y in [4, 6] m
    grid = GridMap(cost)
    p = Path.from_xy([[0.5, 5.0], [3.5, 5.0], [3.5, 8.5]])
    m = p.metrics
    assert isinstance(m, PathMetrics)
    assert m.length_m == pytest.approx(p.length)
    assert m.n_cusps == 0
    mg = PathMetrics.of(p, grid)
    assert mg.cost == pytest.approx(path_cost(grid, p))
    assert mg.cost == pytest.approx(2.0 * 6.5)
    # Nearest lethal boundary: the wall's west face x = 6 at y = 5 is 2.5 m from (3.5, 5).
    assert mg.min_clearance_m == pytest.approx(2.5)


def test_clearance():
    cost = np.ones((12, 12))
    cost[6, 6] = np.inf  # lethal square [6, 7] x [6, 7] (cells of 1 m)
    grid = GridMap(cost)
    # Along y = 2: nearest point of the square is its south edge, 4 m away, at x in [6, 7].
    assert clearance(grid, [[0.5, 2.0], [11.5, 2.0]]) == pytest.approx(4.0)
    # Diagonal approach: the nearest point is the square's corner (6, 6), from the end (4, 4).
    assert clearance(grid, [[1.0, 1.0], [4.0, 4.0]]) == pytest.approx(math.hypot(2.0, 2.0))
    # Touching the obstacle gives 0, passing through it 0.
    assert clearance(grid, [[6.5, 0.5], [6.5, 6.0]]) == pytest.approx(0.0)
    assert clearance(grid, [[6.5, 0.5], [6.5, 11.5]]) == 0.0
    # Resolution and origin scale it.
    g2 = GridMap(cost, resolution=0.5, origin=(-3.0, 10.0))
    assert clearance(g2, g2.grid_to_world([[0.5, 2.0], [11.5, 2.0]])) == pytest.approx(2.0)
    assert clearance(GridMap(np.ones((3, 3))), [[0.5, 0.5], [2.5, 2.5]]) == math.inf


def test_clearance_matches_brute_force():
    rng = np.random.default_rng(5)
    cost = np.where(rng.random((15, 20)) < 0.08, np.inf, 1.0)
    grid = GridMap(cost, resolution=0.5)
    lethal = np.argwhere(np.isinf(cost))  # (iy, ix)
    for _ in range(20):
        pts = rng.uniform([0, 0], [10, 7.5], size=(3, 2))
        got = clearance(grid, pts)
        # Brute force over dense samples and every lethal square.
        g = grid.world_to_grid(pts)
        s = np.concatenate(
            [g[i] + np.linspace(0, 1, 400)[:, None] * (g[i + 1] - g[i]) for i in range(2)]
        )
        ddx = np.maximum(
            np.maximum(lethal[None, :, 1] - s[:, None, 0], s[:, None, 0] - lethal[None, :, 1] - 1),
            0,
        )
        ddy = np.maximum(
            np.maximum(lethal[None, :, 0] - s[:, None, 1], s[:, None, 1] - lethal[None, :, 0] - 1),
            0,
        )
        exact = np.hypot(ddx, ddy).min() * grid.resolution
        # Sampled at <= half a cell: within a quarter cell above the exact minimum, never below.
        assert exact - 1e-9 <= got <= exact + 0.25 * grid.resolution + 1e-9
