"""Load scenarios: a built-in name or a YAML file -> a ready-to-plan :class:`Scenario`.

The YAML schema is in docs/conventions.md (models in :mod:`terrapath.scenarios.schema`). Loading
builds the terrain (``maps.terrain``), rasterises the obstacles and adds their decaying cost
fields (``maps.obstacles``), converts headings from degrees or nautical bearings to REP-103 yaw,
and checks that start and goal lie on the map outside every obstacle. pydantic is imported on
the first load, so that ``import terrapath`` stays light.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path as FsPath
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config import Name, as_path, check_finite
from ..errors import (
    GoalBlocked,
    InvalidParameter,
    ScenarioError,
    StartBlocked,
    TerrapathError,
    format_value,
)
from ..limits import check_cells
from ..maps.endpoints import blocked_message
from ..maps.grid import GridMap
from ..maps.obstacles import (
    EllipseObstacle,
    FieldOptions,
    LineObstacle,
    Obstacle,
    PointObstacle,
    PolygonObstacle,
    RectangleObstacle,
    obstacle_layers,
)
from ..maps.terrain import random_terrain, terrain_from_classes, uniform_terrain
from ..motion.vehicle import Vehicle
from ..types import PointLike

if TYPE_CHECKING:
    from ..maps.traversability import TerrainModel
    from ..motion.speed import SpeedModel
    from .schema import MapModel, ScenarioModel

__all__ = [
    "BUILTIN_SCENARIOS",
    "PlannerConfig",
    "Scenario",
    "builtin_scenarios",
    "from_map",
    "is_scenario",
    "load_obstacle_csv",
    "load_scenario",
    "obstacle_from_mapping",
    "scenario_from_dict",
]

#: Names of the embedded scenarios (``scenarios/<name>.yaml``).
BUILTIN_SCENARIOS = (
    "seed-field",
    "open-field",
    "maze-yard",
    "u-turn",
    "seed-field-hidden",
    "seed-field-dense",
    "open-field-wall",
    "hill-field",
)

#: The report's obstacle shape codes (Figure 7): 0 single node, 1 square, 2 circle, 3 line.
REPORT_SHAPE_CODES = MappingProxyType({0: "point", 1: "rectangle", 2: "circle", 3: "line"})


@dataclass(frozen=True)
class PlannerConfig:
    """The scenario's ``planner`` section: a method name and its options (checked by ``tp.plan``)."""

    method: str = "astar"
    options: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(frozen=True, eq=False)
