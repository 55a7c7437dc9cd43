"""Small shared type aliases (no behaviour)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Union

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from .scenarios.loader import Scenario

__all__ = ["ArrayF", "ArrayI", "PointLike", "PointsLike", "PoseLike", "ScenarioLike"]

#: A point in world coordinates, metres: ``(x, y)``.
PointLike = Union[Sequence[float], "np.ndarray"]
#: Points in world coordinates, metres: an array of shape ``(N, 2)`` or a sequence of ``(x, y)``.
PointsLike = Union[Sequence[PointLike], "np.ndarray"]
#: A pose: ``(x, y, yaw)``, world metres and radians (REP-103: 0 = east, counter-clockwise).
PoseLike = Union[Sequence[float], "np.ndarray"]
#: A loaded :class:`~terrapath.Scenario`, a built-in scenario name or the path of a scenario file.
ScenarioLike = Union["Scenario", str, "os.PathLike[str]"]
ArrayF = npt.NDArray[np.float64]
ArrayI = npt.NDArray[np.int64]
