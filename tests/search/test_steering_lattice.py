"""steering-lattice: the steering limit on every step, goal landing, NO_PATH, the U-turn case,
agreement with the pure-Python oracle, options and errors."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from reference import reference_steering_lattice
from terrapath._core.segment import segment_cost
from terrapath._core.steering_lattice import (
    lattice_heuristic_at,
    lattice_heuristic_fields,
    turn_bound,
)
from terrapath.errors import GoalBlocked, InvalidParameter, OutOfBounds, StartBlocked
from terrapath.maps.grid import GridMap
from terrapath.motion.vehicle import Vehicle
from terrapath.path.metrics import path_cost
from terrapath.scenarios import load_scenario
from terrapath.search import planner
from terrapath.search.result import Status
from terrapath.search.steering_lattice import (
    SteeringLatticeOptions,
    heading_change_limit_deg,
    lattice_cost_to_go_bound,
    lattice_directions,
    plan_steering_lattice,
    turn_penalty_from_steering_weight,
)

EPS = 1e-9
OPTIMAL = SteeringLatticeOptions.optimal


def wrap(a):
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def step_headings(res) -> np.ndarray:
    d = np.diff(res.path.xy, axis=0)
    return np.arctan2(d[:, 1], d[:, 0])


def heading_changes_deg(res, start_heading: float) -> np.ndarray:
    """Every heading change of the path in degrees: first from the start heading, last included."""
    seq = np.concatenate([[start_heading], step_headings(res)])
    return np.degrees(np.abs(wrap(np.diff(seq))))


def check_drivable(grid: GridMap, res, start, goal, heading, limit_deg=22.5, tol_cells=0.5) -> None:
    assert res.path is not None
    assert np.allclose(res.path.xy[0], start, atol=0.0, rtol=0.0)
    assert len(res.path) >= 2
    ch = heading_changes_deg(res, heading)
    assert ch.max() <= limit_deg + EPS, ch.max()
    # Every step lies on the square one cell out: Chebyshev length exactly one cell.
    d = np.abs(np.diff(res.path.xy, axis=0)).max(axis=1)
    assert np.allclose(d, grid.resolution, rtol=1e-9)
    # yaw is the heading of the step reaching each pose; the first pose keeps the start heading.
    assert res.path.yaw[0] == pytest.approx(float(wrap(heading)))
    assert np.allclose(np.abs(wrap(res.path.yaw[1:] - step_headings(res))), 0.0, atol=1e-9)
    assert (res.path.direction == 1).all()
    end_dist = math.hypot(*(res.path.xy[-1] - np.asarray(goal)))
    assert end_dist <= tol_cells * grid.resolution + EPS
    assert res.cost == pytest.approx(path_cost(grid, res.path), rel=1e-12)
    assert math.isfinite(res.cost)


def random_map(seed: int, shape=(14, 16), density=0.12, clear=3) -> np.ndarray:
    """Random terrain in [1, 3] with lethal cells, the ``clear`` x ``clear`` corners kept free."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(1.0, 3.0, shape)
    c[rng.random(shape) < density] = np.inf
    c[:clear, :clear] = rng.uniform(1.0, 3.0, (clear, clear))
    c[-clear:, -clear:] = rng.uniform(1.0, 3.0, (clear, clear))
    return c


# ---------------------------------------------------------------------------- lattice facts
def test_lattice_directions_delta6():
    off, heading, length = lattice_directions(6)
    assert off.shape == (48, 2) and len(set(map(tuple, off))) == 48
    assert (np.abs(off).max(axis=1) == 6).all()
    gaps = np.degrees(np.diff(np.concatenate([heading, [heading[0] + 2 * np.pi]])))
    assert gaps.mean() == pytest.approx(7.5)
    # Not uniform in angle: atan(1/6) next to an axis, 45 - atan(5/6) next to a diagonal.
    assert gaps.max() == pytest.approx(math.degrees(math.atan(1 / 6)))
    assert gaps.min() == pytest.approx(45.0 - math.degrees(math.atan(5 / 6)))
    assert length.min() == pytest.approx(1.0) and length.max() == pytest.approx(math.sqrt(2.0))


