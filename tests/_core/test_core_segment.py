"""The segment kernels of terrapath._core.segment against hand-checked values and the oracle."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reference import reference_segment_cost, subprocess_env
from terrapath._core.segment import (
    polyline_blocked,
    polyline_cost,
    segment_blocked,
    segment_cells,
    segment_cells_capacity,
    segment_cost,
)

INF = math.inf
SQ2 = math.sqrt(2.0)


def grid(rows_north_first):
    """A cost array written as it looks on a map (north row first); returns cost[iy, ix]."""
    return np.array(rows_north_first, dtype=float)[::-1].copy()


# 3 x 3 map, cost[iy, ix]:      iy=2: 7 8 9
#                               iy=1: 4 X 6      (X = lethal, cell (1, 1))
#                               iy=0: 1 2 3
C3 = grid([[7, 8, 9], [4, INF, 6], [1, 2, 3]])


@pytest.mark.parametrize(
    ("seg", "expected"),
    [
        ((0, 0.5, 3, 0.5), 1 + 2 + 3),  # through the interiors of row 0
        ((0.5, 0, 0.5, 3), 1 + 4 + 7),  # through column 0
        ((0.25, 2.5, 2.75, 2.5), 0.75 * 7 + 8 + 0.75 * 9),  # partial cells
        ((0, 2, 3, 2), 4 + 8 + 6),  # edge between rows 1 and 2: cheaper side, lethal side ignored
        ((3, 2, 0, 2), 4 + 8 + 6),  # reversed
        ((0, 1, 3, 1), 1 + 2 + 3),  # edge between rows 0 and 1
        ((1, 0, 1, 3), 1 + 4 + 7),  # edge between columns 0 and 1
        ((0, 0, 3, 0), 1 + 2 + 3),  # south border: only the inside cell exists
        ((0, 3, 3, 3), 7 + 8 + 9),  # north border
        ((3, 0, 3, 3), 3 + 6 + 9),  # east border
        ((0, 0, 2, 1), math.sqrt(5) / 2 * (1 + 2)),  # general slope, via point (1, 0.5)
        ((0.5, 0.5, 0.5, 0.5), 0.0),  # a point
        ((1, 1, 1, 1), 0.0),  # a point on the lethal cell's corner: closure of free space
    ],
)
def test_hand_costs(seg, expected):
    assert segment_cost(C3, *map(float, seg)) == pytest.approx(expected, rel=1e-12)
    assert reference_segment_cost(C3, *seg) == pytest.approx(expected, rel=1e-12)
    assert not segment_blocked(C3, *map(float, seg))


@pytest.mark.parametrize(
    "seg",
    [
        (0.5, 1.5, 2.5, 1.5),  # through the lethal cell
        (0, 0, 3, 3),  # main diagonal through its interior
        (1.5, 1.5, 1.5, 1.5),  # a point inside it
        (-0.5, 0.5, 1, 0.5),  # starts off the map
        (0.5, 0.5, 0.5, 3.01),  # ends off the map
        (math.nan, 0, 1, 1),
    ],
)
def test_blocked_or_off_map(seg):
    assert segment_cost(C3, *map(float, seg)) == INF
    assert segment_blocked(C3, *map(float, seg))
    assert reference_segment_cost(C3, *seg) == INF


def test_edge_between_two_lethal_cells_is_blocked():
    c = grid([[INF, INF], [1, 1]])
    assert segment_cost(c, 0.0, 1.5, 0.0, 1.5) == INF  # a point on the west border of a lethal cell
    assert (
        segment_cost(c, 1.0, 1.2, 1.0, 1.8) == INF
    )  # inside the edge between the two lethal cells
    assert segment_cost(c, 0.0, 1.0, 2.0, 1.0) == 2.0  # along their southern edge: free side counts
    assert segment_cost(c, 0.0, 2.0, 2.0, 2.0) == INF  # along the north border of lethal cells
    assert segment_cost(c, 0.0, 1.2, 0.0, 1.8) == INF  # along the west border of a lethal cell
    assert segment_cost(c, 0.0, 0.2, 0.0, 0.8) == pytest.approx(0.6)


# Diagonal pinch: cells (0, 1) and (1, 0) lethal, touching at corner (1, 1).
PINCH = grid([[INF, 2], [3, INF]])


def test_diagonal_through_pinch_corner_is_blocked():
    assert segment_cost(PINCH, 0.0, 0.0, 2.0, 2.0) == INF
    assert segment_cost(PINCH, 2.0, 2.0, 0.0, 0.0) == INF
    assert segment_cost(PINCH, 0.5, 0.5, 1.5, 1.5) == INF
    assert reference_segment_cost(PINCH, 0, 0, 2, 2) == INF
    # Any slope through the corner: from (0, 0.5) to (2, 1.5) passes (1, 1).
    assert segment_cost(PINCH, 0.0, 0.5, 2.0, 1.5) == INF


def test_grid_line_through_pinch_corner_is_blocked():
    c = grid([[INF, 2, 2], [3, INF, 2], [3, 3, 3]])  # lethal (0, 2) and (1, 1) touch at (1, 2)
    # Along y = 2 from x = 0 to 2: west half has free south side, east half free north side,
    # but the path squeezes through (1, 2) between the two lethal cells.
    assert segment_cost(c, 0.0, 2.0, 2.0, 2.0) == INF
    assert reference_segment_cost(c, 0, 2, 2, 2) == INF
    assert segment_cost(c, 0.0, 2.0, 1.0, 2.0) == 3.0  # stopping at the corner is fine
    assert segment_cost(c, 1.0, 2.0, 2.0, 2.0) == 2.0


def test_endpoint_on_pinch_corner_is_not_passing_through():
    assert segment_cost(PINCH, 0.0, 0.0, 1.0, 1.0) == pytest.approx(3 * SQ2)
    assert segment_cost(PINCH, 1.0, 1.0, 2.0, 2.0) == pytest.approx(2 * SQ2)
    assert segment_cost(PINCH, 1.0, 1.0, 1.0, 1.0) == 0.0
    assert reference_segment_cost(PINCH, 0, 0, 1, 1) == pytest.approx(3 * SQ2)


def test_polyline_vertex_on_pinch_corner():
    # Squeezing through the pinch as a vertex is blocked ...
    xs, ys = np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 2.0])
    assert polyline_cost(PINCH, xs, ys) == INF
    assert polyline_blocked(PINCH, xs, ys)
    xs, ys = np.array([0.5, 1.0, 1.5]), np.array([0.0, 1.0, 2.0])
    assert polyline_cost(PINCH, xs, ys) == INF
    # ... touching it and coming back on the same side is not.
    xs, ys = np.array([0.0, 1.0, 0.0]), np.array([0.0, 1.0, 0.5])
    expected = 3 * (SQ2 + math.hypot(1.0, 0.5))
    assert polyline_cost(PINCH, xs, ys) == pytest.approx(expected)
    # Along the free edges of the south-west cell, turning at the pinch corner, stays on its side.
    xs, ys = np.array([0.0, 1.0, 1.0]), np.array([1.0, 1.0, 0.0])
    assert polyline_cost(PINCH, xs, ys) == pytest.approx(6.0)
    # ... but on to the other side along the edges it squeezes through.
    xs, ys = np.array([0.0, 1.0, 2.0]), np.array([1.0, 1.0, 1.0])
    assert polyline_cost(PINCH, xs, ys) == INF
    xs, ys = np.array([0.0, 1.0, 1.0]), np.array([1.0, 1.0, 2.0])
    assert polyline_cost(PINCH, xs, ys) == INF


def test_polyline_vertex_on_mirrored_pinch_corner():
    mirrored = grid([[3, INF], [INF, 2]])  # SW (0, 0) and NE (1, 1) lethal
    assert polyline_cost(mirrored, np.array([0.0, 1.0, 2.0]), np.array([2.0, 1.0, 0.0])) == INF
    assert polyline_cost(
        mirrored, np.array([0.0, 1.0, 0.5]), np.array([2.0, 1.0, 2.0])
    ) == pytest.approx(3 * (SQ2 + math.hypot(0.5, 1.0)))
    assert polyline_cost(
        mirrored, np.array([2.0, 1.0, 1.0]), np.array([1.0, 1.0, 0.0])
    ) == pytest.approx(4.0)
    assert polyline_cost(mirrored, np.array([2.0, 1.0, 0.0]), np.array([1.0, 1.0, 1.0])) == INF


def test_corner_with_one_lethal_cell_is_not_blocking():
    c = grid([[1, 1], [1, INF]])  # only (1, 0) lethal
    assert segment_cost(c, 0.0, 2.0, 1.0, 1.0) == pytest.approx(SQ2)
    assert segment_cost(c, 0.0, 2.0, 2.0, 0.0) == INF  # continues into the lethal cell
    c = grid([[1, INF], [1, 1]])  # only (1, 1) lethal
    assert segment_cost(c, 0.0, 2.0, 2.0, 0.0) == pytest.approx(2 * SQ2)
    assert polyline_cost(c, np.array([0.0, 1.0, 2.0]), np.array([2.0, 1.0, 0.0])) == pytest.approx(
        2 * SQ2
    )


def test_near_integer_coordinates_snap():
    c = grid([[5, 5], [1, 9]])
    y = (0.3 - 0.1) / 0.2  # 0.9999999999999999 in floating point
    assert y != 1.0
    # On the line between rows 0 (costs 1, 9) and 1 (costs 5, 5): min(1, 5) + min(9, 5).
    assert segment_cost(c, 0.0, y, 2.0, y) == pytest.approx(6.0)
    assert segment_cost(c, 0.0, 1.0, 2.0, 1.0) == 6.0


def test_segment_cells_lists_pieces():
    n_cap = segment_cells_capacity(0.0, 0.0, 2.0, 1.0)
    ix = np.zeros(n_cap, np.int64)
    iy = np.zeros(n_cap, np.int64)
    ln = np.zeros(n_cap)
    n = segment_cells(C3, 0.0, 0.0, 2.0, 1.0, ix, iy, ln)
    assert n == 2
    assert list(zip(ix[:n], iy[:n], strict=True)) == [(0, 0), (1, 0)]
    np.testing.assert_allclose(ln[:n], [math.sqrt(5) / 2] * 2)
    # On an edge, the cheaper neighbour is reported.
    n = segment_cells(C3, 0.0, 2.0, 3.0, 2.0, ix, iy, ln)
    assert n == 3
    assert list(zip(ix[:n], iy[:n], strict=True)) == [(0, 1), (1, 2), (2, 1)]
    # Blocked segments are walked to the end; off-map gives -1, too little room -2.
    assert segment_cells(C3, 0.0, 0.0, 3.0, 3.0, ix, iy, ln) == 3
    assert segment_cells(C3, 0.0, 0.0, 4.0, 3.0, ix, iy, ln) == -1
    assert segment_cells(C3, 0.0, 0.5, 3.0, 0.5, ix[:1], iy[:1], ln[:1]) == -2
    assert segment_cells(C3, 0.5, 0.5, 0.5, 0.5, ix, iy, ln) == 0


# ---------------------------------------------------------------------------- properties
COSTS = [0.5, 1.0, 2.0, 3.25, 7.0, INF]


@st.composite
def cost_maps(draw):
    ny = draw(st.integers(1, 6))
    nx = draw(st.integers(1, 6))
    vals = draw(st.lists(st.sampled_from(COSTS), min_size=nx * ny, max_size=nx * ny))
    return np.array(vals, dtype=float).reshape(ny, nx)


@st.composite
def coordinate(draw, n):
    """A rational in [0, n] (small denominators, so grid points and lines are hit exactly)."""
    q = draw(st.sampled_from([1, 1, 2, 3, 4, 5, 7, 8]))
    return draw(st.integers(0, n * q)) / q


@st.composite
def map_and_segment(draw, off_map=False):
    c = draw(cost_maps())
    ny, nx = c.shape
    if off_map and draw(st.booleans()):
        pts = [draw(st.integers(-2, n + 2)) / 2 for n in (nx, ny, nx, ny)]
    else:
        pts = [draw(coordinate(n)) for n in (nx, ny, nx, ny)]
    return c, pts


PROP = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def close(a, b, rel=1e-9):
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


@PROP
@given(map_and_segment(off_map=True))
def test_kernel_matches_reference(case):
    c, (x0, y0, x1, y1) = case
    k = segment_cost(c, x0, y0, x1, y1)
    r = reference_segment_cost(c, x0, y0, x1, y1)
    assert close(k, r), (k, r)
    assert segment_blocked(c, x0, y0, x1, y1) == math.isinf(r)


@PROP
@given(map_and_segment())
def test_cost_bounds_and_reversal(case):
    c, (x0, y0, x1, y1) = case
    k = segment_cost(c, x0, y0, x1, y1)
    assert close(k, segment_cost(c, x1, y1, x0, y0), 1e-12)
    if math.isfinite(k):
        length = math.hypot(x1 - x0, y1 - y0)
        free = c[np.isfinite(c)]
        assert k >= length * free.min() * (1 - 1e-12)
        assert k <= length * free.max() * (1 + 1e-12)


@PROP
@given(map_and_segment(), st.sampled_from([1 / 2, 1 / 3, 1 / 4, 2 / 3, 3 / 5, 5 / 7]))
def test_splitting_a_segment_keeps_its_cost(case, s):
    c, (x0, y0, x1, y1) = case
    mx, my = x0 + s * (x1 - x0), y0 + s * (y1 - y0)
    whole = segment_cost(c, x0, y0, x1, y1)
    # As a polyline the vertex rule makes the split exact even at a pinch corner.
    poly = polyline_cost(c, np.array([x0, mx, x1]), np.array([y0, my, y1]))
    assert close(poly, whole), (poly, whole)
    parts = segment_cost(c, x0, y0, mx, my) + segment_cost(c, mx, my, x1, y1)
    pinch = False
    if mx == round(mx) and my == round(my) and (x0, y0) != (x1, y1):
        kx, ky = round(mx), round(my)

        def lethal(i, j):
            return not (0 <= i < c.shape[1] and 0 <= j < c.shape[0]) or math.isinf(c[j, i])

        pinch = (lethal(kx - 1, ky - 1) and lethal(kx, ky)) or (
            lethal(kx - 1, ky) and lethal(kx, ky - 1)
        )
    if pinch:
        assert whole == INF
    else:
        assert close(parts, whole), (parts, whole)


@PROP
@given(map_and_segment())
def test_cells_add_up(case):
    c, (x0, y0, x1, y1) = case
    cap = segment_cells_capacity(x0, y0, x1, y1)
    ix, iy, ln = np.zeros(cap, np.int64), np.zeros(cap, np.int64), np.zeros(cap)
    n = segment_cells(c, x0, y0, x1, y1, ix, iy, ln)
    assert 0 <= n <= cap
    assert ln[:n].sum() == pytest.approx(math.hypot(x1 - x0, y1 - y0), rel=1e-12, abs=1e-12)
    k = segment_cost(c, x0, y0, x1, y1)
    if math.isfinite(k):
        assert close(float((c[iy[:n], ix[:n]] * ln[:n]).sum()), k, 1e-12)


def test_kernels_run_without_jit():
    """The same logic in pure Python (NUMBA_DISABLE_JIT=1) agrees with the oracle."""
    script = textwrap.dedent(
        """
        import math
        import numpy as np
        from terrapath._core.segment import segment_cost, segment_blocked, polyline_cost, segment_cells
        from reference import reference_segment_cost
        assert not hasattr(segment_cost, "py_func"), "jit is on"
        rng = np.random.default_rng(3)
        c = rng.choice([1.0, 2.5, 4.0, np.inf], size=(7, 9), p=[0.4, 0.25, 0.2, 0.15])
        for _ in range(400):
            q = rng.choice([1, 2, 3, 4])
            x0, x1 = rng.integers(0, 9 * q + 1, 2) / q
            y0, y1 = rng.integers(0, 7 * q + 1, 2) / q
            k = segment_cost(c, x0, y0, x1, y1)
            r = reference_segment_cost(c, x0, y0, x1, y1)
            assert (math.isinf(k) and math.isinf(r)) or abs(k - r) <= 1e-9 * max(k, r), (k, r)
            assert segment_blocked(c, x0, y0, x1, y1) == math.isinf(r)
        p = np.array([[np.inf, 2.0], [3.0, np.inf]])
        assert polyline_cost(p, np.array([0.0, 1.0, 2.0]), np.array([2.0, 1.0, 0.0])) == math.inf
        out = np.zeros(4, np.int64), np.zeros(4, np.int64), np.zeros(4)
        assert segment_cells(p, 0.0, 0.5, 2.0, 0.5, *out) == 2
        print("ok")
        """
    )
    env = subprocess_env(NUMBA_DISABLE_JIT="1")
    res = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "ok"
