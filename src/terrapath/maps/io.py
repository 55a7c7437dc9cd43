"""Map I/O: load and save terrain-cost maps in common robotics and benchmark formats.

Formats (chosen by file extension):

* Moving AI ``.map`` (Sturtevant, "Benchmarks for Grid-Based Pathfinding", IEEE TCIAIG 2012):
  ``type octile`` / ``height H`` / ``width W`` / ``map`` then H rows of W characters. ``.``, ``G``
  and ``S`` are passable (cost ``free_cost``); every other character (``@ O T W`` ...) is lethal.
  Windows line endings are tolerated.
* ROS ``map_server`` YAML + PGM/PNG (``image``, ``resolution``, ``origin``, ``occupied_thresh``,
  ``free_thresh``, ``negate``, ``mode``).
* NumPy ``.npy`` (a bare 2-D cost array) and ``.npz`` (``cost`` plus optional ``resolution``,
  ``origin``, ``crs``).
* GeoTIFF ``.tif``/``.tiff`` through rasterio (optional ``terrapath[geo]`` extra).

Row order: image-like files (Moving AI, PGM/PNG, north-up GeoTIFF) store the *north* row first,
while :class:`~terrapath.maps.grid.GridMap` puts row 0 at the *south* edge, so every such loader
flips rows on the way in and every saver flips them back on the way out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import Any, NamedTuple

import numpy as np

from ..errors import InvalidMap
from .grid import GridMap

__all__ = [
    "MovingAIScenario",
    "load_map",
    "movingai_to_cell",
    "read_movingai_scen",
    "read_pgm",
    "save_map",
    "write_pgm",
]

#: Moving AI terrain characters that are passable; every other character is lethal.
MOVINGAI_PASSABLE = frozenset(".GS")


# ---------------------------------------------------------------------------------------------
# helpers
def _read_bytes(path: FsPath) -> bytes:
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


def _check_geometry(path: Any, resolution: Any, origin: Any) -> tuple[float, tuple[float, float]]:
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


def _grid(
    path: Any, cost: np.ndarray, resolution: float, origin: Sequence[float], crs: str | None = None
) -> GridMap:
    """Build a GridMap, prefixing GridMap's own validation message with the file name."""
    try:
        return GridMap(cost, resolution, origin, crs=crs)
    except InvalidMap as exc:
        raise InvalidMap(f"{path}: {exc}") from None


# ---------------------------------------------------------------------------------------------
# Moving AI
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
    data = _read_bytes(path)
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
    return _grid(path, cost[::-1], resolution, origin)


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
    p = FsPath(path)
    text = _read_bytes(p).decode("utf-8", errors="replace")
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