class Scenario:
    """A loaded scenario: the map with terrain and obstacles, the query and the vehicle.

    Attributes
    ----------
    name : str
        Built-in name or the file's stem.
    source : str
        Built-in name or the path of the YAML file.
    grid : GridMap
        Terrain cost plus the obstacles' fields, obstacle cells ``+inf``.
    start, goal : (float, float)
        World metres.
    heading : float
        Start yaw, rad, REP-103, in [-pi, pi) (0 = east when the file gives none).
    goal_heading : float or None
        Goal yaw, rad, or None for any.
    vehicle : Vehicle
    planner : PlannerConfig
    obstacles : tuple of Obstacle
        Known obstacles (already in ``grid``).
    field : FieldOptions
        The cost field applied around them.
    terrain : ndarray, shape (ny, nx)
        Terrain cost before obstacles (read-only), for plotting.
    field_cost : ndarray, shape (ny, nx)
        The obstacles' summed extra cost (0 on lethal cells; read-only), for plotting.
    hidden_obstacles : tuple of Obstacle
        Obstacles not on the map, to be discovered while driving (:func:`terrapath.drive`).
    moving_obstacles : tuple of mapping
        Validated raw entries (an obstacle plus optional ``velocity_mps``), for the drive.
    drive : mapping or None
        The raw ``drive`` section: defaults for :func:`terrapath.drive`.
    speed_model : SpeedModel
        The scenario's terrain and slope speed limits: the ``drive.speed`` section as a
        :class:`~terrapath.motion.speed.SpeedModel` (``SpeedModel()`` without one), so that
        planning for time, every plan's ``drive_time_s`` and the drive read one model.
    terrain_model : TerrainModel or None
        The ``elevation.model`` that derived the terrain cost from the elevation (``None``
        without an ``elevation`` section), so that :meth:`with_vehicle` can derive it again.
    """

    name: str
    source: str
    grid: GridMap
    start: tuple[float, float]
    goal: tuple[float, float]
    heading: float
    goal_heading: float | None
    vehicle: Vehicle
    planner: PlannerConfig
    obstacles: tuple[Obstacle, ...]
    field: FieldOptions
    terrain: np.ndarray
    field_cost: np.ndarray
    hidden_obstacles: tuple[Obstacle, ...] = ()
    moving_obstacles: tuple[Mapping[str, Any], ...] = ()
    drive: Mapping[str, Any] | None = None
    terrain_model: TerrainModel | None = None

    def with_vehicle(self, vehicle: Vehicle) -> Scenario:
        """This scenario with another vehicle, its terrain cost derived for that vehicle.

        On a scenario with an ``elevation`` section the cost per metre comes from
        ``tp.terrain_grid``, whose slope limits and window are the vehicle's: it is derived
        again from the elevation (and ground classes) with :attr:`terrain_model` and
        ``vehicle``, and the known obstacles are applied as on loading. Without elevation only
        :attr:`vehicle` changes. The start and goal are not checked again: a plan reports a
        start or goal the new vehicle cannot stand on (``StartBlocked``, ``GoalBlocked``).

        Raises
        ------
        InvalidParameter
            If ``vehicle`` is not a :class:`~terrapath.Vehicle`.

        Examples
        --------
        >>> import terrapath as tp
        >>> scn = tp.load_scenario("hill-field")
        >>> stiff = scn.with_vehicle(tp.Vehicle(max_pitch_deg=5.0, max_roll_deg=5.0))
        >>> int(stiff.grid.lethal.sum()) > int(scn.grid.lethal.sum())
        True
        """
        import dataclasses

        if not isinstance(vehicle, Vehicle):
            raise InvalidParameter(f"vehicle: must be a Vehicle, got {type(vehicle).__name__}")
        if self.terrain_model is None or "elevation" not in self.grid.layers:
            return dataclasses.replace(self, vehicle=vehicle)
        from ..maps.traversability import terrain_grid

        # the cost before terrain_grid is uniform 1 (an elevation section excludes map.terrain)
        base = terrain_grid(
            self.grid.with_cost(np.ones(self.grid.shape)), self.terrain_model, vehicle
        )
        lethal, extra = obstacle_layers(base, self.obstacles, self.field)
        cost = base.cost + extra
        cost[lethal] = np.inf
        terrain_ro = np.array(base.cost)
        terrain_ro.flags.writeable = False
        extra.flags.writeable = False
        return dataclasses.replace(
            self, vehicle=vehicle, grid=base.with_cost(cost), terrain=terrain_ro, field_cost=extra
        )

    @cached_property
    def speed_model(self) -> SpeedModel:
        """See the class docstring (built from ``drive.speed`` on first access, then kept)."""
        from ..drive.options import validate_drive_section

        return validate_drive_section(self.drive, "drive")["speed"].model

    def __repr__(self) -> str:
        return (
            f"Scenario(name={self.name!r}, grid={self.grid!r}, start={self.start}, goal={self.goal}, "
            f"heading={self.heading:.4f}, obstacles={len(self.obstacles)}, method={self.planner.method!r})"
        )


def builtin_scenarios() -> list[str]:
    """Names accepted by :func:`load_scenario` besides file paths."""
    return list(BUILTIN_SCENARIOS)


