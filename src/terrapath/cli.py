"""The ``terrapath`` command.

Exit codes: 0 success, 1 no path (or a limit hit before the goal), 2 invalid input. Errors are one
line on stderr (``terrapath: error: ...``), never a traceback.

Examples
--------
``terrapath demo`` plans the embedded field with every method and writes a plot and a table;
``terrapath plan seed-field --plot field.png --out path.geojson``;
``terrapath plan yard.map --start 3 4 --goal 60 40``;
``terrapath show seed-field --plot field.png``.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path as FsPath
from typing import Any, NoReturn

from .maps.io import registered_suffixes

__all__ = ["main"]

EXIT_OK, EXIT_NO_PATH, EXIT_INVALID = 0, 1, 2


class _UsageError(Exception):
    """Raised by the argument parser instead of printing usage and exiting."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise _UsageError(message)


def _parse_option(text: str) -> tuple[str, Any]:
    import yaml

    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise _UsageError(f"--option: expected KEY=VALUE, got {text!r}")
    try:
        parsed = yaml.safe_load(value) if value.strip() else None
    except yaml.YAMLError:
        parsed = value
    return key.strip().replace("-", "_"), parsed


def _build_parser() -> _Parser:
    # The registry and the drive options import no kernels (the CLI starts fast).
    from terrapath.drive.options import REPLANNERS
    from terrapath.search.registry import available_methods, method_replanners

    p = _Parser(prog="terrapath", description="Plan drivable paths over terrain-cost maps.")
    p.add_argument("--version", action="store_true", help="print the version and exit")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    def target_args(sp: argparse.ArgumentParser) -> None:
        sp.add_argument(
            "scenario",
            metavar="SCENARIO",
            help="built-in scenario name, scenario YAML, or map file ("
            + ", ".join(registered_suffixes())
            + "; a .yaml is a scenario unless it is a ROS map_server map)",
        )
        sp.add_argument("--start", nargs=2, type=float, metavar=("X", "Y"), help="start in metres")
        sp.add_argument("--goal", nargs=2, type=float, metavar=("X", "Y"), help="goal in metres")
        sp.add_argument(
            "--heading", type=float, metavar="DEG", help="start heading, degrees CCW from east"
        )
        sp.add_argument(
            "--crop",
            action="store_true",
            help="with --plot (or drive's --animate): show only the mapped area (the cells that "
            "are not unknown, or not lethal, with a margin) and the start, goal and paths",
        )

    def vehicle_args(sp: argparse.ArgumentParser, inflate_note: str = "") -> None:
        from terrapath.motion.presets import VEHICLE_PRESETS

        sp.add_argument(
            "--vehicle",
            metavar="NAME|FILE.yaml",
            help=f"the vehicle: a preset ({', '.join(VEHICLE_PRESETS)}) or a YAML file of "
            "Vehicle fields, optionally with 'preset:' (default: the scenario's, else quad-bike)",
        )
        sp.add_argument(
            "--goal-heading",
            type=float,
            metavar="DEG",
            help="goal heading, degrees CCW from east, for the car-like methods (default: the "
            "scenario's, else any)",
        )
        sp.add_argument(
            "--inflate",
            type=float,
            metavar="M",
            help="inflate the map by this radius in metres for every method, instead of the "
            "vehicle's half width (point methods) or none (hybrid-astar, which checks the body)"
            + inflate_note,
        )
        sp.add_argument(
            "--unknown-cost",
            type=float,
            metavar="C",
            help="cost per metre of unknown cells of a ROS map_server map (default 10; inf: "
            "unknown space is lethal)",
        )

    sp = sub.add_parser("plan", help="plan one path")
    target_args(sp)
    vehicle_args(sp)
    sp.add_argument(
        "--method",
        help=f"planning method, one of {', '.join(available_methods())} "
        "(default: the scenario's, else astar)",
    )
    sp.add_argument(
        "-o",
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="method option, e.g. -o heuristic_weight=2 (repeatable)",
    )
    sp.add_argument(
        "--objective",
        choices=("cost", "time"),
        default="cost",
        help="what the method minimises: the path's cost (default) or its drive time with the "
        "scenario's speed model (the summary shows the drive time with either)",
    )
    sp.add_argument(
        "--plot",
        metavar="PNG",
        help="write a plot of the map and path (over hillshade and contours on a map with elevation)",
    )
    sp.add_argument(
        "--speed-profile",
        metavar="PNG",
        help="write the path's speed profile (speed and its limits, which one binds, and time "
        "along the path) with the scenario's vehicle and speed model",
    )
    sp.add_argument("--out", metavar="FILE", help="write the path (.csv, .geojson or .json)")
    sp.add_argument(
        "--show-expanded",
        action="store_true",
        help="with --plot: mark the expanded cells (astar; sets -o record_expanded=true)",
    )
    sp.add_argument(
        "--lonlat",
        action="store_true",
        help="--start and --goal are GPS longitude and latitude in degrees (WGS84), converted "
        "to the map's CRS (the map needs one)",
    )
    sp.add_argument(
        "--dem",
        action="store_true",
        help="read SCENARIO (.tif, .tiff, .npy, .npz) as an elevation model: tp.load_dem, then "
        "tp.terrain_grid with the default TerrainModel and vehicle (automatic for a GeoTIFF in "
        "longitude/latitude)",
    )

    sp.add_argument(
        "--scen",
        metavar="FILE.scen",
        help="plan the queries of a Moving AI .scen file on SCENARIO (its .map; rows counted "
        "from the top as the file does, converted to terrapath cells) with --index, on the map "
        "as it is (no inflation), and print the published optimum beside each result",
    )
    sp.add_argument(
        "--index",
        metavar="K|A:B|all",
        help="with --scen: query K (0-based, the file's order), the range A:B (B excluded) or "
        "all; a range reports the share of queries whose cost matches the published optimal "
        "length within 1e-6 relative",
    )

    ss = sub.add_parser("show", help="plot a scenario or map")
    target_args(ss)
    ss.add_argument("--plot", metavar="PNG", required=True, help="output image")

    sc = sub.add_parser("compare", help="plan with several methods; table and overlay plot")
    target_args(sc)
    vehicle_args(sc, " (the same map for every method compared)")
    sc.add_argument(
        "--methods",
        default="all",
        help=f"comma-separated methods of {', '.join(available_methods())} (default: all)",
    )
    sc.add_argument("--plot", metavar="PNG", help="write all paths overlaid on the map")
    sc.add_argument(
        "--table", choices=("md", "csv"), default="md", help="table format (default md)"
    )
    sc.add_argument(
        "--runs", type=int, default=5, metavar="N", help="timed runs per method (median; default 5)"
    )
    sc.add_argument(
        "--objective",
        choices=("cost", "time"),
        default="cost",
        help="what every method minimises: the path's cost (default) or its drive time with "
        "the scenario's speed model; the table shows both cost and drive time",
    )

    sv = sub.add_parser(
        "drive", help="drive a scenario, discovering obstacles and re-planning on-line"
    )
    target_args(sv)  # a map file drives with --start/--goal (nothing hidden on it)
    vehicle_args(
        sv,
        "; the drive's tracking margin (drive.replan.safety_margin_m) is added as without it",
    )
    sv.add_argument(
        "--method",
        help=f"planning method of the drive, one of {', '.join(available_methods())} "
        "(default: the scenario's planner.method)",
    )
    sv.add_argument(
        "--replanner",
        choices=REPLANNERS,
        help="re-planner (default: the scenario's, else the method's default: incremental where "
        "it has an incremental planner, else full); each method's re-planners: "
        + "; ".join(f"{m} {'/'.join(r)}" for m, r in method_replanners().items()),
    )
    sv.add_argument(
        "--seed", type=int, help="seed of the obstacle roulette (default: the scenario's, else 0)"
    )
    sv.add_argument("--animate", metavar="GIF|MP4", help="write an animation of the drive")
    sv.add_argument("--log", metavar="JSONL", help="write the drive log as JSON lines")
    sv.add_argument("--plot", metavar="PNG", help="write the driven trajectory over the final map")

    sd = sub.add_parser(
        "demo", help="plan the embedded seed-field with every method; write plot and table"
    )
    sd.add_argument(
        "--out",
        metavar="DIR",
        default="terrapath-demo",
        help="output folder (default: terrapath-demo)",
    )

    so = sub.add_parser("options", help="list a method's (or component's) options and ranges")
    so.add_argument(
        "component",
        metavar="METHOD",
        help="a planning method, drive, drive.sensor|roulette|tracker|speed|replan, vehicle, "
        "field or inflation",
    )
    so.add_argument("--markdown", action="store_true", help="print a Markdown table")

    se = sub.add_parser("serve", help="live web view and HTTP planning API (terrapath[web])")
    se.add_argument(
        "scenario",
        nargs="?",
        metavar="SCENARIO|MAP",
        help="opened first; with the built-ins, the only file the server reads (default: "
        "seed-field)",
    )
    se.add_argument("--host", default="127.0.0.1", help="address (default 127.0.0.1: this host)")
    se.add_argument("--port", type=int, default=8765, help="TCP port (default 8765)")
    se.add_argument("--open", action="store_true", help="open the page in a browser")

    from terrapath.experiments.cli import add_sweep_parsers

    add_sweep_parsers(sub, _Parser)
    return p


