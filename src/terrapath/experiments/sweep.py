"""The runs of a sweep: the grid expansion, one run's measurement, and the summary tables.

A sweep is the product ``scenarios x methods x parameter values x seeds``. Each run rebuilds its
scenario variant from the scenario's data (a new ``resolution_m`` regenerates the terrain and the
obstacle fields at that node size, as the report's node-size study did), sets the planner section
to the run's method and options (so that ``tp.drive`` plans the same way), then measures with
:func:`terrapath.compare.compare_methods` (one warm-up plan, the median time of ``runs`` timed
plans, and the path's length, cost, largest heading change, least clearance and expansions) and,
when the spec drives, drives the path with ``tp.drive`` (drive time, distance, re-plans,
collisions, outcome). A run that raises is a row with ``status="error"`` and the message in
``error``; it never stops the sweep.

Rows are plain dicts (the tidy table: one row per run, every parameter and metric). Columns in
:data:`TIMING_COLUMNS` vary between executions; every other column is a pure function of the spec.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import statistics
import time
from collections import OrderedDict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from .spec import DRIVE_METRICS, MAP_PARAMS, PLAN_METRICS, ScenarioSource, SweepSpec, split_params

if TYPE_CHECKING:
    from ..scenarios.loader import Scenario

__all__ = [
    "TIMING_COLUMNS",
    "Run",
    "build_variant",
    "columns",
    "drive_kwargs",
    "execute_run",
    "expand",
    "group_stats",
    "measure_scenario",
    "summary_tables",
]

#: Columns that are measurements of time on this machine (excluded from reproducibility checks).
TIMING_COLUMNS = ("time_ms", "plan_total_s", "run_wall_s")


@dataclass(frozen=True)
class Run:
    """One run of a sweep (picklable: it travels to the workers).

    Attributes
    ----------
    run_id : str
        ``<index>-<hash>``: sorts in grid order; the hash of the run's definition keeps a resumed
        sweep from reusing rows of a different spec.
    index : int
    scenario : ScenarioSource
    method : str
    params : dict
        This run's values of the varied parameters (spec names, e.g. ``steering_weight``).
    fixed : dict
    seed : int
    runs : int
    drive : bool
    drive_options : dict
    """

    run_id: str
    index: int
    scenario: ScenarioSource
    method: str
    params: Mapping[str, Any]
    fixed: Mapping[str, Any]
    seed: int
    runs: int
    drive: bool
    drive_options: Mapping[str, Any] = field(default_factory=dict)


def _plain(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def expand(spec: SweepSpec) -> list[Run]:
    """Every run of ``spec``, in grid order (scenario, method, parameter values, seed)."""
    names = spec.param_names
    value_lists = [values for _, values in spec.params]
    out: list[Run] = []
    combos = list(itertools.product(*value_lists)) if value_lists else [()]
    for scn, method, combo, seed in itertools.product(
        spec.scenarios, spec.methods, combos, spec.seeds
    ):
        params = dict(zip(names, combo, strict=True))
        definition = json.dumps(
            _plain(
                {
                    "scenario": scn.label,
                    "data": scn.data,
                    "method": method,
                    "params": params,
                    "fixed": spec.fixed,
                    "seed": seed,
                    "runs": spec.runs,
                    "drive": spec.drive,
                    "drive_options": spec.drive_options,
                }
            ),
            sort_keys=True,
            default=repr,
        )
        digest = hashlib.sha1(definition.encode()).hexdigest()[:10]
        index = len(out)
        out.append(
            Run(
                f"{index:05d}-{digest}",
                index,
                scn,
                method,
                params,
                dict(spec.fixed),
                seed,
                spec.runs,
                spec.drive,
                dict(spec.drive_options),
            )
        )
    return out


def columns(spec: SweepSpec) -> list[str]:
    """Column order of the tidy table."""
    cols = [
        "run_id",
        "scenario",
        "method",
        *spec.param_names,
        "seed",
        "status",
        "error",
        "plan_status",
    ]
    cols += list(PLAN_METRICS)
    if spec.drive:
        rp = [] if "replanner" in spec.param_names else ["replanner"]
        cols += ["drive_outcome", *rp, "drive_methods", *DRIVE_METRICS]
    return [*cols, "plan_total_s", "run_wall_s"]


# ---------------------------------------------------------------------- one run
def _variant_data(source: ScenarioSource, method: str, values: Mapping[str, Any]) -> dict[str, Any]:
    """The scenario data with the run's map, vehicle and planner settings applied."""
    parts = split_params(values, [method])
    data = copy.deepcopy(dict(source.data))
    for name, value in parts["map"].items():
        section, key = MAP_PARAMS[name]
        data.setdefault(section, {})
        data[section] = dict(data[section] or {})
        data[section][key] = value
        if name == "start_heading_deg":
            for other in ("heading", "bearing_deg"):
                data[section].pop(other, None)
    if parts["vehicle"]:
        data["vehicle"] = {**dict(data.get("vehicle") or {}), **parts["vehicle"]}
    own = dict(data.get("planner") or {})
    opts = (
        {k: v for k, v in own.items() if k != "method"}
        if own.get("method", "astar") == method
        else {}
    )
    opts.update(parts["planner"])
    data["planner"] = {"method": method, **opts}
    return data


