"""The adaptive planner against fine-grid A* on a large map with large open areas, in one run.

The map (``--size`` cells square, 10000 by default: 10^8 cells at 1 m) is open terrain of four
cost classes (1, 1.5, 2.5 and 4 per metre) in smooth regions about ``--region`` cells across,
with lethal rectangles and discs (about 5 % of the cells, up to size / 50 cells across) and rough
patches of per-cell random cost (about 1.6 %), start and goal in opposite corners. Both methods
plan the same queries with ``max_time_s=None``:

* ``method="adaptive"`` (:mod:`terrapath.search.adaptive`): the first query on the map builds
  the decomposition (its set-up, reported apart and included in the first-query time); a
  second run of the same query shows the search alone on the kept decomposition.
* ``method="astar"`` (exact 8-connected A*; the map is not uniform, so no jump points): its
  per-map arrays (half-costs, move mask) are built first and timed as its set-up.
* pyastar2d (when installed, ``pip install -e ".[bench]"``; ``--no-peers`` skips it), on the
  same map as float32 weights, its path scored with terrapath's cost model as in
  ``bench_astar.py`` (it may cut corners, so its cost can fall below the exact optimum).

It prints the times (wall and CPU seconds), the ratios A* / adaptive (search alone, and with
both set-ups included) and A* / pyastar2d, the relative cost gap (adaptive - A*) / A* and the
peak RSS after each phase. The adaptive
path is checked independently: every cell free, every step 8-connected, no diagonal past a
lethal cell. The adaptive caches are dropped before A* runs, so the peak RSS is the larger of
the two phases (about 3.6 GB at 10^8 cells, nearly all of it A*'s).

Usage::

    python benchmarks/bench_adaptive.py [--size 10000] [--region 1000] [--leaf 64] [--seed 1]
        [--queries 1] [--no-peers]
"""

from __future__ import annotations

import argparse
import math
import resource
import sys
import time

import numpy as np

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
import terrapath as tp
from bench_astar import PyAstar2d, score
from terrapath.maps.grid import GridMap

LEVELS = np.array([1.0, 1.5, 2.5, 4.0])


