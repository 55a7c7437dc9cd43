"""Moving obstacles: the tracker's estimate and prediction, and drives that keep out of their way."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terrapath.drive.log import DriveLog
from terrapath.drive.options import SensorOptions
from terrapath.drive.sensor import (
    Detection,
    MovingObstacle,
    ObstacleTracker,
    Sensor,
    World,
    body_disc_gap,
    detections_from_cells,
    path_conflict,
)
from terrapath.drive.simulator import drive
from terrapath.errors import InvalidParameter
from terrapath.maps.grid import GridMap
from terrapath.maps.obstacles import EllipseObstacle
from terrapath.motion.vehicle import Vehicle
from terrapath.scenarios import load_scenario, scenario_from_dict

GRID = GridMap(np.ones((60, 60)))


def _walk(tracker, v, t_end=3.0, dt=0.1, p0=(10.0, 20.0)):
    for k in range(round(t_end / dt) + 1):
        t = k * dt
        tracker.observe(t, [Detection((p0[0] + v[0] * t, p0[1] + v[1] * t), 1.0)])


def test_straight_walk_gives_its_velocity_and_position():
    tr = ObstacleTracker()
    _walk(tr, (0.4, -0.3))
    (k,) = tr.tracks
    assert k.fitted
    assert k.velocity_mps == pytest.approx((0.4, -0.3), abs=1e-9)
    assert k.position_at(5.0) == pytest.approx((12.0, 18.5), abs=1e-9)


def test_quantised_sightings_of_a_walking_animal():
    """Through the sensor: cells in view of a circle walking at 0.6 m/s; the estimate is close."""
    animal = MovingObstacle(EllipseObstacle((20.0, 30.0), 1.0), velocity_mps=(0.6, 0.0))
    world = World(GRID, moving=[animal])
    sensor = Sensor(GRID, SensorOptions(range_m=20.0, fov_deg=360.0))
    tr = ObstacleTracker()
    for k in range(41):
        t = 0.1 * k
        world.move_to(t)
        tr.observe(t, world.moving_detections(*sensor.visible_cells((25.0, 22.0, 0.0))))
    (k,) = tr.tracks
    assert math.dist(k.velocity_mps, (0.6, 0.0)) < 0.15
    assert math.dist(k.position_at(4.0), animal.anchor_at(4.0)) < 0.6
    assert k.radius_m >= 1.0  # the disc covers the cells it was seen in


def test_only_cells_in_view_are_detected():
    animal = MovingObstacle(EllipseObstacle((20.0, 30.0), 1.0), velocity_mps=(0.0, 0.0))
    world = World(GRID, moving=[animal])
    world.move_to(0.0)
    sensor = Sensor(GRID, SensorOptions(range_m=10.0, fov_deg=90.0))
    assert world.moving_detections(*sensor.visible_cells((12.0, 30.0, 0.0)))  # facing it
    assert not world.moving_detections(*sensor.visible_cells((12.0, 30.0, math.pi)))  # away


def test_prediction_sweeps_along_the_track_and_grows():
    tr = ObstacleTracker(spread_mps=0.25)
    _walk(tr, (0.5, 0.0))
    discs = tr.predict(3.0, 2.0)
    k = tr.tracks[0]
    assert discs[0, :2] == pytest.approx(k.position_at(3.0))
    assert discs[-1, :2] == pytest.approx(k.position_at(5.0))
    assert discs[-1, 2] == pytest.approx(k.radius_m + 0.25 * 2.0)
    # the discs overlap, so that their union is the swept region
    gaps = np.hypot(*np.diff(discs[:, :2], axis=0).T)
    assert (gaps < discs[:-1, 2] + discs[1:, 2]).all()
    # unseen for a while: the region widens (it may have turned), and the track is dropped
    late = tr.predict(5.0, 2.0)
    assert late[0, 2] > discs[0, 2] + 1.0
    tr.observe(3.0 + tr.timeout_s + 0.1, [])
    assert not tr.tracks


def test_two_obstacles_keep_their_tracks():
    tr = ObstacleTracker()
    for k in range(21):
        t = 0.1 * k
        tr.observe(
            t, [Detection((10.0 + 0.5 * t, 10.0), 1.0), Detection((30.0, 40.0 - 0.5 * t), 1.0)]
        )
    assert len(tr.tracks) == 2
    v = sorted(k.velocity_mps for k in tr.tracks)
    assert v[0] == pytest.approx((0.0, -0.5), abs=1e-9)
    assert v[1] == pytest.approx((0.5, 0.0), abs=1e-9)


def test_detections_path_conflict_and_body_gap():
    dets = detections_from_cells(GRID, np.array([5, 6, 5, 6, 40]), np.array([5, 5, 6, 6, 40]))
    assert [d.xy for d in dets] == [(6.0, 6.0), (40.5, 40.5)]
    assert dets[0].radius_m == pytest.approx(math.sqrt(2.0))  # reaches the far cell corners
    xy = np.array([[0.0, 0.0], [20.0, 0.0]])
    s = np.array([0.0, 20.0])
    disc = np.array([[10.0, 2.0, 1.0]])
    assert path_conflict(xy, s, 0.0, 20.0, disc, 0.5, 0.25) is None  # 2 m off, reach 1.5
    assert path_conflict(xy, s, 0.0, 20.0, disc, 1.0, 0.25) == pytest.approx(10.0)
    assert path_conflict(xy, s, 12.0, 20.0, disc, 1.0, 0.25) is None  # behind the stretch
    car = Vehicle()
    assert body_disc_gap((0.0, 0.0, 0.0), car, np.zeros((0, 3)))[0] == math.inf
    assert body_disc_gap((0.0, 0.0, 0.0), car, np.array([[0.0, 0.0, 0.1]]))[0] < 0


def test_tracker_options_are_checked():
    with pytest.raises(InvalidParameter, match="window_s"):
        ObstacleTracker(window_s=-1.0)


# ---------------------------------------------------------------------- drives
#: The drives of the issue in which the animal of seed-field-hidden hit the vehicle (seed 0,
#: no roulette): the collision monitor used to brake only for its last-seen cells.
ANIMAL_CASES = [
    ("astar-smooth", "full"),
    ("theta-star", "local"),
    ("field-dstar", "incremental"),
    ("steering-lattice", "full"),
]


@pytest.fixture(scope="module")
def hidden():
    return load_scenario("seed-field-hidden")


@pytest.mark.parametrize(("method", "replanner"), ANIMAL_CASES)
def test_the_animal_is_not_driven_into(hidden, method, replanner):
    assert hidden.moving_obstacles and hidden.drive.get("roulette") is None  # no roulette
    log = drive(hidden, replanner=replanner, seed=0, replan={"method": method}, threaded=False)
    assert log.collisions == 0, log.reason
    assert log.outcome == "reached", log.reason
    assert all(r.method.endswith(method) for r in log.replans)
    kinds = {e["kind"] for e in log.events}
    assert "moving-obstacle-yield" in kinds  # it did see the animal and gave way


def _crossing(**extra):
    """A corridor that an animal crosses at right angles ahead of the vehicle."""
    d = {
        "map": {"size_m": [60, 24], "terrain": {"uniform": 1.0}},
        "start": {"x": 5.5, "y": 12.5, "heading_deg": 0},
        "goal": {"x": 54.5, "y": 12.5},
        "moving_obstacles": [
            {"shape": "circle", "center": [22.0, 2.0], "radius": 1.0, "velocity_mps": [0.0, 1.0]}
        ],
    }
    d.update(extra)
    return scenario_from_dict(d)


def test_the_vehicle_gives_way_to_a_crossing_animal():
    """Without the monitor's prediction the vehicle would reach the crossing as the animal does."""
    scn = _crossing()
    log = drive(scn, replanner="full", threaded=False)
    assert log.outcome == "reached" and log.collisions == 0
    assert log.collisions_caused_by_others == 0
    assert any(e["kind"] == "moving-obstacle-yield" for e in log.events)
    # While the animal (x 21..23) crossed the route (y 12.5 at t = 10.5 s), the vehicle waited
    # before it with its front (1.05 m ahead of the rear axle) clear of the animal's cells.
    crossing = (log.times > 8.0) & (log.times < 13.0)
    assert log.speeds[crossing].min() < 0.05
    assert log.poses[crossing, 0].max() + 1.05 < 21.0 - 0.3