_CACHE: OrderedDict[str, Any] = OrderedDict()
_CACHE_SIZE = 8


def build_variant(source: ScenarioSource, method: str, values: Mapping[str, Any]) -> Any:
    """The :class:`~terrapath.Scenario` of a run (cached per process: workers reuse their maps)."""
    from ..scenarios import scenario_from_dict

    data = _variant_data(source, method, values)
    key = json.dumps(_plain({"d": data, "b": source.base_dir}), sort_keys=True, default=repr)
    scn = _CACHE.get(key)
    if scn is None:
        scn = scenario_from_dict(
            data, name=source.label, source=source.label, base_dir=source.base_dir
        )
        _CACHE[key] = scn
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    return scn


def _finite(x: float) -> float | None:
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else x


def drive_kwargs(
    values: Mapping[str, Any], method: str, drive_options: Mapping[str, Any]
) -> dict[str, Any]:
    """Keyword arguments of ``tp.drive`` for a run: ``threaded=False`` (deterministic), the spec's
    ``drive:`` section, then the run's drive parameters (group mappings merged)."""
    kwargs: dict[str, Any] = {
        "threaded": False
    }  # the zero-latency model: a pure function of the run
    kwargs.update(dict(drive_options))
    for key, value in split_params(values, [method])["drive"].items():
        if isinstance(value, Mapping):
            kwargs[key] = {**dict(kwargs.get(key) or {}), **value}
        else:
            kwargs[key] = value
    return kwargs


