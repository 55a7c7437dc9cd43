"""Field D* (Ferguson and Stentz 2006): the closed form, the search, the path and its guarantees."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from scipy import ndimage

from terrapath._core import field_dstar as K
from terrapath._core.protocol import ST_REOPENED, new_state
from terrapath._core.segment import polyline_blocked
from terrapath.errors import GoalBlocked, InvalidParameter, OutOfBounds, StartBlocked
from terrapath.maps.grid import GridMap
from terrapath.path.metrics import path_cost
from terrapath.search import field_dstar as F
from terrapath.search.field_dstar import FieldDStarOptions, plan_field_dstar
from terrapath.search.planner import plan
from terrapath.search.result import Status

INF = math.inf
SQRT2 = math.sqrt(2.0)


# ---------------------------------------------------------------------------- brute force
def _golden(fun, lo, hi, iters=90):
    """Vectorised golden-section minimisation of a convex ``fun`` over ``[lo, hi]`` (arrays)."""
    r = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = np.array(lo, dtype=float), np.array(hi, dtype=float)
    c, d = b - r * (b - a), a + r * (b - a)
    fc, fd = fun(c), fun(d)
    for _ in range(iters):
        left = fc < fd
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        c_new = b - r * (b - a)
        d_new = a + r * (b - a)
        c, d = c_new, d_new
        fc, fd = fun(c), fun(d)
    x = 0.5 * (a + b)
    return np.minimum(np.minimum(fun(x), fun(np.asarray(lo, float))), fun(np.asarray(hi, float)))


def _brute_edge(g1, g2, c, b, far_lethal=False):
    """Min over the two-segment paths of one edge: along s-s1 for x at min(c, b), then straight
    across c to (1, y) on s1-s2 with g linear there. Vectorised over the arrays' entries.

    With ``far_lethal`` only y in {0, 1} (the ends) is allowed. Unknown (inf) ends are never
    interpolated; a lethal c is never crossed.
    """
    g1, g2, c, b = (np.asarray(v, dtype=float) for v in (g1, g2, c, b))
    m = np.minimum(c, b)
    # Straight along s-s1 to s1 (x = 1, y = 0): the only move when c is lethal.
    best = np.where(np.isfinite(m) & np.isfinite(g1), m + g1, INF)
    cf = np.where(np.isfinite(c), c, 1.0)  # placeholder where c is lethal (masked below)
    mf = np.where(np.isfinite(m), m, 1.0)
    ok_c = np.isfinite(c)
    # To s2 (y = 1): minimise over x.
    g2f = np.where(np.isfinite(g2), g2, 0.0)
    to_s2 = (
        _golden(
            lambda x: mf * x + cf * np.sqrt((1 - x) ** 2 + 1.0), np.zeros_like(c), np.ones_like(c)
        )
        + g2f
    )
    best = np.where(ok_c & np.isfinite(g2), np.minimum(best, to_s2), best)
    if not far_lethal:
        both = ok_c & np.isfinite(g1) & np.isfinite(g2)
        g1f = np.where(np.isfinite(g1), g1, 0.0)
        k = g2f - g1f

        def inner(x):
            return _golden(
                lambda y: cf * np.sqrt((1 - x) ** 2 + y**2) + g1f + y * k,
                np.zeros_like(c),
                np.ones_like(c),
                60,
            )

        v = _golden(lambda x: mf * x + inner(x), np.zeros_like(c), np.ones_like(c), 60)
        best = np.where(both, np.minimum(best, v), best)
    return best


def _random_edges(rng, n):
    g1 = rng.uniform(0, 5, n)
    g2 = rng.uniform(0, 5, n)
    c = rng.uniform(0.2, 4, n)
    b = rng.uniform(0.2, 4, n)
    # Some unknown ends and lethal cells, and some near-tie regimes of the branches.
    g1[rng.random(n) < 0.1] = INF
    g2[rng.random(n) < 0.1] = INF
    c[rng.random(n) < 0.1] = INF
    b[rng.random(n) < 0.1] = INF
    close = rng.random(n) < 0.2
    g2[close] = g1[close] - rng.uniform(0, 0.3, close.sum())
    return g1, g2, c, b


def _kernel_edges(fn, *arrays):
    return np.array([fn(*(float(a[i]) for a in arrays))[0] for i in range(len(arrays[0]))])


# ---------------------------------------------------------------------------- closed form
def test_node_cost_matches_brute_force_over_all_eight_edges():
    """min over the 8 edges of the closed form == min over the two-segment paths (notes)."""
    rng = np.random.default_rng(3)
    n = 300
    # Node s at the origin; the 8 neighbours' g and the 4 cells' costs.
    gnb = rng.uniform(0, 6, (n, 3, 3))
    gnb[rng.random((n, 3, 3)) < 0.1] = INF
    cells = rng.uniform(0.2, 4, (n, 2, 2))  # [j, i]: 0 = south/west, 1 = north/east
    cells[rng.random((n, 2, 2)) < 0.15] = INF
    closed = np.full(n, INF)
    brute = np.full(n, INF)
    for e in range(8):
        s1x, s1y = (1, 1, 0, 0, -1, -1, 0, 0)[e], (0, 0, 1, 1, 0, 0, -1, -1)[e]
        s2x, s2y = (1, 1, 1, -1, -1, -1, 1, -1)[e], (1, -1, 1, 1, 1, -1, -1, -1)[e]
        # c: the cell with corners s, s1, s2; b: the other cell beside s-s1.
        cx, cy = (min(0, s2x) + 1, min(0, s2y) + 1)
        if s1x != 0:
            bx, by = cx, 1 - cy + 0
        else:
            bx, by = 1 - cx, cy
        g1 = gnb[:, s1y + 1, s1x + 1]
        g2 = gnb[:, s2y + 1, s2x + 1]
        c = cells[:, cy, cx]
        b = cells[:, by, bx]
        closed = np.minimum(closed, _kernel_edges(K.edge_cost, g1, g2, c, b))
        brute = np.minimum(brute, _brute_edge(g1, g2, c, b))
    fin = np.isfinite(brute)
    assert np.array_equal(fin, np.isfinite(closed))
    assert fin.sum() > 0.8 * n
    np.testing.assert_allclose(closed[fin], brute[fin], rtol=1e-12, atol=1e-12)


def test_single_edge_closed_form_never_below_its_paths_and_exact_with_b_not_cheaper():
    """One edge alone is an achievable cost; it is the edge's optimum whenever b >= c."""
    rng = np.random.default_rng(4)
    g1, g2, c, b = _random_edges(rng, 400)
    closed = _kernel_edges(K.edge_cost, g1, g2, c, b)
    brute = _brute_edge(g1, g2, c, b)
    fin = np.isfinite(brute)
    assert np.array_equal(fin, np.isfinite(closed))
    assert np.all(closed[fin] >= brute[fin] - 1e-12)
    sel = fin & (b >= c)
    np.testing.assert_allclose(closed[sel], brute[sel], rtol=1e-12, atol=1e-12)


