"""What the web view may read: built-in scenarios, the CLI's one path, and uploaded maps.

No path on the server's disk is readable through the API except the built-in scenarios and the
scenario or map file given on the command line (:class:`Sources`). Uploads are parsed with the
same loaders as files (``tp.load_map`` for ``.map``, ``.npy``, ``.npz``, ``.tif``; the scenario
loader for a ``.yaml`` scenario), from a private temporary folder, after three checks that the
loaders do not need for a user's own files: the size limit, a scenario YAML that names no file
(``file:`` and ``csv:`` keys would read the server's disk), and an ``.npz`` whose arrays do not
unpack to more than :data:`MAX_UNPACKED_BYTES`.
"""

from __future__ import annotations

import base64
import collections
import math
import os
import tempfile
import threading
import zipfile
from collections.abc import Mapping
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InvalidMap, InvalidParameter, ScenarioError

if TYPE_CHECKING:
    from ..scenarios.loader import Scenario

__all__ = [
    "MAX_CELLS",
    "MAX_UNPACKED_BYTES",
    "UPLOAD_SUFFIXES",
    "Sources",
    "map_payload",
    "scenario_for_query",
]

#: Suffixes an upload may have (self-contained formats only: a ROS map YAML names its image).
UPLOAD_SUFFIXES = (".map", ".npy", ".npz", ".tif", ".tiff", ".yaml", ".yml")
#: The most cells of a map the page is sent (and an upload may have): 2048 x 2048.
MAX_CELLS = 2048 * 2048
#: The most bytes the arrays of an uploaded ``.npz`` may unpack to.
MAX_UNPACKED_BYTES = 256 * 2**20
#: Uploads kept at once (the oldest is forgotten first).
MAX_UPLOADS = 8


def _refuse_files(data: Any, where: str = "") -> None:
    """Raise :class:`ScenarioError` if a parsed scenario names a file anywhere (``file``,
    ``csv``); shared YAML nodes (anchors) are walked once."""
    seen: set[int] = set()
    stack: list[tuple[Any, str]] = [(data, where)]
    while stack:
        node, at = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, Mapping):
            for key, value in node.items():
                path = f"{at}.{key}" if at else str(key)
                if key in ("file", "csv"):
                    raise ScenarioError(
                        f"{path}: an uploaded scenario may not name a file on the server, got "
                        f"{value!r}; expected the data inline (terrain: random or uniform)"
                    )
                stack.append((value, path))
        elif isinstance(node, list):
            stack.extend((v, f"{at}[{i}]") for i, v in enumerate(node))


def _check_npz(path: FsPath, name: str) -> None:
    try:
        with zipfile.ZipFile(path) as zf:
            total = sum(info.file_size for info in zf.infolist())
    except zipfile.BadZipFile:
        raise InvalidMap(f"{name}: not a valid .npz archive") from None
    if total > MAX_UNPACKED_BYTES:
        raise InvalidMap(
            f"{name}: the archive unpacks to {total} bytes; expected at most "
            f"{MAX_UNPACKED_BYTES} bytes"
        )


def load_upload(filename: str, data: bytes) -> tuple[str, Any]:
    """Parse an uploaded file: ``("scenario", Scenario)`` or ``("map", GridMap)``.

    Raises
    ------
    InvalidParameter
        A suffix that is not in :data:`UPLOAD_SUFFIXES`.
    InvalidMap, ScenarioError
        What the loaders raise, naming the uploaded file's name.
    """
    name = os.path.basename(str(filename)) or "upload"
    suffix = FsPath(name).suffix.lower()
    if suffix not in UPLOAD_SUFFIXES:
        raise InvalidParameter(
            f"filename: unsupported upload {name!r}; expected one of {', '.join(UPLOAD_SUFFIXES)}"
        )
    if suffix in (".yaml", ".yml"):
        import yaml

        from ..scenarios.loader import scenario_from_dict

        try:
            parsed = yaml.load(
                data.decode("utf-8"), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)
            )
        except UnicodeDecodeError:
            raise ScenarioError(f"{name}: the scenario is not UTF-8 text") from None
        except yaml.YAMLError as exc:
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise ScenarioError(f"{name}: invalid YAML: {problem}") from None
        if isinstance(parsed, Mapping) and "image" in parsed:
            raise ScenarioError(
                f"{name}: a ROS map_server YAML names an image file; upload the map as .npz "
                "or .map instead"
            )
        if parsed is None:
            raise ScenarioError(f"{name}: the scenario file is empty")
        _refuse_files(parsed)
        stem = FsPath(name).stem
        return "scenario", scenario_from_dict(parsed, name=stem, source=name, base_dir=None)
    from ..maps.io import load_map

    with tempfile.TemporaryDirectory(prefix="terrapath-upload-") as tmp:
        path = FsPath(tmp) / f"upload{suffix}"  # never the client's name on the disk
        path.write_bytes(data)
        if suffix == ".npz":
            _check_npz(path, name)
        try:
            grid = load_map(path)
        except InvalidMap as exc:
            raise InvalidMap(str(exc).replace(str(path), name)) from None
    if grid.nx * grid.ny > MAX_CELLS:
        raise InvalidMap(f"{name}: {grid.nx} x {grid.ny} cells; expected at most {MAX_CELLS}")
    return "map", grid


