"""Size limits: how many cells an input may imply, checked *before* anything is allocated.

A map file's header, a scenario's ``size_m`` and ``resolution_m`` or a DEM's resampling say how
many cells the map will have long before the cells exist. A 100 km map at 0.5 m, a ``.npy``
header declaring 10^10 cells or a 50000 x 50000 GeoTIFF compressed into a few kilobytes would
otherwise end in a ``MemoryError`` traceback or an out-of-memory kill; every loader, the scenario
builder and :class:`~terrapath.maps.grid.GridMap` call :func:`check_cells` first and fail with
:class:`~terrapath.errors.InvalidMap` (or :class:`~terrapath.errors.InvalidParameter` for a bad
argument) naming the size, the memory it implies and how to raise the limit.

The limit is :data:`DEFAULT_MAX_CELLS` (2.5e8 cells, a 15.8 km square at 1 m) unless the
environment variable ``TERRAPATH_MAX_CELLS`` says otherwise (read at every check, so it can be
set by a running program; ``2.5e8`` and ``250_000_000`` are both accepted). Why 2.5e8: planning
on a map costs about :data:`BYTES_PER_CELL` = 40 bytes per cell -- the cost (8) and lethal mask
(1) of the map and as much again for its inflated copy, plus one grid search's per-cell arrays
(A*: g 8, parent 4, stamp 4, free mask 1, a heuristic field 8; Field D* a little more per
node) -- so the default keeps one plan near 10 GB, within a workstation's memory, while the
search kernels' 32-bit cell indices would allow 2^31.

>>> check_cells(1000, 2000, field="cost")
2000000
>>> check_cells(100_000, 100_000, field="shape", source="huge.npy")
Traceback (most recent call last):
    ...
terrapath.errors.InvalidMap: huge.npy: shape: 100000 x 100000 = 1e+10 cells is more than ...
"""

from __future__ import annotations

import math
import os

from .errors import InvalidMap, InvalidParameter, TerrapathError

__all__ = [
    "BYTES_PER_CELL",
    "DEFAULT_MAX_CELLS",
    "ENV_MAX_CELLS",
    "check_cells",
    "max_cells",
    "too_many_cells",
]

#: The environment variable that sets the cell limit.
ENV_MAX_CELLS = "TERRAPATH_MAX_CELLS"
#: The cell limit when ``TERRAPATH_MAX_CELLS`` is not set.
DEFAULT_MAX_CELLS = 250_000_000
#: About how many bytes planning on a map takes per cell (map, inflated copy, search arrays).
BYTES_PER_CELL = 40


def max_cells() -> int:
    """The largest number of cells a map may have: ``TERRAPATH_MAX_CELLS`` or the default.

    Raises
    ------
    InvalidParameter
        The variable is set to something other than a whole number >= 1.
    """
    text = os.environ.get(ENV_MAX_CELLS, "").strip()
    if not text:
        return DEFAULT_MAX_CELLS
    try:
        value = float(text.replace("_", ""))
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 1 and value == math.floor(value)):
        raise InvalidParameter(
            f"{ENV_MAX_CELLS}: must be a whole number of cells >= 1 (e.g. 1e9), got {text!r}"
        )
    return int(value)


def _gib(n_bytes: float) -> str:
    gib = n_bytes / 2**30
    if gib >= 1024:
        return f"{gib / 1024:.3g} TiB"
    return f"{gib:.3g} GiB" if gib >= 0.1 else f"{n_bytes / 2**20:.3g} MiB"


def too_many_cells(
    cells: int,
    *,
    field: str,
    dims: str | None = None,
    source: str | None = None,
    error: type[TerrapathError] = InvalidMap,
    limit: int | None = None,
) -> TerrapathError:
    """The error of :func:`check_cells` for ``cells`` cells (``dims``: ``"H x W"`` if known)."""
    limit = max_cells() if limit is None else limit
    size = f"{dims} = {cells:.3g} cells" if dims else f"{cells:.3g} cells"
    return error(
        f"{size} is more than the limit of {limit} cells: planning on a map this large needs "
        f"about {_gib(cells * BYTES_PER_CELL)} of memory (about {BYTES_PER_CELL} bytes per "
        f"cell); set the environment variable {ENV_MAX_CELLS} to raise the limit",
        path=(field,) if field else (),
        source=source,
    )


def check_cells(
    rows: int,
    cols: int,
    *,
    field: str,
    source: str | None = None,
    error: type[TerrapathError] = InvalidMap,
) -> int:
    """``rows * cols``, or raise ``error`` when that exceeds :func:`max_cells`.

    Parameters
    ----------
    rows, cols : int
        The size the input implies (a file header's, a scenario's ``size_m / resolution_m``).
    field : str
        What declares the size (``"shape"``, ``"map.size_m"``), named in the message.
    source : str, optional
        The file the size comes from, put first in the message.
    error : type
        :class:`~terrapath.errors.InvalidMap` (a file or map) or
        :class:`~terrapath.errors.InvalidParameter` (an argument such as ``resolution_m``).
    """
    r, c = int(rows), int(cols)
    cells = r * c
    limit = max_cells()
    if cells > limit:
        raise too_many_cells(
            cells, field=field, dims=f"{r} x {c}", source=source, error=error, limit=limit
        )
    return cells
