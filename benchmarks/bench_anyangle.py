"""Any-angle planners against terrapath's own 8-connected A*, in one run.

Workloads:

* ``seed-field``: the embedded 100 x 100 m scenario (start (10, 10), goal (90, 90)), planned on the
  map inflated by the vehicle's inscribed radius, as ``plan_scenario`` does. Goal: every method
  under 10 ms.
* ``terrain1000``: a 1000 x 1000 map of random terrain (cost uniform in [1, 3] per cell) with 60
  lethal discs, and queries longer than 700 cells, between cell centres (the map and queries of
  ``bench_astar.py``). Goal: each any-angle method within 3x of A*'s time on the same queries.

Every method importable from ``terrapath.search.planner.METHODS`` among ``astar``, ``astar-smooth``,
``theta-star``, ``lazy-theta-star`` and ``field-dstar`` runs on the same queries. Each query is
planned once to warm up (numba compilation, per-map buffers), then timed ``--repeat`` times and
the best time kept. The table shows, per method, the median over the queries of the time (ms), of
the ratio time / A* time, and of the ratio cost / A* cost (the exact line integral of both paths).
On the weighted terrain ``astar`` moves on to a landmark heuristic once the map's queries have
paid for it (``terrapath.search.astar``, ALT); "astar (octile)" is A* that never does
(``plan_astar_canonical``), and "time / A* (octile)" the ratio to it.

Usage::

    python benchmarks/bench_anyangle.py [--quick] [--queries N] [--repeat K]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

from terrapath.maps.grid import GridMap
from terrapath.scenarios import load_scenario
from terrapath.search.astar import plan_astar_canonical
from terrapath.search.planner import METHODS, method_options, plan

CANDIDATES = ["astar", "astar-smooth", "theta-star", "lazy-theta-star", "field-dstar"]
#: A* that never moves on to landmarks (``plan_astar_canonical``: the octile x min-cost
#: heuristic on weighted maps, what ``astar`` is on a map's first queries).
OCTILE = "astar (octile)"


def terrain_queries(n: int, size: int = 1000, seed: int = 7):
    """The 1000 x 1000 terrain map of ``bench_astar.py`` and ``n`` long queries (world metres)."""
    rng = np.random.default_rng(seed)
    cost = rng.uniform(1.0, 3.0, (size, size))
    yy, xx = np.mgrid[0:size, 0:size]
    for _ in range(60):
        cx, cy = rng.uniform(0, size, 2)
        r = rng.uniform(5, 30)
        cost[(xx - cx) ** 2 + (yy - cy) ** 2 <= r * r] = np.inf
    grid = GridMap(cost)
    free = np.argwhere(np.isfinite(cost))
    queries = []
    while len(queries) < n:
        a, b = free[rng.integers(len(free))], free[rng.integers(len(free))]
        if np.hypot(*(a - b)) > 0.7 * size:
            queries.append(
                (grid.cell_center(int(a[1]), int(a[0])), grid.cell_center(int(b[1]), int(b[0])))
            )
    return grid, queries


def seed_field_queries():
    scn = load_scenario("seed-field")
    return scn.grid.inflate_for(scn.vehicle), [(scn.start, scn.goal)]


def _plan(grid, start, goal, method):
    if method == OCTILE:
        return plan_astar_canonical(grid, start, goal)
    return plan(grid, start, goal, method=method)


def time_query(grid, start, goal, method, repeat):
    res = _plan(grid, start, goal, method)  # warm-up
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = _plan(grid, start, goal, method)
        best = min(best, time.perf_counter() - t0)
    return best, res


def run(label, grid, queries, methods, repeat):
    print(
        f"\n## {label}: {grid.shape[1]} x {grid.shape[0]} cells, {len(queries)} queries, best of {repeat}"
    )
    times = {m: [] for m in methods}
    costs = {m: [] for m in methods}
    for s, g in queries:
        for m in methods:
            dt, res = time_query(grid, s, g, m, repeat)
            times[m].append(dt)
            costs[m].append(res.cost)
    print("| method | median ms | max ms | time / A* | time / A* (octile) | cost / A* |")
    print("|---|---:|---:|---:|---:|---:|")
    for m in methods:
        t_ratio = statistics.median(a / b for a, b in zip(times[m], times["astar"], strict=True))
        o_ratio = statistics.median(a / b for a, b in zip(times[m], times[OCTILE], strict=True))
        c_ratio = statistics.median(a / b for a, b in zip(costs[m], costs["astar"], strict=True))
        print(
            f"| {m} | {statistics.median(times[m]) * 1e3:.2f} | {max(times[m]) * 1e3:.2f} "
            f"| {t_ratio:.2f} | {o_ratio:.2f} | {c_ratio:.4f} |"
        )
    return times


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 terrain queries, 2 repeats")
    ap.add_argument("--queries", type=int, default=5, help="terrain queries (default 5)")
    ap.add_argument(
        "--repeat", type=int, default=3, help="timed runs per query, best kept (default 3)"
    )
    args = ap.parse_args(argv)
    nq, rep = (2, 2) if args.quick else (args.queries, args.repeat)
    methods = []
    for m in CANDIDATES:
        try:
            method_options(m)  # imports the adapter: skip a method registered but not importable
        except (ImportError, KeyError, ValueError) as exc:
            if m in METHODS:
                print(f"(skipping {m}: {exc})")
            continue
        methods.append(m)
        if m == "astar":
            methods.append(OCTILE)
    print(
        f"# any-angle planners vs terrapath A* ({platform.processor() or platform.machine()}, "
        f"Python {platform.python_version()}); methods: {', '.join(methods)}"
    )
    seed = run(
        "seed-field (inflated for the vehicle)", *seed_field_queries(), methods, max(rep, 10)
    )
    terrain = run("terrain1000 (cost 1-3 + 60 discs)", *terrain_queries(nq), methods, rep)
    print("\n## goals")
    for m in methods:
        ok = max(seed[m]) < 0.010
        print(
            f"- {m}: seed-field {max(seed[m]) * 1e3:.2f} ms ({'ok' if ok else 'MISSED'}: < 10 ms)"
        )
    for m in methods:
        if m in ("astar", OCTILE):
            continue
        r = statistics.median(a / b for a, b in zip(terrain[m], terrain["astar"], strict=True))
        o = statistics.median(a / b for a, b in zip(terrain[m], terrain[OCTILE], strict=True))
        print(
            f"- {m}: terrain1000 {r:.2f}x A* ({'ok' if r <= 1.5 else 'MISSED'}: <= 1.5x, "
            f"issue 15), {o:.2f}x A* with the octile heuristic"
        )


if __name__ == "__main__":
    main()
