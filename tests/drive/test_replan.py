"""Re-planners: the planning map, the path scan, and the local re-planner's splice."""

from __future__ import annotations

import numpy as np
import pytest

from terrapath.drive.options import ReplanOptions
from terrapath.drive.replan import LocalReplanner, PlanningMap, ReplanJob, find_blocked
from terrapath.drive.tracker import TrackPath
from terrapath.maps.costmap import inflate
from terrapath.maps.grid import GridMap
from terrapath.maps.obstacles import RectangleObstacle
from terrapath.path.metrics import path_cost
from terrapath.scenarios import scenario_from_dict


def _scenario(w=80, h=30):
    return scenario_from_dict(
        {
            "map": {"size_m": [w, h], "terrain": {"uniform": 1.0}},
            "start": {"x": 2.5, "y": 15.5},
            "goal": {"x": w - 2.5, "y": 15.5},
        }
    )


def _with_obstacle(pm: PlanningMap, ob) -> None:
    mask = ob.rasterize(pm.geometry)
    iy, ix = np.nonzero(mask)
    pm.apply(np.stack([ix, iy], axis=-1), np.full(len(ix), np.inf))


def test_planning_map_updates_equal_inflating_from_scratch():
    rng = np.random.default_rng(0)
    g = GridMap(rng.uniform(1, 3, (30, 40)))
    pm = PlanningMap(g, g.cost, 0.9, (20.5, 15.5))
    known = np.array(g.cost)
    for _ in range(20):
        k = rng.integers(1, 6)
        cells = np.stack([rng.integers(0, 40, k), rng.integers(0, 30, k)], axis=-1)
        costs = np.where(rng.random(k) < 0.7, np.inf, rng.uniform(1, 3, k))
        pm.apply(cells, costs)
        known[cells[:, 1], cells[:, 0]] = costs
        padded = np.pad(known, 1, constant_values=np.inf)  # the border counts as an obstacle
        want = np.array(inflate(GridMap(padded), 0.9).cost[1:-1, 1:-1])
        pm._restore(want, pm._goal_disc, known)
        np.testing.assert_array_equal(pm.cost, want)
        np.testing.assert_array_equal(pm.lethal, np.isinf(want))


def test_find_blocked_scans_only_ahead():
    g = GridMap(np.ones((20, 40)))
    lethal = np.zeros(g.shape, bool)
    lethal[9:12, 10:13] = True  # x 10..13 m
    path = TrackPath([[0.5, 10.5], [39.5, 10.5]], 1.0)
    got = find_blocked(path, 0.0, lethal, g, lethal, (0.5, 10.5), 0.0)
    assert got is not None
    s_in, s_out = got
    assert s_in == pytest.approx(9.5, abs=0.26) and s_out == pytest.approx(12.5, abs=0.26)
    assert find_blocked(path, 14.0, lethal, g, lethal, (14.5, 10.5), 0.0) is None  # already past it


def _local_setup(ob, buffer_nodes=5, goal_nodes=15):
    scn = _scenario()
    pm = PlanningMap(scn.grid, scn.grid.cost, 0.77, scn.goal)
    lp = LocalReplanner(scn, pm, ReplanOptions(buffer_nodes=buffer_nodes, goal_nodes=goal_nodes))
    path = TrackPath([[2.5, 15.5], [77.5, 15.5]], 1.0)
    _with_obstacle(pm, ob)
    return scn, pm, lp, path


def _job(pm, path, s_vehicle=0.0):
    pose = (*path.point_at(s_vehicle), 0.0)
    blocked = find_blocked(
        path, s_vehicle, pm.lethal, pm.geometry, np.isinf(pm.known), pose[:2], 1.77
    )
    return ReplanJob("blocked", pose, path, s_vehicle, blocked, pm.snapshot())


def test_local_replan_splices_with_a_five_node_buffer():
    scn, pm, lp, path = _local_setup(RectangleObstacle((40.0, 15.5), 2.0))  # x 38..42
    job = _job(pm, path)
    s_in, s_out = job.blocked
    a, b = lp.section(job)
    assert a == pytest.approx(s_in - 5.0) and b == pytest.approx(s_out + 5.0)  # 5 nodes of 1 m
    out = lp.replan(job)
    assert out.xy is not None and out.method == "astar" and out.replanner == "local"
    new = out.xy
    # the old path is kept up to a (less a cell) and from b (plus a cell) on
    before = new[new[:, 0] < a + 2.5 - 1.0]
    after = new[new[:, 0] > b + 2.5 + 1.0]
    assert np.allclose(before[:, 1], 15.5) and np.allclose(after[:, 1], 15.5)
    assert new[-1] == pytest.approx([77.5, 15.5])
    # the section goes round the obstacle: free on the planning map, and it leaves the old line
    # only between the buffer points
    assert np.isfinite(path_cost(pm.grid(), new[1:]))
    off = new[np.abs(new[:, 1] - 15.5) > 0.2]
    assert off[:, 0].min() >= a + 2.5 - 1.0 and off[:, 0].max() <= b + 2.5 + 1.0


def test_local_replan_goes_to_the_goal_when_the_exit_is_near_it():
    scn, pm, lp, path = _local_setup(
        RectangleObstacle((66.0, 15.5), 2.0)
    )  # exit ~68 m: < 15 nodes from 77.5
    job = _job(pm, path, s_vehicle=30.0)
    a, b = lp.section(job)
    assert b is None
    out = lp.replan(job)
    assert np.isfinite(path_cost(pm.grid(), out.xy[1:]))
    assert out.xy[-1] == pytest.approx(scn.goal, abs=0.71)


def test_a_replanned_section_can_be_replanned_again():
    scn, pm, lp, path = _local_setup(RectangleObstacle((40.0, 15.5), 2.0))
    first = lp.replan(_job(pm, path)).xy
    p1 = TrackPath(first, 1.0)
    # a second obstacle on the new section itself
    sec = first[np.abs(first[:, 1] - 15.5) > 2.0]
    mid = sec[len(sec) // 2]
    _with_obstacle(pm, RectangleObstacle((float(mid[0]), float(mid[1])), 1.0))
    job = _job(pm, p1)
    assert job.blocked is not None
    second = lp.replan(job).xy
    assert np.isfinite(path_cost(pm.grid(), second[1:]))
    assert np.allclose(
        second[second[:, 0] < 20.0][:, 1], 15.5
    )  # the start of the path is untouched


def test_local_replan_starts_at_the_vehicle_inside_the_buffer():
    scn, pm, lp, path = _local_setup(RectangleObstacle((40.0, 15.5), 2.0))
    job = _job(pm, path, s_vehicle=30.0)  # entry at ~35.5: within 5 nodes
    a, _ = lp.section(job)
    assert a is None
    out = lp.replan(job)
    assert out.xy[0] == pytest.approx(job.pose[:2])
    assert np.isfinite(path_cost(pm.grid(), out.xy[1:]))


def test_kinematic_mask_blocks_turning_circles_and_behind():
    g = GridMap(np.ones((30, 30)))
    pm = PlanningMap(g, g.cost, 0.0, (28.5, 28.5))
    cells = {tuple(c) for c in pm.kinematic_mask((15.5, 15.5), 0.0, 2.1)}
    assert (15, 15) not in cells  # the start cell
    assert (16, 15) not in cells and (17, 15) not in cells  # straight ahead
    assert (15, 17) in cells and (15, 13) in cells  # inside the left / right circle
    assert (14, 15) in cells  # behind