def test_helpers():
    assert turn_penalty_from_steering_weight(15.0) == pytest.approx(180.0 / (15.0 * math.pi))
    assert SteeringLatticeOptions().turn_penalty_per_rad == pytest.approx(
        turn_penalty_from_steering_weight(15.0)
    )
    # Chord L on radius R turns 2 asin(L / 2R): the quad (2.1 m) over 1 m turns 27.5 deg.
    assert heading_change_limit_deg(2.1, 1.0) == pytest.approx(math.degrees(2 * math.asin(1 / 4.2)))
    assert heading_change_limit_deg(1.0, 5.0) == pytest.approx(180.0)
    rep = SteeringLatticeOptions.report()
    assert (rep.delta, rep.heuristic_weight) == (6, 20.0)


# ---------------------------------------------------------------------------- the scenarios
def test_seed_field_found_and_drivable():
    scn = load_scenario("seed-field")
    res = plan_steering_lattice(
        scn.grid, scn.start, scn.goal, heading=scn.heading, vehicle=scn.vehicle
    )
    # The default is weighted A* (w = 1.4) over the cost-to-go heuristic: bounded, not exact.
    assert res.status is Status.APPROXIMATE and res.stats["suboptimality_bound"] == 1.4
    check_drivable(scn.grid, res, scn.start, scn.goal, scn.heading)
    best = plan_steering_lattice(scn.grid, scn.start, scn.goal, OPTIMAL(), heading=scn.heading)
    assert best.status is Status.EXACT
    check_drivable(scn.grid, best, scn.start, scn.goal, scn.heading)
    assert best.stats["objective"] <= res.stats["objective"] <= 1.4 * best.stats["objective"]
    # The optimum is the same with the Euclidean heuristic (both admissible) ...
    eu = plan_steering_lattice(
        scn.grid, scn.start, scn.goal, OPTIMAL(heuristic="euclidean"), heading=scn.heading
    )
    assert eu.stats["objective"] == pytest.approx(best.stats["objective"], rel=1e-9)
    # ... which expands far more states; the bound at the start lies between the two.
    assert best.expansions < 0.5 * eu.expansions and res.expansions < 0.05 * eu.expansions
    d_cells = math.dist(scn.start, scn.goal) / scn.grid.resolution - 0.5
    assert d_cells * scn.grid.min_cost * scn.grid.resolution < best.stats["heuristic_at_start"]
    assert best.stats["heuristic_at_start"] <= best.stats["objective"]
    # The objective adds the turn penalties (default: the report's steering weight 15).
    assert res.stats["objective"] == pytest.approx(res.cost + res.stats["turn_penalty"], rel=1e-9)
    assert res.stats["objective"] > res.cost
    # Never cheaper than the straight line at the minimum cost, never shorter than the chord.
    d = math.dist(scn.start, scn.goal)
    assert res.length >= d - 0.5
    assert res.cost >= (d - 0.5) * scn.grid.min_cost


def test_seed_field_through_plan():
    scn = load_scenario("seed-field")
    res = planner.plan_scenario(scn, method="steering-lattice", heuristic_weight=2.0)
    assert res.status is Status.APPROXIMATE
    check_drivable(scn.grid, res, scn.start, scn.goal, scn.heading)
    exact = plan_steering_lattice(scn.grid, scn.start, scn.goal, OPTIMAL(), heading=scn.heading)
    assert exact.stats["objective"] <= res.stats["objective"] <= 2.0 * exact.stats["objective"]


def _min_rise_to_north(delta: int, limit_deg: float, tol_deg: float) -> float:
    """Least height (cells) a lattice path gains while turning from east to within tol of north.

    Dynamic programming over the successor headings alone (no map): each step may turn at most
    ``limit_deg`` and rises by its offset's y component; only steps heading between east and
    north are useful for a left turn from east to north.
    """
    off, heading, _ = lattice_directions(delta)
    deg = np.degrees(heading)
    useful = [k for k in range(len(deg)) if -1e-9 <= deg[k] <= 90.0 + 1e-9]
    best = {k: (0.0 if abs(deg[k]) < 1e-9 else math.inf) for k in useful}
    for _ in range(len(useful)):
        for a in useful:
            for b in useful:
                if abs(deg[b] - deg[a]) <= limit_deg + 1e-9:
                    best[b] = min(best[b], best[a] + off[b, 1] / delta)
    return min(best[k] for k in useful if abs(deg[k] - 90.0) <= tol_deg + 1e-9)