def _target(args: argparse.Namespace) -> Any:
    """The scenario named by SCENARIO, with --start/--goal/--heading applied."""
    import terrapath as tp
    from terrapath.scenarios import from_map

    name = args.scenario
    dem = getattr(args, "dem", False)  # plan's flags; show and compare have none
    start, goal = args.start, args.goal
    if tp.scenarios.is_scenario(name) and not dem:
        scn = tp.load_scenario(name)
        start, goal = _lonlat_points(args, scn.grid)
        for what, pt in (("start", start), ("goal", goal)):
            if pt is not None:  # on the map (show plots it; plan checks lethal cells)
                scn.grid.world_to_cell(pt[0], pt[1], what=what)
    else:
        if dem:
            _check_dem_name(name)
        if args.start is None or args.goal is None:
            raise _UsageError(
                f"SCENARIO {name!r} is a map file: --start X Y and --goal X Y are required"
            )
        grid = _dem_grid(args) if dem or _is_geographic(name) else _load_map_file(args, name)
        start, goal = _lonlat_points(args, grid)
        scn = from_map(grid, name=FsPath(name).name, start=start, goal=goal)
    changes: dict[str, Any] = {}
    if start is not None:
        changes["start"] = (start[0], start[1])
    if goal is not None:
        changes["goal"] = (goal[0], goal[1])
    if args.heading is not None:
        if not math.isfinite(args.heading):
            raise tp.InvalidParameter(f"--heading: must be finite degrees, got {args.heading}")
        changes["heading"] = math.remainder(math.radians(args.heading), 2 * math.pi)
    changes.update(_vehicle_changes(args))
    vehicle = changes.pop("vehicle", None)
    if vehicle is not None:  # a map with elevation: its terrain cost is the new vehicle's
        scn = scn.with_vehicle(vehicle)
    return dataclasses.replace(scn, **changes) if changes else scn


