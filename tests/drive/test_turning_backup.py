"""Recovery back-ups turn the way the vehicle must go (the start of a three-point turn).

``seed-field-dense`` with astar (a point-robot grid path) and the incremental re-planner, seed
1, ``roulette.chance = 100``: the vehicle drives into a 2 m corridor closed by a roulette
obstacle and the path turns back. With straight back-ups each forward try at full lock turned
it by about 40 degrees and the drive ended ``unreachable`` after 5 recoveries (after commit
9fd9bc7, whose changes moved the trajectory into the pocket); a back-up that reverses with the
tracker's steering mirrored turns it further each time, and the drive reaches the goal.
"""

from __future__ import annotations

import numpy as np

from reference import static_body_hits
from terrapath.drive.simulator import drive
from terrapath.scenarios import load_scenario


def test_pocket_drive_reaches_with_turning_backups() -> None:
    scn = load_scenario("seed-field-dense")
    log = drive(
        scn,
        replanner="incremental",
        seed=1,
        threaded=False,
        roulette={"chance": 100},
        replan={"method": "astar"},
    )
    assert log.outcome == "reached", log.reason
    assert log.collisions == 0
    assert static_body_hits(log, scn) == 0
    # at least one recovery back-up turned the vehicle (heading changed while reversing)
    rec = [e["time"] for e in log.events if e["kind"] == "recovery"]
    assert rec
    turned = False
    for t in rec:
        k = int(np.searchsorted(log.times, t))
        j = min(k + 20, len(log.times) - 1)  # 2 s into the back-up
        dyaw = np.angle(np.exp(1j * (log.poses[j, 2] - log.poses[k, 2])))
        turned |= bool(abs(dyaw) > 0.05)
    assert turned
