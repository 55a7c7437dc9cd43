"""GeoTIFF maps through rasterio (the optional ``terrapath[geo]`` extra).

Band 1 is the cost per metre; nodata and NaN cells are lethal (``occupied_cost``). A north-up
raster is flipped so that row 0 is the south edge and the origin is its south-west corner; a
south-up raster is read as it is; a plain TIFF without georeferencing gets unit cells at (0, 0).
Rotated, sheared or non-square pixels are rejected, and so is a raster in a geographic CRS (cells
in degrees cannot hold a cost per metre: an elevation model is read with
:func:`terrapath.maps.dem.load_dem`, which reprojects it). Saving writes a north-up float64
GeoTIFF with the geotransform and the CRS.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import Any, NamedTuple

import numpy as np

from ...errors import InvalidMap
from ...limits import check_cells
from ..grid import GridMap
from ._common import check_file_head, check_geometry, make_grid
from .registry import LoadOptions, MapFormat, SaveOptions

__all__ = ["FORMAT", "Band", "read_band"]


def _rasterio(path: FsPath) -> Any:
    try:
        import rasterio
    except ImportError:
        raise InvalidMap(
            f"{path}: reading/writing GeoTIFF needs rasterio; install it with `pip install terrapath[geo]`"
        ) from None
    return rasterio


class Band(NamedTuple):
    """Band 1 of a raster as rasterio reads it (masked where nodata), with its georeferencing."""

    values: Any  # numpy masked array, file row order (row 0 first as stored)
    transform: Any  # affine.Affine
    crs: Any  # rasterio CRS or None
    scale: float
    offset: float


def read_band(path: FsPath) -> Band:
    """Band 1 of the raster at ``path`` (a cost map or an elevation model): one reader for both,
    with rasterio's "not georeferenced" warning silenced (a plain TIFF is a valid map) and its
    errors turned into :class:`InvalidMap` naming the file. The raster's width and height are
    checked against the cell limit (:mod:`terrapath.limits`) before its pixels are read: a
    50000 x 50000 raster compresses into a few kilobytes."""
    check_file_head(path, "a GeoTIFF")  # missing, empty, a FIFO, a Git LFS pointer
    rasterio = _rasterio(path)
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", rasterio.errors.NotGeoreferencedWarning)
            with rasterio.open(path) as ds:
                check_cells(ds.height, ds.width, field="height x width", source=str(path))
                return Band(
                    ds.read(1, masked=True),
                    ds.transform,
                    ds.crs,
                    float(ds.scales[0]) if ds.scales else 1.0,
                    float(ds.offsets[0]) if ds.offsets else 0.0,
                )
    except rasterio.errors.RasterioError as exc:
        raise InvalidMap(f"{path}: cannot read GeoTIFF ({exc})") from None


def _load_geotiff(
    path: FsPath, resolution: float | None, origin: Sequence[float] | None, occupied_cost: float
) -> GridMap:
    band, tr, crs, _, _ = read_band(path)
    georef = not (tr.is_identity and crs is None)
    if crs is not None and crs.is_geographic:
        raise InvalidMap(
            f"{path}: the raster is in a geographic CRS ({crs.to_string() or 'degrees'}): its cells "
            "are measured in degrees, so its values cannot be a cost per metre; for an elevation "
            "model use tp.load_dem(path) (reprojected to metres) or `terrapath plan --dem`"
        )
    data = np.ma.getdata(band).astype(np.float64)
    nodata = np.ma.getmaskarray(band) | np.isnan(data)
    cost = np.where(nodata, occupied_cost, data)  # nodata (and NaN) cells are lethal
    ny = cost.shape[0]
    if georef:
        a, b, c, d, e, f = tr.a, tr.b, tr.c, tr.d, tr.e, tr.f
        if b != 0 or d != 0:
            raise InvalidMap(
                f"{path}: geotransform: a rotated or sheared raster is not supported, got {tuple(tr)[:6]}"
            )
        if a <= 0:
            raise InvalidMap(
                f"{path}: geotransform: pixel width must be > 0 (west to east), got {a!r}"
            )
        if not math.isclose(abs(e), a, rel_tol=1e-9):
            raise InvalidMap(f"{path}: geotransform: pixels must be square, got {a!r} x {abs(e)!r}")
        if e < 0:  # north-up: row 0 is the north edge; the south-west corner is f + e * ny
            cost, file_org = cost[::-1], (c, f + e * ny)
        else:  # south-up: row 0 is already the south edge
            file_org = (c, f)
        file_res = a
    else:  # a plain TIFF image: row 0 is the top, unit cells at the origin
        cost, file_res, file_org = cost[::-1], 1.0, (0.0, 0.0)
    crs_s = None
    if crs is not None:
        crs_s = crs.to_string() or crs.to_wkt()
    r, o = check_geometry(
        path, file_res if resolution is None else resolution, file_org if origin is None else origin
    )
    return make_grid(path, cost, r, o, crs_s)


def _write_geotiff(grid: GridMap, path: FsPath) -> None:
    rasterio = _rasterio(path)
    from affine import Affine

    x0, y0 = grid.origin
    r = grid.resolution
    transform = Affine(
        r, 0.0, x0, 0.0, -r, y0 + grid.ny * r
    )  # north-up, from the north-west corner
    profile = {
        "driver": "GTiff",
        "height": grid.ny,
        "width": grid.nx,
        "count": 1,
        "dtype": "float64",
        "transform": transform,
    }
    if grid.crs:
        profile["crs"] = grid.crs
    try:
        with rasterio.open(path, "w", **profile) as ds:
            ds.write(np.ascontiguousarray(grid.cost[::-1]), 1)
    except rasterio.errors.RasterioError as exc:
        raise InvalidMap(f"{path}: cannot write GeoTIFF ({exc})") from None


def load(path: FsPath, options: LoadOptions) -> GridMap:
    """Load band 1 of a GeoTIFF; ``options`` geometry overrides the geotransform."""
    return _load_geotiff(path, options.resolution_m, options.origin_m, options.occupied_cost)


def save(grid: GridMap, path: FsPath, options: SaveOptions) -> None:
    """Write a north-up float64 GeoTIFF with the geotransform and CRS."""
    _write_geotiff(grid, path)


FORMAT = MapFormat(
    name="geotiff",
    suffixes=(".tif", ".tiff"),
    load=load,
    save=save,
    doc="GeoTIFF, band 1 the cost per metre (needs the terrapath[geo] extra)",
)
