"""JPS+ (jump table, radix-queue search, landmarks) against brute-force scans and plain A*."""

from __future__ import annotations

import itertools
import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from reference import subprocess_env
from terrapath._core.astar import astar_search, build_move_mask
from terrapath._core.dijkstra import dijkstra_field
from terrapath._core.heap import heap_new
from terrapath._core.jps import extract_jps_path
from terrapath._core.jps_plus import (
    SAT_NEG,
    SAT_POS,
    build_jump_table,
    jps_plus_search,
    jps_plus_start,
    nodes_new,
)
from terrapath._core.landmarks import build_landmarks, uniform_distances
from terrapath._core.protocol import FOUND, LIMIT, N_STATE_RQ, ST_STATUS, new_state
from terrapath._core.radix_queue import queue_new

SQRT2 = math.sqrt(2.0)
DX = (1, -1, 0, 0, 1, -1, 1, -1)
DY = (0, 0, 1, -1, 1, 1, -1, -1)


def padded(free2d: np.ndarray) -> tuple[np.ndarray, int, int]:
    f = np.zeros((free2d.shape[0] + 2, free2d.shape[1] + 2), dtype=np.uint8)
    f[1:-1, 1:-1] = free2d
    return f.reshape(-1), f.shape[1], f.shape[0]


def random_map(rng, max_side=14):
    h, w = int(rng.integers(1, max_side + 1)), int(rng.integers(1, max_side + 1))
    return padded(rng.random((h, w)) >= rng.uniform(0.0, 0.5))


def brute_table(free, W, H):
    """The jump distances by walking every run cell by cell (the definition), saturated."""
    t = np.zeros(H * W * 8, dtype=np.int64)

    def forced(q, d, perp):
        return (free[q + perp] and not free[q + perp - d]) or (
            free[q - perp] and not free[q - perp - d]
        )

    def straight(c, k):
        d = DX[k] + DY[k] * W
        perp = W if DY[k] == 0 else 1
        n, q = 0, c
        while True:
            q += d
            if not free[q]:
                return -n
            n += 1
            if forced(q, d, perp):
                return n

    for c in np.flatnonzero(free):
        for k in range(4):
            t[c * 8 + k] = straight(c, k)
        for k in range(4, 8):
            dh, dv = DX[k], DY[k] * W
            kh, kv = (0 if dh > 0 else 1), (2 if dv > 0 else 3)
            n, q = 0, c
            while True:
                if not (free[q + dh] and free[q + dv] and free[q + dh + dv]):
                    t[c * 8 + k] = -n
                    break
                q += dh + dv
                n += 1
                if straight(q, kh) > 0 or straight(q, kv) > 0:
                    t[c * 8 + k] = n
                    break
    return np.where(t > 126, SAT_POS, np.where(t < -127, SAT_NEG, t))


def astar_cost(free, W, H, s, t):
    """Plain 8-connected A* (no corner cutting) on the same padded grid: the oracle."""
    n = free.shape[0]
    hcost = np.where(free > 0, 0.5, np.inf)
    mask = build_move_mask(free, W, H)
    g = np.empty(n)
    parent = np.empty(n, dtype=np.int32)
    stamp = np.zeros(n, dtype=np.uint32)
    keys, ties, items = heap_new(64)
    stamp[s], g[s], parent[s] = 2, 0.0, -1
    keys[0], ties[0], items[0] = 0.0, 0.0, s
    state = new_state(1, s)
    astar_search(
        hcost,
        mask,
        W,
        t,
        1.0,
        np.zeros(0),
        np.zeros(0),
        g,
        parent,
        stamp,
        2,
        keys,
        ties,
        items,
        state,
        np.array([np.inf]),
        1 << 40,
    )
    return float(g[t]) if state[ST_STATUS] == FOUND else math.inf


