"""Hybrid A* planning time on two maps, with the figures the README quotes.

* ``nav2-384``: 384 x 384 cells at 0.25 m (96 x 96 m, 147k cells, like nav2 Smac's published test
  map, a costmap with a central lethal block), plus a few smaller lethal blocks, uniform cost 1.
  Queries: random free start/goal pairs 40-90 m apart with random start and goal headings.
* ``km-0.5``: 1 km x 1 km at 0.5 m (2000 x 2000 cells) with sparse lethal discs and smooth terrain
  cost in [1, 2]. Queries: random free pairs 500 m apart (+/- 1 m) with random headings.

Every query is planned cold for the heuristic (a new goal: the lazy backward search starts from
scratch) with the default options (Dubins, 72 headings, analytic expansion, smoothing) unless
``--reverse`` / ``--no-smooth`` are given; the table gives the median and 90th percentile
planning time over the queries (each the best of ``--repeat`` runs with the caches of that goal
cleared), expansions, and the share of queries that reached the goal.

Usage::

    python benchmarks/bench_hybrid_astar.py [--queries N] [--repeat K] [--reverse] [--no-smooth] [--map NAME]
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import time

import numpy as np

from terrapath.maps.grid import GridMap
from terrapath.motion.primitives import body_overlaps_lethal
from terrapath.motion.vehicle import Vehicle
from terrapath.search import hybrid_astar as H
from terrapath.search.hybrid_astar import HybridAStarOptions, plan_hybrid_astar

CAR = Vehicle()


def nav2_like_map() -> GridMap:
    """384 x 384 at 0.25 m: a central lethal block (1/4 of the side) and four smaller ones."""
    n = 384
    cost = np.ones((n, n))
    cost[n // 2 - 48 : n // 2 + 48, n // 2 - 48 : n // 2 + 48] = np.inf
    for cx, cy, h in ((70, 80, 14), (300, 90, 20), (90, 300, 18), (290, 310, 12)):
        cost[cy - h : cy + h, cx - h : cx + h] = np.inf
    return GridMap(cost, resolution=0.25)


def km_map(seed: int = 1) -> GridMap:
    """2000 x 2000 at 0.5 m: smooth terrain cost in [1, 2] and ~150 lethal discs of 2-8 m radius."""
    rng = np.random.default_rng(seed)
    n = 2000
    yy, xx = np.mgrid[0:n, 0:n] * 0.5
    terrain = 1.5 + 0.25 * np.sin(xx / 37.0) * np.cos(yy / 53.0) + 0.25 * np.sin((xx + yy) / 91.0)
    cost = np.clip(terrain, 1.0, 2.0)
    for _ in range(150):
        cx, cy = rng.uniform(0, 1000, 2)
        r = rng.uniform(2.0, 8.0)
        i0, i1 = int(max(0, (cy - r) / 0.5)), int(min(n, (cy + r) / 0.5 + 1))
        j0, j1 = int(max(0, (cx - r) / 0.5)), int(min(n, (cx + r) / 0.5 + 1))
        sub_y, sub_x = yy[i0:i1, j0:j1] + 0.25, xx[i0:i1, j0:j1] + 0.25
        disc = (sub_x - cx) ** 2 + (sub_y - cy) ** 2 <= r * r
        cost[i0:i1, j0:j1][disc] = np.inf
    return GridMap(cost, resolution=0.5)


def queries(grid: GridMap, n: int, dmin: float, dmax: float, seed: int) -> list[tuple]:
    rng = np.random.default_rng(seed)
    w, h = grid.size_m
    out = []
    while len(out) < n:
        s = rng.uniform(3.0, [w - 3.0, h - 3.0])
        g = rng.uniform(3.0, [w - 3.0, h - 3.0])
        d = math.dist(s, g)
        if not dmin <= d <= dmax:
            # aim the goal at the wanted distance in a random direction
            a = rng.uniform(-math.pi, math.pi)
            r = rng.uniform(dmin, dmax)
            g = s + r * np.array([math.cos(a), math.sin(a)])
            if not (3.0 <= g[0] <= w - 3.0 and 3.0 <= g[1] <= h - 3.0):
                continue
        hs, hg = rng.uniform(-math.pi, math.pi, 2)
        if body_overlaps_lethal(grid, CAR, (*s, hs)) or body_overlaps_lethal(grid, CAR, (*g, hg)):
            continue
        out.append((tuple(s), tuple(g), float(hs), float(hg)))
    return out


def run(name: str, grid: GridMap, qs: list[tuple], opts: HybridAStarOptions, repeat: int) -> dict:
    plan_hybrid_astar(
        grid, qs[0][0], qs[0][1], opts, heading=qs[0][2], goal_heading=qs[0][3]
    )  # warm-up (JIT)
    times, exps, reached = [], [], 0
    for s, g, hs, hg in qs:
        best = math.inf
        for _ in range(repeat):
            H._BACKWARD.clear()  # cold heuristic: a new goal each time
            t = time.perf_counter()
            res = plan_hybrid_astar(grid, s, g, opts, heading=hs, goal_heading=hg)
            best = min(best, time.perf_counter() - t)
        times.append(best)
        exps.append(res.expansions)
        reached += res.reached_goal
    times.sort()
    return {
        "map": name,
        "queries": len(qs),
        "median_ms": 1e3 * statistics.median(times),
        "p90_ms": 1e3 * times[int(0.9 * (len(times) - 1))],
        "median_expansions": statistics.median(exps),
        "reached": reached,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--queries", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--reverse", action="store_true", help="Reeds-Shepp (reverse allowed)")
    ap.add_argument("--no-smooth", action="store_true")
    ap.add_argument("--map", choices=["nav2-384", "km-0.5", "all"], default="all")
    args = ap.parse_args()
    opts = HybridAStarOptions(
        motion_model="reeds-shepp" if args.reverse else "dubins", smooth=not args.no_smooth
    )
    print(
        f"# hybrid-astar, {opts.motion_model}, smooth={opts.smooth}; {platform.processor() or platform.machine()}, "
        f"python {platform.python_version()}"
    )
    rows = []
    if args.map in ("nav2-384", "all"):
        g = nav2_like_map()
        rows.append(
            run("nav2-384 (0.25 m)", g, queries(g, args.queries, 40.0, 90.0, 7), opts, args.repeat)
        )
    if args.map in ("km-0.5", "all"):
        g = km_map()
        rows.append(
            run(
                "km-0.5 (2000^2, 500 m)",
                g,
                queries(g, args.queries, 499.0, 501.0, 11),
                opts,
                args.repeat,
            )
        )
    print("| map | queries | median ms | p90 ms | median expansions | reached |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['map']} | {r['queries']} | {r['median_ms']:.2f} | {r['p90_ms']:.2f} | "
            f"{r['median_expansions']:.0f} | {r['reached']}/{r['queries']} |"
        )


if __name__ == "__main__":
    main()