def open_terrain(n: int, region: int, seed: int) -> np.ndarray:
    """The benchmark map (module docstring), built in bands of rows to keep memory low."""
    rng = np.random.default_rng(seed)
    m = max(2, n // region) + 1  # coarse control points per side
    coarse = rng.random((m, m))
    thresholds = np.quantile(coarse, [0.35, 0.65, 0.85])
    cost = np.empty((n, n))
    t = np.linspace(0.0, m - 1.0, n)
    i0 = np.minimum(t.astype(np.int64), m - 2)
    fx = t - i0
    for r0 in range(0, n, 512):
        r1 = min(n, r0 + 512)
        j0, fy = i0[r0:r1, None], fx[r0:r1, None]
        a, b = coarse[j0, i0], coarse[j0, i0 + 1]
        c, d = coarse[j0 + 1, i0], coarse[j0 + 1, i0 + 1]
        v = (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy
        cost[r0:r1] = LEVELS[np.searchsorted(thresholds, v)]
    for _ in range(max(4, n * n // 150_000)):  # lethal rectangles and discs
        x, y = (int(v) for v in rng.integers(0, n, 2))
        w, h = (int(v) for v in rng.integers(5, max(6, n // 50), 2))
        if rng.random() < 0.5:
            cost[y : y + h, x : x + w] = np.inf
        else:
            r = w // 2
            y0, y1, x0, x1 = max(0, y - r), min(n, y + r + 1), max(0, x - r), min(n, x + r + 1)
            yy, xx = np.ogrid[y0:y1, x0:x1]
            cost[y0:y1, x0:x1][(yy - y) ** 2 + (xx - x) ** 2 <= r * r] = np.inf
    for _ in range(max(2, n * n // 2_000_000)):  # rough patches: every cell its own cost
        x, y = (int(v) for v in rng.integers(0, n, 2))
        w, h = (int(v) for v in rng.integers(20, max(21, n // 30), 2))
        sub = cost[y : y + h, x : x + w]
        fin = np.isfinite(sub)
        sub[fin] = rng.uniform(1.0, 4.0, int(fin.sum()))
    cost[:4, :4] = 1.0
    cost[-4:, -4:] = 1.0
    return cost


def queries(n: int, k: int, grid: GridMap, seed: int) -> list[tuple[tuple[float, float], ...]]:
    """Corner to corner, then ``k - 1`` random pairs of free cells at least n / 2 apart."""
    out = [((1.5, 1.5), (n - 1.5, n - 1.5))]
    rng = np.random.default_rng(seed + 1)
    while len(out) < k:
        (ax, ay), (bx, by) = rng.integers(0, n, (2, 2))
        if grid.lethal[ay, ax] or grid.lethal[by, bx] or math.hypot(ax - bx, ay - by) < n / 2:
            continue
        out.append(((ax + 0.5, ay + 0.5), (bx + 0.5, by + 0.5)))
    return out


def check_path(grid: GridMap, xy: np.ndarray) -> str:
    """'' when the path is a valid 8-connected cell path (free cells, corner rule), else why."""
    cells = np.floor(grid.world_to_grid(xy)).astype(np.int64)
    lethal = grid.lethal
    if lethal[cells[:, 1], cells[:, 0]].any():
        return "enters a lethal cell"
    d = np.diff(cells, axis=0)
    if len(d) and not (np.abs(d).max(axis=1) == 1).all():
        return "a step that is not an 8-connected move"
    diag = (d[:, 0] != 0) & (d[:, 1] != 0)
    x, y = cells[:-1, 0][diag], cells[:-1, 1][diag]
    if (lethal[y, x + d[diag, 0]] | lethal[y + d[diag, 1], x]).any():
        return "a diagonal past a lethal cell"
    return ""


class Clock:
    """Wall and CPU seconds of a block."""

    def __enter__(self) -> Clock:
        self.w, self.c = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc: object) -> None:
        self.wall = time.perf_counter() - self.w
        self.cpu = time.process_time() - self.c


def rss_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20


def pyastar2d_phase(grid: GridMap, qs: list) -> tuple[float, list[float]] | None:
    """pyastar2d on the same queries: (total wall seconds, costs under terrapath's model)."""
    try:
        peer = PyAstar2d(np.asarray(grid.cost))
    except ImportError:
        print("pyastar2d: not installed (pip install -e '.[bench]')")
        return None
    cost = np.asarray(grid.cost)
    wall, costs = 0.0, []
    for i, (s, g) in enumerate(qs):
        a = (int(s[1]), int(s[0]))  # (row, col) of the query's cells (1 m cells from 0, 0)
        b = (int(g[1]), int(g[0]))
        with Clock() as c:
            cells = peer(a, b)
        wall += c.wall
        c_peer, cuts = score(cost, cells)
        costs.append(c_peer)
        print(
            f"pyastar2d query {i}: {c.wall:.2f} s (cpu {c.cpu:.2f}), cost {c_peer:.3f}"
            f"{', cuts corners' if cuts else ''}"
        )
    del peer
    print(f"peak RSS after pyastar2d: {rss_gb():.2f} GB")
    return wall, costs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=10000, help="map side in cells (default 10000)")
    ap.add_argument("--region", type=int, default=1000, help="size of the open areas in cells")
    ap.add_argument("--leaf", type=int, default=None, help="max_leaf_cells (default: the option's)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--queries", type=int, default=1, help="queries (the first: corner to corner)")
    ap.add_argument("--no-peers", action="store_true", help="skip pyastar2d")
    args = ap.parse_args(argv)
    from terrapath.search import adaptive as AD
    from terrapath.search.astar import map_data

    n = args.size
    leaf = args.leaf or AD.AdaptiveOptions().max_leaf_cells
    with Clock() as ck:
        cost = open_terrain(n, args.region, args.seed)
        grid = GridMap(cost)
        del cost
    lethal_share = float(grid.lethal.mean())
    print(
        f"map: {n} x {n} = {n * n:.3g} cells, open areas ~{args.region} cells, "
        f"{100 * lethal_share:.1f} % lethal; built in {ck.wall:.1f} s"
    )
    tp.warm_up(["astar", "adaptive"], drive=False)
    qs = queries(n, args.queries, grid, args.seed)
    opts = {"max_time_s": None}

    # ---- adaptive: the first query builds the decomposition, the second reuses it
    ad_first, ad_again, ad_cost, setup = [], [], [], []
    for i, (s, g) in enumerate(qs):
        with Clock() as c1:
            r1 = tp.plan(grid, s, g, "adaptive", max_leaf_cells=leaf, **opts)
        with Clock() as c2:
            r2 = tp.plan(grid, s, g, "adaptive", max_leaf_cells=leaf, **opts)
        bad = check_path(grid, r2.path.xy) if r2.path is not None else "no path"
        if bad:
            print(f"adaptive query {i}: INVALID PATH: {bad}")
            return 1
        setup.append(float(r1.stats["setup_s"]))
        ad_first.append(c1)
        ad_again.append(c2)
        ad_cost.append(r2.cost)
        if i == 0:
            print(
                f"adaptive (max_leaf_cells={leaf}): {r2.stats['leaves']} leaves, "
                f"{r2.stats['nodes']} nodes ({100 * r2.stats['nodes'] / (n * n):.1f} % of the "
                f"cells); set-up {setup[0]:.2f} s"
            )
        print(
            f"  query {i}: first {c1.wall:.2f} s (cpu {c1.cpu:.2f}), again {c2.wall:.2f} s "
            f"(cpu {c2.cpu:.2f}), {r2.expansions} expansions, cost {r2.cost:.3f}, path valid"
        )
    rss_ad = rss_gb()
    AD._TREES.clear()
    AD._WORKSPACES.clear()

    # ---- fine-grid A*: its per-map arrays first (its set-up), then the queries
    with Clock() as cs:
        m = map_data(grid)
        _ = m.hcost, m.mask
    print(f"astar: set-up {cs.wall:.2f} s (half-costs and move mask)")
    as_time, as_cost = [], []
    for i, (s, g) in enumerate(qs):
        with Clock() as c:
            r = tp.plan(grid, s, g, "astar", **opts)
        as_time.append(c)
        as_cost.append(r.cost)
        print(
            f"  query {i}: {c.wall:.2f} s (cpu {c.cpu:.2f}), {r.expansions} expansions, "
            f"cost {r.cost:.3f}, {r.status.value}"
        )
    rss = rss_gb()
    print(f"peak RSS after astar: {rss:.2f} GB")
    peer = None if args.no_peers else pyastar2d_phase(grid, qs)

    # ---- summary
    def tot(cl: list[Clock], attr: str) -> float:
        return sum(getattr(c, attr) for c in cl)

    ratio_search = tot(as_time, "wall") / tot(ad_again, "wall")
    ratio_first = (cs.wall + tot(as_time, "wall")) / tot(ad_first, "wall")
    ratio_cpu = tot(as_time, "cpu") / tot(ad_again, "cpu")
    gaps = [(a - b) / b for a, b in zip(ad_cost, as_cost, strict=True)]
    print(
        f"ratio A* / adaptive: {ratio_search:.1f} x (search alone; cpu {ratio_cpu:.1f} x), "
        f"{ratio_first:.1f} x (first queries, both set-ups included: "
        f"{cs.wall + tot(as_time, 'wall'):.2f} s / {tot(ad_first, 'wall'):.2f} s)"
    )
    print(f"cost gap (adaptive - A*) / A*: max {max(gaps):+.2e} ({len(gaps)} queries)")
    if peer is not None:
        pa_wall, pa_cost = peer
        print(
            f"ratio A* / pyastar2d: {tot(as_time, 'wall') / pa_wall:.2f} x, adaptive / pyastar2d: "
            f"{tot(ad_again, 'wall') / pa_wall:.2f} x (search alone); pyastar2d's cost "
            f"{100 * (sum(pa_cost) / sum(as_cost) - 1):+.2f} % against the exact optimum"
        )
    print(f"peak RSS: {rss_ad:.2f} GB after adaptive, {rss:.2f} GB in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