def test_u_turn_goal_heading_no_path_when_the_room_is_too_short():
    """The report's U-turn: start south of a wall facing south, the goal north of it to be
    entered heading north (+/- 10 deg), so from the south, from the cells between the wall's top
    edge (y = 21) and the goal disc's top. A lattice path with 22.5 deg per step needs 3.67 cells
    to turn from east to north (each step is at least a cell long: coarser than the 2.56-cell
    circle). With the goal at y = 23.5 (disc top 24: 3 cells of room) no drivable path exists and
    the search says NO_PATH instead of jumping; the scenario's goal at y = 25.5 (5 cells) is
    reached by a loop round the wall's end.
    """
    scn = load_scenario("u-turn")
    assert _min_rise_to_north(6, 22.5, 10.0) == pytest.approx(1 / 6 + 1 / 2 + 1 + 1 + 1)
    assert 24.0 - 21.0 < _min_rise_to_north(6, 22.5, 10.0) < scn.goal[1] + 0.5 - 21.0
    near = (scn.goal[0], 23.5)
    for opts in (SteeringLatticeOptions(), OPTIMAL(heuristic="euclidean")):
        res = plan_steering_lattice(
            scn.grid, scn.start, near, opts, heading=scn.heading, goal_heading=scn.goal_heading
        )
        assert res.status is Status.NO_PATH and res.path is None and math.isinf(res.cost)
        # Exhaustive: most of the free cells x 48 headings were expanded before giving up.
        assert res.expansions > 0.8 * (scn.grid.lethal.size - scn.grid.lethal.sum()) * 48
        assert "goal_heading" in res.stats["reason"]
    res = plan_steering_lattice(
        scn.grid, scn.start, scn.goal, OPTIMAL(), heading=scn.heading, goal_heading=scn.goal_heading
    )
    assert res.status is Status.EXACT
    check_drivable(scn.grid, res, scn.start, scn.goal, scn.heading)
    assert res.stats["goal_heading_error_deg"] <= 10.0 + EPS
    assert res.path.xy[:, 0].min() < 12.0 or res.path.xy[:, 0].max() > 29.0


def test_u_turn_without_goal_heading_drives_a_loop():
    scn = load_scenario("u-turn")
    res = plan_steering_lattice(scn.grid, scn.start, scn.goal, OPTIMAL(), heading=scn.heading)
    assert res.status is Status.EXACT
    check_drivable(scn.grid, res, scn.start, scn.goal, scn.heading)
    xy = res.path.xy
    # Round an end of the wall (cells x 12..28 on row 20): a real loop, not a hairpin through it.
    assert xy[:, 0].min() < 12.0 or xy[:, 0].max() > 29.0
    assert xy[:, 1].min() < 20.0 < xy[-1, 1]
    # From facing south to arriving north of the wall: well over 180 deg of turning in total.
    assert heading_changes_deg(res, scn.heading).sum() > 180.0


def test_u_turn_wide_goal_heading_tolerance_found():
    scn = load_scenario("u-turn")
    opts = OPTIMAL(goal_heading_tolerance_deg=60.0)
    res = plan_steering_lattice(
        scn.grid, scn.start, scn.goal, opts, heading=scn.heading, goal_heading=scn.goal_heading
    )
    assert res.status is Status.EXACT
    check_drivable(scn.grid, res, scn.start, scn.goal, scn.heading)
    assert res.stats["goal_heading_error_deg"] <= 60.0 + EPS


# ---------------------------------------------------------------------------- invariants
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_random_maps_steps_within_limit(seed):
    rng = np.random.default_rng(100 + seed)
    c = random_map(seed, shape=(20, 24), density=0.08, clear=6)
    grid = GridMap(c, resolution=0.5, origin=(3.0, -2.0))
    start = grid.grid_to_world((2.3 + rng.random(), 2.2 + rng.random()))
    goal = grid.grid_to_world((20.0 + rng.random(), 16.0 + rng.random()))
    heading = float(rng.uniform(-0.8, 2.4))  # not straight into the map's corner
    # delta >= 3 and a limit >= 20 deg: the lattice can turn from every heading (atan(1/3) = 18.4).
    limit = float(rng.choice([20.0, 22.5, 30.0]))
    opts = OPTIMAL(delta=int(rng.integers(3, 7)), max_heading_change_deg=limit)
    res = plan_steering_lattice(grid, start, goal, opts, heading=heading)
    assert res.status is Status.EXACT
    check_drivable(grid, res, start, goal, heading, limit_deg=limit)


