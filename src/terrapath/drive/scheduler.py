"""The re-plan scheduler of a :class:`~.session.DriveSession`: re-plan requests, the worker
thread and the re-plan in flight, its latency, the path checker on its path and the retries."""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TYPE_CHECKING, Any

import numpy as np

from .failure import FailureKind, ReplanFailure
from .options import DriveOptions
from .replan import ReplanJob, ReplanOutcome, find_blocked
from .tracker import TrackPath

if TYPE_CHECKING:
    from ..maps.grid import GridMap
    from .replan import PlanningMap

__all__ = ["ReplanScheduler"]


class _Pending:
    """A re-plan in flight: the future (or the synchronous outcome) and when it was asked."""

    def __init__(
        self, job: ReplanJob, t_req: float, future: Future | None, outcome: ReplanOutcome | None
    ) -> None:
        self.job = job
        self.t_req = t_req
        self.future = future
        self.outcome = outcome
        self.wall0 = time.perf_counter()

    def result(self) -> ReplanOutcome:
        if self.outcome is None:
            assert self.future is not None
            self.outcome = self.future.result()
        return self.outcome


class ReplanScheduler:
    """Runs a session's re-plans, one at a time: inline, or in a worker thread when threaded.

    Parameters
    ----------
    replanner : object
        The re-planner (``replan(job) -> ReplanOutcome``).
    opts : DriveOptions
        ``threaded``, ``latency_s``.
    latency_model : {"zero", "fixed", "measured"}
        When a re-plan's path is available in simulated time.
    max_tries : int
        Rejected re-plans in a row that end the drive (``ReplanOptions.max_tries``).
    planning : PlanningMap
    grid : GridMap
    event : callable
        ``event(kind, **data)``: logs an event of the session.
    """

    def __init__(
        self,
        replanner: Any,
        opts: DriveOptions,
        latency_model: str,
        max_tries: int,
        planning: PlanningMap,
        grid: GridMap,
        event: Callable[..., None],
    ) -> None:
        self.replanner = replanner
        self.opts = opts
        self.latency_model = latency_model
        self.max_tries = max_tries
        self.planning = planning
        self.grid = grid
        self.res = grid.resolution
        self.event = event
        self.pending: _Pending | None = None
        self.executor: ThreadPoolExecutor | None = None
        self.rejected = 0  # re-plans in a row whose path the checker rejected (max_tries)
        self.updates: list[tuple[np.ndarray, np.ndarray]] = []

    def take_updates(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The planning-map changes since the last job (for the incremental re-planner)."""
        updates, self.updates = self.updates, []
        return updates

    def reason_for(self, reason: str) -> str:
        """After a rejected path the next ``blocked`` request is a ``retry`` (which the local
        re-planner plans in full)."""
        if reason == "blocked" and self.rejected:
            return "retry"
        return reason

    def submit(self, job: ReplanJob, t: float) -> None:
        """Start the re-plan ``job`` asked at ``t`` (in the worker thread when threaded)."""
        if self.opts.threaded and self.executor is None:
            self.executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="terrapath-replan")
        if self.executor is not None:
            self.pending = _Pending(job, t, self.executor.submit(self.replanner.replan, job), None)
        else:
            self.pending = _Pending(job, t, None, self.replanner.replan(job))

    def ready_at(self, until: float) -> float | None:
        """Simulated time the pending re-plan's path is available, if it is by ``until``."""
        p = self.pending
        assert p is not None
        if self.latency_model == "zero":
            p.result()
            return p.t_req
        if self.latency_model == "fixed":
            due = p.t_req + self.opts.latency_s
            if due > until:
                return None
            p.result()
            return due
        if p.outcome is None and (p.future is None or not p.future.done()):
            # Still running: its latency is at least the wall time so far.
            if p.t_req + (time.perf_counter() - p.wall0) > until:
                return None
        return p.t_req + p.result().elapsed_s

    def take(self) -> tuple[_Pending, ReplanOutcome]:
        """The finished pending re-plan and its outcome (no re-plan is pending after)."""
        p = self.pending
        assert p is not None
        out = p.result()
        self.pending = None
        return p, out

    def rejects(self, job: ReplanJob, xy: np.ndarray) -> ReplanFailure | None:
        """Why the path checker rejects ``xy``, a re-plan's path for ``job``, or None.

        The check is :func:`~.replan.find_blocked` on the job's own snapshot (the map the
        path was planned on, the vehicle's surroundings at the request exempt, as for
        planning): a path blocked there would be re-planned again at once, and again -- a
        loop. A path blocked only by what the sensor saw since is adopted and re-planned as
        usual.
        """
        track = TrackPath(xy, self.res)
        cost, known = job.snapshot
        hit = find_blocked(
            track,
            0.0,
            cost,
            self.grid,
            np.isinf(known),
            job.pose[:2],
            self.planning.radius_m + self.res,
        )
        if hit is None:
            return None
        px, py = (float(c) for c in track.point_at(hit[0]))
        return ReplanFailure(
            FailureKind.REJECTED,
            f"the {job.reason} re-plan's path is blocked at ({px:.1f}, {py:.1f}) m on the map "
            "it was planned on",
            (px, py),
        )

    def reject(self, why: ReplanFailure) -> ReplanFailure | None:
        """Count a rejected re-plan (the old path stays); the failure that ends the drive after
        ``max_tries`` of them in a row, else None (the next try is a full re-plan)."""
        self.rejected += 1
        self.event(
            "replan-rejected",
            failure_kind=why.kind.value,
            reason=why.message,
            tries=self.rejected,
            max_tries=self.max_tries,
        )
        if self.rejected < self.max_tries:
            return None
        return ReplanFailure(
            FailureKind.REPLAN_LOOP,
            f"{self.rejected} re-plans in a row returned a path the path checker rejects "
            f"(the last: {why.message}); stopped",
            why.where_xy,
        )

    def close(self) -> None:
        """Stop the worker thread (waits for a re-plan in flight)."""
        if self.executor is not None:
            self.executor.shutdown(wait=True, cancel_futures=True)
            self.executor = None
