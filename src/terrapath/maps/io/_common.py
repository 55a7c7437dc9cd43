"""Helpers shared by the format modules: reading a file, checking geometry, building the grid."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ...errors import InvalidMap
from ..grid import GridMap


def read_bytes(path: FsPath) -> bytes:
    """Read a whole file, turning missing/unreadable/empty files into :class:`InvalidMap`."""
    if not path.exists():
        raise InvalidMap(f"{path}: file not found")
    if path.is_dir():
        raise InvalidMap(f"{path}: is a directory, expected a map file")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InvalidMap(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if not data:
        raise InvalidMap(f"{path}: file is empty, expected map data")
    return data


def check_geometry(path: Any, resolution: Any, origin: Any) -> tuple[float, tuple[float, float]]:
    """Validate resolution/origin for a file, naming the file in the message."""
    try:
        r = float(resolution)
    except (TypeError, ValueError):
        raise InvalidMap(
            f"{path}: resolution: must be a number > 0 (metres per cell), got {resolution!r}"
        ) from None
    if isinstance(resolution, bool) or not (math.isfinite(r) and r > 0.0):
        raise InvalidMap(
            f"{path}: resolution: must be a finite number > 0 (metres per cell), got {resolution!r}"
        )
    try:
        vals = [float(v) for v in origin]
    except (TypeError, ValueError):
        raise InvalidMap(
            f"{path}: origin: must be two numbers (x0, y0) in metres, got {origin!r}"
        ) from None
    if len(vals) != 2 or not all(math.isfinite(v) for v in vals):
        raise InvalidMap(
            f"{path}: origin: must be two finite numbers (x0, y0) in metres, got {origin!r}"
        )
    return r, (vals[0], vals[1])


def make_grid(
    path: Any, cost: np.ndarray, resolution: float, origin: Sequence[float], crs: str | None = None
) -> GridMap:
    """Build a GridMap, prefixing GridMap's own validation message with the file name."""
    try:
        return GridMap(cost, resolution, origin, crs=crs)
    except InvalidMap as exc:
        raise InvalidMap(f"{path}: {exc}") from None
