"""The drive's path check (find_blocked) uses the blocking rule of path_cost.

A path the planner returns as finite on the planning map must not be "blocked" when the drive
checks it; before, a Field D* path along a cell edge beside a lethal row was, and the local
re-planner returned the same path again and again until the drive gave up.
"""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
import pytest

import terrapath as tp
from terrapath.drive.replan import PlanningMap, find_blocked
from terrapath.drive.tracker import TrackPath
from terrapath.maps.grid import GridMap
from terrapath.path.metrics import first_blocked, path_cost

FULL = os.environ.get("TERRAPATH_FULL") == "1"


def _row_map() -> tuple[GridMap, PlanningMap]:
    cost = np.full((20, 30), 1.5)
    cost[10, 5:25] = np.inf  # a lethal row, y in [10, 11)
    grid = GridMap(cost)
    return grid, PlanningMap(grid, cost, 0.0, (28.5, 2.5))


@pytest.mark.parametrize("y", [10.0, 11.0])
def test_a_path_along_the_edge_beside_a_lethal_row_is_not_blocked(y):
    grid, pm = _row_map()
    path = TrackPath([[0.5, y], [29.5, y]], 1.0)  # densified to 1 m nodes, all on the edge
    assert math.isfinite(path_cost(pm.grid(), path.xy))
    known = np.isinf(pm.known)
    for lethal in (pm.cost, pm.lethal):  # planning costs or the lethal mask
        assert find_blocked(path, 0.0, lethal, grid, known, (0.5, y), 1.0) is None
    # One step into the row and it is blocked, from the column where the row begins.
    got = find_blocked(TrackPath([[0.5, 10.5], [29.5, 10.5]], 1.0), 0.0, pm.cost, grid, known,
                       (0.5, 10.5), 1.0)  # fmt: skip
    assert got == pytest.approx((4.5, 24.5))


def test_find_blocked_is_first_blocked_with_the_start_exempt():
    # A lethal cell with inflation 1.2 m around it; the vehicle stands inside the inflated ring.
    cost = np.ones((20, 20))
    cost[10, 10] = np.inf
    grid = GridMap(cost)
    pm = PlanningMap(grid, cost, 1.2, (18.5, 18.5))
    known = np.isinf(pm.known)
    path = TrackPath([[10.5, 11.7], [18.5, 11.7]], 1.0)  # starts in the ring, north of the cell
    assert first_blocked(grid, path.xy, cost=pm.cost) == pytest.approx((0.0, 1.5))  # the ring
    # Around the vehicle the known-free cells count as free, as for planning (grid_from): the
    # cells whose centre lies within the radius.
    assert find_blocked(path, 0.0, pm.cost, grid, known, (10.5, 11.7), 1.2 + 1.0) is None
    assert find_blocked(path, 0.0, pm.cost, grid, known, (9.0, 11.7), 2.2) == pytest.approx(
        (0.5, 1.5)
    )  # from further back, cell (11, 11) is not exempt
    # The exemption covers known-free cells only: through the obstacle itself stays blocked.
    through = TrackPath([[9.5, 10.5], [18.5, 10.5]], 1.0)
    got = find_blocked(through, 0.0, pm.cost, grid, known, (9.5, 10.5), 2.2)
    assert got is not None and got[0] == pytest.approx(0.5)


@pytest.mark.parametrize("seed", range(5) if FULL else [0])
def test_field_dstar_local_drive_does_not_replan_the_same_path_forever(seed):
    # The case: field-dstar with the local re-planner on seed-field-hidden (animal on).
    log = tp.drive(
        "seed-field-hidden", replanner="local", seed=seed, method="field-dstar", threaded=False
    )
    assert log.outcome == "reached", log
    assert len(log.replans) <= 60
    assert all(r.method == "field-dstar" for r in log.replans)


@pytest.mark.skipif(not FULL, reason="TERRAPATH_FULL=1: with the obstacle roulette, 10 seeds")
@pytest.mark.parametrize("seed", range(10))
def test_field_dstar_local_drive_with_the_roulette(seed):
    # Without the animal, so that only the path check and the re-planner are under test here.
    scn = dataclasses.replace(tp.load_scenario("seed-field-hidden"), moving_obstacles=())
    log = tp.drive(
        scn, replanner="local", seed=seed, method="field-dstar", threaded=False,
        roulette={"chance": 40},
    )  # fmt: skip
    assert log.outcome == "reached", log
    assert len(log.replans) <= 80
