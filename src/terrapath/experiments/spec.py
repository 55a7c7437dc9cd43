"""Sweep specs: what to vary, on which scenarios and methods, and what to measure (YAML).

A spec is validated whole before any run starts (pydantic v2 models with ``extra="forbid"``);
every error names the YAML path of the offending field, e.g.
``spec.yaml: params.heuristic_weight.values: must not be empty``::

    name: heuristic-weight
    scenarios: [seed-field, "4 random maps from seed 2012", {file: yard.yaml}]
    methods: [astar, field-dstar]
    params:                          # the grid: every combination of these values
      heuristic_weight: {values: [1, 2, 5, 10, 20]}
    fixed: {max_steer_deg: 22.5}     # set for every run
    method_params:                   # varied for one method only (other rows leave it blank)
      steering-lattice: {steering_weight: {values: [2, 15, 1000]}}
    measure: {runs: 3, drive: false} # timing repeats (median), and whether to drive
    seeds: [0]                       # drive seeds (obstacle roulette); one row per seed
    summary: {by: [method, heuristic_weight], metrics: [time_ms, length_m],
              best: {metric: time_ms, against: {method: astar}}}   # optional: who wins
    plot: {x: heuristic_weight, y: [time_ms, length_m], by: method}
    quick: {params: {heuristic_weight: {values: [1, 20]}}, scenarios: [seed-field]}

Parameters (``params`` and ``fixed`` share one namespace):

* a field of every listed method's options dataclass (``heuristic_weight``, ``delta``...), plus
  the aliases ``turn_penalty`` (the steering lattice's ``turn_penalty_per_rad``) and
  ``steering_weight`` (the report's division factor ``k``: ``turn_penalty_per_rad = 180 / (pi k)``,
  its equation 9);
* a :class:`~terrapath.motion.vehicle.Vehicle` field (``max_steer_deg``...);
* a map / scenario field: ``resolution_m`` (the report's node size; the scenario is rebuilt at
  that resolution), ``field_max_cost`` (peak obstacle-field cost), ``start_heading_deg``;
* a drive option: ``replanner``, or ``drive.<DriveOptions field>`` / ``drive.<group>.<field>``
  (``drive.sensor.range_m``); any drive parameter turns driving on;
* ``objective``: what every plan minimises, ``cost`` or ``time`` (``plan(objective=...)`` with the
  scenario's speed model). The simulated drive plans for cost only, so a spec that drives cannot
  vary or fix the objective to ``time``; ``profile_time_s`` (every row) is each path's drive time
  by its speed profile (:func:`terrapath.drive_time`), ``drive_time_s`` the simulated drive's.

``method_params`` holds parameters varied for one method only (its own options, e.g. the steering
lattice's ``steering_weight``): that method's runs are the product of ``params`` and its own
values, the other methods' runs leave the column blank. ``summary.best`` names a metric to
minimise and an ``against`` filter: the summary then reports, per scenario and over all of them,
the configuration with the least value and how much it beats the best configuration matching the
filter (:func:`terrapath.experiments.sweep.best_configurations`).

Every drive plans with the run's method throughout. Its re-planner is the spec's
``drive: {replanner: ...}`` (or a ``replanner`` parameter), by default each method's own default
(``incremental`` where the method has an incremental planner, else ``full``); a re-planner that
some listed method does not support is an error of the spec. Rows of a driving sweep hold a
``replanner`` and a ``drive_methods`` column (the planning methods that ran).

Scenarios: a built-in name, a scenario YAML path (relative to the spec file), ``{file: path}``, or
random fields like the report's workspace (100 x 100 m, random terrain, a dozen random obstacles of
its four shapes, start (10, 10), goal (90, 90)): ``"N random maps from seed S"`` or
``{random: {count: N, seed: S, obstacles: 12}}`` (see :func:`random_field_dicts`).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import re
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path as FsPath
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, Strict, ValidationError

from ..errors import InvalidParameter, ScenarioError, TerrapathError

__all__ = [
    "BUILTIN_SPECS",
    "DRIVE_METRICS",
    "PLAN_METRICS",
    "ScenarioSource",
    "SweepSpec",
    "builtin_specs",
    "load_spec",
    "random_field_dicts",
    "spec_from_dict",
]

#: Built-in specs (``experiments/specs/<name>.yaml``): the report's studies.
BUILTIN_SPECS = (
    "report-node-size",
    "report-heuristic-weight",
    "report-delta",
    "report-steering-weight",
    "report-methods",
    "fastest-path",
)

#: Metric columns of every run (units in the names); ``time_ms`` is the median of ``runs``.
PLAN_METRICS = (
    "time_ms",
    "length_m",
    "cost",
    "max_heading_change_deg",
    "min_clearance_m",
    "expansions",
    "profile_time_s",
)
#: Metric columns of a run that drives (``tp.drive``).
DRIVE_METRICS = (
    "drive_time_s",
    "distance_m",
    "replans",
    "collisions",
    "collisions_caused_by_others",
)

#: Map / scenario parameters and what they set in the scenario data.
MAP_PARAMS = {
    "resolution_m": ("map", "resolution_m"),
    "field_max_cost": ("field", "max_cost"),
    "start_heading_deg": ("start", "heading_deg"),
}
#: Planner parameter aliases: name -> (options field, conversion).
PLANNER_ALIASES: dict[str, tuple[str, Any]] = {
    "turn_penalty": ("turn_penalty_per_rad", float),
    "steering_weight": ("turn_penalty_per_rad", lambda k: 180.0 / (math.pi * float(k))),
}
#: Parameters of the query rather than of a method's options (``plan(objective=...)``).
PLAN_PARAMS = ("objective",)
_RANDOM_RE = re.compile(r"^\s*(\d+)\s+random\s+maps?\s+from\s+seed\s+(\d+)\s*$", re.IGNORECASE)


# ---------------------------------------------------------------------- the YAML models
class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


Scalar = Union[Annotated[bool, Strict()], Annotated[int, Strict()], Annotated[float, Strict()], str]  # noqa: UP007


class ParamModel(_Model):
    """``params.<name>: {values: [...]}`` (a bare list is accepted too)."""

    values: Annotated[list[Scalar], Field(min_length=1)]


class RandomMapsModel(_Model):
    """``{random: {count, seed, obstacles?, size_m?, resolution_m?}}``: the report's workspace."""

    count: Annotated[int, Strict(), Field(ge=1, le=1000)]
    seed: Annotated[int, Strict(), Field(ge=0)]
    obstacles: Annotated[int, Strict(), Field(ge=0, le=100)] = 12
    size_m: Annotated[float, Strict(), Field(ge=20)] = 100.0
    resolution_m: Annotated[float, Strict(), Field(gt=0)] = 1.0


