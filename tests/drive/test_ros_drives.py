"""Small robots drive on real ROS maps (issue 12): the TurtleBot3 Waffle on the TurtleBot3
world, the Burger on nav2's depot and warehouse (tests/data/ros, see its README).

Each drive must reach the goal with 0 collisions, and an oracle independent of terrapath checks
the body at every logged pose against the map's own pixels: it reads the image itself (its own
PGM parser; Pillow for the warehouse PNG), thresholds the pixels as the YAML says (nav2's
trinary rule), and measures from points along the body rectangle's outline to the squares of
the occupied pixels with a k-d tree -- never through GridMap, load_map, the inflation or the
footprint code. On the warehouse the racks (unknown pixels) count as obstacles, as they are in
the world the map was made of (``load_map(..., unknown_cost=inf)``).

``TERRAPATH_FULL=1`` drives every map with each of the three re-planners; the default suite
drives each with the method's default re-planner (what ``terrapath drive`` uses).
"""

from __future__ import annotations

import itertools
import math
import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial import cKDTree

import terrapath as tp
from reference import raw_pgm
from terrapath.scenarios import from_map

DATA = Path(__file__).resolve().parent.parent / "data" / "ros"
FULL = os.environ.get("TERRAPATH_FULL") == "1"

#: (map YAML, vehicle preset, start, goal, unknown pixels are obstacles)
CASES = {
    "tb3-world-waffle": (
        "turtlebot3/map.yaml",
        "turtlebot3-waffle",
        (-1.725, -1.025),
        (1.725, 1.025),
        False,
    ),  # across the pillars
    "depot-burger": ("nav2/depot.yaml", "turtlebot3", (0.825, 0.775), (29.625, 14.525), False),
    # from the south-west corner round the first rack into the aisle beside it
    "warehouse-burger": ("nav2/warehouse.yaml", "turtlebot3", (-12.7, -22.8), (-5.5, -10.8), True),
}
REPLANNERS = ("local", "full", "incremental") if FULL else (None,)


# ---------------------------------------------------------------------- the independent oracle
def _raw_image(path: Path) -> np.ndarray:
    if path.suffix == ".pgm":
        return raw_pgm(path)
    from PIL import Image

    with Image.open(path) as im:
        assert im.mode == "L"
        return np.array(im)


def _obstacle_squares(yaml_path: Path, unknown_blocks: bool) -> tuple[np.ndarray, float]:
    """South-west corners (world metres) of the obstacle pixels, and the pixel size."""
    doc = yaml.safe_load(yaml_path.read_text())
    pix = _raw_image(yaml_path.parent / doc["image"]).astype(np.float64)
    occ = pix / 255.0 if doc.get("negate", 0) else (255.0 - pix) / 255.0
    blocked = occ > float(doc["occupied_thresh"])
    if unknown_blocks:
        blocked |= occ >= float(doc["free_thresh"])  # neither free nor occupied: unknown
    rows, cols = np.nonzero(blocked)
    res = float(doc["resolution"])
    x0, y0 = float(doc["origin"][0]), float(doc["origin"][1])
    h = pix.shape[0]
    return np.column_stack([x0 + cols * res, y0 + (h - 1 - rows) * res]), res


