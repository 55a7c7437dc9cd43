"""``method="adaptive"``: exact 8-connected A* on a framed quadtree of uniform leaves.

The report's section 8.7 asks for "increased node density around obstacles and high area of
traversability, which would decrease to a set size in open space". This planner cuts the map
into square leaves of uniform finite cost, up to ``max_leaf_cells`` on a side
(:mod:`terrapath._core.adaptive_tree`), and searches only their border cells: a leaf is crossed
in one edge of ``cost x octile distance`` between two of its border cells, and neighbouring
leaves are joined by the fine grid's own moves (:mod:`terrapath._core.adaptive`). That graph has
the same optimum as the fine grid of ``method="astar"`` (docs/conventions.md, Cost), so the
cost is the fine-grid optimum, not an approximation; the path is expanded back into cells, a
valid fine-grid path (never through a lethal cell, never across a pinch corner) whose
``path_cost`` is the reported cost. Open space becomes few large leaves, so a map with large
uniform areas is searched with far fewer queue operations than cells.

The decomposition is built on a map's first query (in bands, inside that query's
``max_time_s``; a query that runs out of time keeps the bands built for the next one) and kept
for the map (shared by threads, read-only once complete); the search buffers are per thread.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._core.adaptive import (
    BLOCK,
    LB,
    LC,
    LEND,
    LFIRST,
    LNB,
    LS,
    LX,
    LY,
    STAMP,
    adaptive_search,
    adaptive_seed,
    expand_cells,
)
from .._core.adaptive_tree import build_band, build_rank, locate
from .._core.heap import heap_new
from .._core.protocol import EXHAUSTED, FOUND, LIMIT, ST_EXPANSIONS, ST_NODE, ST_STATUS, new_state
from ..config import (
    heuristic_weight_option,
    max_expansions_option,
    max_time_option,
    option,
    validate_options,
)
from ..errors import InvalidParameter
from ..maps.grid import GridMap
from ..path.metrics import path_cost
from ..path.path import Path
from ..types import PointLike
from ._common import Query, WorkspaceCache, run_chunked, snap_endpoints
from .result import PlanResult, Status

if TYPE_CHECKING:
    from ..motion.vehicle import Vehicle
    from .terrain_field import TerrainField

__all__ = ["AdaptiveOptions", "decomposition", "plan_adaptive"]

_METHOD = "adaptive"
#: Cells per band of the resumable set-up (about 10-20 ms each).
_BAND_CELLS = 1 << 22


@dataclass(frozen=True)
class AdaptiveOptions:
    """Options of ``method="adaptive"``.

    Attributes
    ----------
    max_leaf_cells : int, default 128
        Side of the largest leaf, in cells (a power of two from 1 to 1024). Entering a leaf of
        side ``s`` relaxes its ``4 s - 4`` border cells at once, so larger leaves mean fewer
        expansions but more work per expansion (on the benchmark map 128, 256 and 512 run
        alike, 64 a third slower); 1 is the fine grid. The cost found is the fine-grid optimum
        for every value.
    heuristic_weight : float, default 1.0
        ``w >= 1``; the heuristic (octile distance x the map's minimum cost) is multiplied by
        ``w``. ``w = 1`` is optimal, ``w > 1`` returns a path within ``w`` x the optimal cost.
    max_expansions : int or None
        Stop after this many node expansions (> 0) and return ``Status.TIMEOUT`` with the path to
        the expanded node nearest the goal. ``None``: no limit.
    max_time_s : float or None, default 30.0
        Same, for wall time in seconds (> 0), set-up included (building the decomposition on a
        map's first query: about 1 s for 10^8 cells); ``None``: no limit. Like A*, the search
        ends by itself (each node is expanded at most once), so the default budget, A*'s, stops
        only searches of the largest maps (docs/design-notes.md, default time budgets).
    """

    max_leaf_cells: int = option(128, ge=1, le=1024)
    heuristic_weight: float = heuristic_weight_option()
    max_expansions: int | None = max_expansions_option()
    max_time_s: float | None = max_time_option(30.0)

    def __post_init__(self) -> None:
        validate_options(self)
        s = self.max_leaf_cells
        if s & (s - 1):
            raise InvalidParameter(
                f"max_leaf_cells: must be a power of two (1, 2, 4, ..., 1024), got {s}"
            )


# ---------------------------------------------------------------------------- decomposition
class _Tree:
    """The decomposition of one map for one leaf size, shared by every thread.

    Built in bands of tile rows under ``lock`` (:meth:`advance`); ``done`` is set, and the
    arrays are complete and never written again, once the last band is in.
    """

    __slots__ = (
        "T",
        "_bands",
        "_buf",
        "build_s",
        "counts",
        "done",
        "grid",
        "leaves",
        "lock",
        "n_blocks",
        "next_row",
        "node_leaf",
        "node_x",
        "node_y",
        "rank2node",
        "wc",
        "words",
    )

    def __init__(self, grid: GridMap, T: int) -> None:
        self.grid = grid
        self.T = T
        self.lock = threading.Lock()
        self.done = False
        self.build_s = 0.0
        self.next_row = 0
        ny, nx = grid.shape
        self._bands = max(1, _BAND_CELLS // max(1, T * nx))  # tile rows per band
        self._buf: tuple[np.ndarray, ...] | None = None
        self.counts = np.zeros(2, dtype=np.int64)
        self.words = np.zeros((ny * nx + 63) // 64, dtype=np.uint64)

    @property
    def n_nodes(self) -> int:
        return int(self.node_x.shape[0])

    @property
    def n_leaves(self) -> int:
        return int(self.leaves.shape[0])

    def advance(self, deadline: float | None) -> bool:
        """Build bands until done or past ``deadline``; True when the decomposition is done.

        Another thread building meanwhile is waited for until the deadline.
        """
        if self.done:
            return True
        timeout = -1.0 if deadline is None else max(0.0, deadline - time.perf_counter())
        if not self.lock.acquire(timeout=timeout):
            return False
        try:
            return self._advance(deadline)
        finally:
            self.lock.release()

    def _advance(self, deadline: float | None) -> bool:
        if self.done:
            return True
        grid, T = self.grid, self.T
        ny, nx = grid.shape
        n = ny * nx
        if self._buf is None:
            # Sized for the worst case (every cell a leaf and a node); only the filled part of
            # np.empty's pages is ever touched.
            self._buf = (
                np.empty(n, dtype=np.int32),
                np.empty(n, dtype=np.int32),
                np.empty(n, dtype=np.int32),
                np.empty(n, dtype=np.float64),
                np.empty(n, dtype=np.int32),
                np.empty(n, dtype=np.int32),
                np.empty(n, dtype=np.int32),
            )
        lx, ly, ls, lc, nxs, nys, nl = self._buf
        rows = (ny + T - 1) // T
        while self.next_row < rows:
            if deadline is not None and time.perf_counter() >= deadline:
                return False
            t0 = time.perf_counter()
            r1 = min(rows, self.next_row + self._bands)
            build_band(grid.cost, T, self.next_row, r1, lx, ly, ls, lc, nxs, nys, nl, self.words, self.counts)  # fmt: skip
            self.next_row = r1
            self.build_s += time.perf_counter() - t0
        t0 = time.perf_counter()
        nleaf, nnode = int(self.counts[0]), int(self.counts[1])
        self._buf = None
        side = ls[:nleaf].astype(np.int64)
        count = np.where(side == 1, 1, 4 * side - 4)  # nodes per leaf
        end = np.cumsum(count)
        blocks = np.where(side == 1, 0, (count + BLOCK - 1) // BLOCK)
        bend = np.cumsum(blocks)
        leaves = np.empty((nleaf, 8), dtype=np.float64)
        leaves[:, LX], leaves[:, LY], leaves[:, LS] = lx[:nleaf], ly[:nleaf], side
        leaves[:, LC], leaves[:, LFIRST], leaves[:, LEND] = lc[:nleaf], end - count, end
        leaves[:, LB], leaves[:, LNB] = bend - blocks, blocks
        self.n_blocks = int(bend[-1]) if nleaf else 0
        self.node_x, self.node_y = nxs[:nnode].copy(), nys[:nnode].copy()
        self.node_leaf = nl[:nnode].copy()
        self.wc, self.rank2node = build_rank(self.words, self.node_x, self.node_y, nx)
        del lx, ly, ls, lc, nxs, nys, nl
        self.words = np.zeros(0, dtype=np.uint64)
        self.leaves = leaves
        for a in self.arrays:
            a.flags.writeable = False
        self.build_s += time.perf_counter() - t0
        self.done = True
        return True

    def locate(self, ix: int, iy: int) -> tuple[int, int]:
        """``(node, leaf)`` of a free cell (node -1: inside its leaf)."""
        q, leaf = locate(
            self.wc, self.rank2node, self.node_leaf, self.leaves, self.grid.nx, ix, iy, self.T
        )
        return int(q), int(leaf)

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """The decomposition's arrays (for its memory)."""
        return (self.leaves, self.node_x, self.node_y, self.node_leaf, self.wc, self.rank2node)


_TREES = WorkspaceCache(_Tree)


def decomposition(grid: GridMap, max_leaf_cells: int = 128) -> dict[str, float]:
    """Build (or look up) the decomposition of ``grid`` now: its size and build time.

    For callers that want the set-up out of a timed query, and for the benchmarks.

    Returns
    -------
    dict
        ``leaves``, ``nodes`` (border cells searched), ``cells`` (free cells of the map),
        ``build_s`` (seconds the build took) and ``bytes`` (memory it holds).
    """
    opts = AdaptiveOptions(max_leaf_cells=max_leaf_cells)
    tree: _Tree = _TREES.get(grid, opts.max_leaf_cells)
    tree.advance(None)
    return {
        "leaves": float(tree.n_leaves),
        "nodes": float(tree.n_nodes),
        "cells": float(np.count_nonzero(~grid.lethal)),
        "build_s": tree.build_s,
        "bytes": float(sum(a.nbytes for a in tree.arrays)),
    }


# ---------------------------------------------------------------------------- per-thread buffers
class _Workspace:
    """One thread's search buffers over a decomposition's nodes (and the two query nodes)."""

    __slots__ = ("bs", "f", "flags8", "flags64", "g", "heap", "ls", "par", "tag", "tree")

    def __init__(self, grid: GridMap, T: int, tree: _Tree) -> None:
        n = tree.n_nodes + 2
        self.tree = tree
        # Untouched pages cost no memory: a short query on a big map stays small.
        self.g = np.empty(n, dtype=np.float64)
        self.f = np.empty(n, dtype=np.float64)
        self.par = np.empty(n, dtype=np.int32)
        self.bs = np.empty((max(1, tree.n_blocks), 4), dtype=np.float64)
        self.ls = np.zeros((tree.n_leaves, 4), dtype=np.float64)
        k = (4 * T + BLOCK - 1) // BLOCK * BLOCK  # the largest border, whole blocks
        self.flags64 = np.zeros(k // 8, dtype=np.uint64)
        self.flags8 = self.flags64.view(np.bool_)
        self.heap = heap_new(4096)
        self.tag = 0

    def next_tag(self) -> int:
        """A new query's tag: a leaf whose ``STAMP`` differs is untouched by this query."""
        self.tag += 1
        if self.tag >= 2**52:
            self.ls[:, STAMP] = 0.0
            self.tag = 1
        return self.tag


_WORKSPACES = WorkspaceCache(_Workspace, per_thread=True)


def _workspace(grid: GridMap, tree: _Tree) -> _Workspace:
    ws: _Workspace = _WORKSPACES.get(grid, tree.T, tree)
    return ws


# ---------------------------------------------------------------------------- adapter
def plan_adaptive(
    grid: GridMap,
    start: PointLike,
    goal: PointLike,
    options: AdaptiveOptions | None = None,
    *,
    heading: float = 0.0,
    goal_heading: float | None = None,
    vehicle: Vehicle | None = None,
    terrain: TerrainField | None = None,
) -> PlanResult:
    """Plan an 8-connected cell path from ``start`` to ``goal`` over the map's uniform leaves.

    Parameters
    ----------
    grid : GridMap
    start, goal : (float, float)
        World coordinates in metres; each snaps to the cell that contains it.
    options : AdaptiveOptions, optional
    heading : float
        Start yaw in radians; the yaw of a one-point path (start and goal in one cell).
    goal_heading, vehicle
        Ignored (a point planner; plan on ``grid.inflate_for(vehicle)`` to keep the body clear).
    terrain : TerrainField or None
        Set by ``tp.plan`` on a map with an ``elevation`` layer or for ``objective="time"``.
        Direction-dependent weights are not uniform inside a leaf, so such a query runs the
        fine-grid terrain A* of ``method="astar"`` (``stats["fine_grid"]`` True).

    Returns
    -------
    PlanResult
        ``path`` through the centres of the visited cells (world metres, shape (N, 2)), a valid
        8-connected path; ``cost`` = ``path_cost(grid, path)``, the fine-grid optimum with
        weight 1; ``expansions`` counts expanded nodes (border cells). ``stats``: ``leaves``,
        ``nodes``, ``setup_s`` (seconds this query spent building the decomposition, 0 once it
        is kept), ``search_cost`` (the search's own g in cost x metres), ``max_leaf_cells``,
        ``heuristic_weight``, ``start_cell``, ``goal_cell``, ``fine_grid`` and, on
        ``TIMEOUT``, ``limit``.

    Raises
    ------
    OutOfBounds, StartBlocked, GoalBlocked
        Start or goal off the map or in a lethal cell.
    """
    q = Query.begin(_METHOD, grid, options, AdaptiveOptions)
    opts = q.options
    sx, sy, gx, gy = snap_endpoints(grid, start, goal)
    q.stats.update(
        max_leaf_cells=opts.max_leaf_cells,
        heuristic_weight=opts.heuristic_weight,
        start_cell=(sx, sy),
        goal_cell=(gx, gy),
    )
    if terrain is not None:
        return _plan_terrain(q, start, goal, heading, terrain)
    q.stats["fine_grid"] = False
    tree: _Tree = _TREES.get(grid, opts.max_leaf_cells)
    before = tree.build_s
    deadline = None if opts.max_time_s is None else q.t0 + opts.max_time_s
    ready = tree.advance(deadline)
    q.stats["setup_s"] = tree.build_s - before
    if not ready:
        return q.timeout(0, "max_time_s", leaves=0, nodes=0)
    q.stats.update(leaves=tree.n_leaves, nodes=tree.n_nodes)
    ws = _workspace(grid, tree)
    n = tree.n_nodes
    s_node, s_leaf = tree.locate(sx, sy)
    g_node, g_leaf = tree.locate(gx, gy)
    sid = s_node if s_node >= 0 else n
    gid = g_node if g_node >= 0 else n + 1
    if (sx, sy) == (gx, gy):
        gid = sid
    spec = np.array([sx, sy, s_leaf, gx, gy, g_leaf, sid, gid], dtype=np.int64)
    w = opts.heuristic_weight
    hscale = w * grid.min_cost
    t = tree
    tag = ws.next_tag()
    adaptive_seed(t.leaves, spec, hscale, ws.g, ws.f, ws.par, ws.bs, ws.ls, tag, ws.heap)
    keys, ties, items = ws.heap
    state, fstate = new_state(1, sid), np.array([np.inf])
    heap = [keys, ties, items]
    lethal = grid.lethal

    def step(todo: int) -> bool:
        heap[:] = adaptive_search(
            lethal, t.leaves, t.node_x, t.node_y, t.node_leaf, t.wc, t.rank2node, spec, hscale,
            ws.g, ws.f, ws.par, ws.bs, ws.ls, ws.flags8, ws.flags64, tag, *heap, state, fstate,
            todo,
        )  # fmt: skip
        return state[ST_STATUS] == LIMIT

    limit_hit = run_chunked(
        step, lambda: int(state[ST_EXPANSIONS]), opts.max_expansions, opts.max_time_s, q.t0
    )
    ws.heap = (heap[0], heap[1], heap[2])
    expansions = int(state[ST_EXPANSIONS])
    code = int(state[ST_STATUS])
    if code == EXHAUSTED:
        return q.no_path(expansions)
    node = int(state[ST_NODE])
    ix, iy = expand_cells(ws.par, node, t.node_x, t.node_y, spec)
    xy = grid.cells_to_world(ix, iy).reshape(-1, 2)
    path = Path.from_xy(xy, start_yaw=heading)
    q.stats["search_cost"] = float(grid.cells_to_metres(float(ws.g[node])))
    if code == FOUND:
        status = Status.EXACT if w == 1.0 else Status.APPROXIMATE
    else:
        status = Status.TIMEOUT
        q.stats["limit"] = limit_hit
        q.stats["reached_cell"] = (int(ix[-1]), int(iy[-1]))
    return q.found(status, path, path_cost(grid, xy), expansions)


def _plan_terrain(
    q: Query[AdaptiveOptions],
    start: PointLike,
    goal: PointLike,
    heading: float,
    terrain: TerrainField,
) -> PlanResult:
    """The fine-grid terrain A* (``method="astar"``'s) under this query's options and clock."""
    from .astar import AStarOptions, plan_astar_canonical

    opts = q.options
    left = None if opts.max_time_s is None else max(1e-6, opts.max_time_s - q.elapsed_s())
    res = plan_astar_canonical(
        q.grid,
        start,
        goal,
        AStarOptions(
            heuristic_weight=opts.heuristic_weight,
            max_expansions=opts.max_expansions,
            max_time_s=left,
            jump_points="never",
        ),
        heading=heading,
        terrain=terrain,
    )
    for k in ("objective", "objective_kind", "limit", "reached_cell"):
        if k in res.stats:
            q.stats[k] = res.stats[k]
    q.stats["fine_grid"] = True
    if res.path is None:
        if res.status is Status.NO_PATH:
            return q.no_path(res.expansions)
        return q.timeout(res.expansions, res.stats.get("limit"))
    return q.found(res.status, res.path, res.cost, res.expansions)
