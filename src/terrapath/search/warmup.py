"""Compile a planning method's kernels ahead of use, on tiny maps; say which kernels are cold.

numba compiles a kernel on its first call (or loads it from the on-disk cache, which is fast).
A first call inside a timed section -- a drive's re-plan, a benchmark -- would count seconds of
compilation as planning time. :func:`warm_method` and :func:`warm_incremental` make those first
calls on purpose: tiny queries on a 24 x 24 map that reach every code path of the method that
has kernels of its own (A* on a varied map, jump point search and JPS+ with landmarks on a
uniform one; both Hybrid A* motion models and its full obstacle heuristic; both lattice
heuristics; the incremental planners' updates and repairs). :func:`kernels_of` lists, without
running anything, the kernels a method's modules refer to, and :func:`cold_kernels` those of them
numba would have to compile (no valid on-disk cache entry), so that a caller can announce a
compilation before it starts. The drive's warm-up (:mod:`terrapath.drive.warmup`) builds on these.
"""

from __future__ import annotations

import sys
import types
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from .._core import inventory
from .._core.inventory import compile_counts, jit_enabled
from ..maps.grid import GridMap
from .planner import plan
from .registry import get_method

__all__ = [
    "INCREMENTAL_KERNELS",
    "METHOD_VARIANTS",
    "cold_kernels",
    "compile_counts",
    "jit_enabled",
    "kernels_of",
    "module_of_method",
    "tiny_map",
    "warm_first_query",
    "warm_incremental",
    "warm_method",
    "warm_path_checks",
]

#: Extra option sets planned by :func:`warm_method`, per method, because they reach kernels the
#: defaults do not (each is also tried with the caller's options left out).
METHOD_VARIANTS: dict[str, tuple[dict[str, Any], ...]] = {
    "hybrid-astar": ({"motion_model": "reeds-shepp"}, {"obstacle_heuristic": "full"}),
    "steering-lattice": ({"heuristic": "euclidean"},),
}

#: The kernels each incremental planner runs (``IncrementalPlanner(method=...)``), as
#: :func:`cold_kernels` takes them.
INCREMENTAL_KERNELS: dict[str, tuple[str, ...]] = {
    "astar": ("dstar_lite.*",),
    "field-dstar": ("field_dstar_incremental.*",),
}

#: Start and goal of the tiny queries (cell centres on :func:`tiny_map`).
TINY_START = (3.5, 3.5)
TINY_GOAL = (20.5, 20.5)


def tiny_map(uniform: bool = False, *, elevation: bool = False) -> GridMap:
    """A 24 x 24 map at 1 m with a lethal wall between :data:`TINY_START` and :data:`TINY_GOAL`.

    Varied terrain (cost 1 to 2) unless ``uniform``, which A* searches with jump points instead.
    ``elevation``: with an ``elevation`` layer (a gentle slope with a ripple, passable in every
    heading), which sends every query through the terrain kernels.

    >>> g = tiny_map()
    >>> g.shape, bool(g.lethal.any()), g.is_uniform, tiny_map(uniform=True).is_uniform
    ((24, 24), True, False, True)
    >>> sorted(tiny_map(elevation=True).layers)
    ['elevation']
    """
    iy, ix = np.mgrid[0:24, 0:24]
    cost = np.ones((24, 24)) if uniform else 1.0 + 0.25 * ((ix + 2 * iy) % 5)
    cost[8:16, 11:13] = np.inf
    if not elevation:
        return GridMap(cost)
    z = 0.06 * ix + 0.03 * iy + 0.2 * np.sin(ix / 3.0) * np.cos(iy / 4.0)
    return GridMap(cost, layers={"elevation": z})


def module_of_method(method: str) -> str:
    """The module of ``method``'s adapter (imports it; compiles nothing).

    >>> module_of_method("theta-star")
    'terrapath.search.theta_star'
    """
    adapter = get_method(method).load()[0]
    return str(getattr(adapter, "__module__", "") or "")


#: The ``_core`` modules whose kernels only a query on a map with an elevation layer or for the
#: time objective calls (the adapters import them, so :func:`kernels_of` reaches them always).
TERRAIN_KERNEL_MODULES = frozenset(
    {"astar_terrain", "attitude", "terrain_moves", "terrain_segment"}
)