def default_endpoints(grid: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    """A start and goal for a map without a query: the cells nearest its south-west and
    north-east corners (at 10 % and 90 %) that are free after inflation for the default vehicle,
    preferring the cheapest (within 1.5 x the least cost: a ROS map's known-free cells rather
    than its unknown ones), the goal connected to the start (8-connected) where it can be."""
    from scipy import ndimage

    from ..motion.vehicle import Vehicle

    cost = np.asarray(grid.cost)
    open_ = ~np.asarray(grid.inflate_for(Vehicle()).lethal)
    cheap = open_ & (cost <= 1.5 * grid.min_cost)
    free = next((m for m in (cheap, open_, ~np.asarray(grid.lethal)) if m.any()), None)
    if free is None:
        raise InvalidMap("map: every cell is lethal; expected at least one free cell")

    def nearest(mask: np.ndarray, fx: float, fy: float) -> tuple[int, int]:
        iy, ix = np.nonzero(mask)
        tx, ty = fx * (grid.nx - 1), fy * (grid.ny - 1)
        k = int(np.argmin((ix - tx) ** 2 + (iy - ty) ** 2))
        return int(ix[k]), int(iy[k])

    labels, _ = ndimage.label(free, structure=np.ones((3, 3)))
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    big = labels == int(np.argmax(sizes))  # the largest connected region holds both
    s = nearest(big, 0.1, 0.1)
    g = nearest(big, 0.9, 0.9)
    xs, ys = grid.cell_center(*s)
    xg, yg = grid.cell_center(*g)
    return (float(xs), float(ys)), (float(xg), float(yg))


class Sources:
    """The scenarios and maps the server may read, loaded once each.

    Parameters
    ----------
    cli_path : str, optional
        A built-in name, or the scenario / map file given on the command line.
    """

    def __init__(self, cli_path: str | None = None) -> None:
        from ..scenarios.loader import builtin_scenarios

        self.builtin = builtin_scenarios()
        self.cli_path = cli_path
        self._lock = threading.Lock()
        self._loaded: dict[str, Scenario] = {}
        self._uploads: collections.OrderedDict[str, Scenario] = collections.OrderedDict()
        self._n_uploads = 0
        self.cli_name: str | None = None
        if cli_path is not None:
            self.cli_name = cli_path if cli_path in self.builtin else FsPath(cli_path).name
            self.load(self.cli_name)  # a bad path fails at start, before the server listens

    def names(self) -> list[str]:
        """The names the page lists: the CLI's first, then the built-ins, then uploads."""
        first = [self.cli_name] if self.cli_name and self.cli_name not in self.builtin else []
        return [*first, *self.builtin, *self._uploads]

    @property
    def default(self) -> str:
        """What the page opens: the CLI's scenario or map, else ``seed-field``."""
        return self.cli_name or ("seed-field" if "seed-field" in self.builtin else self.builtin[0])

    def load(self, name: Any) -> Scenario:
        """The scenario of ``name`` (a map gets a start and goal near its corners).

        Raises
        ------
        InvalidParameter
            A name that is none of :meth:`names` (never read as a path).
        """
        if not isinstance(name, str):
            raise InvalidParameter(f"scenario: must be a name, got {type(name).__name__}")
        with self._lock:
            if name in self._uploads:
                return self._uploads[name]
            if name in self._loaded:
                return self._loaded[name]
        if name in self.builtin:
            from ..scenarios.loader import load_scenario

            scn = load_scenario(name)
        elif self.cli_path is not None and name == self.cli_name:
            scn = self._load_cli(self.cli_path)
        else:
            raise InvalidParameter(
                f"scenario: unknown scenario {name!r}; expected one of {', '.join(self.names())}"
            )
        with self._lock:
            self._loaded[name] = scn
        return scn

    def _load_cli(self, path: str) -> Scenario:
        from ..scenarios.loader import is_scenario, load_scenario

        if is_scenario(path):
            return load_scenario(path)
        from ..maps.io import load_map

        return self._around(load_map(path), FsPath(path).name)

    @staticmethod
    def _around(grid: Any, name: str) -> Scenario:
        from ..scenarios.loader import from_map

        start, goal = default_endpoints(grid)
        return from_map(grid, start=start, goal=goal, name=name)

    def add_upload(self, filename: str, data: bytes) -> str:
        """Load an upload (:func:`load_upload`) and keep it; returns its name."""
        kind, obj = load_upload(filename, data)
        base = os.path.basename(str(filename)) or "upload"
        scn = obj if kind == "scenario" else self._around(obj, base)
        with self._lock:
            self._n_uploads += 1
            name = f"upload-{self._n_uploads}:{base}"
            self._uploads[name] = scn
            while len(self._uploads) > MAX_UPLOADS:
                self._uploads.popitem(last=False)
        return name


def _xy(name: str, value: Any) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{name}: must be [x, y] in metres, got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InvalidParameter(f"{name}: must be finite [x, y] in metres, got {value!r}")
    return x, y


def scenario_for_query(
    scn: Scenario,
    start: Any = None,
    goal: Any = None,
    heading_deg: Any = None,
) -> Scenario:
    """``scn`` with the query's start, goal and heading, checked as ``from_map`` checks them
    (off the map: :class:`~terrapath.errors.OutOfBounds`; in an obstacle: ``StartBlocked`` /
    ``GoalBlocked``)."""
    import dataclasses

    from ..errors import GoalBlocked, StartBlocked
    from ..maps.endpoints import blocked_message

    changes: dict[str, Any] = {}
    grid = scn.grid
    for what, value, err in (("start", start, StartBlocked), ("goal", goal, GoalBlocked)):
        if value is None:
            continue
        x, y = _xy(what, value)
        ix, iy = grid.world_to_cell(x, y, what=what)
        if grid.lethal[iy, ix]:
            raise err(blocked_message(grid, (x, y), what, cell=(ix, iy)))
        changes[what] = (x, y)
    if heading_deg is not None:
        try:
            h = float(heading_deg)
        except (TypeError, ValueError):
            h = math.nan
        if not math.isfinite(h):
            raise InvalidParameter(f"heading_deg: must be finite degrees, got {heading_deg!r}")
        changes["heading"] = math.remainder(math.radians(h), 2 * math.pi)
    return dataclasses.replace(scn, **changes) if changes else scn


def _outline(ob: Any) -> list[list[float]]:
    return np.round(np.asarray(ob.outline_m(48), dtype=float), 3).tolist()


def _u8(a: np.ndarray) -> str:
    """Row 0 south, as the grid: base64 of the uint8 bytes."""
    return base64.b64encode(np.ascontiguousarray(a, dtype=np.uint8).tobytes()).decode("ascii")


def map_payload(name: str, scn: Scenario) -> dict[str, Any]:
    """What the page draws: geometry, cost as bytes (255 lethal), hillshade, obstacles, query.

    ``cost_u8`` scales the finite costs between ``cost_range`` linearly to 0..254 (row-major,
    row 0 the south edge); ``hillshade_u8`` (or None without an ``elevation`` layer) is the
    lit relief of :func:`terrapath.viz.relief.hillshade` as 0..255.
    """
    g = scn.grid
    if g.nx * g.ny > MAX_CELLS:
        raise InvalidMap(f"{name}: {g.nx} x {g.ny} cells; expected at most {MAX_CELLS}")
    cost = np.asarray(g.cost, dtype=float)
    finite = np.isfinite(cost)
    lo = float(cost[finite].min()) if finite.any() else 1.0
    hi = float(cost[finite].max()) if finite.any() else 1.0
    scaled = np.zeros(cost.shape)
    if hi > lo:
        scaled = (np.where(finite, cost, lo) - lo) / (hi - lo) * 254.0
    u8 = np.where(finite, np.round(scaled), 255)
    shade = None
    if "elevation" in g.layers:
        from ..viz.relief import hillshade

        z = np.asarray(g.layers["elevation"], dtype=float)
        lit = hillshade(np.where(np.isfinite(z), z, np.nanmean(z)), g.resolution)
        shade = _u8(np.clip(np.nan_to_num(lit, nan=0.5), 0.0, 1.0) * 255.0)
    v = scn.vehicle
    from ..drive.options import validate_drive_section

    section = validate_drive_section(
        getattr(scn, "drive", None), "drive", vehicle=v, resolution_m=g.resolution
    )
    sensor = section["sensor"]
    return {
        "name": name,
        "nx": g.nx,
        "ny": g.ny,
        "resolution_m": float(g.resolution),
        "origin_m": [float(g.origin[0]), float(g.origin[1])],
        "crs": g.crs,
        "cost_range": [lo, hi],
        "cost_u8": _u8(u8),
        "hillshade_u8": shade,
        "obstacles": [{"shape": type(o).__name__, "outline": _outline(o)} for o in scn.obstacles],
        "hidden_obstacles": [
            {"shape": type(o).__name__, "outline": _outline(o)} for o in scn.hidden_obstacles
        ],
        "start": [float(scn.start[0]), float(scn.start[1])],
        "goal": [float(scn.goal[0]), float(scn.goal[1])],
        "heading_deg": math.degrees(scn.heading),
        "method": scn.planner.method,
        "vehicle": {
            "length_m": v.length_m,
            "width_m": v.width_m,
            "rear_overhang_m": v.rear_overhang_m,
            "wheelbase_m": v.wheelbase_m,
            "speed_mps": v.speed_mps,
        },
        "sensor": {
            "range_m": sensor.range_m,
            "fov_deg": sensor.fov_deg,
            "mount_offset_m": sensor.mount_offset_m,
        },
        "replanner": section["replanner"],
        "drivable": True,
    }
