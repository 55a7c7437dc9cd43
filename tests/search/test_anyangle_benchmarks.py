"""Any-angle planners against the Anya/Polyanya optimal lengths of the Moving AI any-angle set.

Uniform-cost maps AR0500SR, Milan_1_1024 and maze512-2-5 (the three whose optimal solvers agree
to 1e-12; see SOURCES.md beside the data). Start and goal are the scen integers taken as lattice
points (cell corners) with y counted from the top: Moving AI point (x, y_top) is world
(x, H - y_top) at resolution 1 on the map loaded by ``load_map`` (which flips rows).
"""

from __future__ import annotations

import csv

import numpy as np
import pytest

from terrapath.path.metrics import path_cost
from terrapath.search.planner import plan
from terrapath.search.result import Status

io = pytest.importorskip(
    "terrapath.maps.io", reason="the Moving AI loader (terrapath.maps.io) is missing"
)

# map name -> (map file, queries sampled, fraction of the queries by optimal length kept). The
# long Milan and maze queries take Theta* (w = 1, no jump points) a large part of a second each,
# so those two maps sample the shorter part of their 200 queries to keep this file fast.
MAPS = {
    "AR0500SR": ("anyangle/AR0500SR.map", 50, 1.0),
    "Milan_1_1024": ("street/Milan_1_1024.map", 30, 0.5),
    "maze512-2-5": ("maze/maze512-2-5.map", 30, 0.5),
}
# mean length / optimum allowed per method (the targets; the README quotes the measured ratios)
MEAN_RATIO = {"theta-star": 1.002, "lazy-theta-star": 1.004, "astar-smooth": 1.03}


def _queries(name, anyangle):
    rel, n, frac = MAPS[name]
    grid = io.load_map(anyangle.parent / rel)
    scen = io.read_movingai_scen(anyangle / "tasks" / f"{name}.map.scen")
    with open(anyangle / "results" / f"anya_{name}_result.csv", newline="") as fh:
        rows = list(csv.reader(fh, delimiter=";"))[1:]
    assert len(rows) == len(scen)
    opt = np.array([float(r[10]) for r in rows])
    order = np.argsort(opt, kind="stable")[: max(1, int(frac * len(opt)))]
    pick = order[np.unique(np.linspace(0, len(order) - 1, n).astype(int))]
    H = grid.ny
    q = []
    for i in pick:
        s = scen[i]
        # The loader's flip: check that the scen start is a corner of the free Moving AI cell.
        ix, iy = io.movingai_to_cell(s.start_x, s.start_y, H)
        assert not grid.lethal[iy, ix]
        q.append(
            (
                (float(s.start_x), float(H - s.start_y)),
                (float(s.goal_x), float(H - s.goal_y)),
                float(opt[i]),
            )
        )
    return grid, q


@pytest.fixture(scope="module", params=list(MAPS), ids=list(MAPS))
def workload(request, movingai_anyangle):
    return request.param, *_queries(request.param, movingai_anyangle)


@pytest.mark.slow
@pytest.mark.parametrize("method", list(MEAN_RATIO))
def test_lengths_against_anya_optimum(workload, method):
    name, grid, queries = workload
    ratios = []
    for s, g, opt in queries:
        res = plan(grid, s, g, method=method)
        assert res.status is Status.EXACT, (name, s, g)
        assert tuple(res.path.xy[0]) == s and tuple(res.path.xy[-1]) == g
        assert res.cost == pytest.approx(path_cost(grid, res.path), rel=1e-12)
        # Unit cost: the cost is the length. Never shorter than the optimum.
        assert res.cost == pytest.approx(res.length, rel=1e-9)
        assert res.length >= opt * (1.0 - 1e-9), (name, s, g, res.length, opt)
        ratios.append(res.length / opt)
    assert float(np.mean(ratios)) <= MEAN_RATIO[method], (
        name,
        method,
        np.mean(ratios),
        max(ratios),
    )
