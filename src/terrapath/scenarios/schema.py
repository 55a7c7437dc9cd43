"""The scenario file schema (docs/conventions.md, Scenario files), as pydantic v2 models.

Every model forbids unknown keys, numbers are strict (``true`` or ``"5"`` is not a number) and
must be finite; a number in exponent notation is accepted although PyYAML (YAML 1.1) reads
``1e-1`` as a string (:func:`terrapath.config.yaml_number`). Only ``planner`` takes extra keys: they are the method's options, checked later
by ``tp.plan`` against the method's options dataclass.

:func:`validate_scenario` returns the validated :class:`ScenarioModel` or raises
:class:`~terrapath.errors.ScenarioError` with one line naming the YAML path of each bad field,
e.g. ``seed.yaml: obstacles[3].radius: must be > 0, got -2``.
"""

from __future__ import annotations

import math
import types
import typing
from collections.abc import Mapping
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Strict,
    Tag,
    ValidationError,
    create_model,
    field_validator,
    model_validator,
)

from ..config import yaml_number
from ..errors import ScenarioError, TerrapathError

__all__ = [
    "ClassesModel",
    "ElevationModel",
    "FieldModel",
    "GoalModel",
    "MapModel",
    "ObstacleModel",
    "PlannerModel",
    "ScenarioModel",
    "StartModel",
    "TerrainModel",
    "VehicleModel",
    "validate_scenario",
]

#: YAML 1.1 reads ``1e-1`` as a string: such a string is the number (before the strict check).
_YamlNumber = BeforeValidator(yaml_number)
Num = Annotated[float, Strict(), _YamlNumber]
Pos = Annotated[float, Strict(), Field(gt=0), _YamlNumber]
NonNeg = Annotated[float, Strict(), Field(ge=0), _YamlNumber]
Int = Annotated[int, Strict()]
XY = Annotated[list[Num], Field(min_length=2, max_length=2)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _given(model: BaseModel, names: tuple[str, ...]) -> list[str]:
    return [n for n in names if n in model.model_fields_set and getattr(model, n) is not None]


# ---------------------------------------------------------------------- map and terrain
class RandomTerrainModel(_Model):
    """``{random: {low, high, seed, smooth_m?, integer?}}``: see ``maps.terrain.random_terrain``."""

    low: Pos = 1.0
    high: Pos = 3.0
    seed: Annotated[Int, Field(ge=0)] | None = None
    smooth_m: NonNeg | None = None
    integer: Annotated[bool, Strict()] = False

    @model_validator(mode="after")
    def _range(self) -> RandomTerrainModel:
        if self.high < self.low:
            raise ValueError(f"high must be >= low ({self.low:g}), got {self.high:g}")
        return self


ClassCost = Annotated[float, Strict(), Field(gt=0, allow_inf_nan=True), _YamlNumber]


class ClassesTerrainModel(_Model):
    """``{classes: {file | array, table?}}``: class ids or names and a cost per class.

    ``array`` rows run south to north (row 0 is the south edge, as every terrapath array);
    ``file`` is a ``.npy`` or a comma/space separated text file, relative to the YAML file;
    ``table`` defaults to the report's (tarmac 5, grass 10, gravel 15).
    """

    file: str | None = None
    array: Annotated[list[list[Int | str]], Field(min_length=1)] | None = None
    table: dict[Int | str, ClassCost] | None = None

    @model_validator(mode="after")
    def _one_source(self) -> ClassesTerrainModel:
        if len(_given(self, ("file", "array"))) != 1:
            raise ValueError("must give exactly one of 'file' or 'array'")
        return self


class TerrainModel(_Model):
    """Exactly one of ``random``, ``uniform``, ``file`` or ``classes``."""

    random: RandomTerrainModel | None = None
    uniform: Pos | None = None
    file: str | None = None
    classes: ClassesTerrainModel | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> TerrainModel:
        kinds = _given(self, ("random", "uniform", "file", "classes"))
        if len(kinds) != 1:
            got = ", ".join(kinds) if kinds else "none"
            raise ValueError(f"must have exactly one of random, uniform, file, classes; got {got}")
        return self


class MapModel(_Model):
    """``map:``; ``size_m`` is required unless the terrain comes from a file or class array."""

    size_m: Annotated[list[Pos], Field(min_length=2, max_length=2)] | None = None
    resolution_m: Pos = 1.0
    origin_m: XY | None = None
    terrain: TerrainModel = TerrainModel(uniform=1.0)

    @model_validator(mode="after")
    def _needs_size(self) -> MapModel:
        t = self.terrain
        if self.size_m is None and (t.random is not None or t.uniform is not None):
            raise ValueError("size_m is required for random or uniform terrain")
        return self


# ---------------------------------------------------------------------- elevation and classes
#: The keys each relief feature takes (besides ``kind``), required and optional.
_FEATURE_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "plane": (("gradient",), ("at",)),
    "hill": (("center", "height_m", "radius_m"), ("top_radius_m", "profile")),
    "ridge": (("points", "height_m", "half_width_m"), ("profile",)),
}


