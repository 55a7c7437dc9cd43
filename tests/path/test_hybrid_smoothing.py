"""Curvature-bounded smoother of Hybrid A* paths: smoother, never over 1/R, never into an obstacle,
cusps and end poses kept."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terrapath.errors import InvalidParameter
from terrapath.maps.grid import GridMap
from terrapath.motion.primitives import body_overlaps_lethal
from terrapath.motion.vehicle import Vehicle
from terrapath.path.path import Path
from terrapath.scenarios import load_scenario
from terrapath.search.hybrid_astar import HybridAStarOptions, plan_hybrid_astar
from terrapath.search.hybrid_smoother import (
    HybridSmootherOptions,
    max_run_curvature,
    smooth_hybrid_path,
    split_at_cusps,
)

CAR = Vehicle()


def _roughness(path):
    """Sum of squared second differences over the same-direction runs (m^2)."""
    total = 0.0
    for a, b in split_at_cusps(path.direction):
        p = path.xy[a : b + 1]
        if len(p) >= 3:
            total += float((np.diff(p, 2, axis=0) ** 2).sum())
    return total


def _raw(grid, start, goal, heading, goal_heading, **kw):
    opts = HybridAStarOptions(smooth=False, analytic_max_length_m=4.0, **kw)
    res = plan_hybrid_astar(grid, start, goal, opts, heading=heading, goal_heading=goal_heading)
    assert res.reached_goal
    return res.path


def _check(grid, raw, smooth, vehicle=CAR):
    assert len(smooth) == len(raw)
    assert np.array_equal(smooth.direction, raw.direction)
    # end poses and cusp poses stay
    keep = [0, len(raw) - 1] + [b for a, b in split_at_cusps(raw.direction)]
    assert np.allclose(smooth.xy[keep], raw.xy[keep], atol=1e-9)
    assert np.allclose(smooth.yaw[[0, -1]], raw.yaw[[0, -1]])
    assert max_run_curvature(smooth) <= 1.02 / vehicle.min_turn_radius
    for (x, y), yaw in zip(smooth.xy, smooth.yaw, strict=True):
        assert not body_overlaps_lethal(grid, vehicle, (x, y, yaw))


def test_smoother_smooths_within_curvature_and_clear_of_obstacles():
    scn = load_scenario("seed-field")
    raw = _raw(scn.grid, scn.start, scn.goal, scn.heading, None)
    out = smooth_hybrid_path(scn.grid, raw, scn.vehicle)
    _check(scn.grid, raw, out, scn.vehicle)
    assert _roughness(out) < 0.8 * _roughness(raw)


def test_smoother_keeps_cusps():
    cost = np.full((12, 40), np.inf)
    cost[3:9, 1:39] = 1.0
    grid = GridMap(cost, 1.0)
    raw = _raw(grid, (20.0, 6.0), (10.0, 6.0), 0.0, math.pi, motion_model="reeds-shepp")
    assert (np.diff(raw.direction.astype(int)) != 0).any()
    out = smooth_hybrid_path(grid, raw, CAR)
    _check(grid, raw, out)
    assert _roughness(out) <= _roughness(raw) + 1e-12


def test_smoother_on_random_obstacle_maps():
    rng = np.random.default_rng(4)
    tried = 0
    for _ in range(15):
        cost = np.ones((36, 36))
        for _ in range(12):
            x0, y0 = rng.integers(0, 32, 2)
            cost[y0 : y0 + rng.integers(1, 4), x0 : x0 + rng.integers(1, 4)] = np.inf
        grid = GridMap(cost, 1.0)
        s = (float(rng.uniform(3, 33)), float(rng.uniform(3, 33)), float(rng.uniform(-3, 3)))
        g = (float(rng.uniform(3, 33)), float(rng.uniform(3, 33)))
        if body_overlaps_lethal(grid, CAR, s) or grid.lethal[int(g[1]), int(g[0])]:
            continue
        try:
            res = plan_hybrid_astar(
                grid, s[:2], g, HybridAStarOptions(smooth=False, max_expansions=20000), heading=s[2]
            )
        except Exception as exc:  # a goal whose footprint collides at every heading
            assert "footprint" in str(exc)
            continue
        if res.path is None or len(res.path) < 5:
            continue
        tried += 1
        _check(grid, res.path, smooth_hybrid_path(grid, res.path, CAR))
    assert tried >= 6


def test_a_path_hugging_a_wall_is_not_pushed_into_it():
    """A zig-zag of arcs beside a wall: points that would cross into the wall revert."""
    cost = np.ones((20, 40))
    cost[10, :] = np.inf  # a wall along y = 10..11
    grid = GridMap(cost, 1.0)
    raw = _raw(grid, (3.0, 8.4), (36.0, 8.4), 0.0, 0.0)
    out = smooth_hybrid_path(grid, raw, CAR, HybridSmootherOptions(rounds=20))
    _check(grid, raw, out)


def test_short_paths_and_bad_input():
    grid = GridMap(np.ones((10, 10)), 1.0)
    short = Path(np.array([[1.0, 1.0], [2.0, 1.0], [3.0, 1.0]]), np.zeros(3), np.ones(3))
    assert smooth_hybrid_path(grid, short) is short
    for kw, name in (
        ({"w_smooth": 0.0}, "w_smooth"),
        ({"w_data": 1.0}, "w_data"),
        ({"rounds": 0}, "rounds"),
        ({"tolerance_m": -1.0}, "tolerance_m"),
    ):
        with pytest.raises(InvalidParameter, match=name):
            HybridSmootherOptions(**kw)
    with pytest.raises(InvalidParameter, match="path"):
        smooth_hybrid_path(grid, np.zeros((4, 2)))
    assert split_at_cusps(np.array([1, 1, 1, -1, -1, 1])) == [(0, 2), (2, 4), (4, 5)]
