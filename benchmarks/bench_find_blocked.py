"""Per-call time of the drive's path check, ``terrapath.drive.replan.find_blocked``.

The check runs at every control step where the known map changed or the path is blocked, so it
must stay cheap. Paths: the Field D* and A* plans of ``seed-field`` on the drive's planning map
(the known map inflated by the inscribed radius plus the safety margin), densified to the
tracker's 1 m nodes; checked from the start (the whole path) and from half-way, free and with a
lethal disc dropped across the path (the blocked case walks on to where the path leaves it).

Usage::

    python benchmarks/bench_find_blocked.py [--repeat N]
"""

from __future__ import annotations

import argparse
import functools
import platform
import statistics
import time

import numpy as np

from terrapath.drive.options import ReplanOptions
from terrapath.drive.replan import PlanningMap, find_blocked
from terrapath.drive.tracker import TrackPath
from terrapath.scenarios.loader import load_scenario
from terrapath.search.planner import plan


def _time_us(fn, repeat: int) -> float:
    """Median per-call microseconds over ``repeat`` blocks of 50 calls."""
    fn()  # compile / warm
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(50):
            fn()
        times.append((time.perf_counter() - t0) / 50 * 1e6)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    scn = load_scenario("seed-field")
    grid = scn.grid
    radius = scn.vehicle.width_m / 2 + ReplanOptions().safety_margin_m
    goal = (float(scn.goal[0]), float(scn.goal[1]))
    print(f"python {platform.python_version()}, {platform.machine()}; seed-field {grid.shape}")
    print(f"{'path':<14} {'case':<22} {'us/call':>9}")
    for method in ("field-dstar", "astar"):
        planning = PlanningMap(grid, grid.cost, radius, goal)
        res = plan(planning.grid(), scn.start, scn.goal, method)
        assert res.path is not None
        track = TrackPath(res.path.xy, grid.resolution)
        known = np.isinf(grid.cost)
        mid = track.point_at(0.5 * track.length)
        cases = {"free, from start": 0.0, "free, from half-way": 0.5 * track.length}
        for case, s_from in cases.items():
            assert (
                find_blocked(track, s_from, planning.cost, grid, known, (-50.0, -50.0), 1.0) is None
            )
            call = functools.partial(
                find_blocked, track, s_from, planning.cost, grid, known, (-50.0, -50.0), 1.0
            )
            us = _time_us(call, args.repeat)
            print(f"{method:<14} {case:<22} {us:9.1f}")
        # A lethal disc of radius 2 m across the path, 3/4 of the way along.
        ix, iy = grid.world_to_cells(track.point_at(0.75 * track.length))
        cells = np.array(
            [[x, y] for x in range(ix - 2, ix + 3) for y in range(iy - 2, iy + 3)], np.int64
        )
        planning.apply(cells, np.full(len(cells), np.inf))
        hit = find_blocked(track, 0.0, planning.cost, grid, known, tuple(mid), 1.0)
        assert hit is not None and hit[1] is not None
        call = functools.partial(
            find_blocked, track, 0.0, planning.cost, grid, known, tuple(mid), 1.0
        )
        us = _time_us(call, args.repeat)
        print(f"{method:<14} {'blocked, from start':<22} {us:9.1f}")
        print(
            f"{'':<14} path {track.length:.1f} m, {len(track)} nodes; blocked {hit[0]:.2f}-{hit[1]:.2f} m"
        )


if __name__ == "__main__":
    main()
