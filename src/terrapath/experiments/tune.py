"""Choose a planner parameter per map by simulated drive time (the report's section 4.4.3).

The report found that the best steering weight depends on the obstacle layout and the start
bearing, so no single value is best everywhere, and proposed running the off-line planner over a
range of values and driving each path, keeping the fastest. :func:`tune` does exactly that with
``tp.drive``: for each value it plans (measured as in a sweep) and drives the plan on each seed,
and keeps the value whose median drive time is least among the values whose every drive reached
the goal.

>>> from terrapath.experiments import tune
>>> res = tune("seed-field", "turn_penalty", [0.5, 4.0], seeds=[0])   # doctest: +SKIP
>>> res.best_value                                                     # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import math
import os
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..errors import InvalidParameter, ScenarioError
from ..types import ScenarioLike
from .spec import (
    ScenarioSource,
    check_param_values,
    param_kind,
    scenario_sources,
    split_params,
)
from .sweep import build_variant, drive_kwargs, measure_scenario

if TYPE_CHECKING:
    from ..scenarios.loader import Scenario

__all__ = ["TuneResult", "TuneRow", "tune"]


@dataclass(frozen=True)
class TuneRow:
    """One candidate value: medians over the seeds (drive time over drives that reached)."""

    value: Any
    drive_time_s: float | None
    length_m: float | None
    time_ms: float | None
    outcome: str
    reached: int
    drives: int
    error: str = ""


@dataclass(frozen=True)
class TuneResult:
    """What :func:`tune` found.

    Attributes
    ----------
    scenario, method, param : str
    rows : tuple of TuneRow
        In the order of the values given.
    best_value : Any or None
        The value with the least median drive time among those that always reached the goal
        (the first such on ties); ``None`` when no value did.
    """

    scenario: str
    method: str
    param: str
    rows: tuple[TuneRow, ...]
    best_value: Any

    @property
    def best(self) -> TuneRow | None:
        return next(
            (r for r in self.rows if r.value == self.best_value and r.reached == r.drives), None
        )

    def table(self) -> str:
        """Markdown table: value, drive time, length, planning time, outcome (best marked)."""
        lines = [
            f"| {self.param} | drive time (s) | length (m) | plan time (ms) | outcome | |",
            "|---:|---:|---:|---:|---|---|",
        ]
        for r in self.rows:
            mark = "best" if self.best is r else ""
            outcome = (
                r.outcome if r.drives <= 1 else f"{r.outcome} ({r.reached}/{r.drives} reached)"
            )
            if r.error:
                outcome = f"error: {r.error}"
            value = (
                f"{r.value:g}"
                if isinstance(r.value, (int, float)) and not isinstance(r.value, bool)
                else str(r.value)
            )
            lines.append(
                f"| {value} | {_fmt(r.drive_time_s)} | {_fmt(r.length_m)} | {_fmt(r.time_ms)} | {outcome} | {mark} |"
            )
        return "\n".join(lines)


def _fmt(v: float | None) -> str:
    return "-" if v is None else f"{v:.2f}"


def _median(xs: Sequence[float]) -> float | None:
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return statistics.median(xs) if xs else None


def tune(
    scenario: ScenarioLike,
    param: str = "turn_penalty",
    values: Sequence[Any] = (),
    method: str | None = None,
    seeds: Sequence[int] = (0,),
    *,
    runs: int = 1,
    **drive_options: Any,
) -> TuneResult:
    """Plan with each value of ``param``, drive each plan, keep the value with the least drive time.

    Parameters
    ----------
    scenario : Scenario, str or path
        A loaded scenario (planner, vehicle and drive parameters only), or a built-in name / YAML
        path (any parameter, map ones such as ``resolution_m`` included).
    param : str
        Any sweep parameter (see :mod:`terrapath.experiments.spec`), e.g. ``turn_penalty`` (the
        steering lattice's penalty per radian turned) or ``steering_weight`` (the report's k).
    values : sequence
        Candidate values (at least one).
    method : str, optional
        Default: the scenario's planner method when ``param`` applies to it, else
        ``steering-lattice`` for planner parameters it has.
    seeds : sequence of int
        Drive seeds (the obstacle roulette); drive times are medians over them.
    runs : int
        Timed planning repeats per value.
    **drive_options
        Keyword arguments of ``tp.drive`` for every drive (``replanner="local"``, ``dt_s=0.05``...);
        ``threaded`` defaults to False (deterministic). Every plan of every drive uses the
        method being tuned; the re-planner defaults to the method's default (``incremental``
        where it has an incremental planner, else ``full``).

    Returns
    -------
    TuneResult

    Raises
    ------
    InvalidParameter, ScenarioError
        Unknown parameter or method, empty or bad values, unknown scenario.
    """
    from ..drive.options import check_replanner
    from ..scenarios import PlannerConfig
    from ..search.registry import available_methods

    values = list(values)
    if not values:
        raise InvalidParameter("--values: must not be empty")
    seeds = [int(s) for s in seeds]
    if not seeds or any(s < 0 for s in seeds):
        raise InvalidParameter(f"--seeds: must be one or more integers >= 0, got {seeds!r}")
    source: ScenarioSource | None = None
    scn: Scenario | None = None
    if isinstance(scenario, (str, os.PathLike)):
        srcs = scenario_sources(os.fspath(scenario), "scenario", None, "tune")
        if len(srcs) != 1:
            raise ScenarioError(
                f"tune: scenario: expected one scenario, got {len(srcs)} from {scenario!r}"
            )
        source = srcs[0]
        own = source.data.get("planner") or {}
        own_method = own.get("method", "astar")
    elif hasattr(scenario, "grid") and hasattr(scenario, "planner"):
        scn = scenario
        own_method = scenario.planner.method
    else:
        raise InvalidParameter(
            f"scenario: must be a Scenario, a built-in name or a path, got {type(scenario).__name__}"
        )
    if method is None:
        method = own_method
        try:
            param_kind(param, [method])
        except InvalidParameter:
            method = "steering-lattice"
    if method not in available_methods():
        raise InvalidParameter(
            f"--method: unknown method {method!r}; expected one of {', '.join(available_methods())}"
        )
    try:
        kind = param_kind(param, [method])
    except InvalidParameter as exc:
        raise InvalidParameter(f"--param: {param}: {exc}") from None
    if kind == "plan":
        raise InvalidParameter(
            f"--param: {param}: tune chooses by simulated drive, which plans for cost only; "
            f"compare objectives with the fastest-path sweep"
        )
    try:
        check_param_values(param, kind, values, [method], {}, "values", "--values")
    except ScenarioError as exc:
        raise InvalidParameter(str(exc)) from None
    if scn is not None and kind == "map":
        raise InvalidParameter(
            f"--param: {param} rebuilds the map; give the scenario as a name or file"
        )

    replanner = drive_options.get("replanner")
    if replanner is not None:  # a combination the method cannot drive fails before planning
        check_replanner(method, replanner, _incremental_method(drive_options), "replanner")
    rows = []
    for value in values:
        vals = {param: value}
        times, lengths, plan_ms, outcomes = [], [], [], []
        error = ""
        try:
            if source is not None:
                variant = build_variant(source, method, vals)
            else:
                assert scn is not None  # a loaded scenario when there is no source
                parts = split_params(vals, [method])
                own_opts = dict(scn.planner.options) if scn.planner.method == method else {}
                variant = dataclasses.replace(
                    # with_vehicle: on elevation the terrain cost follows the vehicle's limits
                    scn.with_vehicle(dataclasses.replace(scn.vehicle, **parts["vehicle"]))
                    if parts["vehicle"]
                    else scn,
                    planner=PlannerConfig(method, {**own_opts, **parts["planner"]}),
                )
            kwargs = drive_kwargs(vals, method, drive_options)
            for seed in seeds:
                m = measure_scenario(
                    variant, method, runs=runs, drive=True, seed=seed, drive_options=kwargs
                )
                outcomes.append(m["drive_outcome"])
                if m["drive_outcome"] == "reached":
                    times.append(m["drive_time_s"])
                lengths.append(m["length_m"])
                plan_ms.append(m["time_ms"])
        except Exception as exc:  # a failing value is a row, like a failed sweep run
            error = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
        reached = sum(o == "reached" for o in outcomes)
        common = max(set(outcomes), key=outcomes.count) if outcomes else "error"
        rows.append(
            TuneRow(
                value,
                _median(times),
                _median(lengths),
                _median(plan_ms),
                "reached" if outcomes and reached == len(outcomes) else common,
                reached,
                len(seeds),
                error,
            )
        )
    ok = [
        (r.drive_time_s, r)
        for r in rows
        if not r.error and r.reached == r.drives and r.drive_time_s is not None
    ]
    best = min(ok, key=lambda timed: timed[0])[1].value if ok else None
    name = source.label if source is not None else getattr(scn, "name", "scenario")
    return TuneResult(scenario=name, method=method, param=param, rows=tuple(rows), best_value=best)


def _incremental_method(drive_options: Mapping[str, Any]) -> str | None:
    """``replan.incremental_method`` among ``tp.drive`` keyword arguments, if given."""
    replan = drive_options.get("replan")
    if isinstance(replan, Mapping):
        return replan.get("incremental_method")
    return getattr(replan, "incremental_method", None)


def parse_values(text: str) -> list[Any]:
    """``"1,2.5,auto"`` -> ``[1, 2.5, "auto"]`` (YAML scalars)."""
    import yaml

    out = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            out.append(yaml.safe_load(part))
        except yaml.YAMLError:
            out.append(part)
    if not out:
        raise InvalidParameter(f"--values: expected a comma-separated list of values, got {text!r}")
    return out
