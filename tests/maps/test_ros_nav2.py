"""Real nav2 / TurtleBot3 maps (tests/data/ros, see its README), read as nav2's map_server reads
them, planned on with a small robot's inflation, and the messages a user meets on the way.

The clearance oracle is independent of terrapath: it parses the PGM itself, thresholds the raw
pixels as the YAML says, and measures from path points to the occupied pixels' squares with a
k-d tree (scipy.spatial), never through GridMap, load_map or the inflation code.
"""

from __future__ import annotations

import itertools
import logging
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial import cKDTree

import terrapath as tp
from reference import raw_pgm
from terrapath.errors import GoalBlocked, InvalidMap, OutOfBounds, StartBlocked
from terrapath.maps.endpoints import format_m, format_xy

DATA = Path(__file__).resolve().parent.parent / "data" / "ros"
ROBOT_RADIUS_M = 0.22  # a TurtleBot3-sized robot (Burger: 0.105 m, Waffle: 0.22 m half-width)

#: (map YAML, start, goal): two free points far apart in the same free region.
CASES = [
    ("turtlebot3/map.yaml", (-1.725, -1.025), (1.725, 1.025)),  # across the pillars
    ("nav2/map_circular.yaml", (-1.725, -1.025), (1.725, 1.025)),
    ("nav2/depot.yaml", (0.825, 0.775), (29.625, 14.525)),  # corner to corner
]


# ---------------------------------------------------------------------- the independent oracle
def _occupied_squares(yaml_path: Path) -> tuple[np.ndarray, float]:
    """South-west corners (world metres) of the occupied pixels, and the pixel size."""
    doc = yaml.safe_load(yaml_path.read_text())
    pix = raw_pgm(yaml_path.parent / doc["image"]).astype(np.float64)
    occ = pix / 255.0 if doc.get("negate", 0) else 1.0 - pix / 255.0
    occupied = occ > float(doc["occupied_thresh"])
    rows, cols = np.nonzero(occupied)
    res = float(doc["resolution"])
    x0, y0 = float(doc["origin"][0]), float(doc["origin"][1])
    h = pix.shape[0]
    corners = np.column_stack([x0 + cols * res, y0 + (h - 1 - rows) * res])
    return corners, res


def _clearance_m(points: np.ndarray, corners: np.ndarray, res: float, reach: float) -> np.ndarray:
    """Distance from each point to the nearest occupied square (capped at ``reach``)."""
    tree = cKDTree(corners + 0.5 * res)
    out = np.full(len(points), reach)
    near = tree.query_ball_point(points, reach + res)
    for i, idx in enumerate(near):  # a loop over path samples; each is one array operation
        if idx:
            c = corners[idx]
            dx = np.maximum(np.maximum(c[:, 0] - points[i, 0], points[i, 0] - (c[:, 0] + res)), 0)
            dy = np.maximum(np.maximum(c[:, 1] - points[i, 1], points[i, 1] - (c[:, 1] + res)), 0)
            out[i] = min(reach, float(np.hypot(dx, dy).min()))
    return out


def _samples(xy: np.ndarray, step: float) -> np.ndarray:
    """The path's vertices and points along its segments at most ``step`` apart."""
    pts = [xy[:1]]
    for a, b in itertools.pairwise(xy):
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / step))
        t = np.arange(1, n + 1)[:, None] / n
        pts.append(a + t * (b - a))
    return np.concatenate(pts)


# ---------------------------------------------------------------------- loading
@pytest.mark.parametrize(("name", "start", "goal"), CASES)
def test_real_map_loads_as_nav2_reads_it(name: str, start, goal) -> None:
    path = DATA / name
    grid = tp.load_map(path)
    doc = yaml.safe_load(path.read_text())
    pix = raw_pgm(path.parent / doc["image"])
    assert grid.shape == pix.shape
    assert grid.resolution == doc["resolution"]
    assert grid.origin == (doc["origin"][0], doc["origin"][1])
    corners, res = _occupied_squares(path)
    assert int(grid.lethal.sum()) == len(corners)  # the occupied pixels, nothing else
    # image row 0 is the north edge: the top-left occupied pixel is the north-west lethal cell
    iy, ix = np.nonzero(grid.lethal[::-1])
    assert (ix[0], iy[0]) == tuple(np.argwhere(pix == 0)[0][::-1])


def test_unknown_key_is_ignored_with_one_warning_line(caplog) -> None:
    path = DATA / "nav2/map_circular.yaml"  # nav2's own system-test map carries map_type
    with caplog.at_level(logging.WARNING, logger="terrapath.maps.io"):
        grid = tp.load_map(path)
    assert grid.shape == (384, 384)
    (rec,) = caplog.records
    msg = rec.getMessage()
    assert "\n" not in msg
    assert str(path) in msg and "'map_type'" in msg and "ignoring unknown key" in msg


