"""Re-planning never loops, the local section keeps its time budget, and failures are typed.

A re-plan whose path the path checker rejects (or a local section that comes back as the one it
replaces) falls back to a full re-plan, then stops the drive within ``ReplanOptions.max_tries``
with failure kind ``replan-loop``; the log says why at each step.
"""

from __future__ import annotations

import numpy as np
import pytest

import terrapath.drive.replan as replan_mod
from terrapath.drive.failure import FailureKind, ReplanFailure
from terrapath.drive.log import DriveLog
from terrapath.drive.options import ReplanOptions
from terrapath.drive.replan import LocalReplanner, PlanningMap, ReplanJob, find_blocked
from terrapath.drive.simulator import drive
from terrapath.drive.tracker import TrackPath
from terrapath.errors import InvalidParameter
from terrapath.maps.obstacles import RectangleObstacle
from terrapath.scenarios import scenario_from_dict


def _scenario(**extra):
    return scenario_from_dict(
        {
            "map": {"size_m": [60, 30], "terrain": {"uniform": 1.0}},
            "hidden_obstacles": [{"shape": "rectangle", "center": [30, 15.5], "size": 4}],
            "start": {"x": 2.5, "y": 15.5},
            "goal": {"x": 57.5, "y": 15.5},
            **extra,
        }
    )


@pytest.fixture
def blind_planner(monkeypatch):
    """Every planning query of the re-planners ignores lethal cells: each path it returns runs
    straight through the hidden obstacle once that is known, so re-planning can never help."""
    real = replan_mod.plan

    def blind(grid, *args, **kwargs):
        return real(grid.with_cost(np.where(np.isinf(grid.cost), 1.0, grid.cost)), *args, **kwargs)

    monkeypatch.setattr(replan_mod, "plan", blind)


@pytest.mark.parametrize("replanner", ["local", "full"])
def test_rejected_paths_end_the_drive_within_max_tries(blind_planner, replanner):
    log = drive(_scenario(), replanner=replanner, threaded=False, replan={"max_tries": 3})
    assert log.outcome == "unreachable"
    assert log.failure is not None and log.failure.kind is FailureKind.REPLAN_LOOP
    assert log.reason == log.failure.message and "3 re-plans in a row" in log.reason
    assert log.collisions == 0
    # bounded: the three rejected tries, nothing like the max_replans cap
    assert len(log.replans) == 3
    assert [r.failure_kind for r in log.replans] == ["rejected"] * 3
    rejected = [e for e in log.events if e["kind"] == "replan-rejected"]
    assert [e["tries"] for e in rejected] == [1, 2, 3]
    assert log.events[-1]["kind"] == "unreachable"
    assert log.events[-1]["failure_kind"] == "replan-loop"
    # after the first rejection the tries are full re-plans ("retry")
    assert all(r.reason == "retry" for r in log.replans[1:])
    if replanner == "local":
        # the local section came back blocked (or as the old one): it fell back to a full
        # re-plan of the same method, and the record and an event say why
        first = log.replans[0]
        assert first.fallback == "full" and first.method == "astar"
        assert first.fallback_kind in ("rejected", "repeated")
        assert any(e["kind"] == "replan-fallback" for e in log.events)


def test_max_tries_is_a_declared_option():
    assert ReplanOptions().max_tries == 3
    with pytest.raises(InvalidParameter, match=r"max_tries: .*\[1, 50\].*0"):
        ReplanOptions(max_tries=0)
    with pytest.raises(InvalidParameter, match="max_time_s"):
        ReplanOptions(max_time_s=0.0)


def _local(scn, **opts):
    pm = PlanningMap(scn.grid, scn.grid.cost, 0.77, scn.goal)
    mask = RectangleObstacle((30.0, 15.5), 4.0).rasterize(pm.geometry)
    iy, ix = np.nonzero(mask)
    pm.apply(np.stack([ix, iy], axis=-1), np.full(len(ix), np.inf))
    path = TrackPath([[2.5, 15.5], [57.5, 15.5]], 1.0)
    pose = (10.0, 15.5, 0.0)
    blocked = find_blocked(path, 7.5, pm.cost, pm.geometry, np.isinf(pm.known), pose[:2], 1.77)
    job = ReplanJob("blocked", pose, path, 7.5, blocked, pm.snapshot())
    return LocalReplanner(scn, pm, ReplanOptions(**opts)), job


def test_a_repeated_local_section_falls_back_to_a_full_replan(blind_planner):
    lp, job = _local(_scenario())
    out = lp.replan(job)
    assert out.fallback == "full" and out.fallback_failure is not None
    assert out.fallback_failure.kind in (FailureKind.REPEATED, FailureKind.REJECTED)
    assert out.fallback_reason.startswith("local section: ")


def test_a_local_section_that_runs_out_of_budget_falls_back(monkeypatch):
    lp, job = _local(_scenario())
    seen = []
    real = lp._query

    def query(grid, start, goal, heading, goal_heading, max_time_s=None):
        seen.append(max_time_s)
        if len(seen) == 1:  # the section: as if its search hit the budget
            return None, ReplanFailure(FailureKind.BUDGET, "section: timeout", start)
        return real(grid, start, goal, heading, goal_heading, max_time_s)

    monkeypatch.setattr(lp, "_query", query)
    out = lp.replan(job)
    assert seen[0] == pytest.approx(0.25)  # half of ReplanOptions.max_time_s = 0.5
    assert seen[1] is None  # the full re-plan it falls back to has no budget of its own
    assert out.xy is not None and out.method == "astar"
    assert out.fallback == "full" and out.fallback_failure.kind is FailureKind.BUDGET


def test_the_local_section_is_accepted_when_it_goes_round():
    lp, job = _local(_scenario())
    out = lp.replan(job)
    assert out.xy is not None and out.fallback == "" and out.failure is None


def test_failure_kinds_round_trip_through_jsonl(blind_planner, tmp_path):
    log = drive(_scenario(), replanner="local", threaded=False)
    back = DriveLog.load_jsonl(log.save_jsonl(tmp_path / "d.jsonl"))
    assert back.failure == log.failure and back.failure.kind is FailureKind.REPLAN_LOOP
    assert [r.failure_kind for r in back.replans] == [r.failure_kind for r in log.replans]
    assert back.replans[0].fallback_kind == log.replans[0].fallback_kind != ""


def test_old_logs_without_failure_fields_still_load(tmp_path):
    log = drive(_scenario(), replanner="full", threaded=False)
    assert log.reached and log.failure is None
    path = log.save_jsonl(tmp_path / "d.jsonl")
    lines = path.read_text().splitlines()
    import json

    old = []
    for line in lines:
        rec = json.loads(line)
        rec.pop("failure", None)
        rec.pop("failure_kind", None)
        rec.pop("fallback_kind", None)
        old.append(json.dumps(rec))
    path.write_text("\n".join(old) + "\n")
    back = DriveLog.load_jsonl(path)
    assert back.failure is None and back.replans[0].failure_kind == ""


def test_a_goal_under_an_obstacle_is_typed():
    scn = _scenario(hidden_obstacles=[{"shape": "rectangle", "center": [57.5, 15.5], "size": 3}])
    log = drive(scn, replanner="full", threaded=False)
    assert log.outcome == "unreachable"
    assert log.failure.kind is FailureKind.GOAL_BLOCKED
    assert log.failure.where_xy == pytest.approx((57.5, 15.5))