def test_an_animal_walking_into_the_standing_vehicle_is_counted_apart(tmp_path):
    """The animal walks at the vehicle from behind while it waits for a slow re-plan."""
    scn = _crossing(
        hidden_obstacles=[{"shape": "rectangle", "center": [20.0, 12.5], "size": 2.0}],
        moving_obstacles=[
            {"shape": "circle", "center": [-3.0, 12.5], "radius": 1.0, "velocity_mps": [1.2, 0.0]}
        ],
    )
    log = drive(scn, replanner="full", threaded=False, latency_model="fixed", latency_s=20.0)
    assert log.collisions == 0, log.reason
    assert log.collisions_caused_by_others == 1
    assert log.outcome == "reached"  # a collision caused by others does not end the drive
    hit = next(e for e in log.events if e["kind"] == "hit-by-moving-obstacle")
    i = int(np.searchsorted(log.times, hit["time"]))
    assert log.speeds[max(i - 1, 0) : i + 1].max() < 0.1  # it stood still
    assert "1 caused by others" in log.summary()
    back = DriveLog.load_jsonl(log.save_jsonl(tmp_path / "d.jsonl"))
    assert back.collisions_caused_by_others == 1 and back.summary() == log.summary()


def test_an_animal_catching_up_with_the_moving_vehicle_is_counted_apart_once():
    """The animal (2.5 m/s) runs into the back of the vehicle as it pulls away: the vehicle was
    moving, but away from it -- had it stood still it would have been hit too -- so the contact
    is the animal's, and the flicker of the passing contact counts as one encounter."""
    scn = _crossing(
        moving_obstacles=[
            {"shape": "circle", "center": [1.0, 12.5], "radius": 1.0, "velocity_mps": [2.5, 0.0]}
        ]
    )
    log = drive(scn, replanner="full", threaded=False)
    assert log.collisions == 0, log.reason
    assert log.outcome == "reached"
    hits = [e for e in log.events if e["kind"] == "hit-by-moving-obstacle"]
    assert len(hits) >= 1 and log.collisions_caused_by_others == 1
    i = int(np.searchsorted(log.times, hits[0]["time"]))
    assert log.speeds[max(i - 1, 0)] > 0.3  # it was driving off, not standing


