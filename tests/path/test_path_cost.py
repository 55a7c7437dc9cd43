"""path_cost and line_of_sight: the exact line integral of docs/conventions.md in world metres."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reference import reference_segment_cost
from terrapath.errors import InvalidParameter
from terrapath.maps.grid import GridMap
from terrapath.path.metrics import line_of_sight, path_cost
from terrapath.path.path import Path

INF = math.inf


def test_resolution_and_origin():
    # 2 x 3 cells of 0.5 m, origin (10, -4); cost[iy, ix].
    cost = np.array([[1.0, 2.0, 4.0], [8.0, INF, 3.0]])
    grid = GridMap(cost, resolution=0.5, origin=(10.0, -4.0))
    # East along the middle of row 0: 0.5 m of each cell.
    assert path_cost(grid, [[10.0, -3.75], [11.5, -3.75]]) == pytest.approx(0.5 * (1 + 2 + 4))
    # Along the edge between rows 0 and 1 (y = -3.5): cheaper side each time, lethal ignored.
    assert path_cost(grid, [[10.0, -3.5], [11.5, -3.5]]) == pytest.approx(0.5 * (1 + 2 + 3))
    # An L-shaped path, up the west border then east along the north border: 8, then 8, lethal.
    assert path_cost(grid, [[10.0, -4.0], [10.0, -3.0], [10.5, -3.0]]) == pytest.approx(
        0.5 * (1 + 8 + 8)
    )
    assert path_cost(grid, [[10.0, -3.0], [11.0, -3.0]]) == INF
    # Diagonal through cell (0, 0) then its corner with the lethal cell (1, 1) and on into (2, 1)?
    # From (10, -4) to (11, -3) passes the corner (10.5, -3.5): cells (0,0) and (1,1) -> lethal.
    assert path_cost(grid, [[10.0, -4.0], [11.0, -3.0]]) == INF
    # A Path object works the same as its points.
    p = Path.from_xy([[10.0, -3.75], [11.5, -3.75]])
    assert path_cost(grid, p) == pytest.approx(3.5)


def test_world_points_that_should_be_on_grid_lines_are():
    # origin 0.1 and resolution 0.1: (x - 0.1) / 0.1 is off an integer by 1 ulp for many x.
    cost = np.array([[1.0, 1.0, 1.0], [5.0, 5.0, 5.0]])
    grid = GridMap(cost, resolution=0.1, origin=(0.1, 0.1))
    y = 0.2  # the line between the rows
    assert path_cost(grid, [[0.1, y], [0.4, y]]) == pytest.approx(0.3)


def test_single_point_and_off_map():
    grid = GridMap(np.array([[1.0, INF]]))
    assert path_cost(grid, [[0.5, 0.5]]) == 0.0
    assert path_cost(grid, [[0.5, 0.5], [0.5, 0.5]]) == 0.0
    assert path_cost(grid, [[1.5, 0.5]]) == INF  # inside the obstacle
    assert path_cost(grid, [[0.5, 0.5], [0.5, 1.5]]) == INF  # leaves the map
    assert path_cost(grid, [[-0.1, 0.5]]) == INF


def test_bad_path_input():
    grid = GridMap(np.ones((2, 2)))
    with pytest.raises(InvalidParameter, match="path"):
        path_cost(grid, [[0.0, 0.0, 1.0]])
    with pytest.raises(InvalidParameter, match="finite"):
        path_cost(grid, [[0.0, math.nan]])


def test_line_of_sight():
    cost = np.ones((3, 3))
    cost[1, 1] = INF
    grid = GridMap(cost, resolution=2.0)
    assert line_of_sight(grid, (1.0, 1.0), (5.0, 1.0))
    assert not line_of_sight(grid, (1.0, 1.0), (5.0, 5.0))
    assert line_of_sight(grid, (0.0, 2.0), (6.0, 2.0))  # along the obstacle's south edge
    assert not line_of_sight(grid, (1.0, 1.0), (7.0, 1.0))  # off the map
    pinch = GridMap(np.array([[1.0, INF], [INF, 1.0]]))
    assert not line_of_sight(pinch, (0.5, 0.5), (1.5, 1.5))
    assert line_of_sight(pinch, (0.5, 0.5), (1.0, 1.0))


@st.composite
def weighted_paths(draw):
    ny, nx = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    vals = draw(st.lists(st.sampled_from([1.0, 1.5, 4.0, INF]), min_size=nx * ny, max_size=nx * ny))
    res = draw(st.sampled_from([0.25, 0.5, 1.0, 3.0]))
    origin = (draw(st.sampled_from([0.0, -7.5, 12.25])), draw(st.sampled_from([0.0, 3.1])))
    grid = GridMap(np.array(vals).reshape(ny, nx), resolution=res, origin=origin)
    n = draw(st.integers(1, 5))
    q = draw(st.sampled_from([1, 2, 3, 4]))
    pts = [(draw(st.integers(0, nx * q)) / q, draw(st.integers(0, ny * q)) / q) for _ in range(n)]
    return grid, pts


@settings(max_examples=150, deadline=None)
@given(weighted_paths())
def test_path_cost_is_resolution_times_reference_and_bounded(case):
    grid, cells = case
    xy = grid.grid_to_world(np.array(cells, dtype=float))
    c = path_cost(grid, xy)
    length = float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0
    moves = [(a, b) for a, b in itertools.pairwise(cells) if a != b]
    if moves:
        ref = sum(reference_segment_cost(grid.cost, *a, *b) for a, b in moves)
    else:  # a single point
        ref = reference_segment_cost(grid.cost, *cells[0], *cells[0])
    if math.isinf(c) and math.isfinite(ref):
        # Only the vertex rule can block a path whose segments are all free: some interior
        # vertex sits on a corner between two diagonally touching lethal cells.
        def lethal(i, j):
            return not (0 <= i < grid.nx and 0 <= j < grid.ny) or math.isinf(grid.cost[j, i])

        assert any(
            x == int(x)
            and y == int(y)
            and (
                (lethal(int(x) - 1, int(y) - 1) and lethal(int(x), int(y)))
                or (lethal(int(x) - 1, int(y)) and lethal(int(x), int(y) - 1))
            )
            for x, y in cells[1:-1]
        )
    if math.isfinite(c):
        # Never below its length x the map's minimum cost, never above length x the maximum.
        free = grid.cost[np.isfinite(grid.cost)]
        assert c >= length * grid.min_cost * (1 - 1e-12)
        assert c <= length * free.max() * (1 + 1e-12)
        assert c == pytest.approx(ref * grid.resolution, rel=1e-9)
    # Reversal symmetry.
    back = path_cost(grid, xy[::-1])
    assert (math.isinf(c) and math.isinf(back)) or back == pytest.approx(c, rel=1e-12)


def test_grid_lines_far_from_the_origin():
    # UTM-like origin: x0 + k r is rounded to ~1e-9 m, 1e-8 cells at 0.1 m, beyond the kernel's snap.
    cost = np.array([[1.0, 1.0, 1.0, 1.0], [5.0, 5.0, 5.0, 5.0]])
    grid = GridMap(cost, resolution=0.1, origin=(512_345.67, 5_712_345.89))
    y = grid.origin[1] + 1 * 0.1  # the line between the two rows
    xs = grid.origin[0] + np.array([0.0, 0.3])
    assert path_cost(grid, [[xs[0], y], [xs[1], y]]) == pytest.approx(0.3, rel=1e-6)
    assert line_of_sight(grid, (xs[0], y), (xs[1], y))