def kernels_of(modules: Iterable[str]) -> set[str]:
    """Names of the ``_core`` kernels that the given terrapath modules can reach, by import.

    Follows the terrapath modules, functions and classes each module's namespace holds (what it
    imports, directly or through other terrapath modules) and collects the kernels found: those
    imported by name, and every kernel of a ``_core`` module imported whole. Imports made inside
    functions are not seen; pass those modules too. Modules not imported yet are skipped.

    >>> import terrapath.path.metrics
    >>> "segment.polyline_cost" in kernels_of(["terrapath.path.metrics"])
    True
    """
    core = inventory.__name__.rsplit(".", 1)[0] + "."
    seen: set[str] = set()
    found: set[str] = set()
    todo = [m for m in modules]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        mod = sys.modules.get(name)
        if mod is None:
            continue
        for obj in list(vars(mod).values()):
            if inventory.is_kernel(obj):
                if str(obj.__module__).startswith(core):
                    found.add(inventory.kernel_name(obj))
                continue
            if isinstance(obj, types.ModuleType):
                target = obj.__name__
                if target.startswith(core):
                    found.add(target.rsplit(".", 1)[-1] + ".*")  # a whole _core module
                    continue
            elif isinstance(obj, (types.FunctionType, type)):
                target = getattr(obj, "__module__", "") or ""
                if target.startswith(core):
                    continue  # a plain helper of a _core module: its kernels come by name
            else:
                continue
            if target.startswith("terrapath.") and target not in seen:
                todo.append(target)
    return found


def cold_kernels(names: Iterable[str]) -> tuple[str, ...]:
    """Those of ``names`` (as :func:`kernels_of` gives them) that numba would compile, sorted.

    A kernel is cold when it has no on-disk cache entry valid for its current source and this
    machine, and has not been compiled or loaded in this process yet
    (:func:`terrapath._core.inventory.cached`). A whole module (``"curves.*"``), of which the
    caller may use only some kernels, is cold when none of its kernels is cached: a fresh cache,
    or a source file changed since (numba's stamp is per file).
    """
    table = inventory.kernels()
    out = []
    for n in set(names):
        if n.endswith(".*"):
            prefix = n[:-1]
            members = [d for k, d in table.items() if k.startswith(prefix)]
            if members and not any(inventory.cached(d) for d in members):
                out.append(n)
        elif n in table and not inventory.cached(table[n]):
            out.append(n)
    return tuple(sorted(out))


def warm_method(
    method: str, options: Mapping[str, Any] | Any | None = None, *, terrain: bool = False
) -> list[str]:
    """Plan tiny queries with ``method`` so that its kernels are compiled or loaded now.

    Each query's drive time (:func:`terrapath.drive_time`, what ``PlanResult.drive_time_s``
    reads) is computed too.

    Parameters
    ----------
    method : str
        A registered planning method.
    options : options dataclass or mapping, optional
        The options the real queries will use (for example a scenario's ``planner`` options); a
        query with them runs after the defaults and :data:`METHOD_VARIANTS`.
    terrain : bool, default False
        Also plan every query on a map with an ``elevation`` layer, for the ``"cost"`` and
        the ``"time"`` objective (:func:`tiny_map` ``(elevation=True)``): the terrain kernels a
        query on a DEM or for time calls (direction-dependent weights, the terrain segment and
        lattice kernels, the heuristics of the time objective).

    Returns
    -------
    list of str
        One line per query that failed (the warm-up goes on; a real query reports its own
        error). Empty when every query ran.

    Examples
    --------
    >>> warm_method("astar")
    []
    """
    get_method(method)  # an unknown name raises InvalidParameter here
    grid = tiny_map()
    problems: list[str] = []
    variants: list[dict[str, Any] | Any] = [{}]
    variants += [dict(v) for v in METHOD_VARIANTS.get(method, ())]
    if options:
        variants.append(options)
    queries: list[tuple[GridMap, dict[str, Any] | Any, str]] = [(grid, o, "cost") for o in variants]
    if method == "astar":
        queries.append((tiny_map(uniform=True), {}, "cost"))
    if terrain:
        hill = tiny_map(elevation=True)
        queries += [(hill, o, obj) for obj in ("cost", "time") for o in variants]
    from ..path.timing import drive_time

    for g, opts, objective in queries:
        try:
            if isinstance(opts, Mapping):
                res = plan(
                    g, TINY_START, TINY_GOAL, method, heading=0.0, objective=objective, **opts
                )
            else:
                res = plan(
                    g, TINY_START, TINY_GOAL, method, heading=0.0, objective=objective, options=opts
                )
            if res.path is not None:
                drive_time(g, res.path)
        except Exception as exc:  # warm-up only
            problems.append(f"{method} {opts!r} ({objective}): {type(exc).__name__}: {exc}")
    if method == "hybrid-astar":
        try:
            _grow_hybrid()
        except Exception as exc:
            problems.append(f"hybrid-astar growth: {type(exc).__name__}: {exc}")
    if method == "astar":
        try:
            from .astar import prepare_jps

            uniform = tiny_map(uniform=True)
            prepare_jps(uniform)  # JPS+ jump table and landmarks, built on demand on big maps
            plan(uniform, TINY_START, TINY_GOAL, method)
            weighted = tiny_map()
            prepare_jps(weighted)  # the landmark fields of weighted maps (A* with ALT)
            plan(weighted, TINY_START, TINY_GOAL, method)
        except Exception as exc:
            problems.append(f"astar JPS+: {type(exc).__name__}: {exc}")
    return problems


