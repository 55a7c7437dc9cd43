"""The :class:`Path` type: a polyline of poses in world metres."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InvalidParameter, format_value
from ..types import PointsLike

if TYPE_CHECKING:
    from .metrics import PathMetrics

__all__ = ["Path"]


def as_points(value: object, what: str = "xy", *, single: bool = True) -> np.ndarray:
    """World points as a float64 ``(N, 2)`` array, or :class:`InvalidParameter` naming ``what``.

    Only numbers pass: strings (which NumPy would parse, ``"1"`` -> 1.0), booleans and
    complex values are refused, and so is any shape but ``(N, 2)`` -- or, with ``single``, one
    ``(x, y)`` point, returned as ``(1, 2)``. Finiteness and ``N >= 1`` are left to the caller.
    """
    try:
        src = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nesting
        raise InvalidParameter(
            f"{what}: must be an (N, 2) array of (x, y) in metres, got {type(value).__name__} "
            f"({exc})"
        ) from None
    if src.dtype.kind not in "iufO":
        raise InvalidParameter(
            f"{what}: must be numbers (x, y) in metres, got {format_value(value)} "
            f"(dtype {src.dtype})"
        )
    if single and src.shape == (2,):
        src = src.reshape(1, 2)
    if src.ndim != 2 or src.shape[1] != 2:
        raise InvalidParameter(f"{what}: must have shape (N, 2) with N >= 1, got {src.shape}")
    try:
        return np.array(src, dtype=np.float64)
    except (TypeError, ValueError):  # an object array holding something else than numbers
        raise InvalidParameter(
            f"{what}: must be numbers (x, y) in metres, got {format_value(value)}"
        ) from None


def _wrap(a: np.ndarray) -> np.ndarray:
    """Normalise angles to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


@dataclass(frozen=True, eq=False)
class Path:
    """A planned path.

    Attributes
    ----------
    xy : ndarray, shape (N, 2)
        Waypoints in world metres, x east, y north.
    yaw : ndarray, shape (N,)
        Heading at each waypoint, radians CCW from +x, in [-pi, pi).
    direction : ndarray of int8, shape (N,)
        +1 driving forward, -1 reversing, at each waypoint.

    Examples
    --------
    >>> from terrapath import Path
    >>> p = Path.from_xy([[0, 0], [3, 4], [3, 5]])
    >>> round(p.length, 6)
    6.0
    """

    xy: np.ndarray
    yaw: np.ndarray
    direction: np.ndarray

    def __post_init__(self) -> None:
        xy = as_points(self.xy, "path.xy", single=False)
        if xy.shape[0] < 1:
            raise InvalidParameter(f"path.xy: must have shape (N, 2) with N >= 1, got {xy.shape}")
        if not np.isfinite(xy).all():
            raise InvalidParameter("path.xy: must be finite")
        try:
            yaw = _wrap(np.array(self.yaw, dtype=np.float64).reshape(-1))
            direction = np.array(self.direction, dtype=np.int8).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise InvalidParameter(f"path: yaw and direction must be numbers ({exc})") from None
        n = xy.shape[0]
        if yaw.shape != (n,) or direction.shape != (n,):
            raise InvalidParameter(
                f"path: yaw and direction must have shape ({n},), got {yaw.shape} and {direction.shape}"
            )
        for a in (xy, yaw, direction):
            a.flags.writeable = False
        object.__setattr__(self, "xy", xy)
        object.__setattr__(self, "yaw", yaw)
        object.__setattr__(self, "direction", direction)

    @classmethod
    def from_xy(
        cls, xy: PointsLike, *, start_yaw: float | None = None, end_yaw: float | None = None
    ) -> Path:
        """A forward path through ``xy`` with each waypoint's yaw along its outgoing segment.

        The last waypoint keeps the incoming segment's heading unless ``end_yaw`` is given; a
        one-point path takes ``start_yaw`` (or 0). ``xy`` is ``(N, 2)`` (or one ``(x, y)``).

        Raises
        ------
        InvalidParameter
            ``xy`` is not an ``(N, 2)`` array of numbers (strings, a wrong shape) or holds a
            non-finite value.
        """
        p = as_points(xy, "xy")
        n = len(p)
        yaw = np.zeros(n)
        if n >= 2:
            d = np.diff(p, axis=0)
            seg = np.arctan2(d[:, 1], d[:, 0])
            # Repeated points carry the previous heading.
            zero = (d**2).sum(axis=1) == 0.0
            for i in np.flatnonzero(zero):
                seg[i] = seg[i - 1] if i > 0 else (start_yaw or 0.0)
            yaw[:-1] = seg
            yaw[-1] = seg[-1]
        elif start_yaw is not None:
            yaw[0] = start_yaw
        if end_yaw is not None:
            yaw[-1] = end_yaw
        return cls(p, yaw, np.ones(n, dtype=np.int8))

    def __len__(self) -> int:
        return int(self.xy.shape[0])

    @property
    def length(self) -> float:
        """Total Euclidean length of the polyline, metres."""
        if len(self) < 2:
            return 0.0
        return float(np.hypot(*np.diff(self.xy, axis=0).T).sum())

    @property
    def start(self) -> tuple[float, float]:
        return (float(self.xy[0, 0]), float(self.xy[0, 1]))

    @property
    def end(self) -> tuple[float, float]:
        return (float(self.xy[-1, 0]), float(self.xy[-1, 1]))

    @property
    def metrics(self) -> PathMetrics:
        """Geometric metrics (length, curvature, heading change): see :mod:`terrapath.path.metrics`."""
        from .metrics import PathMetrics

        return PathMetrics.of(self)