def _is_geographic(name: str) -> bool:
    from terrapath.maps.dem import is_geographic_raster

    return is_geographic_raster(name)


def _check_dem_name(name: str) -> None:
    from terrapath.maps.dem import DEM_SUFFIXES

    if FsPath(name).suffix.lower() not in DEM_SUFFIXES:
        raise _UsageError(
            f"--dem: expected an elevation file ({', '.join(DEM_SUFFIXES)}), got {name!r}"
        )


def _dem_grid(args: argparse.Namespace) -> Any:
    """plan --dem (or a GeoTIFF in lon/lat): load_dem, then terrain_grid; notes the CRS on args."""
    from terrapath.maps.dem import read_dem
    from terrapath.maps.traversability import TerrainModel, terrain_grid
    from terrapath.motion.vehicle import Vehicle

    name = args.scenario
    _check_dem_name(name)
    dem, info = read_dem(name)
    args.dem_note = info.describe()
    return terrain_grid(dem, TerrainModel(), _cli_vehicle(args) or Vehicle())


def _cli_vehicle(args: argparse.Namespace) -> Any:
    """--vehicle NAME|FILE.yaml as a Vehicle (None without the flag); loaded once per run."""
    name = getattr(args, "vehicle", None)
    if name is None:
        return None
    if getattr(args, "vehicle_obj", None) is None:
        import terrapath as tp
        from terrapath.motion.presets import load_vehicle

        try:
            args.vehicle_obj = load_vehicle(name)
        except tp.InvalidParameter as exc:
            msg = str(exc)
            raise tp.InvalidParameter(
                f"--{msg}" if msg.startswith("vehicle: ") else f"--vehicle: {msg}"
            ) from None
    return args.vehicle_obj


def _load_map_file(args: argparse.Namespace, name: str) -> Any:
    """tp.load_map of a map file, with --unknown-cost for a ROS map_server map."""
    import terrapath as tp

    unknown = getattr(args, "unknown_cost", None)
    if unknown is None:
        return tp.load_map(name)
    if FsPath(name).suffix.lower() not in (".yaml", ".yml"):
        raise tp.InvalidParameter(
            f"--unknown-cost: only ROS map_server maps (.yaml) have unknown cells, got {name!r}"
        )
    if math.isnan(unknown) or unknown <= 0:
        raise tp.InvalidParameter(
            f"--unknown-cost: must be a cost per metre > 0, or inf for lethal unknown space, "
            f"got {unknown:g}"
        )
    args.unknown_cost_used = True
    return tp.load_map(name, unknown_cost=unknown)


def _vehicle_changes(args: argparse.Namespace) -> dict[str, Any]:
    """The scenario fields --vehicle and --goal-heading set (checks --inflate and --unknown-cost)."""
    import terrapath as tp

    changes: dict[str, Any] = {}
    vehicle = _cli_vehicle(args)
    if vehicle is not None:
        changes["vehicle"] = vehicle
    goal_heading = getattr(args, "goal_heading", None)
    if goal_heading is not None:
        if not math.isfinite(goal_heading):
            raise tp.InvalidParameter(f"--goal-heading: must be finite degrees, got {goal_heading}")
        changes["goal_heading"] = math.remainder(math.radians(goal_heading), 2 * math.pi)
    inflate = getattr(args, "inflate", None)
    if inflate is not None and not (math.isfinite(inflate) and inflate >= 0):
        raise tp.InvalidParameter(
            f"--inflate: must be a finite radius >= 0 in metres, got {inflate:g}"
        )
    if getattr(args, "unknown_cost", None) is not None and not getattr(
        args, "unknown_cost_used", False
    ):
        raise tp.InvalidParameter(
            f"--unknown-cost: only ROS map_server maps (.yaml) have unknown cells; "
            f"{args.scenario!r} is a scenario or an elevation model"
        )
    return changes


def _check_method_options(method: str, options: dict[str, Any]) -> None:
    """Every -o KEY must be an option of the method: one line naming it otherwise."""
    import terrapath as tp
    from terrapath.search.registry import get_method

    valid = {f.name for f in dataclasses.fields(get_method(method, "--method").options_class())}
    flags = {
        "goal_heading": "--goal-heading DEG",
        "heading": "--heading DEG",
        "start": "--start X Y",
        "goal": "--goal X Y",
        "vehicle": "--vehicle NAME|FILE.yaml",
        "method": "--method NAME",
        "inflate": "--inflate M",
        "inflate_m": "--inflate M",
        "unknown_cost": "--unknown-cost C",
    }
    for key in options:
        if key not in valid:
            hint = f"; use {flags[key]}" if key in flags else ""
            raise tp.InvalidParameter(
                f"-o {key}: not an option of method {method!r}{hint}; its options are "
                f"{', '.join(sorted(valid))} (terrapath options {method})"
            )


