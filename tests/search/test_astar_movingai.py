"""Grid A* and jump point search reproduce the published Moving AI optimal lengths."""

from __future__ import annotations

import numpy as np
import pytest

from terrapath.search.astar import AStarOptions, plan_astar
from terrapath.search.result import Status

io = pytest.importorskip(
    "terrapath.maps.io", reason="the Moving AI loader (terrapath.maps.io) is missing"
)

# (map, scenarios sampled, tolerance): small maps densely, the large ones at their longest buckets.
CASES = [
    ("dao/den312d.map", 30, 1e-6),
    ("street/Berlin_1_256.map", 30, 1e-6),
    ("random/random512-40-0.map", 25, 1e-6),
    ("room/32room_000.map", 25, 1e-6),
    ("dao/brc202d.map", 20, 1e-6),
    ("street/Milan_1_1024.map", 15, 1e-6),
    ("maze/maze512-32-0.map", 20, 0.005),  # older hog2 file: about 6 significant digits
]


@pytest.mark.slow
@pytest.mark.parametrize(("rel", "n", "tol"), CASES, ids=[c[0].split("/")[1] for c in CASES])
def test_movingai_optimal_lengths(rel, n, tol, movingai_root):
    grid = io.load_map(movingai_root / rel)
    scen = io.read_movingai_scen(movingai_root / (rel + ".scen"))
    # Evenly spaced over the file (sorted by bucket), always including the longest query.
    pick = sorted(set(np.linspace(0, len(scen) - 1, n).astype(int)))
    for i in pick:
        s = scen[i]
        sx, sy = io.movingai_to_cell(s.start_x, s.start_y, grid.ny)
        gx, gy = io.movingai_to_cell(s.goal_x, s.goal_y, grid.ny)
        for jp in ("auto", "never"):
            if jp == "never" and i not in pick[:: max(1, len(pick) // 6)]:
                continue  # plain A* on a subset: it is the slow one
            res = plan_astar(
                grid, (sx + 0.5, sy + 0.5), (gx + 0.5, gy + 0.5), AStarOptions(jump_points=jp)
            )
            assert res.status is Status.EXACT, (rel, i, jp)
            assert res.stats["jump_points"] is (jp == "auto")
            assert abs(res.cost - s.optimal_length) <= tol, (rel, i, jp, res.cost, s.optimal_length)
            cells = np.floor(res.path.xy).astype(int)
            assert not grid.lethal[cells[:, 1], cells[:, 0]].any()
            d = np.diff(cells, axis=0)
            assert (np.abs(d).max(axis=1) == 1).all()
            diag = np.flatnonzero((d[:, 0] != 0) & (d[:, 1] != 0))
            a, b = cells[diag], cells[diag + 1]
            assert (
                not grid.lethal[a[:, 1], b[:, 0]].any() and not grid.lethal[b[:, 1], a[:, 0]].any()
            )
