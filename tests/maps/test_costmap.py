"""Inflation, clearance and the exponential inflation layer against brute-force geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terrapath.errors import InvalidParameter
from terrapath.maps.costmap import (
    InflationOptions,
    clearance_m,
    inflate,
    inflation_cost,
    inflation_layer,
)
from terrapath.maps.grid import GridMap
from terrapath.motion.vehicle import Vehicle


def brute_clearance_cells(lethal: np.ndarray) -> np.ndarray:
    """Distance (cells) from every cell centre to the nearest point of every lethal square."""
    ny, nx = lethal.shape
    qy, qx = np.nonzero(lethal)
    if qy.size == 0:
        return np.full(lethal.shape, np.inf)
    py, px = np.mgrid[0:ny, 0:nx] + 0.5
    # Per axis: how far the centre lies outside the square's [q, q + 1] interval.
    dx = np.maximum(
        np.maximum(qx[None, None, :] - px[..., None], px[..., None] - (qx + 1)[None, None, :]), 0.0
    )
    dy = np.maximum(
        np.maximum(qy[None, None, :] - py[..., None], py[..., None] - (qy + 1)[None, None, :]), 0.0
    )
    return np.hypot(dx, dy).min(axis=-1)


masks = st.integers(1, 14).flatmap(
    lambda ny: st.integers(1, 14).flatmap(
        lambda nx: st.lists(st.booleans(), min_size=ny * nx, max_size=ny * nx).map(
            lambda v: np.array(v, dtype=bool).reshape(ny, nx)
        )
    )
)


@settings(max_examples=40, deadline=None)
@given(lethal=masks, resolution=st.sampled_from([1.0, 0.25, 2.0]), radius_cells=st.floats(0.0, 8.0))
def test_inflate_matches_brute_force(
    lethal: np.ndarray, resolution: float, radius_cells: float
) -> None:
    rng = np.random.default_rng(lethal.size)
    cost = np.where(lethal, np.inf, rng.uniform(1.0, 3.0, lethal.shape))
    g = GridMap(cost, resolution=resolution, origin=(3.0, -7.0))
    d = brute_clearance_cells(lethal) * resolution
    np.testing.assert_allclose(clearance_m(g), d, rtol=1e-12, atol=1e-12)
    radius_m = radius_cells * resolution
    out = inflate(g, radius_m)
    # Away from the exact boundary (float ties), a cell is lethal iff its distance <= radius.
    clear = np.abs(d - radius_m) > 1e-9
    expect = d <= radius_m
    np.testing.assert_array_equal(out.lethal[clear], expect[clear])
    np.testing.assert_array_equal(out.cost[~out.lethal], cost[~out.lethal])
    assert out.resolution == g.resolution and out.origin == g.origin


@pytest.mark.parametrize("radius_cells", [0.5, 1.0, 3.0, 12.0, 20.0])
def test_inflate_large_map_paths_agree(radius_cells: float) -> None:
    # Small radii use a footprint dilation, large ones strip-wise distance transforms: both exact.
    rng = np.random.default_rng(3)
    lethal = rng.random((120, 90)) < 0.01
    g = GridMap(np.where(lethal, np.inf, 1.0))
    d = clearance_m(g)
    got = inflate(g, radius_cells).lethal
    np.testing.assert_array_equal(got, d <= radius_cells + 1e-9)


def test_strips_with_halo_are_exact(monkeypatch: pytest.MonkeyPatch) -> None:
    import terrapath.maps.costmap as cm

    rng = np.random.default_rng(4)
    lethal = rng.random((70, 23)) < 0.02
    g = GridMap(np.where(lethal, np.inf, 1.0))
    full = clearance_m(g)
    monkeypatch.setattr(cm, "_STRIP_CELLS", 23 * 5)  # 5-row strips
    capped = clearance_m(g, max_distance_m=6.0)
    np.testing.assert_array_equal(capped, np.where(full <= 6.0, full, np.inf))
    np.testing.assert_array_equal(inflate(g, 17.0).lethal, full <= 17.0)


def test_inflate_hand_checked_and_radius_zero() -> None:
    cost = np.ones((5, 5))
    cost[2, 2] = np.inf
    g = GridMap(cost)
    assert inflate(g, 0.0) == g
    assert inflate(g, 0.49) == g  # edge neighbours are 0.5 m from the square
    plus = inflate(g, 0.5).lethal
    assert plus.sum() == 5 and plus[2, 1] and plus[1, 2] and not plus[1, 1]
    block = inflate(g, math.sqrt(0.5)).lethal
    assert block.sum() == 9 and block[1:4, 1:4].all()
    assert inflate(g, 1.5).lethal.sum() == 13  # adds (+-2, 0), (0, +-2); (2, 1) is 1.58 m away
    assert g.inflate(1.5) == inflate(g, 1.5)
    free = GridMap(np.ones((3, 3)))
    assert inflate(free, 5.0) == free


@pytest.mark.parametrize("bad", [-0.1, math.inf, math.nan, "1", None])
def test_inflate_bad_radius(bad: object) -> None:
    with pytest.raises(InvalidParameter, match="radius_m"):
        inflate(GridMap(np.ones((2, 2))), bad)  # type: ignore[arg-type]


def test_inflate_for_reference_vehicle() -> None:
    car = Vehicle()
    assert car.inscribed_radius_m == pytest.approx(0.37)
    cost = np.ones((9, 9))
    cost[4, 4] = np.inf
    # 1 m cells: the nearest neighbour is 0.5 m > 0.37 m away, so nothing changes.
    assert GridMap(cost).inflate_for(car) == GridMap(cost)
    # 0.25 m cells: (1, 0) is 0.125 m away, (1, 1) 0.177 m, (2, 0) 0.375 m, so a 3 x 3 block.
    fine = GridMap(cost, resolution=0.25).inflate_for(car)
    assert fine.lethal.sum() == 9 and fine.lethal[3:6, 3:6].all()


def test_clearance_values() -> None:
    cost = np.ones((3, 4))
    cost[0, 0] = np.inf
    d = clearance_m(GridMap(cost, resolution=2.0))
    assert d[0, 0] == 0.0 and d[0, 1] == 1.0 and d[1, 1] == pytest.approx(math.sqrt(2.0))
    assert d[2, 3] == pytest.approx(2.0 * math.hypot(2.5, 1.5))
    assert np.isinf(clearance_m(GridMap(np.ones((2, 2))))).all()
    with pytest.raises(InvalidParameter, match="max_distance_m"):
        clearance_m(GridMap(cost), max_distance_m=-1.0)


def test_inflation_layer_exponential_decay() -> None:
    cost = np.full((1, 12), 2.0)
    cost[0, 0] = np.inf
    g = GridMap(cost, resolution=0.5)
    opts = InflationOptions(
        inscribed_radius_m=0.6, cost_scaling_per_m=2.0, max_cost=10.0, inflation_radius_m=3.0
    )
    extra = inflation_cost(g, opts)
    d = 0.5 * (np.arange(12) - 0.5)  # centre-to-square distances, metres
    d[0] = 0.0
    expect = np.where(d <= 0.6, np.inf, np.where(d <= 3.0, 10.0 * np.exp(-2.0 * (d - 0.6)), 0.0))
    np.testing.assert_allclose(extra, expect[None, :])
    layered = inflation_layer(g, opts)
    np.testing.assert_allclose(layered.cost, cost + expect[None, :])
    assert (
        inflation_layer(
            g, inscribed_radius_m=0.6, cost_scaling_per_m=2.0, max_cost=10.0, inflation_radius_m=3.0
        )
        == layered
    )
    # The default reach is where the extra cost falls to 1 % of max_cost.
    o = InflationOptions(inscribed_radius_m=0.2, cost_scaling_per_m=1.5)
    assert o.max_cost * math.exp(-1.5 * (o.reach_m - 0.2)) == pytest.approx(0.01 * o.max_cost)


@pytest.mark.parametrize(
    ("kw", "needle"),
    [
        ({"inscribed_radius_m": -1.0}, "inscribed_radius_m"),
        ({"cost_scaling_per_m": 0.0}, "cost_scaling_per_m"),
        ({"max_cost": math.nan}, "max_cost"),
        ({"inscribed_radius_m": 1.0, "inflation_radius_m": 0.5}, "inflation_radius_m"),
        ({"radius": 1.0}, "unknown option 'radius'"),
    ],
)
def test_inflation_options_validated(kw: dict[str, float], needle: str) -> None:
    with pytest.raises(InvalidParameter, match=needle):
        inflation_layer(GridMap(np.ones((2, 2))), **kw)