def _needs_plot(args: argparse.Namespace, *flags: str) -> None:
    """Flags that change the plot only (``--crop``, ``--show-expanded``) need ``--plot``."""
    if getattr(args, "plot", None):
        return
    for f in flags:
        if getattr(args, f, False):
            raise _UsageError(
                f"--{f.replace('_', '-')}: changes the plot only; give --plot FILE.png too"
            )


def _check_records_expanded(method: str) -> None:
    """``--show-expanded`` needs a method with the ``record_expanded`` option."""
    import terrapath as tp
    from terrapath.search.registry import available_methods, get_method

    def records(m: str) -> bool:
        fields = dataclasses.fields(get_method(m, "--method").options_class())
        return any(f.name == "record_expanded" for f in fields)

    if not records(method):
        able = [m for m in available_methods() if records(m)]
        raise tp.InvalidParameter(
            f"--show-expanded: method {method!r} does not record its expanded cells (it has no "
            f"record_expanded option); methods that do: {', '.join(able)}"
        )


def _lonlat_points(args: argparse.Namespace, grid: Any) -> tuple[Any, Any]:
    """--start/--goal, converted from longitude/latitude with ``grid.from_lonlat`` (--lonlat)."""
    import terrapath as tp

    if not getattr(args, "lonlat", False):
        return args.start, args.goal
    if grid.crs is None:
        raise tp.InvalidParameter(
            f"--lonlat: the map of {args.scenario!r} has no CRS, so longitude/latitude cannot be "
            "converted; give a georeferenced map (GeoTIFF, .npz with crs) or --start/--goal in metres"
        )
    out: list[Any] = []
    for flag, pt in (("--start", args.start), ("--goal", args.goal)):
        if pt is None:
            out.append(None)
            continue
        try:
            out.append(grid.from_lonlat(pt[0], pt[1]))
        except tp.InvalidParameter as exc:
            raise tp.InvalidParameter(f"--lonlat {flag}: {exc}") from None
    return out[0], out[1]


def _cmd_plan(args: argparse.Namespace) -> int:
    import terrapath as tp
    from terrapath.search.planner import plan_scenario

    if getattr(args, "scen", None) is not None:
        return _cmd_plan_scen(args)
    if getattr(args, "index", None) is not None:
        raise _UsageError("--index: picks queries of a --scen FILE.scen; give --scen too")
    _needs_plot(args, "show_expanded", "crop")
    # every output checked before anything is loaded or planned
    if args.out:
        from terrapath.path.export import PATH_FORMATS

        if FsPath(args.out).suffix.lower() not in PATH_FORMATS:
            raise tp.InvalidParameter(
                f"--out: unsupported path format {FsPath(args.out).suffix!r}; expected one of {', '.join(PATH_FORMATS)}"
            )
    _check_outputs(args, "plot", "speed_profile", "out")
    options = dict(_parse_option(o) for o in args.option)
    t_map = time.perf_counter()
    scn = _target(args)
    map_s = time.perf_counter() - t_map
    _check_method_options(args.method or scn.planner.method, options)
    if args.show_expanded:
        _check_records_expanded(args.method or scn.planner.method)
        options["record_expanded"] = True
    name = args.method or scn.planner.method
    kernel_opts = dict(scn.planner.options) if name == scn.planner.method else {}
    kernel_opts.update(options)
    kernels_s = _load_kernels(
        name,
        kernel_opts,
        terrain="elevation" in scn.grid.layers or args.objective == "time",
        uniform=scn.grid.is_uniform,
        vehicle=scn.vehicle,
    )
    with _Busy(f"planning {name}", _time_budget(name, kernel_opts)):
        res = plan_scenario(
            scn, method=args.method, inflate_m=args.inflate, objective=args.objective, **options
        )
    note = getattr(args, "dem_note", None)  # "elevation model (reprojected to EPSG:...)"
    line = _plan_summary(res, map_s, kernels_s)
    print(f"{line}; {note}" if note else line)
    if args.out and res.path is not None:
        from terrapath.path.export import save_path

        save_path(res.path, args.out, result=res, crs=scn.grid.crs)
    if args.plot:
        from terrapath import viz

        ax = viz.plot_scenario(
            scn,
            {res.method: res.path},
            title=f"{scn.name}: {res.method} ({res.status.value})",
            crop=args.crop,
        )
        if "expanded_xy" in res.stats:
            viz.plot_expanded(res.stats["expanded_xy"], ax=ax)
            ax.legend(loc="best", fontsize=8, framealpha=0.85)
        viz.save_figure(ax, args.plot)
    if args.speed_profile:
        _write_speed_profile(scn, res, args.speed_profile)
    return EXIT_OK if res.reached_goal else EXIT_NO_PATH


def _scen_indices(text: str | None, n: int) -> tuple[list[int], bool]:
    """``--index`` as query indices into ``n`` queries, and whether it named a batch."""
    if text is None:
        raise _UsageError("--scen: give --index K (0-based), a range A:B or all")
    t = text.strip().lower()
    if t == "all":
        return list(range(n)), True
    try:
        if ":" in t:
            a, _, b = t.partition(":")
            lo, hi = int(a) if a else 0, int(b) if b else n
            if not 0 <= lo < hi <= n:
                raise ValueError
            return list(range(lo, hi)), True
        k = int(t)
    except ValueError:
        raise _UsageError(
            f"--index: expected K, A:B or all with 0 <= A < B <= {n} (the file has {n} queries), "
            f"got {text!r}"
        ) from None
    if not 0 <= k < n:
        raise _UsageError(f"--index: expected 0 <= K < {n} (the file has {n} queries), got {k}")
    return [k], False