# ---------------------------------------------------------------------- entry points
def is_scenario(name_or_path: str | os.PathLike[str]) -> bool:
    """Whether ``name_or_path`` is for :func:`load_scenario` rather than a map loader.

    True for a built-in name, a ``.yaml``/``.yml`` file that is not a ROS map_server map (those
    have an ``image`` key), and a missing path with a YAML suffix or none (so that
    :func:`load_scenario` reports it, listing the built-ins). False for other map files.
    """
    if isinstance(name_or_path, str) and name_or_path in BUILTIN_SCENARIOS:
        return True
    path = FsPath(os.fspath(name_or_path))
    is_yaml = path.suffix.lower() in (".yaml", ".yml")
    if _not_a_file(path) is not None:  # missing, a FIFO, a name too long: load_scenario says
        return is_yaml or path.suffix == ""
    if not is_yaml:
        return False
    import yaml

    try:
        data = yaml.load(
            path.read_text(encoding="utf-8"), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)
        )
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return True  # load_scenario reports the problem
    return not (isinstance(data, Mapping) and "image" in data)


def _not_a_file(path: FsPath) -> str | None:
    """Why ``path`` cannot be read as a file (``"missing"`` when it does not exist), or None.

    ``os.stat`` rather than ``Path.is_file``, which raises for a name too long for the file
    system; a FIFO or a device is refused, as opening it would block or never end.
    """
    import stat

    try:
        st = os.stat(path)
    except FileNotFoundError:
        return "missing"
    except (OSError, ValueError) as exc:  # ENAMETOOLONG, ENOTDIR, EACCES, an embedded NUL
        return f"cannot be read ({getattr(exc, 'strerror', None) or exc})"
    if stat.S_ISREG(st.st_mode):
        return None
    if stat.S_ISDIR(st.st_mode):
        return "is a directory"
    return "is a FIFO (named pipe)" if stat.S_ISFIFO(st.st_mode) else "is not a regular file"


def from_map(
    grid: GridMap,
    *,
    start: PointLike,
    goal: PointLike,
    heading: float = 0.0,
    goal_heading: float | None = None,
    vehicle: Vehicle | None = None,
    planner: PlannerConfig | None = None,
    name: str = "map",
    source: str | None = None,
) -> Scenario:
    """A :class:`Scenario` around an already-loaded map (no obstacles beyond its lethal cells).

    ``heading`` and ``goal_heading`` are yaw in radians.

    Raises
    ------
    OutOfBounds, StartBlocked, GoalBlocked
        For a start or goal off the map or in a lethal cell.
    """
    poses = []
    for what, xy, err in (("start", start, StartBlocked), ("goal", goal, GoalBlocked)):
        try:
            x, y = (float(v) for v in xy)
        except (TypeError, ValueError):
            raise InvalidParameter(
                f"{what}: must be a pair (x, y) in metres, got {format_value(xy)}"
            ) from None
        ix, iy = grid.world_to_cell(x, y, what=what)
        if grid.lethal[iy, ix]:
            raise err(blocked_message(grid, (x, y), what, cell=(ix, iy)))
        poses.append((x, y))
    yaw = check_finite("heading", heading)
    goal_yaw = None if goal_heading is None else check_finite("goal_heading", goal_heading)
    terrain = np.array(grid.cost)
    terrain.flags.writeable = False
    zero = np.zeros(grid.shape)
    zero.flags.writeable = False
    return Scenario(
        name=name,
        source=source if source is not None else name,
        grid=grid,
        start=poses[0],
        goal=poses[1],
        heading=_wrap(yaw),
        goal_heading=None if goal_yaw is None else _wrap(goal_yaw),
        vehicle=vehicle if vehicle is not None else Vehicle(),
        planner=planner if planner is not None else PlannerConfig(),
        obstacles=(),
        field=FieldOptions(),
        terrain=terrain,
        field_cost=zero,
    )