class RandomRefModel(_Model):
    random: RandomMapsModel


class FileRefModel(_Model):
    file: Annotated[str, Field(min_length=1)]


ScenarioRef = Union[Annotated[str, Field(min_length=1)], FileRefModel, RandomRefModel]  # noqa: UP007


class MeasureModel(_Model):
    """``measure: {runs, drive}``: timed repeats per run (median reported) and driving."""

    runs: Annotated[int, Strict(), Field(ge=1, le=1000)] = 3
    drive: Annotated[bool, Strict()] = False


class BestModel(_Model):
    """``summary.best: {metric, against}``: the metric to minimise and the reference configurations."""

    metric: str
    against: dict[str, Scalar] = {}


class SummaryModel(_Model):
    """``summary: {by, metrics, baseline, best}``: group columns, metrics, an optional baseline
    method and an optional winner report."""

    by: list[str] | None = None
    metrics: list[str] | None = None
    baseline: str | None = None
    best: BestModel | None = None


ParamSpec = Union[ParamModel, Annotated[list[Scalar], Field(min_length=1)]]  # noqa: UP007


class PlotModel(_Model):
    """``plot: {x, y, by}``: metric(s) ``y`` against parameter ``x``, one line per ``by`` value."""

    x: str | None = None
    y: list[str] | None = None
    by: Literal["method", "scenario"] | None = None


class QuickModel(_Model):
    """``quick:``: replacements used by ``--quick`` / ``reduced=True`` (tests and smoke runs)."""

    scenarios: Annotated[list[ScenarioRef], Field(min_length=1)] | None = None
    methods: Annotated[list[str], Field(min_length=1)] | None = None
    params: dict[str, ParamModel | Annotated[list[Scalar], Field(min_length=1)]] | None = None
    method_params: dict[str, dict[str, ParamSpec]] | None = None
    seeds: Annotated[list[Annotated[int, Strict(), Field(ge=0)]], Field(min_length=1)] | None = None
    runs: Annotated[int, Strict(), Field(ge=1)] | None = None


class SweepModel(_Model):
    """The whole spec file."""

    name: str | None = None
    description: str | None = None
    scenarios: Annotated[list[ScenarioRef], Field(min_length=1)]
    methods: Annotated[list[str], Field(min_length=1)] | Literal["all"] | None = None
    method: str | None = None
    params: dict[str, ParamModel | Annotated[list[Scalar], Field(min_length=1)]] = {}
    method_params: dict[str, dict[str, ParamSpec]] = {}
    fixed: dict[str, Scalar] = {}
    measure: MeasureModel = MeasureModel()
    drive: dict[str, Any] = {}
    seeds: Annotated[list[Annotated[int, Strict(), Field(ge=0)]], Field(min_length=1)] = [0]
    summary: SummaryModel = SummaryModel()
    plot: PlotModel = PlotModel()
    quick: QuickModel | None = None