class ReliefFeatureModel(_Model):
    """One ``elevation.features`` entry: ``kind`` plane, hill or ridge (``maps.relief``)."""

    kind: Literal["plane", "hill", "ridge"]
    gradient: XY | None = None
    at: XY | None = None
    center: XY | None = None
    height_m: Num | Annotated[list[Num], Field(min_length=2)] | None = None
    radius_m: Pos | None = None
    top_radius_m: NonNeg | None = None
    profile: Literal["cone", "gaussian"] | None = None
    points: Annotated[list[XY], Field(min_length=2)] | None = None
    half_width_m: Pos | None = None

    @model_validator(mode="after")
    def _keys(self) -> ReliefFeatureModel:
        required, optional = _FEATURE_KEYS[self.kind]
        given = set(_given(self, tuple(type(self).model_fields))) - {"kind"}
        missing = [k for k in required if k not in given]
        if missing:
            raise ValueError(
                f"a {self.kind} needs {', '.join(required)}; missing {', '.join(missing)}"
            )
        extra = sorted(given - set(required) - set(optional))
        if extra:
            raise ValueError(
                f"a {self.kind} takes {', '.join(required + optional)}; got {', '.join(extra)}"
            )
        if self.kind == "hill" and isinstance(self.height_m, list):
            raise ValueError("a hill's height_m is one number")
        if self.kind == "ridge" and isinstance(self.height_m, list):
            assert self.points is not None
            if len(self.height_m) != len(self.points):
                raise ValueError(
                    f"height_m: must be one number or one per point ({len(self.points)}), "
                    f"got {len(self.height_m)}"
                )
        return self


class ElevationModel(_Model):
    """``elevation:``: a DEM for the map, in metres (row 0 south).

    ``base_m`` plus the sum of the relief ``features`` (and of a ``file``: a ``.npy`` array of
    the map's shape, relative to the YAML), optionally smoothed (``smooth_m``, a Gaussian's
    standard deviation); ``model`` holds :class:`terrapath.TerrainModel` options. The map's
    cost is then ``tp.terrain_grid``'s.
    """

    base_m: Num = 0.0
    features: list[ReliefFeatureModel] = []
    file: str | None = None
    smooth_m: Pos | None = None
    model: dict[str, Any] | None = None


ClassName = Annotated[int, Strict()] | Literal["unclassified", "tarmac", "grass", "gravel"]


class CircleRegionModel(_Model):
    center: XY
    radius: Pos