def _wrap(angle: float) -> float:
    """Angle in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def load_scenario(name_or_path: str | os.PathLike[str]) -> Scenario:
    """Load a built-in scenario by name (``"seed-field"``...) or a scenario YAML file.

    Raises
    ------
    ScenarioError
        Unknown name or missing file (listing the built-ins), unparsable YAML, or a field that
        fails validation (naming its YAML path); start or goal off the map or in an obstacle.
    """
    import yaml

    if isinstance(name_or_path, str) and name_or_path in BUILTIN_SCENARIOS:
        text = (
            resources.files(__package__)
            .joinpath(f"{name_or_path}.yaml")
            .read_text(encoding="utf-8")
        )
        source, name, base_dir = name_or_path, name_or_path, None
    else:
        try:
            path = FsPath(os.fspath(name_or_path))
        except TypeError:
            raise ScenarioError(
                f"scenario: must be a built-in name or a path, got {type(name_or_path).__name__}"
            ) from None
        why = _not_a_file(path)
        if why == "missing":
            raise ScenarioError(
                f"scenario: {str(name_or_path)!r} is neither a built-in scenario "
                f"({', '.join(BUILTIN_SCENARIOS)}) nor an existing file"
            )
        if why is not None:
            from ..maps.io._common import shown

            raise ScenarioError(f"{shown(path)}: {why}, expected a scenario YAML file")
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError(f"{path}: cannot read the scenario file ({exc})") from None
        source, name, base_dir = str(path), path.stem, path.parent
    try:
        data = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(f"{source}: invalid YAML{where}: {problem}") from None
    if data is None:
        raise ScenarioError(f"{source}: the scenario file is empty")
    return scenario_from_dict(data, name=name, source=source, base_dir=base_dir)


def scenario_from_dict(
    data: Any,
    *,
    name: str = "scenario",
    source: str = "<scenario>",
    base_dir: str | os.PathLike[str] | None = None,
) -> Scenario:
    """Build a :class:`Scenario` from already-parsed YAML ``data`` (a mapping).

    ``base_dir`` resolves relative file names (terrain, class and obstacle files).
    """
    from .schema import validate_scenario

    spec = validate_scenario(data, source)
    base = FsPath(base_dir) if base_dir is not None else None
    try:
        return _build(spec, name=name, source=source, base_dir=base)
    except ScenarioError:
        raise
    except TerrapathError as exc:
        raise ScenarioError(f"{source}: {exc}") from None


# ---------------------------------------------------------------------- building
def _resolve(base_dir: FsPath | None, file: str, what: str, source: str) -> FsPath:
    path = FsPath(file)
    if not path.is_absolute():
        if base_dir is None:
            raise ScenarioError(
                f"{source}: {what}: relative file {file!r} needs a scenario file location"
            )
        path = base_dir / path
    if not path.is_file():
        raise ScenarioError(f"{source}: {what}: no such file {str(path)!r}")
    return path


def _cells(resolution_m: float, metres: float, what: str, source: str) -> int:
    # A 1-cell map converts units: GridMap is the only place metres become cells.
    n = GridMap(np.ones((1, 1)), resolution=resolution_m).metres_to_cells(metres)
    k = round(n)
    if k < 1 or abs(n - k) > 1e-6:
        raise ScenarioError(
            f"{source}: {what}: must be a whole number (>= 1) of cells of map.resolution_m "
            f"({resolution_m:g} m), got {metres:g} m"
        )
    return k


def _load_npy(path: FsPath, what: str, source: str) -> np.ndarray:
    """A ``.npy`` array of a scenario's file, its header checked first (no objects, the cell
    limit: :func:`terrapath.maps.io.npy.read_numpy`)."""
    from ..maps.io.npy import NumpyArchive, read_numpy

    try:
        arr = read_numpy(path, "a .npy array")
    except TerrapathError as exc:
        raise ScenarioError(f"{source}: {what}: {exc}") from None
    if isinstance(arr, NumpyArchive):
        arr.close()
        raise ScenarioError(f"{source}: {what}: {path} is an .npz archive, expected a .npy array")
    return arr


def _load_class_array(path: FsPath, source: str) -> np.ndarray:
    if path.suffix == ".npy":
        return _load_npy(path, "map.terrain.classes.file", source)
    try:
        rows = [
            ln.replace(",", " ").split() for ln in path.read_text(encoding="utf-8").splitlines()
        ]
        rows = [r for r in rows if r and not r[0].startswith("#")]
        arr = np.array(rows, dtype=str)
    except (OSError, ValueError) as exc:
        raise ScenarioError(
            f"{source}: map.terrain.classes.file: cannot read {str(path)!r} ({exc})"
        ) from None
    try:
        return arr.astype(np.int64)
    except ValueError:
        return arr


def _terrain(
    m: MapModel, base_dir: FsPath | None, source: str
) -> tuple[np.ndarray, float, tuple[float, float]]:
    """Terrain cost array, resolution and origin from the ``map`` section."""
    res = m.resolution_m
    origin = (0.0, 0.0) if m.origin_m is None else (m.origin_m[0], m.origin_m[1])
    t = m.terrain
    if t.file is not None:
        from ..maps.io import load_map

        loaded = load_map(_resolve(base_dir, t.file, "map.terrain.file", source))
        cost = np.array(loaded.cost, dtype=np.float64)
        # Geometry given in the scenario wins over the file's (a .npy file has none).
        if "resolution_m" not in m.model_fields_set:
            res = loaded.resolution
        if m.origin_m is None:
            origin = loaded.origin
    elif t.classes is not None:
        c = t.classes
        if c.file is not None:
            classes = _load_class_array(
                _resolve(base_dir, c.file, "map.terrain.classes.file", source), source
            )
        else:
            rows = c.array or []
            if len({len(r) for r in rows}) != 1:
                raise ScenarioError(
                    f"{source}: map.terrain.classes.array: rows must all have the same length"
                )
            classes = np.array(
                rows, dtype=object if any(isinstance(v, str) for r in rows for v in r) else np.int64
            )
        try:
            cost = (
                terrain_from_classes(classes, c.table)
                if c.table is not None
                else terrain_from_classes(classes)
            )
        except TerrapathError as exc:
            raise ScenarioError(f"{source}: map.terrain.classes: {exc}") from None
    else:
        assert m.size_m is not None  # checked by the schema
        # 100 km at 0.5 m, or 100 m at 1e-9 m: refused before the terrain is allocated (and
        # before the whole-number check, which 100 / 1e-9 fails by rounding)
        unit = GridMap(np.ones((1, 1)), resolution=res)
        approx = [max(1, round(unit.metres_to_cells(v))) for v in (m.size_m[1], m.size_m[0])]
        check_cells(
            *approx, field="map.size_m / map.resolution_m", source=source, error=ScenarioError
        )
        shape = (
            _cells(res, m.size_m[1], "map.size_m[1]", source),
            _cells(res, m.size_m[0], "map.size_m[0]", source),
        )
        if t.uniform is not None:
            cost = uniform_terrain(shape, t.uniform)
        else:
            r = t.random
            assert r is not None
            cost = random_terrain(
                shape,
                r.low,
                r.high,
                r.seed,
                smooth_m=r.smooth_m,
                resolution_m=res,
                integer=r.integer,
            )
        return cost, res, origin
    if m.size_m is not None:
        want = GridMap(cost, resolution=res).size_m
        if any(abs(a - b) > 1e-6 for a, b in zip(want, m.size_m, strict=True)):
            raise ScenarioError(
                f"{source}: map.size_m: {list(m.size_m)} does not match the terrain's {list(want)} m"
            )
    return cost, res, origin


def _obstacle(entry: Any, where: Name) -> Obstacle:
    """An :class:`Obstacle` from a validated shape model."""
    try:
        if entry.shape == "polygon":
            return PolygonObstacle(tuple(tuple(p) for p in entry.points))
        c = tuple(entry.center)
        if entry.shape in ("circle", "ellipse"):
            return EllipseObstacle(c, entry.radius, entry.ratio)
        if entry.shape == "rectangle":
            return RectangleObstacle(c, entry.size, entry.ratio)
        if entry.shape == "line":
            return LineObstacle(c, entry.half_length, entry.orientation)
        return PointObstacle(c)  # shape "point"
    except TerrapathError as exc:
        # The shape's errors are rooted at its name (``ellipse.radius``): re-root them at ``where``.
        raise exc.at(*as_path(where), *exc.path[1:]).recast(ScenarioError) from None


def obstacle_from_mapping(entry: Mapping[str, Any], where: str = "obstacle") -> Obstacle:
    """An :class:`Obstacle` from a plain shape mapping (``{"shape": "circle", ...}``), validated
    with the scenario schema; errors name ``where`` (e.g. ``moving_obstacles[0].radius``)."""
    from pydantic import TypeAdapter, ValidationError

    from .schema import ObstacleModel, format_validation_error

    try:
        model = TypeAdapter(ObstacleModel).validate_python(dict(entry))
    except ValidationError as exc:
        raise ScenarioError(format_validation_error(exc, where)) from None
    return _obstacle(model, where)


def _obstacles(
    section: Any, key: str, base_dir: FsPath | None, source: str
) -> tuple[Obstacle, ...]:
    from .schema import ObstacleCsvModel

    if isinstance(section, ObstacleCsvModel):
        return tuple(load_obstacle_csv(_resolve(base_dir, section.csv, f"{key}.csv", source)))
    out = []
    for i, entry in enumerate(section):
        try:
            out.append(_obstacle(entry, (key, i)))
        except ScenarioError as exc:
            raise exc.recast(ScenarioError, source=source) from None
    return tuple(out)


def _check_pose(
    grid: GridMap,
    lethal: np.ndarray,
    obstacles: tuple[Obstacle, ...],
    xy: PointLike,
    what: str,
    source: str,
) -> tuple[float, float]:
    x, y = float(xy[0]), float(xy[1])
    try:
        ix, iy = grid.world_to_cell(x, y, what=what)
    except TerrapathError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    if lethal[iy, ix]:
        hits = [i for i, ob in enumerate(obstacles) if ob.rasterize(grid)[iy, ix]]
        by = f" (obstacles[{hits[0]}], {obstacles[hits[0]].shape})" if hits else " (the terrain)"
        msg = blocked_message(grid, (x, y), what, cell=(ix, iy), note=by, lethal=lethal)
        raise ScenarioError(f"{source}: {msg}")
    return x, y


def _class_number(value: Any) -> int:
    from ..maps.traversability import TERRAIN_CLASSES

    if isinstance(value, str):
        return next(k for k, v in TERRAIN_CLASSES.items() if v == value)
    return int(value)


def _relief(spec: ScenarioModel, base: GridMap, base_dir: FsPath | None, source: str) -> GridMap:
    """The ``elevation`` and ``classes`` sections as layers, and ``tp.terrain_grid``'s cost."""
    from ..maps import relief
    from ..maps.traversability import TerrainModel, terrain_grid

    e, c = spec.elevation, spec.classes
    if e is None:
        raise ScenarioError(
            f"{source}: classes: needs an elevation section (elevation: {{base_m: 0}} for flat ground)"
        )
    if "terrain" in spec.map.model_fields_set:
        raise ScenarioError(
            f"{source}: map.terrain: cannot be combined with an elevation section, whose terrain "
            "model derives the cost (set elevation.model.base_cost or classes instead)"
        )
    z = np.full(base.shape, float(e.base_m))
    if e.file is not None:
        path = _resolve(base_dir, e.file, "elevation.file", source)
        arr = _load_npy(path, "elevation.file", source)
        if getattr(arr, "shape", None) != base.shape:
            raise ScenarioError(
                f"{source}: elevation.file: must hold an array of the map's shape {base.shape}, "
                f"got {getattr(arr, 'shape', None)}"
            )
        z = z + np.asarray(arr, dtype=np.float64)
    for i, f in enumerate(e.features):
        try:
            if f.kind == "plane":
                z = z + relief.plane(base, f.gradient or (0.0, 0.0), f.at or base.origin)
            elif f.kind == "hill":
                z = z + relief.hill(
                    base,
                    f.center or (0.0, 0.0),
                    float(f.height_m),  # type: ignore[arg-type]
                    float(f.radius_m or 1.0),
                    top_radius_m=f.top_radius_m or 0.0,
                    profile=f.profile or "cone",
                )
            else:
                z = z + relief.ridge(
                    base,
                    f.points or [],
                    f.height_m if f.height_m is not None else 0.0,
                    float(f.half_width_m or 1.0),
                    profile=f.profile or "gaussian",
                )
        except TerrapathError as exc:
            raise exc.at("elevation", "features", i, *exc.path).recast(
                ScenarioError, source=source
            ) from None
    if e.smooth_m is not None:
        z = relief.smooth(base, z, e.smooth_m)
    layers: dict[str, Any] = {"elevation": z}
    if c is not None:
        classes = np.full(base.shape, _class_number(c.default), dtype=np.int64)
        x, y = relief.cell_centres(base)
        for region in c.regions:
            if region.rectangle is not None:
                x0, y0, x1, y1 = region.rectangle
                inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
            elif region.circle is not None:
                cx, cy = region.circle.center
                inside = np.hypot(x - cx, y - cy) <= region.circle.radius
            else:
                inside = _in_polygon(x, y, region.polygon or [])
            classes[inside] = _class_number(region.class_)
        layers["terrain_class"] = classes
    try:
        model = TerrainModel(**(e.model or {}))
    except TypeError as exc:
        raise ScenarioError(f"{source}: elevation.model: {exc}") from None
    except TerrapathError as exc:
        raise exc.at("elevation", "model", *exc.path).recast(ScenarioError, source=source) from None
    vehicle = spec.vehicle.build()  # a preset and/or Vehicle fields
    return terrain_grid(base.with_layers(**layers), model, vehicle)