# ---------------------------------------------------------------------- validated spec
@dataclass(frozen=True)
class ScenarioSource:
    """A scenario as data, so that runs can rebuild it with other map or vehicle settings.

    Attributes
    ----------
    label : str
        Name in the results (built-in name, file stem, or ``random-<seed>-<i>``).
    data : mapping
        The scenario YAML as parsed (docs/conventions.md, Scenario files).
    base_dir : str or None
        Folder resolving relative file names inside ``data``.
    """

    label: str
    data: Mapping[str, Any]
    base_dir: str | None = None


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep (see the module docstring for the YAML form).

    Attributes
    ----------
    name, description, source : str
    scenarios : tuple of ScenarioSource
    methods : tuple of str
    params : tuple of (str, tuple)
        Varied parameters and their values, in spec order (the grid is their product).
    method_params : mapping str -> tuple of (str, tuple)
        Parameters varied for one method only: that method's grid is ``params`` times these.
    fixed : mapping
        Parameters set for every run.
    runs : int
        Timed repeats per run; ``time_ms`` is their median.
    drive : bool
        Whether each run also drives the path with ``tp.drive``.
    drive_options : mapping
        ``drive:`` section of the spec: keyword arguments of ``tp.drive`` for every run.
    seeds : tuple of int
    summary_by, summary_metrics : tuple of str
    baseline : str or None
    plot_x : str or None
    plot_y : tuple of str
    plot_by : str
    best_metric : str or None
        ``summary.best.metric``: report the configuration with its least value.
    best_against : mapping
        ``summary.best.against``: column -> value of the reference configurations.
    """

    name: str
    description: str
    source: str
    scenarios: tuple[ScenarioSource, ...]
    methods: tuple[str, ...]
    params: tuple[tuple[str, tuple[Any, ...]], ...]
    fixed: Mapping[str, Any]
    runs: int
    drive: bool
    drive_options: Mapping[str, Any]
    seeds: tuple[int, ...]
    summary_by: tuple[str, ...]
    summary_metrics: tuple[str, ...]
    baseline: str | None
    plot_x: str | None
    plot_y: tuple[str, ...]
    plot_by: str
    method_params: Mapping[str, tuple[tuple[str, tuple[Any, ...]], ...]] = dataclasses.field(
        default_factory=lambda: types.MappingProxyType({})
    )
    best_metric: str | None = None
    best_against: Mapping[str, Any] = dataclasses.field(
        default_factory=lambda: types.MappingProxyType({})
    )

    @property
    def param_names(self) -> tuple[str, ...]:
        """Every varied parameter: ``params``, then each method's own (first appearance)."""
        names = [n for n, _ in self.params]
        for own in self.method_params.values():
            names += [n for n, _ in own if n not in names]
        return tuple(names)

    def method_grid(self, method: str) -> tuple[tuple[str, tuple[Any, ...]], ...]:
        """The parameters ``method``'s runs vary: ``params``, then its ``method_params``."""
        return (*self.params, *self.method_params.get(method, ()))

    @property
    def n_runs(self) -> int:
        n = 0
        for method in self.methods:
            k = len(self.scenarios) * len(self.seeds)
            for _, values in self.method_grid(method):
                k *= len(values)
            n += k
        return n

    @property
    def metrics(self) -> tuple[str, ...]:
        """Metric columns of this sweep's rows."""
        return PLAN_METRICS + (("drive_outcome", *DRIVE_METRICS) if self.drive else ())


def builtin_specs() -> list[str]:
    """Names accepted by :func:`load_spec` besides file paths."""
    return list(BUILTIN_SPECS)


# ---------------------------------------------------------------------- error messages
def _strip(tp: Any) -> Any:
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            tp = typing.get_args(tp)[0]
        elif origin in (Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            models = [
                a for a in map(_strip, args) if isinstance(a, type) and issubclass(a, BaseModel)
            ]
            if len(args) == 1:
                tp = args[0]
            elif models:
                return models
            else:
                return tp
        else:
            return tp


def _fields_at(loc: tuple[Any, ...]) -> list[str] | None:
    """Field names of the model found at ``loc`` inside :class:`SweepModel` (for 'expected one of')."""
    tp: Any = SweepModel
    for part in loc:
        tp = _strip(tp)
        if isinstance(tp, list):  # a union of models: pick the member named by the tag or key
            tp = next((m for m in tp if m.__name__ == part), tp[0])
            if tp.__name__ == part:
                continue
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            info = tp.model_fields.get(part) if isinstance(part, str) else None
            if info is None:
                return None
            tp = info.annotation
            continue
        origin = typing.get_origin(tp)
        if origin is list and isinstance(part, int):
            tp = typing.get_args(tp)[0]
        elif origin is dict:
            tp = typing.get_args(tp)[1]
        else:
            return None
    tp = _strip(tp)
    if isinstance(tp, list):
        tp = tp[0]
    return list(tp.model_fields) if isinstance(tp, type) and issubclass(tp, BaseModel) else None


_UNION_TAGS = re.compile(r"^(str|list\[.*\]|[A-Z][A-Za-z]*Model|bool|int|float|function-.*)$")


def _yaml_path(loc: Sequence[Any]) -> str:
    s = ""
    for p in loc:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else str(p))
    return s or "<top level>"


def _problems(exc: ValidationError) -> dict[str, str]:
    """YAML path -> what is wrong there, for each path pydantic reports (first per path)."""
    seen: dict[str, str] = {}
    for err in exc.errors(include_url=False):
        raw = tuple(err["loc"])
        loc = [p for p in raw if not (isinstance(p, str) and _UNION_TAGS.match(p))]
        kind, ctx, got = err["type"], err.get("ctx") or {}, err.get("input")
        if kind == "missing":
            msg = "required key is missing"
        elif kind == "extra_forbidden":
            fields = _fields_at(
                tuple(p for p in raw[:-1] if not (isinstance(p, str) and _UNION_TAGS.match(p)))
            )
            msg = "unknown key" + (f"; expected one of {', '.join(fields)}" if fields else "")
        elif kind == "too_short" and ctx.get("actual_length") == 0:
            msg = "must not be empty"
        elif kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
            sym = {
                "greater_than": ">",
                "greater_than_equal": ">=",
                "less_than": "<",
                "less_than_equal": "<=",
            }[kind]
            bound = next((v for k, v in ctx.items() if k in ("gt", "ge", "lt", "le")), "")
            msg = f"must be {sym} {bound}, got {got!r}"
        elif kind.endswith("_type") or kind.endswith("_parsing"):
            what = kind.split("_")[0]
            msg = (
                f"must be {'a mapping' if what in ('dict', 'model') else 'a ' + what}, got {got!r}"
            )
        else:
            msg = f"{str(err['msg']).removeprefix('Value error, ')}, got {got!r}"
        key = _yaml_path(loc)
        # A union reports one error per member; keep the first (most specific) per path.
        seen.setdefault(key, msg)
    return seen