@pytest.mark.parametrize("goal_heading", [0.0, 2.0, -2.5])
def test_goal_heading_tolerance(goal_heading):
    grid = GridMap(np.ones((30, 30)))
    start, goal = (5.2, 5.7), (20.4, 21.1)
    opts = OPTIMAL(goal_heading_tolerance_deg=8.0)
    res = plan_steering_lattice(grid, start, goal, opts, heading=1.0, goal_heading=goal_heading)
    assert res.status is Status.EXACT
    check_drivable(grid, res, start, goal, 1.0)
    err = math.degrees(abs(float(wrap(step_headings(res)[-1] - goal_heading))))
    assert err <= 8.0 + EPS
    assert res.stats["goal_heading_error_deg"] == pytest.approx(err)


def test_no_path_when_goal_walled_off():
    c = np.ones((16, 16))
    c[8:13, 8] = c[8:13, 12] = c[8, 8:13] = c[12, 8:13] = np.inf
    grid = GridMap(c)
    res = plan_steering_lattice(grid, (2.5, 2.5), (10.5, 10.5), heading=0.0)
    assert res.status is Status.NO_PATH and res.path is None and res.expansions > 0
    # A gap in the wall that a car can use: found again.
    c[12, 10] = 1.0
    c2 = c.copy()
    c2[12, 9:12] = 1.0
    res = plan_steering_lattice(GridMap(c2), (2.5, 14.5), (10.5, 10.5), OPTIMAL(), heading=0.0)
    assert res.status is Status.EXACT


def test_diagonal_gap_between_lethal_cells_is_not_crossed():
    """Two diagonally touching lethal cells form a wall: no step, and no turn at the shared corner,
    crosses it (the result's path_cost would be inf otherwise)."""
    c = np.ones((12, 12))
    for k in range(12):
        c[k, 11 - k] = np.inf  # an anti-diagonal wall of corner-touching cells
    grid = GridMap(c)
    res = plan_steering_lattice(
        grid, (1.0, 1.0), (10.5, 10.5), SteeringLatticeOptions(delta=2), heading=0.78
    )
    assert res.status is Status.NO_PATH


def test_open_map_length_near_dubins():
    """Uniform field, start facing north, goal to the east: the length lies between the chord and
    a few % over the Dubins-like bound (turning circle of the implied 2.56-cell radius, then a
    tangent line to the goal)."""
    grid = GridMap(np.ones((40, 60)))
    start, goal, heading = (10.0, 10.0), (40.0, 12.0), math.pi / 2
    opts = OPTIMAL(turn_penalty_per_rad=0.0)
    res = plan_steering_lattice(grid, start, goal, opts, heading=heading)
    assert res.status is Status.EXACT
    check_drivable(grid, res, start, goal, heading)
    r = 1.0 / (2.0 * math.sin(math.radians(22.5) / 2.0))
    assert res.stats["min_turn_radius_m"] == pytest.approx(r)
    # Arc on a turning circle, then the straight line to the goal leaving it tangentially: the
    # shortest curvature-bounded path to a point outside both circles (Dubins 1957, free final
    # heading), with the better of the two turning directions.
    best = math.inf
    for side in (-1.0, 1.0):  # -1: right turn (clockwise), +1: left turn (counter-clockwise)
        cx, cy = start[0] - side * r, start[1]  # heading north: the centre is east or west
        a0 = math.pi if side < 0 else 0.0  # the start's angle seen from the centre
        beta = math.atan2(goal[1] - cy, goal[0] - cx)
        d = math.hypot(goal[0] - cx, goal[1] - cy)
        theta = beta - side * math.acos(r / d)  # the tangent point
        swept = (side * (theta - a0)) % (2.0 * math.pi)
        best = min(best, r * swept + math.sqrt(d * d - r * r))
    dubins = best
    chord = math.dist(start, goal)
    assert chord - 0.5 <= res.length <= 1.04 * dubins


def test_turn_penalty_reduces_turning():
    scn = load_scenario("seed-field")
    free = plan_steering_lattice(
        scn.grid,
        scn.start,
        scn.goal,
        SteeringLatticeOptions(turn_penalty_per_rad=0.0),
        heading=scn.heading,
    )
    stiff = plan_steering_lattice(
        scn.grid,
        scn.start,
        scn.goal,
        SteeringLatticeOptions(turn_penalty_per_rad=50.0),
        heading=scn.heading,
    )
    for res in (free, stiff):
        check_drivable(scn.grid, res, scn.start, scn.goal, scn.heading)
    t_free = heading_changes_deg(free, scn.heading)
    t_stiff = heading_changes_deg(stiff, scn.heading)
    assert (t_stiff > 1e-9).sum() < (t_free > 1e-9).sum()
    assert t_stiff.sum() < t_free.sum()
    # Without penalties the objective is the line integral itself; it buys a cheaper line.
    assert free.stats["objective"] == pytest.approx(free.cost, rel=1e-9)
    assert free.cost < stiff.cost


