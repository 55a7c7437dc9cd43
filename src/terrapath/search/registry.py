"""The method registry: one typed record per planning method, read by everything that lists them.

``tp.plan``, the CLI's ``--method`` choices, ``compare``, the sweeps, ``tune`` and the drive's
re-planners all read :data:`METHODS`; nothing else keeps a list of method names or capabilities.
Adding a method is one adapter module and one :class:`Method` record here (docs/architecture.md).

Imports stay lazy: a record holds a *loader*, a small function that imports the adapter module on
first use, so ``import terrapath`` does not import numba kernels. The loaders name the adapter and
its options class in ordinary ``from ... import`` statements, so a type checker and "go to
definition" follow a method from this table to its code.

>>> from terrapath.search.registry import METHODS, get_method
>>> get_method("hybrid-astar").checks_body, get_method("astar").incremental
(True, 'astar')
>>> [m.name for m in METHODS.values() if m.takes_heading]
['steering-lattice', 'hybrid-astar']
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Literal

from ..errors import InvalidParameter

if TYPE_CHECKING:
    from ._common import Adapter

__all__ = [
    "BODY_CHECKING_METHODS",
    "CAR_LIKE_METHODS",
    "INCREMENTAL_METHODS",
    "METHODS",
    "OBJECTIVES",
    "HeuristicRepair",
    "Method",
    "available_methods",
    "get_method",
    "method_replanners",
]

#: What a method can minimise: ``"cost"``, the line integral of cell cost (docs/conventions.md),
#: or ``"time"``, the drive time of its time model (a :class:`~terrapath.search.terrain_field.
#: TerrainField`). Every method minimises cost; a method that takes a terrain field also time.
Objective = Literal["cost", "time"]
OBJECTIVES: tuple[str, ...] = ("cost", "time")

#: Which incremental planner (``tp.IncrementalPlanner(method=...)``) repairs a method's plans:
#: ``"astar"`` is D* Lite, ``"field-dstar"`` incremental Field D*; ``None``: none of its own.
Incremental = Literal["astar", "field-dstar"]


@dataclass(frozen=True)
class HeuristicRepair:
    """How the drive's ``incremental`` re-planner repairs a method's obstacle-aware heuristic.

    Attributes
    ----------
    field : {"cost-to-go", "lattice-bound"}
        The field the heuristic reads: the 8-connected cost-to-go to the goal
        (:func:`terrapath.search.heuristics.cost_to_go`, repaired by
        :class:`~terrapath.search.dstar_lite.IncrementalCostToGo`), or the lattice's two corner
        potentials (:func:`terrapath._core.steering_lattice.lattice_heuristic_fields`,
        repaired by :class:`~terrapath.search.lattice_bound.IncrementalLatticeBound`).
    options : mapping
        The method's options that make its search read that field.
    point_goal : bool
        The goal is a point on the corner lattice (Theta*'s): the bound's goal disc is the
        point's (``POINT_GOAL_TOLERANCE_CELLS``), not the options' ``goal_tolerance_cells``.
    """

    field: Literal["cost-to-go", "lattice-bound"]
    options: Mapping[str, Any]
    point_goal: bool = False


@dataclass(frozen=True)
class Method:
    """One planning method and what it can do (the capability flags of OMPL's planners).

    Attributes
    ----------
    name : str
        The public name, ``plan(method=name)``.
    summary : str
        One line for ``--help`` and the README.
    load : callable
        ``load() -> (adapter, options class)``; imports the adapter module on first call.
    takes_heading : bool
        Plans for the start heading and the steering limit (car-like).
    checks_body : bool
        Checks the vehicle's whole footprint at every pose; every other method plans for a point
        on the map inflated by the vehicle's inscribed radius.
    incremental : {"astar", "field-dstar"} or None
        The incremental planner that repairs this method's plans, if it has one: its own
        (``astar`` is D* Lite, ``field-dstar`` incremental Field D*), or the one whose repaired
        path ``repair`` turns into this method's path.
    repaired_heuristic : HeuristicRepair or None
        For a method without an incremental planner of its own: the field its obstacle-aware
        heuristic reads. The drive's ``incremental`` re-planner repairs that field between
        re-plans (LPA*) and runs the method's own search from the pose with it.
    terrain : bool
        Takes a :class:`~terrapath.search.terrain_field.TerrainField` (``terrain=`` keyword of
        its adapter): keeps every pose within the vehicle's pitch and roll limits on a map with
        an ``elevation`` layer, and can minimise time. :attr:`objectives` follows from it.
    repair : callable or None
        For a method whose ``incremental`` planner is another method's: ``repair() -> fn``
        (imports on first call), where ``fn(grid, xy, start, goal, options) -> xy`` applies this
        method's own post-processing to the repaired path ``xy`` (world metres) on ``grid``,
        ``options`` being this method's options. ``None``: the repaired path is the method's.
    """

    name: str
    summary: str
    load: Callable[[], tuple[Adapter, type]]
    takes_heading: bool = False
    checks_body: bool = False
    incremental: Incremental | None = None
    terrain: bool = False
    repaired_heuristic: HeuristicRepair | None = None
    repair: Callable[[], Callable[..., Any]] | None = None

    @property
    def objectives(self) -> tuple[Objective, ...]:
        """The objectives the method minimises (see :data:`OBJECTIVES`)."""
        return ("cost", "time") if self.terrain else ("cost",)

    @property
    def replanners(self) -> tuple[str, ...]:
        """The drive re-planners that plan with this method (``tp.drive(replanner=...)``).

        ``local`` and ``full`` plan with the method itself through ``tp.plan``;
        ``incremental`` needs an incremental planner that repairs the method's plans, or a
        heuristic that the re-planner repairs (:attr:`repaired_heuristic`).

        >>> get_method("astar-smooth").replanners == get_method("theta-star").replanners
        True
        """
        inc = self.incremental or self.repaired_heuristic is not None
        return ("incremental", "local", "full") if inc else ("local", "full")

    @property
    def default_replanner(self) -> str:
        """``incremental`` where the method has its own incremental planner, else ``full``.

        A method whose ``incremental`` re-planner repairs only its heuristic is still fastest
        re-planned ``full`` on small maps (the heuristic is a small part of its search), so
        that is its default; ``incremental`` is there to ask for.
        """
        return "incremental" if self.incremental else "full"

    def adapter(self) -> Adapter:
        """The adapter function (imports its module on first use)."""
        return self.load()[0]

    def options_class(self) -> type:
        """The method's frozen options dataclass."""
        return self.load()[1]


# Each loader imports one adapter module; the import is cached by Python after the first call.
def _astar() -> tuple[Adapter, type]:
    from .astar import AStarOptions, plan_astar

    return plan_astar, AStarOptions


def _field_dstar() -> tuple[Adapter, type]:
    from .field_dstar import FieldDStarOptions, plan_field_dstar

    return plan_field_dstar, FieldDStarOptions


def _astar_smooth() -> tuple[Adapter, type]:
    from .smoothing import AStarSmoothOptions, plan_astar_smooth

    return plan_astar_smooth, AStarSmoothOptions


def _astar_smooth_repair() -> Callable[..., Any]:
    from .smoothing import smooth_repaired_path

    return smooth_repaired_path


def _theta_star() -> tuple[Adapter, type]:
    from .theta_star import ThetaStarOptions, plan_theta_star

    return plan_theta_star, ThetaStarOptions


def _lazy_theta_star() -> tuple[Adapter, type]:
    from .theta_star import LazyThetaStarOptions, plan_lazy_theta_star

    return plan_lazy_theta_star, LazyThetaStarOptions


def _steering_lattice() -> tuple[Adapter, type]:
    from .steering_lattice import SteeringLatticeOptions, plan_steering_lattice

    return plan_steering_lattice, SteeringLatticeOptions


def _hybrid_astar() -> tuple[Adapter, type]:
    from .hybrid_astar import HybridAStarOptions, plan_hybrid_astar

    return plan_hybrid_astar, HybridAStarOptions


def _adaptive() -> tuple[Adapter, type]:
    from .adaptive import AdaptiveOptions, plan_adaptive

    return plan_adaptive, AdaptiveOptions


_RECORDS = (
    Method(
        "astar",
        "exact 8-connected A* between cell centres (JPS / JPS+ on uniform maps)",
        _astar,
        incremental="astar",
        terrain=True,
    ),
    Method(
        "field-dstar",
        "Field D*: interpolated costs across cell edges, searched backward from the goal",
        _field_dstar,
        incremental="field-dstar",
        terrain=True,
    ),
    Method(
        "astar-smooth",
        "A*, then line-of-sight shortcuts that never raise the path's cost",
        _astar_smooth,
        incremental="astar",  # D* Lite repairs the A* stage; `repair` applies the shortcuts
        repair=_astar_smooth_repair,
        terrain=True,
    ),
    Method(
        "theta-star",
        "Theta*: any-angle search on the cell-corner lattice with exact segment costs",
        _theta_star,
        repaired_heuristic=HeuristicRepair(
            "lattice-bound", MappingProxyType({"heuristic": "cost-to-go"}), point_goal=True
        ),
        terrain=True,
    ),
    Method(
        "lazy-theta-star",
        "Lazy Theta*: Theta* that checks line of sight only when a node is expanded",
        _lazy_theta_star,
        repaired_heuristic=HeuristicRepair(
            "lattice-bound", MappingProxyType({"heuristic": "cost-to-go"}), point_goal=True
        ),
        terrain=True,
    ),
    Method(
        "steering-lattice",
        "the report's steering-limited interpolated search (heading limit on every step)",
        _steering_lattice,
        takes_heading=True,
        repaired_heuristic=HeuristicRepair(
            "lattice-bound", MappingProxyType({"heuristic": "cost-to-go"})
        ),
        terrain=True,
    ),
    Method(
        "hybrid-astar",
        "Hybrid A* for the vehicle's whole body, Dubins or Reeds-Shepp, with a smoother",
        _hybrid_astar,
        takes_heading=True,
        checks_body=True,
        terrain=True,
        repaired_heuristic=HeuristicRepair(
            "cost-to-go", MappingProxyType({"obstacle_heuristic": "full"})
        ),
    ),
    Method(
        "adaptive",
        "exact 8-connected A* over the border cells of uniform quadtree leaves (large maps)",
        _adaptive,
        incremental="astar",  # the same optimum as A*: D* Lite repairs its plans
        terrain=True,  # a terrain field runs the fine-grid terrain A* (search/adaptive.py)
    ),
)

#: method name -> :class:`Method`, in the order the methods are listed everywhere.
METHODS: dict[str, Method] = {m.name: m for m in _RECORDS}

#: Methods that plan for the vehicle's heading and steering limit (they take the start heading).
CAR_LIKE_METHODS = frozenset(m.name for m in _RECORDS if m.takes_heading)
#: Methods that check the vehicle's whole body at every pose; every other method treats the
#: vehicle as a point and plans on the map inflated by its inscribed radius.
BODY_CHECKING_METHODS = frozenset(m.name for m in _RECORDS if m.checks_body)
#: Methods with an incremental planner of their own (``tp.IncrementalPlanner(method=...)``).
INCREMENTAL_METHODS = tuple(m.name for m in _RECORDS if m.incremental == m.name)


def available_methods() -> list[str]:
    """Names accepted by ``plan(method=...)``.

    >>> available_methods()[:2]
    ['astar', 'field-dstar']
    """
    return list(METHODS)


def method_replanners() -> dict[str, tuple[str, ...]]:
    """Method name -> the drive re-planners that plan with it (:attr:`Method.replanners`).

    >>> method_replanners()["field-dstar"]
    ('incremental', 'local', 'full')
    """
    return {name: m.replanners for name, m in METHODS.items()}


def get_method(name: Any, what: str = "method") -> Method:
    """The record of ``name``, or :class:`InvalidParameter` naming ``what`` and the choices."""
    method = METHODS.get(name) if isinstance(name, str) else None
    if method is None:
        raise InvalidParameter(
            f"{what}: unknown method {name!r}; expected one of {', '.join(METHODS)}"
        )
    return method
