"""Elevation models in: a DEM file into a metric :class:`~terrapath.maps.grid.GridMap`.

:func:`load_dem` reads a GeoTIFF (through rasterio, the optional ``terrapath[geo]`` extra) or a
NumPy array and returns a map whose ``elevation`` layer holds the heights in metres (NaN where the
file has nodata: unknown), with row 0 at the south edge (docs/conventions.md, "The grid") and
``grid.crs`` set. Its cost is only a placeholder -- 1.0 on known cells, ``+inf`` on unknown ones
-- until ``tp.terrain_grid(dem, model, vehicle)`` derives the real cost per metre from the
elevation.

The grid must be metric, because every planner measures cost per metre. A raster in a geographic
CRS (longitude/latitude degrees, such as EPSG:4326) -- or any CRS not in metres -- is reprojected
with ``rasterio.warp`` (bilinear, nodata kept out of the interpolation) to the UTM zone of its
centre, unless ``crs=`` names another metric CRS. A raster already in a projected metric CRS keeps
it unless ``crs=`` is given. Cells are square: non-square or rotated pixels, or a
``resolution_m`` other than the native pixel size, are resampled the same way.

>>> import tempfile
>>> from pathlib import Path
>>> import numpy as np
>>> z = np.add.outer(np.arange(4.0), np.zeros(5))        # rises 1 m per row to the north
>>> with tempfile.TemporaryDirectory() as tmp:
...     np.save(Path(tmp) / "hill.npy", z)
...     dem = load_dem(Path(tmp) / "hill.npy", resolution_m=2.0, origin=(100.0, 50.0))
>>> dem.shape, dem.resolution, dem.origin, float(dem.layer("elevation")[3, 0])
((4, 5), 2.0, (100.0, 50.0), 3.0)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ..config import check_positive
from ..errors import InvalidMap, InvalidParameter
from ..limits import check_cells
from .geo import WGS84, check_metric_crs, utm_crs
from .grid import GridMap
from .io._common import check_regular_file, fs_path

__all__ = ["DEM_SUFFIXES", "DemInfo", "is_geographic_raster", "load_dem", "read_dem"]

#: File suffixes :func:`load_dem` reads.
DEM_SUFFIXES = (".tif", ".tiff", ".npy", ".npz")

_GEOTIFF = (".tif", ".tiff")
_SIDECAR_KEYS = ("resolution_m", "origin_m", "crs")


@dataclass(frozen=True)
class DemInfo:
    """What :func:`read_dem` did to a file on the way in.

    Attributes
    ----------
    path : str
        The file read.
    source_crs : str or None
        The file's own CRS (None when it has none).
    crs : str or None
        The grid's CRS (``grid.crs``).
    reprojected : bool
        The grid's CRS differs from the file's (e.g. longitude/latitude to UTM).
    resampled : bool
        The cells are not the file's pixels (reprojected, or resampled to square cells or to
        ``resolution_m``).
    resolution_m : float
        The grid's cell side in metres.
    """

    path: str
    source_crs: str | None
    crs: str | None
    reprojected: bool
    resampled: bool
    resolution_m: float

    def describe(self) -> str:
        """A short phrase for summaries: ``"elevation model (reprojected to EPSG:32614)"``."""
        if self.reprojected:
            return f"elevation model (reprojected to {self.crs})"
        if self.crs:
            return f"elevation model ({self.crs})"
        return "elevation model (no CRS)"


def load_dem(
    path: str | FsPath,
    resolution_m: float | None = None,
    crs: str | None = None,
    *,
    origin: Sequence[float] | None = None,
) -> GridMap:
    """Load an elevation model as a metric grid with an ``elevation`` layer.

    Parameters
    ----------
    path : str or pathlib.Path
        ``.tif``/``.tiff`` (GeoTIFF, band 1 the height in metres; needs ``terrapath[geo]``),
        ``.npy`` (a 2-D height array; geometry from ``resolution_m``/``origin`` or a sidecar
        ``<file>.npy.yaml`` with ``resolution_m``, ``origin_m`` and ``crs``) or ``.npz``
        (an ``elevation`` array with optional ``resolution``, ``origin``, ``crs``, or a map
        archive written by :func:`~terrapath.maps.io.save_map` with an elevation layer; its other
        layers are kept). Rows of an array file run south to north, as in a :class:`GridMap`.
    resolution_m : float, optional
        Cell side of the grid in metres. Default: the file's pixel size in metres (for a
        reprojected raster, the smaller pixel side measured at its centre). A different value,
        or non-square pixels, resamples the heights (bilinear). For a file with no geometry of
        its own (a bare ``.npy`` or an ungeoreferenced TIFF) it is the cell size, required.
    crs : str, optional
        A projected CRS in metres to reproject to (e.g. ``"EPSG:32614"``). Default: the raster's
        own CRS when it is metric, else the UTM zone of the raster's centre. For a file without a
        CRS (an array, a raster without one) it names the CRS of its coordinates; nothing moves.
    origin : (float, float), optional
        South-west corner in metres, for a file without geometry of its own (or overriding an
        array file's).

    Returns
    -------
    GridMap
        ``elevation`` layer (float64 metres, NaN = unknown), ``grid.crs`` set, row 0 south. The
        cost is 1.0 on known cells and ``+inf`` on unknown ones: a placeholder until
        ``tp.terrain_grid(dem, model, vehicle)`` derives the real cost per metre from slope,
        step, roughness and terrain class.

    Raises
    ------
    InvalidMap
        Missing or unreadable file (or anything but a regular file: a FIFO), an unknown suffix,
        no known elevation at all, bad geometry, or a raster or array larger than the cell
        limit (:func:`terrapath.limits.max_cells`, ``TERRAPATH_MAX_CELLS``), refused before
        it is read.
    InvalidParameter
        A bad ``resolution_m`` (also one whose resampled grid would exceed the cell limit),
        ``crs`` (not projected or not in metres) or ``origin``; a ``path`` that is not a path.

    See Also
    --------
    read_dem : the same, with a :class:`DemInfo` saying what was reprojected.
    """
    return read_dem(path, resolution_m, crs, origin=origin)[0]


def read_dem(
    path: str | FsPath,
    resolution_m: float | None = None,
    crs: str | None = None,
    *,
    origin: Sequence[float] | None = None,
) -> tuple[GridMap, DemInfo]:
    """:func:`load_dem`, also returning a :class:`DemInfo` (source CRS, reprojected or not)."""
    p = fs_path(path)  # 5, None -> InvalidParameter
    res = None if resolution_m is None else check_positive("resolution_m", resolution_m)
    dst_crs = None if crs is None else check_metric_crs(crs, "crs")
    org = None if origin is None else _check_origin(origin)
    check_regular_file(p, "an elevation file")  # missing, a directory, a FIFO -> InvalidMap
    suffix = p.suffix.lower()
    if suffix in _GEOTIFF:
        return _read_geotiff(p, res, dst_crs, org)
    if suffix in (".npy", ".npz"):
        return _read_array(p, res, dst_crs, org)
    raise InvalidMap(
        f"{p}: unknown elevation file extension {p.suffix!r}; expected one of {', '.join(DEM_SUFFIXES)}"
    )


def is_geographic_raster(path: str | FsPath) -> bool:
    """Whether ``path`` is a GeoTIFF whose CRS is geographic (cells in degrees, not metres).

    False for other suffixes, for rasters without a CRS, and when rasterio is missing or the file
    cannot be opened (the loader that follows reports those).
    """
    p = FsPath(path)
    if p.suffix.lower() not in _GEOTIFF or not p.is_file():
        return False
    try:
        import rasterio
    except ImportError:
        return False
    try:
        with rasterio.open(p) as ds:
            return bool(ds.crs is not None and ds.crs.is_geographic)
    except (rasterio.errors.RasterioError, OSError):
        return False


# --------------------------------------------------------------------------- helpers
def _check_origin(origin: Any, what: str = "origin") -> tuple[float, float]:
    try:
        vals = [float(v) for v in origin]
    except (TypeError, ValueError):
        raise InvalidParameter(
            f"{what}: must be two numbers (x0, y0) in metres, got {origin!r}"
        ) from None
    if len(vals) != 2 or not all(math.isfinite(v) for v in vals):
        raise InvalidParameter(
            f"{what}: must be two finite numbers (x0, y0) in metres, got {origin!r}"
        )
    return vals[0], vals[1]


def _grid(
    path: FsPath,
    elevation: np.ndarray,
    resolution: float,
    origin: tuple[float, float],
    crs: str | None,
    extra_layers: Mapping[str, Any] | None = None,
) -> GridMap:
    """The placeholder-cost grid (1.0 known, +inf unknown) around a south-up height array."""
    z = np.asarray(elevation, dtype=np.float64)
    if z.ndim != 2 or z.size == 0:
        raise InvalidMap(f"{path}: elevation: expected a non-empty 2-D array, got shape {z.shape}")
    unknown = np.isnan(z)
    if unknown.all():
        raise InvalidMap(f"{path}: every cell is nodata; expected some known elevation")
    cost = np.where(unknown, np.inf, 1.0)
    try:
        return GridMap(
            cost, resolution, origin, crs=crs, layers={**(extra_layers or {}), "elevation": z}
        )
    except InvalidMap as exc:
        raise InvalidMap(f"{path}: {exc}") from None


def _pyproj_crs(crs: Any) -> Any:
    import pyproj

    return pyproj.CRS.from_user_input(crs.to_wkt() if hasattr(crs, "to_wkt") else crs)


def _is_metric(crs: Any) -> bool:
    c = _pyproj_crs(crs)
    unit = c.axis_info[0].unit_name if c.axis_info else ""
    return bool(c.is_projected and unit in ("metre", "meter"))


def _crs_text(crs: Any) -> str:
    text = crs.to_string()
    return text if text else crs.to_wkt()


# --------------------------------------------------------------------------- GeoTIFF
def _read_geotiff(
    path: FsPath,
    resolution: float | None,
    dst_crs: str | None,
    origin: tuple[float, float] | None,
) -> tuple[GridMap, DemInfo]:
    from .io.geotiff import read_band

    band, tr, src_crs, scale, offset = read_band(path)
    data = np.ma.getdata(band).astype(np.float64) * scale + offset
    data[np.ma.getmaskarray(band) | ~np.isfinite(data)] = np.nan  # nodata -> unknown
    height, width = data.shape

    if tr.is_identity and src_crs is None:  # a plain TIFF image: row 0 is the top
        if resolution is None:
            raise InvalidParameter(
                f"resolution_m: {path} has no georeferencing; pass resolution_m= (and origin=)"
            )
        grid = _grid(path, data[::-1], resolution, origin or (0.0, 0.0), dst_crs)
        return grid, DemInfo(str(path), None, dst_crs, False, False, resolution)
    if origin is not None:
        raise InvalidParameter(
            f"origin: {path} is georeferenced and has its own origin; got origin={origin!r}"
        )

    src_text = None if src_crs is None else _crs_text(src_crs)
    if src_crs is None:  # georeferenced in unknown units: taken as metres; crs= names them
        target, reproject = dst_crs, False
    elif _is_metric(src_crs):
        target = dst_crs if dst_crs is not None else src_text
        reproject = dst_crs is not None and not _same_crs(src_crs, dst_crs)
    else:  # geographic (degrees) or another non-metre unit: to a metric CRS
        if dst_crs is None:
            lon, lat = _centre_lonlat(src_crs, tr, width, height)
            dst_crs = utm_crs(lon, lat)
        target, reproject = dst_crs, True

    axis_aligned = tr.b == 0.0 and tr.d == 0.0
    square = axis_aligned and math.isclose(abs(tr.a), abs(tr.e), rel_tol=1e-9)
    if resolution is None:
        resolution = _native_resolution_m(tr, width, height, src_crs, target if reproject else None)
    same_size = square and math.isclose(abs(tr.a), resolution, rel_tol=1e-9)
    if reproject or not square or not same_size:
        elev, out_res, out_origin = _warp(
            data, tr, src_crs, target, resolution, reproject=reproject
        )
        grid = _grid(path, elev, out_res, out_origin, target)
        return grid, DemInfo(str(path), src_text, target, reproject, True, out_res)

    if tr.a <= 0:
        raise InvalidMap(
            f"{path}: geotransform: pixel width must be > 0 (west to east), got {tr.a!r}"
        )
    if tr.e < 0:  # north-up: row 0 is the north edge; the south-west corner is f + e * ny
        data, org = data[::-1], (tr.c, tr.f + tr.e * height)
    else:
        org = (tr.c, tr.f)
    grid = _grid(path, data, abs(tr.a), (float(org[0]), float(org[1])), target)
    return grid, DemInfo(str(path), src_text, target, False, False, abs(tr.a))


def _apply(tr: Any, col: float, row: float) -> tuple[float, float]:
    """The world point of pixel coordinates ``(col, row)`` under the affine geotransform."""
    return (tr.a * col + tr.b * row + tr.c, tr.d * col + tr.e * row + tr.f)


def _same_crs(src_crs: Any, dst: str) -> bool:
    return bool(_pyproj_crs(src_crs) == _pyproj_crs(dst))


def _centre_lonlat(src_crs: Any, tr: Any, width: int, height: int) -> tuple[float, float]:
    import pyproj

    cx, cy = _apply(tr, width / 2.0, height / 2.0)
    t = pyproj.Transformer.from_crs(_pyproj_crs(src_crs), WGS84, always_xy=True)
    lon, lat = t.transform(cx, cy)
    return float(lon), float(lat)


def _native_resolution_m(
    tr: Any, width: int, height: int, src_crs: Any, target: str | None
) -> float:
    """The file's pixel size in metres: the smaller side, measured at the centre in ``target``."""
    cx, cy = width / 2.0, height / 2.0
    pts = np.array(
        [_apply(tr, cx, cy), _apply(tr, cx + 1.0, cy), _apply(tr, cx, cy + 1.0)], dtype=np.float64
    )
    if target is not None:
        import pyproj

        t = pyproj.Transformer.from_crs(_pyproj_crs(src_crs), target, always_xy=True)
        xs, ys = t.transform(pts[:, 0], pts[:, 1])
        pts = np.stack([np.asarray(xs), np.asarray(ys)], axis=-1)
    sides = np.hypot(*(pts[1:] - pts[0]).T)
    r = float(sides.min())
    if not (math.isfinite(r) and r > 0.0):
        raise InvalidMap(f"geotransform: cannot measure the pixel size in metres, got {r!r}")
    return r


def _warp(
    data: np.ndarray,
    tr: Any,
    src_crs: Any,
    target: str | None,
    resolution: float,
    *,
    reproject: bool,
) -> tuple[np.ndarray, float, tuple[float, float]]:
    """Bilinear resampling to square north-up cells of ``resolution`` metres in ``target``.

    Returns the heights with row 0 south, the cell size and the south-west corner. Cells outside
    the source footprint and cells whose bilinear window holds no known height are NaN.
    """
    from rasterio.crs import CRS
    from rasterio.warp import Resampling, calculate_default_transform
    from rasterio.warp import reproject as rio_reproject

    height, width = data.shape
    if reproject:
        s_crs, d_crs = src_crs, CRS.from_user_input(target)
    else:  # same frame: any metric CRS serves for a purely affine resampling
        s_crs = d_crs = CRS.from_user_input(target) if target else CRS.from_epsg(32631)
        if src_crs is not None:
            s_crs = d_crs = src_crs
    corners = np.array(
        [_apply(tr, 0, 0), _apply(tr, width, 0), _apply(tr, 0, height), _apply(tr, width, height)],
        dtype=np.float64,
    )
    left, bottom = corners.min(axis=0)
    right, top = corners.max(axis=0)
    dst_tr, dst_w, dst_h = calculate_default_transform(
        s_crs,
        d_crs,
        width,
        height,
        left=float(left),
        bottom=float(bottom),
        right=float(right),
        top=float(top),
        resolution=resolution,
    )
    # the grid resolution_m asks for, within the cell limit before it is allocated
    check_cells(int(dst_h), int(dst_w), field="resolution_m", error=InvalidParameter)
    out = np.full((int(dst_h), int(dst_w)), np.nan, dtype=np.float64)
    rio_reproject(
        source=np.ascontiguousarray(data),
        destination=out,
        src_transform=tr,
        src_crs=s_crs,
        src_nodata=np.nan,
        dst_transform=dst_tr,
        dst_crs=d_crs,
        dst_nodata=np.nan,
        resampling=Resampling.bilinear,
    )
    r = float(dst_tr.a)
    south = float(dst_tr.f + dst_tr.e * out.shape[0])
    return out[::-1], r, (float(dst_tr.c), south)


# --------------------------------------------------------------------------- NumPy
def _read_sidecar(path: FsPath) -> dict[str, Any]:
    side = path.with_name(path.name + ".yaml")
    if not side.is_file():
        return {}
    import yaml

    try:
        doc = yaml.safe_load(side.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise InvalidMap(f"{side}: cannot read the sidecar ({exc})") from None
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise InvalidMap(
            f"{side}: expected a mapping with {', '.join(_SIDECAR_KEYS)}, got {type(doc).__name__}"
        )
    extra = sorted(set(doc) - set(_SIDECAR_KEYS))
    if extra:
        raise InvalidMap(f"{side}: unknown key {extra[0]!r}; expected {', '.join(_SIDECAR_KEYS)}")
    return doc


def _read_array(
    path: FsPath,
    resolution: float | None,
    dst_crs: str | None,
    origin: tuple[float, float] | None,
) -> tuple[GridMap, DemInfo]:
    from .io.npy import NumpyArchive, _crs_text, _scalar, read_numpy

    obj = read_numpy(path, "a 2-D height array")  # headers checked: no objects, size limit
    layers: dict[str, Any] = {}
    file_res: Any = None
    file_org: Any = None
    file_crs: Any = None
    if isinstance(obj, NumpyArchive):
        with obj:
            keys = set(obj.files)
            name = "elevation" if "elevation" in keys else "layer_elevation"
            if name not in keys:
                raise InvalidMap(
                    f"{path}: missing array 'elevation'; expected keys elevation[, resolution, "
                    "origin, crs] or a map archive with an elevation layer"
                )
            z = obj[name]
            layers = {
                k[len("layer_") :]: obj[k]
                for k in sorted(keys)
                if k.startswith("layer_") and k != "layer_elevation"
            }
            if "resolution" in keys:
                file_res = _scalar(path, obj["resolution"], "resolution", "number (metres)")
            if "origin" in keys:
                file_org = obj["origin"].tolist()
            if "crs" in keys:
                file_crs = _crs_text(path, obj["crs"])
    else:
        z = obj
        side = _read_sidecar(path)
        file_res, file_org, file_crs = (
            side.get("resolution_m"),
            side.get("origin_m"),
            side.get("crs"),
        )
    if z.dtype.kind not in "biuf":
        raise InvalidMap(f"{path}: elevation: expected a numeric 2-D array, got dtype {z.dtype}")
    where = f"{path}: "
    native = None
    if file_res is not None:
        try:
            native = check_positive("resolution", file_res)
        except InvalidParameter as exc:
            raise InvalidMap(where + str(exc)) from None
    if native is None and resolution is None:
        raise InvalidParameter(
            f"resolution_m: {path} holds no cell size; pass resolution_m= or write "
            f"{path.name}.yaml beside it with resolution_m, origin_m and crs"
        )
    if origin is None and file_org is not None:
        try:
            origin = _check_origin(file_org)
        except InvalidParameter as exc:
            raise InvalidMap(where + str(exc)) from None
    org = origin or (0.0, 0.0)
    if dst_crs is None and file_crs is not None:
        try:
            dst_crs = check_metric_crs(file_crs, "crs")
        except InvalidParameter as exc:
            raise InvalidMap(where + str(exc)) from None
    elev = np.asarray(z, dtype=np.float64)
    if native is None or resolution is None or math.isclose(native, resolution, rel_tol=1e-9):
        r = native if native is not None else resolution
        assert r is not None
        grid = _grid(path, elev, r, org, dst_crs, layers)
        return grid, DemInfo(str(path), dst_crs, dst_crs, False, False, r)
    if layers:
        raise InvalidParameter(
            f"resolution_m: resampling a map archive with layers {sorted(layers)} is not "
            f"supported; got resolution_m={resolution!r} for cells of {native!r} m"
        )
    from affine import Affine

    ny = elev.shape[0]
    tr = Affine(native, 0.0, org[0], 0.0, -native, org[1] + ny * native)  # north-up
    out, r, o = _warp(elev[::-1], tr, None, dst_crs, resolution, reproject=False)
    grid = _grid(path, out, r, o, dst_crs)
    return grid, DemInfo(str(path), dst_crs, dst_crs, False, True, r)
