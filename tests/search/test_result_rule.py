"""The rule of every status but no_path / timeout, checked by ``tp.plan`` for every method: the
path starts at the start and ends at the goal (or at their cells' centres, or within the method's
reported goal tolerance). A result that breaks it is raised as a bug, never returned."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import terrapath as tp
from terrapath.errors import InvalidParameter
from terrapath.path.path import Path
from terrapath.search._common import check_reaches
from terrapath.search.result import Status

GRID = tp.GridMap(np.ones((40, 40)), resolution=0.5, origin=(-3.0, 7.0))
START, GOAL = (-1.7, 8.1), (14.2, 24.7)


@pytest.mark.parametrize("method", tp.available_methods())
def test_every_method_reaches_what_it_says(method):
    res = tp.plan(GRID, START, GOAL, method=method)
    assert res.status in (Status.EXACT, Status.APPROXIMATE)
    check_reaches(res, GRID, START, GOAL)  # plan already did; the rule holds as returned


def _with_end(res, end):
    xy = np.array(res.path.xy, dtype=float)
    xy[-1] = end
    return dataclasses.replace(res, path=Path.from_xy(xy))


def test_a_path_that_stops_short_is_a_bug_not_a_success():
    res = tp.plan(GRID, START, GOAL, method="theta-star")
    short = _with_end(res, (GOAL[0] - 1.0, GOAL[1]))
    with pytest.raises(RuntimeError, match="bug in terrapath"):
        check_reaches(short, GRID, START, GOAL)
    # the centre of the goal's cell is a valid end (grid A* snaps), a point beside it is not
    centre = GRID.cell_center(*GRID.world_to_cell(*GOAL))
    check_reaches(_with_end(res, centre), GRID, START, GOAL)
    with pytest.raises(RuntimeError):
        check_reaches(_with_end(res, (centre[0] + 0.01, centre[1])), GRID, START, GOAL)


def test_the_goal_tolerance_of_a_car_like_method_is_the_one_it_reports():
    res = tp.plan(GRID, START, GOAL, method="steering-lattice")
    tol = res.stats["goal_tolerance_m"]
    assert tol > 0
    far = _with_end(res, (GOAL[0] + 1.5 * tol, GOAL[1]))
    with pytest.raises(RuntimeError):
        check_reaches(far, GRID, START, GOAL)


@pytest.mark.parametrize("bad", [("1", "2"), "12", (b"1", 2.0)])
def test_a_start_given_as_strings_is_refused(bad):
    with pytest.raises(InvalidParameter, match="start: must be a pair"):
        tp.plan(GRID, bad, GOAL)