def test_vehicle_derived_limit_and_uniform_bins():
    grid = GridMap(np.ones((30, 30)), resolution=0.5)
    car = Vehicle()
    opts = OPTIMAL(max_heading_change_deg=None, n_heading_bins=36)
    res = plan_steering_lattice(
        grid, (2.0, 2.0), (12.0, 3.0), opts, heading=math.pi / 2, vehicle=car
    )
    lim = heading_change_limit_deg(car.min_turn_radius, 0.5)
    assert res.stats["max_heading_change_deg"] == pytest.approx(lim)
    assert res.stats["n_heading_bins"] == 36
    assert res.status is Status.EXACT
    check_drivable(grid, res, (2.0, 2.0), (12.0, 3.0), math.pi / 2, limit_deg=lim)
    # The turning radius of every step stays at or above the vehicle's.
    assert res.stats["min_turn_radius_m"] >= car.min_turn_radius * 0.5 - 1e-9


def test_start_inside_goal_disc():
    grid = GridMap(np.ones((5, 5)))
    res = plan_steering_lattice(grid, (2.5, 2.5), (2.7, 2.6), OPTIMAL(), heading=0.3)
    assert res.status is Status.EXACT and len(res.path) == 1 and res.cost == 0.0
    # With a goal heading the start heading does not match, a step (a loop) is needed.
    big = GridMap(np.ones((20, 20)))
    res = plan_steering_lattice(
        big, (10.0, 10.0), (10.2, 10.1), OPTIMAL(), heading=0.0, goal_heading=math.pi
    )
    assert res.status is Status.EXACT and len(res.path) > 8
    check_drivable(big, res, (10.0, 10.0), (10.2, 10.1), 0.0)


def test_limits_timeout():
    scn = load_scenario("seed-field")
    res = plan_steering_lattice(
        scn.grid,
        scn.start,
        scn.goal,
        SteeringLatticeOptions(max_expansions=500),
        heading=scn.heading,
    )
    assert (
        res.status is Status.TIMEOUT
        and res.expansions == 500
        and res.stats["limit"] == "max_expansions"
    )
    assert np.allclose(res.path.xy[0], scn.start)
    assert heading_changes_deg(res, scn.heading).max() <= 22.5 + EPS
    res = plan_steering_lattice(
        scn.grid, scn.start, scn.goal, OPTIMAL(max_time_s=1e-4), heading=scn.heading
    )
    assert res.status in (Status.TIMEOUT, Status.EXACT)


# ---------------------------------------------------------------------------- the oracle
@pytest.mark.parametrize(
    "seed,delta,penalty,goal_heading",
    [
        (1, 3, 0.0, None),
        (4, 3, 1.0, None),
        (1, 4, 0.5, 0.3),
        (6, 5, 0.0, 0.9),
        (8, 4, 2.0, None),
        (9, 6, 0.3, 1.2),
    ],
)
def test_agrees_with_reference(seed, delta, penalty, goal_heading):
    c = random_map(seed, shape=(12, 14), density=0.1)
    grid = GridMap(c)
    start, goal, heading = (1.3, 1.6), (12.4, 10.5), 0.4
    opts = OPTIMAL(
        delta=delta,
        turn_penalty_per_rad=penalty,
        goal_heading_tolerance_deg=12.0,
        heuristic="euclidean",
    )
    res = plan_steering_lattice(grid, start, goal, opts, heading=heading, goal_heading=goal_heading)
    ref, ref_path = reference_steering_lattice(
        c,
        start,
        goal,
        heading,
        delta=delta,
        turn_penalty_per_rad=penalty,
        goal_heading=goal_heading,
        goal_heading_tolerance_deg=12.0,
    )
    assert ref_path is not None  # these cases have a drivable path (NO_PATH is tested elsewhere)
    assert res.status is Status.EXACT
    assert res.stats["objective"] == pytest.approx(ref, rel=1e-9)
    assert np.allclose(res.path.xy, np.array(ref_path), atol=1e-9)


