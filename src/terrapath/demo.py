"""``terrapath demo``: compare every method on the embedded ``seed-field``, then drive it.

0. The first path comes first: only the kernels of the scenario's own method (A*) are compiled
   (first run only) or loaded (:func:`terrapath.drive.warmup.warm_first`), ``seed-field`` is
   planned with it and handed to ``on_first_path`` (the CLI prints it at once). Then every
   other kernel is compiled or loaded (:func:`terrapath.drive.warmup.warm_up`), so that no
   timing below includes compilation. On a fresh install the first path so comes after one
   method's compilation, not after every method's (minutes under load).
1. The comparison table is :func:`terrapath.compare.format_table`'s: one row per method with its
   status, median planning time, length, cost (the line integral of docs/conventions.md), largest
   heading change and smallest clearance; methods come from the planner registry.
2. The drive: ``seed-field-hidden`` (the same field with obstacles the map does not show and a
   moving animal) driven with the incremental re-planner, as a plot and an animated GIF.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

from .compare import ComparisonRow, compare_methods, format_table
from .errors import InvalidParameter
from .scenarios import load_scenario
from .search.registry import available_methods

if TYPE_CHECKING:
    from .drive.warmup import WarmupReport
    from .search.result import PlanResult

__all__ = ["DemoReport", "demo_variants", "run_demo"]


@dataclass(frozen=True)
class DemoReport:
    """What the demo wrote: the Markdown table, the files' paths and the rows.

    ``warmup`` is the kernel warm-up run before anything was timed
    (:func:`terrapath.drive.warmup.warm_up`). ``first_path`` is the scenario's own method's
    plan, made before that warm-up (after only its own kernels were loaded,
    ``first_warmup``), and ``first_path_s`` the wall seconds from the demo's start to it.
    """

    table: str
    plot: FsPath
    summary: FsPath
    rows: list[ComparisonRow] = field(default_factory=list)
    drive_summary: str = ""
    drive_files: tuple[FsPath, ...] = ()
    warmup: WarmupReport | None = None
    first_path: PlanResult | None = None
    first_path_s: float = math.nan
    first_warmup: WarmupReport | None = None


def demo_variants() -> list[tuple[str, str, dict[str, Any]]]:
    """Every registered method, plus A* with the report's tuned heuristic weight 20."""
    out: list[tuple[str, str, dict[str, Any]]] = []
    for m in available_methods():
        out.append((m, m, {}))
        if m == "astar":
            out.append(("astar (w=20)", m, {"heuristic_weight": 20.0}))
    return out


def run_demo(
    out_dir: str | FsPath = "terrapath-demo",
    *,
    runs: int = 5,
    animate: bool = True,
    on_first_path: Callable[[PlanResult, float], None] | None = None,
) -> DemoReport:
    """Plan ``seed-field`` with every method and drive ``seed-field-hidden``; write the results.

    Writes ``seed-field.png`` (every method's path), ``drive.png`` and ``drive.gif`` (the drive),
    ``drive.jsonl`` (its log) and ``summary.md`` (both tables) into ``out_dir``.

    Parameters
    ----------
    out_dir : path
        Folder for the outputs (created if missing).
    runs : int
        Timed runs per method after one warm-up run; the table shows the median.
    animate : bool
        Also render the drive as an animated GIF (a few seconds).
    on_first_path : callable, optional
        Called with the first path's :class:`~terrapath.search.result.PlanResult` (the
        scenario's own method, A*) and the wall seconds since the demo started, as soon as it
        is planned: before the other methods' kernels are compiled or loaded.
    """
    from .drive.warmup import warm_first, warm_up
    from .search.planner import plan_scenario

    t0 = time.perf_counter()
    out = FsPath(out_dir)
    bad = next((p for p in (out, *out.parents) if p.exists() and not p.is_dir()), None)
    if bad is not None:  # before the warm-up and the plans, not at the first write
        raise InvalidParameter(
            f"out_dir: {str(out)!r}: {str(bad)!r} is a file; expected a folder (or none)"
        )
    out.mkdir(parents=True, exist_ok=True)
    scn = load_scenario("seed-field")
    # The first path: only its own method's kernels compiled (first run only) or loaded first.
    first_warmup = warm_first(
        scn.planner.method,
        dict(scn.planner.options),
        uniform=scn.grid.is_uniform,
        terrain="elevation" in scn.grid.layers,
        vehicle=scn.vehicle,
    )
    first = plan_scenario(scn)
    first_s = time.perf_counter() - t0
    if on_first_path is not None:
        on_first_path(first, first_s)
    from . import viz  # matplotlib: after the first path
    from .drive import drive
    from .viz.animate import animate_drive, plot_drive

    hidden = load_scenario("seed-field-hidden")
    # Every other kernel compiled (first run only) or loaded before anything is timed.
    warmup = warm_up(available_methods(), drive=[hidden.planner.method], replanners=["incremental"])
    rows = compare_methods(scn, demo_variants(), runs=runs)
    table = format_table(rows)
    plot = out / "seed-field.png"
    ax = viz.plot_scenario(
        scn, {r.label: r.result.path for r in rows}, title="seed-field: every method"
    )
    viz.save_figure(ax, plot)
    log = drive(hidden, "incremental", 0)
    drive_files = [
        viz.save_figure(plot_drive(log, hidden), out / "drive.png"),
        log.save_jsonl(out / "drive.jsonl"),
    ]
    if animate:
        drive_files.append(animate_drive(log, hidden, out / "drive.gif"))
    summary = out / "summary.md"
    summary.write_text(
        f"# terrapath demo: {scn.name}\n\n"
        f"{scn.grid.nx} x {scn.grid.ny} cells at {scn.grid.resolution:g} m, start {scn.start}, goal {scn.goal}.\n\n"
        f"{table}\n\n"
        f"## Driving {hidden.name} (incremental re-planning)\n\n{log.summary()}\n",
        encoding="utf-8",
    )
    return DemoReport(
        table=table,
        plot=plot,
        summary=summary,
        rows=rows,
        drive_summary=log.summary(),
        drive_files=tuple(drive_files),
        warmup=warmup,
        first_path=first,
        first_path_s=first_s,
        first_warmup=first_warmup,
    )
