"""Curvature-bounded, collision-checked smoothing of Hybrid A* paths.

Hybrid A* paths are kinematically feasible but jerky: they chain constant-steering arcs picked from
a handful of steering angles (Dolgov, Thrun, Montemerlo and Diebel, IJRR 2010, section 4, smooth
them by gradient descent on smoothness, obstacle and curvature terms). This smoother uses the
smoothness and data terms of nav2's simple smoother (each point moves towards the midpoint of its
neighbours, ``w_smooth``, and back towards its original position, ``w_data``) and enforces
Dolgov's constraints exactly instead of as penalties:

* the path is split at every cusp (change of driving direction) and each same-direction run is
  smoothed on its own; the cusp poses, the start and goal poses and their neighbours stay where
  they are, so the gear changes and the end headings are kept;
* after each round of free iterations every pose is validated: the discrete (Menger) curvature of
  each triple of consecutive points must stay <= ``1 / min_turn_radius`` (or not above its value
  in the input), and the vehicle's full rectangle at the pose (yaw = the central-difference
  tangent, reversed in reverse gear) must be free on the conservative oriented-footprint table; a
  violating pose reverts, with the neighbours its check depends on, to the last valid round.

So a smoothed path never has more curvature than the bound, never puts the body on a lethal cell
at a sample, and keeps its cusps. The obstacle-distance term of Dolgov et al. is left out: the
footprint check already keeps the body clear, and the data term keeps the path near the search's
collision-free one. The kernel is :func:`terrapath._core.hybrid_astar.smooth_segment`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .._core.hybrid_astar import smooth_segment
from ..config import option, validate_options
from ..errors import InvalidParameter
from ..maps.grid import GridMap
from ..motion.primitives import OrientedFootprints, oriented_footprints
from ..motion.vehicle import Vehicle
from ..path.path import Path

__all__ = [
    "HybridSmootherOptions",
    "footprints_for",
    "max_run_curvature",
    "smooth_hybrid_path",
    "split_at_cusps",
]


@dataclass(frozen=True)
class HybridSmootherOptions:
    """Options of :func:`smooth_hybrid_path`.

    Attributes
    ----------
    w_smooth : float, default 0.3
        Pull of each point towards the midpoint of its neighbours per iteration, in (0, 0.5].
    w_data : float, default 0.2
        Pull back towards the original point per iteration, in [0, 1).
    rounds : int, default 5
        Validation rounds (>= 1): after each, every pose is checked and violators revert.
    iterations_per_round : int, default 10
        Free Gauss-Seidel iterations between validations (>= 1).
    tolerance_m : float, default 1e-4
        Stop once a round moves the points by less than this in total, metres (> 0).
    """

    w_smooth: float = option(0.3, gt=0, le=0.5)
    w_data: float = option(0.2, ge=0, lt=1)
    rounds: int = option(5, ge=1)
    iterations_per_round: int = option(10, ge=1)
    tolerance_m: float = option(1e-4, gt=0)

    def __post_init__(self) -> None:
        validate_options(self)


@lru_cache(maxsize=16)
def footprints_for(
    vehicle: Vehicle, resolution_m: float, n_headings: int = 72, *, max_bytes: int | None = None
) -> OrientedFootprints:
    """The (cached) oriented-footprint table of ``vehicle`` on ``resolution_m`` cells.

    ``max_bytes`` is :func:`~terrapath.motion.primitives.oriented_footprints`' size limit
    (checked before the table is built). The cache returns read-only tables, so threads share
    them.
    """
    return oriented_footprints(vehicle, resolution_m, n_headings, max_bytes=max_bytes)


def split_at_cusps(direction: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges ``[a, b]`` (inclusive) of the same-direction runs; a cusp ends one and starts the next.

    ``direction[i]`` is the gear of the motion arriving at pose ``i`` (``direction[0]`` that of the
    first motion), so a cusp is a pose ``i`` with ``direction[i + 1] != direction[i]``.
    """
    d = np.asarray(direction)
    n = len(d)
    if n == 0:
        return []
    cusps = [i for i in range(n - 1) if d[i + 1] != d[i]]
    bounds = [0, *cusps, n - 1]
    return [(a, b) for a, b in itertools.pairwise(bounds) if b > a] or [(0, n - 1)]


