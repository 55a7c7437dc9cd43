"""The drive-time kernels (``terrapath._core.speed_profile``) against the NumPy form of the rule.

``timing_reference`` (in tests/) is the vectorised NumPy drive-time profile; the package's kernel
must give the same numbers -- to the last bits, since it evaluates the same operations in the
same order -- on random maps (lethal cells, elevation with unknown cells, terrain classes, speed
tables), random and grid-aligned paths (off the map, on cell edges, with repeated points and
reversing yaws), and planned paths.
"""

from __future__ import annotations

import numpy as np
import pytest

import terrapath as tp
import timing_reference as ref
from terrapath._core import speed_profile as sp
from terrapath.path.timing import speed_limits
from terrapath.search.planner import plan_scenario

LIMIT_FIELDS = ("s", "xy", "limit", "terrain", "slope", "curvature", "infeasible", "cusp", "piece")
PROFILE_FIELDS = ("s", "v", "t", "limit", "binding")


#: A curvature above this (a radius under a micrometre: a turn on the spot at a cusp or a
#: repeated point) is compared as infinite. Which of two such samples gets ``inf`` and which a
#: huge finite value depends on the last bits of a zero-length step, which the compiler and
#: NumPy's vector maths may round differently; the speed there is zero either way.
ON_THE_SPOT_1_PER_M = 1e6


def _same(a, b, fields):
    for f in fields:
        x, y = np.asarray(getattr(a, f)), np.asarray(getattr(b, f))
        assert x.shape == y.shape, f
        if f == "curvature":
            x, y = (np.where(np.abs(v) > ON_THE_SPOT_1_PER_M, np.inf, v) for v in (x, y))
        # the same operations in the same order, up to the compiler's contraction of a
        # multiply-add (LLVM may fuse it): equal to the last bits, relative to the value
        assert np.allclose(x, y, rtol=1e-12, atol=1e-12, equal_nan=True), (f, x, y)


def _case(rng):
    ny, nx = (int(v) for v in rng.integers(5, 30, 2))
    res = float(rng.choice([0.5, 1.0, 2.0]))
    cost = rng.choice([1.0, 2.0, 5.0, np.inf], size=(ny, nx), p=[0.4, 0.3, 0.2, 0.1])
    layers = {}
    if rng.random() < 0.7:
        yy, xx = np.mgrid[0:ny, 0:nx]
        z = (
            rng.uniform(0, 3)
            * res
            * np.sin(xx / rng.uniform(2, 8))
            * np.cos(yy / rng.uniform(2, 8))
        )
        if rng.random() < 0.2:
            z[rng.integers(ny), rng.integers(nx)] = np.nan
        layers["elevation"] = z
    if rng.random() < 0.4:
        layers["terrain_class"] = rng.integers(1, 4, (ny, nx))
    grid = tp.GridMap(cost, res, (float(rng.uniform(-5, 5)), 3.0), layers=layers)
    speed = None
    if rng.random() < 0.5:
        speed = tp.SpeedModel(speed_by_class={1: 2.0, 2: 1.0}, speed_by_cost={5.0: 0.7})
    n = int(rng.integers(1, 25))
    x0, y0 = grid.origin
    if rng.random() < 0.3:  # a grid path: cell centres or corners (midpoints on cell edges)
        cells = rng.integers(0, [nx, ny], (n, 2)).astype(float)
        off = 0.5 if rng.random() < 0.5 else 0.0
        path = np.c_[x0 + (cells[:, 0] + off) * res, y0 + (cells[:, 1] + off) * res]
    else:
        path = np.c_[
            rng.uniform(x0 - 2, x0 + nx * res + 2, n), rng.uniform(y0 - 2, y0 + ny * res + 2, n)
        ]
    if n > 2 and rng.random() < 0.2:
        path[1] = path[0]  # a repeated point
    if rng.random() < 0.3:
        path = np.c_[path, rng.uniform(-np.pi, np.pi, n)]  # yaws: some pieces reverse
    kw = {}
    if rng.random() < 0.2:
        kw["spacing_m"] = float(rng.uniform(0.1, 2.0))
    if rng.random() < 0.2:
        kw["cost"] = np.where(np.isinf(cost), np.inf, 1.5 * cost)
    return grid, path, speed, kw


@pytest.mark.parametrize("seed", range(4))
def test_kernel_matches_the_numpy_rule_on_random_cases(seed):
    rng = np.random.default_rng(seed)
    veh = tp.Vehicle()
    for _ in range(30):
        grid, path, speed, kw = _case(rng)
        _same(
            speed_limits(grid, path, veh, speed, **kw),
            ref.speed_limits(grid, path, veh, speed, **kw),
            LIMIT_FIELDS,
        )
        a = tp.drive_time(grid, path, veh, speed, **kw)
        b = ref.drive_time(grid, path, veh, speed, **kw)
        _same(a, b, PROFILE_FIELDS)
        assert a.feasible == b.feasible and a.infeasible_at == b.infeasible_at
        assert a.total_s == pytest.approx(b.total_s, rel=1e-12, abs=1e-12) or (
            np.isinf(a.total_s) and np.isinf(b.total_s)
        )


@pytest.mark.parametrize("method", ["astar", "theta-star", "hybrid-astar"])
def test_kernel_matches_on_planned_hill_field_paths(method):
    scn = tp.load_scenario("hill-field")
    res = plan_scenario(scn, method)
    _same(
        tp.drive_time(scn.grid, res.path, scn.vehicle),
        ref.drive_time(scn.grid, res.path, scn.vehicle),
        PROFILE_FIELDS,
    )


def test_kernel_pose_factor_is_the_speed_models():
    rng = np.random.default_rng(5)
    veh, model = tp.Vehicle(), tp.SpeedModel(uphill_slowdown=0.4, downhill_slowdown=0.2)
    tp_ = rng.normal(0.0, 0.4, 2000)
    tr_ = rng.normal(0.0, 0.4, 2000)
    tp_[:3] = [veh.max_tan_pitch, -veh.max_tan_pitch, np.nan]  # at the limit, and unknown
    got = sp.pose_factors(tp_, tr_, veh.max_tan_pitch, veh.max_tan_roll, 0.4, 0.2)
    assert np.array_equal(got, model.pose_factor(tp_, tr_, veh))
