"""The drive matrix: every method x every re-planner that drives it x seeds, on the three built-in
hidden-obstacle scenarios, with their animal and the obstacle roulette.

What every drive must show: no collision the vehicle drove into (``DriveLog.collisions``, checked
again here at every logged pose against the static obstacles present then), every re-plan ran
the method asked for (or the drive logged the switch), and a drive that does not reach the goal
ends with a reason. Over the matrix, at least 95 % of the drives reach the goal.

``TERRAPATH_FULL=1`` runs 20 seeds per combination on each scenario. The default suite runs a
slice of it: one seed per combination on ``seed-field-hidden``, and on each of the two harder
scenarios one seed per method with the method's default re-planner. Drives are unthreaded with
the ``zero`` latency model (the default without threads), so each one is a pure function of its
scenario, method, re-planner and seed, and the slice is the same on every run.
"""

from __future__ import annotations

import dataclasses
import functools
import os

import pytest

from reference import static_body_hits
from terrapath.drive.failure import FailureKind
from terrapath.drive.log import DriveLog
from terrapath.drive.options import DriveOptions
from terrapath.drive.simulator import drive
from terrapath.scenarios import load_scenario
from terrapath.search.registry import METHODS

FULL = os.environ.get("TERRAPATH_FULL") == "1"
SCENARIOS = ("seed-field-hidden", "seed-field-dense", "open-field-wall")
N_SEEDS = 20
ROULETTE = {"chance": 100}  # a new obstacle with probability 1/100 per 0.1 s step (at most 5)
MIN_REACHED = 0.95


@dataclasses.dataclass(frozen=True)
class Case:
    scenario: str
    method: str
    replanner: str
    seed: int

    def __str__(self) -> str:
        return f"{self.scenario}-{self.method}-{self.replanner}-s{self.seed}"


def _cases() -> list[Case]:
    """The matrix (``TERRAPATH_FULL=1``) or its default slice; the re-planners each method
    supports come from the registry (``Method.replanners``)."""
    cases = []
    for scenario in SCENARIOS:
        for name, record in METHODS.items():
            if FULL:
                replanners = record.replanners
                seeds: tuple[int, ...] = tuple(range(N_SEEDS))
            elif scenario == "seed-field-hidden":
                replanners, seeds = record.replanners, (0,)
            else:
                replanners, seeds = (record.default_replanner,), (1,)
            cases += [Case(scenario, name, rp, s) for rp in replanners for s in seeds]
    return cases


CASES = _cases()


@functools.cache
def _scenario(name: str):
    return load_scenario(name)


@functools.cache
def _drive(case: Case) -> DriveLog:
    """One drive of the matrix, run once per test session and shared by the tests below."""
    return drive(
        _scenario(case.scenario),
        replanner=case.replanner,
        seed=case.seed,
        threaded=False,
        roulette=ROULETTE,
        replan={"method": case.method},
    )


def _switch_logged(log: DriveLog, method: str) -> bool:
    """Whether an event of the drive names ``method`` (a logged switch to another method)."""
    return any(method in e.values() for e in log.events)


@pytest.mark.parametrize("case", CASES, ids=str)
def test_matrix_drive(case):
    log = _drive(case)
    scn = _scenario(case.scenario)
    where = (str(case), log.outcome, log.reason)
    assert log.collisions == 0, where
    assert static_body_hits(log, scn) == 0, where
    assert log.outcome == "reached" or log.reason, where
    # re-planning never loops: no drive reaches the max_replans cap
    assert log.failure is None or log.failure.kind is not FailureKind.REPLAN_LIMIT, where
    assert len(log.replans) < DriveOptions().max_replans, where
    for r in log.replans:
        assert r.method == case.method or _switch_logged(log, r.method), (where, r)


def test_matrix_reaches_the_goal():
    """At least 95 % of the drives of the matrix (or of its slice) reach the goal."""
    logs = {case: _drive(case) for case in CASES}
    failed = [f"{c}: {log.outcome} ({log.reason})" for c, log in logs.items() if not log.reached]
    assert len(failed) <= (1.0 - MIN_REACHED) * len(CASES), (
        f"{len(failed)} of {len(CASES)} drives did not reach the goal:\n" + "\n".join(failed)
    )
