"""Path metrics: exact cost, line of sight, length, heading change, curvature and clearance.

* :func:`path_cost` is the exact line integral of cell cost along the polyline
  (docs/conventions.md, Cost), computed by the grid walk of :mod:`terrapath._core.segment`
  (Amanatides and Woo 1987, with exact per-piece lengths). Every planner's reported cost is this
  integral.
* Curvature is the discrete Menger curvature of three consecutive vertices,
  ``kappa = 4 A / (|ab| |bc| |ca|)`` (the inverse radius of the circle through them; Menger 1930),
  signed positive for a left (counter-clockwise) turn.
* Clearance uses the Euclidean distance transform of the free mask
  (the exact :func:`scipy.ndimage.distance_transform_edt`) to find, for the cells
  around each sample of the path, their nearest lethal cell, then measures the exact distance from
  the sample to those cells' squares.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy import ndimage

from .._core.segment import SNAP_CELLS, polyline_cost, polyline_first_blocked, segment_blocked
from ..errors import InvalidParameter
from ..maps.grid import GridMap
from ..types import PointLike, PointsLike
from .path import Path, as_points

if TYPE_CHECKING:
    from ..motion.speed import SpeedModel
    from ..motion.vehicle import Vehicle

__all__ = [
    "PathMetrics",
    "clearance",
    "curvature",
    "first_blocked",
    "heading_changes",
    "line_of_sight",
    "path_cost",
]


def _as_xy(path: Path | PointsLike | PointLike, what: str = "path") -> np.ndarray:
    """World points ``(N, 2)`` of a :class:`Path` or an array-like, validated."""
    if isinstance(path, Path):
        return path.xy
    xy = as_points(path, what)  # numbers only, shape (N, 2) or one (x, y)
    if xy.shape[0] < 1:
        raise InvalidParameter(f"{what}: must have shape (N, 2) with N >= 1, got {xy.shape}")
    if not np.isfinite(xy).all():
        raise InvalidParameter(f"{what}: must be finite, got a non-finite coordinate")
    return xy


def _check_grid(grid: object) -> None:
    """:class:`InvalidParameter` unless ``grid`` is a :class:`GridMap` (not a bare array)."""
    if not isinstance(grid, GridMap):
        shape = getattr(grid, "shape", None)
        got = type(grid).__name__ + (f" of shape {tuple(shape)}" if shape is not None else "")
        raise InvalidParameter(
            f"grid: must be a GridMap (the cost array with its geometry: "
            f"tp.GridMap(cost, resolution=..., origin=...)), got {got}"
        )


def _distinct(xy: np.ndarray) -> np.ndarray:
    """``xy`` without consecutive repeated points."""
    if len(xy) < 2:
        return xy
    keep = np.ones(len(xy), dtype=bool)
    keep[1:] = (np.diff(xy, axis=0) != 0.0).any(axis=1)
    return xy[keep]


def _to_cells(grid: GridMap, xy: np.ndarray) -> np.ndarray:
    """World metres to the cell units the segment kernels read (:meth:`GridMap.world_to_lattice`).

    The kernels snap coordinates within ``SNAP_CELLS`` of an integer themselves; far from the
    world origin the map snaps within its larger rounding tolerance first.
    """
    return grid.world_to_lattice(xy, reader_snap_cells=SNAP_CELLS)


def path_cost(grid: GridMap, path: Path | PointsLike) -> float:
    """Exact line integral of cell cost along a path (docs/conventions.md, Cost).

    Parameters
    ----------
    grid : GridMap
    path : Path or array_like, shape (N, 2)
        Waypoints in world metres.

    Returns
    -------
    float
        Sum over the polyline of length (m) x cell cost per metre; on a cell edge the cheaper cell
        counts. ``+inf`` if the path leaves the map, enters a lethal cell, runs along an edge with
        lethal cells on both sides, or passes between two diagonally touching lethal cells. A
        single point costs 0 (``+inf`` if it lies inside an obstacle or off the map).

    Examples
    --------
    >>> import numpy as np
    >>> from terrapath.maps.grid import GridMap
    >>> grid = GridMap(np.array([[1.0, 3.0]]), resolution=0.5)
    >>> path_cost(grid, [[0.0, 0.25], [1.0, 0.25]])
    2.0
    """
    _check_grid(grid)
    g = _to_cells(grid, _as_xy(path))
    c = polyline_cost(grid.cost, np.ascontiguousarray(g[:, 0]), np.ascontiguousarray(g[:, 1]))
    return math.inf if math.isinf(c) else float(grid.cells_to_metres(c))


def line_of_sight(grid: GridMap, a_xy: PointLike, b_xy: PointLike) -> bool:
    """True if the straight segment from ``a_xy`` to ``b_xy`` (world metres) is free.

    Free means on the map and not blocked under the rule of docs/conventions.md, Cost (an endpoint
    exactly on the corner between two diagonally touching lethal cells does not block).
    """
    _check_grid(grid)
    a = _as_xy(a_xy, "a_xy").reshape(-1)
    b = _as_xy(b_xy, "b_xy").reshape(-1)
    if a.shape != (2,) or b.shape != (2,):
        raise InvalidParameter(
            f"a_xy, b_xy: must be single points (x, y), got {a.shape} and {b.shape}"
        )
    ga, gb = _to_cells(grid, a), _to_cells(grid, b)
    return not segment_blocked(grid.cost, float(ga[0]), float(ga[1]), float(gb[0]), float(gb[1]))


def _blocking_cost(grid: GridMap, cost: np.ndarray) -> np.ndarray:
    """``cost`` as the float array the segment kernels read (a boolean mask: True = lethal)."""
    arr = np.asarray(cost)
    if arr.shape != grid.shape:
        raise InvalidParameter(f"cost: must have the map's shape {grid.shape}, got {arr.shape}")
    if arr.dtype == np.bool_:
        return np.where(arr, np.inf, 1.0)
    if arr.dtype != np.float64:
        raise InvalidParameter(
            f"cost: must be float64 costs (inf = lethal) or a boolean lethal mask, got {arr.dtype}"
        )
    return arr


def first_blocked(
    grid: GridMap,
    path: Path | PointsLike,
    s_from: float = 0.0,
    *,
    cost: np.ndarray | None = None,
    arc_length: np.ndarray | None = None,
) -> tuple[float, float | None] | None:
    """The first blocked stretch of a path at or after arc length ``s_from`` (metres).

    "Blocked" is the rule of :func:`path_cost` (docs/conventions.md, Cost), decided by the same
    segment walk: the path enters the inside of a lethal cell, runs along an edge with lethal
    cells on both sides, passes through a corner where two lethal cells touch diagonally (also
    as a vertex that turns across them), or leaves the map. A path along an edge beside a single
    lethal cell is free. So, from ``s_from = 0``, the result is None exactly when
    ``path_cost(grid, path)`` is finite.

    Parameters
    ----------
    grid : GridMap
        The map (its geometry, and its cost unless ``cost`` is given).
    path : Path or array_like, shape (N, 2)
        Waypoints, world metres.
    s_from : float, default 0.0
        Arc length (metres) from which to look; a blocked stretch that starts before it and
        reaches beyond it is reported from ``s_from``.
    cost : ndarray, shape (ny, nx), optional
        Check against these costs instead of ``grid.cost`` (float64, ``inf`` lethal) or this
        boolean lethal mask.
    arc_length : ndarray, shape (N,), optional
        The arc length at each waypoint, metres, if already known (else computed).

    Returns
    -------
    (s_in, s_out) or None
        Arc lengths (metres) where the path enters the blocked stretch and where it is free
        again (``s_out`` None when it stays blocked to its end; ``s_in == s_out`` when the
        stretch is a single point, a pinch corner); None when nothing is blocked from
        ``s_from`` on.

    Examples
    --------
    >>> import numpy as np
    >>> from terrapath.maps.grid import GridMap
    >>> inf = np.inf
    >>> grid = GridMap(np.array([[1.0, 1.0, 1.0], [1.0, inf, 1.0], [1.0, 1.0, 1.0]]))
    >>> first_blocked(grid, [[0.5, 1.5], [2.5, 1.5]])      # through the lethal cell (1, 1)
    (0.5, 1.5)
    >>> first_blocked(grid, [[0.0, 1.0], [3.0, 1.0]]) is None   # along its south edge: free
    True
    >>> path_cost(grid, [[0.0, 1.0], [3.0, 1.0]])
    3.0
    """
    _check_grid(grid)
    xy = _as_xy(path)
    c = grid.cost if cost is None else _blocking_cost(grid, cost)
    if arc_length is None:
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    else:
        s = np.asarray(arc_length, dtype=np.float64)
        if s.shape != (len(xy),):
            raise InvalidParameter(
                f"arc_length: must have shape ({len(xy)},) like the path, got {s.shape}"
            )
    s0 = float(s_from)
    if not math.isfinite(s0):
        raise InvalidParameter(f"s_from: must be a finite arc length in metres, got {s_from!r}")
    # Skip the waypoints behind s_from; keep the last one before the vertex that starts the
    # segment holding s_from, so the vertex rule there knows the incoming direction.
    i0 = int(np.searchsorted(s, s0, side="right")) - 1
    start = 0 if i0 <= 0 else max(int(np.searchsorted(s, s[i0], side="left")) - 1, 0)
    g = _to_cells(grid, xy[start:])
    status, s_in, s_out = polyline_first_blocked(
        c,
        np.ascontiguousarray(g[:, 0]),
        np.ascontiguousarray(g[:, 1]),
        np.ascontiguousarray(s[start:]),
        s0,
    )
    if status == 0:
        return None
    return float(s_in), (float(s_out) if status == 1 else None)


def heading_changes(xy: PointsLike) -> np.ndarray:
    """Signed heading change at each interior vertex, radians in [-pi, pi).

    Parameters
    ----------
    xy : Path or array_like, shape (N, 2)
        Waypoints; consecutive repeated points are dropped first.

    Returns
    -------
    ndarray, shape (M - 2,)
        Change of segment heading from each segment to the next (positive = left turn), where M is
        the number of distinct consecutive points; a reversal (cusp) gives -pi. Empty for M < 3.
    """
    p = _distinct(_as_xy(xy))
    if len(p) < 3:
        return np.zeros(0)
    d = np.diff(p, axis=0)
    yaw = np.arctan2(d[:, 1], d[:, 0])
    return (np.diff(yaw) + np.pi) % (2.0 * np.pi) - np.pi


def curvature(xy: PointsLike) -> np.ndarray:
    """Discrete Menger curvature at each interior vertex, 1/m, signed (left turn positive).

    Parameters
    ----------
    xy : Path or array_like, shape (N, 2)
        Waypoints in metres; consecutive repeated points are dropped first.

    Returns
    -------
    ndarray, shape (M - 2,)
        ``4 A / (|ab| |bc| |ca|)`` for each triple of consecutive distinct points (a, b, c): the
        inverse radius of the circle through them, 0 for collinear points. Empty for M < 3.
    """
    p = _distinct(_as_xy(xy))
    if len(p) < 3:
        return np.zeros(0)
    a, b, c = p[:-2], p[1:-1], p[2:]
    ab, bc = b - a, c - b
    cross = ab[:, 0] * bc[:, 1] - ab[:, 1] * bc[:, 0]  # = 2 x signed triangle area
    denom = np.hypot(*ab.T) * np.hypot(*bc.T) * np.hypot(*(c - a).T)
    out = np.zeros(len(a))
    ok = denom > 0.0  # a = c (a reversal onto itself) has no circle: curvature 0
    out[ok] = 2.0 * cross[ok] / denom[ok]
    return out


def _samples(g: np.ndarray, spacing: float) -> np.ndarray:
    """Points along the polyline ``g`` (cell units) no further apart than ``spacing``."""
    if len(g) < 2:
        return g
    d = np.diff(g, axis=0)
    n = np.maximum(1, np.ceil(np.hypot(d[:, 0], d[:, 1]) / spacing)).astype(np.int64)
    seg = np.repeat(np.arange(len(n)), n)
    step = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + 1  # 1..n_i within segment i
    s = (step / n[seg])[:, None]
    return np.concatenate([g[:1], g[seg] + s * d[seg]])


def clearance(grid: GridMap, path: Path | PointsLike) -> float:
    """Smallest distance (m) from the path to the boundary of a lethal cell.

    The path is sampled at no more than half a cell; for each sample, the nearest lethal cells of
    the 3 x 3 cells around it (from the Euclidean distance transform of the free mask) are
    candidates, and the exact distance from the sample to the nearest candidate square is taken.
    The result is exact for the samples in all but contrived layouts, and within a quarter cell of
    the continuous minimum along the path.

    Returns
    -------
    float
        Metres; ``inf`` if the map has no lethal cell; 0 if a sample lies inside a lethal cell or
        off the map.
    """
    _check_grid(grid)
    xy = _as_xy(path)
    lethal = grid.lethal
    if not lethal.any():
        return math.inf
    ny, nx = grid.shape
    g = _samples(grid.world_to_grid(xy), 0.5)
    if ((g < 0.0) | (g[:, :1] > nx) | (g[:, 1:] > ny)).any():
        return 0.0
    # Indices (row, col) of the nearest lethal cell centre, per cell.
    _, (near_r, near_c) = ndimage.distance_transform_edt(~lethal, return_indices=True)
    ix = np.minimum(np.floor(g[:, 0]).astype(np.int64), nx - 1)
    iy = np.minimum(np.floor(g[:, 1]).astype(np.int64), ny - 1)
    if lethal[iy, ix].any():
        return 0.0
    best = np.full(len(g), np.inf)
    for oy in (-1, 0, 1):
        for ox in (-1, 0, 1):
            cx = np.clip(ix + ox, 0, nx - 1)
            cy = np.clip(iy + oy, 0, ny - 1)
            lr, lc = near_r[cy, cx], near_c[cy, cx]
            # Distance from the sample to the closed square [lc, lc+1] x [lr, lr+1].
            ddx = np.maximum(np.maximum(lc - g[:, 0], g[:, 0] - (lc + 1)), 0.0)
            ddy = np.maximum(np.maximum(lr - g[:, 1], g[:, 1] - (lr + 1)), 0.0)
            best = np.minimum(best, np.hypot(ddx, ddy))
    return float(grid.cells_to_metres(best.min()))


@dataclass(frozen=True, eq=False)
class PathMetrics:
    """Geometric (and, given a map, cost and clearance) metrics of a path.

    Attributes
    ----------
    length_m : float
        Polyline length, metres.
    n_points : int
        Number of waypoints (as given, repeats included).
    heading_changes_rad : ndarray, shape (M - 2,)
        Signed heading change at each interior vertex of the de-duplicated path, radians.
    max_heading_change_rad : float
        Largest absolute heading change, radians (0 for fewer than three distinct points).
    curvature_per_m : ndarray, shape (M - 2,)
        Signed Menger curvature at each interior vertex, 1/m.
    max_curvature_per_m : float
        Largest absolute curvature, 1/m.
    n_cusps : int
        Changes of driving direction (only from a :class:`Path`; 0 for bare points).
    cost : float or None
        :func:`path_cost` on the map, ``None`` without a map.
    min_clearance_m : float or None
        :func:`clearance` on the map, ``None`` without a map.
    drive_time_s : float or None
        :func:`terrapath.drive_time` on the map (seconds, ``inf`` if it cannot be driven),
        ``None`` without a map.
    """

    length_m: float
    n_points: int
    heading_changes_rad: np.ndarray = field(repr=False)
    max_heading_change_rad: float
    curvature_per_m: np.ndarray = field(repr=False)
    max_curvature_per_m: float
    n_cusps: int = 0
    cost: float | None = None
    min_clearance_m: float | None = None
    drive_time_s: float | None = None

    @property
    def max_heading_change_deg(self) -> float:
        """Largest absolute heading change, degrees."""
        return math.degrees(self.max_heading_change_rad)

    @property
    def max_curvature(self) -> float:
        """Alias of :attr:`max_curvature_per_m` (1/m)."""
        return self.max_curvature_per_m

    @classmethod
    def of(
        cls,
        path: Path | PointsLike,
        grid: GridMap | None = None,
        *,
        vehicle: Vehicle | None = None,
        speed: SpeedModel | None = None,
    ) -> PathMetrics:
        """Metrics of ``path`` (a :class:`Path` or an (N, 2) array of metres), optionally on a
        map (``vehicle`` and ``speed`` are :func:`terrapath.drive_time`'s, default the
        reference quad bike and ``SpeedModel()``)."""
        xy = _as_xy(path)
        d = np.diff(xy, axis=0)
        length = float(np.hypot(d[:, 0], d[:, 1]).sum()) if len(xy) > 1 else 0.0
        dh = heading_changes(xy)
        k = curvature(xy)
        for a in (dh, k):
            a.flags.writeable = False
        cusps = 0
        if isinstance(path, Path) and len(path) > 1:
            cusps = int((np.diff(path.direction.astype(np.int64)) != 0).sum())
        return cls(
            length_m=length,
            n_points=len(xy),
            heading_changes_rad=dh,
            max_heading_change_rad=float(np.abs(dh).max()) if dh.size else 0.0,
            curvature_per_m=k,
            max_curvature_per_m=float(np.abs(k).max()) if k.size else 0.0,
            n_cusps=cusps,
            cost=None if grid is None else path_cost(grid, xy),
            min_clearance_m=None if grid is None else clearance(grid, xy),
            drive_time_s=None if grid is None else _drive_time_s(grid, path, vehicle, speed),
        )


def _drive_time_s(
    grid: GridMap, path: Path | PointsLike, vehicle: Vehicle | None, speed: SpeedModel | None
) -> float:
    from .timing import drive_time

    return drive_time(grid, path, vehicle, speed).total_s