def _cmd_plan_scen(args: argparse.Namespace) -> int:
    """``plan MAP.map --scen FILE.scen --index K|A:B|all``: Moving AI queries on their map."""
    import terrapath as tp
    from terrapath.maps.io import movingai_to_cell, read_movingai_scen
    from terrapath.search.planner import plan

    ignored = (  # the queries' own endpoints, on the map as it is, with a point body
        "start",
        "goal",
        "heading",
        "goal_heading",
        "lonlat",
        "dem",
        "plot",
        "speed_profile",
        "out",
        "show_expanded",
        "crop",
        "vehicle",
        "inflate",
        "unknown_cost",
    )
    for flag in ignored:
        value = getattr(args, flag, None)
        if value is not None and value is not False:
            raise _UsageError(
                f"--scen: plans the file's own queries; --{flag.replace('_', '-')} "
                "cannot be combined with it"
            )
    if getattr(args, "objective", "cost") != "cost":
        raise _UsageError(
            "--scen: the published optima are lengths; --objective time cannot be combined with it"
        )
    if FsPath(args.scenario).suffix.lower() != ".map":
        raise _UsageError(
            f"--scen: SCENARIO must be the Moving AI .map of the queries, got {args.scenario!r}"
        )
    method = args.method or "astar"
    options = dict(_parse_option(o) for o in args.option)
    _check_method_options(method, options)
    t_map = time.perf_counter()
    grid = tp.load_map(args.scenario)
    queries = read_movingai_scen(args.scen)
    map_s = time.perf_counter() - t_map
    if not queries:
        raise tp.InvalidMap(f"--scen: {args.scen}: holds no queries")
    picked, batch = _scen_indices(args.index, len(queries))
    kernels_s = _load_kernels(method, options, terrain=False, uniform=grid.is_uniform)
    rows = []
    bar = None
    if batch and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=len(picked), desc=f"{FsPath(args.scen).name}", unit="query", leave=False)
    try:
        for k in picked:
            q = queries[k]
            if (q.width, q.height) != (grid.nx, grid.ny):
                raise tp.InvalidMap(
                    f"--scen: {args.scen}: query {k} is for a {q.width} x {q.height} map "
                    f"({q.map}); {args.scenario} is {grid.nx} x {grid.ny}"
                )
            start = grid.cell_center(*movingai_to_cell(q.start_x, q.start_y, grid.ny))
            goal = grid.cell_center(*movingai_to_cell(q.goal_x, q.goal_y, grid.ny))
            res = plan(grid, start, goal, method, options=options)
            opt = q.optimal_length * grid.resolution
            match = res.reached_goal and abs(res.cost - opt) <= 1e-6 * max(1.0, opt)
            rows.append((k, q, res, opt, match))
            if bar is not None:
                bar.update()
    finally:
        if bar is not None:
            bar.close()
    if not batch:
        k, q, res, opt, match = rows[0]
        print(_plan_summary(res, map_s, kernels_s))
        rel = (res.cost - opt) / opt if opt > 0 else 0.0
        verdict = "matches" if match else f"differs by {rel:+.3g} relative"
        print(
            f"query {k} (bucket {q.bucket}): Moving AI cell ({q.start_x}, {q.start_y}) -> "
            f"({q.goal_x}, {q.goal_y}), published optimum {q.optimal_length:.6f}; the cost "
            f"{verdict}"
        )
        return EXIT_OK if res.reached_goal else EXIT_NO_PATH
    reached = sum(r[2].reached_goal for r in rows)
    matched = sum(r[4] for r in rows)
    worst = max(
        (abs(r[2].cost - r[3]) / max(1.0, r[3]) for r in rows if r[2].reached_goal), default=0.0
    )
    times = sorted(r[2].elapsed_s for r in rows)
    print(
        f"{method} on {FsPath(args.scenario).name}, {len(rows)} queries of "
        f"{FsPath(args.scen).name}: {reached} reached, {matched} match the published optimum "
        f"within 1e-6 relative ({100.0 * matched / len(rows):.1f} %), worst relative difference "
        f"{worst:.3g}, median {times[len(times) // 2] * 1e3:.2f} ms per query"
    )
    return EXIT_OK if reached == len(rows) else EXIT_NO_PATH


def _plan_summary(res: Any, map_s: float, kernels_s: float) -> str:
    """The plan's one summary line: the planning time alone, the loading times beside it.

    ``res.elapsed_s`` is the plan itself (its kernels were loaded beforehand by
    :func:`_load_kernels`); reading the map or scenario and loading the kernels are named
    separately, each when it took at least a millisecond.
    """
    loads = [f"{what} {s * 1e3:.0f} ms" for what, s in (("map", map_s), ("kernels", kernels_s))]
    loads = [t for t, s in zip(loads, (map_s, kernels_s), strict=True) if s >= 1e-3]
    return (
        f"{res.method}: {res.status.value}, cost {res.cost:.3f}, length {res.length:.3f} m, "
        f"planned in {res.elapsed_s * 1e3:.2f} ms"
        + (f" (loading: {', '.join(loads)})" if loads else "")
        + f", {res.expansions} expansions"
        + (f", drive time {res.drive_time_s:.1f} s" if math.isfinite(res.drive_time_s) else "")
    )


