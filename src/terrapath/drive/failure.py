"""Typed failure records of re-plans and drives: :class:`FailureKind` and :class:`ReplanFailure`.

A re-plan that produces no path, a re-plan that falls back to another step, and a drive that ends
without reaching the goal carry a :class:`ReplanFailure`: a kind to branch on (never the text of
the message) and a human message. :attr:`terrapath.drive.log.DriveLog.reason` stays the message;
``DriveLog.failure`` is the record, and ``ReplanRecord.failure_kind`` / ``fallback_kind`` are the
kinds of one re-plan.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any

from ..errors import InvalidParameter

__all__ = ["FailureKind", "ReplanFailure"]


class FailureKind(str, enum.Enum):
    """Why a re-plan or a drive failed (the value is what logs store).

    * ``goal-blocked`` -- the goal is covered by an obstacle (known map or planning map);
    * ``start-blocked`` -- the query's start is lethal on the planning map;
    * ``out-of-bounds`` -- a query point lies off the map;
    * ``no-path`` -- the search finished without reaching its goal;
    * ``budget`` -- the re-plan's on-line time budget (``ReplanOptions.max_time_s``) ran out;
    * ``rejected`` -- the path checker (:func:`terrapath.drive.replan.find_blocked`) rejects the
      path a re-plan returned;
    * ``repeated`` -- a local re-plan returned the section it was asked to replace;
    * ``replan-loop`` -- ``ReplanOptions.max_tries`` re-plans in a row were rejected or repeated;
    * ``replan-limit`` -- the drive reached ``DriveOptions.max_replans``;
    * ``stuck`` -- the recovery behaviour ran out (``DriveOptions.max_recoveries``);
    * ``time-limit`` -- the drive ran past ``DriveOptions.max_time_s``;
    * ``collision`` -- the body met an obstacle.
    """

    GOAL_BLOCKED = "goal-blocked"
    START_BLOCKED = "start-blocked"
    OUT_OF_BOUNDS = "out-of-bounds"
    NO_PATH = "no-path"
    BUDGET = "budget"
    REJECTED = "rejected"
    REPEATED = "repeated"
    REPLAN_LOOP = "replan-loop"
    REPLAN_LIMIT = "replan-limit"
    STUCK = "stuck"
    TIME_LIMIT = "time-limit"
    COLLISION = "collision"

    @classmethod
    def parse(cls, value: Any, context: str = "failure.kind") -> FailureKind:
        """The kind called ``value`` (a :class:`FailureKind` or its string value).

        >>> FailureKind.parse("goal-blocked") is FailureKind.GOAL_BLOCKED
        True
        """
        try:
            return cls(value)
        except ValueError:
            raise InvalidParameter(
                f"{context}: must be one of {', '.join(k.value for k in cls)}, got {value!r}"
            ) from None


@dataclass(frozen=True)
class ReplanFailure:
    """A typed failure: what kind, the human message, and where (if known).

    Attributes
    ----------
    kind : FailureKind
    message : str
        The human-readable reason (what ``DriveLog.reason`` shows).
    where_xy : (float, float) or None
        The point it concerns, metres (the query's start, the vehicle...), when known.

    Examples
    --------
    >>> f = ReplanFailure(FailureKind.NO_PATH, "no path from (1.0, 2.0)", (1.0, 2.0))
    >>> str(f), f.kind.value
    ('no path from (1.0, 2.0)', 'no-path')
    >>> ReplanFailure.from_dict(f.to_dict()) == f
    True
    """

    kind: FailureKind
    message: str
    where_xy: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", FailureKind.parse(self.kind))
        if self.where_xy is not None:
            object.__setattr__(self, "where_xy", (float(self.where_xy[0]), float(self.where_xy[1])))

    def __str__(self) -> str:
        return self.message

    def with_message(self, message: str) -> ReplanFailure:
        """The same failure with another message (e.g. prefixed with its context)."""
        return ReplanFailure(self.kind, message, self.where_xy)

    def to_dict(self) -> dict[str, Any]:
        """Plain data for JSON (``kind`` as its string value)."""
        return {
            "kind": self.kind.value,
            "message": self.message,
            "where_xy": None if self.where_xy is None else list(self.where_xy),
        }

    @classmethod
    def from_dict(cls, rec: dict[str, Any]) -> ReplanFailure:
        """A failure from :meth:`to_dict`'s mapping."""
        xy = rec.get("where_xy")
        return cls(
            FailureKind.parse(rec.get("kind")),
            str(rec.get("message", "")),
            None if xy is None else (float(xy[0]), float(xy[1])),
        )
