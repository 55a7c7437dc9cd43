"""Planning from several threads on one shared map gives the serial answers (issue 13).

The kernels release the GIL and the adapters keep per-map workspaces, so a search's state must
be per thread while the map's read-only data (padded arrays, JPS+ tables, heuristic fields) is
shared (docs/architecture.md, "Threads"). For every registered method, 4 threads plan the same
queries on one ``GridMap`` (uniform and weighted) and each result must equal the serial one:
same status, cost within 1e-9, same path. Limits are expansion counts, not time, so every
result is deterministic.
"""

from __future__ import annotations

import math
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import terrapath as tp
from terrapath.maps.grid import GridMap
from terrapath.search import astar as A
from terrapath.search.registry import CAR_LIKE_METHODS, available_methods
from terrapath.search.result import Status

THREADS = 4
#: Deterministic limits: no wall clock in the result.
LIMITS = {"max_time_s": None, "max_expansions": 20_000}


def _blobby(n: int, seed: int, weighted: bool) -> np.ndarray:
    """An ``n x n`` map with square obstacles (and cost 1-4 terrain if ``weighted``)."""
    rng = np.random.default_rng(seed)
    cost = 1.0 + 3.0 * rng.random((n, n)) if weighted else np.ones((n, n))
    for _ in range(n // 3):
        x, y = rng.integers(0, n - 4, size=2)
        w, h = rng.integers(1, 5, size=2)
        cost[y : y + h, x : x + w] = np.inf
    return cost


def _maps() -> dict[str, np.ndarray]:
    return {"uniform": _blobby(96, 1, False), "weighted": _blobby(96, 2, True)}


def _queries(cost: np.ndarray, n: int, seed: int) -> list[tuple[tuple[float, float], ...]]:
    """``n`` (start, goal, heading) triples between free cells at least 30 m apart."""
    rng = np.random.default_rng(seed)
    free = np.argwhere(np.isfinite(cost))
    out: list[tuple[tuple[float, float], ...]] = []
    while len(out) < n:
        (sy, sx), (gy, gx) = free[rng.integers(len(free), size=2)]
        if math.hypot(gx - sx, gy - sy) < 30:
            continue
        h = float(rng.uniform(-math.pi, math.pi))
        out.append(((sx + 0.5, sy + 0.5), (gx + 0.5, gy + 0.5), (h, 0.0)))
    return out


def _plan(grid: GridMap, method: str, q, **opts):
    (s, g, (h, _)) = q
    try:
        return tp.plan(grid, s, g, method, heading=h, **LIMITS, **opts)
    except tp.TerrapathError as exc:  # a blocked car-like start is an answer too
        return type(exc).__name__


def _key(res) -> tuple:
    if isinstance(res, str):
        return (res,)
    return (res.status,)


def _check_same(ref, got, what: str) -> None:
    assert _key(got) == _key(ref), what
    if isinstance(ref, str) or ref.path is None:
        assert isinstance(got, str) or got.path is None, what
        return
    assert abs(got.cost - ref.cost) <= 1e-9 * max(1.0, abs(ref.cost)), what
    assert got.path.xy.shape == ref.path.xy.shape, what
    assert np.array_equal(got.path.xy, ref.path.xy), what


def _threaded(fn, items: list, rounds: int = 1) -> list[list]:
    """Each of THREADS threads runs ``fn`` on every item (in its own order); results per thread,
    in item order."""
    barrier = threading.Barrier(THREADS)

    def worker(k: int) -> list:
        order = list(range(len(items)))
        np.random.default_rng(k).shuffle(order)
        out: list = [None] * len(items)
        barrier.wait()
        for _ in range(rounds):
            for i in order:
                out[i] = fn(items[i])
        return out

    with ThreadPoolExecutor(THREADS) as pool:
        return list(pool.map(worker, range(THREADS)))


@pytest.fixture(scope="module", autouse=True)
def _warm():
    tp.warm_up(available_methods(), drive=False)


def _n_queries(method: str) -> int:
    return 4 if method in CAR_LIKE_METHODS else 10


@pytest.mark.parametrize("kind", ["uniform", "weighted"])
@pytest.mark.parametrize("method", available_methods())
def test_threads_on_one_map_give_the_serial_answers(method, kind):
    cost = _maps()[kind]
    grid = GridMap(cost)
    if kind == "uniform":
        A.prepare_jps(grid)  # one A* variant throughout: JPS+ with landmarks
    queries = _queries(cost, _n_queries(method), seed=len(method))
    serial = [_plan(grid, method, q) for q in queries]
    assert any(not isinstance(r, str) and r.path is not None for r in serial)
    for k, results in enumerate(_threaded(lambda q: _plan(grid, method, q), queries)):
        for i, (ref, got) in enumerate(zip(serial, results, strict=True)):
            _check_same(ref, got, f"{method} on {kind}: thread {k}, query {i}")


def test_online_jump_point_search_from_threads():
    """Weighted JPS never uses the JPS+ data: the online scan's buffers are per thread too."""
    cost = _maps()["uniform"]
    grid = GridMap(cost)
    queries = _queries(cost, 10, seed=5)
    opts = {"heuristic_weight": 1.5, "jump_points": "always"}
    serial = [_plan(grid, "astar", q, **opts) for q in queries]
    assert all(r.status is Status.APPROXIMATE for r in serial)
    for results in _threaded(lambda q: _plan(grid, "astar", q, **opts), queries):
        for ref, got in zip(serial, results, strict=True):
            _check_same(ref, got, "weighted JPS")


def test_jps_plus_is_built_once_while_threads_plan(monkeypatch):
    """A fresh uniform map that moves on to JPS+ under 4 threads: every answer keeps the optimal
    cost, and the jump table and the landmarks are built once."""
    cost = _maps()["uniform"]
    grid = GridMap(cost)
    queries = _queries(cost, 8, seed=7)
    serial = [_plan(grid, "astar", q, jump_points="never") for q in queries]
    builds = {"table": 0, "landmarks": 0}
    real_table, real_lm = A.build_jump_table, A.build_landmarks

    def table(*a):
        builds["table"] += 1
        return real_table(*a)

    def landmarks(*a):
        builds["landmarks"] += 1
        return real_lm(*a)

    monkeypatch.setattr(A, "build_jump_table", table)
    monkeypatch.setattr(A, "build_landmarks", landmarks)
    A.workspace(grid).jps.spent_s = 1e9  # the ski-rental account says: build now
    runs = _threaded(lambda q: _plan(grid, "astar", q), queries, rounds=2)
    assert builds == {"table": 1, "landmarks": 1}
    for results in runs:
        for ref, got in zip(serial, results, strict=True):
            assert got.status is ref.status is Status.EXACT
            assert got.cost == pytest.approx(ref.cost, rel=1e-12)
            assert got.cost == pytest.approx(tp.path_cost(grid, got.path.xy), rel=1e-12)


def test_astar_smooth_does_not_depend_on_the_map_history():
    """The same query on a fresh uniform map and on one that moved on to JPS+ (and landmarks)
    after many queries: the same smoothed path and cost (issue 13: up to 1.28 % apart)."""
    cost = _maps()["uniform"]
    queries = _queries(cost, 12, seed=11)
    fresh = [_plan(GridMap(cost), "astar-smooth", q) for q in queries]
    used = GridMap(cost)
    for q in _queries(cost, 30, seed=12):
        _plan(used, "astar", q)
    A.prepare_jps(used)
    assert _plan(used, "astar", queries[0]).stats["jps_plus"]
    for i, q in enumerate(queries):
        _check_same(fresh[i], _plan(used, "astar-smooth", q), f"query {i}")


def test_a_parent_cycle_raises_instead_of_hanging():
    """Path extraction is bounded by the number of cells (issue 13: a hang in extraction)."""
    from terrapath._core.astar import extract_path
    from terrapath._core.jps import extract_jps_path

    parent = np.array([1, 2, 0, -1], dtype=np.int32)
    with pytest.raises(RuntimeError, match="this is a bug in terrapath"):
        extract_path(parent, 0)
    with pytest.raises(RuntimeError, match="this is a bug in terrapath"):
        extract_jps_path(parent, 0, 2)
    assert extract_path(np.array([-1, 0], dtype=np.int32), 1).tolist() == [0, 1]


@pytest.mark.parametrize("method", ["astar", "field-dstar"])
def test_one_incremental_planner_shared_by_threads_takes_turns(method):
    """An ``IncrementalPlanner`` is one mutable search: calls from several threads serialise on
    its lock, so every plan equals the serial one (here with no updates between them)."""
    from terrapath.search.dstar_lite import IncrementalPlanner

    cost = _maps()["weighted"]
    queries = _queries(cost, 8, seed=13)
    goal = queries[0][1]
    starts = [q[0] for q in queries]
    inc = IncrementalPlanner(GridMap(cost), goal, method=method)
    serial = [inc.plan(s) for s in starts]
    for results in _threaded(inc.plan, starts):
        for ref, got in zip(serial, results, strict=True):
            _check_same(ref, got, f"incremental {method}")
    # The turns are the planner's lock: a call waits while another thread holds it.
    done = threading.Event()
    with inc._lock:
        t = threading.Thread(target=lambda: (inc.update([[1, 1]], 2.0), done.set()))
        t.start()
        assert not done.wait(0.2)
    t.join(5.0)
    assert done.is_set()