def test_guarded_edge_uses_only_the_ends_when_beyond_is_lethal():
    rng = np.random.default_rng(5)
    g1, g2, c, b = _random_edges(rng, 300)
    guarded = np.array(
        [
            K.edge_cost_guarded(float(g1[i]), float(g2[i]), float(c[i]), float(b[i]), INF)[0]
            for i in range(300)
        ]
    )
    plain = np.array(
        [
            K.edge_cost_guarded(float(g1[i]), float(g2[i]), float(c[i]), float(b[i]), 1.0)[0]
            for i in range(300)
        ]
    )
    np.testing.assert_array_equal(plain, _kernel_edges(K.edge_cost, g1, g2, c, b))
    brute_ends = _brute_edge(g1, g2, c, b, far_lethal=True)
    fin = np.isfinite(brute_ends)
    assert np.array_equal(fin, np.isfinite(guarded))
    # Ends only: never below the unrestricted optimum, and the ends-only optimum itself.
    assert np.all(guarded[fin] >= _brute_edge(g1, g2, c, b)[fin] - 1e-12)
    np.testing.assert_allclose(guarded[fin], brute_ends[fin], rtol=1e-12, atol=1e-12)


def test_segment_to_edge_is_the_one_dimensional_minimum():
    rng = np.random.default_rng(6)
    n = 300
    c = rng.uniform(0.2, 4, n)
    d = rng.uniform(1e-3, 1.0, n)
    t0 = rng.uniform(-0.5, 1.5, n)
    va = rng.uniform(0, 5, n)
    vb = va + rng.uniform(-5, 5, n)
    got = np.array([K.segment_to_edge(c[i], d[i], t0[i], va[i], vb[i])[0] for i in range(n)])
    want = _golden(
        lambda t: c * np.sqrt(d**2 + (t - t0) ** 2) + va + t * (vb - va), np.zeros(n), np.ones(n)
    )
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    # An unknown end is never interpolated.
    assert K.segment_to_edge(1.0, 0.5, 0.5, INF, 2.0) == (
        pytest.approx(math.hypot(0.5, 0.5) + 2.0),
        1.0,
    )
    assert K.segment_to_edge(1.0, 0.5, 0.5, INF, INF)[0] == INF


