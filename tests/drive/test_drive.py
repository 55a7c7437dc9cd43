"""End-to-end drives: outcomes, collisions against the true map, failsafe, off-course, logs."""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
import pytest

from reference import static_body_hits
from terrapath.drive.log import DriveLog
from terrapath.drive.options import DriveOptions, validate_drive_section
from terrapath.drive.simulator import drive
from terrapath.errors import InvalidParameter, ScenarioError
from terrapath.maps.obstacles import RectangleObstacle
from terrapath.scenarios import load_scenario, scenario_from_dict

FULL = os.environ.get("TERRAPATH_FULL") == "1"
N_DRIVES = 200 if FULL else 8
REPLANNERS = ("local", "full", "incremental")


@pytest.fixture(scope="module")
def hidden_field():
    """seed-field with hidden obstacles on its route (the moving animal left out: it can walk
    into a stopped vehicle, which would not be the planner's fault)."""
    return dataclasses.replace(load_scenario("seed-field-hidden"), moving_obstacles=())


@pytest.mark.parametrize("replanner", REPLANNERS)
def test_seeded_drives_never_collide(hidden_field, replanner):
    """Hidden obstacles plus roulette: every drive reaches the goal or says why it cannot, and the
    body rectangle never meets an obstacle of the true map (checked here again, exactly, at
    every logged pose against the obstacles present then). TERRAPATH_FULL=1 runs the 200
    drives per re-planner that the README quotes."""
    for seed in range(N_DRIVES):
        log = drive(
            hidden_field,
            replanner=replanner,
            seed=seed,
            threaded=False,
            roulette={"chance": 100},
            max_time_s=300,
        )
        assert log.collisions == 0, (seed, log.reason)
        assert log.outcome in ("reached", "unreachable"), (seed, log.outcome, log.reason)
        if log.outcome == "unreachable":
            assert log.reason
        assert static_body_hits(log, hidden_field) == 0, seed
        assert any(e["kind"] == "roulette" for e in log.events) or seed > 3


def test_builtin_hidden_scenario_all_replanners():
    scn = load_scenario("seed-field-hidden")
    assert scn.hidden_obstacles and scn.moving_obstacles
    for rp in REPLANNERS:
        log = drive(scn, replanner=rp, threaded=False)
        assert log.outcome == "reached" and log.collisions == 0, (rp, log.reason)
        assert len(log.replans) > 0 and all(r.reason for r in log.replans)
        assert log.distance_m > 110.0 and log.drive_time_s < 120.0
        assert (
            log.times.shape == log.speeds.shape == log.steering.shape == log.cross_track_error.shape
        )
        assert log.poses.shape == (len(log.times), 3)
        assert np.abs(log.steering).max() <= scn.vehicle.max_steer_rad + 1e-12
        # the true map holds the hidden obstacles; the scenario's map does not
        assert log.true_grid.lethal.sum() > scn.grid.lethal.sum()


def test_deterministic_without_threads(hidden_field):
    a = drive(hidden_field, replanner="local", seed=5, threaded=False, roulette={"chance": 80})
    b = drive(hidden_field, replanner="local", seed=5, threaded=False, roulette={"chance": 80})
    np.testing.assert_array_equal(a.poses, b.poses)
    assert [e for e in a.events if e["kind"] == "roulette"] == [
        e for e in b.events if e["kind"] == "roulette"
    ]


def test_threaded_measured_latency(hidden_field):
    log = drive(hidden_field, replanner="incremental", threaded=True)
    assert log.outcome == "reached" and log.collisions == 0
    assert log.options["drive"]["threaded"] is True
    for r in log.replans:  # the new path is adopted after the measured planning time
        assert r.latency_s == pytest.approx(r.elapsed_s, abs=1e-9)


def _corridor(**extra):
    d = {
        "map": {"size_m": [70, 24], "terrain": {"uniform": 1.0}},
        "start": {"x": 5.5, "y": 12.5, "heading_deg": 0},
        "goal": {"x": 64.5, "y": 12.5},
    }
    d.update(extra)
    return scenario_from_dict(d)


def test_hidden_obstacle_on_the_goal_is_unreachable():
    scn = _corridor(hidden_obstacles=[{"shape": "rectangle", "center": [64.5, 12.5], "size": 2}])
    for rp in REPLANNERS:
        log = drive(scn, replanner=rp, threaded=False)
        assert log.outcome == "unreachable" and not log.reached
        assert "goal" in log.reason
        assert log.collisions == 0


