"""The built-in hidden-obstacle scenarios: what each is meant to test, and that each is solvable.

"Solvable" is judged on the *true* map, the one the drive's collision check uses (the scenario's
map with its hidden obstacles lethal, ``World.true_grid``), inflated as the drive's planning map
is (the safety margin, plus the inscribed radius for point-robot methods): every method must find
a path there from the start pose to the goal.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from terrapath.drive.options import ReplanOptions
from terrapath.drive.sensor import World
from terrapath.maps.obstacles import (
    EllipseObstacle,
    LineObstacle,
    PointObstacle,
    RectangleObstacle,
)
from terrapath.path.metrics import path_cost
from terrapath.scenarios import BUILTIN_SCENARIOS, load_scenario
from terrapath.search.planner import plan, plan_scenario
from terrapath.search.registry import METHODS, get_method

HIDDEN = ("seed-field-hidden", "seed-field-dense", "open-field-wall")


def true_grid(scn):
    return World(scn.grid, scn.hidden_obstacles).true_grid()


def densify(xy: np.ndarray, step_m: float) -> np.ndarray:
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    t = np.arange(0.0, s[-1], step_m)
    return np.stack([np.interp(t, s, xy[:, 0]), np.interp(t, s, xy[:, 1])], axis=-1)


def hidden_mask(scn) -> np.ndarray:
    return true_grid(scn).lethal & ~scn.grid.lethal


def test_the_hidden_scenarios_are_built_in():
    assert set(HIDDEN) <= set(BUILTIN_SCENARIOS)
    for name in HIDDEN:
        scn = load_scenario(name)
        assert scn.hidden_obstacles and scn.moving_obstacles, name
        assert scn.vehicle == load_scenario("seed-field-hidden").vehicle
        assert scn.drive is not None and scn.drive["sensor"]["range_m"] == 10


@pytest.mark.parametrize("name", HIDDEN)
@pytest.mark.parametrize("method", list(METHODS))
def test_solvable_on_the_true_map_by_every_method(name, method):
    scn = load_scenario(name)
    truth = true_grid(scn)
    radius = ReplanOptions().safety_margin_m + (
        0.0 if get_method(method).checks_body else scn.vehicle.inscribed_radius_m
    )
    res = plan(
        truth.inflate(radius),
        scn.start,
        scn.goal,
        method,
        heading=scn.heading,
        goal_heading=scn.goal_heading,
        vehicle=scn.vehicle,
    )
    assert res.reached_goal, (name, method, res.status)
    assert math.isfinite(path_cost(truth, res.path))


@pytest.mark.parametrize("name", HIDDEN)
def test_the_hidden_obstacles_block_the_plan_on_the_known_map(name):
    """Planned on the map the vehicle starts with, the route runs into a hidden obstacle."""
    scn = load_scenario(name)
    known = plan_scenario(scn, method="astar")
    assert known.reached_goal
    assert math.isinf(path_cost(true_grid(scn), known.path))


def test_dense_packs_every_shape_close_to_the_route():
    scn = load_scenario("seed-field-dense")
    hidden = scn.hidden_obstacles
    assert len(hidden) >= 15
    kinds = {type(ob) for ob in hidden}
    assert {PointObstacle, RectangleObstacle, EllipseObstacle, LineObstacle} <= kinds
    # Every hidden obstacle lies within 6 m of the A* route on the known map or on the true map.
    routes = np.zeros(scn.grid.shape, bool)
    for grid in (scn.grid, true_grid(scn)):
        res = plan(grid.inflate_for(scn.vehicle), scn.start, scn.goal, "astar")
        ij = grid.world_to_cells(densify(res.path.xy, 0.25))
        routes[ij[:, 1], ij[:, 0]] = True
    dist = ndimage.distance_transform_edt(~routes)
    for ob in hidden:
        assert dist[ob.rasterize(scn.grid)].min() <= 6.0, ob
    # ... and it is denser than seed-field-hidden.
    assert hidden_mask(scn).sum() > 2 * hidden_mask(load_scenario("seed-field-hidden")).sum()


def test_wall_obstacles_are_larger_than_the_sensor_view():
    """Each hidden obstacle of open-field-wall spans more than the sensor cone is wide, and the
    way round is a long detour."""
    scn = load_scenario("open-field-wall")
    sensor = scn.drive["sensor"]
    view_m = 2.0 * sensor["range_m"] * math.sin(math.radians(sensor["fov_deg"]) / 2.0)
    for ob in scn.hidden_obstacles:
        iy, ix = np.nonzero(ob.rasterize(scn.grid))
        extent = max(ix.max() - ix.min() + 1, iy.max() - iy.min() + 1) * scn.grid.resolution
        assert extent > view_m, (ob, extent, view_m)
    known = plan_scenario(scn, method="astar")
    truth = true_grid(scn)
    detour = plan(truth.inflate_for(scn.vehicle), scn.start, scn.goal, "astar")
    assert detour.reached_goal and detour.length > known.length + 20.0