def measure_scenario(
    scn: Scenario,
    method: str,
    *,
    runs: int,
    drive: bool,
    seed: int = 0,
    drive_options: Mapping[str, Any] | None = None,
    replanner: str | None = None,
) -> dict[str, Any]:
    """Plan ``scn`` with ``method`` (its planner section holds the options) and measure it.

    Planning metrics come from :func:`terrapath.compare.compare_methods` (one warm-up plan, the
    median time of ``runs``); with ``drive`` the scenario is driven with ``tp.drive`` (seed
    ``seed``, keyword arguments ``drive_options``) planning with ``method`` throughout, by
    ``replanner`` (else ``drive_options["replanner"]``, else the scenario's, else the
    method's default re-planner). The row then holds ``replanner`` (the one that drove) and
    ``drive_methods`` (the planning methods that ran in the drive, ``+``-joined: the method
    itself unless a caller named another incremental planner). Raises what planning or driving
    raises (:class:`~terrapath.errors.InvalidParameter` for a re-planner the method does not
    support).
    """
    from ..compare import compare_methods

    t_plan = time.perf_counter()
    (cmp,) = compare_methods(scn, [method], runs=runs)
    out: dict[str, Any] = {
        "plan_status": cmp.status.value,
        "time_ms": cmp.time_ms,
        "length_m": cmp.length_m if math.isfinite(cmp.length_m) else None,
        "cost": cmp.cost if math.isfinite(cmp.cost) else None,
        "max_heading_change_deg": _finite(cmp.max_heading_change_deg),
        "min_clearance_m": _finite(cmp.min_clearance_m),
        "expansions": int(cmp.expansions),
        "plan_total_s": time.perf_counter() - t_plan,
    }
    if drive:
        from ..drive.simulator import drive as _drive

        kwargs = dict(drive_options or {"threaded": False})
        asked = kwargs.pop("replanner", None)
        kwargs.pop("seed", None)
        kwargs.pop("method", None)
        rp = replanner if replanner is not None else asked
        log = _drive(scn, replanner=rp, seed=seed, method=method, **kwargs)
        ran = [e["method"] for e in log.events if e.get("kind") == "initial-plan"]
        ran += [r.method for r in log.replans]
        out.update(
            drive_outcome=log.outcome,
            replanner=log.replanner,
            drive_methods="+".join(dict.fromkeys(ran)),
            drive_time_s=float(log.drive_time_s),
            distance_m=float(log.distance_m),
            replans=len(log.replans),
            collisions=int(log.collisions),
            collisions_caused_by_others=int(log.collisions_caused_by_others),
        )
    return out


def execute_run(run: Run) -> dict[str, Any]:
    """Measure one run; returns its row (errors are caught and recorded, never raised)."""
    t0 = time.perf_counter()
    row: dict[str, Any] = {
        "run_id": run.run_id,
        "scenario": run.scenario.label,
        "method": run.method,
        **dict(run.params),
        "seed": run.seed,
        "status": "ok",
        "error": "",
        "plan_total_s": 0.0,
    }
    try:
        values = {**dict(run.fixed), **dict(run.params)}
        scn = build_variant(run.scenario, run.method, values)
        row.update(
            measure_scenario(
                scn,
                run.method,
                runs=run.runs,
                drive=run.drive,
                seed=run.seed,
                drive_options=drive_kwargs(values, run.method, run.drive_options),
            )
        )
    except Exception as exc:  # a failed run is a row, not the end of the sweep
        msg = str(exc).splitlines()[0] if str(exc) else ""
        row.update(status="error", error=f"{type(exc).__name__}: {msg}")
    row["run_wall_s"] = time.perf_counter() - t0
    return row


# ---------------------------------------------------------------------- summaries
def _num(v: float | None, digits: int = 2) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return f"{v:.{digits}f}"


def _quartiles(xs: Sequence[float]) -> tuple[float, float]:
    if len(xs) < 2:
        return xs[0], xs[0]
    q = statistics.quantiles(xs, n=4, method="inclusive")
    return q[0], q[2]


def group_stats(
    rows: Iterable[Mapping[str, Any]], by: Sequence[str], metric: str
) -> list[dict[str, Any]]:
    """Median, quartiles, min, max and counts of ``metric`` per group of the ``by`` columns.

    Rows with ``status == "error"`` or no value count as failures (``n_failed``). Groups come in
    order of first appearance: grid order for rows sorted by run id (the spec's order of
    scenarios, methods and values).
    """
    groups: dict[tuple, list[Any]] = {}
    failed: dict[tuple, int] = {}
    order: list[tuple] = []
    for r in rows:
        k = tuple(r.get(c) for c in by)
        if k not in groups:
            groups[k], failed[k] = [], 0
            order.append(k)
        v = r.get(metric)
        if (
            r.get("status") != "ok"
            or v is None
            or v == ""
            or (isinstance(v, float) and not math.isfinite(v))
        ):
            failed[k] += 1
        else:
            groups[k].append(v)
    out = []
    for k in order:
        xs = groups[k]
        entry: dict[str, Any] = dict(zip(by, k, strict=True))
        entry.update(n=len(xs), n_failed=failed[k])
        if xs and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs):
            q1, q3 = _quartiles(sorted(xs))
            entry.update(median=statistics.median(xs), q1=q1, q3=q3, min=min(xs), max=max(xs))
        elif xs:  # a categorical metric (drive outcome): the share of each value
            counts: dict[str, int] = {}
            for x in xs:
                counts[str(x)] = counts.get(str(x), 0) + 1
            entry["counts"] = counts
        out.append(entry)
    return out