def smooth_hybrid_path(
    grid: GridMap,
    path: Path,
    vehicle: Vehicle | None = None,
    options: HybridSmootherOptions | None = None,
    *,
    footprints: OrientedFootprints | None = None,
) -> Path:
    """Smooth a car-like path without exceeding the turning curvature or touching an obstacle.

    Parameters
    ----------
    grid : GridMap
    path : Path
        Poses in world metres with yaw and direction, e.g. a ``hybrid-astar`` result; every pose
        must be footprint-free (it is, coming from the search).
    vehicle : Vehicle, optional
        Gives the body and ``min_turn_radius`` (default ``Vehicle()``).
    options : HybridSmootherOptions, optional
    footprints : OrientedFootprints, optional
        The footprint table to check poses with (default: :func:`footprints_for` with 72 bins).

    Returns
    -------
    Path
        Same number of poses, same directions (cusps at the same indices and places), the start,
        goal and cusp poses unchanged; curvature of every same-direction triple
        ``<= 1 / min_turn_radius`` (or not above the input's).
    """
    if not isinstance(grid, GridMap):
        raise InvalidParameter(f"grid: must be a GridMap, got {type(grid).__name__}")
    if not isinstance(path, Path):
        raise InvalidParameter(f"path: must be a Path, got {type(path).__name__}")
    veh = Vehicle() if vehicle is None else vehicle
    if not isinstance(veh, Vehicle):
        raise InvalidParameter(f"vehicle: must be a Vehicle, got {type(veh).__name__}")
    opts = HybridSmootherOptions() if options is None else options
    if not isinstance(opts, HybridSmootherOptions):
        raise InvalidParameter(
            f"options: must be a HybridSmootherOptions, got {type(opts).__name__}"
        )
    fps = footprints_for(veh, grid.resolution) if footprints is None else footprints
    if fps.resolution_m != grid.resolution:
        raise InvalidParameter(
            f"footprints: the table is for {fps.resolution_m} m cells, the grid has {grid.resolution} m"
        )
    if len(path) < 5:
        return path
    g = grid.world_to_grid(path.xy)
    xs = np.ascontiguousarray(g[:, 0])
    ys = np.ascontiguousarray(g[:, 1])
    yaws = np.array(path.yaw, dtype=np.float64)
    kmax = 1.0 / grid.metres_to_cells(veh.min_turn_radius)
    tol = grid.metres_to_cells(opts.tolerance_m)
    for a, b in split_at_cusps(path.direction):
        sx = xs[a : b + 1].copy()
        sy = ys[a : b + 1].copy()
        syaw = yaws[a : b + 1].copy()
        gear = int(path.direction[min(a + 1, b)])
        smooth_segment(
            sx,
            sy,
            syaw,
            gear,
            kmax,
            opts.w_smooth,
            opts.w_data,
            opts.rounds,
            opts.iterations_per_round,
            tol,
            grid.lethal,
            fps.n_headings,
            fps.n_sub,
            fps.start,
            fps.dx,
            fps.dy,
        )
        xs[a : b + 1] = sx
        ys[a : b + 1] = sy
        yaws[a : b + 1] = syaw
    xy = grid.grid_to_world(np.stack([xs, ys], axis=1))
    return Path(xy, yaws, path.direction.copy())


def max_run_curvature(path: Path) -> float:
    """Largest Menger curvature (1/m) over the same-direction runs of ``path`` (cusps excluded)."""
    from ..path.metrics import curvature

    best = 0.0
    for a, b in split_at_cusps(path.direction):
        k = curvature(path.xy[a : b + 1])
        if k.size:
            best = max(best, float(np.abs(k).max()))
    return best if math.isfinite(best) else math.inf