def test_walled_off_goal_is_unreachable_with_a_reason():
    scn = _corridor(
        hidden_obstacles=[
            {
                "shape": "line",
                "center": [40.0, 12.0],
                "half_length": 12.5,
                "orientation": "vertical",
            }
        ]
    )
    for rp in REPLANNERS:
        log = drive(scn, replanner=rp, threaded=False)
        assert log.outcome == "unreachable" and log.reason, rp
        assert log.collisions == 0


def test_failsafe_stops_until_the_slow_plan_is_ready():
    scn = _corridor(hidden_obstacles=[{"shape": "rectangle", "center": [30.0, 12.5], "size": 2.5}])
    slow = drive(scn, replanner="full", threaded=False, latency_model="fixed", latency_s=8.0)
    kinds = [e["kind"] for e in slow.events]
    assert slow.outcome == "reached" and slow.collisions == 0
    assert "failsafe-brake" in kinds and "failsafe-resume" in kinds
    r = slow.replans[0]
    assert r.latency_s == pytest.approx(8.0)
    waiting = (slow.times > r.time + 1.5) & (slow.times < r.time + 8.0)
    assert slow.speeds[waiting].min() == 0.0  # stopped while the planner was busy
    # it stopped before the obstacle (x 27.5..32.5) with the body clear of it
    x_stop = slow.poses[waiting, 0].max()
    assert x_stop + scn.vehicle.length_m < 27.5
    fast = drive(scn, replanner="full", threaded=False)
    assert "failsafe-brake" not in [e["kind"] for e in fast.events]
    assert fast.drive_time_s < slow.drive_time_s


def test_off_course_triggers_a_replan_from_the_current_pose():
    scn = _corridor(start={"x": 30.5, "y": 12.5, "heading_deg": 180})  # facing away from the goal
    log = drive(scn, replanner="local", threaded=False, replan={"kinematic_start": False})
    reasons = [r.reason for r in log.replans]
    assert "off-course" in reasons
    assert any(e["kind"] == "off-course" for e in log.events)
    assert log.outcome == "reached" and log.collisions == 0


def test_moving_obstacle_leaves_no_wall_and_the_vehicle_crosses_its_track():
    # An animal crosses the whole corridor (bottom to top) ahead of the vehicle.
    scn = _corridor(
        moving_obstacles=[
            {"shape": "circle", "center": [28.0, -1.0], "radius": 1.0, "velocity_mps": [0.0, 1.6]}
        ]
    )
    for rp in REPLANNERS:
        log = drive(scn, replanner=rp, threaded=False)
        assert log.outcome == "reached" and log.collisions == 0, (rp, log.reason)
        known = np.array(scn.grid.cost)
        marked = np.zeros(known.shape, bool)
        for _, cells, costs in log.map_changes:
            known[cells[:, 1], cells[:, 0]] = costs
            marked[cells[:, 1], cells[:, 0]] |= np.isinf(costs)
        assert marked.sum() > 12  # it was seen in many places...
        assert np.isinf(known).sum() <= 9  # ...but the known map keeps at most its footprint
        # the vehicle drove across cells the animal had covered
        swept = log.true_grid.lethal & ~scn.grid.lethal
        c = log.true_grid.world_to_cells(log.poses[:, :2])
        assert swept[c[:, 1], c[:, 0]].any()