def test_reference_with_kernel_segment_on_uniform_obstacles():
    c = np.ones((10, 12))
    c[3:7, 5] = np.inf
    c[6, 5:9] = np.inf
    start, goal = (1.5, 4.5), (10.5, 4.5)
    res = plan_steering_lattice(
        GridMap(c), start, goal, OPTIMAL(delta=3, heuristic="euclidean"), heading=0.0
    )
    ref, _ = reference_steering_lattice(
        c,
        start,
        goal,
        0.0,
        delta=3,
        turn_penalty_per_rad=turn_penalty_from_steering_weight(15.0),
        segment=segment_cost,
    )
    assert res.status is Status.EXACT
    assert res.stats["objective"] == pytest.approx(ref, rel=1e-9)


def test_no_jit_subprocess_matches():
    code = (
        "import json, numpy as np\n"
        "from terrapath.maps.grid import GridMap\n"
        "from terrapath.search.steering_lattice import plan_steering_lattice, SteeringLatticeOptions\n"
        "c = np.ones((10, 12)); c[3:7, 5] = np.inf\n"
        "r = plan_steering_lattice(GridMap(c), (1.5, 2.5), (10.5, 7.5), SteeringLatticeOptions.optimal(delta=3),"
        " heading=0.3)\n"
        "print(json.dumps([r.status.value, r.stats['objective'], r.path.xy.tolist()]))\n"
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    status, objective, xy = json.loads(out.stdout.strip().splitlines()[-1])
    c = np.ones((10, 12))
    c[3:7, 5] = np.inf
    res = plan_steering_lattice(GridMap(c), (1.5, 2.5), (10.5, 7.5), OPTIMAL(delta=3), heading=0.3)
    assert status == res.status.value == "exact"
    assert objective == pytest.approx(res.stats["objective"], rel=1e-12)
    assert np.allclose(xy, res.path.xy)


# ---------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "field,value",
    [
        ("delta", 0),
        ("delta", 2.5),
        ("max_heading_change_deg", 0.0),
        ("max_heading_change_deg", 181.0),
        ("turn_penalty_per_rad", -1.0),
        ("heuristic_weight", 0.5),
        ("n_heading_bins", 0),
        ("goal_tolerance_cells", 0.0),
        ("goal_heading_tolerance_deg", -1.0),
        ("max_expansions", 0),
        ("max_time_s", 0.0),
        ("heuristic", "octile"),
    ],
)
def test_bad_options_name_the_field(field, value):
    with pytest.raises(InvalidParameter, match=field):
        SteeringLatticeOptions(**{field: value})


def test_bad_endpoints():
    c = np.ones((6, 6))
    c[1, 1] = np.inf
    grid = GridMap(c)
    with pytest.raises(StartBlocked):
        plan_steering_lattice(grid, (1.5, 1.5), (4.5, 4.5))
    with pytest.raises(GoalBlocked):
        plan_steering_lattice(grid, (4.5, 4.5), (1.5, 1.5))
    with pytest.raises(OutOfBounds):
        plan_steering_lattice(grid, (-1.0, 1.5), (4.5, 4.5))
    with pytest.raises(InvalidParameter, match="heading"):  # plan() checks headings once
        planner.plan(grid, (4.5, 4.5), (2.5, 2.5), method="steering-lattice", heading=math.nan)
    with pytest.raises(InvalidParameter, match="options"):
        plan_steering_lattice(grid, (4.5, 4.5), (2.5, 2.5), {"delta": 2})


# ---------------------------------------------------------------------------- cost-to-go heuristic
def _fields(c, goal, tol=0.5):
    return lattice_heuristic_fields(np.asarray(c, dtype=float), float(goal[0]), float(goal[1]), tol)


def _random_point(rng, nx, ny):
    """A point in cell units, often on a grid line or a corner (where the lattice lands too)."""
    x, y = rng.uniform(0.0, nx), rng.uniform(0.0, ny)
    k = rng.integers(4)
    if k == 1:
        x = float(np.floor(x))
    elif k == 2:
        y = float(np.floor(y))
    elif k == 3:
        x, y = float(np.floor(x)), float(np.floor(y))
    return x, y


