"""Map I/O: load and save terrain-cost maps in common robotics and benchmark formats.

Formats (chosen by file extension; each is one module of this package, registered in
:mod:`terrapath.maps.io.registry`):

* Moving AI ``.map`` (:mod:`~terrapath.maps.io.movingai`; Sturtevant, "Benchmarks for Grid-Based
  Pathfinding", IEEE TCIAIG 2012): ``type octile`` / ``height H`` / ``width W`` / ``map`` then H
  rows of W characters. ``.``, ``G`` and ``S`` are passable (cost ``free_cost``); every other
  character (``@ O T W`` ...) is lethal. Windows line endings are tolerated.
* ROS ``map_server`` YAML + PGM/PNG (:mod:`~terrapath.maps.io.ros`; ``image``, ``resolution``,
  ``origin``, ``occupied_thresh``, ``free_thresh``, ``negate``, ``mode``).
* NumPy ``.npy`` (a bare 2-D cost array) and ``.npz`` (``cost`` plus optional ``resolution``,
  ``origin``, ``crs``) (:mod:`~terrapath.maps.io.npy`).
* GeoTIFF ``.tif``/``.tiff`` through rasterio (:mod:`~terrapath.maps.io.geotiff`; optional
  ``terrapath[geo]`` extra).

Row order: image-like files (Moving AI, PGM/PNG, north-up GeoTIFF) store the *north* row first,
while :class:`~terrapath.maps.grid.GridMap` puts row 0 at the *south* edge, so every such loader
flips rows on the way in and every saver flips them back on the way out.

A new format is one module defining a :class:`MapFormat` record plus one
:func:`register_format` line below.

>>> import tempfile
>>> from pathlib import Path
>>> import numpy as np
>>> grid = GridMap(np.array([[1.0, 3.0], [np.inf, 1.0]]), resolution=0.5)
>>> with tempfile.TemporaryDirectory() as tmp:
...     save_map(grid, Path(tmp) / "yard.npz")
...     load_map(Path(tmp) / "yard.npz") == grid
True
>>> sorted(registered_suffixes())
['.map', '.npy', '.npz', '.tif', '.tiff', '.yaml', '.yml']
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import Any, cast

from ...errors import InvalidMap
from ..grid import GridMap
from . import geotiff, movingai, npy, ros
from ._common import fs_path
from .images import read_pgm, write_pgm
from .movingai import MOVINGAI_PASSABLE, MovingAIScenario, movingai_to_cell, read_movingai_scen
from .registry import (
    LoadOptions,
    MapFormat,
    SaveOptions,
    Saver,
    format_for,
    map_formats,
    register_format,
    registered_suffixes,
)

__all__ = [
    "MOVINGAI_PASSABLE",
    "LoadOptions",
    "MapFormat",
    "MovingAIScenario",
    "SaveOptions",
    "format_for",
    "load_map",
    "map_formats",
    "movingai_to_cell",
    "read_movingai_scen",
    "read_pgm",
    "register_format",
    "registered_suffixes",
    "save_map",
    "write_pgm",
]

# The built-in formats; the order is the order of the suffixes in error messages.
register_format(movingai.FORMAT)
register_format(ros.FORMAT)
register_format(npy.FORMAT)
register_format(geotiff.FORMAT)


def _cost_arg(name: str, value: Any, *, allow_inf: bool) -> float:
    from ...config import check_positive
    from ...errors import InvalidParameter

    if (
        allow_inf
        and isinstance(value, (int, float))
        and not isinstance(value, bool)
        and value == math.inf
    ):
        return math.inf
    try:
        return check_positive(name, value)
    except InvalidParameter:
        extra = " or inf (lethal)" if allow_inf else ""
        raise InvalidParameter(
            f"{name}: must be a finite number > 0{extra}, got {value!r}"
        ) from None


def load_map(
    path: str | FsPath,
    *,
    free_cost: float = 1.0,
    occupied_cost: float = math.inf,
    unknown_cost: float = 10.0,
    max_cost: float = 100.0,
    resolution: float | None = None,
    origin: Sequence[float] | None = None,
) -> GridMap:
    """Load a terrain-cost map, choosing the format by the file extension.

    Parameters
    ----------
    path : str or pathlib.Path
        ``.map`` (Moving AI), ``.yaml``/``.yml`` (ROS map_server, with its PGM/PNG image),
        ``.npy`` (2-D cost array), ``.npz`` (``cost`` [, ``resolution``, ``origin``, ``crs``]),
        ``.tif``/``.tiff`` (GeoTIFF, band 1 is the cost per metre; needs ``terrapath[geo]``).
    free_cost : float, default 1.0
        Cost per metre of free cells (Moving AI ``. G S``; ROS pixels below ``free_thresh``).
    occupied_cost : float, default inf
        Cost per metre of occupied cells (other Moving AI characters; ROS pixels above
        ``occupied_thresh``; GeoTIFF nodata and NaN cells).
    unknown_cost : float, default 10.0
        Cost per metre of ROS "unknown" cells: between the thresholds in ``trinary`` mode,
        transparent in ``scale`` mode, above 100 in ``raw`` mode. The default is finite, so
        planners may cross unmapped ground but pay ten times the default free cost; pass
        ``math.inf`` to make unknown space lethal.
    max_cost : float, default 100.0
        ROS ``scale``/``raw`` modes: the cost of a cell at ``occupied_thresh`` (at 100 % in raw
        mode); cells between the thresholds get ``free_cost + (max_cost - free_cost) * t`` with
        ``t = (p - free_thresh) / (occupied_thresh - free_thresh)``.
    resolution : float, optional
        Cell size in metres, overriding the file (default: the file's, or 1.0 for ``.map``/``.npy``).
    origin : (float, float), optional
        World position (metres) of the south-west map corner, overriding the file (default: the
        file's, or (0, 0)).

    Returns
    -------
    GridMap
        Row 0 is the south edge: Moving AI rows, image rows and north-up GeoTIFF rows are flipped
        (use :func:`movingai_to_cell` for Moving AI coordinates).

    Raises
    ------
    InvalidMap
        Missing, empty or malformed file, or unknown extension; the message names the file, the
        line or key, and what was expected. NaN or negative costs are named by cell. Anything
        but a regular file (a FIFO would block the reader), a file name too long for the file
        system, and a header or image size above the cell limit
        (:func:`terrapath.limits.max_cells`, ``TERRAPATH_MAX_CELLS``), refused before anything
        is read into memory.
    InvalidParameter
        A bad keyword (e.g. ``free_cost=0``), or a ``path`` that is not a path (``5``, ``None``).

    Notes
    -----
    ROS map_server semantics (nav2 ``map_io``): the grey shade ``s`` in [0, 1] of a pixel is the
    mean of its colour channels over the maximum value; the occupancy is ``p = 1 - s`` (``p = s``
    when ``negate: 1``). ``p > occupied_thresh`` is occupied, ``p < free_thresh`` free, anything
    else "unknown" (trinary) or scaled (scale). Image row 0 is the north edge; ``origin`` is the
    south-west corner ``[x, y, yaw]`` and a non-zero yaw is rejected.
    """
    p = fs_path(path)  # 5, None -> InvalidParameter
    fc = _cost_arg("free_cost", free_cost, allow_inf=False)
    oc = _cost_arg("occupied_cost", occupied_cost, allow_inf=True)
    uc = _cost_arg("unknown_cost", unknown_cost, allow_inf=True)
    mc = _cost_arg("max_cost", max_cost, allow_inf=False)
    if mc < fc:
        from ...errors import InvalidParameter

        raise InvalidParameter(f"max_cost: must be >= free_cost ({fc:g}), got {max_cost!r}")
    fmt = format_for(p)
    options = LoadOptions(fc, oc, uc, mc, resolution_m=resolution, origin_m=origin)
    return fmt.load(p, options)


def save_map(
    grid: GridMap,
    path: str | FsPath,
    *,
    mode: str = "trinary",
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.196,
    bits: int = 8,
) -> None:
    """Save a map, choosing the format by the file extension.

    Parameters
    ----------
    grid : GridMap
    path : str or pathlib.Path
        ``.npz`` keeps everything (cost, resolution, origin, CRS). ``.npy`` keeps only the cost
        array. ``.map`` (Moving AI) needs a map whose finite costs are all equal (written ``.``,
        lethal ``@``; resolution and origin are not stored). ``.yaml``/``.yml`` writes a ROS
        map_server YAML and a PGM with the same stem beside it (CRS not stored). ``.tif``/``.tiff``
        writes a north-up float64 GeoTIFF with the geotransform and CRS (needs ``terrapath[geo]``).
    mode : {"trinary", "scale"}
        ROS YAML only: the ``mode`` written into the YAML.
    occupied_thresh, free_thresh : float
        ROS YAML only: the thresholds written into the YAML.
    bits : {8, 16}
        ROS YAML only: PGM sample depth (16 bits keep scaled costs to about 1e-5 relative).

    Notes
    -----
    ROS round trip. Pixels: lethal -> 0 (black, occupied); the map's minimum cost -> the top
    sample (white, free); every other finite cost ``c`` -> a grey whose occupancy lies between
    the thresholds, linear in ``t = (c - c_min) / (c_max - c_min)``. Reading the files back with
    ``load_map(path, free_cost=c_min, max_cost=c_max)`` gives: in ``scale`` mode the costs to
    within one grey level, ``(c_max - c_min) / ((occupied_thresh - free_thresh) * (2**bits - 1))``
    (half of one except next to the thresholds); in ``trinary`` mode lethal and free exactly and every other
    finite cost as ``unknown_cost``. A map with one finite cost round-trips exactly in both modes.
    """
    if not isinstance(grid, GridMap):
        raise InvalidMap(f"grid: expected a GridMap, got {type(grid).__name__}")
    p = fs_path(path)
    # format_for(saving=True) only returns formats that can save.
    save = cast(Saver, format_for(p, saving=True).save)
    save(
        grid,
        p,
        SaveOptions(mode=mode, occupied_thresh=occupied_thresh, free_thresh=free_thresh, bits=bits),
    )
