"""steering-lattice vs terrapath grid A* on the report's scenarios, in one run.

Scenarios: ``seed-field`` (the report's 100 x 100 m field, random terrain cost and a dozen
obstacles; start heading east) and ``u-turn`` (the report's Figure 11 case: start and goal 6 m
apart either side of a wall, the start facing away; the scenario's goal heading is north).

Each planner is timed ``--repeat`` times per query (after one warm-up call that also compiles the
kernels) and the median is shown, in milliseconds. Grid A* plans for a point on the map inflated
by the vehicle's half width (as ``plan_scenario`` does; the inflation is done once, outside the
timing); steering-lattice plans on the raw map with the scenario's start heading and goal heading.
The report's Field D* planner (delta 6, heuristic weight 20, steering weight 15) took 1.8 s on
this kind of field in MATLAB on a 2012 laptop.

Rows: the default (cost-to-go heuristic, weight 1.4: objective at most 1.4 x optimal), the same
with the per-(map, goal) cost-to-go fields recomputed on every call (a first query), the optimal
``w = 1`` searches with either heuristic, and weighted/binned variants. ``exp`` is expansions,
``cost`` the line integral, ``objective`` adds the turn penalties (the quantity the search
minimises; compare it across rows). Other processes sharing the CPU inflate the times: compare
rows of one run.

Usage::

    python benchmarks/bench_steering_lattice.py [--repeat K]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

from terrapath.scenarios import load_scenario
from terrapath.search import steering_lattice
from terrapath.search.astar import plan_astar
from terrapath.search.steering_lattice import SteeringLatticeOptions, plan_steering_lattice

CONFIGS = [
    # (label, options, drop the cached cost-to-go fields before every call)
    ("lattice default (ctg, w=1.4)", SteeringLatticeOptions(), False),
    ("  same, fields not cached", SteeringLatticeOptions(), True),
    ("lattice ctg w=1 (optimal)", SteeringLatticeOptions.optimal(), False),
    ("lattice ctg w=1.2", SteeringLatticeOptions(heuristic_weight=1.2), False),
    ("lattice euclid w=1 (optimal)", SteeringLatticeOptions.optimal(heuristic="euclidean"), False),
    (
        "lattice euclid w=1.5",
        SteeringLatticeOptions(heuristic="euclidean", heuristic_weight=1.5),
        False,
    ),
    (
        "lattice euclid w=2",
        SteeringLatticeOptions(heuristic="euclidean", heuristic_weight=2.0),
        False,
    ),
    ("lattice ctg w=1, 16 bins", SteeringLatticeOptions.optimal(n_heading_bins=16), False),
    ("lattice report (euclid w=20)", SteeringLatticeOptions.report(), False),
]


def median_ms(fn, repeat: int):
    res = fn()  # warm-up (and compilation on the first call)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3, res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=21, help="timed calls per planner and scenario")
    args = ap.parse_args()
    print(
        f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"median of {args.repeat} calls"
    )
    header = f"{'scenario':<11} {'planner':<30} {'ms':>9} {'status':<12} {'exp':>8} {'cost':>9} {'objective':>9}"
    print(header)
    print("-" * len(header))
    for name in ("seed-field", "u-turn"):
        scn = load_scenario(name)
        inflated = scn.grid.inflate_for(scn.vehicle)
        ms, res = median_ms(
            lambda scn=scn, inflated=inflated: plan_astar(
                inflated, scn.start, scn.goal, heading=scn.heading
            ),
            args.repeat,
        )
        print(
            f"{name:<11} {'astar (inflated map)':<30} {ms:9.3f} {res.status.value:<12} {res.expansions:8d} "
            f"{res.cost:9.2f} {'':>9}"
        )
        for label, opts, cold in CONFIGS:

            def run(scn=scn, opts=opts, cold=cold):
                if cold:
                    steering_lattice._FIELDS.clear()  # time the per-(map, goal) set-up too
                return plan_steering_lattice(
                    scn.grid,
                    scn.start,
                    scn.goal,
                    opts,
                    heading=scn.heading,
                    goal_heading=scn.goal_heading,
                    vehicle=scn.vehicle,
                )

            ms, res = median_ms(run, args.repeat)
            obj = res.stats.get("objective", float("inf"))
            print(
                f"{name:<11} {label:<30} {ms:9.3f} {res.status.value:<12} {res.expansions:8d} "
                f"{res.cost:9.2f} {obj:9.2f}"
            )


if __name__ == "__main__":
    main()