def _in_polygon(x: np.ndarray, y: np.ndarray, points: Any) -> np.ndarray:
    """Whether each point lies inside the polygon (crossing-number rule, vectorised)."""
    inside = np.zeros(x.shape, dtype=bool)
    pts = [(float(p[0]), float(p[1])) for p in points]
    for (x0, y0), (x1, y1) in zip(pts, pts[1:] + pts[:1], strict=True):
        if y0 == y1:
            continue
        crosses = (y0 > y) != (y1 > y)
        xs = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (x < xs)
    return inside


def _build(spec: ScenarioModel, *, name: str, source: str, base_dir: FsPath | None) -> Scenario:
    terrain, res, origin = _terrain(spec.map, base_dir, source)
    base = GridMap(terrain, resolution=res, origin=origin)
    if spec.elevation is not None or spec.classes is not None:
        base = _relief(spec, base, base_dir, source)
    obstacles = _obstacles(spec.obstacles, "obstacles", base_dir, source)
    hidden = _obstacles(spec.hidden_obstacles, "hidden_obstacles", base_dir, source)
    f = spec.field
    field_opts = FieldOptions(
        max_cost=f.max_cost, extent=f.extent, profile=f.profile, decay_per_m=f.decay_per_m
    )
    lethal, extra = obstacle_layers(base, obstacles, field_opts)
    cost = base.cost + extra
    cost[lethal] = np.inf
    grid = base.with_cost(cost)
    all_lethal = grid.lethal
    start = _check_pose(grid, all_lethal, obstacles, (spec.start.x, spec.start.y), "start", source)
    goal = _check_pose(grid, all_lethal, obstacles, (spec.goal.x, spec.goal.y), "goal", source)
    heading = spec.start.yaw()
    vehicle = spec.vehicle.build()  # a preset and/or Vehicle fields
    planner = PlannerConfig(spec.planner.method, MappingProxyType(spec.planner.options))
    terrain_ro = np.array(base.cost)
    terrain_ro.flags.writeable = False
    extra.flags.writeable = False
    return Scenario(
        name=name,
        source=source,
        grid=grid,
        start=start,
        goal=goal,
        heading=0.0 if heading is None else heading,
        goal_heading=spec.goal.yaw(),
        vehicle=vehicle,
        planner=planner,
        obstacles=obstacles,
        field=field_opts,
        terrain=terrain_ro,
        field_cost=extra,
        hidden_obstacles=hidden,
        moving_obstacles=tuple(MappingProxyType(m.model_dump()) for m in spec.moving_obstacles),
        drive=None if spec.drive is None else MappingProxyType(dict(spec.drive)),
        terrain_model=_terrain_model(spec),
    )