def _outline(vehicle, poses: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points along the body rectangle's outline at each pose (``step`` apart at most), and
    the index of the pose each belongs to."""
    back = -vehicle.rear_overhang_m
    front = vehicle.length_m - vehicle.rear_overhang_m
    half = vehicle.width_m / 2.0
    local = []
    corners = [(back, -half), (front, -half), (front, half), (back, half), (back, -half)]
    for (ax, ay), (bx, by) in itertools.pairwise(corners):
        n = max(1, math.ceil(math.hypot(bx - ax, by - ay) / step))
        t = np.arange(n) / n
        local.append(np.column_stack([ax + t * (bx - ax), ay + t * (by - ay)]))
    pts = np.concatenate(local)  # (M, 2) in the body frame, rear axle at the origin
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    wx = poses[:, 0][:, None] + c * pts[:, 0] - s * pts[:, 1]
    wy = poses[:, 1][:, None] + s * pts[:, 0] + c * pts[:, 1]
    owner = np.repeat(np.arange(len(poses)), len(pts))
    return np.column_stack([wx.ravel(), wy.ravel()]), owner


def _body_clearance_m(
    vehicle, poses: np.ndarray, corners: np.ndarray, res: float, reach: float = 0.5
) -> np.ndarray:
    """Per pose: the distance from the body rectangle to the nearest obstacle square (0 when
    they overlap; capped at ``reach``)."""
    tree = cKDTree(corners + 0.5 * res)
    pts, owner = _outline(vehicle, poses, res / 5.0)
    dist, idx = tree.query(pts, k=12, distance_upper_bound=reach + res)
    gap = np.full(len(pts), reach)
    for j in range(dist.shape[1]):
        ok = np.isfinite(dist[:, j])
        if not ok.any():
            continue
        c = corners[idx[ok, j]]
        p = pts[ok]
        dx = np.maximum(np.maximum(c[:, 0] - p[:, 0], p[:, 0] - (c[:, 0] + res)), 0.0)
        dy = np.maximum(np.maximum(c[:, 1] - p[:, 1], p[:, 1] - (c[:, 1] + res)), 0.0)
        gap[ok] = np.minimum(gap[ok], np.hypot(dx, dy))
    out = np.full(len(poses), reach)
    np.minimum.at(out, owner, gap)
    # an obstacle square wholly inside the body (bodies are a few pixels across)
    back, front = -vehicle.rear_overhang_m, vehicle.length_m - vehicle.rear_overhang_m
    for i, (x, y, yaw) in enumerate(poses):
        near = tree.query_ball_point((x, y), vehicle.length_m + vehicle.width_m)
        if not near:
            continue
        q = corners[near] + 0.5 * res - (x, y)
        lx = q[:, 0] * math.cos(yaw) + q[:, 1] * math.sin(yaw)
        ly = -q[:, 0] * math.sin(yaw) + q[:, 1] * math.cos(yaw)
        if np.any((lx >= back) & (lx <= front) & (np.abs(ly) <= vehicle.width_m / 2.0)):
            out[i] = 0.0
    return out


def test_oracle_sees_a_body_on_a_wall() -> None:
    """The oracle itself: a body across an obstacle square has clearance 0, one beside it the
    distance to it."""
    bot = tp.vehicle_preset("turtlebot3")
    corners = np.array([[1.0, 1.0]])  # one 0.05 m square at (1.0..1.05, 1.0..1.05)
    poses = np.array([[1.0, 1.02, 0.0], [0.5, 1.02, 0.0], [1.0, 1.3, 0.0]])
    gap = _body_clearance_m(bot, poses, corners, 0.05)
    front = bot.length_m - bot.rear_overhang_m
    assert gap[0] == 0.0
    assert gap[1] == pytest.approx(1.0 - (0.5 + front), abs=0.011)
    assert gap[2] == pytest.approx(1.3 - bot.width_m / 2 - 1.05, abs=0.011)


# ---------------------------------------------------------------------- the drives
@pytest.mark.parametrize("replanner", REPLANNERS)
@pytest.mark.parametrize("case", list(CASES))
def test_small_robot_drives_a_real_map_to_the_goal(case: str, replanner: str | None) -> None:
    name, preset, start, goal, unknown_blocks = CASES[case]
    path = DATA / name
    grid = tp.load_map(path, unknown_cost=math.inf if unknown_blocks else 10.0)
    vehicle = tp.vehicle_preset(preset)
    scn = from_map(grid, start=start, goal=goal, name=case).with_vehicle(vehicle)
    log = tp.drive(scn, replanner=replanner, threaded=False)
    assert log.outcome == "reached" and log.collisions == 0, (log.outcome, log.reason)
    tol = log.options["drive"]["goal_tolerance_m"]
    assert math.dist(log.poses[-1][:2], goal) <= tol + 1e-9
    assert log.distance_m >= math.dist(start, goal) - tol
    # the body never touches an obstacle pixel of the map's own image
    corners, res = _obstacle_squares(path, unknown_blocks)
    gap = _body_clearance_m(vehicle, np.asarray(log.poses), corners, res)
    assert gap.min() > 0.0, (case, float(gap.min()), log.poses[int(gap.argmin())])


# ---------------------------------------------------------------------- the speed floor
def test_speed_floor_scales_with_the_vehicle() -> None:
    """The terrain limit's floor (0.3 m/s for the quad bike) is a share of the top speed: on
    terrain four times the reference cost a TurtleBot3 slows to a quarter of its 0.22 m/s, where
    a fixed 0.3 m/s floor kept it at top speed."""
    from terrapath.drive.options import SpeedOptions
    from terrapath.drive.speed import SpeedLimiter

    quad, bot = tp.Vehicle(), tp.vehicle_preset("turtlebot3")
    model = tp.SpeedModel()
    assert model.min_speed(quad) == 0.3  # exactly the report's value
    assert model.min_speed(bot) == pytest.approx(0.3 * 0.22 / 2.235)
    assert tp.SpeedModel(min_speed_mps=0.5).min_speed(bot) == 0.22  # never above the top
    grid = tp.GridMap(np.array([[1.0, 8.0, 100.0, np.inf]]), resolution=0.05)
    assert model.terrain_speed(grid, bot)[0].tolist() == pytest.approx(
        [0.22, 0.055, 0.3 * 0.22 / 2.235, 0.0]
    )
    assert model.terrain_speed(grid, quad)[0, 2] == 0.3
    # the drive's limiter and its record read the same floor
    opts = SpeedOptions().resolved(bot)
    assert opts.min_speed_mps == pytest.approx(0.3 * 0.22 / 2.235)
    lim = SpeedLimiter(grid, np.asarray(grid.cost), bot, opts, bot.speed_mps, 0.2)
    assert lim.floor_mps == pytest.approx(0.0295, abs=1e-4)
    assert lim.terrain_speed((0.075, 0.025, 0.0)) == pytest.approx(0.055)
