"""DriveSession: the stepping API a real vehicle loop calls, and tp.drive as a simulator on it."""

from __future__ import annotations

import math

import numpy as np
import pytest

import terrapath as tp
from terrapath.drive.failure import FailureKind
from terrapath.drive.sensor import Sensor, World, moving_obstacles_of
from terrapath.drive.session import DriveSession
from terrapath.drive.simulator import drive
from terrapath.errors import InvalidParameter
from terrapath.maps.grid import GridMap
from terrapath.maps.obstacles import RectangleObstacle
from terrapath.motion.kinematics import bicycle_step
from terrapath.path.metrics import path_cost
from terrapath.scenarios import load_scenario

GOAL = (35.0, 10.0)
START = (5.0, 10.0, 0.0)


def _session(**kw):
    return DriveSession(GridMap(np.ones((20, 40))), goal=GOAL, threaded=False, **kw)


def _drive_loop(session, detections_at=None, max_steps=600, dt=0.1):
    """A minimal vehicle: follows each command on the bicycle model; returns the steps."""
    pose, v, steps = START, 0.0, []
    for k in range(max_steps):
        t = k * dt
        dets = None if detections_at is None else detections_at(t, pose)
        step = session.update(pose, speed_mps=v, detections=dets, time_s=t)
        steps.append(step)
        if step.status != "driving":
            break
        cmd = step.command
        v1 = v + max(-cmd.decel_mps2 * dt, min(2.0 * dt, cmd.speed_mps - v))
        pose = bicycle_step(pose, cmd.steer_rad, 0.5 * (v + v1) * dt, session.vehicle.wheelbase_m)
        v = max(0.0, v1)
    return steps


def test_session_on_a_grid_reaches_the_goal():
    s = _session()
    assert s.path is None  # planned at the first update, from its pose
    steps = _drive_loop(s)
    assert steps[0].status == "driving" and isinstance(steps[0].path, tp.Path)
    assert steps[-1].status == "reached" and steps[-1].failure is None
    assert steps[-1].command.brake
    assert {st.status for st in steps[:-1]} == {"driving"}
    # once reached, the session answers with a stop
    again = s.update([*steps[-1].path.xy[-1].tolist(), 0.0], speed_mps=0.0, time_s=99.0)
    assert again.status == "reached" and again.command.speed_mps == 0.0


def _wall_ahead(t, pose):
    # a wall across the straight line, seen once the vehicle is within 10 m of it
    return [RectangleObstacle((20.0, 9.0), 4.0, ratio=0.25)] if pose[0] > 10.0 else None


_GRID = GridMap(np.ones((20, 40)))


def _wall_cells(t, pose):
    obs = _wall_ahead(t, pose)
    if obs is None:
        return None
    iy, ix = np.nonzero(obs[0].rasterize(_GRID))
    return np.stack([ix, iy], axis=-1), np.full(len(ix), np.inf)


@pytest.mark.parametrize("detections", [_wall_ahead, _wall_cells], ids=["shapes", "cells"])
def test_detections_make_the_session_replan_around(detections):
    s = _session(replanner="full")
    steps = _drive_loop(s, detections)
    adopted = [r for st in steps for r in st.replans]
    assert adopted and all(r.method == "astar" for r in adopted)
    assert adopted[0].reason == "blocked" and adopted[0].failure_kind == ""
    assert steps[-1].status == "reached"
    # the path followed at the end avoids the wall on the map the session knows
    known = GridMap(s.planning.known)
    assert math.isfinite(path_cost(known, steps[-1].path.xy))
    assert np.isinf(s.planning.known).sum() > 0


def test_goal_covered_ends_unreachable_and_stays():
    s = _session()
    s.update(START, speed_mps=0.0, time_s=0.0)
    cover = [RectangleObstacle(GOAL, 1.0)]
    step = s.update(START, speed_mps=0.0, detections=cover, time_s=0.1)
    assert step.status == "unreachable"
    assert step.failure is not None and step.failure.kind is FailureKind.GOAL_BLOCKED
    assert step.command.brake
    assert s.update(START, time_s=0.2).status == "unreachable"


def test_bad_input_names_the_field():
    with pytest.raises(InvalidParameter, match="goal"):
        DriveSession(GridMap(np.ones((10, 10))), threaded=False)
    s = _session()
    with pytest.raises(InvalidParameter, match="pose"):
        s.update((1.0, 2.0), time_s=0.0)
    with pytest.raises(InvalidParameter, match="detections"):
        s.update(START, detections=(np.array([[1, 1]]), np.array([1.0, 2.0])), time_s=0.0)
    with pytest.raises(InvalidParameter, match="detections"):
        s.update(START, detections=(np.array([[100, 1]]), np.array([np.inf])), time_s=0.0)
    with pytest.raises(InvalidParameter, match="replanner"):
        _session(replanner="sometimes")


def test_session_replays_a_recorded_drive():
    """A fresh session fed the poses, speeds and detections of a simulated drive re-plans at
    the same times, with the same methods, reasons and paths."""
    scn = load_scenario("seed-field-hidden")
    log = drive(scn, "incremental", 0, threaded=False)
    assert len(log.replans) >= 2
    s = DriveSession(scn, replanner="incremental", threaded=False)
    # the detections of each step: the map changes the log recorded, and the moving obstacles
    # the simulated sensor saw (rebuilt from the scenario's animal and the logged poses)
    changes = {round(t, 9): (cells, costs) for t, cells, costs in log.map_changes}
    world = World(scn.grid, scn.hidden_obstacles, moving_obstacles_of(scn))
    sensor = Sensor(scn.grid, s.setup.sensor)
    for t, pose, v in zip(log.times, log.poses, log.speeds, strict=True):
        world.move_to(float(t))
        ix, iy = sensor.visible_cells(pose)
        step = s.update(
            pose,
            speed_mps=float(v),
            detections=changes.get(round(float(t), 9)),
            moving=world.moving_detections(ix, iy),
            time_s=float(t),
        )
    if log.outcome == "reached":
        assert step.status == "reached"
    got = [(r.time, r.method, r.reason, r.status, r.failure_kind) for r in s.replans]
    want = [(r.time, r.method, r.reason, r.status, r.failure_kind) for r in log.replans]
    assert got == want
    assert len(s.paths) == len(log.paths)
    for (ta, a), (tb, b) in zip(s.paths, log.paths, strict=True):
        assert ta == pytest.approx(tb)
        assert path_cost(scn.grid, a) == pytest.approx(path_cost(scn.grid, b), rel=1e-9)