class ClassRegionModel(_Model):
    """One ``classes.regions`` entry: a class and exactly one of rectangle, polygon, circle."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, allow_inf_nan=False, populate_by_name=True
    )

    class_: ClassName = Field(alias="class")
    rectangle: Annotated[list[Num], Field(min_length=4, max_length=4)] | None = None
    polygon: Annotated[list[XY], Field(min_length=3)] | None = None
    circle: CircleRegionModel | None = None

    @model_validator(mode="after")
    def _one_shape(self) -> ClassRegionModel:
        shapes = _given(self, ("rectangle", "polygon", "circle"))
        if len(shapes) != 1:
            raise ValueError("must give exactly one of rectangle, polygon, circle")
        if self.rectangle is not None:
            x0, y0, x1, y1 = self.rectangle
            if not (x1 > x0 and y1 > y0):
                raise ValueError(
                    f"rectangle: must be [xmin, ymin, xmax, ymax] with max > min, got {self.rectangle}"
                )
        return self


class ClassesModel(_Model):
    """``classes:``: the ``terrain_class`` layer (1 tarmac, 2 grass, 3 gravel, 0 unclassified).

    Every cell starts as ``default``; each region in order sets the cells whose centre lies in
    it (later regions win).
    """

    default: ClassName = 0
    regions: list[ClassRegionModel] = []


# ---------------------------------------------------------------------- obstacles
class EllipseModel(_Model):
    shape: Literal["circle", "ellipse"]
    center: XY
    radius: Pos
    ratio: Pos = 1.0


class RectangleModel(_Model):
    shape: Literal["rectangle"]
    center: XY
    size: Pos
    ratio: Pos = 1.0


class LineModel(_Model):
    shape: Literal["line"]
    center: XY
    half_length: Pos
    orientation: Literal["horizontal", "vertical"] = "horizontal"


class PointModel(_Model):
    shape: Literal["point"]
    center: XY


class PolygonModel(_Model):
    shape: Literal["polygon"]
    points: Annotated[list[XY], Field(min_length=3)]


_SHAPE_MODELS = (EllipseModel, RectangleModel, LineModel, PointModel, PolygonModel)
SHAPE_NAMES = ("circle", "ellipse", "rectangle", "line", "point", "polygon")

# mypy cannot build a Union from a tuple (its members are listed once, in _SHAPE_MODELS).
ObstacleModel = Annotated[Union[_SHAPE_MODELS], Field(discriminator="shape")]  # type: ignore[valid-type]  # noqa: UP007


class _MovingMixin(_Model):
    """Motion of a ``moving_obstacles`` entry: ``velocity_mps`` or ``waypoints`` + ``speed_mps``."""

    velocity_mps: XY | None = None
    waypoints: Annotated[list[XY], Field(min_length=1)] | None = None
    speed_mps: Pos | None = None
    loop: Annotated[bool, Strict()] = False

    @model_validator(mode="after")
    def _one_motion(self) -> _MovingMixin:
        if (self.velocity_mps is None) == (self.waypoints is None):
            raise ValueError("give exactly one of velocity_mps or waypoints")
        if self.waypoints is not None and self.speed_mps is None:
            raise ValueError("speed_mps is required with waypoints")
        if self.velocity_mps is not None and (self.speed_mps is not None or self.loop):
            raise ValueError("speed_mps and loop go with waypoints, not velocity_mps")
        return self


_MOVING_MODELS = tuple(
    create_model(f"Moving{m.__name__}", __base__=(m, _MovingMixin)) for m in _SHAPE_MODELS
)
if TYPE_CHECKING:
    # mypy cannot build a Union from a tuple made at run time; every member is a _MovingMixin.
    MovingObstacleModel = _MovingMixin
else:
    MovingObstacleModel = Annotated[Union[_MOVING_MODELS], Field(discriminator="shape")]  # noqa: UP007


class ObstacleCsvModel(_Model):
    """``obstacles: {csv: file.csv}``: the report's obstacle array (see ``load_obstacle_csv``)."""

    csv: str


def _list_or_csv(value: Any) -> str:
    return "csv" if isinstance(value, Mapping) else "list"


Obstacles = Annotated[
    Annotated[list[ObstacleModel], Tag("list")] | Annotated[ObstacleCsvModel, Tag("csv")],
    Discriminator(_list_or_csv),
]


class FieldModel(_Model):
    """``field: {max_cost, extent, profile, decay_per_m}``: see ``maps.obstacles.FieldOptions``."""

    max_cost: NonNeg = 25.0
    extent: Any = None
    profile: Literal["linear", "exponential"] = "linear"
    decay_per_m: Pos = 3.0

    @field_validator("extent")
    @classmethod
    def _extent(cls, value: Any) -> Any:
        if value is None:
            return None
        if isinstance(value, Mapping):
            return {str(k): _fraction(f"{k}: ", v) for k, v in value.items()}
        return _fraction("", value)


def _fraction(what: str, value: Any) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not ok or not math.isfinite(value) or value < 0:
        raise ValueError(
            f"{what}must be a number >= 0 (or a mapping shape -> number), got {value!r}"
        )
    return float(value)


# ---------------------------------------------------------------------- poses, vehicle, planner
class _PoseModel(_Model):
    x: Num
    y: Num
    heading_deg: Num | None = None
    heading: Num | None = None
    bearing_deg: Num | None = None

    @model_validator(mode="after")
    def _one_heading(self) -> _PoseModel:
        forms = _given(self, ("heading_deg", "heading", "bearing_deg"))
        if len(forms) > 1:
            raise ValueError(
                f"give at most one of heading_deg, heading, bearing_deg; got {', '.join(forms)}"
            )
        return self

    def yaw(self) -> float | None:
        """Heading as REP-103 yaw (rad, CCW from +x) in [-pi, pi), or None when not given."""
        if self.heading is not None:
            a = self.heading
        elif self.heading_deg is not None:
            a = math.radians(self.heading_deg)
        elif self.bearing_deg is not None:  # nautical: 0 = north, clockwise
            a = math.pi / 2.0 - math.radians(self.bearing_deg)
        else:
            return None
        return (a + math.pi) % (2.0 * math.pi) - math.pi