class Searcher:
    """JPS+ on one padded map, reusing records, tags and the queue between queries."""

    def __init__(self, free, W, H, landmarks=0):
        self.free, self.W, self.H = free, W, H
        self.table = build_jump_table(free, W, H)
        self.nodes = nodes_new(free.shape[0])
        self.seen = np.zeros(free.shape[0], dtype=np.uint8)
        self.queue = queue_new(16)
        self.tag = 0
        self.lm = np.zeros(0)
        self.L = landmarks
        if landmarks and free.any():
            self.lm, _ = build_landmarks(free, W, landmarks, *self.queue)

    def __call__(self, s, t, limit=1 << 40):
        self.tag = self.tag + 2 if self.tag < 254 else 2
        if self.tag == 2:
            self.seen[:] = 0
        rk, rg, ri, rn, heads = self.queue
        state, fstate = np.zeros(N_STATE_RQ, dtype=np.int64), np.zeros(1)
        lg = np.zeros(0)
        if self.L:
            lg = self.lm[t * self.L : (t + 1) * self.L].copy()
            lg[~np.isfinite(lg)] = np.nan
        jps_plus_start(
            s, t, self.W, self.nodes, self.seen, self.tag, rk, rg, ri, rn, heads, state, fstate
        )
        while True:
            rk, rg, ri, rn = jps_plus_search(
                self.free,
                self.table,
                self.W,
                t,
                self.nodes,
                self.seen,
                self.tag,
                rk,
                rg,
                ri,
                rn,
                heads,
                state,
                fstate,
                limit,
                self.lm,
                lg,
            )
            if state[ST_STATUS] != LIMIT:  # LIMIT: resume, as the adapter does between checks
                break
        self.queue = (rk, rg, ri, rn, heads)
        if state[ST_STATUS] != FOUND:
            return math.inf, None
        return float(self.nodes["g"][t]), extract_jps_path(self.nodes["parent"], t, self.W)


def check_path(free, W, cells, s, t, cost):
    """The cell path is 8-connected, free, never cuts a corner, and its length is the cost."""
    assert cells[0] == s and cells[-1] == t
    length = 0.0
    for a, b in itertools.pairwise(cells):
        ay, ax = divmod(int(a), W)
        by, bx = divmod(int(b), W)
        assert max(abs(ax - bx), abs(ay - by)) == 1 and free[b]
        if ax != bx and ay != by:
            assert free[ay * W + bx] and free[by * W + ax]
            length += SQRT2
        else:
            length += 1.0
    assert length == pytest.approx(cost, abs=1e-9)


def test_jump_table_matches_brute_force_scans():
    rng = np.random.default_rng(3)
    for _ in range(60):
        free, W, H = random_map(rng)
        assert (build_jump_table(free, W, H).astype(np.int64) == brute_table(free, W, H)).all()
    # Runs longer than int8: a 2 x 300 strip with a few obstacles saturates the E/W entries.
    strip = np.ones((2, 300), dtype=bool)
    strip[0, [40, 200]] = False
    free, W, H = padded(strip)
    table = build_jump_table(free, W, H)
    assert (table.astype(np.int64) == brute_table(free, W, H)).all()
    assert (table == SAT_POS).any() and (table == SAT_NEG).any()


def test_jump_table_open_map_closed_form():
    # On an obstacle-free map there is no jump point: every entry is minus the free run to the
    # border (saturated), which checks the long diagonal runs too.
    n = 150
    free, W, H = padded(np.ones((n, n), dtype=bool))
    table = build_jump_table(free, W, H).reshape(H, W, 8)[1:-1, 1:-1].astype(np.int64)
    x = np.arange(n)[None, :].repeat(n, 0)
    y = np.arange(n)[:, None].repeat(n, 1)
    runs = [n - 1 - x, x, n - 1 - y, y]
    runs += [np.minimum(runs[a], runs[b]) for a, b in ((0, 2), (1, 2), (0, 3), (1, 3))]
    for k in range(8):
        expected = np.where(runs[k] >= 128, SAT_NEG, -runs[k])
        assert (table[:, :, k] == expected).all(), k