def test_a_back_up_stops_before_a_tracked_obstacle_behind():
    """The monitor re-checks a back-up at every step against the tracked obstacles' predicted
    discs: an animal walking up behind the vehicle stops it; one far away does not."""
    from terrapath.drive.options import DriveOptions
    from terrapath.drive.sensor import Detection
    from terrapath.drive.simulator import _MovingObstacleMonitor

    v = Vehicle()
    pose = (20.0, 10.0, 0.0)  # facing east; backing up goes west

    def monitor(x_animal: float) -> _MovingObstacleMonitor:
        m = _MovingObstacleMonitor(DriveOptions(), v.decel_mps2, 2.235, 1.055, 0.37, 1.0)
        for k in range(21):  # seen for 2 s walking east at 0.5 m/s, towards the vehicle's back
            m.observe(0.1 * k, [Detection((x_animal - 1.0 + 0.05 * k, 10.0), 1.0)])
        return m

    assert not monitor(17.5).backing_clear(2.0, pose, v)
    assert monitor(-20.0).backing_clear(2.0, pose, v)


def test_no_back_up_into_the_grown_disc_of_an_obstacle_seen_beside():
    """An animal last seen beside the standing vehicle, out of view since: its predicted disc
    grows, and backing up would move the body onto ground the disc covers. Neither the evasion
    nor a back-up under way goes on, though backing up moves the body away from the disc's
    centre (the two collisions of issue 13's heavy roulette, seeds 61 and 85)."""
    from terrapath.drive.options import DriveOptions
    from terrapath.drive.sensor import Detection, rear_strip_gap
    from terrapath.drive.simulator import _MovingObstacleMonitor

    v = Vehicle()
    pose = (20.0, 10.0, 0.0)  # facing east; backing up goes west
    m = _MovingObstacleMonitor(DriveOptions(), v.decel_mps2, 2.235, 1.055, 0.37, 1.0)
    for k in range(21):  # seen for 2 s standing at the vehicle's front-left corner
        m.observe(0.1 * k, [Detection((20.8, 11.2), 0.7)])
    t = 5.0  # 3 s out of view: the disc has grown past the vehicle's back
    disc = m.tracker.discs_at(t, t)
    assert float(rear_strip_gap(pose, v, 0.5, disc).min()) < 0.0
    assert not m.should_back_away(t, pose, v)
    assert not m.backing_clear(t, pose, v)
    # seen until now, crossing the vehicle's nose: backing out of its way is fine
    m = _MovingObstacleMonitor(DriveOptions(), v.decel_mps2, 2.235, 1.055, 0.37, 1.0)
    for k in range(21):  # walking south at 0.5 m/s, 1.4 m north of the front edge at t = 2 s
        m.observe(0.1 * k, [Detection((21.6, 13.5 - 0.05 * k), 1.0)])
    assert m.backing_clear(2.0, pose, v)
    assert m.should_back_away(2.0, pose, v)


def test_rear_strip_gap_is_the_ground_behind_the_body():
    from terrapath.drive.sensor import rear_strip_gap

    car = Vehicle(length_m=2.0, width_m=1.0, wheelbase_m=1.0, rear_overhang_m=0.5)
    discs = np.array([[-3.0, 0.0, 0.5], [1.0, 0.0, 0.2], [-1.0, 2.0, 0.5]])
    # behind: 1 m strip from x = -1.5 to -0.5; the disc at -3 is 1.5 - 0.5 = 1.0 beyond it;
    # the one on the body itself is 1.3 ahead of the strip; the one beside, 1.5 - 0.5 across
    assert rear_strip_gap((0.0, 0.0, 0.0), car, 1.0, discs).tolist() == pytest.approx(
        [1.0, 1.3, 1.0]
    )
    # facing west the strip lies east of the body (x 0.5 to 1.5): 3.5 - 0.5 from the first disc
    assert rear_strip_gap((0.0, 0.0, math.pi), car, 1.0, discs)[0] == pytest.approx(3.0)
    assert rear_strip_gap((0.0, 0.0, 0.0), car, 1.0, np.zeros((0, 3)))[0] == math.inf