def _load_kernels(
    name: str, opts: dict[str, Any], *, terrain: bool, uniform: bool = False, vehicle: Any = None
) -> float:
    """Load (or, on a first run, compile) the kernels a plan will call; wall seconds.

    One tiny query of method ``name`` with the plan's options ``opts`` (on a map with
    elevation when ``terrain``, of one cost when ``uniform``: A*'s jump points), so that the plan's own time counts no loading. On a terminal,
    a line says so when this takes longer than a second (a cold numba cache compiles for
    minutes).
    """
    from terrapath.search import warmup as sw
    from terrapath.search.planner import plan
    from terrapath.search.registry import get_method

    get_method(name)  # an unknown method is the plan's error, not the warm-up's
    t0 = time.perf_counter()
    with _slow_notice("loading kernels (compiled on the first run only)"):
        try:
            plan(
                sw.tiny_map(uniform=uniform and not terrain, elevation=terrain),
                sw.TINY_START,
                sw.TINY_GOAL,
                name,
                heading=0.0,
                vehicle=vehicle,
                options=opts,
            )
        except Exception:  # the real plan reports its own error
            pass
    return time.perf_counter() - t0


@contextlib.contextmanager
def _slow_notice(text: str, after_s: float = 1.0) -> Any:
    """On a terminal (stderr), print ``text`` if the block is still running after ``after_s``."""
    if not sys.stderr.isatty():
        yield
        return
    import threading

    def show() -> None:
        print(f"{text} ...", file=sys.stderr, flush=True)

    timer = threading.Timer(after_s, show)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


_IMAGE_FLAGS = ("plot", "speed_profile")


def _check_outputs(args: argparse.Namespace, *flags: str) -> None:
    """Refuse an output path that cannot be written, before any work is done.

    Images (``--plot``, ``--speed-profile``) need an extension matplotlib writes; every output
    needs a folder that is one (or can be made) and may be written, and must not be a folder.
    """
    for f in flags:
        value = getattr(args, f, None)
        if not value:
            continue
        flag = f"--{f.replace('_', '-')}"
        if f in _IMAGE_FLAGS:
            from terrapath.viz.plot import check_image_path

            check_image_path(value, flag)
        _check_writable(value, flag)


def _check_writable(value: str, flag: str, *, folder: bool = False) -> None:
    """``value`` names a file (a folder when ``folder``) this process can create or replace."""
    import os

    import terrapath as tp

    out = FsPath(value)
    if out.exists() and out.is_dir() != folder:
        want = "a folder" if folder else "a file name"
        got = "a folder" if out.is_dir() else "a file"
        raise tp.InvalidParameter(f"{flag}: {value!r} is {got}; expected {want}")
    if folder and out.is_dir():
        if not os.access(out, os.W_OK | os.X_OK):
            raise tp.InvalidParameter(f"{flag}: {value!r}: cannot write into this folder")
        return
    for parent in out.parents:  # the nearest existing folder must be one, and writable
        if parent.exists():
            if not parent.is_dir():
                raise tp.InvalidParameter(
                    f"{flag}: {value!r}: {str(parent)!r} is a file, not a folder"
                )
            if not os.access(parent, os.W_OK | os.X_OK):
                raise tp.InvalidParameter(
                    f"{flag}: {value!r}: cannot write into the folder {str(parent)!r}"
                )
            return


def _write_speed_profile(scn: Any, res: Any, filename: str) -> None:
    """plan --speed-profile: tp.drive_time of the planned path, plotted with its limits."""
    if res.path is None:
        print("terrapath: --speed-profile: no path, nothing written", file=sys.stderr)
        return
    from terrapath import viz
    from terrapath.motion.speed import SpeedModel
    from terrapath.path.timing import drive_time, speed_limits

    speed = getattr(scn, "speed_model", None) or SpeedModel()
    prof = drive_time(scn.grid, res.path, scn.vehicle, speed)
    lim = speed_limits(scn.grid, res.path, scn.vehicle, speed)
    ax = viz.plot_speed_profile(prof, limits=lim, title=f"{scn.name}: {res.method}")
    viz.save_figure(ax, filename)


def _cmd_show(args: argparse.Namespace) -> int:
    import terrapath as tp
    from terrapath import viz

    _check_outputs(args, "plot")
    if args.start is None and args.goal is None and not tp.scenarios.is_scenario(args.scenario):
        # A map file without endpoints: just the map.
        name = args.scenario
        grid = _dem_grid(args) if _is_geographic(name) else tp.load_map(name)
        viz.save_figure(viz.plot_map(grid, title=FsPath(name).name, crop=args.crop), args.plot)
        title = FsPath(name).name
    else:
        scn = _target(args)
        viz.save_figure(viz.plot_scenario(scn, crop=args.crop), args.plot)
        grid, title = scn.grid, scn.name
    print(f"{title}: {grid.nx} x {grid.ny} cells at {grid.resolution:g} m -> {args.plot}")
    return EXIT_OK


