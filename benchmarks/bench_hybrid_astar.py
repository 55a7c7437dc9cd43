"""Hybrid A* planning time on two maps, with the figures the README quotes.

* ``nav2-384``: 384 x 384 cells at 0.25 m (96 x 96 m, 147k cells, like nav2 Smac's published test
  map, a costmap with a central lethal block), plus a few smaller lethal blocks, uniform cost 1.
  Queries: random free start/goal pairs 40-90 m apart with random start and goal headings.
* ``km-0.5``: 1 km x 1 km at 0.5 m (2000 x 2000 cells) with sparse lethal discs and smooth terrain
  cost in [1, 2]. Queries: random free pairs 500 m apart (+/- 1 m) with random headings.

Every query is planned cold for the heuristic (a new goal: the lazy backward search starts from
scratch) with the default options (Dubins, 72 headings, analytic expansion, smoothing) unless
``--reverse`` / ``--no-smooth`` are given; the table gives the median, 90th percentile and worst
planning time over the queries (each the best of ``--repeat`` runs with the caches of that goal
cleared), expansions, the summed curve length and the share of queries that reached the goal.

``--compare`` also runs the previous defaults (``obstacle_heuristic="lazy"``: the lazy
backward search resumed for every cell; ``analytic_all_words=False``: a shot tries only the
shortest Dubins curve) on the same queries, alternating old and new query by query, and prints
the new / old ratios (the other changes of that work, the clearance shortcut, the tie-broken
backward search and the coarse shot check, are not options and speed up both). The goal line
is issue 15's for ``nav2-384``: median <= 5 ms, p90 <= 30 ms, worst <= 150 ms.

Usage::

    python benchmarks/bench_hybrid_astar.py [--queries N] [--repeat K] [--reverse] [--no-smooth]
        [--map NAME] [--compare]
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import time
from dataclasses import replace

import numpy as np

from terrapath.maps.grid import GridMap
from terrapath.motion.primitives import body_overlaps_lethal
from terrapath.motion.vehicle import Vehicle
from terrapath.search import hybrid_astar as H
from terrapath.search.hybrid_astar import HybridAStarOptions, plan_hybrid_astar

CAR = Vehicle()
#: issue 15's goals for nav2-384, ms
GOALS = {"median_ms": 5.0, "p90_ms": 30.0, "worst_ms": 150.0}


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


def run(
    name: str, grid: GridMap, qs: list[tuple], variants: dict[str, HybridAStarOptions], repeat: int
) -> dict[str, dict]:
    """Every variant on every query, alternating variants query by query (a loaded machine
    slows them alike); the row of each variant."""
    for opts in variants.values():  # warm-up (JIT, tables, clearance)
        for s, g, hs, hg in qs[:2]:
            plan_hybrid_astar(grid, s, g, opts, heading=hs, goal_heading=hg)
    acc: dict[str, dict[str, list]] = {
        v: {"times": [], "exps": [], "length": [], "reached": []} for v in variants
    }
    for s, g, hs, hg in qs:
        for v, opts in variants.items():
            best = math.inf
            for _ in range(repeat):
                H._BACKWARD.clear()  # cold heuristic: a new goal each time
                t = time.perf_counter()
                res = plan_hybrid_astar(grid, s, g, opts, heading=hs, goal_heading=hg)
                best = min(best, time.perf_counter() - t)
            a = acc[v]
            a["times"].append(best)
            a["exps"].append(res.expansions)
            a["length"].append(res.stats.get("curve_length_m", math.nan))
            a["reached"].append(res.reached_goal)
    rows = {}
    for v, a in acc.items():
        times = sorted(a["times"])
        rows[v] = {
            "map": name,
            "variant": v,
            "queries": len(qs),
            "median_ms": 1e3 * statistics.median(times),
            "p90_ms": 1e3 * times[int(0.9 * (len(times) - 1))],
            "worst_ms": 1e3 * times[-1],
            "median_expansions": statistics.median(a["exps"]),
            "length_m": sum(a["length"]),
            "reached": sum(a["reached"]),
        }
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--queries", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--reverse", action="store_true", help="Reeds-Shepp (reverse allowed)")
    ap.add_argument("--no-smooth", action="store_true")
    ap.add_argument("--map", choices=["nav2-384", "km-0.5", "all"], default="all")
    ap.add_argument(
        "--compare", action="store_true", help="also the previous defaults, and new / old ratios"
    )
    args = ap.parse_args()
    opts = HybridAStarOptions(
        motion_model="reeds-shepp" if args.reverse else "dubins", smooth=not args.no_smooth
    )
    variants = {"new": opts}
    if args.compare:
        variants["old"] = replace(opts, obstacle_heuristic="lazy", analytic_all_words=False)
    print(
        f"# hybrid-astar, {opts.motion_model}, smooth={opts.smooth}; "
        f"{platform.processor() or platform.machine()}, python {platform.python_version()}"
    )
    tables = []
    if args.map in ("nav2-384", "all"):
        g = nav2_like_map()
        qs = queries(g, args.queries, 40.0, 90.0, 7)
        tables.append(run("nav2-384 (0.25 m)", g, qs, variants, args.repeat))
    if args.map in ("km-0.5", "all"):
        g = km_map()
        qs = queries(g, args.queries, 499.0, 501.0, 11)
        tables.append(run("km-0.5 (2000^2, 500 m)", g, qs, variants, args.repeat))
    print(
        "| map | variant | queries | median ms | p90 ms | worst ms | median expansions "
        "| length m | reached |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for rows in tables:
        for r in rows.values():
            print(
                f"| {r['map']} | {r['variant']} | {r['queries']} | {r['median_ms']:.2f} | "
                f"{r['p90_ms']:.2f} | {r['worst_ms']:.1f} | {r['median_expansions']:.0f} | "
                f"{r['length_m']:.1f} | {r['reached']}/{r['queries']} |"
            )
    for rows in tables:
        new = rows["new"]
        if new["map"].startswith("nav2"):
            verdict = ", ".join(
                f"{k[:-3]} {new[k]:.2f} ms {'<=' if new[k] <= v else '>'} {v:g}"
                for k, v in GOALS.items()
            )
            print(f"# {new['map']} against issue 15's goals: {verdict}")
        if "old" in rows:
            old = rows["old"]
            ratios = ", ".join(
                f"{k[:-3]} {new[k] / old[k]:.3f}" for k in ("median_ms", "p90_ms", "worst_ms")
            )
            print(
                f"# {new['map']} new / old: {ratios}; length {new['length_m'] / old['length_m']:.3f}"
            )


if __name__ == "__main__":
    main()