def test_misspelt_key_warns_with_a_suggestion(tmp_path: Path, caplog) -> None:
    (tmp_path / "m.pgm").write_bytes(b"P5 2 1 255\n\x00\xfe")
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 1\norigin: [0, 0, 0]\nocupied_thresh: 0.6\nfree_thresh: 0.2\n"
    )
    with caplog.at_level(logging.WARNING, logger="terrapath.maps.io"):
        grid = tp.load_map(tmp_path / "m.yaml")
    np.testing.assert_array_equal(grid.cost, [[math.inf, 1.0]])
    (rec,) = caplog.records
    assert "'ocupied_thresh' (did you mean 'occupied_thresh'?)" in rec.getMessage()


def test_a_file_with_an_error_warns_nothing(tmp_path: Path, caplog) -> None:
    (tmp_path / "m.yaml").write_text(
        "image: none.pgm\nresolution: 1\norigin: [0, 0, 0.5]\nmap_type: occupancy\n"
    )
    with caplog.at_level(logging.WARNING, logger="terrapath.maps.io"):
        with pytest.raises(InvalidMap, match=r"none\.pgm: file not found"):
            tp.load_map(tmp_path / "m.yaml")
    assert not caplog.records  # the error is the one line a user sees


def test_rotated_origin_is_used_unrotated_as_nav2s_costmap_does(caplog) -> None:
    path = DATA / "nav2/testmap.yaml"  # nav2's map_io test map: origin [2.0, 3.0, 1.0], a PNG
    with caplog.at_level(logging.WARNING, logger="terrapath.maps.io"):
        grid = tp.load_map(path)
    assert grid.shape == (10, 10) and grid.resolution == 0.1 and grid.origin == (2.0, 3.0)
    (rec,) = caplog.records
    msg = rec.getMessage()
    assert "yaw 1.0 rad ignored" in msg and "(2, 3) m" in msg and "\n" not in msg


# ---------------------------------------------------------------------- planning with clearance
@pytest.mark.parametrize("method", ["astar", "theta-star"])
@pytest.mark.parametrize(("name", "start", "goal"), CASES)
def test_paths_keep_the_robot_radius_from_occupied_pixels(name, start, goal, method) -> None:
    path = DATA / name
    grid = tp.load_map(path)
    corners, res = _occupied_squares(path)
    half_diagonal = res * math.sqrt(0.5)
    # Inflation marks a cell lethal when its *centre* is within the radius of an occupied
    # square, so a point of a free cell is at least radius - half a cell diagonal away; adding
    # that half diagonal to the inflation keeps every path point the full radius away.
    for inflate_m, floor_m in (
        (ROBOT_RADIUS_M, ROBOT_RADIUS_M - half_diagonal),
        (ROBOT_RADIUS_M + half_diagonal, ROBOT_RADIUS_M),
    ):
        res_plan = tp.plan(grid.inflate(inflate_m), start, goal, method)
        assert res_plan.reached_goal, (name, method, res_plan.status)
        xy = res_plan.path.xy
        np.testing.assert_allclose(xy[0], start, atol=1e-9)
        np.testing.assert_allclose(xy[-1], goal, atol=1e-9)
        clear = _clearance_m(_samples(xy, res / 8), corners, res, reach=1.0)
        assert clear.min() >= floor_m - 1e-9, (name, method, inflate_m, clear.min())


# ---------------------------------------------------------------------- messages
def _tb3() -> tp.GridMap:
    return tp.load_map(DATA / "turtlebot3/map.yaml")


def _free_point(message: str) -> tuple[float, float]:
    m = re.search(r"nearest free point: \((-?[\d.]+), (-?[\d.]+)\) m", message)
    assert m, message
    return float(m.group(1)), float(m.group(2))