def _format(exc: ValidationError, source: str) -> str:
    lines = [f"{k}: {v}" for k, v in _problems(exc).items()]
    more = f" (and {len(lines) - 3} more)" if len(lines) > 3 else ""
    return f"{source}: " + "; ".join(lines[:3]) + more


# ---------------------------------------------------------------------- parameters
def _method_fields(method: str) -> set[str]:
    from ..search.registry import get_method

    return {f.name for f in dataclasses.fields(get_method(method).options_class()) if f.init}


def _vehicle_fields() -> list[str]:
    from ..motion.vehicle import Vehicle

    return [f.name for f in dataclasses.fields(Vehicle)]


def _drive_names() -> list[str]:
    from ..drive.options import OPTION_GROUPS, DriveOptions

    names = ["replanner"] + [f"drive.{f.name}" for f in dataclasses.fields(DriveOptions)]
    for group, cls in OPTION_GROUPS.items():
        names += [f"drive.{group}.{f.name}" for f in dataclasses.fields(cls)]
    return names


def param_kind(name: str, methods: Sequence[str]) -> str:
    """``"planner"``, ``"alias"``, ``"vehicle"``, ``"map"``, ``"drive"`` or ``"plan"``
    (``objective``); raises for unknown names."""
    if name in PLAN_PARAMS:
        return "plan"
    fields = [_method_fields(m) for m in methods]
    if all(name in f for f in fields):
        return "planner"
    if name in PLANNER_ALIASES and all(PLANNER_ALIASES[name][0] in f for f in fields):
        return "alias"
    if name in _vehicle_fields():
        return "vehicle"
    if name in MAP_PARAMS:
        return "map"
    if name in _drive_names():
        return "drive"
    lacking = [
        m
        for m, f in zip(methods, fields, strict=True)
        if name not in f and not (name in PLANNER_ALIASES and PLANNER_ALIASES[name][0] in f)
    ]
    if lacking and any(
        name in f or (name in PLANNER_ALIASES and PLANNER_ALIASES[name][0] in f) for f in fields
    ):
        raise InvalidParameter(
            f"unknown parameter for method {lacking[0]!r} (it is an option of other methods only); "
            f"sweep it in a spec of methods that all have it"
        )
    common = sorted(set.intersection(*fields)) if fields else []
    raise InvalidParameter(
        f"unknown parameter {name!r}; expected an option of {', '.join(methods)} ({', '.join(common)}"
        f"{', turn_penalty, steering_weight' if 'turn_penalty_per_rad' in common else ''}), a vehicle field "
        f"({', '.join(_vehicle_fields())}), a map field ({', '.join(MAP_PARAMS)}), objective, "
        f"replanner, or drive.<option> / drive.<group>.<option>"
    )