# ---------------------------------------------------------------------------- helpers
def _random_map(rng, n=40, m=40, lethal=0.2, smooth=False, uniform=False):
    if uniform:
        cost = np.ones((n, m))
    elif smooth:
        c = ndimage.gaussian_filter(rng.standard_normal((n, m)), 3)
        cost = 1.0 + 4.0 * (c - c.min()) / np.ptp(c)
    else:
        cost = rng.uniform(1.0, 5.0, (n, m))
    cost[rng.random((n, m)) < lethal] = INF
    return cost


def _free_point(rng, grid):
    free = np.argwhere(~grid.lethal)
    iy, ix = free[rng.integers(len(free))]
    u = rng.uniform(0, 1, 2)
    return grid.grid_to_world((ix + u[0], iy + u[1]))


def _samples_in_lethal_interior(grid, xy):
    """Independent check: points along the path strictly inside a lethal cell."""
    g = grid.world_to_grid(xy)
    bad = 0
    for a, b in itertools.pairwise(g):
        t = np.linspace(0.0, 1.0, 64)[:, None]
        p = a + t * (b - a)
        fx, fy = np.floor(p[:, 0]), np.floor(p[:, 1])
        inside = (p[:, 0] - fx > 1e-7) & (p[:, 1] - fy > 1e-7)
        ix = np.clip(fx.astype(int), 0, grid.nx - 1)
        iy = np.clip(fy.astype(int), 0, grid.ny - 1)
        bad += int(np.sum(inside & grid.lethal[iy, ix]))
    return bad


# ---------------------------------------------------------------------------- the planner
def test_uniform_open_map_lengths_close_to_euclidean_and_never_shorter():
    rng = np.random.default_rng(1)
    grid = GridMap(np.ones((60, 60)))
    ratios = []
    for _ in range(60):
        s, t = rng.uniform(0, 60, 2), rng.uniform(0, 60, 2)
        d = float(np.hypot(*(s - t)))
        if d < 10:
            continue
        res = plan_field_dstar(grid, s, t)
        assert res.status is Status.EXACT
        assert res.length >= d * (1 - 1e-12)
        np.testing.assert_allclose(res.path.xy[0], s)
        np.testing.assert_allclose(res.path.xy[-1], t)
        ratios.append(res.length / d)
    assert len(ratios) > 40
    assert max(ratios) <= 1.02
    assert np.mean(ratios) <= 1.01


def test_straight_lines_on_uniform_cost_are_exact():
    grid = GridMap(np.full((20, 30), 2.0), resolution=0.5, origin=(10.0, -4.0))
    res = plan_field_dstar(grid, (10.25, -3.75), (24.0, -3.75))  # along a row of centres
    assert res.cost == pytest.approx(2.0 * 13.75, rel=1e-12)
    res = plan_field_dstar(grid, (11.0, -3.0), (16.0, 2.0))  # a lattice diagonal
    assert res.length == pytest.approx(5 * SQRT2, rel=1e-12)
    assert res.stats["g_start"] == pytest.approx(2.0 * 5 * SQRT2, rel=1e-12)


def test_weighted_terrain_cost_is_the_line_integral_and_paths_avoid_lethal_cells():
    rng = np.random.default_rng(2)
    n_paths = 0
    for trial in range(24):
        cost = _random_map(rng, 30, 36, lethal=rng.uniform(0.05, 0.35), smooth=trial % 2 == 0)
        grid = GridMap(cost, resolution=float(rng.choice([0.5, 1.0, 2.0])), origin=(3.0, -7.0))
        for _ in range(4):
            s, t = _free_point(rng, grid), _free_point(rng, grid)
            res = plan_field_dstar(grid, s, t)
            if res.status is Status.NO_PATH:
                assert res.path is None and res.cost == INF
                continue
            n_paths += 1
            assert res.status is Status.EXACT
            assert res.cost == path_cost(grid, res.path.xy)
            assert math.isfinite(res.cost)
            assert res.cost >= res.length * grid.min_cost * (1 - 1e-12)
            g = grid.world_to_grid(res.path.xy)
            assert not polyline_blocked(
                grid.cost, np.ascontiguousarray(g[:, 0]), np.ascontiguousarray(g[:, 1])
            )
            assert _samples_in_lethal_interior(grid, res.path.xy) == 0
            # The interpolated estimate and the exact integral of the extracted path stay close.
            assert abs(res.cost / res.stats["g_start"] - 1.0) < 0.3
    assert n_paths > 60