def test_jps_plus_cost_equals_astar_on_random_maps():
    rng = np.random.default_rng(11)
    n_found = 0
    for trial in range(100):
        free, W, H = random_map(rng, max_side=20)
        cells = np.flatnonzero(free)
        if cells.size == 0:
            continue
        search = Searcher(free, W, H, landmarks=4 if trial % 2 else 0)
        queries = [tuple(rng.choice(cells, 2)) for _ in range(4)]
        c0 = int(cells[0])
        queries.append((c0, c0))  # start == goal
        row = cells[cells // W == c0 // W]
        col = cells[cells % W == c0 % W]
        queries += [(c0, int(row[-1])), (c0, int(col[-1])), (int(row[-1]), c0), (int(col[-1]), c0)]
        for d in (1, W, W + 1, W - 1):  # adjacent goals, straight and diagonal
            if free[c0 + d]:
                queries.append((c0, c0 + d))
        for s, t in queries:
            s, t = int(s), int(t)
            ref = astar_cost(free, W, H, s, t)
            cost, path = search(
                s, t, limit=int(rng.integers(1, 4)) if rng.random() < 0.2 else 1 << 40
            )
            assert cost == pytest.approx(ref, abs=1e-9) or (math.isinf(ref) and math.isinf(cost)), (
                trial,
                s,
                t,
            )
            if path is not None:
                n_found += 1
                check_path(free, W, path, s, t, cost)
    assert n_found > 500


def test_jps_plus_long_runs_and_landmarks_on_a_larger_map():
    # Sparse obstacles on 260 x 260: runs longer than the int8 range, landmarks on, many queries
    # reusing one searcher (tags cycle past 254, which clears the byte stamps).
    rng = np.random.default_rng(5)
    occ = rng.random((260, 260)) < 0.002
    occ[100:103, 20:240] = True
    free, W, H = padded(~occ)
    search = Searcher(free, W, H, landmarks=4)
    cells = np.flatnonzero(free)
    corners = [
        int(c)
        for c in (cells[0], cells[-1], cells[cells % W == 1][-1], cells[cells % W == W - 2][0])
    ]
    queries = [(a, b) for a in corners for b in corners] + [
        tuple(rng.choice(cells, 2)) for _ in range(10)
    ]
    for s, t in queries:
        s, t = int(s), int(t)
        cost, path = search(s, t)
        assert cost == pytest.approx(astar_cost(free, W, H, s, t), abs=1e-9)
        check_path(free, W, path, s, t, cost)
    for _ in range(130):
        search(corners[0], corners[1])
    assert search.tag < 254 and search(corners[0], corners[1])[0] == pytest.approx(
        astar_cost(free, W, H, corners[0], corners[1]), abs=1e-9
    )


def test_jps_plus_reports_no_path_and_disconnected_landmarks():
    occ = np.zeros((9, 12), dtype=bool)
    occ[:, 6] = True  # two components
    free, W, H = padded(~occ)
    for landmarks in (0, 3):
        search = Searcher(free, W, H, landmarks=landmarks)
        s, t = W + 1, 9 * W + 12
        assert math.isinf(search(s, t)[0])
        assert search(t, 9 * W + 8)[0] == pytest.approx(4.0)


def test_uniform_distances_match_dijkstra_field():
    rng = np.random.default_rng(2)
    for _ in range(20):
        free, W, H = random_map(rng, max_side=25)
        cells = np.flatnonzero(free)
        if cells.size == 0:
            continue
        src = int(rng.choice(cells))
        ref = dijkstra_field(np.where(free > 0, 0.5, np.inf), build_move_mask(free, W, H), W, src)
        dist = np.empty(free.shape[0])
        uniform_distances(free, W, src, dist, *queue_new(16))
        finite = np.isfinite(ref)
        assert (np.isfinite(dist) == finite).all()
        assert np.allclose(dist[finite], ref[finite], rtol=0, atol=1e-9)
        lm, lcells = build_landmarks(free, W, 3, *queue_new(16))
        assert lm.shape == (free.shape[0] * 3,) and free[lcells].all()


SCRIPT = textwrap.dedent(
    """
    import math, numpy as np
    import numba
    assert numba.config.DISABLE_JIT
    from terrapath._core.jps_plus import build_jump_table, jps_plus_search, jps_plus_start, nodes_new
    from terrapath._core.landmarks import build_landmarks
    from terrapath._core.protocol import EXHAUSTED, FOUND, N_STATE_RQ, ST_STATUS
    from terrapath._core.radix_queue import queue_new
    from terrapath._core.jps import extract_jps_path
    from reference import reference_astar
    rng = np.random.default_rng(4)
    occ = rng.random((11, 13)) < 0.25
    occ[0, 0] = occ[10, 12] = False
    f = np.zeros((13, 15), dtype=np.uint8); f[1:-1, 1:-1] = ~occ; free = f.reshape(-1); W = 15
    table = build_jump_table(free, W, 13)
    q = queue_new(16)
    lm, _ = build_landmarks(free, W, 2, *q)
    nodes, seen = nodes_new(free.size), np.zeros(free.size, np.uint8)
    s, t = 1 * W + 1, 11 * W + 13
    cost = np.where(occ, np.inf, 1.0)
    ref, _ = reference_astar(cost, (0, 0), (12, 10))
    for L, lmv in ((0, np.zeros(0)), (2, lm)):
        lg = lmv[t * L:(t + 1) * L].copy(); lg[~np.isfinite(lg)] = np.nan
        rk, rg, ri, rn, heads = q
        state, fs = np.zeros(N_STATE_RQ, np.int64), np.zeros(1)
        jps_plus_start(s, t, W, nodes, seen, 2 + 2 * L, rk, rg, ri, rn, heads, state, fs)
        jps_plus_search(free, table, W, t, nodes, seen, 2 + 2 * L, rk, rg, ri, rn, heads, state, fs, 1 << 40, lmv, lg)
        if math.isinf(ref):
            assert state[ST_STATUS] == EXHAUSTED
        else:
            assert state[ST_STATUS] == FOUND and abs(nodes["g"][t] - ref) <= 1e-9 * ref, (nodes["g"][t], ref)
            assert extract_jps_path(nodes["parent"], t, W)[-1] == t
    print("ok")
    """
)


def test_jps_plus_kernels_run_without_jit():
    env = subprocess_env(NUMBA_DISABLE_JIT="1")
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "ok"


def test_adapter_switches_to_jps_plus_and_stays_exact():
    from terrapath.maps.grid import GridMap
    from terrapath.search.astar import AStarOptions, plan_astar, prepare_jps, workspace
    from terrapath.search.result import Status

    rng = np.random.default_rng(8)
    cost = np.where(rng.random((70, 90)) < 0.15, np.inf, 2.0)
    cost[:3, :3] = cost[-3:, -3:] = cost[:3, -3:] = 2.0
    fresh, prepared = GridMap(cost), GridMap(cost)
    info = prepare_jps(prepared)
    assert info["table_bytes"] == 8 * 72 * 92 and info["landmark_bytes"] == 4 * 8 * 72 * 92
    queries = [((0.5, 0.5), (89.5, 69.5)), ((89.5, 0.5), (0.5, 0.5)), ((0.5, 0.5), (0.5, 0.5))]
    for i, (s, g) in enumerate(queries):
        ref = plan_astar(fresh, s, g, AStarOptions(jump_points="never"))
        first = plan_astar(fresh, s, g)  # a new map scans online until it has paid for the table
        plus = plan_astar(prepared, s, g)
        assert plus.stats["jps_plus"] and plus.stats["landmarks"] == 4
        assert i > 0 or not first.stats["jps_plus"]
        for res in (first, plus):
            assert res.status is ref.status
            if ref.path is not None:
                assert res.cost == pytest.approx(ref.cost, rel=1e-12)
                assert res.path.xy[0] == pytest.approx(ref.path.xy[0]) and res.path.xy[
                    -1
                ] == pytest.approx(ref.path.xy[-1])
    # Ski rental: once enough time went into searching the map, the next query builds and uses JPS+.
    ref = plan_astar(fresh, *queries[0], AStarOptions(jump_points="never"))
    workspace(fresh).jps.spent_s = 1e9
    res = plan_astar(fresh, *queries[0])
    assert res.stats["jps_plus"] and res.stats["landmarks"] == 4 and res.status is Status.EXACT
    assert res.cost == pytest.approx(ref.cost, rel=1e-12)
    # Limits still apply (TIMEOUT with the path to the expanded node nearest the goal), and a
    # weighted search scans online.
    res = plan_astar(prepared, *queries[0], AStarOptions(max_expansions=5))
    assert res.status is Status.TIMEOUT and res.expansions == 5 and res.stats["jps_plus"]
    res = plan_astar(
        prepared, *queries[0], AStarOptions(heuristic_weight=1.5, jump_points="always")
    )
    assert res.status is Status.APPROXIMATE and not res.stats["jps_plus"]