# ---------------------------------------------------------------------------------------------
# PGM / PNG images
def read_pgm(path: str | FsPath) -> tuple[np.ndarray, int]:
    """Read a Netpbm greyscale image (``P5`` binary or ``P2`` ASCII; 8- or 16-bit).

    Returns
    -------
    pixels : ndarray, shape (height, width), uint16
        Sample values as stored; row 0 is the *top* of the image.
    maxval : int
        The header's maximum value (255 for 8-bit, up to 65535 for 16-bit).

    Raises
    ------
    InvalidMap
        Missing/empty file, bad magic number or header, sample above ``maxval``, or fewer pixels
        than the header promises (the message says "truncated").
    """
    p = FsPath(path)
    data = _read_bytes(p)
    magic = data[:2]
    if magic not in (b"P5", b"P2"):
        raise InvalidMap(f"{p}: expected a PGM image (magic 'P5' or 'P2'), got {magic!r}")
    # Header: magic, width, height, maxval, separated by whitespace; '#' starts a comment.
    pos = 2
    fields: list[int] = []
    n = len(data)
    while len(fields) < 3:
        while pos < n and (data[pos : pos + 1].isspace() or data[pos : pos + 1] == b"#"):
            if data[pos : pos + 1] == b"#":
                while pos < n and data[pos : pos + 1] not in (b"\n", b"\r"):
                    pos += 1
            else:
                pos += 1
        start = pos
        while pos < n and not data[pos : pos + 1].isspace() and data[pos : pos + 1] != b"#":
            pos += 1
        token = data[start:pos]
        name = ("width", "height", "maxval")[len(fields)]
        if not token:
            raise InvalidMap(f"{p}: PGM header truncated: expected {name}, got end of file")
        if not token.isdigit():
            raise InvalidMap(
                f"{p}: PGM header: {name} must be a positive integer, got {token[:20]!r}"
            )
        fields.append(int(token))
    width, height, maxval = fields
    if width <= 0 or height <= 0:
        raise InvalidMap(f"{p}: PGM header: width and height must be > 0, got {width} x {height}")
    if not 1 <= maxval <= 65535:
        raise InvalidMap(f"{p}: PGM header: maxval must be in [1, 65535], got {maxval}")
    count = width * height
    if magic == b"P5":
        pos += 1  # exactly one whitespace byte separates the header from the raster
        itemsize = 1 if maxval < 256 else 2
        raster = data[pos : pos + count * itemsize]
        if len(raster) < count * itemsize:
            raise InvalidMap(
                f"{p}: PGM truncated: expected {count * itemsize} bytes of pixel data "
                f"({width} x {height}, {8 * itemsize}-bit), got {len(raster)}"
            )
        pix = np.frombuffer(raster, dtype=np.uint8 if itemsize == 1 else ">u2").astype(np.uint16)
    else:
        tokens = data[pos:].split()
        if len(tokens) < count:
            raise InvalidMap(
                f"{p}: PGM truncated: expected {count} ASCII samples ({width} x {height}), got {len(tokens)}"
            )
        try:
            vals = np.array([int(t) for t in tokens[:count]], dtype=np.int64)
        except ValueError:
            raise InvalidMap(f"{p}: PGM (P2): samples must be integers") from None
        if vals.min() < 0:
            raise InvalidMap(f"{p}: PGM (P2): samples must be >= 0, got {int(vals.min())}")
        pix = np.minimum(vals, 65536).astype(np.uint32)
    if int(pix.max()) > maxval:
        raise InvalidMap(f"{p}: PGM: a sample exceeds maxval {maxval}: got {int(pix.max())}")
    return pix.astype(np.uint16).reshape(height, width), maxval


def write_pgm(path: str | FsPath, pixels: np.ndarray, maxval: int = 255) -> None:
    """Write a binary (``P5``) PGM; ``pixels`` shape (height, width), row 0 at the top."""
    pix = np.asarray(pixels)
    h, w = pix.shape
    header = f"P5\n# written by terrapath\n{w} {h}\n{maxval}\n".encode("ascii")
    body = pix.astype(np.uint8 if maxval < 256 else ">u2").tobytes()
    FsPath(path).write_bytes(header + body)


def _read_image(path: FsPath) -> tuple[np.ndarray, np.ndarray | None]:
    """Grey shade in [0, 1] (mean of the colour channels) and alpha in [0, 1] (or None).

    Row 0 is the top of the image. PGM/PNM files are parsed here; other formats (PNG...) via
    Pillow, imported lazily.
    """
    if path.suffix.lower() in (".pgm", ".pnm"):
        pix, maxval = read_pgm(path)
        return pix.astype(np.float64) / maxval, None
    if not path.exists():
        raise InvalidMap(f"{path}: image file not found")
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as img:
            img.load()
            mode = img.mode
            if mode in ("1", "P", "PA", "CMYK", "YCbCr", "LAB", "HSV", "La", "RGBa", "RGBX"):
                img = img.convert(
                    "RGBA" if mode in ("P", "PA", "La", "RGBa") else "L" if mode == "1" else "RGB"
                )
                mode = img.mode
            arr = np.asarray(img)
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise InvalidMap(
            f"{path}: cannot read image ({exc}); expected a PGM or PNG map image"
        ) from None
    if mode.startswith("I"):  # 16-bit greyscale ('I;16', or 'I' from a 16-bit PNG)
        if arr.min() < 0 or arr.max() > 65535:
            raise InvalidMap(f"{path}: 32-bit integer image: expected 16-bit samples in [0, 65535]")
        return arr.astype(np.float64) / 65535.0, None
    if mode == "F":
        raise InvalidMap(f"{path}: floating-point image: expected 8- or 16-bit greyscale or colour")
    a = arr.astype(np.float64) / 255.0
    if a.ndim == 2:
        return a, None
    if mode in ("LA", "RGBA"):
        return a[..., :-1].mean(axis=-1), a[..., -1]
    return a.mean(axis=-1), None