def summary_tables(spec: SweepSpec, rows: Sequence[Mapping[str, Any]]) -> str:
    """The Markdown summary: per group of ``spec.summary_by``, median and spread of each metric.

    Spread is the interquartile range ``[q1, q3]`` over scenarios and seeds; with a
    ``summary.baseline`` method a last column gives each method's median relative to it (the
    report's "compared to A*" row of Table 5).
    """
    by = list(spec.summary_by)
    n_err = sum(1 for r in rows if r.get("status") != "ok")
    lines = [f"# Sweep {spec.name}", ""]
    if spec.description:
        lines += [spec.description.strip(), ""]
    n_combos = math.prod(len(v) for _, v in spec.params)
    lines += [
        f"{len(rows)} runs ({n_err} failed): {len(spec.scenarios)} scenario(s) x {len(spec.methods)} method(s)"
        f" x {n_combos} parameter combination(s) x {len(spec.seeds)} seed(s); time is the median of "
        f"{spec.runs} timed run(s). Each cell: median [q1, q3] over scenarios and seeds.",
        "",
    ]
    stats = {m: group_stats(rows, by, m) for m in spec.summary_metrics}
    base = {}
    if spec.baseline is not None and "method" in by:
        for m in spec.summary_metrics:
            base[m] = {
                tuple(e[c] for c in by if c != "method"): e.get("median")
                for e in stats[m]
                if e["method"] == spec.baseline
            }
    rel = [m for m in spec.summary_metrics if m in ("time_ms", "length_m", "drive_time_s")]
    header = [*by, *spec.summary_metrics]
    if base:
        header += [f"{m} vs {spec.baseline}" for m in rel]
    header += ["n", "failed"]
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "|".join("---" if i < len(by) else "---:" for i in range(len(header))) + "|")
    first = stats[spec.summary_metrics[0]]
    for gi, g in enumerate(first):
        cells = [str(g[c]) for c in by]
        for m in spec.summary_metrics:
            e = stats[m][gi]
            if "counts" in e:
                cells.append(", ".join(f"{k} {v}" for k, v in sorted(e["counts"].items())))
            elif "median" in e:
                d = 0 if m in ("expansions", "replans") or m.startswith("collisions") else 2
                cells.append(f"{_num(e['median'], d)} [{_num(e['q1'], d)}, {_num(e['q3'], d)}]")
            else:
                cells.append("-")
        if base:
            for m in rel:
                ref = base[m].get(tuple(g[c] for c in by if c != "method"))
                med = stats[m][gi].get("median")
                cells.append(
                    f"{100.0 * (med - ref) / ref:+.1f} %" if ref and med is not None else "-"
                )
        failed = max(stats[m][gi]["n_failed"] for m in spec.summary_metrics)
        cells += [str(g["n"] + g["n_failed"]), str(failed)]
        lines.append("| " + " | ".join(cells) + " |")
    errors = [r for r in rows if r.get("status") != "ok"]
    if errors:
        lines += [
            "",
            "## Failed runs",
            "",
            "| run_id | scenario | method | error |",
            "|---|---|---|---|",
        ]
        for r in errors[:20]:
            lines.append(
                f"| {r['run_id']} | {r['scenario']} | {r['method']} | {r.get('error', '')} |"
            )
        if len(errors) > 20:
            lines.append(f"| ... | | | {len(errors) - 20} more |")
    return "\n".join(lines) + "\n"