def _terrain_model(spec: ScenarioModel) -> TerrainModel | None:
    """The ``elevation.model`` as a TerrainModel (checked by :func:`_relief` already)."""
    if spec.elevation is None:
        return None
    from ..maps.traversability import TerrainModel

    return TerrainModel(**(spec.elevation.model or {}))


# ---------------------------------------------------------------------- the report's CSV array
def load_obstacle_csv(path: str | os.PathLike[str]) -> list[Obstacle]:
    """Obstacles from the report's array as CSV: rows ``x, y, size, ratio, shape`` (metres).

    ``shape`` is the report's code: 0 point (size and ratio ignored), 1 rectangle (half-height
    ``size``, half-width ``size * ratio``), 2 circle/ellipse (radius ``size``, x:y ``ratio``),
    3 line (half-length ``size``; ``ratio`` 0 horizontal, >= 1 vertical). Blank lines, ``#``
    comments and one header line are skipped.

    Raises
    ------
    ScenarioError
        Missing file, wrong column count, bad number or shape code, naming ``file:line``.
    """
    p = FsPath(os.fspath(path))
    why = _not_a_file(p)
    if why is not None and why != "missing":  # a FIFO would block read_text
        raise ScenarioError(f"{p}: {why}, expected an obstacle CSV file")
    try:
        lines = p.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{p}: cannot read the obstacle CSV ({exc})") from None
    out: list[Obstacle] = []
    seen_data = False
    for lineno, raw in enumerate(lines, start=1):
        text = raw.split("#", 1)[0].strip()
        if not text:
            continue
        cols = [c.strip() for c in text.split(",")]
        where = f"{p}:{lineno}"
        try:
            values = [float(c) for c in cols]
        except ValueError:
            if not seen_data and not out:
                seen_data = True  # a header line
                continue
            raise ScenarioError(
                f"{where}: expected numbers x, y, size, ratio, shape; got {text!r}"
            ) from None
        seen_data = True
        if len(values) != 5:
            raise ScenarioError(
                f"{where}: expected 5 columns x, y, size, ratio, shape; got {len(values)}"
            )
        x, y, size, ratio, code = values
        if not all(math.isfinite(v) for v in values):
            raise ScenarioError(f"{where}: values must be finite, got {text!r}")
        if code not in REPORT_SHAPE_CODES:
            raise ScenarioError(
                f"{where}: shape: must be 0 (point), 1 (rectangle), 2 (circle) or 3 (line), got {code:g}"
            )
        try:
            kind = REPORT_SHAPE_CODES[int(code)]
            if kind == "point":
                out.append(PointObstacle((x, y)))
            elif kind == "rectangle":
                out.append(RectangleObstacle((x, y), size, ratio))
            elif kind == "circle":
                out.append(EllipseObstacle((x, y), size, ratio))
            else:
                if ratio == 0:
                    orientation = "horizontal"
                elif ratio >= 1:
                    orientation = "vertical"
                else:
                    raise ScenarioError(
                        f"{where}: ratio: a line needs 0 (horizontal) or >= 1 (vertical), got {ratio:g}"
                    )
                out.append(LineObstacle((x, y), size, orientation))
        except ScenarioError:
            raise
        except TerrapathError as exc:
            raise ScenarioError(f"{where}: {exc}") from None
    return out