# ---------------------------------------------------------------------------------------------
# ROS map_server YAML
_ROS_KEYS = ("image", "resolution", "origin", "occupied_thresh", "free_thresh", "negate", "mode")
_ROS_DEFAULTS = {"occupied_thresh": 0.65, "free_thresh": 0.196, "negate": 0, "mode": "trinary"}


def _ros_number(path: FsPath, key: str, value: Any, lo: float, hi: float) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not (lo <= float(value) <= hi)
    ):
        raise InvalidMap(f"{path}: {key}: must be a number in [{lo:g}, {hi:g}], got {value!r}")
    return float(value)


def _load_ros_yaml(
    path: FsPath,
    *,
    free_cost: float,
    occupied_cost: float,
    unknown_cost: float,
    max_cost: float,
    resolution: float | None,
    origin: Sequence[float] | None,
) -> GridMap:
    import yaml

    text = _read_bytes(path).decode("utf-8", errors="replace")
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        where = getattr(exc, "problem_mark", None)
        line = f" at line {where.line + 1}" if where is not None else ""
        raise InvalidMap(
            f"{path}: unparsable YAML{line}; expected a ROS map_server map file"
        ) from None
    if not isinstance(doc, dict):
        raise InvalidMap(
            f"{path}: expected a YAML mapping with keys {', '.join(_ROS_KEYS)}, got {type(doc).__name__}"
        )
    unknown = sorted(str(k) for k in doc if k not in _ROS_KEYS)
    if unknown:
        raise InvalidMap(
            f"{path}: unknown key {unknown[0]!r}; expected one of {', '.join(_ROS_KEYS)}"
        )
    for key in ("image", "resolution", "origin"):
        if key not in doc:
            raise InvalidMap(f"{path}: missing required key {key!r} (ROS map_server map file)")
    cfg = {**_ROS_DEFAULTS, **doc}
    image = cfg["image"]
    if not isinstance(image, str) or not image:
        raise InvalidMap(f"{path}: image: must be a file name, got {image!r}")
    res = cfg["resolution"]
    if (
        isinstance(res, bool)
        or not isinstance(res, (int, float))
        or not (math.isfinite(res) and res > 0)
    ):
        raise InvalidMap(
            f"{path}: resolution: must be a number > 0 (metres per pixel), got {res!r}"
        )
    org = cfg["origin"]
    if (
        not isinstance(org, (list, tuple))
        or len(org) != 3
        or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in org
        )
    ):
        raise InvalidMap(
            f"{path}: origin: must be [x, y, yaw] (metres, metres, radians), got {org!r}"
        )
    if org[2] != 0:
        raise InvalidMap(
            f"{path}: origin[2]: a rotated map (yaw {org[2]!r} rad) is not supported; expected 0"
        )
    occ_t = _ros_number(path, "occupied_thresh", cfg["occupied_thresh"], 0.0, 1.0)
    free_t = _ros_number(path, "free_thresh", cfg["free_thresh"], 0.0, 1.0)
    if free_t > occ_t:
        raise InvalidMap(
            f"{path}: free_thresh: must be <= occupied_thresh ({occ_t:g}), got {free_t:g}"
        )
    negate = cfg["negate"]
    if negate not in (0, 1) or isinstance(negate, float):
        raise InvalidMap(f"{path}: negate: must be 0 or 1, got {negate!r}")
    mode = cfg["mode"]
    if mode not in ("trinary", "scale", "raw"):
        raise InvalidMap(f"{path}: mode: must be one of trinary, scale, raw; got {mode!r}")

    img_path = FsPath(image) if FsPath(image).is_absolute() else path.parent / image
    shade, alpha = _read_image(img_path)
    cost = _ros_cost(
        shade,
        alpha,
        mode=mode,
        negate=bool(negate),
        occ_t=occ_t,
        free_t=free_t,
        free_cost=free_cost,
        occupied_cost=occupied_cost,
        unknown_cost=unknown_cost,
        max_cost=max_cost,
    )
    r, o = _check_geometry(
        path, res if resolution is None else resolution, org[:2] if origin is None else origin
    )
    return _grid(path, cost[::-1], r, o)  # image row 0 is the north edge


