"""On-line driving: simulate the vehicle, discover obstacles, re-plan while driving.

``drive(scenario, replanner="incremental", seed=0, **options) -> DriveLog`` in
:mod:`.simulator`, a simulator around :class:`.session.DriveSession` (the loop a real vehicle
calls: ``DriveSession(...).update(pose, detections=...) -> SessionStep``); the options dataclasses in :mod:`.options`; the tracker, sensor and
re-planners in :mod:`.tracker`, :mod:`.sensor` and :mod:`.replan`. Importing this package loads
no planner: the simulator imports the public ``plan`` and ``IncrementalPlanner`` when it runs.
"""

from __future__ import annotations

import sys
import types
from typing import Any

from ..types import ScenarioLike
from .failure import FailureKind, ReplanFailure
from .log import DriveLog, ReplanRecord
from .options import (
    DriveOptions,
    ReplanOptions,
    RouletteOptions,
    SensorOptions,
    SpeedOptions,
    TrackerOptions,
)

__all__ = [
    "DriveLog",
    "DriveOptions",
    "DriveSession",
    "FailureKind",
    "ReplanFailure",
    "ReplanOptions",
    "ReplanRecord",
    "RouletteOptions",
    "SensorOptions",
    "SessionStep",
    "SpeedOptions",
    "TrackerOptions",
    "drive",
]


def __getattr__(name: str) -> Any:
    if name in ("DriveSession", "SessionStep"):  # loaded on first use (it imports the planners)
        from . import session

        return getattr(session, name)
    raise AttributeError(f"module 'terrapath.drive' has no attribute {name!r}")


def drive(
    scenario: ScenarioLike, replanner: str | None = None, seed: int | None = None, **options: Any
) -> DriveLog:
    """See :func:`terrapath.drive.simulator.drive`."""
    from .simulator import drive as _drive

    return _drive(scenario, replanner, seed, **options)


class _CallableModule(types.ModuleType):
    """``terrapath.drive`` is both this package and the function ``tp.drive(scenario, ...)``.

    Python binds a subpackage to its parent's attribute of the same name on import, so a function
    ``terrapath.drive`` would be replaced by this module whenever ``terrapath.drive.*`` is
    imported. Making the module callable keeps ``tp.drive(...)`` (docs/design-notes.md) working
    however the package was imported.
    """

    def __call__(
        self,
        scenario: ScenarioLike,
        replanner: str | None = None,
        seed: int | None = None,
        **options: Any,
    ) -> DriveLog:
        return drive(scenario, replanner, seed, **options)


sys.modules[__name__].__class__ = _CallableModule
