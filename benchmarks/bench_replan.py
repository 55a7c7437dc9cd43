"""Incremental re-planning (D* Lite, incremental Field D*) against fresh plans, in one run.

A vehicle drives the current path; every few metres an obstacle (a lethal disc) appears on the
path 10-20 m (seed-field) or 10-30 m (1000 x 1000 terrain) ahead of it, the planner is told the
disc's cells (``update``) and re-plans from the vehicle's position (``plan``). The re-plan time is
``update`` + ``plan``. In the same run the same query is planned fresh on the updated map:
``plan_astar`` / ``plan_field_dstar`` (its first call on a new map, which includes the per-map set-up
every fresh plan on a changed map pays, and a second call on the same map: search only). Every
incremental cost is checked against the fresh plan's (relative 1e-9).

Scenarios:

1. ``seed-field`` (the report's 100 x 100 m field): target median re-plan < 2 ms per method
   (the report: 19 ms A*, 50 ms Field D*, MATLAB 2012).
2. 1000 x 1000 random terrain (cost uniform in [1, 3], lethal discs): target median incremental
   re-plan <= 10 % of a fresh A* plan on the updated map.

Usage::

    python benchmarks/bench_replan.py [--quick] [--drives N] [--seed S]
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import sys
import time

import numpy as np

from terrapath.maps.grid import GridMap
from terrapath.scenarios.loader import load_scenario
from terrapath.search.astar import plan_astar
from terrapath.search.dstar_lite import IncrementalPlanner
from terrapath.search.field_dstar import plan_field_dstar

FRESH = {"astar": plan_astar, "field-dstar": plan_field_dstar}


def point_at(xy: np.ndarray, s: float) -> np.ndarray:
    """The point at arc length ``s`` (metres) along the polyline ``xy`` (clamped to its ends)."""
    seg = np.hypot(*np.diff(xy, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    if s >= cum[-1]:
        return xy[-1].copy()
    i = int(np.searchsorted(cum, s, side="right")) - 1
    t = (s - cum[i]) / seg[i] if seg[i] > 0 else 0.0
    return xy[i] + t * (xy[i + 1] - xy[i])


def disc_cells(grid: GridMap, centre: np.ndarray, radius_m: float) -> np.ndarray:
    """``(K, 2)`` cells ``(ix, iy)`` whose centres lie within ``radius_m`` of ``centre``."""
    ny, nx = grid.shape
    c = grid.world_to_grid(centre)
    r = grid.metres_to_cells(radius_m)
    ix = np.arange(max(0, int(c[0] - r) - 1), min(nx, int(c[0] + r) + 2))
    iy = np.arange(max(0, int(c[1] - r) - 1), min(ny, int(c[1] + r) + 2))
    X, Y = np.meshgrid(ix, iy)
    keep = (X + 0.5 - c[0]) ** 2 + (Y + 0.5 - c[1]) ** 2 <= r * r
    return np.stack([X[keep], Y[keep]], axis=1)


def drive(grid, start, goal, method, rng, ahead_m, radius_m, step_m, max_events, check=True):
    """One drive with obstacles popping up ahead; returns a list of per-event records."""
    inc = IncrementalPlanner(grid, goal=goal, method=method)
    t0 = time.perf_counter()
    res = inc.plan(start)
    first = time.perf_counter() - t0
    pos = np.asarray(start, dtype=float)
    goal_xy = np.asarray(goal, dtype=float)
    out = []
    for _ in range(max_events):
        if res.path is None or res.length < ahead_m[1] + step_m + 2 * radius_m:
            break
        pos = point_at(res.path.xy, step_m)
        centre = point_at(res.path.xy, step_m + rng.uniform(*ahead_m))
        cells = disc_cells(grid, centre, radius_m)
        # Never wall in the vehicle or the goal.
        vc = np.array(grid.world_to_cell(*pos))
        gc = np.array(grid.world_to_cell(*goal_xy))
        cells = cells[(np.abs(cells - vc).max(axis=1) > 1) & (np.abs(cells - gc).max(axis=1) > 1)]
        t0 = time.perf_counter()
        inc.update(cells, np.inf)
        res = inc.plan(pos)
        t_inc = time.perf_counter() - t0
        rec = {"inc": t_inc, "exp": res.expansions, "first": first}
        if check:
            snap = inc.grid
            t0 = time.perf_counter()
            f = FRESH[method](snap, pos, goal)
            rec["fresh_cold"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            f = FRESH[method](snap, pos, goal)
            rec["fresh"] = time.perf_counter() - t0
            rec["fresh_exp"] = f.expansions
            if method != "astar":
                # A* from the same place: a Field D* path may run along a cell edge, whose point
                # A* snaps to the cell on its north/east side; use a free cell that touches it.
                nudges = [(0.0, 0.0)] + [(dx, dy) for dx in (-1e-6, 1e-6) for dy in (-1e-6, 1e-6)]
                a_pos = next(
                    pos + d for d in np.array(nudges) if snap.cost_at(*(pos + d)) < math.inf
                )
                t0 = time.perf_counter()
                plan_astar(snap, a_pos, goal)
                rec["astar_cold"] = time.perf_counter() - t0
                t0 = time.perf_counter()
                plan_astar(snap, a_pos, goal)
                rec["astar"] = time.perf_counter() - t0
            else:
                rec["astar"], rec["astar_cold"] = rec["fresh"], rec["fresh_cold"]
            if not (math.isinf(f.cost) and math.isinf(res.cost)):
                rel = abs(res.cost - f.cost) / f.cost
                if rel > 1e-9:
                    raise AssertionError(
                        f"{method}: incremental cost {res.cost} != fresh {f.cost} (rel {rel:.2e})"
                    )
        out.append(rec)
    return out


def terrain_1000(seed: int) -> GridMap:
    """1000 x 1000 cells of 1 m: cost uniform in [1, 3], 300 lethal discs of radius 2-8 m."""
    rng = np.random.default_rng(seed)
    n = 1000
    cost = rng.uniform(1.0, 3.0, (n, n))
    Y, X = np.mgrid[0:n, 0:n]
    for _ in range(300):
        cx, cy, r = rng.uniform(0, n), rng.uniform(0, n), rng.uniform(2, 8)
        x0, x1 = int(max(0, cx - r - 1)), int(min(n, cx + r + 2))
        y0, y1 = int(max(0, cy - r - 1)), int(min(n, cy + r + 2))
        sub = (X[y0:y1, x0:x1] + 0.5 - cx) ** 2 + (Y[y0:y1, x0:x1] + 0.5 - cy) ** 2 <= r * r
        cost[y0:y1, x0:x1][sub] = np.inf
    for x, y in ((50, 50), (950, 950)):
        cost[y - 12 : y + 12, x - 12 : x + 12] = np.minimum(
            cost[y - 12 : y + 12, x - 12 : x + 12], 3.0
        )
    return GridMap(cost)


def ms(v: float) -> str:
    return f"{v * 1e3:8.3f}"


def report(title: str, recs: list[dict], method: str) -> dict:
    med = {
        k: statistics.median(r[k] for r in recs)
        for k in ("inc", "fresh", "fresh_cold", "astar", "astar_cold")
    }
    exp_inc = statistics.median(r["exp"] for r in recs)
    exp_fresh = statistics.median(r["fresh_exp"] for r in recs)
    print(
        f"{title:<16} {method:<12} {len(recs):5d} {ms(med['inc'])} {ms(max(r['inc'] for r in recs))} "
        f"{ms(med['fresh'])} {ms(med['astar'])} {ms(med['astar_cold'])} "
        f"{med['inc'] / med['astar']:7.3f} {med['inc'] / med['astar_cold']:7.3f} "
        f"{exp_inc:8.0f} {exp_fresh:8.0f}"
    )
    return med


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer drives (a smoke run)")
    ap.add_argument("--drives", type=int, default=None, help="drives per scenario and method")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    n_small = args.drives or (3 if args.quick else 20)
    n_big = args.drives or (1 if args.quick else 4)
    print(
        f"# bench_replan: python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}"
    )
    # Warm-up: compile every kernel outside the timings.
    g = GridMap(np.random.default_rng(0).uniform(1.0, 2.0, (30, 30)))
    for m in FRESH:
        drive(g, (2.5, 2.5), (27.5, 27.5), m, np.random.default_rng(0), (5, 8), 1.0, 2.0, 2)
    print(
        f"{'scenario':<16} {'method':<12} {'n':>5} {'inc ms':>8} {'max ms':>8} {'fresh ms':>8} {'A* ms':>8} "
        f"{'A*cold':>8} {'inc/A*':>7} {'/A*cold':>7} {'exp inc':>8} {'exp frsh':>8}"
    )
    ok = True
    scn = load_scenario("seed-field")
    for m in FRESH:
        rng = np.random.default_rng(args.seed)
        recs = []
        for _ in range(n_small):
            recs += drive(scn.grid, scn.start, scn.goal, m, rng, (10.0, 20.0), 1.5, 5.0, 30)
        med = report("seed-field", recs, m)
        ok &= med["inc"] < 2e-3
    big = terrain_1000(args.seed)
    for m in FRESH:
        rng = np.random.default_rng(args.seed + 1)
        recs = []
        for _ in range(n_big):
            recs += drive(big, (50.5, 50.5), (950.5, 950.5), m, rng, (10.0, 30.0), 3.0, 25.0, 12)
        med = report("terrain-1000", recs, m)
        ok &= med["inc"] <= 0.10 * med["astar"]
    print(
        "targets: seed-field median re-plan < 2 ms; 1000 x 1000 median re-plan <= 10% of a fresh A* "
        f"(search only, same map): {'met' if ok else 'NOT met'}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