def _ros_cost(
    shade: np.ndarray,
    alpha: np.ndarray | None,
    *,
    mode: str,
    negate: bool,
    occ_t: float,
    free_t: float,
    free_cost: float,
    occupied_cost: float,
    unknown_cost: float,
    max_cost: float,
) -> np.ndarray:
    """Cost per cell from the grey shade, following nav2's ``map_io`` pixel rules."""
    if mode == "raw":
        # The sample (0..255) is the occupancy in percent: 0 free, 100 occupied, 1..99 scaled,
        # anything above 100 (e.g. 255 = ROS -1) unknown. Thresholds and negate do not apply.
        v = np.rint(shade * 255.0)
        cost = free_cost + (max_cost - free_cost) * (v / 100.0)
        cost = np.where(v == 0, free_cost, cost)
        cost = np.where(v == 100, occupied_cost, cost)
        return np.where(v > 100, unknown_cost, cost)
    if mode == "trinary" and alpha is not None:
        # nav2 averages the alpha channel in with the colour channels in trinary mode.
        shade = (shade * 3.0 + alpha) / 4.0
    occ = shade if negate else 1.0 - shade
    occupied = occ > occ_t
    free = occ < free_t
    if mode == "trinary":
        between = np.full(occ.shape, float(unknown_cost))
    else:
        span = occ_t - free_t
        t = np.clip((occ - free_t) / span, 0.0, 1.0) if span > 0 else np.ones(occ.shape)
        between = free_cost + (max_cost - free_cost) * t
        if alpha is not None:
            between = np.where(alpha < 1.0, unknown_cost, between)
            occupied &= alpha >= 1.0
            free &= alpha >= 1.0
    return np.where(occupied, occupied_cost, np.where(free, free_cost, between))


# ---------------------------------------------------------------------------------------------
# NumPy
def _load_numpy(path: FsPath, resolution: float | None, origin: Sequence[float] | None) -> GridMap:
    _read_bytes(path)  # missing / empty -> InvalidMap
    try:
        obj = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise InvalidMap(
            f"{path}: cannot read NumPy file ({exc}); expected a 2-D cost array"
        ) from None
    crs: str | None = None
    if isinstance(obj, np.lib.npyio.NpzFile):
        with obj:
            keys = set(obj.files)
            allowed = {"cost", "resolution", "origin", "crs"}
            if "cost" not in keys:
                raise InvalidMap(
                    f"{path}: missing array 'cost'; expected keys cost[, resolution, origin, crs]"
                )
            extra = sorted(keys - allowed)
            if extra:
                raise InvalidMap(
                    f"{path}: unknown array {extra[0]!r}; expected keys cost[, resolution, origin, crs]"
                )
            cost = obj["cost"]
            file_res: Any = obj["resolution"].item() if "resolution" in keys else 1.0
            file_org: Any = obj["origin"].tolist() if "origin" in keys else (0.0, 0.0)
            if "crs" in keys:
                crs = str(obj["crs"].item()) or None
    else:
        cost, file_res, file_org = obj, 1.0, (0.0, 0.0)
    if cost.dtype.kind not in "biuf":
        raise InvalidMap(f"{path}: cost: expected a numeric 2-D array, got dtype {cost.dtype}")
    r, o = _check_geometry(
        path, file_res if resolution is None else resolution, file_org if origin is None else origin
    )
    return _grid(path, cost, r, o, crs)


