"""Footprint tables (conservative vs the exact oracle), arc primitives and the bicycle step."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from terrapath._core import curves
from terrapath._core import footprint as fpk
from terrapath.errors import InvalidParameter
from terrapath.maps.grid import GridMap
from terrapath.motion.kinematics import bicycle_step
from terrapath.motion.primitives import (
    arc_primitives,
    body_corners,
    body_overlaps_lethal,
    oriented_footprints,
)
from terrapath.motion.vehicle import Vehicle

CAR = Vehicle()  # the report's quad bike: 1.24 x 0.74 m, R = 2.1 m


# ------------------------------------------------------------------------------ bicycle step
@pytest.mark.parametrize("steer", [0.39269908169872414, -0.2, 0.05, -1e-7])
def test_bicycle_full_circle_returns(steer):
    radius = 0.87 / math.tan(abs(steer))
    x, y, yaw = bicycle_step((3.0, -2.0, 0.7), steer, 2 * math.pi * radius, 0.87)
    assert (x, y) == pytest.approx((3.0, -2.0), abs=1e-9 * max(1.0, radius))
    assert abs(curves.wrap_angle(yaw - 0.7)) < 1e-9


def test_bicycle_straight_quarter_and_reverse():
    assert bicycle_step((1.0, 2.0, math.pi / 3), 0.0, 5.0, 0.87) == pytest.approx(
        (1.0 + 2.5, 2.0 + 5.0 * math.sin(math.pi / 3), math.pi / 3)
    )
    r = 0.87 / math.tan(math.radians(22.5))
    x, y, yaw = bicycle_step((0, 0, 0), math.radians(22.5), math.pi * r / 2, 0.87)
    assert (x, y, yaw) == pytest.approx((r, r, math.pi / 2))
    # driving back the same distance undoes the step
    fwd = bicycle_step((0.5, 0.5, -2.0), -0.3, 1.7, 0.87)
    assert bicycle_step(fwd, -0.3, -1.7, 0.87) == pytest.approx((0.5, 0.5, -2.0), abs=1e-12)
    with pytest.raises(InvalidParameter, match="steer_rad"):
        bicycle_step((0, 0, 0), math.pi / 2, 1.0, 0.87)
    with pytest.raises(InvalidParameter, match="wheelbase_m"):
        bicycle_step((0, 0, 0), 0.1, 1.0, 0.0)


# ------------------------------------------------------------------------------ exact oracle
def test_oracle_agrees_with_shapely():
    shapely = pytest.importorskip("shapely.geometry", reason="shapely is not installed")
    rng = np.random.default_rng(5)
    for _ in range(150):
        res = rng.choice([1.0, 0.5, 0.2])
        n = int(6 / res)
        cost = np.ones((n, n))
        cost[rng.random((n, n)) < 0.08] = np.inf
        grid = GridMap(cost, res, origin=(10.0, -3.0))
        pose = (10.0 + rng.uniform(0, 6), -3.0 + rng.uniform(0, 6), rng.uniform(-math.pi, math.pi))
        body = shapely.Polygon(body_corners(CAR, pose))
        x0, y0 = grid.origin
        expected = not shapely.box(x0, y0, x0 + 6, y0 + 6).contains(body)
        for iy, ix in np.argwhere(grid.lethal):
            cell = shapely.box(
                x0 + ix * res, y0 + iy * res, x0 + (ix + 1) * res, y0 + (iy + 1) * res
            )
            expected |= body.intersects(cell)
        assert body_overlaps_lethal(grid, CAR, pose) == expected, pose


# ------------------------------------------------------------------------------ footprints
def _obstacle_map(rng, res, size_m=12.0):
    n = round(size_m / res)
    cost = np.ones((n, n))
    for _ in range(6):
        x0, y0 = rng.integers(0, n, 2)
        w, h = rng.integers(1, max(2, int(1.5 / res)), 2)
        cost[y0 : y0 + h, x0 : x0 + w] = np.inf
    speckle = rng.integers(0, n, (15, 2))  # a few single lethal cells, whatever the resolution
    cost[speckle[:, 1], speckle[:, 0]] = np.inf
    return GridMap(cost, res, origin=tuple(rng.uniform(-5, 5, 2)))


@pytest.mark.parametrize(("res", "n_headings"), [(1.0, 72), (0.5, 72), (0.2, 36), (0.1, 72)])
def test_footprint_conservative_and_tight(res, n_headings):
    rng = np.random.default_rng(int(res * 100) + n_headings)
    fp = oriented_footprints(CAR, res, n_headings)
    hits = false_pos = free = 0
    for _ in range(8):
        grid = _obstacle_map(rng, res)
        x0, y0 = grid.origin
        for _ in range(150):
            # some poses near the map border too: off-map body parts collide
            pose = (x0 + rng.uniform(0.3, 11.7), y0 + rng.uniform(0.3, 11.7), rng.uniform(-4, 4))
            exact = body_overlaps_lethal(grid, CAR, pose)
            table = fp.collides(grid, pose)
            assert table or not exact, f"missed collision at {pose}"
            hits += exact
            free += not exact
            false_pos += table and not exact
    assert hits > 50 and free > 300
    # not too loose: the slack is at most one sub-cell and the heading-bin margin
    print(f"res {res}: false-positive rate {false_pos / free:.3f} ({false_pos}/{free} free poses)")
    assert false_pos / free < 0.15, false_pos / free


@pytest.mark.parametrize("res", [1.0, 0.25, 0.1])
def test_footprint_table_cells_lie_near_the_body(res):
    """Tightness: every listed cell is within the table's slack of the body at the actual pose.

    The slack is the sub-cell diagonal plus the heading bin's sweep (r_c x bin width) plus the
    sampling margin rho: nothing farther away is ever reported as a collision.
    """
    shapely = pytest.importorskip("shapely", reason="shapely is not installed")
    fp = oriented_footprints(CAR, res, 72)
    grid = GridMap(np.ones((10, 10)), res)
    rc = CAR.circumscribed_radius_m / res
    slack = math.sqrt(2) / fp.n_sub + rc * 2 * math.pi / 72 + fp.margin_cells + 1e-9
    rng = np.random.default_rng(3)
    for _ in range(40):
        gx, gy, yaw = rng.uniform(4, 5), rng.uniform(4, 5), rng.uniform(-math.pi, math.pi)
        ix, iy = math.floor(gx), math.floor(gy)
        sx, sy = int((gx - ix) * fp.n_sub), int((gy - iy) * fp.n_sub)
        dx, dy = fp.offsets(fpk.heading_bin(yaw, 72), sx, sy)
        body = shapely.Polygon(
            grid.world_to_grid(body_corners(CAR, (*grid.grid_to_world((gx, gy)), yaw)))
        )
        cells = shapely.box(ix + dx, iy + dy, ix + dx + 1, iy + dy + 1)
        assert shapely.distance(body, cells).max() <= slack


def test_footprint_contains_exact_cells_at_bin_edges():
    """Poses at the extremes of a sub-cell square and a heading bin: every touched cell is listed."""
    res = 0.5
    fp = oriented_footprints(CAR, res, 72)
    grid0 = GridMap(np.ones((20, 20)), res)
    rng = np.random.default_rng(9)
    half_bin = math.pi / 72
    for _ in range(300):
        k = int(rng.integers(72))
        yaw = k * 2 * half_bin + rng.choice([-1, 1]) * half_bin * (1 - 1e-9)
        gx = 10 + rng.choice([1e-9, 1 / fp.n_sub - 1e-9, rng.random() / fp.n_sub])
        gy = 10 + rng.choice([1e-9, 1 / fp.n_sub - 1e-9, rng.random() / fp.n_sub])
        pose = (*grid0.grid_to_world((gx, gy)), yaw)
        dx, dy = fp.offsets(fpk.heading_bin(yaw, 72), 0, 0)
        listed = set(zip((10 + dx).tolist(), (10 + dy).tolist(), strict=True))
        for ix in range(5, 16):
            for iy in range(5, 16):
                cost = np.ones((20, 20))
                cost[iy, ix] = np.inf
                if body_overlaps_lethal(grid0.with_cost(cost), CAR, pose):
                    assert (ix, iy) in listed, (pose, ix, iy)


def test_footprint_table_layout_and_batch_kernel():
    fp = oriented_footprints(CAR, 1.0, 72)
    assert fp.start.shape == (72 * fp.n_sub**2 + 1,)
    assert fp.start[-1] == len(fp.dx) == len(fp.dy)
    assert 4 <= fp.cells_per_pose() <= 8  # the exact body touches 2-6 one-metre cells
    cost = np.ones((30, 30))
    cost[15, 20] = np.inf
    grid = GridMap(cost)
    poses = np.array([[5.5, 15.5, 0.0], [12.5, 15.5, 0.0], [19.2, 15.5, 0.0], [25.0, 15.5, 0.0]])
    cell_poses = np.column_stack([grid.world_to_grid(poses[:, :2]), poses[:, 2]])
    idx = fpk.first_colliding_pose(grid.lethal, cell_poses, 72, fp.n_sub, fp.start, fp.dx, fp.dy)
    assert idx == 2
    assert (
        fpk.first_colliding_pose(grid.lethal, cell_poses[:2], 72, fp.n_sub, fp.start, fp.dx, fp.dy)
        == -1
    )
    assert body_overlaps_lethal(grid, CAR, poses[2]) and not body_overlaps_lethal(
        grid, CAR, poses[1]
    )
    with pytest.raises(InvalidParameter, match="resolution"):
        fp.collides(GridMap(cost, 0.5), (5, 5, 0))
    with pytest.raises(InvalidParameter, match="n_headings"):
        oriented_footprints(CAR, 1.0, 2)
    with pytest.raises(InvalidParameter, match="resolution_m"):
        oriented_footprints(CAR, 0.0)


# ------------------------------------------------------------------------------ arc primitives
@pytest.mark.parametrize(
    ("res", "n_steer", "reverse"), [(1.0, 3, False), (0.5, 5, True), (0.1, 7, True)]
)
def test_arc_primitives(res, n_steer, reverse):
    prims = arc_primitives(CAR, res, 72, n_steer, reverse=reverse, sample_step_cells=0.5)
    n_p = n_steer * (2 if reverse else 1)
    assert prims.n_primitives == n_p and prims.dx.shape == (72, n_p)
    bin_rad = 2 * math.pi / 72
    R = CAR.min_turn_radius / res
    L = CAR.wheelbase_m / res
    assert np.allclose(prims.dyaw, prims.dbin * bin_rad)
    assert np.all(np.abs(prims.steer_rad) <= CAR.max_steer_rad + 1e-12)
    assert np.isclose(np.abs(prims.steer_rad).max(), CAR.max_steer_rad)
    assert len(np.unique(prims.steer_rad)) == n_steer
    assert set(prims.direction.tolist()) == ({1, -1} if reverse else {1})
    for k in range(0, 72, 7):
        th = k * bin_rad
        for p in range(n_p):
            # the end pose is the bicycle arc, and lands on a bin centre
            x, y, yaw = bicycle_step(
                (0, 0, th), prims.steer_rad[p], prims.direction[p] * prims.length_cells[p], L
            )
            assert (prims.dx[k, p], prims.dy[k, p]) == pytest.approx((x, y), abs=1e-12)
            assert abs(curves.wrap_angle(yaw - (k + prims.dbin[p]) * bin_rad)) < 1e-9
            # the sharpest arcs leave the cell's neighbourhood; no arc is sharper than 1/R
            assert math.hypot(x, y) >= math.sqrt(2) - 1e-9
            s = prims.samples[k, p]
            pts = np.vstack([[0, 0], s[:, :2]])
            assert np.all(np.hypot(*np.diff(pts, axis=0).T) <= 0.5 + 1e-12)
            turn = abs(prims.dyaw[p]) / prims.length_cells[p]
            assert turn <= 1 / R + 1e-12


def test_arc_primitive_bad_input():
    with pytest.raises(InvalidParameter, match="n_steer"):
        arc_primitives(CAR, 1.0, n_steer=4)
    with pytest.raises(InvalidParameter, match="n_steer"):
        arc_primitives(CAR, 1.0, n_steer=1)
    with pytest.raises(InvalidParameter, match="chord_cells"):
        arc_primitives(CAR, 1.0, chord_cells=1.0)
    with pytest.raises(InvalidParameter, match="chord_cells"):
        arc_primitives(CAR, 1.0, chord_cells=10.0)  # longer than the 4.2 m turning circle


_NOJIT_SCRIPT = """
import numpy as np
from terrapath._core import footprint as F
mask, M = F.build_footprint_mask(-0.185, 1.055, 0.37, 8, 2, 2, 0.05, 1e-9)
lethal = np.zeros((10, 10), dtype=np.bool_); lethal[5, 6] = True
rows = mask.reshape(8 * 4, -1)
start = np.concatenate([[0], np.cumsum(rows.sum(axis=1))]).astype(np.int64)
r, flat = np.nonzero(rows)
dy = (flat // (2 * M + 1) - M).astype(np.int64); dx = (flat % (2 * M + 1) - M).astype(np.int64)
print(int(mask.sum()), [bool(F.footprint_collides(lethal, x, 5.3, y, 8, 2, start, dx, dy))
      for x in (3.2, 4.6, 5.2, 6.5, 7.9) for y in (0.0, 1.6, 3.1)])
"""


def test_footprint_kernels_without_jit():
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    plain = subprocess.run(
        [sys.executable, "-c", _NOJIT_SCRIPT], env=env, capture_output=True, text=True, check=True
    )
    jit = subprocess.run(
        [sys.executable, "-c", _NOJIT_SCRIPT], capture_output=True, text=True, check=True
    )
    assert plain.stdout == jit.stdout
    assert "True" in plain.stdout and "False" in plain.stdout
