"""``max_time_s`` is honoured, warm, by every method: within 2 x the limit + 50 ms (issue 13).

Compilation is not search: the kernels are warmed first (``tp.warm_up``). A map's one-time
set-up (padded arrays, heuristic fields) counts inside the budget of the query that makes it;
the chunk schedule (``search/_common.run_chunked``) starts with a small chunk on a short
budget, so no method runs thousands of expansions before it first looks at the clock. The
bound has slack for a loaded 2-core machine (docs/conventions.md); each timing gets 3 tries,
so that a descheduled thread is not taken for an overshoot.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import terrapath as tp
from terrapath.maps.grid import GridMap
from terrapath.search._common import clamp_expansions, run_chunked
from terrapath.search.registry import available_methods
from terrapath.search.result import Status

SLACK_S = 0.05
TRIES = 3
N = 1000
START, GOAL = (2.5, 2.5), (N - 2.5, N - 2.5)


def _cost(n: int, seed: int = 3) -> np.ndarray:
    """Cost 1-3 terrain with 8 % lethal cells; free corners for start and goal."""
    rng = np.random.default_rng(seed)
    cost = 1.0 + 2.0 * rng.random((n, n))
    cost[rng.random((n, n)) < 0.08] = np.inf
    cost[:5, :5] = cost[-5:, -5:] = 1.0
    return cost


@pytest.fixture(scope="module")
def big_maps() -> dict[str, GridMap]:
    tp.warm_up(available_methods(), drive=False)
    cost = _cost(N)
    return {"weighted": GridMap(cost), "uniform": GridMap(np.where(np.isfinite(cost), 1.0, cost))}


def _timed(grid: GridMap, method: str, limit: float, start=START, goal=GOAL):
    t0 = time.perf_counter()
    res = tp.plan(grid, start, goal, method, heading=0.0, max_time_s=limit)
    return res, time.perf_counter() - t0


@pytest.mark.parametrize("kind", ["weighted", "uniform"])
@pytest.mark.parametrize("method", available_methods())
def test_every_method_honours_short_limits_warm(method, kind, big_maps):
    grid = big_maps[kind]
    _timed(grid, method, 0.05)  # the map's one-time set-up, inside a budget of its own
    for limit in (0.01, 0.05):
        times = []
        for _ in range(TRIES):
            res, elapsed = _timed(grid, method, limit)
            times.append(elapsed)
            if limit == 0.01:  # the map is big enough that no method ends in 10 ms
                assert res.status is Status.TIMEOUT, (method, kind, res.status)
                assert res.stats.get("limit") == "max_time_s"
            if elapsed <= 2 * limit + SLACK_S:
                break
        assert min(times) <= 2 * limit + SLACK_S, (method, kind, limit, times)


@pytest.mark.parametrize("method", available_methods())
def test_set_up_on_a_new_map_counts_inside_the_budget(method, big_maps):
    """A new 400 x 400 map per query: its set-up is part of the 10 ms."""
    cost = _cost(400, seed=4)
    times = []
    for _ in range(TRIES):
        res, elapsed = _timed(GridMap(cost), method, 0.01, goal=(397.5, 397.5))
        times.append(elapsed)
        if elapsed <= 2 * 0.01 + SLACK_S:
            break
    assert min(times) <= 2 * 0.01 + SLACK_S, (method, times)


@pytest.mark.parametrize("method", available_methods())
def test_max_expansions_beyond_int64_means_unlimited(method):
    """``2**70`` used to raise OverflowError in the kernels; now it is clamped in one place."""
    grid = GridMap(np.ones((20, 20)))
    for limit in (None, 1.0):
        res = tp.plan(
            grid, (2.5, 2.5), (16.5, 16.5), method, max_expansions=2**70, max_time_s=limit
        )
        assert res.status in (Status.EXACT, Status.APPROXIMATE)
    assert clamp_expansions(2**70) == clamp_expansions(None) == 1 << 62 == clamp_expansions(1 << 62)
    assert clamp_expansions(5) == 5


# ---------------------------------------------------------------------------- the chunk schedule
class _FakeKernel:
    """A kernel of ``per_exp_s`` seconds per expansion and ``total`` expansions to the goal."""

    def __init__(self, per_exp_s: float, total: int = 10**9) -> None:
        self.per_exp_s, self.total, self.done, self.chunks = per_exp_s, total, 0, []

    def step(self, todo: int) -> bool:
        n = min(todo, self.total - self.done)
        self.chunks.append(todo)
        end = time.perf_counter() + n * self.per_exp_s
        while time.perf_counter() < end:
            pass
        self.done += n
        return self.done < self.total

    def expansions(self) -> int:
        return self.done


def test_a_short_budget_starts_with_a_small_chunk():
    """20 us per expansion (a car-like method): 4096 expansions would be 82 ms."""
    k = _FakeKernel(20e-6)
    t0 = time.perf_counter()
    assert run_chunked(k.step, k.expansions, None, 0.01, t0) == "max_time_s"
    elapsed = time.perf_counter() - t0
    assert k.chunks[0] <= 4096 * 0.01 / 0.25
    assert elapsed <= 2 * 0.01 + SLACK_S
    # A long budget keeps the full first chunk, and the chunks grow at most 8x each.
    k = _FakeKernel(0.0, total=100_000)
    assert run_chunked(k.step, k.expansions, None, 30.0, time.perf_counter()) is None
    assert k.chunks[0] == 4096
    assert all(b <= 8 * a for a, b in zip(k.chunks, k.chunks[1:], strict=False))


def test_set_up_that_used_the_budget_stops_after_one_expansion():
    k = _FakeKernel(0.0)
    t0 = time.perf_counter() - 1.0  # the query began a second ago
    assert run_chunked(k.step, k.expansions, None, 0.5, t0) == "max_time_s"
    assert k.done == 1


def test_expansion_limits_are_exact_and_clamped():
    k = _FakeKernel(0.0)
    assert run_chunked(k.step, k.expansions, 12_345, 30.0, time.perf_counter()) == (
        "max_expansions"
    )
    assert k.done == 12_345
    k = _FakeKernel(0.0, total=50_000)
    assert run_chunked(k.step, k.expansions, 2**70, None, time.perf_counter()) is None
    assert k.done == 50_000