def _cmd_compare(args: argparse.Namespace) -> int:
    from terrapath.compare import compare_methods, format_table, parse_methods, table_caption

    if args.runs < 1:
        raise _UsageError(f"--runs: must be >= 1, got {args.runs}")
    methods = parse_methods(args.methods)
    twice = sorted({m for m in methods if methods.count(m) > 1})
    if twice:
        raise _UsageError(f"--methods: {', '.join(map(repr, twice))} listed more than once")
    _needs_plot(args, "crop")
    _check_outputs(args, "plot")
    scn = _target(args)
    objective = getattr(args, "objective", "cost")
    with _Busy(f"comparing on {scn.name}") as busy:
        rows = compare_methods(
            scn,
            methods,
            runs=args.runs,
            objective=objective,
            inflate_m=args.inflate,
            progress=lambda label, i, n: busy.describe(f"comparing: {label} ({i + 1}/{n})"),
        )
    print(format_table(rows, args.table))
    if args.table == "md":  # the CSV names the objective in a column
        inflated = (
            f"; every method on the map inflated by {args.inflate:g} m (--inflate)"
            if args.inflate is not None
            else ""
        )
        print(f"\n{table_caption(scn, rows)}{inflated}")
    if args.plot:
        from terrapath import viz

        ax = viz.plot_scenario(
            scn,
            {r.label: r.result.path for r in rows},
            title=f"{scn.name}: methods compared (objective: {objective})",
            crop=args.crop,
        )
        viz.save_figure(ax, args.plot)
    return EXIT_OK if any(r.result.reached_goal for r in rows) else EXIT_NO_PATH


def _cmd_drive(args: argparse.Namespace) -> int:
    import terrapath as tp
    from terrapath.drive import drive

    if args.animate and FsPath(args.animate).suffix.lower() not in (".gif", ".mp4"):
        raise tp.InvalidParameter(f"--animate: expected a .gif or .mp4 file, got {args.animate!r}")
    if args.crop and not (args.plot or args.animate):
        raise _UsageError(
            "--crop: changes the plot only; give --plot FILE.png or --animate FILE.gif"
        )
    _check_outputs(args, "plot", "log", "animate")
    scn = _target(args)  # a scenario, or a map file with --start/--goal (and --vehicle...)
    # --inflate: the planning map's radius without the tracking margin (plan's meaning)
    replan = {"inflate_m": args.inflate} if args.inflate is not None else None
    bar = _ProgressBar(f"driving {scn.name}") if sys.stderr.isatty() else None
    try:
        with _compile_notice():
            log = drive(
                scn,
                args.replanner,
                args.seed,
                method=args.method,
                replan=replan,
                progress=bar.update if bar else None,
            )
    finally:
        if bar is not None:
            bar.close()
    print(log.summary())
    if args.log:
        log.save_jsonl(args.log)
    if args.plot or args.animate:
        from terrapath import viz
        from terrapath.viz.animate import animate_drive, plot_drive

        if args.plot:
            viz.save_figure(plot_drive(log, scn, crop=args.crop), args.plot)
        if args.animate:
            animate_drive(log, scn, args.animate, crop=args.crop)
    return EXIT_OK if log.reached else EXIT_NO_PATH


class _ProgressBar:
    """A tqdm bar over simulated seconds (terminal only), shown from the first simulated second."""

    def __init__(self, desc: str) -> None:
        self._desc = desc
        self._bar: Any = None

    def update(self, sim_time_s: float) -> None:
        if self._bar is None:  # not before the drive starts (after the kernel warm-up)
            from tqdm import tqdm

            self._bar = tqdm(
                desc=self._desc,
                unit="sim s",
                leave=False,
                bar_format="{desc}: {n:.0f} sim s [{elapsed}]",
            )
        self._bar.n = sim_time_s
        self._bar.refresh()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


class _Busy:
    """A one-line indicator of a long call (``plan``, ``compare``): a tqdm line over wall seconds.

    On a terminal (stderr) only, and only once the block has run ``after_s`` (a quick plan shows
    nothing): ``planning hybrid-astar: 3.1 s of its 10 s budget`` when the search's time budget
    (``max_time_s``) is known, else the seconds alone; :meth:`describe` changes the text (which
    method ``compare`` is on). A daemon thread redraws it every ``every_s`` while the block runs
    (the kernels release the GIL); the line is erased at the end.
    """

    def __init__(
        self,
        desc: str,
        budget_s: float | None = None,
        *,
        after_s: float = 2.0,
        every_s: float = 0.25,
    ) -> None:
        import threading

        self._desc, self._budget = desc, budget_s
        self._after, self._every = after_s, every_s
        self._t0 = time.perf_counter()
        self._bar: Any = None
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def describe(self, desc: str) -> None:
        """Show ``desc`` from the next redraw on."""
        with self._lock:
            self._desc = desc

    def _draw(self) -> None:
        from tqdm import tqdm

        with self._lock:
            if self._bar is None:
                budget = self._budget
                fmt = "{desc}: {n:.1f} s" + (
                    f" of its {budget:g} s budget" if budget is not None else ""
                )
                self._bar = tqdm(
                    total=budget,
                    initial=time.perf_counter() - self._t0,
                    file=sys.stderr,
                    leave=False,
                    bar_format=fmt,
                    desc=self._desc,
                )
            self._bar.set_description_str(self._desc, refresh=False)
            self._bar.n = time.perf_counter() - self._t0
            self._bar.refresh()

    def _run(self) -> None:
        if self._stop.wait(self._after):
            return
        while True:
            self._draw()
            if self._stop.wait(self._every):
                return

    def __enter__(self) -> _Busy:
        if sys.stderr.isatty():
            self._thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
        if self._bar is not None:
            self._bar.close()


