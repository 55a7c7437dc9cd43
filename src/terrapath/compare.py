"""Method comparison: the report's Table 5 and Figure 19 as a function.

For each method, plan the scenario ``runs`` times (after one warm-up run that loads the compiled
kernels) and tabulate the median planning time, and of the path: length, cost (the line integral of
docs/conventions.md, Cost), drive time (:func:`terrapath.drive_time`'s speed profile with the
scenario's vehicle and speed model, ``Scenario.speed_model``), the largest heading change between
consecutive segments and the smallest clearance to a lethal cell, measured on the scenario's own
(un-inflated) map. ``objective="time"`` plans every method for time instead of cost (the same
speed model); the reported cost and drive time are measured the same way for both objectives.

Examples
--------
>>> import terrapath as tp
>>> from terrapath.compare import compare_methods, format_table
>>> rows = compare_methods(tp.load_scenario("open-field"), ["astar"], runs=1)
>>> rows[0].method, rows[0].status.value, rows[0].objective
('astar', 'exact', 'cost')
>>> rows[0].drive_time_s == rows[0].result.drive_time_s > 0
True
"""

from __future__ import annotations

import csv
import io
import math
import statistics
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .errors import InvalidParameter
from .path.metrics import PathMetrics
from .search.planner import plan_scenario
from .search.registry import OBJECTIVES, available_methods
from .search.result import PlanResult, Status

if TYPE_CHECKING:
    from .scenarios.loader import Scenario

__all__ = ["ComparisonRow", "compare_methods", "format_table", "parse_methods", "table_caption"]


@dataclass(frozen=True)
class ComparisonRow:
    """One method's figures on one scenario (units in the names).

    ``drive_time_s`` is the path's speed-profile time (``PlanResult.drive_time_s``; ``nan``
    without a path, ``inf`` if it cannot be driven); ``objective`` what the method minimised.
    """

    label: str
    method: str
    status: Status
    time_ms: float
    length_m: float
    cost: float
    max_heading_change_deg: float
    min_clearance_m: float
    expansions: int
    result: PlanResult
    drive_time_s: float = math.nan
    objective: str = "cost"

    def as_dict(self) -> dict[str, Any]:
        return {
            "method": self.label,
            "objective": self.objective,
            "status": self.status.value,
            "time_ms": self.time_ms,
            "length_m": self.length_m,
            "cost": self.cost,
            "drive_time_s": self.drive_time_s,
            "max_heading_change_deg": self.max_heading_change_deg,
            "min_clearance_m": self.min_clearance_m,
            "expansions": self.expansions,
        }


def parse_methods(text: str | Sequence[str] | None) -> list[str]:
    """``"astar,theta-star"`` (or a list) -> validated method names; ``None``/``"all"`` -> every method."""
    if text is None or text == "all":
        return available_methods()
    names = [m.strip() for m in (text.split(",") if isinstance(text, str) else text) if m.strip()]
    if not names:
        raise InvalidParameter(
            f"--methods: expected a comma-separated list of methods, got {text!r}"
        )
    known = available_methods()
    for m in names:
        if m not in known:
            raise InvalidParameter(
                f"--methods: unknown method {m!r}; expected some of {', '.join(known)}"
            )
    return names


