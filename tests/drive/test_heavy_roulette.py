"""Heavy roulette with the moving animal (issue 13): no collision caused by the vehicle.

``seed-field-hidden`` with its animal and ``roulette.chance = 100`` (deterministic drives):
every drive reaches the goal or says why not, and ``log.collisions`` -- the contacts the
vehicle drove into, as opposed to an animal walking into it
(``collisions_caused_by_others``) -- is 0. The slice holds seeds 61 and 85, which ended in a
collision (local, incremental) before the back-up checks the ground it backs onto against
the animal's predicted disc; out/ sweeps of seeds 0-99 x the three re-planners are in
docs/design-notes.md. ``TERRAPATH_FULL=1`` runs seeds 0-99.
"""

from __future__ import annotations

import os

import pytest

from reference import static_body_hits
from terrapath.drive.simulator import drive
from terrapath.scenarios import load_scenario

FULL = os.environ.get("TERRAPATH_FULL") == "1"
SEEDS = range(100) if FULL else (61, 85, 3, 17, 42)


@pytest.fixture(scope="module")
def field():
    scn = load_scenario("seed-field-hidden")
    assert scn.moving_obstacles  # the animal is in
    return scn


@pytest.mark.parametrize("replanner", ["local", "full", "incremental"])
def test_heavy_roulette_has_no_collision_caused_by_the_vehicle(field, replanner: str) -> None:
    for seed in SEEDS:
        log = drive(
            field,
            replanner=replanner,
            seed=seed,
            threaded=False,
            roulette={"chance": 100},
            max_time_s=300,
        )
        assert log.options["drive"]["deterministic"] is True
        assert log.collisions == 0, (seed, log.reason)
        assert log.outcome in ("reached", "unreachable"), (seed, log.outcome, log.reason)
        assert log.outcome == "reached" or log.reason, seed
        assert static_body_hits(log, field) == 0, seed
