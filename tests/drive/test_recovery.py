"""Recovery when the vehicle cannot go on from where it stands (back up, then re-plan).

A car-like method searches from the vehicle's heading: stopped close in front of a wall seen
late it has no forward way, although the goal is still connected to the vehicle on the planning
map. The drive then backs up and re-plans with the same method instead of ending
``unreachable``; a goal that is really closed off still ends at once.
"""

from __future__ import annotations

import pytest

from terrapath.drive.recovery import RecoveryBudget, goal_connected
from terrapath.drive.simulator import drive
from terrapath.scenarios import scenario_from_dict


def _walled(gap: bool):
    """A 70 x 24 m corridor; a hidden wall at x = 14 m from y = 0 to 18 m (a gap above it),
    or across the whole corridor."""
    half = 9.0 if gap else 12.0
    return scenario_from_dict(
        {
            "map": {"size_m": [70, 24], "terrain": {"uniform": 1.0}},
            "start": {"x": 5.5, "y": 12.5, "heading_deg": 0},
            "goal": {"x": 64.5, "y": 12.5},
            "hidden_obstacles": [
                {
                    "shape": "line",
                    "center": [14.0, half],
                    "half_length": half,
                    "orientation": "vertical",
                }
            ],
        }
    )


@pytest.mark.parametrize("method", ["hybrid-astar", "steering-lattice"])
def test_car_like_replan_facing_a_wall_backs_up_and_goes_on(method):
    # Seen 3 m ahead the wall stops the vehicle where no forward arc clears it.
    log = drive(
        _walled(gap=True), replanner="full", method=method, threaded=False, sensor={"range_m": 3.0}
    )
    kinds = [e["kind"] for e in log.events]
    assert log.outcome == "reached", (log.outcome, log.reason)
    assert log.collisions == 0
    assert "replan-failed-recovery" in kinds and "recovery" in kinds
    assert {r.method for r in log.replans} == {method}  # no other method stood in


def test_car_like_closed_goal_ends_after_bounded_recoveries():
    # The wall is seen only in part, so backing up (and looking again) is worth it, but only
    # max_recoveries times in a row; then the drive ends with the re-plan's reason.
    log = drive(_walled(gap=False), replanner="full", method="hybrid-astar", threaded=False)
    kinds = [e["kind"] for e in log.events]
    assert log.outcome == "unreachable" and "no path" in log.reason
    assert kinds.count("recovery") <= 5 and "recovery-exhausted" in kinds
    assert log.collisions == 0


def test_recovery_budget_is_per_place():
    # A pocket needs several back-ups in a row; recoveries far back on the route do not count.
    b = RecoveryBudget(2, reset_after_m=5.0)
    b.take()
    b.drove_forward(20.0)  # drove on: a new place
    assert b.take() == 1 and b.take() == 2 and not b.available()
    b.drove_forward(1.0)
    assert not b.available() and b.total == 3


def test_goal_connected_ignores_heading_but_not_walls():
    scn = _walled(gap=False)
    assert goal_connected(scn.grid, scn.start, scn.goal)
    import numpy as np

    cost = np.array(scn.grid.cost)
    cost[:, 14] = np.inf
    assert not goal_connected(scn.grid.with_cost(cost), scn.start, scn.goal)
