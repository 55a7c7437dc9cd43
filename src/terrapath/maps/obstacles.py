"""Obstacles: the report's four shapes plus polygons, their conservative rasterisation and the
decaying cost field around them.

Shapes (all in world metres, the report's geometry, appendix C.2.5 of Whittington 2012):

* :class:`PointObstacle` -- a single cell.
* :class:`RectangleObstacle` -- half-height ``size`` (y) and half-width ``size * ratio`` (x).
* :class:`EllipseObstacle` -- semi-axes ``radius * ratio`` (x) and ``radius`` (y); a circle when
  ``ratio == 1``.
* :class:`LineObstacle` -- from ``center - half_length`` to ``center + half_length`` along x
  (``"horizontal"``) or y (``"vertical"``).
* :class:`PolygonObstacle` -- a simple polygon (self-intersecting ones are filled even-odd).

Rasterisation is conservative, with one rule per shape dimension:

* Shapes with area (rectangle, ellipse, polygon): a cell is lethal when the closed shape meets
  the cell's **open** interior. No point of the shape lies inside a free cell; a shape that only
  touches a cell's edge or corner (a circle tangent to a grid line) does not mark it. Under the
  blocking rule of docs/conventions.md (a segment is blocked through a lethal interior, along an
  edge between two lethal cells, or through a corner between diagonal lethal cells) no path can
  enter the interior of the shape.
* Zero-area shapes (point, line): they have no interior, so every point of the shape marks the
  cell that owns it under the grid's half-open convention (``GridMap.world_to_cells``). A line
  lying exactly on a grid line therefore marks one row (or column) of cells, the one north (east)
  of it, and no path can cross it.

Ties closer than ``1e-9`` cell are resolved as "touching, not entering", so that decimal inputs
such as ``x = 2.2`` on a 0.1 m grid do not grow a shape by a cell through rounding.

The cost field (the report's ``obstacle_field``, C.2.6): extra cost ``max_cost`` at the obstacle
edge, falling to 0 at ``reach = extent * size`` where ``size`` is, per shape (the report's rule)

=========== ==================================== ===================
shape       size (metres)                        default ``extent``
=========== ==================================== ===================
rectangle   ``size * ratio`` (the x half-width)  0.4
ellipse     ``radius * ratio`` (the x semi-axis) 0.2
line        ``half_length``                      0.1
point       the map width                        0.02
polygon     half the x-extent of its bounding    0.4 (the rectangle
            box                                  rule, not in the report)
=========== ==================================== ===================

The distance from a free cell to the obstacle is the *gap*: the Euclidean distance from the
cell's centre to the nearest lethal cell's centre of that obstacle, minus one cell (computed with
``scipy.ndimage.distance_transform_edt``). A cell sharing an edge with the obstacle has gap 0 and
gets ``max_cost``; along the grid axes the gap is the free space between the two cells. With
1 m cells and ``reach = k`` cells this reproduces the report's discrete field
``25, 25 - 25/k, ..., 25/k, 0`` exactly (the report rounded ``k`` up to whole cells; terrapath
keeps the reach in metres). Profiles:

* ``linear``: ``max_cost * (1 - gap / reach)`` for ``gap < reach``, else 0 (the report).
* ``exponential``: ``max_cost * exp(-decay_per_m * gap)`` for ``gap < reach``, else 0, like
  nav2's inflation layer (``cost_scaling_factor``).

Each obstacle's field is computed from that obstacle alone and the fields of overlapping
obstacles are **added** (the report adds them); lethal cells stay ``+inf``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from dataclasses import field as dc_field
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np
from scipy import ndimage

from ..config import as_path, check_finite, check_positive, check_range, option, validate_options
from ..errors import InvalidParameter
from .grid import GridMap

__all__ = [
    "REPORT_FIELD_EXTENTS",
    "EllipseObstacle",
    "FieldOptions",
    "LineObstacle",
    "Obstacle",
    "PointObstacle",
    "PolygonObstacle",
    "RectangleObstacle",
    "apply_obstacles",
    "obstacle_field",
    "obstacle_layers",
    "rasterize_all",
]

#: Tolerance, in cells, under which a shape is taken to touch a cell boundary rather than enter it.
_EPS = 1e-9

#: The report's field reach as a fraction of each shape's size (appendix C.2.5): a data table.
REPORT_FIELD_EXTENTS: Mapping[str, float] = MappingProxyType(
    {"rectangle": 0.4, "ellipse": 0.2, "line": 0.1, "point": 0.02, "polygon": 0.4}
)

_SHAPE_ALIASES = {"circle": "ellipse"}


def _check_point(name: str, value: Any) -> tuple[float, float]:
    try:
        x, y = value
    except (TypeError, ValueError):
        raise InvalidParameter(
            path=as_path(name), value=value, expected="a pair (x, y) in metres"
        ) from None
    return (check_finite(f"{name}[0]", x), check_finite(f"{name}[1]", y))


def _index_range(lo: float, hi: float) -> np.ndarray:
    return np.arange(math.floor(lo), math.floor(hi) + 1, dtype=np.int64)


@dataclass(frozen=True)
class Obstacle(ABC):
    """Base class of every obstacle shape (world metres).

    Subclasses define the shape's bounds, its reference size for the cost field and which cells
    it covers; :meth:`rasterize` and the field functions work for every shape.
    """

    #: Shape name, as written in scenario files.
    shape: ClassVar[str] = ""

    @abstractmethod
    def bounds_m(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` of the closed shape, metres."""

    @abstractmethod
    def reference_size_m(self, map_size_m: tuple[float, float]) -> float:
        """The size, metres, that the field ``extent`` fraction multiplies (module table)."""

    @abstractmethod
    def outline_m(self, n: int = 64) -> np.ndarray:
        """Vertices of the outline for plotting, shape (k, 2), metres (``n`` for ellipses)."""

    @abstractmethod
    def _cover(self, grid: GridMap, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
        """Lethal flags, shape ``(len(iy), len(ix))``, of the cells ``ix`` x ``iy``.

        ``ix`` and ``iy`` are ascending integer cell indices, possibly off the map.
        """

    # ------------------------------------------------------------------ shared behaviour
    def field_reach_m(
        self, map_size_m: tuple[float, float], extent: float | Mapping[str, float] | None = None
    ) -> float:
        """Distance, metres, at which the cost field has fallen to 0.

        Parameters
        ----------
        map_size_m : (float, float)
            ``(width, height)`` of the map, metres (points use the width).
        extent : float, mapping or None
            Fraction of :meth:`reference_size_m`; a mapping gives it per shape name; ``None`` (or
            a shape missing from the mapping) uses :data:`REPORT_FIELD_EXTENTS`.
        """
        if extent is None:
            frac = REPORT_FIELD_EXTENTS[self.shape]
        elif isinstance(extent, Mapping):
            frac = extent.get(self.shape, REPORT_FIELD_EXTENTS[self.shape])
        else:
            frac = float(extent)
        return frac * self.reference_size_m(map_size_m)

    def cell_window(self, grid: GridMap, pad: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Candidate cell indices ``(ix, iy)`` holding the shape, widened by ``pad`` cells.

        The indices may lie off the map (the field of an obstacle near the edge needs them).
        """
        xmin, xmax, ymin, ymax = self.bounds_m()
        (gx0, gy0), (gx1, gy1) = grid.world_to_grid([(xmin, ymin), (xmax, ymax)])
        return _index_range(gx0 - 1 - pad, gx1 + 1 + pad), _index_range(
            gy0 - 1 - pad, gy1 + 1 + pad
        )

    def rasterize(self, grid: GridMap) -> np.ndarray:
        """Boolean mask, shape ``(ny, nx)``, of the cells the shape makes lethal on ``grid``."""
        mask = np.zeros(grid.shape, dtype=bool)
        ix, iy = self.cell_window(grid)
        ix = ix[(ix >= 0) & (ix < grid.nx)]
        iy = iy[(iy >= 0) & (iy < grid.ny)]
        if ix.size and iy.size:
            mask[iy[0] : iy[-1] + 1, ix[0] : ix[-1] + 1] = self._cover(grid, ix, iy)
        return mask


# ---------------------------------------------------------------------- the shapes
@dataclass(frozen=True)
class PointObstacle(Obstacle):
    """A point obstacle: the one cell that contains ``center`` (metres)."""

    center: tuple[float, float]
    shape: ClassVar[str] = "point"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _check_point("point.center", self.center))

    def bounds_m(self) -> tuple[float, float, float, float]:
        x, y = self.center
        return (x, x, y, y)

    def reference_size_m(self, map_size_m: tuple[float, float]) -> float:
        return float(map_size_m[0])

    def outline_m(self, n: int = 64) -> np.ndarray:
        return np.array([self.center], dtype=np.float64)

    def _cover(self, grid: GridMap, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
        cx, cy = grid.world_to_cells(self.center)
        return (iy == cy)[:, None] & (ix == cx)[None, :]


@dataclass(frozen=True)
class RectangleObstacle(Obstacle):
    """An axis-aligned rectangle: half-height ``size`` (y), half-width ``size * ratio`` (x), metres."""

    center: tuple[float, float]
    size: float
    ratio: float = 1.0
    shape: ClassVar[str] = "rectangle"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _check_point("rectangle.center", self.center))
        object.__setattr__(self, "size", check_positive("rectangle.size", self.size))
        object.__setattr__(self, "ratio", check_positive("rectangle.ratio", self.ratio))

    @property
    def half_extents_m(self) -> tuple[float, float]:
        """``(half-width along x, half-height along y)``, metres."""
        return (self.size * self.ratio, self.size)

    def bounds_m(self) -> tuple[float, float, float, float]:
        (x, y), (hx, hy) = self.center, self.half_extents_m
        return (x - hx, x + hx, y - hy, y + hy)

    def reference_size_m(self, map_size_m: tuple[float, float]) -> float:
        return self.size * self.ratio

    def outline_m(self, n: int = 64) -> np.ndarray:
        x0, x1, y0, y1 = self.bounds_m()
        return np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], dtype=np.float64)

    def _cover(self, grid: GridMap, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
        x0, x1, y0, y1 = self.bounds_m()
        (gx0, gy0), (gx1, gy1) = grid.world_to_grid([(x0, y0), (x1, y1)])
        # The closed interval [g0, g1] meets the open cell (i, i + 1) iff g0 < i + 1 and g1 > i.
        hit_x = (gx0 < ix + 1 - _EPS) & (gx1 > ix + _EPS)
        hit_y = (gy0 < iy + 1 - _EPS) & (gy1 > iy + _EPS)
        return hit_y[:, None] & hit_x[None, :]


@dataclass(frozen=True)
class EllipseObstacle(Obstacle):
    """An axis-aligned ellipse: semi-axes ``radius * ratio`` (x) and ``radius`` (y), metres.

    ``ratio == 1`` is a circle of radius ``radius``.
    """

    center: tuple[float, float]
    radius: float
    ratio: float = 1.0
    shape: ClassVar[str] = "ellipse"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _check_point("ellipse.center", self.center))
        object.__setattr__(self, "radius", check_positive("ellipse.radius", self.radius))
        object.__setattr__(self, "ratio", check_positive("ellipse.ratio", self.ratio))

    @property
    def semi_axes_m(self) -> tuple[float, float]:
        """``(semi-axis along x, semi-axis along y)``, metres."""
        return (self.radius * self.ratio, self.radius)

    def bounds_m(self) -> tuple[float, float, float, float]:
        (x, y), (a, b) = self.center, self.semi_axes_m
        return (x - a, x + a, y - b, y + b)

    def reference_size_m(self, map_size_m: tuple[float, float]) -> float:
        return self.radius * self.ratio

    def outline_m(self, n: int = 64) -> np.ndarray:
        t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
        (x, y), (a, b) = self.center, self.semi_axes_m
        return np.stack([x + a * np.cos(t), y + b * np.sin(t)], axis=-1)

    def _cover(self, grid: GridMap, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
        cx, cy = grid.world_to_grid(self.center)
        a = grid.metres_to_cells(self.semi_axes_m[0])
        b = grid.metres_to_cells(self.semi_axes_m[1])
        # The point of the closed cell nearest the centre in the ellipse's own (axis-scaled)
        # metric is the per-axis clamp of the centre; the ellipse meets the open cell iff that
        # point lies strictly inside it (a tangent point on the cell's boundary does not count).
        qx = (np.clip(cx, ix, ix + 1) - cx) / a
        qy = (np.clip(cy, iy, iy + 1) - cy) / b
        return (qy * qy)[:, None] + (qx * qx)[None, :] < 1.0 - _EPS


@dataclass(frozen=True)
class LineObstacle(Obstacle):
    """A horizontal or vertical line segment from ``center -/+ half_length``, metres (zero width)."""

    center: tuple[float, float]
    half_length: float
    orientation: str = "horizontal"
    shape: ClassVar[str] = "line"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _check_point("line.center", self.center))
        object.__setattr__(
            self, "half_length", check_positive("line.half_length", self.half_length)
        )
        if self.orientation not in ("horizontal", "vertical"):
            raise InvalidParameter(
                path=("line", "orientation"),
                value=self.orientation,
                expected="'horizontal' or 'vertical'",
            )

    @property
    def endpoints_m(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The two ends, metres, west-to-east or south-to-north."""
        x, y = self.center
        h = self.half_length
        if self.orientation == "horizontal":
            return ((x - h, y), (x + h, y))
        return ((x, y - h), (x, y + h))

    def bounds_m(self) -> tuple[float, float, float, float]:
        (x0, y0), (x1, y1) = self.endpoints_m
        return (x0, x1, y0, y1)

    def reference_size_m(self, map_size_m: tuple[float, float]) -> float:
        return self.half_length

    def outline_m(self, n: int = 64) -> np.ndarray:
        return np.array(self.endpoints_m, dtype=np.float64)

    def _cover(self, grid: GridMap, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
        # Zero width: every point of the segment marks the cell that owns it (half-open rule).
        (cx0, cy0), (cx1, cy1) = grid.world_to_cells(self.endpoints_m)
        hit_x = (ix >= cx0) & (ix <= cx1)
        hit_y = (iy >= cy0) & (iy <= cy1)
        return hit_y[:, None] & hit_x[None, :]


@dataclass(frozen=True)
class PolygonObstacle(Obstacle):
    """A closed polygon given by its vertices ``points`` ((x, y) metres, either winding).

    It must have at least 3 vertices and a non-zero area; self-intersecting outlines are filled
    with the even-odd rule.
    """

    points: tuple[tuple[float, float], ...]
    shape: ClassVar[str] = "polygon"
    _xy: np.ndarray = dc_field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        try:
            pts = tuple(_check_point(f"polygon.points[{i}]", p) for i, p in enumerate(self.points))
        except TypeError:
            raise InvalidParameter(
                path=("polygon", "points"), value=self.points, expected="a list of (x, y) pairs"
            ) from None
        if len(pts) < 3:
            raise InvalidParameter(
                f"must have at least 3 vertices, got {len(pts)}", path=("polygon", "points")
            )
        xy = np.array(pts, dtype=np.float64)
        x, y = xy[:, 0], xy[:, 1]
        area = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
        if not area > 0.0:
            raise InvalidParameter(
                f"must enclose a non-zero area, got {pts!r}", path=("polygon", "points"), value=pts
            )
        xy.flags.writeable = False
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "_xy", xy)

    def bounds_m(self) -> tuple[float, float, float, float]:
        x, y = self._xy[:, 0], self._xy[:, 1]
        return (float(x.min()), float(x.max()), float(y.min()), float(y.max()))

    def reference_size_m(self, map_size_m: tuple[float, float]) -> float:
        xmin, xmax, _, _ = self.bounds_m()
        return 0.5 * (xmax - xmin)

    def outline_m(self, n: int = 64) -> np.ndarray:
        return self._xy.copy()

    def _cover(self, grid: GridMap, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
        g = grid.world_to_grid(self._xy)
        p0, p1 = g, np.roll(g, -1, axis=0)
        # A simple polygon meets an open cell iff one of its edges passes through the cell's
        # interior, or else the cell lies wholly inside it (then its centre does).
        cx = (ix + 0.5)[None, :]
        cy = (iy + 0.5)[:, None]
        inside = np.zeros((iy.size, ix.size), dtype=bool)
        crossed = np.zeros((iy.size, ix.size), dtype=bool)
        lo_x, hi_x = ix + _EPS, ix + 1 - _EPS
        lo_y, hi_y = iy + _EPS, iy + 1 - _EPS
        for (x0, y0), (x1, y1) in zip(p0, p1, strict=True):
            # Even-odd crossing number of the cell centres against this edge.
            if y0 != y1:
                straddles = (y0 > cy) != (y1 > cy)
                x_at = x0 + (cy - y0) * (x1 - x0) / (y1 - y0)
                inside ^= straddles & (cx < x_at)
            # Liang-Barsky: parameters t in [0, 1] where the edge is strictly inside the cell.
            tx0, tx1 = _slab(x0, x1, lo_x, hi_x)
            ty0, ty1 = _slab(y0, y1, lo_y, hi_y)
            t_lo = np.maximum(ty0[:, None], tx0[None, :])
            t_hi = np.minimum(ty1[:, None], tx1[None, :])
            crossed |= (t_lo < t_hi) & (t_lo < 1.0) & (t_hi > 0.0)
        return inside | crossed


def _slab(a: float, b: float, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Open parameter interval where ``a + t (b - a)`` lies strictly inside ``(lo, hi)``."""
    d = b - a
    if d == 0.0:
        ok = (lo < a) & (a < hi)
        return np.where(ok, -np.inf, np.inf), np.where(ok, np.inf, -np.inf)
    t0, t1 = (lo - a) / d, (hi - a) / d
    return np.minimum(t0, t1), np.maximum(t0, t1)


# ---------------------------------------------------------------------- the cost field
@dataclass(frozen=True)
class FieldOptions:
    """The decaying cost field added around every obstacle.

    Parameters
    ----------
    max_cost : float, default 25.0
        Extra cost per metre at the obstacle edge (the report's 25); 0 disables the field.
    extent : float, mapping or None, default None
        Reach as a fraction of each obstacle's size (module table). A number applies to every
        shape; a mapping ``{shape: fraction}`` (``circle`` means ``ellipse``) overrides some
        shapes; ``None`` uses the report's fractions (:data:`REPORT_FIELD_EXTENTS`). Note that a
        point's size is the map width, so one number for every shape gives points a wide field.
    profile : {"linear", "exponential"}, default "linear"
        Fall-off from ``max_cost`` at the edge to 0 at the reach.
    decay_per_m : float, default 3.0
        Exponential decay rate, 1/m (nav2's ``cost_scaling_factor``); used by ``"exponential"``.
    """

    max_cost: float = option(25.0, ge=0.0)
    extent: float | Mapping[str, float] | None = option(None, kind=object, label="float or mapping")
    profile: str = option("linear", choices=("linear", "exponential"))
    decay_per_m: float = option(3.0, gt=0)

    def __post_init__(self) -> None:
        validate_options(self, root="field")
        if isinstance(self.extent, Mapping):
            table = {}
            for key, frac in self.extent.items():
                shape = _SHAPE_ALIASES.get(key, key)
                if shape not in REPORT_FIELD_EXTENTS:
                    raise InvalidParameter(
                        f"field.extent: unknown shape {key!r}; expected one of "
                        f"circle, {', '.join(REPORT_FIELD_EXTENTS)}"
                    )
                table[shape] = check_range(f"field.extent.{key}", frac, 0.0)
            object.__setattr__(self, "extent", MappingProxyType(table))
        elif self.extent is not None:
            object.__setattr__(self, "extent", check_range("field.extent", self.extent, 0.0))


def _check_obstacles(obstacles: Iterable[Any]) -> list[Obstacle]:
    out = list(obstacles)
    for i, ob in enumerate(out):
        if not isinstance(ob, Obstacle):
            raise InvalidParameter(f"obstacles[{i}]: must be an Obstacle, got {type(ob).__name__}")
    return out


def _field_window(
    grid: GridMap, obstacle: Obstacle, field: FieldOptions
) -> tuple[tuple[slice, slice], np.ndarray] | None:
    """One obstacle's field on the on-map part of its window: ``((rows, cols), extra)``."""
    reach_m = obstacle.field_reach_m(grid.size_m, field.extent)
    if field.max_cost == 0.0 or reach_m <= 0.0:
        return None
    reach = grid.metres_to_cells(reach_m)
    # The window may extend past the map edge, so that an obstacle partly (or wholly) off the
    # map still casts its field correctly onto the map.
    ix, iy = obstacle.cell_window(grid, pad=math.ceil(reach) + 1)
    on_x = (ix >= 0) & (ix < grid.nx)
    on_y = (iy >= 0) & (iy < grid.ny)
    if not (on_x.any() and on_y.any()):
        return None
    mask = obstacle._cover(grid, ix, iy)
    if not mask.any():
        return None
    # Gap between each cell and the nearest obstacle cell, in cells (0 for an edge neighbour).
    gap = ndimage.distance_transform_edt(~mask)[np.ix_(on_y, on_x)] - 1.0
    if field.profile == "linear":
        extra = field.max_cost * (1.0 - gap / reach)
    else:
        extra = field.max_cost * np.exp(-field.decay_per_m * grid.cells_to_metres(gap))
    extra = np.where(gap < reach, np.minimum(extra, field.max_cost), 0.0)
    rows = slice(int(iy[on_y][0]), int(iy[on_y][-1]) + 1)
    cols = slice(int(ix[on_x][0]), int(ix[on_x][-1]) + 1)
    return (rows, cols), extra


def obstacle_field(
    grid: GridMap, obstacle: Obstacle, field: FieldOptions = FieldOptions()
) -> np.ndarray:
    """Extra cost per metre, shape ``(ny, nx)``, that one obstacle adds around itself.

    The obstacle's own cells hold ``max_cost`` (they are lethal anyway).
    """
    out = np.zeros(grid.shape, dtype=np.float64)
    win = _field_window(grid, obstacle, field)
    if win is not None:
        out[win[0]] = win[1]
    return out


def rasterize_all(grid: GridMap, obstacles: Iterable[Obstacle]) -> np.ndarray:
    """Union of the obstacles' lethal masks, shape ``(ny, nx)``."""
    mask = np.zeros(grid.shape, dtype=bool)
    for ob in _check_obstacles(obstacles):
        ix, iy = ob.cell_window(grid)
        ix = ix[(ix >= 0) & (ix < grid.nx)]
        iy = iy[(iy >= 0) & (iy < grid.ny)]
        if ix.size and iy.size:
            mask[iy[0] : iy[-1] + 1, ix[0] : ix[-1] + 1] |= ob._cover(grid, ix, iy)
    return mask


def obstacle_layers(
    grid: GridMap, obstacles: Iterable[Obstacle], field: FieldOptions = FieldOptions()
) -> tuple[np.ndarray, np.ndarray]:
    """The obstacles' layers on ``grid``, for planning and plotting.

    Returns
    -------
    lethal : ndarray of bool, shape (ny, nx)
        Cells that some obstacle makes lethal.
    extra_cost : ndarray of float, shape (ny, nx)
        Sum of the obstacles' fields, cost per metre; 0 on lethal cells.
    """
    obs = _check_obstacles(obstacles)
    if not isinstance(field, FieldOptions):
        raise InvalidParameter(f"field: must be a FieldOptions, got {type(field).__name__}")
    lethal = rasterize_all(grid, obs)
    extra = np.zeros(grid.shape, dtype=np.float64)
    for ob in obs:
        win = _field_window(grid, ob, field)
        if win is not None:
            extra[win[0]] += win[1]
    extra[lethal] = 0.0
    return lethal, extra


def apply_obstacles(
    grid: GridMap, obstacles: Sequence[Obstacle], field: FieldOptions = FieldOptions()
) -> GridMap:
    """A new map: ``grid``'s cost plus the obstacles' fields, with their cells lethal (``+inf``)."""
    lethal, extra = obstacle_layers(grid, obstacles, field)
    cost = grid.cost + extra
    cost[lethal] = np.inf
    return grid.with_cost(cost)