# ---------------------------------------------------------------------------------------------
# GeoTIFF
def _rasterio(path: FsPath) -> Any:
    try:
        import rasterio
    except ImportError:
        raise InvalidMap(
            f"{path}: reading/writing GeoTIFF needs rasterio; install it with `pip install terrapath[geo]`"
        ) from None
    return rasterio


def _load_geotiff(
    path: FsPath, resolution: float | None, origin: Sequence[float] | None, occupied_cost: float
) -> GridMap:
    _read_bytes(path)
    rasterio = _rasterio(path)
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", rasterio.errors.NotGeoreferencedWarning)
            with rasterio.open(path) as ds:
                band = ds.read(1, masked=True)
                tr = ds.transform
                crs = ds.crs
                georef = not (tr.is_identity and crs is None)
    except rasterio.errors.RasterioError as exc:
        raise InvalidMap(f"{path}: cannot read GeoTIFF ({exc})") from None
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
    r, o = _check_geometry(
        path, file_res if resolution is None else resolution, file_org if origin is None else origin
    )
    return _grid(path, cost, r, o, crs_s)


# ---------------------------------------------------------------------------------------------
# public entry points
_EXTENSIONS = ".map, .yaml, .yml, .npy, .npz, .tif, .tiff"


def _cost_arg(name: str, value: Any, *, allow_inf: bool) -> float:
    from ..config import check_positive
    from ..errors import InvalidParameter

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
        line or key, and what was expected. NaN or negative costs are named by cell.
    InvalidParameter
        A bad keyword (e.g. ``free_cost=0``).

    Notes
    -----
    ROS map_server semantics (nav2 ``map_io``): the grey shade ``s`` in [0, 1] of a pixel is the
    mean of its colour channels over the maximum value; the occupancy is ``p = 1 - s`` (``p = s``
    when ``negate: 1``). ``p > occupied_thresh`` is occupied, ``p < free_thresh`` free, anything
    else "unknown" (trinary) or scaled (scale). Image row 0 is the north edge; ``origin`` is the
    south-west corner ``[x, y, yaw]`` and a non-zero yaw is rejected.
    """
    p = FsPath(path)
    ext = p.suffix.lower()
    fc = _cost_arg("free_cost", free_cost, allow_inf=False)
    oc = _cost_arg("occupied_cost", occupied_cost, allow_inf=True)
    uc = _cost_arg("unknown_cost", unknown_cost, allow_inf=True)
    mc = _cost_arg("max_cost", max_cost, allow_inf=False)
    if mc < fc:
        from ..errors import InvalidParameter

        raise InvalidParameter(f"max_cost: must be >= free_cost ({fc:g}), got {max_cost!r}")
    if ext == ".map":
        r, o = _check_geometry(
            p, 1.0 if resolution is None else resolution, (0.0, 0.0) if origin is None else origin
        )
        return _load_movingai(p, free_cost=fc, occupied_cost=oc, resolution=r, origin=o)
    if ext in (".yaml", ".yml"):
        return _load_ros_yaml(
            p,
            free_cost=fc,
            occupied_cost=oc,
            unknown_cost=uc,
            max_cost=mc,
            resolution=resolution,
            origin=origin,
        )
    if ext in (".npy", ".npz"):
        return _load_numpy(p, resolution, origin)
    if ext in (".tif", ".tiff"):
        return _load_geotiff(p, resolution, origin, oc)
    raise InvalidMap(f"{p}: unknown map file extension {p.suffix!r}; expected one of {_EXTENSIONS}")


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
    p = FsPath(path)
    ext = p.suffix.lower()
    if ext == ".npz":
        extra = {"crs": np.array(grid.crs)} if grid.crs else {}
        with open(p, "wb") as fh:
            np.savez(
                fh,
                cost=grid.cost,
                resolution=np.array(grid.resolution),
                origin=np.array(grid.origin),
                **extra,
            )
    elif ext == ".npy":
        with open(p, "wb") as fh:
            np.save(fh, grid.cost)
    elif ext == ".map":
        _save_movingai(grid, p)
    elif ext in (".yaml", ".yml"):
        _save_ros(
            grid, p, mode=mode, occupied_thresh=occupied_thresh, free_thresh=free_thresh, bits=bits
        )
    elif ext in (".tif", ".tiff"):
        _save_geotiff(grid, p)
    else:
        raise InvalidMap(
            f"{p}: unknown map file extension {p.suffix!r}; expected one of {_EXTENSIONS}"
        )


def _save_movingai(grid: GridMap, path: FsPath) -> None:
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


def _save_ros(
    grid: GridMap, path: FsPath, *, mode: str, occupied_thresh: float, free_thresh: float, bits: int
) -> None:
    from ..config import check_range
    from ..errors import InvalidParameter

    if mode not in ("trinary", "scale"):
        raise InvalidParameter(f"mode: must be 'trinary' or 'scale', got {mode!r}")
    occ_t = check_range("occupied_thresh", occupied_thresh, 0.0, 1.0)
    free_t = check_range("free_thresh", free_thresh, 0.0, 1.0)
    if not free_t < occ_t:
        raise InvalidParameter(
            f"free_thresh: must be < occupied_thresh ({occ_t:g}), got {free_thresh!r}"
        )
    if bits not in (8, 16):
        raise InvalidParameter(f"bits: must be 8 or 16, got {bits!r}")
    top = 255 if bits == 8 else 65535
    # Free pixels need occupancy 1 - v/top < free_thresh; 254 is map_saver's white for 8-bit.
    v_free = top - 1 if bits == 8 else top
    if not (top - v_free) / top < free_t:
        v_free = top
    # Grey levels whose occupancy lies in [free_thresh, occupied_thresh]: v in [v_lo, v_hi].
    v_lo = math.ceil(top * (1.0 - occ_t) - 1e-9)
    v_hi = math.floor(top * (1.0 - free_t) + 1e-9)
    if v_lo > v_hi:
        raise InvalidParameter(
            f"occupied_thresh: too close to free_thresh ({free_t:g}) for {bits}-bit grey levels, got {occ_t:g}"
        )
    cost = grid.cost
    finite = ~grid.lethal
    c_min = grid.min_cost
    c_max = float(cost[finite].max()) if finite.any() else c_min
    pix = np.zeros(cost.shape, dtype=np.int64)  # lethal -> 0 (black)
    if finite.any():
        span = c_max - c_min
        t = np.where(finite, (cost - c_min) / span if span > 0 else 0.0, 0.0)
        occ = free_t + t * (occ_t - free_t)
        grey = np.clip(np.rint(top * (1.0 - occ)), v_lo, v_hi).astype(np.int64)
        pix = np.where(finite, np.where(cost == c_min, v_free, grey), 0)
    image = path.with_suffix(".pgm")
    write_pgm(image, pix[::-1], maxval=top)  # row 0 of the image is the north edge
    x0, y0 = grid.origin
    path.write_text(
        f"image: {image.name}\n"
        f"mode: {mode}\n"
        f"resolution: {grid.resolution!r}\n"
        f"origin: [{x0!r}, {y0!r}, 0.0]\n"
        f"negate: 0\n"
        f"occupied_thresh: {occ_t!r}\n"
        f"free_thresh: {free_t!r}\n",
        encoding="utf-8",
    )


def _save_geotiff(grid: GridMap, path: FsPath) -> None:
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