def test_jsonl_round_trip(tmp_path, hidden_field):
    log = drive(hidden_field, replanner="local", seed=2, threaded=False, roulette={"chance": 60})
    p = log.save_jsonl(tmp_path / "drive.jsonl")
    back = DriveLog.load_jsonl(p)
    assert back.outcome == log.outcome and back.reason == log.reason
    for name in ("times", "poses", "speeds", "steering", "cross_track_error"):
        np.testing.assert_array_equal(getattr(back, name), getattr(log, name))
    assert back.replans == log.replans and back.events == log.events
    assert back.true_grid == log.true_grid
    assert len(back.paths) == len(log.paths) and all(
        np.array_equal(a[1], b[1]) for a, b in zip(back.paths, log.paths, strict=False)
    )
    assert len(back.map_changes) == len(log.map_changes)
    for (ta, ca, ka), (tb, cb, kb) in zip(back.map_changes, log.map_changes, strict=False):
        assert ta == tb and np.array_equal(ca, cb) and np.array_equal(ka, kb)
    assert back.summary() == log.summary()
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"type": "step"}\nnot json\n')
    with pytest.raises(InvalidParameter, match=r"bad\.jsonl:2"):
        DriveLog.load_jsonl(bad)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"sensor": {"range_m": -1.0}}, "range_m"),
        ({"sensor": {"rnage_m": 5.0}}, "rnage_m"),
        ({"tracker": {"method": "magic"}}, "method"),
        ({"tracker": {"lookahead_m": 0}}, "lookahead_m"),
        ({"speed": {"lateral_accel_mps2": -2}}, "lateral_accel_mps2"),
        ({"roulette": {"chance": 0}}, "chance"),
        ({"dt_s": 0.0}, "dt_s"),
        ({"latency_model": "psychic"}, "latency_model"),
        ({"warp": 9}, "warp"),
        ({"replanner": "teleport"}, "replanner"),
        ({"seed": -1}, "seed"),
    ],
)
def test_bad_options_name_the_field(kwargs, field):
    with pytest.raises(InvalidParameter, match=field):
        drive(_corridor(), **kwargs)


def test_drive_section_of_a_scenario():
    scn = _corridor(
        drive={
            "replanner": "full",
            "dt_s": 0.2,
            "sensor": {"range_m": 8},
            "roulette": {"chance": 50},
        }
    )
    log = drive(scn, threaded=False)
    assert log.replanner == "full" and log.options["drive"]["dt_s"] == 0.2
    assert log.options["sensor"]["range_m"] == 8.0 and log.options["roulette"]["chance"] == 50
    assert np.allclose(np.diff(log.times)[:-1], 0.2)
    with pytest.raises(ScenarioError, match=r"sensor\.range_m"):
        _corridor(drive={"sensor": {"range_m": -3}})
    with pytest.raises(ScenarioError, match="bogus"):
        _corridor(drive={"bogus": 1})
    parts = validate_drive_section({"threaded": False})
    assert parts["options"] == DriveOptions(threaded=False)


def test_timeout_outcome():
    log = drive(_corridor(), threaded=False, max_time_s=3.0)
    assert log.outcome == "timeout" and log.drive_time_s == pytest.approx(3.0)


def test_speed_limits_terrain_and_curvature():
    slow = _corridor(map={"size_m": [70, 24], "terrain": {"uniform": 4.0}})
    log = drive(slow, threaded=False, speed={"reference_cost": 2.0})
    assert log.speeds.max() <= 2.235 * 0.5 + 1e-9  # nominal x c_ref / c
    log2 = drive(_corridor(), threaded=False)
    assert log2.speeds.max() == pytest.approx(2.235, abs=1e-6)
    assert math.isclose(log2.distance_m, log2.speeds[:-1].sum() * 0.1, rel_tol=0.05)


def test_animation_and_plot(tmp_path, hidden_field):
    pytest.importorskip("PIL")
    from terrapath.viz.animate import animate_drive, plot_drive

    log = drive(
        load_scenario("seed-field-hidden"), replanner="local", threaded=False, max_time_s=20.0
    )
    out = animate_drive(log, load_scenario("seed-field-hidden"), tmp_path / "d.gif", max_frames=12)
    from PIL import Image

    with Image.open(out) as im:
        assert im.n_frames == 12
    ax = plot_drive(log, hidden_field)
    assert ax.get_title()
    with pytest.raises(InvalidParameter, match="avi"):
        animate_drive(log, hidden_field, tmp_path / "d.avi")
    ax.figure.clf()


def test_obstacle_on_driven_part_is_ignored():
    """An obstacle that crosses the path behind the vehicle is seen but triggers no re-plan."""
    scn = _corridor(
        moving_obstacles=[
            {"shape": "circle", "center": [10.0, -2.0], "radius": 1.0, "velocity_mps": [0.0, 1.5]}
        ]
    )
    log = drive(scn, replanner="local", threaded=False, sensor={"fov_deg": 360, "range_m": 40})
    seen_behind = [t for t, cells, costs in log.map_changes if np.isinf(costs).any()]
    assert seen_behind  # the sensor did report it
    assert log.outcome == "reached" and not log.replans
    assert (
        RectangleObstacle((10.0, 12.5), 0.4).rasterize(log.true_grid).any()
    )  # it crossed the path
