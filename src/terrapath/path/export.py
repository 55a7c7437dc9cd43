"""Write a :class:`~terrapath.Path` as CSV, GeoJSON or JSON (chosen by the file extension).

* ``.csv``: header ``x_m,y_m,yaw_rad,direction``, one row per waypoint.
* ``.geojson``: a ``FeatureCollection`` with one ``LineString`` feature. For a map with a CRS
  the coordinates are WGS84 ``[longitude, latitude]`` as RFC 7946 requires (converted with
  pyproj; the map's CRS and its metres go into ``properties`` as ``map_crs`` and ``xy_m``);
  without a CRS they stay in the map's metres and ``properties["coordinates"]`` says so. The
  result's summary goes into ``properties`` too.
* ``.json``: ``{"xy": [[x, y], ...], "yaw": [...], "direction": [...], ...summary}``.

Files are written atomically (a temporary file renamed into place), so an interrupted write
never leaves half a file, with the mode a plain ``open()`` gives (0666 less the umask: 0644
under the usual umask 022); an error names the user's path, not the temporary file.
"""

from __future__ import annotations

import errno
import io
import json
import math
import os
import tempfile
from pathlib import Path as FsPath
from typing import Any

from ..errors import InvalidParameter
from .path import Path

__all__ = ["PATH_FORMATS", "path_geojson", "save_path"]

PATH_FORMATS = (".csv", ".geojson", ".json")


def _summary(result: Any) -> dict[str, Any]:
    if result is None:
        return {}

    def num(v: float) -> float | None:
        return float(v) if math.isfinite(v) else None

    return {
        "method": result.method,
        "status": result.status.value,
        "cost": num(result.cost),
        "length_m": num(result.length),
        "elapsed_s": float(result.elapsed_s),
        "expansions": int(result.expansions),
    }


def _atomic_write(target: FsPath, text: str) -> None:
    """Write ``text`` to ``target`` through a temporary file in its folder, mode as ``open()``.

    An error names ``target`` (the user's path), never the temporary file: an ``OSError`` of
    the same class, errno and message with ``filename=target``.
    """
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    except OSError as exc:
        raise _naming(exc, target) from None
    try:
        # mkstemp makes the file 0600: give it the mode a plain open would (0666 less the umask)
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
        os.replace(tmp, target)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise _naming(exc, target) from None
        raise


def _naming(exc: OSError, target: FsPath) -> OSError:
    """``exc`` as an error of the same class and errno that names ``target``."""
    if isinstance(exc, (FileExistsError, NotADirectoryError)):  # mkdir: a part is a file
        part = next((p for p in target.parents if p.exists() and not p.is_dir()), None)
        if part is not None:
            return NotADirectoryError(
                errno.ENOTDIR, f"{str(part)!r} is a file, not a folder", str(target)
            )
    return type(exc)(exc.errno, exc.strerror or str(exc), str(target))


def _umask() -> int:
    """The process's umask, read without changing it where the system allows (Linux), since
    ``os.umask`` sets it process-wide and another thread may create a file meanwhile."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    umask = os.umask(0o022)
    os.umask(umask)
    return umask


def path_geojson(
    path: Path, crs: str | None = None, properties: dict[str, Any] | None = None
) -> dict[str, Any]:
    """``path`` as a GeoJSON ``FeatureCollection`` of one ``LineString``.

    With the map's ``crs`` the coordinates are WGS84 ``[lon, lat]`` (RFC 7946) and the map's
    metres stay in the properties (``xy_m``); without one they are the map's metres, and the
    properties say so. ``properties`` (e.g. the plan's summary) come first; the yaws and
    directions follow.
    """
    xy = path.xy.tolist()
    if crs:
        from ..maps.geo import to_lonlat

        lon, lat = to_lonlat(crs, path.xy[:, 0], path.xy[:, 1])
        coords: list[Any] = [[float(a), float(b)] for a, b in zip(lon, lat, strict=True)]
        frame: dict[str, Any] = {
            "coordinates": "WGS84 longitude, latitude in degrees (RFC 7946)",
            "map_crs": crs,
            "xy_m": xy,
        }
    else:
        coords = xy
        frame = {"coordinates": "metres in the map frame (no CRS)"}
    return {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": coords},
                "properties": {
                    **(properties or {}),
                    **frame,
                    "yaw_rad": path.yaw.tolist(),
                    "direction": path.direction.tolist(),
                },
            }
        ],
    }


def save_path(
    path: Path, filename: str | os.PathLike[str], *, result: Any = None, crs: str | None = None
) -> FsPath:
    """Write ``path`` to ``filename``; the format follows the extension (see module docstring).

    Parameters
    ----------
    path : Path
    filename : str or path-like
        Ends in ``.csv``, ``.geojson`` or ``.json``.
    result : PlanResult, optional
        Its summary (method, status, cost, length, time) is stored with GeoJSON and JSON.
    crs : str, optional
        Coordinate reference system of the map (``grid.crs``): GeoJSON is then written in WGS84
        longitude/latitude; without it, in the map's metres.

    Raises
    ------
    InvalidParameter
        For another extension.
    """
    target = FsPath(filename)
    ext = target.suffix.lower()
    if ext not in PATH_FORMATS:
        raise InvalidParameter(
            f"--out: unsupported path format {target.suffix!r} for {str(target)!r}; expected one of {', '.join(PATH_FORMATS)}"
        )
    xy = path.xy.tolist()
    if ext == ".csv":
        buf = io.StringIO()
        buf.write("x_m,y_m,yaw_rad,direction\n")
        for (x, y), a, d in zip(xy, path.yaw.tolist(), path.direction.tolist(), strict=True):
            buf.write(f"{x!r},{y!r},{a!r},{d}\n")
        text = buf.getvalue()
    elif ext == ".geojson":
        text = json.dumps(path_geojson(path, crs, _summary(result)))
    else:
        text = json.dumps(
            {
                **_summary(result),
                "xy": xy,
                "yaw": path.yaw.tolist(),
                "direction": path.direction.tolist(),
            }
        )
    _atomic_write(target, text)
    return target
