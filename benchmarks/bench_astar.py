"""Grid A*: terrapath against pyastar2d, tcod, scikit-image MCP and networkx, in one run.

Maps: the longest Moving AI queries of brc202d, Milan_1_1024, random512-20-0, 8room_000 and
maze512-2-5 (uniform cost: terrapath uses jump point search), and a 1000 x 1000 random terrain map
(cost uniform in [1, 3] per cell plus lethal discs; plain A*, with landmarks once prepared). Every planner gets the same queries;
each query is timed ``--repeat`` times and the best time kept; the table shows the median over the
queries, in milliseconds, and the ratio terrapath / peer (< 1: terrapath is faster).

On the uniform maps, "terrapath ms" is the steady state of a map that serves many queries: the
one-time JPS+ data (jump table and 4 landmark fields, :func:`terrapath.search.astar.prepare_jps`)
is built first and its time reported as "prep ms" (a map that is not prepared builds it by itself
once its queries have spent that long). "1st query ms" is a query on a map seen for the first
time (no precomputation: online jump point search), in a process that planned on a map of the
same size before (the fresh map's search buffers are those of an evicted one); "cold" empties
that pool first, so the query also pays the first touch of newly allocated pages.

On the terrain map, "terrapath ms" is exact A* with the landmark heuristic (ALT: 4 exact cost
fields, built by ``prepare_jps`` in "prep ms", or by the map itself once its queries have spent
that long) and "1st query ms" is exact A* on a fresh copy with the octile x min-cost heuristic.

Each peer's path is scored with terrapath's cost model (8-connected cell path, edge cost = step
length x mean of the two cell costs) and compared with terrapath's exact optimum: "excess" is the
median relative excess cost, "cuts" the number of queries whose path cuts a corner (a diagonal
step past a lethal cell, which the Moving AI rule forbids) or enters a lethal cell. pyastar2d, tcod
and MCP all allow corner cutting, so their costs can even fall *below* the optimum of the
no-corner-cutting graph; tcod also rounds costs to integers (x100, with cardinal 70 / diagonal 99).

Usage::

    python benchmarks/bench_astar.py [--quick] [--queries N] [--repeat K] [--markdown FILE]

``TERRAPATH_BENCHMARKS`` overrides the Moving AI folder (default ``../shared/benchmarks/movingai``
beside the checkout: data outside the repository, see docs/conventions.md, Benchmark data).
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path as FsPath

import numpy as np

import terrapath.search.astar as astar_mod
from terrapath.maps.grid import GridMap
from terrapath.maps.io import load_map, movingai_to_cell, read_movingai_scen
from terrapath.search.astar import prepare_jps
from terrapath.search.planner import plan

SQRT2 = math.sqrt(2.0)
MAPS = [
    "dao/brc202d.map",
    "street/Milan_1_1024.map",
    "random/random512-20-0.map",
    "room/8room_000.map",
    "maze/maze512-2-5.map",
]
NETWORKX_MAX_CELLS = 300_000


def benchmarks_dir() -> FsPath:
    env = os.environ.get("TERRAPATH_BENCHMARKS")
    if env:
        return FsPath(env)
    return FsPath(__file__).resolve().parents[2] / "shared" / "benchmarks" / "movingai"


# ---------------------------------------------------------------------------- scoring
def score(cost: np.ndarray, cells: np.ndarray | None) -> tuple[float, bool]:
    """(cost of a (row, col) cell path under terrapath's model, whether it breaks the corner rule)."""
    if cells is None or len(cells) == 0:
        return math.inf, False
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    r, c = cells[:, 0], cells[:, 1]
    d = np.diff(cells, axis=0)
    if len(d) and np.abs(d).max() > 1:
        return math.inf, True
    cc = cost[r, c]
    bad = bool(np.isinf(cc).any())
    diag = (d[:, 0] != 0) & (d[:, 1] != 0)
    if diag.any():
        i = np.flatnonzero(diag)
        side1 = cost[r[i], c[i + 1]]
        side2 = cost[r[i + 1], c[i]]
        bad |= bool((np.isinf(side1) | np.isinf(side2)).any())
    length = np.where(diag, SQRT2, 1.0)
    return float((length * (cc[:-1] + cc[1:]) / 2.0).sum()), bad


# ---------------------------------------------------------------------------- planners
class Terrapath:
    name = "terrapath"

    def __init__(self, grid: GridMap, jump_points: str = "auto") -> None:
        self.grid = grid
        self.jump_points = jump_points

    def __call__(self, s, g):
        res = plan(
            self.grid,
            (s[1] + 0.5, s[0] + 0.5),
            (g[1] + 0.5, g[0] + 0.5),
            jump_points=self.jump_points,
        )
        self.last = res
        if res.path is None:
            return None
        ij = np.floor(res.path.xy[:, ::-1]).astype(np.int64)
        return ij


class PyAstar2d:
    name = "pyastar2d"

    def __init__(self, cost: np.ndarray) -> None:
        import pyastar2d

        self.fn = pyastar2d.astar_path
        self.w = cost.astype(np.float32)

    def __call__(self, s, g):
        return self.fn(self.w, tuple(s), tuple(g), allow_diagonal=True)


class Tcod:
    name = "tcod"

    def __init__(self, cost: np.ndarray) -> None:
        import tcod.path

        self.fn = tcod.path.path2d
        c = np.where(np.isinf(cost), 0, np.round(np.where(np.isinf(cost), 0, cost) * 100))
        self.c = c.astype(np.int32)

    def __call__(self, s, g):
        return self.fn(
            self.c, start_points=[tuple(s)], end_points=[tuple(g)], cardinal=70, diagonal=99
        )


class Skimage:
    name = "skimage"

    def __init__(self, cost: np.ndarray) -> None:
        from skimage.graph import MCP_Geometric

        self.mcp = MCP_Geometric(cost, fully_connected=True)

    def __call__(self, s, g):
        costs, _ = self.mcp.find_costs([tuple(s)], [tuple(g)], find_all_ends=False)
        if not np.isfinite(costs[tuple(g)]):
            return None
        return np.array(self.mcp.traceback(tuple(g)))


class NetworkX:
    name = "networkx"

    def __init__(self, cost: np.ndarray) -> None:
        import networkx as nx

        self.nx = nx
        ny, nx_ = cost.shape
        free = np.isfinite(cost)
        G = nx.Graph()
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
            r0, r1 = max(0, -dr), ny - max(0, dr)
            c0, c1 = max(0, -dc), nx_ - max(0, dc)
            rr, cc = np.mgrid[r0:r1, c0:c1]
            rr, cc = rr.ravel(), cc.ravel()
            ok = free[rr, cc] & free[rr + dr, cc + dc]
            if dr and dc:
                ok &= free[rr + dr, cc] & free[rr, cc + dc]
            L = SQRT2 if dr and dc else 1.0
            w = L * (cost[rr, cc] + cost[rr + dr, cc + dc]) / 2.0
            G.add_weighted_edges_from(
                zip(
                    zip(rr[ok].tolist(), cc[ok].tolist(), strict=True),
                    zip((rr[ok] + dr).tolist(), (cc[ok] + dc).tolist(), strict=True),
                    w[ok].tolist(),
                    strict=True,
                )
            )
        self.G = G
        self.cmin = float(cost[free].min())

    def __call__(self, s, g):
        cmin = self.cmin

        def h(a, b):
            dr, dc = abs(a[0] - b[0]), abs(a[1] - b[1])
            return cmin * (max(dr, dc) + (SQRT2 - 1) * min(dr, dc))

        return np.array(
            self.nx.astar_path(self.G, tuple(s), tuple(g), heuristic=h, weight="weight")
        )


# ---------------------------------------------------------------------------- workloads
def movingai_queries(root: FsPath, rel: str, n: int):
    grid = load_map(root / rel)
    scen = read_movingai_scen(root / (rel + ".scen"))
    scen = sorted(scen, key=lambda s: -s.optimal_length)[:n]
    H = grid.ny
    q = []
    for s in scen:
        sx, sy = movingai_to_cell(s.start_x, s.start_y, H)
        gx, gy = movingai_to_cell(s.goal_x, s.goal_y, H)
        q.append(((sy, sx), (gy, gx), s.optimal_length))
    return grid, q


def terrain_queries(n: int, size: int = 1000, seed: int = 7):
    rng = np.random.default_rng(seed)
    cost = rng.uniform(1.0, 3.0, (size, size))
    yy, xx = np.mgrid[0:size, 0:size]
    for _ in range(60):
        cx, cy = rng.uniform(0, size, 2)
        r = rng.uniform(5, 30)
        cost[(xx - cx) ** 2 + (yy - cy) ** 2 <= r * r] = np.inf
    grid = GridMap(cost)
    free = np.argwhere(np.isfinite(cost))
    q = []
    while len(q) < n:
        a, b = free[rng.integers(len(free))], free[rng.integers(len(free))]
        if np.hypot(*(a - b)) > 0.7 * size:
            q.append((tuple(int(v) for v in a), tuple(int(v) for v in b), None))
    return grid, q


def first_queries(grid, queries, repeat, cold=False):
    """Median ms of each query on a fresh copy of the map (its first query: nothing precomputed).

    A fresh map's workspace takes the search buffers of an evicted one of the same size when
    there is one (``terrapath.search.astar._BufferPool``: a process that re-plans on new maps);
    ``cold`` empties that pool first, so every query also pays the first touch of new pages.
    """
    cost = np.asarray(grid.cost)
    times = []
    for s, g, _opt in queries:
        best = math.inf
        for _ in range(repeat):
            if cold:
                astar_mod._POOL.clear()
            fresh = Terrapath(GridMap(cost))
            t0 = time.perf_counter()
            fresh(s, g)
            best = min(best, time.perf_counter() - t0)
        times.append(best * 1e3)
    return statistics.median(times)


def run_map(label, grid, queries, repeat, peers, nx_queries):
    cost = np.asarray(grid.cost)
    rows = {}
    prep = None
    first = None
    # Compile / load the kernels first, then time first queries on fresh copies of the map
    # (uniform: online JPS; weighted: A* with the octile heuristic), then build the map's
    # one-time data (uniform: JPS+ table and landmarks; weighted: landmark cost fields).
    Terrapath(GridMap(cost))(*queries[0][:2])
    first = first_queries(grid, queries, repeat)
    cold = first_queries(grid, queries, repeat, cold=True)
    info = prepare_jps(grid)
    prep = 1e3 * (info["table_s"] + info["landmarks_s"])
    planners = [Terrapath(grid)]
    if grid.is_uniform:
        planners.append(Terrapath(grid, "never"))
        planners[-1].name = "terrapath A* (no JPS)"
    for cls in peers:
        if cls is NetworkX and (cost.size > NETWORKX_MAX_CELLS or nx_queries == 0):
            continue
        t0 = time.perf_counter()
        planners.append(cls(cost))
        planners[-1].setup_s = time.perf_counter() - t0
    opt_costs = []
    tp_err = 0.0
    for pl in planners:
        nq = nx_queries if isinstance(pl, NetworkX) else len(queries)
        pl(*queries[0][:2])  # warm-up (compilation, first-touch of buffers)
        times, excess, cuts, exp = [], [], 0, []
        for qi, (s, g, opt) in enumerate(queries[:nq]):
            best = math.inf
            for _ in range(repeat):
                t0 = time.perf_counter()
                cells = pl(s, g)
                best = min(best, time.perf_counter() - t0)
            times.append(best * 1e3)
            c, bad = score(cost, cells)
            if isinstance(pl, Terrapath) and pl.jump_points == "auto":
                opt_costs.append(pl.last.cost)
                exp.append(pl.last.expansions)
                if opt is not None:
                    tp_err = max(tp_err, abs(pl.last.cost - opt))
                if bad or abs(c - pl.last.cost) > 1e-6 * max(1.0, c):
                    raise AssertionError(
                        f"{label}: terrapath path fails its own score ({c} vs {pl.last.cost})"
                    )
            cuts += bad
            excess.append(c / opt_costs[qi] - 1.0)
        rows[pl.name] = {
            "ms": statistics.median(times),
            "n": nq,
            "excess": statistics.median(excess),
            "max_excess": max(excess),
            "cuts": cuts,
            "expansions": statistics.median(exp) if exp else None,
        }
    rows["terrapath"]["prep"] = prep
    rows["terrapath"]["first"] = first
    rows["terrapath"]["cold"] = cold
    return rows, tp_err


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="5 queries per map, 1 repeat")
    ap.add_argument(
        "--queries", type=int, default=None, help="longest queries per map (default 20)"
    )
    ap.add_argument(
        "--repeat", type=int, default=None, help="timings per query, best kept (default 3)"
    )
    ap.add_argument(
        "--markdown", type=FsPath, default=None, help="also write the table to this file"
    )
    args = ap.parse_args(argv)
    nq = args.queries or (5 if args.quick else 20)
    repeat = args.repeat or (1 if args.quick else 3)
    nx_q = 1 if args.quick else 3
    root = benchmarks_dir()
    peers = [PyAstar2d, Tcod, Skimage, NetworkX]
    workloads = []
    if root.is_dir():
        for rel in MAPS:
            workloads.append((FsPath(rel).stem, *movingai_queries(root, rel, nq)))
    else:
        print(f"Moving AI folder {root} not found: only the terrain map runs", file=sys.stderr)
    workloads.append(("terrain1000 (cost 1-3 + discs)", *terrain_queries(min(nq, 10))))

    names = ["terrapath", "terrapath A* (no JPS)", "pyastar2d", "tcod", "skimage", "networkx"]
    lines = [
        "| map | queries | terrapath ms | expansions | prep ms | 1st query ms (ratio); cold | A* no-JPS ms "
        "| pyastar2d ms (ratio, excess, cuts) | tcod ms (ratio, excess, cuts) "
        "| skimage ms (ratio, excess, cuts) | networkx ms (ratio, n) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    print(lines[0])
    print(lines[1])
    for label, grid, queries in workloads:
        rows, err = run_map(label, grid, queries, repeat, peers, nx_q)
        tp = rows["terrapath"]["ms"]

        def cell(name, rows=rows, tp=tp):
            if name not in rows:
                return "n/a"
            r = rows[name]
            if name == "networkx":
                return f"{r['ms']:.1f} ({tp / r['ms']:.3f}, n={r['n']})"
            return f"{r['ms']:.2f} ({tp / r['ms']:.2f}, {100 * r['excess']:+.2f}%, {r['cuts']}/{r['n']})"

        nojps = f"{rows[names[1]]['ms']:.2f}" if names[1] in rows else "(is A*)"
        prep = rows["terrapath"]["prep"]
        first = rows["terrapath"]["first"]
        prep_s = f"{prep:.0f}" if prep is not None else "-"
        first_s = f"{first:.2f}" if first is not None else "-"
        if first is not None and "pyastar2d" in rows:
            pa = rows["pyastar2d"]["ms"]
            cold = rows["terrapath"]["cold"]
            first_s += f" ({first / pa:.2f}); cold {cold:.2f} ({cold / pa:.2f})"
        line = (
            f"| {label} | {len(queries)} | {tp:.2f} | {rows['terrapath']['expansions']:.0f} | {prep_s} | "
            f"{first_s} | {nojps} | "
            f"{cell('pyastar2d')} | {cell('tcod')} | {cell('skimage')} | {cell('networkx')} |"
        )
        if err:
            line += f" <!-- max |cost - scen optimum| = {err:.2e} -->"
        print(line, flush=True)
        lines.append(line)
    if args.markdown:
        cmd = "python benchmarks/bench_astar.py " + " ".join(
            argv if argv is not None else sys.argv[1:]
        )
        head = [
            "# Grid A* benchmark",
            "",
            f"Command: `{cmd.strip()}`  ",
            f"Date: {datetime.date.today().isoformat()}; {platform.processor() or platform.machine()}, "
            f"{os.cpu_count()} CPUs, Python {platform.python_version()}",
            "",
            "Median milliseconds per query (best of the repeats); ratio = terrapath / peer; excess = "
            "median cost above terrapath's exact optimum under the no-corner-cutting cost model; "
            "cuts = queries whose path cuts a corner or crosses a lethal cell. Uniform maps: terrapath "
            "ms after the one-time JPS+ precomputation (jump table + 4 landmark fields), whose time is "
            "prep ms; 1st query ms (ratio to pyastar2d) = a query on a map seen for the first time "
            "(online jump point search, nothing precomputed; its search buffers recycled from an "
            "evicted map of the same size; cold: new buffers). Terrain: terrapath ms with 4 "
            "landmark cost fields (prep ms), 1st query ms with the octile heuristic on a fresh map.",
            "",
        ]
        args.markdown.write_text("\n".join(head + lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