def split_params(values: Mapping[str, Any], methods: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Group parameter values by kind: ``{"planner": {...}, "vehicle": ..., "map": ..., "drive": ...,
    "plan": ...}`` (``plan``: keyword arguments of the query, ``objective``).

    Aliases are converted to their options field (``steering_weight`` -> ``turn_penalty_per_rad``);
    drive parameters become ``tp.drive`` keyword arguments (``drive.sensor.range_m`` ->
    ``{"sensor": {"range_m": ...}}``).
    """
    out: dict[str, dict[str, Any]] = {
        "planner": {},
        "vehicle": {},
        "map": {},
        "drive": {},
        "plan": {},
    }
    for name, value in values.items():
        kind = param_kind(name, methods)
        if kind == "alias":
            field, conv = PLANNER_ALIASES[name]
            try:
                out["planner"][field] = conv(value)
            except (TypeError, ValueError, ZeroDivisionError, OverflowError):
                want = "a number > 0" if name == "steering_weight" else "a number"
                raise InvalidParameter(f"{name}: must be {want}, got {value!r}") from None
        elif kind == "drive":
            parts = name.split(".")
            if len(parts) == 1:
                out["drive"][name] = value
            elif len(parts) == 2:
                out["drive"][parts[1]] = value
            else:
                out["drive"].setdefault(parts[1], {})[parts[2]] = value
        else:
            out[kind][name] = value
    return out


def check_param_values(
    name: str,
    kind: str,
    values: Sequence[Any],
    methods: Sequence[str],
    fixed_planner: Mapping[str, Any],
    where: str,
    source: str,
) -> None:
    """Check every value of one parameter now, so that a bad value fails before anything runs.

    ``kind`` is :func:`param_kind` of ``name``; a bad value raises :class:`ScenarioError` naming
    ``source``, ``where`` and the value's index.
    """
    from ..config import as_path, check_finite, check_positive, check_range, options_from
    from ..drive.options import validate_drive_section
    from ..search.registry import get_method

    for i, value in enumerate(values):
        try:
            if kind in ("planner", "alias"):
                opts = dict(fixed_planner)
                opts.update(split_params({name: value}, methods)["planner"])
                for m in methods:
                    options_from(get_method(m).options_class(), opts, f"method {m!r}")
            elif kind == "vehicle":
                from ..scenarios.schema import VehicleModel

                try:
                    VehicleModel.model_validate({name: value})
                except ValidationError as exc:
                    raise InvalidParameter(next(iter(_problems(exc).values()))) from None
            elif kind == "plan":
                from ..search.registry import OBJECTIVES

                if value not in OBJECTIVES:
                    raise InvalidParameter(
                        f"objective: must be one of {', '.join(OBJECTIVES)}, got {value!r}"
                    )
            elif kind == "map":
                if name == "resolution_m":
                    check_positive(name, value)
                elif name == "field_max_cost":
                    check_range(name, value, 0.0)
                else:
                    check_finite(name, value)
            else:
                validate_drive_section(split_params({name: value}, methods)["drive"], "drive")
        except TerrapathError as exc:
            # The value's own field path is part of the problem, not of the YAML path.
            at = (*as_path(where), i)
            raise ScenarioError(str(exc), path=at, value=value, source=source) from None


# ---------------------------------------------------------------------- scenarios
def _builtin_scenario_data(name: str) -> dict[str, Any]:
    import yaml

    text = (
        resources.files("terrapath.scenarios").joinpath(f"{name}.yaml").read_text(encoding="utf-8")
    )
    return yaml.safe_load(text)


def scenario_sources(
    ref: Any, where: str, base_dir: FsPath | None, source: str
) -> list[ScenarioSource]:
    """The scenarios one ``scenarios`` entry names (a built-in, a file, ``random-N-SEED``...).

    ``where`` and ``source`` name the entry in error messages; relative files resolve against
    ``base_dir``.
    """
    import yaml

    from ..scenarios import BUILTIN_SCENARIOS

    if isinstance(ref, RandomRefModel):
        r = ref.random
        dicts = random_field_dicts(
            r.count, r.seed, obstacles=r.obstacles, size_m=r.size_m, resolution_m=r.resolution_m
        )
        return [ScenarioSource(f"random-{r.seed}-{i}", d) for i, d in enumerate(dicts)]
    if isinstance(ref, str):
        m = _RANDOM_RE.match(ref)
        if m:
            count, seed = int(m.group(1)), int(m.group(2))
            if not 1 <= count <= 1000:
                raise ScenarioError(
                    f"{source}: {where}: the map count must be in [1, 1000], got {count}"
                )
            return [
                ScenarioSource(f"random-{seed}-{i}", d)
                for i, d in enumerate(random_field_dicts(count, seed))
            ]
        if ref in BUILTIN_SCENARIOS:
            return [ScenarioSource(ref, _builtin_scenario_data(ref))]
        file = ref
    else:
        file = ref.file
    path = FsPath(file)
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    if not path.is_file():
        raise ScenarioError(
            f"{source}: {where}: unknown scenario {file!r}; expected a built-in scenario "
            f"({', '.join(BUILTIN_SCENARIOS)}), an existing scenario file, or 'N random maps from seed S'"
        )
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]  # one line
        raise ScenarioError(
            f"{source}: {where}: cannot read scenario {str(path)!r}{at} ({problem})"
        ) from None
    from ..scenarios.schema import validate_scenario

    validate_scenario(data, f"{source}: {where} ({path})")
    return [ScenarioSource(path.stem, data, str(path.parent))]


_SHAPES = ("circle", "rectangle", "line", "point")


def random_field_dicts(
    count: int,
    seed: int,
    *,
    obstacles: int = 12,
    size_m: float = 100.0,
    resolution_m: float = 1.0,
    max_attempts: int = 100,
) -> list[dict[str, Any]]:
    """``count`` random fields like the report's workspace, reproducible from ``seed``.

    Each map is ``size_m`` square with i.i.d. random terrain cost in [1, 3] (the report's style),
    ``obstacles`` obstacles of its four shapes (circle or ellipse, rectangle, line, point) with the
    report's decaying fields (25 at the edge), start (10, 10) heading east and goal (90, 90)
    (scaled with ``size_m``). Map ``i`` is drawn from ``numpy.random.default_rng([seed, i,
    attempt])``; a draw whose start or goal is blocked, or not connected to each other on the map
    inflated by the reference vehicle's half width, is re-drawn with the next ``attempt``.

    Returns
    -------
    list of dict
        Scenario data (docs/conventions.md, Scenario files), ready for ``scenario_from_dict``.
    """
    import numpy as np
    from scipy import ndimage

    from ..scenarios import scenario_from_dict

    s = size_m / 100.0
    start, goal = [round(10.0 * s, 3)] * 2, [round(90.0 * s, 3)] * 2
    out = []
    for i in range(count):
        for attempt in range(max_attempts):
            rng = np.random.default_rng([seed, i, attempt])
            obs = []
            for _ in range(obstacles):
                shape = _SHAPES[int(rng.integers(len(_SHAPES)))]
                c = [round(float(v), 1) for v in rng.uniform(5.0 * s, 95.0 * s, 2)]
                if shape == "circle":
                    ratio = 1.0 if rng.random() < 0.5 else round(float(rng.uniform(0.5, 2.0)), 2)
                    obs.append(
                        {
                            "shape": "ellipse" if ratio != 1.0 else "circle",
                            "center": c,
                            "radius": round(float(rng.uniform(2.0, 7.0) * s), 1),
                            "ratio": ratio,
                        }
                    )
                elif shape == "rectangle":
                    obs.append(
                        {
                            "shape": "rectangle",
                            "center": c,
                            "size": round(float(rng.uniform(2.0, 6.0) * s), 1),
                            "ratio": round(float(rng.uniform(0.5, 2.0)), 2),
                        }
                    )
                elif shape == "line":
                    obs.append(
                        {
                            "shape": "line",
                            "center": c,
                            "half_length": round(float(rng.uniform(5.0, 12.0) * s), 1),
                            "orientation": "vertical" if rng.random() < 0.5 else "horizontal",
                        }
                    )
                else:
                    obs.append({"shape": "point", "center": c})
            data = {
                "map": {
                    "size_m": [size_m, size_m],
                    "resolution_m": resolution_m,
                    "terrain": {
                        "random": {"low": 1.0, "high": 3.0, "seed": int(rng.integers(2**31))}
                    },
                },
                "obstacles": obs,
                "field": {"max_cost": 25.0},
                "start": {"x": start[0], "y": start[1], "heading_deg": 0.0},
                "goal": {"x": goal[0], "y": goal[1]},
                "planner": {"method": "astar"},
            }
            try:
                scn = scenario_from_dict(copy.deepcopy(data), name=f"random-{seed}-{i}")
            except TerrapathError:
                continue  # start or goal inside an obstacle: draw again
            grid = scn.grid.inflate_for(scn.vehicle)
            labels, _ = ndimage.label(~grid.lethal)  # 4-connected: conservative for 8-connected A*
            (sx, sy), (gx, gy) = grid.world_to_cell(*scn.start), grid.world_to_cell(*scn.goal)
            if labels[sy, sx] != 0 and labels[sy, sx] == labels[gy, gx]:
                out.append(data)
                break
        else:
            raise ScenarioError(
                f"random maps: no free, connected draw for map {i} of seed {seed} "
                f"in {max_attempts} attempts (too many obstacles?)"
            )
    return out


# ---------------------------------------------------------------------- loading
def load_spec(name_or_path: str | os.PathLike[str], *, reduced: bool = False) -> SweepSpec:
    """Load a built-in spec by name (``"report-methods"``...) or a spec YAML file.

    ``reduced=True`` applies the spec's ``quick:`` section (or, without one, keeps the first
    scenario, the first two values of each parameter, one timed run and one seed).

    Raises
    ------
    ScenarioError
        Unknown name or missing file, invalid YAML, or an invalid field (naming its YAML path).
    """
    import yaml

    if isinstance(name_or_path, str) and name_or_path in BUILTIN_SPECS:
        text = (
            resources.files(__package__)
            .joinpath("specs", f"{name_or_path}.yaml")
            .read_text(encoding="utf-8")
        )
        source, base_dir = name_or_path, None
    else:
        try:
            path = FsPath(os.fspath(name_or_path))
        except TypeError:
            raise ScenarioError(
                f"spec: must be a built-in name or a path, got {type(name_or_path).__name__}"
            ) from None
        if not path.is_file():
            raise ScenarioError(
                f"spec: {str(name_or_path)!r} is neither a built-in sweep ({', '.join(BUILTIN_SPECS)}) "
                f"nor an existing file"
            )
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError(f"{path}: cannot read the spec ({exc})") from None
        source, base_dir = str(path), path.parent
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise ScenarioError(
            f"{source}: invalid YAML{where}: {getattr(exc, 'problem', None) or exc}"
        ) from None
    return spec_from_dict(data, source=source, base_dir=base_dir, reduced=reduced)


def _check_replanners(
    drive: Mapping[str, Any],
    fixed: Mapping[str, Any],
    params: Sequence[tuple[str, tuple[Any, ...]]],
    methods: Sequence[str],
    source: str,
) -> None:
    """Every re-planner a driving spec names (``drive.replanner``, ``fixed.replanner``,
    ``params.replanner``) must drive every method; without one each method drives with its
    default re-planner (``incremental`` where it has an incremental planner, else ``full``).
    """
    from ..drive.options import check_replanner

    section = drive.get("replan") if isinstance(drive.get("replan"), Mapping) else {}
    inc = section.get("incremental_method") if isinstance(section, Mapping) else None
    named: list[tuple[str, Any]] = []
    if drive.get("replanner") is not None:
        named.append(("drive.replanner", drive["replanner"]))
    if "replanner" in fixed:
        named.append(("fixed.replanner", fixed["replanner"]))
    for name, values in params:
        if name == "replanner":
            named += [(f"params.replanner.values[{i}]", v) for i, v in enumerate(values)]
    for where, value in named:
        for method in methods:
            try:
                check_replanner(method, value, inc, where)
            except InvalidParameter as exc:
                raise ScenarioError(f"{source}: {exc}") from None


def _param_values(v: Any) -> tuple[Any, ...]:
    return tuple(v.values) if isinstance(v, ParamModel) else tuple(v)


def spec_from_dict(
    data: Any,
    *,
    source: str = "<spec>",
    base_dir: str | os.PathLike[str] | None = None,
    reduced: bool = False,
) -> SweepSpec:
    """Validate parsed spec ``data`` (see the module docstring) into a :class:`SweepSpec`."""
    from ..search.registry import available_methods

    if not isinstance(data, Mapping):
        raise ScenarioError(f"{source}: a sweep spec must be a mapping, got {type(data).__name__}")
    try:
        m = SweepModel.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(_format(exc, source)) from None
    base = FsPath(base_dir) if base_dir is not None else None

    # Methods.
    if m.methods is not None and m.method is not None:
        raise ScenarioError(f"{source}: method: give either 'method' or 'methods', not both")
    method_key = "methods" if m.methods is not None else "method"
    if m.methods == "all":
        methods = available_methods()  # every registered method (search.registry.METHODS)
    else:
        methods = list(m.methods) if m.methods is not None else [m.method or "astar"]
    scen_refs: list[Any] = list(m.scenarios)
    params_raw: dict[str, Any] = dict(m.params)
    own_raw: dict[str, dict[str, Any]] = {k: dict(v) for k, v in m.method_params.items()}
    seeds, runs = list(m.seeds), m.measure.runs
    q_prefix = ""
    if reduced:
        q = m.quick
        if q is None:
            scen_refs, seeds, runs = scen_refs[:1], seeds[:1], 1
            params_raw = {k: _param_values(v)[:2] for k, v in params_raw.items()}
            own_raw = {
                meth: {k: _param_values(v)[:2] for k, v in own.items()}
                for meth, own in own_raw.items()
            }
        else:
            q_prefix = "quick."
            scen_refs = list(q.scenarios) if q.scenarios is not None else scen_refs
            methods = list(q.methods) if q.methods is not None else methods
            method_key = "quick.methods" if q.methods is not None else method_key
            if q.params is not None:
                unknown = sorted(set(q.params) - set(params_raw))
                if unknown:
                    raise ScenarioError(
                        f"{source}: quick.params.{unknown[0]}: not a parameter of 'params'"
                    )
                params_raw.update(q.params)
            for meth, own in (q.method_params or {}).items():
                unknown = sorted(set(own) - set(own_raw.get(meth, {})))
                if unknown:
                    raise ScenarioError(
                        f"{source}: quick.method_params.{meth}.{unknown[0]}: not a parameter of "
                        f"'method_params.{meth}'"
                    )
                own_raw[meth].update(own)
            seeds = list(q.seeds) if q.seeds is not None else seeds
            runs = q.runs if q.runs is not None else runs
    known = available_methods()
    for i, name in enumerate(methods):
        if name not in known:
            where = f"{method_key}[{i}]" if method_key.endswith("methods") else method_key
            raise ScenarioError(
                f"{source}: {where}: unknown method {name!r}; expected one of {', '.join(known)}"
            )
    if len(set(methods)) != len(methods):
        raise ScenarioError(f"{source}: {method_key}: methods must be distinct, got {methods}")
    for meth in own_raw:
        if meth not in methods:
            raise ScenarioError(
                f"{source}: method_params.{meth}: not one of the sweep's methods ({', '.join(methods)})"
            )

    # Parameters: names first (all of them), then every value.
    kinds: dict[str, str] = {}
    for section, names in (
        ("fixed", list(m.fixed)),
        (f"{q_prefix}params" if q_prefix else "params", list(params_raw)),
    ):
        for name in names:
            try:
                kinds[name] = param_kind(name, methods)
            except InvalidParameter as exc:
                raise ScenarioError(f"{source}: {section}.{name}: {exc}") from None
    dup = sorted(set(m.fixed) & set(params_raw))
    if dup:
        raise ScenarioError(
            f"{source}: fixed.{dup[0]}: also in params; a parameter is either fixed or varied"
        )
    fixed_planner = split_params(
        {k: v for k, v in m.fixed.items() if kinds[k] in ("planner", "alias")}, methods
    )["planner"]
    for name, value in m.fixed.items():
        check_param_values(
            name, kinds[name], [value], methods, fixed_planner, f"fixed.{name}", source
        )
    params: list[tuple[str, tuple[Any, ...]]] = []
    for name, raw in params_raw.items():
        values = _param_values(raw)
        sub = ".values" if isinstance(raw, ParamModel) else ""
        where = f"params.{name}{sub}"
        if len(set(map(repr, values))) != len(values):
            raise ScenarioError(f"{source}: {where}: values must be distinct, got {list(values)}")
        check_param_values(name, kinds[name], values, methods, fixed_planner, where, source)
        params.append((name, values))
    method_params: dict[str, tuple[tuple[str, tuple[Any, ...]], ...]] = {}
    for meth, own in own_raw.items():
        grid: list[tuple[str, tuple[Any, ...]]] = []
        for name, raw in own.items():
            where = f"method_params.{meth}.{name}"
            if name in m.fixed or name in params_raw:
                raise ScenarioError(
                    f"{source}: {where}: also in {'fixed' if name in m.fixed else 'params'}; "
                    f"a parameter is fixed, varied for every method, or varied for one"
                )
            try:
                kinds[name] = kind = param_kind(name, [meth])
            except InvalidParameter as exc:
                raise ScenarioError(f"{source}: {where}: {exc}") from None
            if kind not in ("planner", "alias"):
                raise ScenarioError(
                    f"{source}: {where}: a per-method parameter must be an option of {meth!r}; "
                    f"vary a {kind} parameter in 'params'"
                )
            values = _param_values(raw)
            sub = ".values" if isinstance(raw, ParamModel) else ""
            if len(set(map(repr, values))) != len(values):
                raise ScenarioError(
                    f"{source}: {where}{sub}: values must be distinct, got {list(values)}"
                )
            check_param_values(name, kind, values, [meth], fixed_planner, where + sub, source)
            grid.append((name, values))
        method_params[meth] = tuple(grid)
    drive = (
        m.measure.drive
        or any(kinds[n] == "drive" for n in (*m.fixed, *params_raw))
        or bool(m.drive)
    )
    timed = [("fixed.objective", m.fixed.get("objective"))] + [
        ("params.objective", v) for n, vs in params if n == "objective" for v in vs
    ]
    if drive and any(v == "time" for _, v in timed):
        where = next(w for w, v in timed if v == "time")
        raise ScenarioError(
            f"{source}: {where}: the simulated drive (tp.drive) plans for cost only, so a sweep "
            f"that drives cannot plan for time; drop the drive (profile_time_s is every path's "
            f"drive time by its speed profile)"
        )
    if m.drive:
        from ..drive.options import validate_drive_section

        try:
            validate_drive_section(m.drive, "drive")
        except InvalidParameter as exc:
            raise exc.recast(ScenarioError, source=source) from None
    if drive:
        _check_replanners(m.drive, m.fixed, params, methods, source)

    # Scenarios (files are read and random maps drawn now, so that a bad one fails first).
    scenarios: list[ScenarioSource] = []
    for i, ref in enumerate(scen_refs):
        where = f"{q_prefix}scenarios[{i}]"
        scenarios.extend(scenario_sources(ref, where, base, source))
    labels = [s.label for s in scenarios]
    if len(set(labels)) != len(labels):
        raise ScenarioError(f"{source}: scenarios: names must be distinct, got {labels}")

    # Summary and plot settings.
    names = [n for n, _ in params]
    for own_grid in method_params.values():
        names += [n for n, _ in own_grid if n not in names]
    metrics_all = PLAN_METRICS + (("drive_outcome", *DRIVE_METRICS) if drive else ())
    default_metrics = ["time_ms", "length_m"] + (["drive_time_s"] if drive else [])
    by = list(m.summary.by) if m.summary.by is not None else ["method", *names]
    for i, col in enumerate(by):
        if col not in ("method", "scenario", "seed", *names):
            raise ScenarioError(
                f"{source}: summary.by[{i}]: unknown column {col!r}; expected method, scenario, "
                f"seed or a varied parameter ({', '.join(names) or 'none'})"
            )
    summary_metrics = list(m.summary.metrics) if m.summary.metrics is not None else default_metrics
    plot_y = (
        list(m.plot.y)
        if m.plot.y is not None
        else [x for x in summary_metrics if x != "drive_outcome"]
    )
    for key, cols in (("summary.metrics", summary_metrics), ("plot.y", plot_y)):
        for i, col in enumerate(cols):
            if col not in metrics_all or (key == "plot.y" and col == "drive_outcome"):
                raise ScenarioError(
                    f"{source}: {key}[{i}]: unknown metric {col!r}; expected one of "
                    f"{', '.join(x for x in metrics_all if x != 'drive_outcome')}"
                )
    if m.summary.baseline is not None and m.summary.baseline not in methods:
        raise ScenarioError(
            f"{source}: summary.baseline: {m.summary.baseline!r} is not one of the methods"
        )
    plot_x = m.plot.x if m.plot.x is not None else (names[0] if names else None)
    if plot_x is not None and plot_x not in names:
        raise ScenarioError(
            f"{source}: plot.x: {plot_x!r} is not a varied parameter ({', '.join(names) or 'none'})"
        )
    plot_by = m.plot.by or ("method" if len(methods) > 1 or len(scenarios) == 1 else "scenario")
    best = m.summary.best
    if best is not None:
        if best.metric not in metrics_all or best.metric == "drive_outcome":
            raise ScenarioError(
                f"{source}: summary.best.metric: unknown metric {best.metric!r}; expected one of "
                f"{', '.join(x for x in metrics_all if x != 'drive_outcome')}"
            )
        for col in best.against:
            if col not in ("method", "scenario", *names):
                raise ScenarioError(
                    f"{source}: summary.best.against.{col}: unknown column; expected method, "
                    f"scenario or a varied parameter ({', '.join(names) or 'none'})"
                )
    return SweepSpec(
        name=m.name or (source if source in BUILTIN_SPECS else FsPath(source).stem),
        description=m.description or "",
        source=source,
        scenarios=tuple(scenarios),
        methods=tuple(methods),
        params=tuple(params),
        fixed=types.MappingProxyType(dict(m.fixed)),
        runs=runs,
        drive=drive,
        drive_options=types.MappingProxyType(dict(m.drive)),
        seeds=tuple(seeds),
        summary_by=tuple(by),
        summary_metrics=tuple(summary_metrics),
        baseline=m.summary.baseline,
        plot_x=plot_x,
        plot_y=tuple(plot_y),
        plot_by=plot_by,
        method_params=types.MappingProxyType(method_params),
        best_metric=best.metric if best is not None else None,
        best_against=types.MappingProxyType(dict(best.against) if best is not None else {}),
    )