def warm_first_query(
    method: str,
    options: Mapping[str, Any] | Any | None = None,
    *,
    uniform: bool = False,
    terrain: bool = False,
    vehicle: Any = None,
) -> list[str]:
    """Plan one tiny query of ``method``, like the real one, so that only its kernels load now.

    The query :func:`warm_method` starts with, alone: the method's kernels for a map of varied
    cost (of one cost when ``uniform``: A*'s jump points; with an ``elevation`` layer when
    ``terrain``) and the caller's ``options`` -- what a first plan calls, not every variant
    the method has. The first planned path can then come before the rest compiles
    (:func:`terrapath.drive.warmup.warm_first`, ``terrapath demo``). Returns the failures as
    :func:`warm_method` does.

    >>> warm_first_query("astar")
    []
    """
    get_method(method)  # an unknown name raises InvalidParameter here
    grid = tiny_map(uniform=uniform and not terrain, elevation=terrain)
    try:
        plan(
            grid,
            TINY_START,
            TINY_GOAL,
            method,
            heading=0.0,
            vehicle=vehicle,
            options=dict(options) if isinstance(options, Mapping) else options,
        )
    except Exception as exc:  # warm-up only
        return [f"{method} {options!r} (first query): {type(exc).__name__}: {exc}"]
    return []


def _grow_hybrid() -> None:
    """Hybrid A* grows its bucket hash and its heap from Python, only past 4096 nodes (never on
    the tiny map): call those kernels with the argument types the adapter passes."""
    from .._core import hybrid_astar as K
    from .._core.heap import heap_grow, heap_new

    keys, vals = K.hash_new(8)
    K.hash_rehash(keys, vals, 16)
    heap_grow(*heap_new(4), 0)


def warm_path_checks() -> list[str]:
    """Call the path checks of :mod:`terrapath.path.metrics` once (cost, line of sight, blocking).

    >>> warm_path_checks()
    []
    """
    from ..path import metrics

    grid = tiny_map()
    xy = np.array([TINY_START, (12.0, 20.5), TINY_GOAL])
    try:
        metrics.path_cost(grid, xy)
        metrics.line_of_sight(grid, TINY_START, TINY_GOAL)
    except Exception as exc:  # warm-up only
        return [f"path checks: {type(exc).__name__}: {exc}"]
    return []


def warm_incremental(method: str) -> list[str]:
    """Run an ``IncrementalPlanner`` of ``method`` ("astar" or "field-dstar") through its paths.

    A plan, an update that blocks cells, a re-plan from a moved start, an update below the
    smallest cost (which rebuilds the search) and a last re-plan. Returns the failures, one line
    each, as :func:`warm_method` does.

    >>> warm_incremental("field-dstar")
    []
    """
    from .dstar_lite import IncrementalPlanner

    try:
        inc = IncrementalPlanner(tiny_map(), goal=TINY_GOAL, method=method)
        inc.plan(TINY_START)
        inc.update(np.array([[6, 6], [7, 6], [6, 7]]), np.inf)
        inc.plan((4.5, 3.5))
        inc.update(np.array([[6, 6], [7, 6], [6, 7]]), 1.0)
        inc.update(np.array([[20, 3]]), 0.5)
        inc.plan((4.5, 4.5))
    except Exception as exc:  # warm-up only
        return [f"incremental {method}: {type(exc).__name__}: {exc}"]
    return []