def _near_wall_point(grid: tp.GridMap, radius_m: float) -> tuple[float, float]:
    """A cell centre free on ``grid`` but lethal after inflating it by ``radius_m``."""
    only = grid.inflate(radius_m).lethal & ~grid.lethal
    iy, ix = np.argwhere(only)[len(np.argwhere(only)) // 2]
    return grid.cell_center(int(ix), int(iy))


@pytest.mark.parametrize("method", ["astar", "theta-star", "field-dstar"])
def test_start_lethal_only_after_inflation_says_so(method: str) -> None:
    grid = _tb3()
    inflated = grid.inflate(ROBOT_RADIUS_M)
    xy = _near_wall_point(grid, ROBOT_RADIUS_M)
    with pytest.raises(StartBlocked) as err:
        tp.plan(inflated, xy, (1.725, 1.025), method)
    msg = str(err.value)
    assert msg.startswith(f"start: {format_xy(*xy)} lies in lethal cell (ix=")
    assert "lethal only after inflation by 0.22 m" in msg
    assert "its cost is 1 per metre" in msg and "m from a lethal cell" in msg
    free = _free_point(msg)
    assert not inflated.lethal[inflated.world_to_cell(*free)[::-1]]
    # the nearest free point is a usable start
    assert tp.plan(inflated, free, (1.725, 1.025), method).reached_goal


def test_goal_on_a_wall_is_lethal_on_the_map_itself() -> None:
    grid = _tb3()
    iy, ix = np.argwhere(grid.lethal)[0]
    wall = grid.cell_center(int(ix), int(iy))
    with pytest.raises(GoalBlocked) as err:
        tp.plan(grid.inflate(ROBOT_RADIUS_M), (1.725, 1.025), wall, "astar")
    msg = str(err.value)
    assert "lethal on the map itself (before inflation by 0.22 m)" in msg
    free = _free_point(msg)
    assert not grid.inflate(ROBOT_RADIUS_M).lethal[grid.world_to_cell(*free)[::-1]]
    with pytest.raises(GoalBlocked, match=r"lethal on the map itself; nearest free point"):
        tp.plan(grid, (1.725, 1.025), wall, "astar")  # not inflated: nothing about inflation


def test_plan_scenario_names_the_vehicle_inflation() -> None:
    from terrapath.scenarios import from_map
    from terrapath.search.planner import plan_scenario

    grid = _tb3()
    radius = tp.Vehicle().inscribed_radius_m  # the default vehicle, as the CLI plans for it
    xy = _near_wall_point(grid, radius)
    scn = from_map(grid, start=xy, goal=(1.725, 1.025))  # free on the map itself: accepted
    assert scn.vehicle.inscribed_radius_m == radius
    with pytest.raises(StartBlocked) as err:
        plan_scenario(scn, "astar")
    assert f"lethal only after inflation by {format_m(radius)} m" in str(err.value)


@pytest.mark.parametrize("method", ["astar", "field-dstar"])  # D* Lite and incremental Field D*
def test_incremental_planner_message_uses_its_current_map(method: str) -> None:
    grid = _tb3()
    inflated = grid.inflate(ROBOT_RADIUS_M)
    xy = _near_wall_point(grid, ROBOT_RADIUS_M)
    planner = tp.IncrementalPlanner(inflated, (1.725, 1.025), method)
    with pytest.raises(StartBlocked, match=r"lethal only after inflation by 0\.22 m") as err:
        planner.plan(xy)
    assert not inflated.lethal[inflated.world_to_cell(*_free_point(str(err.value)))[::-1]]


def test_inflated_map_provenance_is_private_and_not_pickled() -> None:
    import pickle

    grid = _tb3()
    inflated = grid.inflate(ROBOT_RADIUS_M)
    assert inflated._inflated_from == (grid, ROBOT_RADIUS_M)
    back = pickle.loads(pickle.dumps(inflated))
    assert back == inflated and getattr(back, "_inflated_from", None) is None


def test_coordinates_print_as_metres_never_in_exponent_form() -> None:
    utm = tp.GridMap(np.ones((10, 10)), resolution=30.0, origin=(500000.0, 8935000.0))
    with pytest.raises(OutOfBounds) as err:
        tp.plan(utm, (500015.0, 8935015.0), (400000.123456, 8935015.0))
    msg = str(err.value)
    assert "e+0" not in msg
    assert "goal: (400000.123, 8935015) m is outside the map x in [500000, 500300]" in msg
    cost = np.ones((10, 10))
    cost[0, 0] = math.inf
    utm = utm.with_cost(cost)
    with pytest.raises(StartBlocked) as err:
        tp.plan(utm, (500015.0, 8935015.0), (500285.0, 8935285.0))
    assert "start: (500015, 8935015) m lies in lethal cell (ix=0, iy=0)" in str(err.value)
    tail = str(err.value).split("; nearest free point: ")[1]
    assert tail in ("(500045, 8935015) m", "(500015, 8935045) m")  # a neighbour's centre


# ---------------------------------------------------------------------- file messages
def _copy_yaml(tmp_path: Path, image: str) -> Path:
    y = tmp_path / "site.yaml"
    y.write_text(
        f"image: {image}\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return y


def test_missing_image_names_the_yaml_that_referred_to_it(tmp_path: Path) -> None:
    y = _copy_yaml(tmp_path, "maps/site.pgm")
    with pytest.raises(InvalidMap) as err:
        tp.load_map(y)
    msg = str(err.value)
    assert f"{tmp_path / 'maps' / 'site.pgm'}: file not found" in msg
    assert f"the image named by {y}" in msg


@pytest.mark.parametrize("image", ["site.pgm", "site.png"])
def test_git_lfs_pointer_is_named_as_such(tmp_path: Path, image: str) -> None:
    (tmp_path / image).write_text(
        "version https://git-lfs.github.com/spec/v1\n"
        "oid sha256:4d7a214614ab2935c943f9e0ff69d22eadbb8f32b1258daaa5e2ca24d17e2393\n"
        "size 185443\n"
    )
    with pytest.raises(InvalidMap) as err:
        tp.load_map(_copy_yaml(tmp_path, image))
    msg = str(err.value)
    assert (
        f"{tmp_path / image}: is a Git LFS pointer, not an image: fetch it with git lfs pull" in msg
    )
    assert "site.yaml" in msg and "magic" not in msg


def test_git_lfs_pointer_in_place_of_a_map_file(tmp_path: Path) -> None:
    p = tmp_path / "arena.map"
    p.write_text("version https://git-lfs.github.com/spec/v1\noid sha256:00\nsize 9\n")
    with pytest.raises(InvalidMap, match="is a Git LFS pointer, not a map file: fetch it"):
        tp.load_map(p)
