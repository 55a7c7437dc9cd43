"""Sensor field of view, obstacle roulette, moving obstacles and the known map."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terrapath.drive.options import RouletteOptions, SensorOptions
from terrapath.drive.sensor import MovingObstacle, Roulette, Sensor, World
from terrapath.errors import InvalidParameter
from terrapath.maps.grid import GridMap
from terrapath.maps.obstacles import EllipseObstacle, RectangleObstacle

GRID = GridMap(np.ones((40, 40)))


def test_fov_range_and_bearing():
    s = Sensor(GRID, SensorOptions())  # 10 m, 120 deg
    pose = (10.5, 20.5, 0.0)  # at a cell centre, facing east
    assert s.sees(pose, (19.5, 20.5))  # 9 m ahead
    assert not s.sees(pose, (21.5, 20.5))  # 11 m ahead
    assert not s.sees(pose, (5.5, 20.5))  # behind
    # 120 deg cone: 55 deg off the heading is in view, 65 deg is not (5 m away)
    for deg, seen in ((55, True), (65, False), (-55, True), (-65, False)):
        x, y = 10.5 + 5 * math.cos(math.radians(deg)), 20.5 + 5 * math.sin(math.radians(deg))
        cx, cy = GRID.world_to_cell(x, y)
        p = GRID.cell_center(cx, cy)
        ang = math.degrees(math.atan2(p[1] - 20.5, p[0] - 10.5))
        assert s.sees(pose, p) == (abs(ang) <= 60.0)
        assert (abs(ang) <= 60.0) == seen or abs(abs(ang) - 60) < 6
    # rotating the pose rotates the cone
    assert s.sees((10.5, 20.5, math.pi / 2), (10.5, 29.5))
    assert not s.sees((10.5, 20.5, math.pi / 2), (19.5, 20.5))


def test_visible_cells_are_inside_the_cone():
    s = Sensor(GRID, SensorOptions(range_m=7.0, fov_deg=90.0))
    pose = (20.2, 20.7, 0.3)
    ix, iy = s.visible_cells(pose)
    c = GRID.cells_to_world(ix, iy)
    d = np.hypot(c[:, 0] - pose[0], c[:, 1] - pose[1])
    off = np.abs(
        (np.arctan2(c[:, 1] - pose[1], c[:, 0] - pose[0]) - pose[2] + np.pi) % (2 * np.pi) - np.pi
    )
    assert d.max() <= 7.0 and off.max() <= math.radians(45) + 1e-12
    assert len(ix) > 0.8 * (math.pi * 49 / 4)  # about a quarter disc of cells


def test_large_obstacle_only_part_in_view_is_known():
    wall = RectangleObstacle((30.0, 20.0), 10.0, 0.2)  # 4 m wide, 20 m tall: x 28-32, y 10-30
    w = World(GRID, hidden=[wall])
    s = Sensor(GRID, SensorOptions())
    cells, costs = w.sense(*s.visible_cells((21.0, 20.0, 0.0)))
    assert np.isinf(costs).all() and len(cells) > 0
    known = w.known_lethal
    full = wall.rasterize(GRID)
    assert known.sum() < full.sum()  # only the part in view
    assert (known <= full).all()
    assert known[20, 28] and not known[10, 28] and not known[29, 28]


def test_roulette_is_seeded_and_respects_chance():
    path = np.stack([np.linspace(1, 39, 39), np.full(39, 20.0)], axis=-1)
    s = np.hypot(*np.diff(path, axis=0).T).cumsum()
    s = np.concatenate([[0.0], s])

    def spins(seed):
        r = Roulette(RouletteOptions(chance=5, max_obstacles=None, clearance_m=0.0), seed)
        out = []
        for _ in range(300):
            ob = r.spin(GRID, path, s, 0.0, (1.0, 20.0), 0.0)
            out.append(None if ob is None else (ob.center, ob.size))
        return out

    a, b, c = spins(3), spins(3), spins(4)
    assert a == b and a != c
    hits = [x for x in a if x is not None]
    assert 30 < len(hits) < 90  # ~ 300 / 5
    for (
        x,
        y,
    ), size in hits:  # on the path ahead, between 8 m from the vehicle and 8 m from the end
        assert y == pytest.approx(20.0) and 9.0 - 1e-9 <= x <= 31.0 + 1e-9
        assert 1.0 <= size <= 3.0
    none = Roulette(RouletteOptions(), 0)  # chance None: off
    assert all(none.spin(GRID, path, s, 0.0, (1.0, 20.0), 0.0) is None for _ in range(50))


def test_roulette_keeps_clear_of_the_vehicle_and_stops_at_max():
    path = np.stack([np.linspace(1, 39, 39), np.full(39, 20.0)], axis=-1)
    s = np.concatenate([[0.0], np.hypot(*np.diff(path, axis=0).T).cumsum()])
    r = Roulette(RouletteOptions(chance=2, max_obstacles=3, min_ahead_m=0.0, clearance_m=5.0), 1)
    got = [r.spin(GRID, path, s, 0.0, (1.0, 20.0), 1.0) for _ in range(200)]
    obs = [o for o in got if o is not None]
    assert len(obs) == 3
    for o in obs:
        assert o.center[0] - o.size - 1.0 >= 6.0 - 1e-9


def test_moving_obstacle_leaves_no_wall():
    animal = MovingObstacle(EllipseObstacle((5.0, 20.0), 1.0), velocity_mps=(1.0, 0.0))
    w = World(GRID, moving=[animal])
    s = Sensor(GRID, SensorOptions(range_m=30.0, fov_deg=360.0))
    seen_ever = np.zeros(GRID.shape, bool)
    for k in range(25):
        w.move_to(float(k))
        w.sense(*s.visible_cells((20.0, 5.0, math.pi / 2)))
        seen_ever |= w.known_lethal
        assert w.known_lethal.sum() == w.moving_lethal.sum()  # only where it is now
    assert seen_ever.sum() > 5 * w.moving_lethal.sum()  # it did move through many cells
    assert w.ever_lethal.sum() == seen_ever.sum()
    assert not w.known_lethal[20, 5]  # its start is free again


def test_moving_obstacle_waypoints():
    m = MovingObstacle(
        EllipseObstacle((0.0, 0.0), 1.0), waypoints=((10.0, 0.0), (10.0, 10.0)), speed_mps=2.0
    )
    assert m.anchor_at(2.5) == pytest.approx((5.0, 0.0))
    assert m.anchor_at(7.5) == pytest.approx((10.0, 5.0))
    assert m.anchor_at(100.0) == pytest.approx((10.0, 10.0))  # stops at the end
    loop = MovingObstacle(
        EllipseObstacle((0.0, 0.0), 1.0), waypoints=((10.0, 0.0),), speed_mps=1.0, loop=True
    )
    assert loop.anchor_at(15.0) == pytest.approx((5.0, 0.0))  # on the way back
    assert loop.at(15.0).center == pytest.approx((5.0, 0.0))
    with pytest.raises(InvalidParameter, match="velocity_mps or waypoints"):
        MovingObstacle(EllipseObstacle((0.0, 0.0), 1.0))
    with pytest.raises(InvalidParameter, match="speed_mps"):
        MovingObstacle(EllipseObstacle((0.0, 0.0), 1.0), waypoints=((1.0, 0.0),))


@pytest.mark.parametrize(
    ("kw", "field"),
    [({"range_m": -1}, "range_m"), ({"fov_deg": 400}, "fov_deg"), ({"range_m": "far"}, "range_m")],
)
def test_bad_sensor_options(kw, field):
    with pytest.raises(InvalidParameter, match=field):
        SensorOptions(**kw)


def test_bad_roulette_options():
    with pytest.raises(InvalidParameter, match="chance"):
        RouletteOptions(chance=1)
    with pytest.raises(InvalidParameter, match="max_size_m"):
        RouletteOptions(min_size_m=3, max_size_m=2)
