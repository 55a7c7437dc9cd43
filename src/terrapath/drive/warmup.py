"""Compile every kernel a drive (or a set of planning methods) will use, before any clock runs.

numba compiles each kernel on its first call and caches it on disk; on a fresh install (or after
a kernel's source changed) that first call takes seconds. Inside a drive it would happen in a
re-plan, whose wall time is the simulated re-plan latency, so the vehicle would drive blind for
seconds and the outcome would depend on whether the cache was warm. :func:`warm_up` makes every
first call on tiny inputs beforehand; :func:`terrapath.drive` calls it for the method and
re-planner it will use before its simulated clock starts, ``terrapath demo`` before it times
anything, and the sweep workers when they start.

Steps (each runs once per process; a repeated call skips the steps already done):

* ``plan METHOD`` -- tiny queries of the method, its option variants and the caller's options
  (:func:`terrapath.search.warmup.warm_method`);
* ``incremental PLANNER`` -- D* Lite or incremental Field D* through an update and a repair
  (:func:`terrapath.search.warmup.warm_incremental`), for the methods driven ``incremental``;
* ``plan METHOD (first query)`` -- only :func:`warm_first`: the one tiny query a first plan
  needs (:func:`terrapath.search.warmup.warm_first_query`), so that ``terrapath demo`` shows
  its first path before the other methods compile;
* ``drive METHOD/REPLANNER`` -- a 24 x 24 m drive with a hidden obstacle on the path (one
  re-plan at least), which loads what the simulator itself calls: the footprint and collision
  checks, the path checker, the bicycle model.

A failed query does not stop the warm-up (the real call reports its own error); the report lists
it. Which kernels are cold is known before anything runs (:func:`pending_kernels`), so a caller
can announce the compilation: :func:`report_progress` installs a callback that every warm-up in
its ``with`` block calls, but only when something will compile.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import functools
import importlib
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import InvalidParameter
from ..search import warmup as search_warmup
from ..search.registry import available_methods, get_method
from .options import REPLANNERS

__all__ = [
    "WarmupProgress",
    "WarmupReport",
    "WarmupStep",
    "pending_kernels",
    "report_progress",
    "warm_first",
    "warm_for_drive",
    "warm_up",
    "warmup_history",
]

#: The drive-layer modules whose kernels a drive calls (besides the planners').
_DRIVE_MODULES = (
    "terrapath.drive.simulator",
    "terrapath.drive.replan",
    "terrapath.drive.sensor",
    "terrapath.drive.tracker",
    "terrapath.drive.speed",
    "terrapath.path.metrics",
    "terrapath.path.timing",
)


#: The module that repairs each kind of heuristic field for the ``incremental`` re-planner of
#: a method without an incremental planner of its own (LPA* over the cost-to-go in D* Lite's
#: kernels; over the lattice's corner potentials in ``corner_lpa``).
_REPAIR_MODULES = {
    "cost-to-go": "terrapath.search.dstar_lite",
    "lattice-bound": "terrapath.search.lattice_bound",
}


@dataclass(frozen=True)
class WarmupStep:
    """One step of a warm-up.

    Attributes
    ----------
    name : str
        ``"plan astar"``, ``"incremental field-dstar"``, ``"drive steering-lattice/full"``...
    elapsed_s : float
        Wall time of the step, seconds.
    compiled : tuple of str
        Kernels (``"module.function"`` of ``terrapath._core``) numba compiled during the step.
    loaded : tuple of str
        Kernels loaded from numba's on-disk cache during the step.
    problems : tuple of str
        Queries of the step that failed (the warm-up goes on).
    """

    name: str
    elapsed_s: float
    compiled: tuple[str, ...] = ()
    loaded: tuple[str, ...] = ()
    problems: tuple[str, ...] = ()


@dataclass(frozen=True)
class WarmupReport:
    """What a warm-up did (:func:`warm_up`, :func:`warmup_history`).

    Attributes
    ----------
    steps : tuple of WarmupStep
        The steps run, in order.
    cold : tuple of str
        Kernels found cold (to be compiled) before the steps ran.
    skipped : tuple of str
        Steps not run because this process had already run them.
    """

    steps: tuple[WarmupStep, ...] = ()
    cold: tuple[str, ...] = ()
    skipped: tuple[str, ...] = ()

    @property
    def elapsed_s(self) -> float:
        """Total wall time of the steps, seconds."""
        return sum(s.elapsed_s for s in self.steps)

    @property
    def compiled(self) -> tuple[str, ...]:
        """Every kernel compiled, sorted."""
        return tuple(sorted({k for s in self.steps for k in s.compiled}))

    @property
    def loaded(self) -> tuple[str, ...]:
        """Every kernel loaded from the on-disk cache, sorted."""
        return tuple(sorted({k for s in self.steps for k in s.loaded}))

    @property
    def problems(self) -> tuple[str, ...]:
        """Every failed warm-up query."""
        return tuple(p for s in self.steps for p in s.problems)

    def summary(self) -> str:
        """One line: steps, time, kernels compiled and loaded.

        >>> WarmupReport().summary()
        'warm-up: 0 steps in 0.00 s, 0 kernels compiled, 0 loaded from the cache'
        """
        return (
            f"warm-up: {len(self.steps)} steps in {self.elapsed_s:.2f} s, "
            f"{len(self.compiled)} kernels compiled, {len(self.loaded)} loaded from the cache"
            + (f", {len(self.problems)} problems" if self.problems else "")
        )


@dataclass(frozen=True)
class WarmupProgress:
    """What a progress callback of :func:`warm_up` receives: before each step, then once at the end.

    Attributes
    ----------
    step : str
        The step about to run (``""`` in the final call).
    done, total : int
        Steps finished and steps to run.
    cold : tuple of str
        The kernels that were cold when the warm-up began (never empty: the callback is only
        called when something compiles).
    """

    step: str
    done: int
    total: int
    cold: tuple[str, ...]


Progress = Callable[[WarmupProgress], None]

_LOCK = threading.RLock()
_STATE = threading.local()
_DONE: set[tuple[str, ...]] = set()
_HISTORY: list[WarmupStep] = []
_PROGRESS: contextvars.ContextVar[Progress | None] = contextvars.ContextVar(
    "terrapath_warmup_progress", default=None
)


@contextlib.contextmanager
def report_progress(callback: Progress | None) -> Iterator[None]:
    """Within the block, every :func:`warm_up` that compiles something reports to ``callback``.

    For callers (the CLI) whose warm-up happens deep inside a library call such as
    :func:`terrapath.drive`. An explicit ``progress=`` argument of :func:`warm_up` wins.

    >>> seen = []
    >>> with report_progress(seen.append):
    ...     _ = warm_up(["astar"], drive=False)   # warm already: nothing compiles
    >>> seen
    []
    """
    token = _PROGRESS.set(callback)
    try:
        yield
    finally:
        _PROGRESS.reset(token)


def warmup_history() -> WarmupReport:
    """Every warm-up step this process has run so far, in order (what was compiled, when)."""
    with _LOCK:
        return WarmupReport(tuple(_HISTORY))


def _methods(methods: str | Iterable[str] | None) -> list[str]:
    if methods is None:
        return available_methods()
    names = [methods] if isinstance(methods, str) else list(methods)
    for m in names:
        get_method(m)  # InvalidParameter naming the method and the known ones
    return list(dict.fromkeys(names))


def _replanners_of(method: str, replanners: Sequence[str] | None) -> list[str]:
    record = get_method(method)
    chosen = [r for r in replanners or () if r in record.replanners]
    # A method driven otherwise (``incremental`` with ``replan.incremental_method`` set, for one
    # without a planner of its own) still gets one drive, for the simulator's own kernels.
    return chosen or [record.default_replanner]


def _options_key(opts: Any) -> str:
    if not opts:
        return ""
    if isinstance(opts, Mapping):
        return repr(sorted(opts.items(), key=lambda kv: str(kv[0])))
    return repr(opts)


def _plan_steps(
    methods: str | Iterable[str] | None,
    drive: bool | Iterable[str],
    replanners: Sequence[str] | None,
    incremental: Iterable[str] | None,
    options: Mapping[str, Any] | None,
    terrain: bool = False,
) -> list[tuple[tuple[str, ...], str, Callable[[], list[str]], list[str]]]:
    """``(key, name, run, modules)`` of every step, in order (``terrain``: the steps of a map
    with elevation, or of the time objective, named ``... +terrain``)."""
    tag = " +terrain" if terrain else ""
    names = _methods(methods)
    if replanners is not None:
        replanners = [replanners] if isinstance(replanners, str) else list(replanners)
        for r in replanners:
            if r not in REPLANNERS:
                raise InvalidParameter(
                    f"replanners: must name re-planners among {', '.join(REPLANNERS)}, got {r!r}"
                )
    opts_by = dict(options or {})
    steps: list[tuple[tuple[str, ...], str, Callable[[], list[str]], list[str]]] = []
    for m in names:
        o = opts_by.get(m)
        steps.append(
            (
                ("plan", m, _options_key(o), tag),
                f"plan {m}{tag}",
                functools.partial(search_warmup.warm_method, m, o, terrain=terrain),
                [search_warmup.module_of_method(m), "terrapath.path.timing"],
            )
        )
    if drive is False:
        return steps
    driven = names if drive is True else _methods(drive)
    for m in driven:
        if m not in names:
            raise InvalidParameter(
                f"drive: {m!r} is not among the methods warmed ({', '.join(names)})"
            )
    incs = set(incremental or ())
    drives: list[tuple[str, str]] = []
    for m in driven:
        for r in _replanners_of(m, replanners):
            drives.append((m, r))
            if r == "incremental" and get_method(m).incremental:
                incs.add(str(get_method(m).incremental))
    for inc in sorted(incs):
        steps.append(
            (
                ("incremental", inc),
                f"incremental {inc}",
                functools.partial(search_warmup.warm_incremental, inc),
                list(search_warmup.INCREMENTAL_KERNELS[inc]),
            )
        )
    for m, r in drives:
        o = opts_by.get(m)
        modules = list(_DRIVE_MODULES)
        repair = get_method(m).repaired_heuristic
        if r == "incremental" and repair is not None:  # imported by the re-planner when used
            modules.append(_REPAIR_MODULES[repair.field])
        steps.append(
            (
                ("drive", m, r, _options_key(o), tag),
                f"drive {m}/{r}{tag}",
                functools.partial(_tiny_drive, m, r, o, terrain=terrain),
                modules,
            )
        )
    return steps


def _tiny_drive(method: str, replanner: str, options: Any, *, terrain: bool = False) -> list[str]:
    """A short drive on the tiny map (with an elevation layer when ``terrain``) with a hidden
    obstacle across the first path."""
    from ..maps.obstacles import EllipseObstacle
    from ..scenarios import from_map
    from ..scenarios.loader import PlannerConfig
    from .simulator import drive

    opts = dict(options) if isinstance(options, Mapping) else {}
    scn = from_map(
        search_warmup.tiny_map(elevation=terrain),
        start=search_warmup.TINY_START,
        goal=search_warmup.TINY_GOAL,
        heading=0.0,
        planner=PlannerConfig(method, opts),
        name="warm-up",
    )
    # Across the first path of every method, with room for the car-like ones to go round.
    scn = dataclasses.replace(scn, hidden_obstacles=(EllipseObstacle((17.0, 18.5), 1.5),))
    problems = search_warmup.warm_path_checks()
    try:
        log = drive(scn, replanner, 0, threaded=False, max_time_s=40.0)
    except Exception as exc:  # warm-up only
        return [*problems, f"drive {method}/{replanner}: {type(exc).__name__}: {exc}"]
    if log.outcome != "reached" or not log.replans:
        problems.append(
            f"drive {method}/{replanner}: {log.outcome} after {len(log.replans)} re-plans"
            + (f": {log.reason}" if log.reason else "")
        )
    return problems


def pending_kernels(
    methods: str | Iterable[str] | None = None,
    *,
    drive: bool | Iterable[str] = True,
    replanners: Sequence[str] | None = None,
    incremental: Iterable[str] | None = None,
    terrain: bool = False,
) -> tuple[str, ...]:
    """The kernels :func:`warm_up` with these arguments would compile (cold ones), sorted.

    Runs nothing: it imports the modules involved and reads numba's cache index of each kernel
    they refer to (:func:`terrapath.search.warmup.cold_kernels`). Steps this process has
    already run count as warm. Empty under ``NUMBA_DISABLE_JIT=1``.
    """
    with _LOCK:
        steps = _plan_steps(methods, drive, replanners, incremental, None, terrain)
        return _cold([s for s in steps if s[0] not in _DONE])


def _cold(steps: Sequence[tuple[Any, str, Any, list[str]]]) -> tuple[str, ...]:
    """The cold kernels of the steps: each names terrapath modules (whose kernels it may call)
    or kernels themselves (``"dstar_lite.*"``). The kernels only a query on a DEM or for time
    calls (:data:`~terrapath.search.warmup.TERRAIN_KERNEL_MODULES`) count only for the steps
    that plan such queries (named ``... +terrain``)."""
    modules: set[str] = set()
    names: set[str] = set()
    terrain = False
    for _key, name, _run, what in steps:
        terrain = terrain or name.endswith("+terrain")
        for item in what:
            if item.startswith("terrapath."):
                importlib.import_module(item)
                modules.add(item)
            else:
                names.add(item)
    reach = search_warmup.kernels_of(modules)
    if not terrain:
        reach = {k for k in reach if k.split(".", 1)[0] not in search_warmup.TERRAIN_KERNEL_MODULES}
    return search_warmup.cold_kernels(names | reach)


def warm_up(
    methods: str | Iterable[str] | None = None,
    *,
    drive: bool | Iterable[str] = True,
    replanners: str | Sequence[str] | None = None,
    incremental: Iterable[str] | None = None,
    options: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
    terrain: bool = False,
) -> WarmupReport:
    """Compile (or load from numba's cache) every kernel the given methods and their drives use.

    Parameters
    ----------
    methods : str or iterable of str, optional
        Planning methods; default every registered method.
    drive : bool or iterable of str, default True
        Also warm what a drive of each method (or of the methods listed, which must be among
        ``methods``) calls: a tiny drive per method and re-planner, and the incremental planner
        of each method driven ``incremental``.
    replanners : str or sequence of str, optional
        The re-planners the drives will use; each method is driven with those it supports
        (with its default re-planner when it supports none of them). Default: each method's
        default re-planner (the kernels of ``local`` and ``full`` are
        the method's own, warmed by its ``plan`` step either way).
    incremental : iterable of {"astar", "field-dstar"}, optional
        Incremental planners to warm besides those the re-planners imply (a drive with
        ``replan.incremental_method`` set).
    options : mapping, optional
        ``{method: options}`` the real queries will use (a scenario's ``planner`` options).
    progress : callable, optional
        Called with a :class:`WarmupProgress` before each step and once at the end, only when
        some kernel is cold (the CLI's "compiling kernels" notice); default the callback of the
        enclosing :func:`report_progress` block, if any.
    terrain : bool, default False
        The queries will run on a map with an ``elevation`` layer or for ``objective="time"``:
        warm the terrain kernels too (each plan step also on a tiny map with elevation, for both
        objectives; each drive on that map). Steps named ``"plan METHOD +terrain"``.

    Returns
    -------
    WarmupReport
        The steps run, the kernels found cold, compiled and loaded. A call made while a warm-up
        runs in the same thread (the warm-up's own tiny drive), or under
        ``NUMBA_DISABLE_JIT=1`` (nothing to compile), returns an empty report.

    Raises
    ------
    InvalidParameter
        An unknown method or re-planner.

    Examples
    --------
    >>> rep = warm_up(["astar"], drive=False)
    >>> rep.problems
    ()
    >>> warm_up(["astar"], drive=False).skipped     # this process has run that step already
    ('plan astar',)
    """
    if isinstance(replanners, str):
        replanners = [replanners]
    if getattr(_STATE, "active", False) or not search_warmup.jit_enabled():
        return WarmupReport()

    with _LOCK:
        steps = _plan_steps(methods, drive, replanners, incremental, options, terrain)
        return _run_steps(steps, progress)


def _run_steps(
    steps: Sequence[tuple[tuple[str, ...], str, Callable[[], list[str]], list[str]]],
    progress: Progress | None,
) -> WarmupReport:
    """Run the steps this process has not run yet, reporting progress when something is cold."""
    with _LOCK:
        _STATE.active = True
        try:
            todo = [s for s in steps if s[0] not in _DONE]
            skipped = tuple(s[1] for s in steps if s[0] in _DONE)
            cold = _cold(todo) if todo else ()
            report = progress if progress is not None else _PROGRESS.get()
            if not cold:
                report = None
            done: list[WarmupStep] = []
            for i, (key, name, run, _mods) in enumerate(todo):
                if report is not None:
                    report(WarmupProgress(name, i, len(todo), cold))
                before = search_warmup.compile_counts()
                t0 = time.perf_counter()
                problems = run()
                elapsed = time.perf_counter() - t0
                after = search_warmup.compile_counts()
                step = WarmupStep(
                    name,
                    elapsed,
                    tuple(k for k, (h, c) in after.items() if c > before[k][1]),
                    tuple(k for k, (h, c) in after.items() if h > before[k][0]),
                    tuple(problems),
                )
                _DONE.add(key)
                _HISTORY.append(step)
                done.append(step)
            if report is not None:
                report(WarmupProgress("", len(todo), len(todo), cold))
            return WarmupReport(tuple(done), cold, skipped)
        finally:
            _STATE.active = False


def warm_first(
    method: str,
    options: Mapping[str, Any] | None = None,
    *,
    uniform: bool = False,
    terrain: bool = False,
    vehicle: Any = None,
    progress: Progress | None = None,
) -> WarmupReport:
    """Compile (or load) only what one plan of ``method`` calls, so that a first path comes early.

    One step, ``"plan METHOD (first query)"``: the tiny query of
    :func:`terrapath.search.warmup.warm_first_query` (a map of varied cost, of one cost when
    ``uniform``, with elevation when ``terrain``; the caller's ``options`` and ``vehicle``).
    ``terrapath demo`` plans its first path after this and warms everything else
    (:func:`warm_up`) afterwards: on a fresh install the first path comes after one method's
    kernels compiled, not all of them. Progress is reported as by :func:`warm_up` (only when
    the method's kernels are cold). A later :func:`warm_up` of the method still runs its full
    ``plan`` step (the kernels this one loaded are then warm).

    Examples
    --------
    >>> rep = warm_first("astar")
    >>> rep.problems
    ()
    """
    if getattr(_STATE, "active", False) or not search_warmup.jit_enabled():
        return WarmupReport()
    get_method(method)  # InvalidParameter naming the method and the known ones
    tag = " +terrain" if terrain else ""  # the name ends so: the terrain kernels count as cold
    step = (
        ("first", method, _options_key(options), str(uniform and not terrain), tag),
        f"plan {method} (first query){tag}",
        functools.partial(
            search_warmup.warm_first_query,
            method,
            options,
            uniform=uniform,
            terrain=terrain,
            vehicle=vehicle,
        ),
        [search_warmup.module_of_method(method)],
    )
    return _run_steps([step], progress)


def warm_for_drive(
    method: str,
    replanner: str,
    *,
    incremental: str | None = None,
    fallback_methods: Iterable[str] = (),
    options: Mapping[str, Any] | None = None,
    terrain: bool = False,
) -> WarmupReport:
    """:func:`warm_up` for one drive: its method and re-planner, and the methods it may fall back to.

    ``incremental`` is the incremental planner the re-planner uses (when it is not the method's
    own), ``options`` the method's planner options, ``terrain`` whether the drive's map has an
    elevation layer.
    """
    methods = [method, *(m for m in fallback_methods if m != method)]
    return warm_up(
        methods,
        drive=[method],
        replanners=[replanner],
        incremental=[incremental] if incremental else None,
        options={method: options} if options else None,
        terrain=terrain,
    )