class StartModel(_PoseModel):
    """``start: {x, y, heading_deg | heading | bearing_deg}`` (heading 0 = east when absent)."""


class GoalModel(_PoseModel):
    """``goal: {x, y, heading_deg? | heading? | bearing_deg?}`` (any heading when absent)."""


class VehicleModel(_Model):
    """``vehicle:``, the fields of :class:`~terrapath.motion.vehicle.Vehicle` (defaults there),
    optionally on top of a named ``preset`` (:mod:`terrapath.motion.presets`); the section may
    also be the preset's name alone (``vehicle: turtlebot3``)."""

    preset: Annotated[str, Strict()] | None = None
    length_m: Pos | None = None
    width_m: Pos | None = None
    wheelbase_m: Pos | None = None
    max_steer_deg: Annotated[float, Strict(), Field(gt=0, lt=90)] | None = None
    rear_overhang_m: NonNeg | None = None
    speed_mps: Pos | None = None
    max_pitch_deg: Annotated[float, Strict(), Field(gt=0, lt=60)] | None = None
    max_roll_deg: Annotated[float, Strict(), Field(gt=0, lt=60)] | None = None
    lateral_accel_mps2: Pos | None = None
    accel_mps2: Pos | None = None
    decel_mps2: Pos | None = None

    @field_validator("preset")
    @classmethod
    def _preset(cls, value: str | None) -> str | None:
        from ..motion.presets import vehicle_preset

        if value is not None:
            try:
                vehicle_preset(value)
            except TerrapathError as exc:
                raise ValueError(exc.problem) from None
        return value

    def build(self) -> Any:
        """The :class:`~terrapath.motion.vehicle.Vehicle` of this section."""
        from ..motion.presets import vehicle_from_spec

        return vehicle_from_spec(self.model_dump(exclude_none=True), "vehicle")


class PlannerModel(BaseModel):
    """``planner: {method, ...options}``; extra keys are the method's options."""

    model_config = ConfigDict(extra="allow", frozen=True, allow_inf_nan=False)

    method: Annotated[str, Strict(), Field(min_length=1)] = "astar"

    @property
    def options(self) -> dict[str, Any]:
        return dict(self.model_extra or {})


class ScenarioModel(_Model):
    """The whole scenario file."""

    map: MapModel
    obstacles: Obstacles = []
    field: FieldModel = FieldModel()
    start: StartModel
    goal: GoalModel
    vehicle: VehicleModel = VehicleModel()
    planner: PlannerModel = PlannerModel()
    # Elevation (a DEM) and ground classes: the map's cost is then tp.terrain_grid's.
    elevation: ElevationModel | None = None
    classes: ClassesModel | None = None
    # Sections for the drive (re-planning around hidden and moving obstacles, driving).
    hidden_obstacles: Obstacles = []
    moving_obstacles: list[MovingObstacleModel] = []
    drive: dict[str, Any] | None = None

    @field_validator("vehicle", mode="before")
    @classmethod
    def _vehicle_name(cls, value: Any) -> Any:
        # ``vehicle: turtlebot3``: a preset's name alone (checked by VehicleModel.preset).
        return {"preset": value} if isinstance(value, str) else value

    @field_validator("drive")
    @classmethod
    def _drive(cls, value: Any) -> Any:
        # Key names and values are those of terrapath.drive.options (a light module).
        if value is not None:
            from ..drive.options import validate_drive_section

            # Errors name their path inside the section; an InvalidParameter is a ValueError, so
            # pydantic keeps it (``ctx["error"]``) and _message puts its path under ``drive``.
            validate_drive_section(value, ())
        return value


# ---------------------------------------------------------------------- errors
_TAGS = {"list", "csv", *SHAPE_NAMES}


