"""The _core heap and search kernels, also interpreted with NUMBA_DISABLE_JIT=1."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np

from reference import subprocess_env
from terrapath._core.astar import build_move_mask, extract_path
from terrapath._core.heap import heap_grow, heap_new, heap_pop, heap_push
from terrapath._core.jps import extract_jps_path


def test_heap_pops_in_key_order_with_ties_to_larger_tie():
    rng = np.random.default_rng(0)
    keys, ties, items = heap_new(16)
    size = 0
    entries = [
        (float(k), float(t), i)
        for i, (k, t) in enumerate(
            zip(rng.integers(0, 20, 300), rng.integers(0, 5, 300), strict=True)
        )
    ]
    for k, t, i in entries:
        if size == keys.shape[0]:
            keys, ties, items = heap_grow(keys, ties, items, size)
        size = heap_push(keys, ties, items, size, k, t, i)
    out = []
    while size:
        out.append((keys[0], ties[0]))
        size = heap_pop(keys, ties, items, size)
    assert out == sorted(((k, t) for k, t, _ in entries), key=lambda e: (e[0], -e[1]))
    assert keys.shape[0] >= 300


def test_move_mask_corner_rule():
    # 3x3 free interior with the east neighbour of the centre lethal, padded by one lethal cell.
    free = np.zeros((5, 5), dtype=np.uint8)
    free[1:-1, 1:-1] = 1
    free[2, 3] = 0
    mask = build_move_mask(free.reshape(-1), 5, 5)
    m = int(mask[2 * 5 + 2])
    # bits: E W N S NE NW SE SW; E blocked, so NE and SE need (x+1, y) and are blocked too.
    assert [(m >> k) & 1 for k in range(8)] == [0, 1, 1, 1, 0, 1, 0, 1]
    assert mask[2 * 5 + 3] == 0 and mask[0] == 0


def test_extract_paths():
    parent = np.full(30, -1, dtype=np.int32)
    parent[7], parent[13] = 1, 7
    assert extract_path(parent, 13).tolist() == [1, 7, 13]
    # JPS: jump point 0 -> 4 (straight run of 4) -> 4 + 3*(W+1) (diagonal run of 3), W = 10.
    parent = np.full(100, -1, dtype=np.int32)
    parent[4] = 0
    parent[37] = 4
    assert extract_jps_path(parent, 37, 10).tolist() == [0, 1, 2, 3, 4, 15, 26, 37]


SCRIPT = textwrap.dedent(
    """
    import math, numpy as np
    from terrapath.maps.grid import GridMap
    from terrapath.search.astar import AStarOptions, plan_astar
    from terrapath.search.heuristics import cost_to_go
    from reference import reference_astar
    import numba
    assert numba.config.DISABLE_JIT
    rng = np.random.default_rng(1)
    for uniform in (True, False):
        c = np.ones((12, 14)) if uniform else rng.uniform(1, 3, (12, 14))
        c[rng.random((12, 14)) < 0.25] = np.inf
        c[0, 0] = c[11, 13] = 1.0 if uniform else 2.0
        grid = GridMap(c)
        ref, _ = reference_astar(c, (0, 0), (13, 11))
        for jp in ("auto", "never"):
            res = plan_astar(grid, (0.5, 0.5), (13.5, 11.5), AStarOptions(jump_points=jp))
            assert (math.isinf(ref) and res.path is None) or abs(res.cost - ref) <= 1e-9 * ref, (res.cost, ref)
        f = cost_to_go(grid, (13.5, 11.5))
        assert (math.isinf(ref) and math.isinf(f[0, 0])) or abs(f[0, 0] - ref) <= 1e-9 * ref
    print("ok")
    """
)


def test_kernels_run_without_jit():
    env = subprocess_env(NUMBA_DISABLE_JIT="1")
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "ok"
