"""GridMap: validation and the single world <-> cell conversion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terrapath.errors import InvalidMap, OutOfBounds
from terrapath.maps.grid import GridMap


def test_geometry_and_read_only():
    g = GridMap(np.full((20, 30), 2.0), resolution=0.5, origin=(100.0, -50.0))
    assert g.shape == (20, 30) and (g.nx, g.ny) == (30, 20)
    assert g.size_m == (15.0, 10.0)
    assert g.extent == (100.0, 115.0, -50.0, -40.0)
    assert g.min_cost == 2.0 and g.is_uniform
    with pytest.raises(ValueError):
        g.cost[0, 0] = 5.0


def test_input_array_is_copied():
    a = np.ones((3, 3))
    g = GridMap(a)
    a[0, 0] = np.inf
    assert not g.lethal.any()


@pytest.mark.parametrize(
    ("cost", "needle"),
    [
        (np.ones(5), "2-D"),
        (np.ones((0, 4)), "empty"),
        ([[1.0, 2.0], [np.nan, 1.0]], "cost[1, 0]"),
        ([[1.0, 2.0], [1.0, -3.0]], "cost[1, 1]"),
        ([[1.0, 0.0], [1.0, 1.0]], "ix=1, iy=0"),
        ([[1.0, -np.inf]], "-inf"),
        ([["a", "b"]], "cost"),
    ],
)
def test_invalid_costs_name_the_cell(cost, needle):
    with pytest.raises(InvalidMap, match=None) as err:
        GridMap(cost)
    assert needle in str(err.value)


@pytest.mark.parametrize("res", [0.0, -1.0, math.nan, math.inf, "x"])
def test_invalid_resolution(res):
    with pytest.raises(InvalidMap, match="resolution"):
        GridMap(np.ones((2, 2)), resolution=res)


def test_invalid_origin():
    with pytest.raises(InvalidMap, match="origin"):
        GridMap(np.ones((2, 2)), origin=(0.0, math.nan))
    with pytest.raises(InvalidMap, match="origin"):
        GridMap(np.ones((2, 2)), origin=(1.0,))


def test_lethal_and_min_cost():
    c = np.array([[np.inf, 3.0], [0.5, np.inf]])
    g = GridMap(c)
    assert g.lethal.tolist() == [[True, False], [False, True]]
    assert g.min_cost == 0.5 and not g.is_uniform
    assert GridMap(np.full((2, 2), np.inf)).min_cost == math.inf


def test_world_to_cell_half_open_and_border():
    g = GridMap(np.ones((10, 10)), resolution=1.0)
    assert g.world_to_cell(0.0, 0.0) == (0, 0)
    assert g.world_to_cell(0.999, 1.0) == (0, 1)
    assert g.world_to_cell(10.0, 10.0) == (9, 9)  # the north-east border belongs to the last cell
    for bad in [(-0.001, 5), (5, 10.001), (math.nan, 1)]:
        with pytest.raises(OutOfBounds, match="goal"):
            g.world_to_cell(*bad, what="goal")


def test_row_zero_is_south():
    c = np.ones((4, 3))
    c[0, 2] = 7.0  # south-east cell
    g = GridMap(c, resolution=2.0, origin=(10.0, 20.0))
    assert g.cost_at(15.5, 20.5) == 7.0
    assert g.cell_center(2, 0) == (15.0, 21.0)


finite = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(
    ox=finite,
    oy=finite,
    r=st.floats(0.01, 50.0),
    ix=st.integers(0, 49),
    iy=st.integers(0, 29),
    fx=st.floats(0.0, 0.999),
    fy=st.floats(0.0, 0.999),
)
def test_conversions_round_trip(ox, oy, r, ix, iy, fx, fy):
    g = GridMap(np.ones((30, 50)), resolution=r, origin=(ox, oy))
    # a point inside cell (ix, iy) maps back to that cell
    x, y = g.grid_to_world((ix + fx, iy + fy))
    cx, cy = g.world_to_cell(x, y)
    assert abs(cx - ix) <= 1 and abs(cy - iy) <= 1  # float rounding only at the cell border
    # centres map exactly to their cell
    assert g.world_to_cell(*g.cell_center(ix, iy)) == (ix, iy)
    # world_to_grid and grid_to_world are inverse
    p = np.array([[x, y]])
    np.testing.assert_allclose(
        g.grid_to_world(g.world_to_grid(p)), p, rtol=1e-12, atol=1e-9 * max(1.0, r)
    )
    np.testing.assert_allclose(g.cells_to_world([ix], [iy])[0], g.cell_center(ix, iy))


def test_with_cost_keeps_geometry():
    g = GridMap(np.ones((3, 4)), resolution=0.25, origin=(1.0, 2.0), crs="EPSG:32630")
    h = g.with_cost(np.full((3, 4), 2.0))
    assert (h.resolution, h.origin, h.crs) == (0.25, (1.0, 2.0), "EPSG:32630")
    assert h != g and g == GridMap(np.ones((3, 4)), resolution=0.25, origin=(1.0, 2.0))


def test_inflate_is_kept_per_radius_and_not_pickled():
    """A map returns the same inflated map for the same radius (so per-map search caches hit
    when a scenario is planned again), keeps two radii, and pickles without them."""
    import pickle

    cost = np.ones((12, 12))
    cost[6, 6] = np.inf
    grid = GridMap(cost, resolution=0.5)
    a = grid.inflate(1.0)
    assert grid.inflate(1.0) is a
    assert a.lethal.sum() > 1 and grid.lethal.sum() == 1  # the source map is untouched
    b, c = grid.inflate(0.5), grid.inflate(1.5)
    assert grid.inflate(1.5) is c and grid.inflate(0.5) is b
    assert grid.inflate(1.0) is not a and grid.inflate(1.0) == a  # evicted, rebuilt equal
    back = pickle.loads(pickle.dumps(grid))
    assert back == grid and back.inflate(1.0) == a


def test_plan_scenario_reuses_the_inflated_map():
    from terrapath.scenarios import load_scenario
    from terrapath.search.planner import plan_scenario

    scn = load_scenario("seed-field")
    first = plan_scenario(scn, "steering-lattice")
    assert scn.grid.inflate_for(scn.vehicle) is scn.grid.inflate_for(scn.vehicle)
    again = plan_scenario(scn, "steering-lattice")
    assert again.cost == first.cost and np.array_equal(again.path.xy, first.path.xy)
