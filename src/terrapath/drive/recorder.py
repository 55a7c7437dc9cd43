"""What a :class:`~.session.DriveSession` records: events, re-plans, paths and map changes.

The :class:`Recorder` holds the lists a :class:`~.log.DriveLog` is assembled from (the
simulator reads them at the end of a drive) and the options record of the drive.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .log import ReplanRecord, json_ready
from .replan import ReplanOutcome

__all__ = ["Recorder"]


class Recorder:
    """The session's record: one time line of events, the re-plans, the paths followed and the
    known-map changes.

    Parameters
    ----------
    options_record : dict
        The drive's option groups as plain dicts (logged with the drive).

    Examples
    --------
    >>> r = Recorder({})
    >>> r.event(1.5, "reached")
    >>> r.events
    [{'time': 1.5, 'kind': 'reached'}]
    """

    def __init__(self, options_record: dict[str, Any]) -> None:
        self.options_record = options_record
        self.events: list[dict[str, Any]] = []
        self.replans: list[ReplanRecord] = []
        self.paths: list[tuple[float, np.ndarray]] = []
        self.changes: list[tuple[float, np.ndarray, np.ndarray]] = []

    def event(self, t: float, kind: str, **data: Any) -> None:
        """Log an event of kind ``kind`` at time ``t`` (seconds) with its data."""
        self.events.append(json_ready({"time": round(t, 9), "kind": kind, **data}))

    def path(self, t: float, xy: np.ndarray, dense: np.ndarray) -> None:
        """Log a path adopted at ``t`` (the densified ``dense`` for very long ones)."""
        self.paths.append((t, np.array(dense if len(xy) > 4000 else xy)))

    def change(self, t: float, cells: np.ndarray, costs: np.ndarray) -> None:
        """Log the known-map cells (``(ix, iy)``) that changed at ``t`` and their new costs."""
        self.changes.append((t, cells, costs))

    def replan(
        self, t_req: float, ready: float, reason: str, out: ReplanOutcome, failure_kind: str
    ) -> None:
        """Log a finished re-plan asked at ``t_req`` for ``reason``, its path ready at
        ``ready``, with the kind of the failure that came of it (``""``: none)."""
        self.replans.append(
            ReplanRecord(
                t_req,
                out.elapsed_s,
                ready - t_req,
                out.method,
                reason,
                out.status,
                out.replanner,
                out.fallback,
                out.fallback_reason,
                "" if out.fallback_failure is None else out.fallback_failure.kind.value,
                failure_kind,
            )
        )