def test_pinch_corners_are_never_crossed():
    """A checkerboard of lethal cells leaves only diagonal pinches: no way through."""
    cost = np.ones((9, 9))
    cost[4, :] = INF
    cost[4, 1::2] = 1.0  # free cells in the wall row ...
    cost[3, 0::2] = INF  # ... whose south neighbours alternate, so every gap is a pinch corner
    cost[3, 1::2] = 1.0
    cost[5, 1::2] = INF
    cost[5, 0::2] = 1.0
    grid = GridMap(cost)
    res = plan_field_dstar(grid, (0.5, 0.5), (0.5, 8.5))
    assert res.status is Status.NO_PATH
    # Opening one real gap gives a path, and it uses that gap.
    cost[3:6, 8] = 1.0
    res = plan_field_dstar(GridMap(cost), (0.5, 0.5), (0.5, 8.5))
    assert res.status is Status.EXACT
    assert np.any(res.path.xy[:, 0] >= 8.0)


def test_cheaper_than_optimal_8_connected_astar_on_smooth_terrain():
    rng = np.random.default_rng(8)
    ratios = []
    for _ in range(8):
        n = 64
        c = ndimage.gaussian_filter(rng.standard_normal((n, n)), 4)
        cost = 1.0 + 4.0 * (c - c.min()) / np.ptp(c)
        yy, xx = np.mgrid[0:n, 0:n]
        for _ in range(5):
            cx, cy = rng.uniform(0, n, 2)
            r = rng.uniform(2, 6)
            cost[(xx - cx) ** 2 + (yy - cy) ** 2 <= r * r] = INF
        grid = GridMap(cost)
        free = np.argwhere(~grid.lethal)
        for _ in range(5):
            (ay, ax), (by, bx) = free[rng.integers(len(free))], free[rng.integers(len(free))]
            s, t = grid.cell_center(ax, ay), grid.cell_center(bx, by)
            ra = plan(grid, s, t, method="astar")
            rf = plan(grid, s, t, method="field-dstar")
            assert (ra.path is None) == (rf.path is None)
            if ra.path is None or ra.cost < 5.0:
                continue
            ratios.append(rf.cost / ra.cost)
    assert len(ratios) > 25
    assert np.mean(ratios) <= 0.98
    assert max(ratios) <= 1.0 + 1e-9


def test_monotone_keys_need_no_reexpansion():
    """With hw = min_cost / sqrt(2) re-opening settled nodes changes nothing (module claim)."""
    rng = np.random.default_rng(9)
    for trial in range(10):
        grid = GridMap(_random_map(rng, 25, 25, lethal=0.2, uniform=trial % 3 == 0))
        ws = F._workspace(grid)
        s, t = _free_point(rng, grid), _free_point(rng, grid)
        sx, sy = F.padded_point(grid, s)
        gx, gy = F.padded_point(grid, t)
        hw = grid.min_cost / SQRT2
        out = []
        for reopen in (False, True):
            g = np.full(ws.g.size, INF)
            rhs = np.full(ws.g.size, INF)
            keys, ties, items, pos = (
                np.empty(g.size),
                np.empty(g.size),
                np.empty(g.size, np.int32),
                np.empty(g.size, np.int32),
            )
            size = K.seed_goal(
                ws.cell, ws.usable, ws.WN, gx, gy, sx, sy, hw, rhs, keys, ties, items, pos
            )
            state = new_state(size, -1, 0)  # + re-expansions
            fstate = np.array([K.start_cost(ws.cell, g, ws.WN, sx, sy, gx, gy)])
            K.search(
                ws.cell,
                ws.usable,
                ws.WN,
                sx,
                sy,
                gx,
                gy,
                hw,
                reopen,
                g,
                rhs,
                keys,
                ties,
                items,
                pos,
                state,
                fstate,
                10**9,
            )
            out.append((fstate[0], int(state[ST_REOPENED])))
        assert out[1][1] == 0  # no node ever needed a second expansion
        assert out[0][0] == out[1][0]