def _strip(tp: Any) -> Any:
    """Unwrap Annotated / Optional layers of a type."""
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            tp = typing.get_args(tp)[0]
        elif origin in (Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(args) != 1:
                return tp
            tp = args[0]
        else:
            return tp


def _step(tp: Any, part: Any) -> Any:
    """The type found at ``part`` (a key, an index or a union tag) inside type ``tp``."""
    tp = _strip(tp)
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        info = tp.model_fields.get(part) if isinstance(part, str) else None
        return None if info is None else info.annotation
    origin = typing.get_origin(tp)
    if origin is list:
        return typing.get_args(tp)[0] if isinstance(part, int) else None
    if origin is dict:
        return typing.get_args(tp)[1]
    if origin in (Union, types.UnionType):
        for member in typing.get_args(tp):
            tags = [m.tag for m in getattr(member, "__metadata__", ()) if isinstance(m, Tag)]
            base = _strip(member)
            if (
                isinstance(base, type)
                and issubclass(base, BaseModel)
                and "shape" in base.model_fields
            ):
                tags += list(typing.get_args(base.model_fields["shape"].annotation))
            if part in tags:
                return member
    return None


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    tp: Any = ScenarioModel
    for part in loc:
        tp = _step(tp, part)
        if tp is None:
            return None
    tp = _strip(tp)
    return tp if isinstance(tp, type) and issubclass(tp, BaseModel) else None


def _clean_loc(loc: tuple[Any, ...]) -> list[Any]:
    """Drop the union tags pydantic inserts (``obstacles.list.3.circle.radius``)."""
    out: list[Any] = []
    for i, part in enumerate(loc):
        prev = loc[i - 1] if i else None
        if (
            isinstance(part, str)
            and part in _TAGS
            and ((isinstance(prev, str) and prev.endswith("obstacles")) or isinstance(prev, int))
        ):
            # A tag right after a list index or an obstacles key; a real key named like a tag
            # only exists as ``csv`` inside the csv form, which follows the tag ``csv``.
            if not (part == "csv" and prev == "csv"):
                continue
        out.append(part)
    return out


def _path(parts: list[Any]) -> str:
    s = ""
    for p in parts:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else str(p))
    return s or "<top level>"


def _message(err: Mapping[str, Any]) -> tuple[list[Any], str]:
    raw = tuple(err["loc"])
    loc = _clean_loc(raw)
    kind = err["type"]
    ctx = err.get("ctx") or {}
    got = err.get("input")
    if kind == "missing":
        return loc, "required key is missing"
    if kind == "extra_forbidden":
        model = _model_at(raw[:-1])
        expected = f"; expected one of {', '.join(model.model_fields)}" if model else ""
        return loc, f"unknown key{expected}"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        shapes = ", ".join(SHAPE_NAMES)
        if kind == "union_tag_not_found":
            return [*loc, "shape"], f"required key is missing; expected one of {shapes}"
        return [*loc, "shape"], f"unknown shape {ctx.get('tag')!r}; expected one of {shapes}"
    bounds = {
        "greater_than": ">",
        "greater_than_equal": ">=",
        "less_than": "<",
        "less_than_equal": "<=",
    }
    if kind in bounds:
        bound = next(iter(v for k, v in ctx.items() if k in ("gt", "ge", "lt", "le")), "")
        return loc, f"must be {bounds[kind]} {bound:g}, got {got!r}"
    simple = {
        "float_type": "must be a number",
        "float_parsing": "must be a number",
        "int_type": "must be an integer",
        "int_parsing": "must be an integer",
        "int_from_float": "must be an integer",
        "bool_type": "must be true or false",
        "string_type": "must be a string",
        "list_type": "must be a list",
        "dict_type": "must be a mapping",
        "model_type": "must be a mapping",
        "model_attributes_type": "must be a mapping",
        "finite_number": "must be a finite number",
    }
    if kind in simple:
        return loc, f"{simple[kind]}, got {got!r}"
    if kind == "too_short":
        return (
            loc,
            f"must have at least {ctx.get('min_length')} items, got {ctx.get('actual_length')}",
        )
    if kind == "too_long":
        return (
            loc,
            f"must have at most {ctx.get('max_length')} items, got {ctx.get('actual_length')}",
        )
    if kind == "literal_error":
        return loc, f"must be one of {ctx.get('expected')}, got {got!r}"
    if kind == "value_error":
        cause = ctx.get("error")
        if isinstance(cause, TerrapathError):
            return [*loc, *cause.path], cause.problem
        return loc, str(cause) if cause is not None else str(err["msg"])
    return loc, f"{err['msg']}, got {got!r}"


def format_validation_error(exc: ValidationError, source: str) -> str:
    """One line naming the YAML path of every failing field, prefixed by ``source``."""
    lines = []
    for err in exc.errors(include_url=False):
        loc, msg = _message(err)
        lines.append(f"{_path(loc)}: {msg}")
    shown = lines[:5]
    more = f" (and {len(lines) - 5} more)" if len(lines) > 5 else ""
    return f"{source}: " + "; ".join(shown) + more


def validate_scenario(data: Any, source: str = "<scenario>") -> ScenarioModel:
    """Validate parsed YAML ``data`` against :class:`ScenarioModel`.

    Raises
    ------
    ScenarioError
        ``"<source>: <yaml.path>: <what is wrong>"`` for every failing field.
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(
            f"{source}: a scenario must be a mapping of sections, got {type(data).__name__}"
        )
    try:
        return ScenarioModel.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(format_validation_error(exc, source)) from None