def compare_methods(
    scenario: Scenario,
    methods: Iterable[str | tuple[str, str, Mapping[str, Any]]],
    *,
    runs: int = 5,
    objective: str = "cost",
    progress: Callable[[str, int, int], None] | None = None,
    inflate_m: float | None = None,
) -> list[ComparisonRow]:
    """Plan ``scenario`` with each method and measure it.

    Parameters
    ----------
    scenario : Scenario
    methods : iterable
        Method names, or ``(label, method, options)`` triples for variants such as a weighted A*.
    runs : int
        Timed runs per method (>= 1) after one warm-up; the median time is reported.
    objective : {"cost", "time"}
        What every method minimises (``plan_scenario``'s, with the scenario's speed model).
    progress : callable or None
        Called as ``progress(label, i, n)`` before the ``i``-th of ``n`` methods (from 0) is
        planned (the CLI's progress line).
    inflate_m : float or None
        ``plan_scenario``'s: every method plans on the map inflated by this radius (metres)
        instead of its default inflation (``terrapath compare --inflate``).

    Returns
    -------
    list of ComparisonRow
        In the order given. A method that finds no path has infinite length and cost, and a
        ``nan`` drive time.
    """
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise InvalidParameter(f"runs: must be an integer >= 1, got {runs!r}")
    if objective not in OBJECTIVES:
        raise InvalidParameter(
            f"objective: must be one of {', '.join(OBJECTIVES)}, got {objective!r}"
        )
    rows: list[ComparisonRow] = []
    specs = list(methods)
    for i, spec in enumerate(specs):
        label, method, opts = (spec, spec, {}) if isinstance(spec, str) else spec
        if progress is not None:
            progress(label, i, len(specs))
        res = plan_scenario(
            scenario, method=method, objective=objective, inflate_m=inflate_m, **opts
        )
        times = []
        for _ in range(runs):
            res = plan_scenario(
                scenario, method=method, objective=objective, inflate_m=inflate_m, **opts
            )
            times.append(res.elapsed_s)
        if res.path is not None:
            m = PathMetrics.of(res.path, scenario.grid)
            assert m.min_clearance_m is not None  # measured on the given grid
            heading, clearance = m.max_heading_change_deg, m.min_clearance_m
        else:
            heading = clearance = math.nan
        rows.append(
            ComparisonRow(
                label=label,
                method=method,
                status=res.status,
                time_ms=statistics.median(times) * 1e3,
                length_m=res.length,
                cost=res.cost,
                max_heading_change_deg=heading,
                min_clearance_m=clearance,
                expansions=res.expansions,
                result=res,
                drive_time_s=res.drive_time_s,
                objective=objective,
            )
        )
    return rows


def _num(v: float, digits: int) -> str:
    if math.isnan(v):
        return "-"
    if math.isinf(v):
        return "inf"
    return f"{v:.{digits}f}"


def format_table(rows: Sequence[ComparisonRow], fmt: str = "md") -> str:
    """The comparison as a Markdown (``"md"``) or CSV (``"csv"``) table."""
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.DictWriter(
            buf, fieldnames=list(rows[0].as_dict()) if rows else ["method"], lineterminator="\n"
        )
        w.writeheader()
        for r in rows:
            w.writerow(r.as_dict())
        return buf.getvalue().rstrip("\n")
    if fmt != "md":
        raise InvalidParameter(f"--table: expected md or csv, got {fmt!r}")
    lines = [
        "| method | status | time (ms, median) | length (m) | cost | drive time (s) | max heading change (deg) | min clearance (m) | expansions |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r.label} | {r.status.value} | {_num(r.time_ms, 2)} | {_num(r.length_m, 2)} | {_num(r.cost, 2)} | "
            f"{_num(r.drive_time_s, 2)} | {_num(r.max_heading_change_deg, 1)} | {_num(r.min_clearance_m, 2)} | {r.expansions} |"
        )
    return "\n".join(lines)


def table_caption(scenario: Scenario, rows: Sequence[ComparisonRow]) -> str:
    """One line naming what the table's methods minimised and how drive time is measured.

    Examples
    --------
    >>> import terrapath as tp
    >>> scn = tp.load_scenario("open-field")
    >>> table_caption(scn, compare_methods(scn, ["astar"], runs=1, objective="time"))[:42]
    'open-field: every method planned for time '
    """
    objectives = sorted({r.objective for r in rows}) or ["cost"]
    what = " and ".join(objectives)
    goal = "the drive time of its own time model" if what == "time" else f"its {what}"
    return (
        f"{scenario.name}: every method planned for {what} (minimising {goal}); drive time (s) "
        f"is tp.drive_time's speed profile of each path with the scenario's speed model"
    )