@pytest.mark.parametrize("seed", range(6))
def test_cost_to_go_bound_is_consistent_along_segments(seed):
    """h(p) - h(q) <= the exact line integral of every free segment p-q (the lattice's steps and
    longer ones), h <= 0 on the goal disc: the proof's claim, checked on random maps."""
    rng = np.random.default_rng(seed)
    c = random_map(seed, shape=(12, 15), density=0.15)
    ny, nx = c.shape
    goal = (12.7, 10.4)
    fa, fbc, fbm = _fields(c, goal)
    checked = 0
    for _ in range(3000):
        px, py = _random_point(rng, nx, ny)
        if rng.random() < 0.5:
            a, b = lattice_directions(6)[0][rng.integers(48)] / 6.0  # one lattice step
        else:
            a, b = rng.uniform(-3.0, 3.0, 2)
        qx, qy = px + a, py + b
        seg = segment_cost(c, px, py, qx, qy)
        if not math.isfinite(seg):
            continue
        hp = lattice_heuristic_at(fa, fbc, fbm, px, py)
        hq = lattice_heuristic_at(fa, fbc, fbm, qx, qy)
        assert math.isfinite(hp) == math.isfinite(hq)
        if math.isfinite(hp):
            assert hp - hq <= seg + 1e-9
            checked += 1
    assert checked > 500
    for _ in range(200):
        r, t = 0.5 * math.sqrt(rng.random()), rng.uniform(0, 2 * math.pi)
        assert (
            lattice_heuristic_at(fa, fbc, fbm, goal[0] + r * math.cos(t), goal[1] + r * math.sin(t))
            <= 0.0
        )


def test_cost_to_go_bound_uniform_field_ratio():
    """In a uniform field the bound lies between cos(22.5 deg) and 1 x the true cost, in every direction."""
    c = np.full((41, 41), 2.0)
    goal = (20.5, 20.5)
    fa, fbc, fbm = _fields(c, goal, tol=0.5)
    for t in np.linspace(0.0, 2 * math.pi, 73):
        for r in (6.0, 15.0):
            x, y = goal[0] + r * math.cos(t), goal[1] + r * math.sin(t)
            h = lattice_heuristic_at(fa, fbc, fbm, x, y)
            true = 2.0 * (r - 0.5)
            assert h <= true + 1e-9
            # The seed covers whole cells around the disc (up to 1.5 cells from the goal).
            assert h >= math.cos(math.radians(22.5)) * 2.0 * (r - 1.5 * math.sqrt(2.0)) - 1e-9


def test_turn_bound_consistent_and_zero_in_disc():
    rng = np.random.default_rng(3)
    off, heading, _ = lattice_directions(6)
    g = np.array([5.0, 4.0])
    for _ in range(4000):
        p = rng.uniform(-6.0, 16.0, 2)
        th0 = rng.uniform(-math.pi, math.pi)
        k = rng.integers(48)
        q = p + off[k] / 6.0
        turn = abs(float(wrap(heading[k] - th0)))
        ep, eq = g - p, g - q
        bp = turn_bound(ep[0], ep[1], float(np.hypot(*ep)), th0, 0.5, 1.0)
        bq = turn_bound(eq[0], eq[1], float(np.hypot(*eq)), heading[k], 0.5, 1.0)
        assert bp <= turn + bq + 1e-12
    assert turn_bound(0.1, 0.2, math.hypot(0.1, 0.2), 3.0, 0.5, 1.0) == 0.0
    # Facing away from a far goal: almost pi to turn.
    assert turn_bound(100.0, 0.0, 100.0, math.pi - 1e-12, 0.5, 2.0) == pytest.approx(
        2.0 * (math.pi - math.asin(0.005))
    )


@pytest.mark.parametrize("seed", range(8))
def test_cost_to_go_bound_below_lattice_optimum(seed):
    """The bound at the start (line integral + turns) never exceeds the objective the w = 1
    searches find from random start poses (with either heuristic: the one state kept per
    (cell, heading) bucket depends on the expansion order, so their optima may differ)."""
    rng = np.random.default_rng(50 + seed)
    c = random_map(seed, shape=(14, 16), density=0.1)
    grid = GridMap(c)
    goal = (14.4, 12.5)
    for _ in range(3):
        start = (float(rng.uniform(0.5, 3.0)), float(rng.uniform(0.5, 3.0)))
        heading = float(rng.uniform(-math.pi, math.pi))
        pen = float(rng.choice([0.0, 1.0, 3.0]))
        eu = plan_steering_lattice(
            grid,
            start,
            goal,
            OPTIMAL(heuristic="euclidean", turn_penalty_per_rad=pen),
            heading=heading,
        )
        ctg = plan_steering_lattice(
            grid, start, goal, OPTIMAL(turn_penalty_per_rad=pen), heading=heading
        )
        assert (eu.path is None) == (ctg.path is None)
        if eu.path is None:
            continue
        assert ctg.stats["heuristic_at_start"] <= eu.stats["objective"] + 1e-9
        assert ctg.stats["heuristic_at_start"] <= ctg.stats["objective"] + 1e-9
        bound = lattice_cost_to_go_bound(grid, goal, start)
        assert bound.shape == () and bound <= ctg.stats["heuristic_at_start"] + 1e-12