def test_heuristic_weight_above_one_is_approximate_and_expands_less():
    rng = np.random.default_rng(10)
    grid = GridMap(_random_map(rng, 60, 60, lethal=0.1, smooth=True))
    s, t = (1.5, 1.5), (58.2, 57.7)
    exact = plan_field_dstar(grid, s, t)
    fast = plan_field_dstar(grid, s, t, FieldDStarOptions(heuristic_weight=3.0))
    assert exact.status is Status.EXACT and fast.status is Status.APPROXIMATE
    assert fast.expansions < exact.expansions
    assert fast.cost == path_cost(grid, fast.path.xy)
    assert fast.stats["heuristic_weight"] == 3.0


def test_start_and_goal_on_corners_edges_and_in_one_cell():
    grid = GridMap(np.array([[1.0, 3.0], [1.0, 1.0]]))
    # Same cell: the straight segment.
    res = plan_field_dstar(grid, (0.2, 0.2), (0.7, 0.9))
    assert res.cost == pytest.approx(math.hypot(0.5, 0.7))
    assert len(res.path.xy) == 2
    # On the shared edge of the dear and the cheap cell the cheaper one counts.
    res = plan_field_dstar(grid, (1.2, 1.0), (1.9, 1.0))
    assert res.cost == pytest.approx(0.7)
    # Start equal to goal.
    res = plan_field_dstar(grid, (1.0, 1.0), (1.0, 1.0))
    assert res.status is Status.EXACT and res.cost == 0.0 and len(res.path.xy) == 1
    # Corner to corner across the map, the goal on its north-east corner.
    res = plan_field_dstar(grid, (0.0, 0.0), (2.0, 2.0))
    np.testing.assert_array_equal(res.path.xy[[0, -1]], [[0.0, 0.0], [2.0, 2.0]])
    assert res.cost == pytest.approx(path_cost(grid, res.path.xy))
    assert res.cost <= 2 * SQRT2 + 1e-12


def test_corner_points_touching_a_free_cell_are_accepted():
    """A lattice point is not blocked when the half-open cell is lethal but a neighbour is free."""
    cost = np.ones((4, 4))
    cost[2:, 2:] = INF  # (2, 2) is the south-west corner of a lethal block
    grid = GridMap(cost)
    res = plan_field_dstar(grid, (2.0, 2.0), (0.5, 3.5))
    assert res.status is Status.EXACT
    with pytest.raises(StartBlocked, match="start"):
        plan_field_dstar(grid, (3.0, 3.0), (0.5, 0.5))
    with pytest.raises(GoalBlocked, match="goal"):
        plan_field_dstar(grid, (0.5, 0.5), (2.5, 3.5))


def test_no_path_and_timeout():
    cost = np.ones((12, 12))
    cost[4:9, 4] = cost[4:9, 8] = cost[4, 4:9] = cost[8, 4:9] = INF  # a closed ring
    grid = GridMap(cost)
    res = plan_field_dstar(grid, (1.5, 1.5), (6.5, 6.5))
    assert res.status is Status.NO_PATH and res.path is None and res.cost == INF
    res = plan_field_dstar(grid, (6.5, 6.5), (1.5, 1.5))
    assert res.status is Status.NO_PATH
    res = plan_field_dstar(
        GridMap(np.ones((50, 50))), (0.5, 0.5), (49.5, 49.5), FieldDStarOptions(max_expansions=10)
    )
    assert res.status is Status.TIMEOUT and res.stats["limit"] == "max_expansions"
    assert res.expansions == 10 and res.path is None
    big = GridMap(np.random.default_rng(0).uniform(1, 3, (300, 300)))
    res = plan_field_dstar(big, (0.5, 0.5), (299.5, 299.5), FieldDStarOptions(max_time_s=1e-6))
    assert res.status is Status.TIMEOUT and res.stats["limit"] == "max_time_s"
    assert 0 < res.expansions < 300 * 300


