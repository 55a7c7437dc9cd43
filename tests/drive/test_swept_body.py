"""The swept body: a drive with a long time step never passes through a wall (issue 13).

With ``dt_s = 2.0`` the quad bike moves up to 4.5 m per step, far more than a 0.25 m wall is
thick. The simulator checks the body at poses at most ``sweep_m`` apart along each step, so the
drive ends in a collision at the wall or stops before it (the wall spans the whole map: there
is no way round), never ``reached`` on the far side. The check here is independent of
terrapath's footprint code: the logged poses are joined by the arc each step drives (a circle
through both positions, tangent to the first heading; a straight line when backing up),
resampled every 2 cm, and the body rectangle's corners are compared with the wall's strip by
hand.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from terrapath.drive.simulator import drive
from terrapath.scenarios import scenario_from_dict

WALL_X0, WALL_X1 = 40.0, 40.25  # the line at x = 40 marks the column east of it (0.25 m cells)
MAP_W, MAP_H = 60.0, 20.0


def _walled(range_m: float):
    return scenario_from_dict(
        {
            "map": {"size_m": [MAP_W, MAP_H], "resolution_m": 0.25, "terrain": {"uniform": 1.0}},
            "start": {"x": 5.5, "y": 10.0, "heading_deg": 0},
            "goal": {"x": 55.0, "y": 10.0},
            "hidden_obstacles": [
                {
                    "shape": "line",
                    "center": [40.0, 10.0],
                    "half_length": 12,
                    "orientation": "vertical",
                }
            ],
            "drive": {"sensor": {"range_m": range_m}},
        }
    )


def _corners(vehicle, pose) -> list[tuple[float, float]]:
    """The body rectangle's corners at rear-axle pose ``pose`` (pure Python)."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    back, front, half = (
        -vehicle.rear_overhang_m,
        vehicle.length_m - vehicle.rear_overhang_m,
        vehicle.width_m / 2,
    )
    return [(x + a * c - b * s, y + a * s + b * c) for a in (back, front) for b in (-half, half)]


def _hits_truth(vehicle, pose) -> bool:
    """Whether the closed body meets the wall's strip (full height) or leaves the map."""
    xs, ys = zip(*_corners(vehicle, pose), strict=True)
    off_map = min(xs) < 0 or min(ys) < 0 or max(xs) > MAP_W or max(ys) > MAP_H
    return off_map or (max(xs) >= WALL_X0 and min(xs) <= WALL_X1)


def _between(p0, p1, step: float = 0.02) -> list[tuple[float, float, float]]:
    """Poses from ``p0`` to ``p1`` (both included) along the step's motion, ``step`` apart."""
    x0, y0, yaw0 = (float(v) for v in p0)
    x1, y1 = float(p1[0]), float(p1[1])
    chord = math.hypot(x1 - x0, y1 - y0)
    if chord < 1e-12:
        return [tuple(p0), tuple(p1)]
    alpha = math.remainder(math.atan2(y1 - y0, x1 - x0) - yaw0, 2 * math.pi)
    n = max(1, math.ceil(chord / step))
    if abs(alpha) > math.pi / 2:  # backing up: the recoveries reverse straight
        return [(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n, yaw0) for k in range(n + 1)]
    if abs(alpha) < 1e-9:
        return [(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n, yaw0) for k in range(n + 1)]
    kappa = 2.0 * math.sin(alpha) / chord
    length = chord * alpha / math.sin(alpha)
    n = max(1, math.ceil(length / step))
    out = []
    for k in range(n + 1):
        yaw = yaw0 + kappa * length * k / n
        out.append(
            (
                x0 + (math.sin(yaw) - math.sin(yaw0)) / kappa,
                y0 - (math.cos(yaw) - math.cos(yaw0)) / kappa,
                yaw,
            )
        )
    return out


@pytest.mark.parametrize("range_m", [1.0, 10.0])  # 1 m: the sensor sees less than a step
@pytest.mark.parametrize("replanner", ["local", "full", "incremental"])
def test_long_step_never_passes_through_a_wall(replanner: str, range_m: float) -> None:
    scn = _walled(range_m)
    log = drive(scn, replanner=replanner, dt_s=2.0, threaded=False)
    assert log.outcome in ("collision", "unreachable"), (log.outcome, log.reason)
    assert (log.outcome == "collision") == (log.collisions == 1)
    poses = [tuple(p) for p in log.poses]
    # never on the far side of the wall, at a logged pose or on the way between two
    dense = [_between(a, b) for a, b in itertools.pairwise(poses)]
    assert max(p[0] for seg in dense for p in seg) < WALL_X0, log.reason
    # the body keeps off the wall and the map's edge until the drive's last step; a collision
    # is the body at its last pose meeting the wall
    early = [p for seg in dense[:-1] for p in seg]
    assert not any(_hits_truth(scn.vehicle, p) for p in early), replanner
    if log.outcome == "collision":
        assert _hits_truth(scn.vehicle, poses[-1])
        assert f"({poses[-1][0]:.2f}, {poses[-1][1]:.2f})" in log.reason
    else:
        assert not any(_hits_truth(scn.vehicle, p) for p in dense[-1])
    if range_m < 2.0:
        return  # a 1 m sensor on the rear axle sees less than the body's front reaches
    # the sensor saw the wall on the way: its cells are in the known-map changes
    seen = [
        (int(ix), int(iy))
        for _, cells, costs in log.map_changes
        for (ix, iy), c in zip(cells, costs, strict=True)
        if np.isinf(c)
    ]
    assert any(ix == 160 for ix, _ in seen)  # the wall's column (x = 40 m at 0.25 m cells)


def test_sweep_spacing_keeps_consecutive_bodies_overlapping() -> None:
    """Poses on the way are at most half the body's smaller side apart (and half a cell)."""
    scn = _walled(1.0)
    log = drive(scn, replanner="full", dt_s=2.0, threaded=False)
    v = scn.vehicle
    assert log.outcome == "collision"
    # the contact pose is at most one sweep spacing past the first pose that touches the wall
    first = next(
        p
        for seg in [_between(a, b) for a, b in itertools.pairwise(log.poses)]
        for p in seg
        if _hits_truth(v, p)
    )
    sweep = 0.5 * min(v.length_m, v.width_m, 0.25)
    assert math.dist(first[:2], log.poses[-1][:2]) <= sweep + 0.02 + 1e-9


def test_default_step_is_checked_as_before() -> None:
    """At the default 0.1 s a quad bike moves 0.22 m per step, within one sweep spacing: the
    drive of the same wall with the usual sensor stops before it, without contact."""
    log = drive(_walled(10.0), replanner="full", threaded=False)
    assert log.outcome == "unreachable" and log.collisions == 0, log.reason
    assert log.poses[:, 0].max() < WALL_X0 - 1.0
