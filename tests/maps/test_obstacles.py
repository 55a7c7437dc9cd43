"""Obstacle rasterisation (conservative, exact cell sets) and the decaying cost field."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from terrapath.errors import InvalidParameter
from terrapath.maps.grid import GridMap
from terrapath.maps.obstacles import (
    REPORT_FIELD_EXTENTS,
    EllipseObstacle,
    FieldOptions,
    LineObstacle,
    PointObstacle,
    PolygonObstacle,
    RectangleObstacle,
    apply_obstacles,
    obstacle_field,
    obstacle_layers,
    rasterize_all,
)


def cells(mask: np.ndarray) -> set[tuple[int, int]]:
    """Lethal cells as (ix, iy)."""
    iy, ix = np.nonzero(mask)
    return {(int(x), int(y)) for x, y in zip(ix, iy, strict=True)}


def unit_grid(n: int = 20) -> GridMap:
    return GridMap(np.ones((n, n)))


# ---------------------------------------------------------------------- hand-checked cell sets
def test_circle_radius_2_at_a_cell_centre_covers_5x5_minus_corners():
    mask = EllipseObstacle((5.5, 5.5), 2.0).rasterize(unit_grid(12))
    block = {(x, y) for x in range(3, 8) for y in range(3, 8)}
    corners = {(3, 3), (3, 7), (7, 3), (7, 7)}  # nearest point at sqrt(1.5^2 + 1.5^2) > 2
    assert cells(mask) == block - corners
    assert mask.sum() == 21


def test_circle_at_a_corner_does_not_mark_cells_it_only_touches():
    # Disc centred on the grid corner (5, 5): it is tangent to x = 3, x = 7, y = 3, y = 7 at one
    # point each; those cells are only touched, never entered.
    mask = EllipseObstacle((5.0, 5.0), 2.0).rasterize(unit_grid(12))
    assert cells(mask) == {(x, y) for x in range(3, 7) for y in range(3, 7)}


def test_rectangle_half_height_is_size_and_half_width_size_times_ratio():
    # x in [7, 13], y in [8, 12]: edges on grid lines, so exactly columns 7..12 and rows 8..11.
    mask = RectangleObstacle((10.0, 10.0), size=2.0, ratio=1.5).rasterize(unit_grid())
    assert cells(mask) == {(x, y) for x in range(7, 13) for y in range(8, 12)}


def test_rectangle_off_grid_lines_marks_every_cell_it_enters():
    mask = RectangleObstacle((10.2, 10.0), size=1.2, ratio=1.0).rasterize(unit_grid())
    # x in [9.0, 11.4], y in [8.8, 11.2]
    assert cells(mask) == {(x, y) for x in range(9, 12) for y in range(8, 12)}


def test_ellipse_semi_axes_are_radius_times_ratio_in_x_and_radius_in_y():
    mask = EllipseObstacle((10.5, 10.5), radius=2.0, ratio=2.0).rasterize(unit_grid())
    xs = sorted({x for x, _ in cells(mask)})
    ys = sorted({y for _, y in cells(mask)})
    assert xs == list(range(6, 15))  # x in [6.5, 14.5]
    assert ys == list(range(8, 13))  # y in [8.5, 12.5]


def test_lines_mark_the_cells_that_own_their_points():
    grid = unit_grid()
    h = LineObstacle((10.0, 5.0), half_length=3.0, orientation="horizontal").rasterize(grid)
    assert cells(h) == {(x, 5) for x in range(7, 14)}  # x in [7, 13], y = 5 owned by row 5
    v = LineObstacle((4.5, 10.5), half_length=2.0, orientation="vertical").rasterize(grid)
    assert cells(v) == {(4, y) for y in range(8, 13)}


def test_point_is_one_cell_even_on_a_corner():
    grid = unit_grid()
    assert cells(PointObstacle((3.7, 8.2)).rasterize(grid)) == {(3, 8)}
    assert cells(PointObstacle((3.0, 8.0)).rasterize(grid)) == {(3, 8)}


def test_polygon_square_matches_rectangle_and_triangle_is_conservative():
    grid = unit_grid()
    square = PolygonObstacle([(7, 8), (13, 8), (13, 12), (7, 12)]).rasterize(grid)
    rect = RectangleObstacle((10.0, 10.0), size=2.0, ratio=1.5).rasterize(grid)
    assert np.array_equal(square, rect)
    tri = PolygonObstacle([(2.0, 2.0), (9.0, 2.0), (2.0, 9.0)]).rasterize(grid)
    # Right triangle x + y <= 11 with legs on grid lines: the open cell (x, y) is entered iff
    # its south-west corner lies strictly below the hypotenuse, x + y < 11.
    assert cells(tri) == {(x, y) for x in range(2, 9) for y in range(2, 9) if x + y < 11}


def test_geometry_is_in_metres_independent_of_resolution_and_origin():
    fine = GridMap(np.ones((20, 20)), resolution=0.5, origin=(100.0, 200.0))
    unit = unit_grid(20)
    for ob_fine, ob_unit in [
        (EllipseObstacle((105.25, 205.25), 2.0, 1.5), EllipseObstacle((10.5, 10.5), 4.0, 1.5)),
        (RectangleObstacle((104.0, 205.0), 1.5, 2.0), RectangleObstacle((8.0, 10.0), 3.0, 2.0)),
        (LineObstacle((105.0, 203.0), 2.0), LineObstacle((10.0, 6.0), 4.0)),
    ]:
        assert np.array_equal(ob_fine.rasterize(fine), ob_unit.rasterize(unit))


def test_decimal_edges_do_not_grow_by_rounding():
    # On a 0.1 m grid, x = 2.2 becomes 21.999...97 cells; the rectangle must still start at 22.
    grid = GridMap(np.ones((60, 60)), resolution=0.1)
    mask = RectangleObstacle((3.0, 3.0), size=0.8).rasterize(grid)
    xs = sorted({x for x, _ in cells(mask)})
    assert xs[0] == 22 and xs[-1] == 37


def test_obstacles_partly_or_wholly_off_the_map_are_clipped():
    grid = unit_grid(10)
    mask = EllipseObstacle((0.0, 5.0), 2.0).rasterize(grid)
    assert mask.shape == (10, 10)
    assert cells(mask) == {(x, y) for x in range(0, 2) for y in range(3, 7)}
    assert not RectangleObstacle((50.0, 50.0), 2.0).rasterize(grid).any()


# ---------------------------------------------------------------------- conservativeness
coord = st.floats(2.0, 18.0, allow_nan=False)
length = st.floats(0.05, 5.0, allow_nan=False)
ratio = st.floats(0.2, 3.0, allow_nan=False)
unit_pt = st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0))


def _owning_cells_lethal(grid: GridMap, mask: np.ndarray, pts: np.ndarray) -> bool:
    ij = grid.world_to_cells(pts)
    assert ((ij >= 0) & (ij < grid.nx)).all()  # the test maps hold every shape
    return bool(mask[ij[:, 1], ij[:, 0]].all())


def big_grid(res: float = 1.0) -> GridMap:
    """A square map from -20 m to 40 m: holds every generated shape."""
    n = round(60 / res)
    return GridMap(np.ones((n, n)), resolution=res, origin=(-20.0, -20.0))


@settings(max_examples=60, deadline=None)
@given(
    cx=coord,
    cy=coord,
    r=length,
    q=ratio,
    u=st.lists(unit_pt, min_size=1, max_size=20),
    res=st.sampled_from([1.0, 0.5, 0.3]),
)
def test_points_inside_an_ellipse_lie_in_lethal_cells(cx, cy, r, q, u, res):
    grid = big_grid(res)
    ob = EllipseObstacle((cx, cy), r, q)
    a, b = ob.semi_axes_m
    p = np.array(u) * 0.999
    keep = (p**2).sum(axis=1) < 0.999**2
    pts = np.stack([cx + a * p[keep, 0], cy + b * p[keep, 1]], axis=-1)
    assert _owning_cells_lethal(grid, ob.rasterize(grid), pts)


@settings(max_examples=60, deadline=None)
@given(cx=coord, cy=coord, s=length, q=ratio, u=st.lists(unit_pt, min_size=1, max_size=20))
def test_points_inside_a_rectangle_lie_in_lethal_cells(cx, cy, s, q, u):
    grid = big_grid()
    ob = RectangleObstacle((cx, cy), s, q)
    hx, hy = ob.half_extents_m
    p = np.array(u) * 0.999
    pts = np.stack([cx + hx * p[:, 0], cy + hy * p[:, 1]], axis=-1)
    assert _owning_cells_lethal(grid, ob.rasterize(grid), pts)


@settings(max_examples=60, deadline=None)
@given(
    cx=coord,
    cy=coord,
    h=length,
    vertical=st.booleans(),
    t=st.lists(st.floats(-1.0, 1.0), min_size=1, max_size=20),
)
def test_every_point_of_a_line_lies_in_a_lethal_cell(cx, cy, h, vertical, t):
    grid = big_grid()
    ob = LineObstacle((cx, cy), h, "vertical" if vertical else "horizontal")
    (x0, y0), (x1, y1) = ob.endpoints_m
    tt = (np.array(t) + 1.0) / 2.0
    pts = np.stack([x0 + tt * (x1 - x0), y0 + tt * (y1 - y0)], axis=-1)
    pts = np.vstack([pts, [[x0, y0], [x1, y1]]])
    assert _owning_cells_lethal(grid, ob.rasterize(grid), pts)


triangle = st.lists(st.tuples(coord, coord), min_size=3, max_size=6)


@settings(max_examples=50, deadline=None)
@given(pts=triangle)
# A sliver of 2e-10 m^2 in cell (17, 12): it meets the interior, and the rasterizer marks it.
@example(
    pts=[
        (2.0, 2.0),
        (14.643446484850248, 7.205746950316201),
        (17.78451027365416, 14.928897053301167),
    ]
)
def test_polygon_cells_are_exactly_those_whose_interior_it_meets(pts):
    shapely = pytest.importorskip("shapely")
    from shapely.geometry import Polygon, box

    poly = Polygon(pts)
    if not poly.is_valid or poly.area < 1e-3:
        return
    grid = GridMap(np.ones((20, 20)))
    mask = PolygonObstacle(pts).rasterize(grid)
    # Oracle: a simple polygon meets a cell's open interior iff their intersection has area.
    tree = shapely.STRtree([box(x, y, x + 1, y + 1) for y in range(20) for x in range(20)])
    # Intersection areas are exact only to rounding: a cell met by more than 1e-9 m^2 must be
    # marked, a cell met by none (below 1e-12: touching) must not; in between (a sliver at a
    # vertex) either answer is right to the precision of the oracle.
    area = np.zeros(400)
    for i in tree.query(poly):
        area[i] = poly.intersection(tree.geometries[i]).area
    got = mask.ravel()
    assert got[area > 1e-9].all()
    assert not got[area < 1e-12].any()


# ---------------------------------------------------------------------- validation
def test_bad_parameters_name_the_field_and_value():
    with pytest.raises(InvalidParameter, match=r"ellipse\.radius: must be > 0, got -2"):
        EllipseObstacle((1.0, 1.0), -2)
    with pytest.raises(InvalidParameter, match=r"rectangle\.ratio"):
        RectangleObstacle((1.0, 1.0), 1.0, 0.0)
    with pytest.raises(InvalidParameter, match=r"line\.orientation"):
        LineObstacle((1.0, 1.0), 1.0, "diagonal")
    with pytest.raises(InvalidParameter, match=r"point\.center"):
        PointObstacle((1.0, math.nan))
    with pytest.raises(InvalidParameter, match="at least 3"):
        PolygonObstacle([(0, 0), (1, 1)])
    with pytest.raises(InvalidParameter, match="non-zero area"):
        PolygonObstacle([(0, 0), (1, 1), (2, 2)])
    with pytest.raises(InvalidParameter, match=r"obstacles\[0\]"):
        rasterize_all(unit_grid(), ["circle"])


# ---------------------------------------------------------------------- the cost field
def test_field_sizes_follow_the_report_per_shape():
    assert REPORT_FIELD_EXTENTS["rectangle"] == 0.4
    size = (100.0, 100.0)
    assert RectangleObstacle((0, 0), 4, 2).field_reach_m(size) == pytest.approx(0.4 * 8)
    assert EllipseObstacle((0, 0), 5, 2).field_reach_m(size) == pytest.approx(0.2 * 10)
    assert LineObstacle((0, 0), 10).field_reach_m(size) == pytest.approx(1.0)
    assert PointObstacle((0, 0)).field_reach_m(size) == pytest.approx(2.0)
    assert EllipseObstacle((0, 0), 5).field_reach_m(size, extent=0.5) == pytest.approx(2.5)
    assert EllipseObstacle((0, 0), 5).field_reach_m(size, extent={"ellipse": 1.0}) == pytest.approx(
        5.0
    )
    assert LineObstacle((0, 0), 10).field_reach_m(size, extent={"ellipse": 1.0}) == pytest.approx(
        1.0
    )


def test_linear_field_is_max_at_the_edge_and_zero_at_the_reach():
    grid = GridMap(np.ones((21, 41)))
    line = LineObstacle((20.5, 10.5), half_length=30.0)  # row 10, reach 3 m
    f = obstacle_field(grid, line, FieldOptions(max_cost=25.0))
    column = f[:, 20]
    # Gaps 0, 1, 2, 3 m north of the wall: 25 (1 - gap / 3).
    assert column[11:15] == pytest.approx([25.0, 25.0 * 2 / 3, 25.0 / 3, 0.0])
    assert column[9:5:-1] == pytest.approx([25.0, 25.0 * 2 / 3, 25.0 / 3, 0.0])
    assert (column[15:] == 0).all() and (column[:6] == 0).all()


def test_point_field_reproduces_the_report_discrete_field():
    # The report: a point's field spans ceil(2% of 100) = 2 nodes: 25 then 12.5.
    grid = GridMap(np.ones((100, 100)))
    f = obstacle_field(grid, PointObstacle((50.5, 50.5)))
    assert f[50, 51:54] == pytest.approx([25.0, 12.5, 0.0])
    assert f[50, 47:50] == pytest.approx([0.0, 12.5, 25.0])


def test_field_diagonal_gap_uses_euclidean_distance():
    grid = unit_grid(20)
    f = obstacle_field(grid, PointObstacle((10.5, 10.5)), FieldOptions(extent=0.2))  # 0.2 x 20 m
    gap = math.sqrt(8.0) - 1.0
    assert f[12, 12] == pytest.approx(25.0 * (1.0 - gap / 4.0))


def test_exponential_profile_decays_like_nav2_and_stops_at_reach():
    grid = GridMap(np.ones((21, 41)))
    line = LineObstacle((20.5, 10.5), half_length=30.0)
    opts = FieldOptions(max_cost=20.0, profile="exponential", decay_per_m=0.5)
    f = obstacle_field(grid, line, opts)
    assert f[11:15, 20] == pytest.approx([20.0, 20.0 * math.exp(-0.5), 20.0 * math.exp(-1.0), 0.0])


def test_overlapping_fields_add_and_lethal_cells_are_infinite():
    grid = GridMap(np.full((30, 30), 2.0))
    obs = [EllipseObstacle((10.5, 15.5), 3.0), RectangleObstacle((17.5, 15.5), 2.0)]
    opts = FieldOptions(extent=1.0)
    lethal, extra = obstacle_layers(grid, obs, opts)
    total = obstacle_field(grid, obs[0], opts) + obstacle_field(grid, obs[1], opts)
    total[lethal] = 0.0
    assert np.allclose(extra, total)
    # Cell (14, 15) touches both (circle up to x = 13.5, rectangle from x = 15.5): 25 + 25.
    assert extra[15, 14] == pytest.approx(50.0)
    out = apply_obstacles(grid, obs, opts)
    assert np.isinf(out.cost[lethal]).all()
    assert np.allclose(out.cost[~lethal], 2.0 + extra[~lethal])
    assert np.array_equal(out.lethal, lethal)
    assert (grid.cost == 2.0).all()  # the input map is untouched


def test_field_of_an_obstacle_off_the_map_still_reaches_it():
    big = GridMap(np.ones((20, 40)), origin=(-20.0, 0.0))
    small = GridMap(np.ones((20, 20)))
    ob = EllipseObstacle((-3.0, 10.0), 2.5, 2.0)  # x in [-8, 2]; reach 1 m
    assert np.allclose(obstacle_field(small, ob), obstacle_field(big, ob)[:, 20:])
    assert obstacle_field(small, ob)[10, 2] == pytest.approx(25.0)


def test_zero_max_cost_or_extent_disables_the_field():
    grid = unit_grid()
    ob = EllipseObstacle((10.0, 10.0), 3.0)
    assert not obstacle_field(grid, ob, FieldOptions(max_cost=0.0)).any()
    assert not obstacle_field(grid, ob, FieldOptions(extent=0.0)).any()


def test_field_options_are_validated():
    with pytest.raises(InvalidParameter, match=r"field\.max_cost"):
        FieldOptions(max_cost=-1.0)
    with pytest.raises(InvalidParameter, match=r"field\.profile"):
        FieldOptions(profile="cubic")
    with pytest.raises(InvalidParameter, match=r"field\.extent: unknown shape 'hexagon'"):
        FieldOptions(extent={"hexagon": 0.1})
    with pytest.raises(InvalidParameter, match=r"field\.decay_per_m"):
        FieldOptions(decay_per_m=0.0)
    assert FieldOptions(extent={"circle": 0.3}).extent == {"ellipse": 0.3}