@pytest.mark.parametrize(
    "seed,delta,penalty,goal_heading", [(1, 3, 0.0, None), (4, 4, 1.0, 0.3), (9, 6, 0.3, None)]
)
def test_cost_to_go_agrees_with_reference(seed, delta, penalty, goal_heading):
    """The kernel's cost-to-go search is the oracle's search with the same heuristic."""
    c = random_map(seed, shape=(12, 14), density=0.1)
    grid = GridMap(c)
    start, goal, heading = (1.3, 1.6), (12.4, 10.5), 0.4
    fa, fbc, fbm = _fields(c, goal)
    off, theta, _ = lattice_directions(delta)
    heading_of = {(int(a), int(b)): float(t) for (a, b), t in zip(off, theta, strict=True)}
    start_yaw = float(wrap(heading))

    def h(x, y, step):
        ex, ey = goal[0] - x, goal[1] - y
        dist = math.sqrt(ex * ex + ey * ey)
        yaw = start_yaw if step is None else heading_of[step]
        hf = lattice_heuristic_at(fa, fbc, fbm, x, y) + turn_bound(ex, ey, dist, yaw, 0.5, penalty)
        return max(grid.min_cost * max(dist - 0.5, 0.0), hf)

    opts = OPTIMAL(delta=delta, turn_penalty_per_rad=penalty, goal_heading_tolerance_deg=12.0)
    res = plan_steering_lattice(grid, start, goal, opts, heading=heading, goal_heading=goal_heading)
    ref, ref_path = reference_steering_lattice(
        c,
        start,
        goal,
        heading,
        delta=delta,
        turn_penalty_per_rad=penalty,
        goal_heading=goal_heading,
        goal_heading_tolerance_deg=12.0,
        heuristic=h,
    )
    assert ref_path is not None and res.status is Status.EXACT
    assert res.stats["objective"] == pytest.approx(ref, rel=1e-9)
    assert np.allclose(res.path.xy, np.array(ref_path), atol=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_weighted_default_within_its_bound(seed):
    rng = np.random.default_rng(seed)
    c = random_map(seed, shape=(30, 34), density=0.06, clear=5)
    grid = GridMap(c)
    start, goal = (
        (2.0 + rng.random(), 2.0 + rng.random()),
        (31.0 + rng.random(), 27.0 + rng.random()),
    )
    heading = float(rng.uniform(-1.0, 2.0))
    w = plan_steering_lattice(grid, start, goal, heading=heading)
    best = plan_steering_lattice(grid, start, goal, OPTIMAL(), heading=heading)
    assert w.status is Status.APPROXIMATE and best.status is Status.EXACT
    check_drivable(grid, w, start, goal, heading)
    assert w.stats["objective"] <= 1.4 * best.stats["objective"] + 1e-9
    assert w.expansions < best.expansions


def test_cost_to_go_prunes_an_unreachable_goal():
    c = np.ones((30, 30))
    c[18:27, 18] = c[18:27, 26] = c[18, 18:27] = c[26, 18:27] = np.inf
    grid = GridMap(c)
    assert (
        lattice_cost_to_go_bound(grid, (22.5, 22.5), [(2.5, 2.5), (22.0, 21.0)]).tolist()[0]
        == math.inf
    )
    res = plan_steering_lattice(grid, (2.5, 2.5), (22.5, 22.5), heading=0.0)
    eu = plan_steering_lattice(
        grid, (2.5, 2.5), (22.5, 22.5), OPTIMAL(heuristic="euclidean"), heading=0.0
    )
    assert res.status is Status.NO_PATH and eu.status is Status.NO_PATH
    assert res.expansions == 1 < eu.expansions
