"""The grid map: terrain cost per metre on a regular grid, and the one place that converts units.

Conventions (see ``docs/conventions.md``):

* World frame: x east, y north, metres.
* ``cost[iy, ix]`` is the traversal cost per metre of cell ``(ix, iy)``, which covers
  ``x in [x0 + ix*r, x0 + (ix+1)*r)`` and ``y in [y0 + iy*r, y0 + (iy+1)*r)`` where
  ``(x0, y0) = origin`` and ``r = resolution``. Row 0 is the south edge.
* A cost is finite and > 0, or ``+inf`` for lethal. NaN and negative values are invalid.
* Optional named layers (``elevation`` in metres, NaN = unknown; ``terrain_class`` as small
  integers; any other name) have the cost's shape and indexing (docs/conventions.md, Elevation, slope and time). Every
  derived map -- :meth:`GridMap.with_cost`, inflation, slicing, the map formats that can hold
  them -- keeps them; a terrain model derives the cost from them.

Every other module asks a :class:`GridMap` to convert between world metres and cells; no other
module multiplies or divides by the resolution or subtracts the origin.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InvalidMap, InvalidParameter, OutOfBounds, format_value
from ..limits import check_cells
from ..types import PointLike, PointsLike

if TYPE_CHECKING:
    from ..motion.vehicle import Vehicle

__all__ = ["LAYER_KINDS", "GridMap"]

#: The layers with a fixed meaning and their element kind: ``"float"`` layers are float64 and
#: may hold NaN (unknown); ``"int"`` layers are int16 and may not. Other names are float layers.
LAYER_KINDS: Mapping[str, str] = MappingProxyType({"elevation": "float", "terrain_class": "int"})


def _real_array(values: Any, what: str) -> np.ndarray:
    """``values`` as an array of real numbers (no copy of an array), before any float copy.

    Complex values (whose imaginary part a float conversion would drop with only a warning),
    strings (which NumPy would parse: ``"1"`` -> 1.0), dates and records are refused.
    """
    try:
        src = np.asarray(values)
    except (TypeError, ValueError) as exc:
        raise InvalidMap(
            f"{what}: must be a 2-D array of numbers, got {type(values).__name__} ({exc})"
        ) from None
    kind = src.dtype.kind
    if kind == "c":
        raise InvalidMap(
            f"{what}: must be real numbers, got a complex array (dtype {src.dtype}); pass "
            f"{what}.real to drop the imaginary part"
        )
    if kind not in "biufO":
        raise InvalidMap(f"{what}: must be an array of numbers, got dtype {src.dtype}")
    return src


def _check_layer(name: Any, values: Any, shape: tuple[int, int]) -> np.ndarray:
    """A validated read-only copy of one layer (the edge cases named: shape, kind, infinities)."""
    if not (isinstance(name, str) and name.isidentifier()):
        raise InvalidMap(f"layers: a layer name must be an identifier string, got {name!r}")
    kind = LAYER_KINDS.get(name, "float")
    src = _real_array(values, f"layers[{name!r}]")
    if src.shape != shape:  # before the float copy: a wrong-sized array is not copied
        raise InvalidMap(f"layers[{name!r}]: must have the cost's shape {shape}, got {src.shape}")
    try:
        arr = np.array(src, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise InvalidMap(f"layers[{name!r}]: must be an array of numbers ({exc})") from None
    if np.isinf(arr).any():
        ix, iy = _first_index(np.isinf(arr))
        raise InvalidMap(
            f"layers[{name!r}][{iy}, {ix}] (cell ix={ix}, iy={iy}): must be finite or NaN (unknown), got {float(arr[iy, ix])!r}"
        )
    if kind == "int":
        bad = np.isnan(arr) | (arr != np.round(arr)) | (arr < -32768) | (arr > 32767)
        if bad.any():
            ix, iy = _first_index(bad)
            raise InvalidMap(
                f"layers[{name!r}][{iy}, {ix}] (cell ix={ix}, iy={iy}): must be an integer class in [-32768, 32767], got {float(arr[iy, ix])!r}"
            )
        arr = arr.astype(np.int16)
    arr.flags.writeable = False
    return arr


def _real_number(value: Any) -> float | None:
    """``value`` as a float if it is one real number (int, float, NumPy number or 0-d array);
    ``None`` for a bool (not a number), a string, a complex number, an array of several."""
    if type(value) is float or type(value) is int:  # the common case, fast
        return float(value)
    if isinstance(value, (bool, np.bool_, str, bytes)) or np.ndim(value) != 0:
        return None
    if isinstance(value, np.ndarray) and value.dtype.kind not in "iuf":
        return None
    if isinstance(value, (complex, np.complexfloating)):
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def _real_pair(value: Any) -> tuple[float, float] | None:
    """Two real numbers (:func:`_real_number`) from a pair, or ``None``."""
    try:
        parts = list(value)
    except TypeError:
        return None
    if len(parts) != 2:
        return None
    x, y = (_real_number(v) for v in parts)
    return None if x is None or y is None else (x, y)


def _first_index(mask: np.ndarray) -> tuple[int, int]:
    """(ix, iy) of the first True cell of a 2-D mask, in row-major order."""
    iy, ix = np.unravel_index(int(np.argmax(mask)), mask.shape)
    return int(ix), int(iy)


class GridMap:
    """A validated terrain-cost grid with its geometry.

    Parameters
    ----------
    cost : array_like, shape (ny, nx)
        Traversal cost per metre of each cell; finite and > 0, or ``+inf`` (lethal).
    resolution : float, default 1.0
        Cell side in metres, > 0.
    origin : (float, float), default (0.0, 0.0)
        World coordinates (metres) of the south-west corner of cell (0, 0).
    crs : str or None
        Coordinate reference system kept from a geodata source (e.g. ``"EPSG:32630"``).
    layers : mapping of str to array_like, optional
        Named layers of the cost's shape (see :data:`LAYER_KINDS`): ``elevation`` in metres
        (NaN = unknown), ``terrain_class`` (integers), or any other float layer.

    Raises
    ------
    InvalidMap
        If the array is not 2-D, is empty, is not real (complex, strings), has more cells than
        :func:`terrapath.limits.max_cells` (``TERRAPATH_MAX_CELLS``), or holds NaN,
        non-positive or ``-inf`` values (the message names the first bad cell as ``(ix, iy)``),
        or if ``resolution`` (a number > 0; ``True`` is not one) or ``origin`` (two numbers) is
        bad.

    Notes
    -----
    A map is immutable: ``cost``, ``lethal`` and every layer are read-only NumPy arrays (a copy
    of the input, taken once), so that planners may cache per-map data safely. Writing to one
    (``grid.cost[3, 4] = 9``) raises NumPy's ``ValueError: assignment destination is
    read-only``; make a changed map with ``grid.with_cost(new_cost)`` (same geometry and
    layers) or ``grid.with_layers(...)``, e.g. ``c = grid.cost.copy(); c[3, 4] = 9;
    grid = grid.with_cost(c)``.

    Examples
    --------
    >>> import numpy as np, terrapath as tp
    >>> grid = tp.GridMap(np.ones((20, 30)), resolution=0.5, origin=(100.0, 200.0))
    >>> grid.shape, grid.size_m
    ((20, 30), (15.0, 10.0))
    >>> grid.world_to_cell(100.7, 200.2)
    (1, 0)
    >>> hill = grid.with_layers(elevation=np.zeros((20, 30)))
    >>> sorted(hill.layers), hill[0:10, 4:].origin, hill[0:10, 4:].layers["elevation"].shape
    (['elevation'], (102.0, 200.0), (10, 26))
    """

    __slots__ = (
        "_cost",
        "_inflated",
        "_inflated_from",  # (source map, radius_m) on an inflated map; unset otherwise, not pickled
        "_layers",
        "_lethal",
        "_min_cost",
        "crs",
        "origin",
        "resolution",
    )

    #: How many inflated copies (one per radius) a map keeps; see :meth:`inflate`.
    _INFLATED_KEPT = 2

    def __init__(
        self,
        cost: Any,
        resolution: float = 1.0,
        origin: Sequence[float] = (0.0, 0.0),
        *,
        crs: str | None = None,
        layers: Mapping[str, Any] | None = None,
    ) -> None:
        src = _real_array(cost, "cost")
        if src.ndim == 2:  # the size limit (terrapath.limits) before the float64 copy
            check_cells(*src.shape, field="cost")
        try:
            arr = np.array(src, dtype=np.float64, copy=True)
        except (TypeError, ValueError) as exc:
            raise InvalidMap(
                f"cost: must be a 2-D array of numbers, got {type(cost).__name__} ({exc})"
            ) from None
        if arr.ndim != 2:
            raise InvalidMap(f"cost: must be 2-D (ny, nx), got shape {arr.shape}")
        if arr.size == 0:
            raise InvalidMap(f"cost: must not be empty, got shape {arr.shape}")
        nan = np.isnan(arr)
        if nan.any():
            ix, iy = _first_index(nan)
            raise InvalidMap(
                f"cost[{iy}, {ix}] (cell ix={ix}, iy={iy}): must be finite > 0 or +inf, got nan"
            )
        bad = ~(arr > 0.0)
        if bad.any():
            ix, iy = _first_index(bad)
            raise InvalidMap(
                f"cost[{iy}, {ix}] (cell ix={ix}, iy={iy}): must be finite > 0 or +inf, got {float(arr[iy, ix])!r}"
            )
        r = _real_number(resolution)
        if r is None:
            raise InvalidMap(
                f"resolution: must be a number > 0 (metres per cell), got {format_value(resolution)}"
            )
        if not (math.isfinite(r) and r > 0.0):
            raise InvalidMap(
                f"resolution: must be a finite number > 0, got {format_value(resolution)}"
            )
        xy = None if isinstance(origin, (str, bytes)) else _real_pair(origin)
        if xy is None:
            raise InvalidMap(
                f"origin: must be two numbers (x0, y0) in metres, got {format_value(origin)}"
            )
        ox, oy = xy
        if not (math.isfinite(ox) and math.isfinite(oy)):
            raise InvalidMap(f"origin: must be finite, got {format_value(origin)}")
        self.resolution = r
        self.origin = (ox, oy)
        self.crs = crs
        self._set_cost(arr)
        self._inflated: dict[float, GridMap] = {}
        if layers is not None and not isinstance(layers, Mapping):
            raise InvalidMap(
                f"layers: must be a mapping name -> array, got {type(layers).__name__}"
            )
        self._layers: Mapping[str, np.ndarray] = MappingProxyType(
            {k: _check_layer(k, v, arr.shape) for k, v in (layers or {}).items()}
        )

    def _set_cost(self, arr: np.ndarray) -> None:
        """Cost, lethal mask and smallest finite cost of a valid cost array (read-only)."""
        arr.flags.writeable = False
        self._cost = arr
        lethal = np.isinf(arr)
        lethal.flags.writeable = False
        self._lethal = lethal
        # costs are > 0 or +inf, so the smallest value is the smallest finite cost (inf if all
        # are lethal): no masked copy of the free cells
        self._min_cost = float(arr.min())

    @classmethod
    def _trusted(
        cls,
        cost: np.ndarray,
        resolution: float,
        origin: tuple[float, float] = (0.0, 0.0),
        *,
        crs: str | None = None,
        layers: Mapping[str, np.ndarray] | None = None,
    ) -> GridMap:
        """A map of arrays the package itself made and owns: no validation, no copy.

        For internal producers only (:func:`terrapath.terrain_grid`, :meth:`with_layers`
        of already-validated layers, :func:`terrapath.drive_time`'s one-row maps). The caller
        guarantees what the public constructor checks: ``cost`` is a 2-D float64 array of values
        > 0 or ``+inf``, ``resolution`` a float > 0, ``origin`` two finite floats, and each layer
        an array of the cost's shape in its :data:`LAYER_KINDS` dtype (float64; int16 for
        ``terrain_class``) that nothing else will write to. The arrays are made read-only here.
        """
        self = cls.__new__(cls)
        self._set_cost(cost)
        self.resolution = resolution
        self.origin = origin
        self.crs = crs
        self._inflated = {}
        for v in (layers or {}).values():
            v.flags.writeable = False
        self._layers = MappingProxyType(dict(layers or {}))
        return self

    # ------------------------------------------------------------------ basic geometry
    @property
    def cost(self) -> np.ndarray:
        """Read-only cost array, shape (ny, nx), cost per metre; ``+inf`` is lethal.

        To change costs, copy it and build a new map: ``grid.with_cost(edited_copy)``.
        """
        return self._cost

    @property
    def lethal(self) -> np.ndarray:
        """Read-only boolean mask of lethal cells, shape (ny, nx)."""
        return self._lethal

    @property
    def layers(self) -> Mapping[str, np.ndarray]:
        """Read-only mapping of the named layers (read-only arrays, shape (ny, nx))."""
        return self._layers

    def layer(self, name: str) -> np.ndarray:
        """One named layer; a missing one is an :class:`~terrapath.errors.InvalidParameter`."""
        try:
            return self._layers[name]
        except KeyError:
            have = ", ".join(sorted(self._layers)) or "none"
            raise InvalidParameter(
                f"layer: this map has no {name!r} layer (it has: {have})"
            ) from None

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``: rows (south to north) and columns (west to east)."""
        return self._cost.shape

    @property
    def nx(self) -> int:
        return self._cost.shape[1]

    @property
    def ny(self) -> int:
        return self._cost.shape[0]

    @property
    def size_m(self) -> tuple[float, float]:
        """``(width, height)`` of the map in metres."""
        return (self.nx * self.resolution, self.ny * self.resolution)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` in metres, as matplotlib's ``imshow(extent=...)`` wants."""
        x0, y0 = self.origin
        w, h = self.size_m
        return (x0, x0 + w, y0, y0 + h)

    @property
    def min_cost(self) -> float:
        """Smallest finite cell cost (``inf`` if every cell is lethal)."""
        return self._min_cost

    @property
    def is_uniform(self) -> bool:
        """True when every non-lethal cell has the same cost (jump point search applies)."""
        free = self._cost[~self._lethal]
        return bool(free.size == 0 or free.max() == free.min())

    def __repr__(self) -> str:
        return (
            f"GridMap(shape={self.shape}, resolution={self.resolution}, origin={self.origin}, "
            f"lethal={int(self._lethal.sum())} cells)"
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GridMap):
            return NotImplemented
        return (
            self.resolution == other.resolution
            and self.origin == other.origin
            and self.shape == other.shape
            and bool(np.array_equal(self._cost, other._cost))
            and self._layers.keys() == other._layers.keys()
            and all(
                np.array_equal(v, other._layers[k], equal_nan=v.dtype.kind == "f")
                for k, v in self._layers.items()
            )
        )

    __hash__ = None  # type: ignore[assignment]

    def with_cost(self, cost: Any) -> GridMap:
        """A new map with the same geometry (resolution, origin, CRS) and layers, another cost."""
        out = GridMap(cost, self.resolution, self.origin, crs=self.crs)
        out._layers = self._layers  # validated and read-only: shared, not copied
        return out

    def with_layers(self, **layers: Any) -> GridMap:
        """A new map with these layers added or replaced (``name=None`` removes one)."""
        # only the new layers are validated; the cost and the other layers are this map's
        # own, already validated and read-only, so they are shared
        merged = {
            k: (_check_layer(k, v, self.shape) if k in layers else v)
            for k, v in {**self._layers, **layers}.items()
            if v is not None
        }
        return GridMap._trusted(
            self._cost, self.resolution, self.origin, crs=self.crs, layers=merged
        )

    def __getitem__(self, key: Any) -> GridMap:
        """``grid[iy0:iy1, ix0:ix1]``: the sub-map of those rows and columns, layers included.

        Indexing is the cost array's (rows first, row 0 south); the origin moves to the
        sub-map's south-west corner. Only contiguous slices (step 1) keep a regular grid, and an
        empty slice is not a map: both are errors rather than silent surprises.
        """
        if not (
            isinstance(key, tuple) and len(key) == 2 and all(isinstance(k, slice) for k in key)
        ):
            raise InvalidParameter(
                f"grid[...]: expected two slices [iy0:iy1, ix0:ix1], got {key!r}"
            )
        (iy0, iy1, sy), (ix0, ix1, sx) = (
            k.indices(n) for k, n in zip(key, self.shape, strict=True)
        )
        if sy != 1 or sx != 1:
            raise InvalidParameter(f"grid[...]: slices must have step 1, got {key!r}")
        if iy1 <= iy0 or ix1 <= ix0:
            raise InvalidParameter(
                f"grid[...]: the slice {key!r} selects no cell of a {self.shape} map"
            )
        x0, y0 = self.grid_to_world((ix0, iy0))
        sub = (slice(iy0, iy1), slice(ix0, ix1))
        return GridMap(
            self._cost[sub],
            self.resolution,
            (float(x0), float(y0)),
            crs=self.crs,
            layers={k: v[sub] for k, v in self._layers.items()},
        )

    # ------------------------------------------------------------------ conversions
    def world_to_grid(self, xy: PointLike | PointsLike) -> np.ndarray:
        """Continuous cell coordinates of world points: ``((x - x0) / r, (y - y0) / r)``.

        Cell ``(ix, iy)`` spans ``[ix, ix+1) x [iy, iy+1)`` in these units; corners of cells are
        integer points. Shape in = shape out, last axis 2.
        """
        p = np.asarray(xy, dtype=np.float64)
        return (p - np.asarray(self.origin)) / self.resolution

    def world_to_lattice(
        self, xy: PointLike | PointsLike, *, reader_snap_cells: float = 0.0
    ) -> np.ndarray:
        """:meth:`world_to_grid`, with coordinates meant to lie on grid lines put exactly on them.

        Far from the world origin (UTM coordinates of millions of metres) the rounding of
        ``x0 + k r`` alone moves a point off grid line ``k`` by up to a few ulps of the map's
        largest world coordinate; a coordinate within 8 such ulps (in cells) of an integer is put
        on it. ``reader_snap_cells`` is the snapping that the reader of the result does itself
        (the segment kernels snap within ``terrapath._core.segment.SNAP_CELLS``): where this
        map's tolerance is not larger, nothing is rounded here.

        >>> g = GridMap(np.ones((40, 40)), resolution=0.1, origin=(4.0e6, 0.0))
        >>> float(g.world_to_grid((4.0e6 + 0.1, 0.0))[0]) == 1.0
        False
        >>> float(g.world_to_lattice((4.0e6 + 0.1, 0.0))[0])
        1.0
        """
        g = self.world_to_grid(xy)
        scale = max(abs(v) for v in self.extent)
        tol = self.metres_to_cells(8.0 * np.finfo(np.float64).eps * scale)
        if tol > reader_snap_cells:
            r = np.round(g)
            g = np.where(np.abs(g - r) <= tol, r, g)
        return g

    def grid_to_world(self, gxy: Any) -> np.ndarray:
        """Inverse of :meth:`world_to_grid`: cell-unit coordinates to world metres."""
        g = np.asarray(gxy, dtype=np.float64)
        return g * self.resolution + np.asarray(self.origin)

    def cells_to_world(self, ix: Any, iy: Any) -> np.ndarray:
        """World coordinates (metres) of cell centres; returns shape ``(..., 2)``."""
        g = np.stack(
            [np.asarray(ix, dtype=np.float64) + 0.5, np.asarray(iy, dtype=np.float64) + 0.5],
            axis=-1,
        )
        return self.grid_to_world(g)

    def world_to_cells(self, xy: PointLike | PointsLike) -> np.ndarray:
        """Integer cell indices ``(..., 2)`` as ``[ix, iy]`` of world points (no bounds check)."""
        return np.floor(self.world_to_grid(xy)).astype(np.int64)

    def world_to_cell(self, x: float, y: float, *, what: str = "point") -> tuple[int, int]:
        """The cell ``(ix, iy)`` that contains world point ``(x, y)``.

        Raises
        ------
        OutOfBounds
            If the point is not finite or lies outside the map; ``what`` names it in the message.
        """
        try:
            fx, fy = float(x), float(y)
        except (TypeError, ValueError):
            raise OutOfBounds(
                f"{what}: must be two numbers (x, y) in metres, got ({x!r}, {y!r})"
            ) from None
        if not (math.isfinite(fx) and math.isfinite(fy)):
            raise OutOfBounds(f"{what}: must be finite, got ({x!r}, {y!r})")
        gx, gy = self.world_to_grid((fx, fy))
        ix, iy = math.floor(gx), math.floor(gy)
        # The north/east edges belong to no cell by the half-open rule; accept a point lying exactly
        # on them (a user's "goal at (100, 100)" on a 100 m map) as the last cell.
        if ix == self.nx and gx == self.nx:
            ix -= 1
        if iy == self.ny and gy == self.ny:
            iy -= 1
        if not (0 <= ix < self.nx and 0 <= iy < self.ny):
            from .endpoints import format_m, format_xy

            xmin, xmax, ymin, ymax = (format_m(v) for v in self.extent)
            raise OutOfBounds(
                f"{what}: {format_xy(fx, fy)} is outside the map x in [{xmin}, {xmax}], y in [{ymin}, {ymax}]"
            )
        return int(ix), int(iy)

    def cell_center(self, ix: int, iy: int) -> tuple[float, float]:
        """World coordinates (metres) of the centre of cell ``(ix, iy)``."""
        x0, y0 = self.origin
        r = self.resolution
        return (x0 + (ix + 0.5) * r, y0 + (iy + 0.5) * r)

    def in_bounds(self, x: Any, y: Any) -> np.ndarray | bool:
        """Whether world points lie on the map (vectorised)."""
        g = self.world_to_grid(
            np.stack([np.asarray(x, dtype=float), np.asarray(y, dtype=float)], axis=-1)
        )
        ok = (g[..., 0] >= 0) & (g[..., 0] <= self.nx) & (g[..., 1] >= 0) & (g[..., 1] <= self.ny)
        return bool(ok) if np.ndim(ok) == 0 else ok

    def metres_to_cells(self, distance_m: Any) -> Any:
        """A distance or cost in metres expressed in cell units (``distance / resolution``): a
        float for a number, an array for an array (e.g. a cost-to-go field)."""
        if np.ndim(distance_m) == 0:
            return float(distance_m) / self.resolution
        return np.asarray(distance_m, dtype=np.float64) / self.resolution

    def cells_to_metres(self, distance_cells: Any) -> Any:
        """A distance or cost in cell units expressed in metres (``distance * resolution``)."""
        return distance_cells * self.resolution

    def cost_at(self, x: float, y: float) -> float:
        """Cost per metre of the cell containing world point ``(x, y)``."""
        ix, iy = self.world_to_cell(x, y)
        return float(self._cost[iy, ix])

    # ------------------------------------------------------------------ derived maps
    def inflate(self, radius_m: float) -> GridMap:
        """Mark lethal every cell whose centre is within ``radius_m`` of a lethal cell.

        For point-robot planners: see :func:`terrapath.maps.costmap.inflate`. A map is
        immutable, so it keeps the inflated map of its last two radii and returns the same
        object when asked again: the planners' per-map buffers (keyed on the map's identity)
        then hit, e.g. when ``plan_scenario`` plans one scenario many times.

        >>> import numpy as np, terrapath as tp
        >>> grid = tp.GridMap(np.ones((5, 5)))
        >>> grid.inflate(1.0) is grid.inflate(1.0)
        True
        """
        from .costmap import inflate

        memo = getattr(self, "_inflated", None)
        if memo is None:  # a map unpickled without its memo
            memo = self._inflated = {}
        key = float(radius_m) if isinstance(radius_m, (int, float)) else None
        if key is not None and key in memo:
            return memo[key]
        out = inflate(self, radius_m)
        if key is not None:
            memo[key] = out
            if len(memo) > self._INFLATED_KEPT:  # drop the oldest; one C-level copy, no loop
                self._inflated = dict(list(memo.items())[-self._INFLATED_KEPT :])
        return out

    def __getstate__(self) -> tuple[None, dict[str, Any]]:
        """Pickle the map without its inflated copies (they are rebuilt on demand)."""
        skip = ("_inflated", "_inflated_from")  # derived copies and their provenance
        state = {k: getattr(self, k) for k in self.__slots__ if k not in skip}
        state["_layers"] = dict(self._layers)  # a mappingproxy does not pickle
        return None, state

    def __setstate__(self, state: tuple[None, dict[str, Any]]) -> None:
        object.__setattr__(self, "_layers", MappingProxyType({}))  # pickled before layers existed
        for k, v in state[1].items():
            object.__setattr__(self, k, MappingProxyType(v) if k == "_layers" else v)

    def inflate_for(self, vehicle: Vehicle) -> GridMap:
        """Inflate by the vehicle's inscribed radius (half its width)."""
        return self.inflate(vehicle.inscribed_radius_m)

    # ------------------------------------------------------------------ GPS coordinates
    def from_lonlat(self, lon: Any, lat: Any) -> Any:
        """World metres ``(x, y)`` in this map's CRS of WGS84 ``(lon, lat)`` degrees.

        Scalars give floats, arrays give arrays (pyproj, imported on first use; see
        :mod:`terrapath.maps.geo`).

        Raises
        ------
        InvalidParameter
            The map has no CRS (``crs is None``), or a coordinate cannot be converted.

        >>> import numpy as np, terrapath as tp
        >>> g = tp.GridMap(np.ones((10, 10)), 100.0, (659000.0, 3619000.0), crs="EPSG:32614")
        >>> x, y = g.from_lonlat(-97.3, 32.7)
        >>> g.world_to_cell(x, y), [round(v, 6) for v in g.to_lonlat(x, y)]
        ((3, 3), [-97.3, 32.7])
        """
        from .geo import from_lonlat

        return from_lonlat(self.crs, lon, lat)

    def to_lonlat(self, x: Any, y: Any) -> Any:
        """WGS84 ``(lon, lat)`` degrees of world metres ``(x, y)`` in this map's CRS.

        The inverse of :meth:`from_lonlat`; an :class:`~terrapath.errors.InvalidParameter` for a
        map without CRS.
        """
        from .geo import to_lonlat

        return to_lonlat(self.crs, x, y)