def test_errors_name_the_field():
    grid = GridMap(np.array([[1.0, INF], [1.0, 1.0]]))
    with pytest.raises(StartBlocked, match="start"):
        plan_field_dstar(grid, (1.5, 0.5), (0.5, 1.5))
    with pytest.raises(GoalBlocked, match="goal"):
        plan_field_dstar(grid, (0.5, 1.5), (1.5, 0.5))
    with pytest.raises(OutOfBounds, match="start"):
        plan_field_dstar(grid, (-0.1, 0.5), (0.5, 1.5))
    with pytest.raises(OutOfBounds, match="goal"):
        plan_field_dstar(grid, (0.5, 0.5), (0.5, 2.01))
    with pytest.raises(InvalidParameter, match="start"):
        plan_field_dstar(grid, (math.nan, 0.5), (0.5, 1.5))
    with pytest.raises(InvalidParameter, match="heuristic_weight"):
        FieldDStarOptions(heuristic_weight=0.5)
    with pytest.raises(InvalidParameter, match="max_expansions"):
        FieldDStarOptions(max_expansions=0)
    with pytest.raises(InvalidParameter, match="max_time_s"):
        FieldDStarOptions(max_time_s=-1.0)
    with pytest.raises(InvalidParameter, match="heuristic_wieght"):
        plan(grid, (0.5, 0.5), (0.5, 1.5), method="field-dstar", heuristic_wieght=2.0)
    res = plan(
        grid, (0.5, 0.5), (0.5, 1.5), method="field-dstar", heuristic_weight=2.0, max_time_s=5.0
    )
    assert res.method == "field-dstar" and res.status is Status.APPROXIMATE


# ---------------------------------------------------------------------------- Moving AI any-angle
ANYANGLE = [  # the three maps whose any-angle solvers agree (SOURCES.md)
    ("AR0500SR", "anyangle/AR0500SR.map", 12),
    ("Milan_1_1024", "street/Milan_1_1024.map", 6),
    ("maze512-2-5", "maze/maze512-2-5.map", 8),
]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "rel", "n"), ANYANGLE, ids=[a[0] for a in ANYANGLE])
def test_anyangle_lengths_against_anya(name, rel, n, movingai_anyangle):
    root = movingai_anyangle.parent
    io = pytest.importorskip("terrapath.maps.io")
    grid = io.load_map(root / rel)
    scen = (root / f"anyangle/tasks/{name}.map.scen").read_text().splitlines()[1:]
    anya = (root / f"anyangle/results/anya_{name}_result.csv").read_text().splitlines()[1:]
    ratios = []
    for i in np.linspace(0, len(scen) - 1, n).astype(int):
        sx, sy, gx, gy = (int(v) for v in scen[i].split("\t")[4:8])
        optimum = float(anya[i].split(";")[10])
        # Scen integers are lattice points with y counting rows from the top: corner (x, H - y).
        res = plan_field_dstar(grid, (sx, grid.ny - sy), (gx, grid.ny - gy))
        assert res.status is Status.EXACT
        assert res.length >= optimum * (1 - 1e-9), (i, res.length, optimum)
        ratios.append(res.length / optimum)
    assert np.mean(ratios) <= 1.02


# ---------------------------------------------------------------------------- pure-Python run
def test_runs_without_jit(run_without_jit):
    script = (
        "import json, numpy as np\n"
        "from terrapath.maps.grid import GridMap\n"
        "from terrapath.search.field_dstar import plan_field_dstar\n"
        "c = np.ones((7, 8)); c[2:5, 3] = np.inf; c[1, 5] = 3.0\n"
        "r = plan_field_dstar(GridMap(c, resolution=0.5), (0.3, 0.4), (3.7, 2.9))\n"
        "print(json.dumps([r.status.value, r.cost, r.stats['g_start'], r.path.xy.tolist()]))\n"
    )
    stdout = run_without_jit(script, timeout_s=120)
    status, cost, g_start, xy = json.loads(stdout.strip().splitlines()[-1])
    c = np.ones((7, 8))
    c[2:5, 3] = np.inf
    c[1, 5] = 3.0
    ref = plan_field_dstar(GridMap(c, resolution=0.5), (0.3, 0.4), (3.7, 2.9))
    assert status == ref.status.value
    assert cost == pytest.approx(ref.cost, rel=1e-12)
    assert g_start == pytest.approx(ref.stats["g_start"], rel=1e-12)
    np.testing.assert_allclose(xy, ref.path.xy, rtol=0, atol=1e-12)
