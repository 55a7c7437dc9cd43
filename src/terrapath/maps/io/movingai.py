"""Moving AI ``.map`` grids and ``.scen`` query files.

The format (Sturtevant, "Benchmarks for Grid-Based Pathfinding", IEEE TCIAIG 2012):
``type octile`` / ``height H`` / ``width W`` / ``map`` then H rows of W characters. ``.``, ``G``
and ``S`` are passable (cost ``free_cost``); every other character (``@ O T W`` ...) is lethal.
Windows line endings are tolerated. The file's first row is the north edge, so rows are flipped
on the way in and out (:func:`movingai_to_cell` converts ``.scen`` coordinates).

>>> import tempfile
>>> from pathlib import Path
>>> from terrapath.maps.io import load_map
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = Path(tmp) / "yard.map"
...     _ = path.write_text("\\n".join(["type octile", "height 2", "width 3", "map", ".@.", "..."]))
...     grid = load_map(path)
>>> grid.cost
array([[ 1.,  1.,  1.],
       [ 1., inf,  1.]])
>>> movingai_to_cell(1, 0, height=2)  # the '@' of the first (north) row
(1, 1)
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import NamedTuple

import numpy as np

from ...errors import InvalidMap
from ...limits import check_cells
from ..grid import GridMap
from ._common import check_geometry, fs_path, make_grid, read_bytes
from .registry import LoadOptions, MapFormat, SaveOptions

__all__ = [
    "FORMAT",
    "MOVINGAI_PASSABLE",
    "MovingAIScenario",
    "movingai_to_cell",
    "read_movingai_scen",
]

#: Moving AI terrain characters that are passable; every other character is lethal.
MOVINGAI_PASSABLE = frozenset(".GS")


def movingai_to_cell(x: int, y_row: int, height: int) -> tuple[int, int]:
    """Convert a Moving AI cell ``(x, y_row)`` (row 0 at the top) to a GridMap cell ``(ix, iy)``.

    Moving AI files and ``.scen`` records count rows from the top (north); a loaded
    :class:`GridMap` counts them from the bottom (south): ``ix = x``, ``iy = height - 1 - y_row``.
    The conversion is its own inverse given the same ``height``.

    Parameters
    ----------
    x, y_row : int
        Moving AI column and row (0-based, row 0 is the first map line of the file).
    height : int
        Number of rows of the map (the ``height`` header).

    Returns
    -------
    (int, int)
        ``(ix, iy)``; with resolution 1 and origin (0, 0) the cell centre is ``(ix + 0.5, iy + 0.5)``.
    """
    return int(x), int(height) - 1 - int(y_row)


def _movingai_header(path: FsPath, lines: list[str], idx: int, key: str) -> int:
    if idx >= len(lines):
        raise InvalidMap(f"{path}: line {idx + 1}: expected '{key} <int>', got end of file")
    parts = lines[idx].split()
    if len(parts) != 2 or parts[0].lower() != key:
        raise InvalidMap(f"{path}: line {idx + 1}: expected '{key} <int>', got {lines[idx]!r}")
    try:
        value = int(parts[1])
    except ValueError:
        raise InvalidMap(
            f"{path}: line {idx + 1}: {key} must be an integer > 0, got {parts[1]!r}"
        ) from None
    if value <= 0:
        raise InvalidMap(f"{path}: line {idx + 1}: {key} must be an integer > 0, got {value}")
    return value


def _load_movingai(
    path: FsPath,
    *,
    free_cost: float,
    occupied_cost: float,
    resolution: float,
    origin: Sequence[float],
) -> GridMap:
    data = read_bytes(path)
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError as exc:
        raise InvalidMap(f"{path}: byte {exc.start}: expected an ASCII Moving AI map") from None
    # splitlines() would also split on form feeds etc.; split on \n and strip a trailing \r (CRLF).
    lines = [ln[:-1] if ln.endswith("\r") else ln for ln in text.split("\n")]
    # Trailing empty lines (the final newline, blank lines at the end) are neither header nor rows.
    while lines and lines[-1] == "":
        lines.pop()
    if not lines:
        raise InvalidMap(f"{path}: file holds only blank lines, expected a Moving AI map")
    parts = lines[0].split() if lines else []
    if len(parts) != 2 or parts[0].lower() != "type":
        raise InvalidMap(
            f"{path}: line 1: expected 'type octile' (Moving AI header), got {lines[0][:60]!r}"
        )
    if parts[1].lower() != "octile":
        raise InvalidMap(f"{path}: line 1: expected map type 'octile', got {parts[1]!r}")
    height = _movingai_header(path, lines, 1, "height")
    width = _movingai_header(path, lines, 2, "width")
    check_cells(height, width, field="height x width", source=str(path))
    if len(lines) < 4 or lines[3].strip().lower() != "map":
        got = lines[3] if len(lines) > 3 else "end of file"
        raise InvalidMap(f"{path}: line 4: expected 'map', got {got!r}")
    rows = lines[4:]
    if len(rows) < height:
        raise InvalidMap(
            f"{path}: line {5 + len(rows)}: expected {height} map rows (height {height}), "
            f"got end of file after {len(rows)}"
        )
    if len(rows) > height:
        raise InvalidMap(
            f"{path}: line {5 + height}: expected {height} map rows (height {height}), got {len(rows)}"
        )
    for i, row in enumerate(rows):
        if len(row) != width:
            raise InvalidMap(
                f"{path}: line {5 + i}: expected a row of {width} characters (width {width}), got {len(row)}"
            )
    chars = np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8).reshape(height, width)
    passable = np.zeros(256, dtype=bool)
    for ch in MOVINGAI_PASSABLE:
        passable[ord(ch)] = True
    free = passable[chars]
    cost = np.where(free, float(free_cost), float(occupied_cost))
    return make_grid(path, cost[::-1], resolution, origin)


class MovingAIScenario(NamedTuple):
    """One query of a Moving AI ``.scen`` file (coordinates as in the file: row 0 at the top)."""

    bucket: int
    map: str
    width: int
    height: int
    start_x: int
    start_y: int
    goal_x: int
    goal_y: int
    optimal_length: float


def read_movingai_scen(path: str | FsPath) -> list[MovingAIScenario]:
    """Read a Moving AI ``.scen`` file (``version 1``, tab-separated records).

    Coordinates are returned as written (``x`` = column, ``y`` = row from the top); convert with
    :func:`movingai_to_cell` to index a map loaded by :func:`load_map`.

    Raises
    ------
    InvalidMap
        Missing/empty file, or a line that does not have 9 fields of the right types (the message
        names the file and line).
    """
    p = fs_path(path)
    text = read_bytes(p).decode("utf-8", errors="replace")
    out: list[MovingAIScenario] = []
    for lineno, raw in enumerate(text.split("\n"), start=1):
        line = raw.rstrip("\r")
        if not line.strip():
            continue
        if lineno == 1 and line.split()[0].lower() == "version":
            continue
        fields = line.split("\t") if "\t" in line else line.split()
        if len(fields) != 9:
            raise InvalidMap(
                f"{p}: line {lineno}: expected 9 fields (bucket map width height sx sy gx gy length), got {len(fields)}"
            )
        try:
            rec = MovingAIScenario(
                int(fields[0]),
                fields[1],
                int(fields[2]),
                int(fields[3]),
                int(fields[4]),
                int(fields[5]),
                int(fields[6]),
                int(fields[7]),
                float(fields[8]),
            )
        except ValueError as exc:
            raise InvalidMap(f"{p}: line {lineno}: bad scenario record ({exc})") from None
        out.append(rec)
    return out


def _write_movingai(grid: GridMap, path: FsPath) -> None:
    if not grid.is_uniform:
        free = grid.cost[~grid.lethal]
        raise InvalidMap(
            f"{path}: a Moving AI map holds only passable/blocked cells; expected one finite cost, "
            f"got costs from {free.min():g} to {free.max():g}"
        )
    rows = np.where(grid.lethal[::-1], ord("@"), ord(".")).astype(np.uint8)
    body = "\n".join(r.tobytes().decode("ascii") for r in rows)
    path.write_text(
        f"type octile\nheight {grid.ny}\nwidth {grid.nx}\nmap\n{body}\n",
        encoding="ascii",
        newline="\n",
    )


def load(path: FsPath, options: LoadOptions) -> GridMap:
    """Load a Moving AI map: resolution 1 m and origin (0, 0) unless ``options`` override them."""
    res = 1.0 if options.resolution_m is None else options.resolution_m
    org = (0.0, 0.0) if options.origin_m is None else options.origin_m
    r, o = check_geometry(path, res, org)
    return _load_movingai(
        path,
        free_cost=options.free_cost,
        occupied_cost=options.occupied_cost,
        resolution=r,
        origin=o,
    )


def save(grid: GridMap, path: FsPath, options: SaveOptions) -> None:
    """Save a map whose finite costs are all equal (``.``; lethal ``@``; no geometry stored)."""
    _write_movingai(grid, path)


FORMAT = MapFormat(
    name="movingai",
    suffixes=(".map",),
    load=load,
    save=save,
    doc="Moving AI benchmark grid: passable '.GS', every other character lethal",
)
