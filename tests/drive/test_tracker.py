"""Tracking: pure pursuit (report look-ahead), regulated pure pursuit, Stanley; saturation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terrapath.drive.options import TrackerOptions
from terrapath.drive.tracker import Tracker, TrackPath, pure_pursuit_steer
from terrapath.motion.kinematics import bicycle_step
from terrapath.motion.vehicle import Vehicle

CAR = Vehicle()


def _follow(xy, pose, method, steps=600, v=2.0, dt=0.1):
    tp = TrackPath(xy, 1.0)
    tr = Tracker(CAR, TrackerOptions(method=method), CAR.speed_mps)
    hint, ctes, steers = None, [], []
    for _ in range(steps):
        cmd = tr.command(pose, v, tp, hint)
        hint = cmd.s_near
        ctes.append(cmd.cross_track_m)
        steers.append(cmd.steer_rad)
        pose = bicycle_step(pose, cmd.steer_rad, v * dt, CAR.wheelbase_m)
        if hint >= tp.length - 5.0:
            break
    return np.array(ctes), np.array(steers), pose


@pytest.mark.parametrize("method", ["pure-pursuit", "regulated", "stanley"])
def test_straight_line_converges(method):
    xy = np.stack([np.linspace(0, 100, 101), np.zeros(101)], axis=-1)
    cte, _, pose = _follow(xy, (0.0, 1.0, 0.0), method)
    assert cte[0] == pytest.approx(1.0)
    assert cte[-20:].max() < 0.05  # converged onto the line
    assert abs(pose[1]) < 0.05


@pytest.mark.parametrize("method", ["pure-pursuit", "regulated", "stanley"])
def test_circle_small_cross_track(method):
    r = 8.0  # well above the 2.1 m minimum turning radius
    a = np.linspace(0, 1.8 * math.pi, 400)
    xy = np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)
    cte, steer, _ = _follow(xy, (r, 0.0, math.pi / 2), method)
    assert cte[30:].max() < 0.3
    # steady-state steering is the circle's: atan(L / r)
    assert np.median(steer[30:]) == pytest.approx(math.atan(CAR.wheelbase_m / r), abs=0.03)


def test_report_lookahead_in_metres():
    """Look-ahead = 4 m + 0.2 x cross-track distance (the report's nearest + 4 + 0.2 d nodes)."""
    xy = np.stack([np.linspace(0, 50, 51), np.zeros(51)], axis=-1)
    tp = TrackPath(xy, 1.0)
    tr = Tracker(CAR, TrackerOptions(method="pure-pursuit"), CAR.speed_mps)
    cmd = tr.command((10.0, 3.0, 0.0), 2.0, tp)
    assert cmd.s_near == pytest.approx(10.0)
    assert cmd.cross_track_m == pytest.approx(3.0)
    assert cmd.lookahead_m == pytest.approx(4.0 + 0.2 * 3.0)


def test_steering_saturates_at_the_lock():
    steer, kappa = pure_pursuit_steer(
        (0.0, 0.0, 0.0), (1.0, 1.0), CAR.wheelbase_m, CAR.max_steer_rad
    )
    assert (
        steer == pytest.approx(CAR.max_steer_rad)
        and kappa > math.tan(CAR.max_steer_rad) / CAR.wheelbase_m
    )
    steer, _ = pure_pursuit_steer((0.0, 0.0, 0.0), (-1.0, -1.0), CAR.wheelbase_m, CAR.max_steer_rad)
    assert steer == pytest.approx(-CAR.max_steer_rad)
    # every controller saturates: a path behind the vehicle
    xy = np.array([[0.0, 0.0], [-20.0, 0.0]])
    for method in ("pure-pursuit", "regulated", "stanley"):
        _, steers, _ = _follow(xy, (0.0, 0.5, 0.0), method, steps=5)
        assert np.abs(steers).max() <= CAR.max_steer_rad + 1e-12


def test_regulated_slows_near_obstacles_and_on_tight_arcs():
    xy = np.stack([np.linspace(0, 50, 51), np.zeros(51)], axis=-1)
    tp = TrackPath(xy, 1.0)
    tr = Tracker(CAR, TrackerOptions(method="regulated"), CAR.speed_mps)
    free = tr.command((10.0, 0.0, 0.0), 2.0, tp, obstacle_distance_m=math.inf)
    near = tr.command((10.0, 0.0, 0.0), 2.0, tp, obstacle_distance_m=0.3)
    assert free.speed_cap_mps == math.inf
    assert near.speed_cap_mps == pytest.approx(CAR.speed_mps * 0.4)  # proximity floor
    tight = tr.command((10.0, 0.0, math.pi / 2), 2.0, tp)  # facing across the path: a tight arc
    assert tight.speed_cap_mps < CAR.speed_mps
    slow = tr.command((10.0, 0.0, 0.0), 0.2, tp)
    assert slow.lookahead_m == pytest.approx(1.5)  # floored look-ahead when slow


def test_trackpath_curvature_and_nodes():
    xy = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    tp = TrackPath(xy, 1.0)
    assert tp.length == pytest.approx(20.0)
    assert np.diff(tp.s).max() <= 1.0 + 1e-12
    i = int(np.argmin(np.abs(tp.s - 10.0)))
    assert tp.curvature[i] == pytest.approx((math.pi / 2) / 2.0)  # 90 deg over a 2 m window
    assert tp.curvature[2] == 0.0