def _time_budget(method: str, options: dict[str, Any]) -> float | None:
    """The ``max_time_s`` a plan of ``method`` with these options runs under (its default if unset)."""
    from terrapath.search.planner import method_options

    if "max_time_s" in options:
        value = options["max_time_s"]
        return float(value) if isinstance(value, (int, float)) and value > 0 else None
    fields = {f.name: f.default for f in dataclasses.fields(method_options(method))}
    default = fields.get("max_time_s")
    return float(default) if isinstance(default, (int, float)) else None


class _CompileNotice:
    """The one-line "compiling kernels (first run only)" notice: a tqdm bar over warm-up steps.

    A callback of :func:`terrapath.drive.warmup.report_progress`; the warm-up calls it only when
    some kernel is cold, so a warm cache shows nothing.
    """

    def __init__(self) -> None:
        self._bar: Any = None

    def __call__(self, p: Any) -> None:
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(
                total=p.total,
                desc="compiling kernels (first run only)",
                unit="step",
                file=sys.stderr,
                bar_format="{desc}: {bar:12} {n}/{total} [{elapsed}]{postfix}",
            )
        self._bar.n = p.done
        self._bar.set_postfix_str(p.step, refresh=False)
        self._bar.refresh()
        if p.done >= p.total:
            self._bar.close()
            self._bar = None


def _compile_notice() -> contextlib.AbstractContextManager[None]:
    """Show the compile notice for warm-ups inside the block, on a terminal (stderr) only."""
    if not sys.stderr.isatty():
        return contextlib.nullcontext()
    from terrapath.drive.warmup import report_progress

    return report_progress(_CompileNotice())


def _cmd_demo(args: argparse.Namespace) -> int:
    from terrapath.demo import run_demo

    _check_writable(args.out, "--out", folder=True)

    def first_path(res: Any, after_s: float) -> None:  # before the other methods compile
        # No drive time here: its speed-profile kernels would compile first on a cold cache.
        print(
            f"first path, {after_s:.1f} s after the start: {res.method}: {res.status.value}, "
            f"cost {res.cost:.3f}, length {res.length:.3f} m, planned in "
            f"{res.elapsed_s * 1e3:.2f} ms, {res.expansions} expansions",
            flush=True,
        )

    with _compile_notice():
        report = run_demo(args.out, on_first_path=first_path)
    print(report.table)
    print(f"drive seed-field-hidden (incremental): {report.drive_summary}")
    files = [report.plot, *report.drive_files, report.summary]
    print("wrote " + ", ".join(str(f) for f in files))
    return EXIT_OK


def _cmd_options(args: argparse.Namespace) -> int:
    from terrapath.config import options_table
    from terrapath.drive.options import OPTION_GROUPS, DriveOptions
    from terrapath.maps.costmap import InflationOptions
    from terrapath.maps.obstacles import FieldOptions
    from terrapath.motion.vehicle import Vehicle
    from terrapath.search.registry import available_methods, get_method

    classes: dict[str, type] = {"drive": DriveOptions, "vehicle": Vehicle}
    classes.update({f"drive.{key}": cls for key, cls in OPTION_GROUPS.items()})
    classes.update({"field": FieldOptions, "inflation": InflationOptions})
    name = args.component
    if name in available_methods():
        cls = get_method(name).options_class()
    elif name in classes:
        cls = classes[name]
    else:
        known = ", ".join([*available_methods(), *classes])
        raise _UsageError(f"METHOD: unknown method or component {name!r}; expected one of {known}")
    print(f"{name}: {cls.__name__}")
    print(options_table(cls, markdown=args.markdown))
    return EXIT_OK


def _cmd_serve(args: argparse.Namespace) -> int:
    from terrapath import web

    try:
        web.require_extra()
    except ImportError as exc:
        raise _UsageError(str(exc)) from None
    web.serve(args.scenario, host=args.host, port=args.port, open_browser=args.open)
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (also used as the console-script entry point)."""
    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
        if args.version:
            from terrapath import __version__

            print(f"terrapath {__version__}")
            return EXIT_OK
        if args.command is None:
            parser.print_help()
            return EXIT_INVALID
        from terrapath.experiments.cli import cmd_sweep, cmd_tune

        handler = {
            "plan": _cmd_plan,
            "show": _cmd_show,
            "compare": _cmd_compare,
            "drive": _cmd_drive,
            "demo": _cmd_demo,
            "sweep": cmd_sweep,
            "tune": cmd_tune,
            "options": _cmd_options,
            "serve": _cmd_serve,
        }[args.command]
        return handler(args)
    except _UsageError as exc:
        print(f"terrapath: error: {_one_line(str(exc))}", file=sys.stderr)
        return EXIT_INVALID
    except KeyboardInterrupt:
        print("terrapath: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # one line, no traceback, for every failure the user can fix
        from terrapath.errors import TerrapathError

        if isinstance(exc, TerrapathError):
            msg = str(exc)
        elif isinstance(exc, OSError):
            msg = f"{exc.filename or ''}: {exc.strerror or exc}".lstrip(": ")
        else:
            raise
        print(f"terrapath: error: {_one_line(msg)}", file=sys.stderr)
        return EXIT_INVALID


def _one_line(msg: str) -> str:
    """An error message as the one line the CLI promises (a multi-line one joined by '; ')."""
    return "; ".join(ln.strip() for ln in msg.splitlines() if ln.strip()) or "(no message)"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
