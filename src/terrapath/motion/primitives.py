"""Oriented footprints and arc motion primitives for car-like search (Hybrid A*).

Footprints (conservative table, option "union over the sub-cell and the heading bin")
-------------------------------------------------------------------------------------
:func:`oriented_footprints` precomputes, per heading bin and per sub-cell square of the cell that
holds the rear-axle centre, the cell offsets that the body rectangle can touch for *any* pose in
that square and bin (see :mod:`terrapath._core.footprint` for the geometry). The check of a pose is
then one table row of lookups (:func:`terrapath._core.footprint.footprint_collides`). It is
conservative by construction (never misses a lethal cell the body overlaps: tested against the
exact oracle :func:`body_overlaps_lethal`) and tight: the looseness is at most the sub-cell side
(``resolution / n_sub``, default <= 0.125 m) in position plus ``rho`` (default <= 0.01 m and <=
0.05 cell, or 0.25 % of the body's radius for a body many cells long) from the heading bin.
Precomputing per sub-cell is what keeps a coarse map (1 m cells for a 1.24 x 0.74 m vehicle) from
inflating the body by a whole cell. Before any table is built, :func:`check_body_cells` refuses a
body more than :data:`MAX_BODY_CELLS` cells long or wide (a vehicle in metres on a raster in
degrees), and a small body on coarse cells gets finer sub-cells (``n_sub``).

Arc primitives
--------------
:func:`arc_primitives` builds, for every heading bin, the successors of a state at the bin's
centre heading: arcs of constant steering (curvatures evenly spaced in ``[-1/R, 1/R]``, straight
included) of one common length, forward and optionally reverse (Dolgov, Thrun, Montemerlo and
Diebel, "Path planning for autonomous vehicles in unknown semi-structured environments", IJRR
29(5), 2010). The length is the shortest whose sharpest arc turns by a whole number ``m`` of heading
bins and has a chord of at least ``chord_cells``; every curvature turns by a whole number of bins
too, so a primitive from a bin centre ends on a bin centre (the lattice property nav2's Smac
planner uses). The arcs are integrated with :func:`terrapath.motion.kinematics.bicycle_step`'s
kernel.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._core import footprint as _fp
from ..config import check_int_range, check_positive, check_range
from ..errors import InvalidParameter
from ..maps.grid import GridMap
from .dubins import parse_pose
from .vehicle import Vehicle

__all__ = [
    "MAX_BODY_CELLS",
    "MAX_TABLE_BYTES",
    "ArcPrimitives",
    "OrientedFootprints",
    "arc_primitives",
    "body_corners",
    "body_overlaps_lethal",
    "check_body_cells",
    "oriented_footprints",
]


def _unit_grid(resolution_m: float) -> GridMap:
    """A 1-cell map of this resolution: the unit converter (only GridMap converts units)."""
    return GridMap(np.ones((1, 1)), resolution=check_positive("resolution_m", resolution_m))


def _check_vehicle(vehicle: Vehicle) -> Vehicle:
    if not isinstance(vehicle, Vehicle):
        raise InvalidParameter(f"vehicle: must be a Vehicle, got {type(vehicle).__name__}")
    return vehicle


#: The most cells the body's length or width may span for the footprint tables. The tables'
#: size and build time grow with the square of it and each pose's check with its area: at 124
#: cells (the quad bike on 0.01 m cells) Hybrid A* manages about 200 expansions a second.
MAX_BODY_CELLS = 128

#: The default size limit, bytes, of one table (the arc primitives' samples, or a footprint
#: table and its build mask), checked before it is built: 1 GiB. :func:`arc_primitives` and
#: :func:`oriented_footprints` take ``max_bytes``; Hybrid A* passes its ``max_table_mib``.
MAX_TABLE_BYTES = 1 << 30


def _check_table_bytes(what: str, nbytes: float, max_bytes: int | None, fix: str) -> None:
    """Raise :class:`InvalidParameter` when a table of ``nbytes`` exceeds the limit."""
    limit = MAX_TABLE_BYTES if max_bytes is None else int(max_bytes)
    if nbytes <= limit:
        return
    raise InvalidParameter(
        f"vehicle: {what} would take {nbytes / 2**20:.4g} MiB, more than the limit of "
        f"{limit / 2**20:.4g} MiB (Hybrid A*'s max_table_mib); {fix}"
    )


def check_body_cells(vehicle: Vehicle, resolution_m: float) -> None:
    """Raise :class:`InvalidParameter` when the body spans more than :data:`MAX_BODY_CELLS`.

    Called before any footprint table or primitive is computed, so that a vehicle in metres on
    a map whose cells are tiny (a raster in degrees read as metres: 0.000833 "m" cells) fails at
    once with the sizes, instead of building tables for minutes.

    >>> from terrapath import Vehicle
    >>> check_body_cells(Vehicle(), 0.05)   # 25 x 15 cells: fine
    >>> check_body_cells(Vehicle(), 1 / 1200)
    Traceback (most recent call last):
    ...
    terrapath.errors.InvalidParameter: vehicle: length 1.24 m is 1488 cells at resolution 0.000833 m (a map in degrees?); the footprint tables expect at most 128 cells: use cells of at least 0.00969 m
    """
    v = _check_vehicle(vehicle)
    unit = _unit_grid(resolution_m)
    side, size_m = max(("length", v.length_m), ("width", v.width_m), key=lambda t: t[1])
    cells = unit.metres_to_cells(size_m)
    if cells <= MAX_BODY_CELLS:
        return
    res = unit.resolution
    hint = " (a map in degrees?)" if res < 1e-3 else ""
    raise InvalidParameter(
        f"vehicle: {side} {size_m:g} m is {cells:.0f} cells at resolution {res:.3g} m{hint}; "
        f"the footprint tables expect at most {MAX_BODY_CELLS} cells: use cells of at least "
        f"{size_m / MAX_BODY_CELLS:.3g} m"
    )


# ============================================================================ exact oracle
def body_corners(vehicle: Vehicle, pose: Sequence[float]) -> np.ndarray:
    """World corners (metres) of the body at rear-axle pose ``(x, y, yaw)``: shape (4, 2), CCW.

    Order: rear-right, front-right, front-left, rear-left.
    """
    v = _check_vehicle(vehicle)
    x, y, yaw = parse_pose("pose", pose)
    assert v.rear_overhang_m is not None
    u = np.array([-v.rear_overhang_m, v.length_m - v.rear_overhang_m])
    hw = v.width_m / 2.0
    local = np.array([[u[0], -hw], [u[1], -hw], [u[1], hw], [u[0], hw]])
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.array([x, y])


def body_overlaps_lethal(grid: GridMap, vehicle: Vehicle, pose: Sequence[float]) -> bool:
    """Exact test: does the closed body rectangle at ``pose`` meet a lethal or off-map cell?

    The test oracle of the footprint tables: a separating-axis test (the two cell axes and the two
    body axes) between the rectangle and every closed cell square in its bounding box. Touching
    counts as meeting; any part of the body off the map counts as a collision.

    Parameters
    ----------
    grid : GridMap
    vehicle : Vehicle
    pose : (x, y, yaw)
        Rear-axle pose, world metres and radians.
    """
    corners = grid.world_to_grid(body_corners(vehicle, pose))  # cell units
    lo = np.floor(corners.min(axis=0)).astype(np.int64) - 1
    hi = np.floor(corners.max(axis=0)).astype(np.int64) + 1
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
    ix, iy = gx.ravel(), gy.ravel()
    # cell axes
    hit = ~(
        (corners[:, 0].max() < ix)
        | (corners[:, 0].min() > ix + 1)
        | (corners[:, 1].max() < iy)
        | (corners[:, 1].min() > iy + 1)
    )
    # body axes: project the cell squares' corners
    for axis in (corners[1] - corners[0], corners[3] - corners[0]):
        proj_body = corners @ axis
        cell_corners = np.stack(
            [
                ix * axis[0] + iy * axis[1] + ox * axis[0] + oy * axis[1]
                for ox, oy in ((0, 0), (1, 0), (0, 1), (1, 1))
            ]
        )
        hit &= ~(
            (cell_corners.max(axis=0) < proj_body.min())
            | (cell_corners.min(axis=0) > proj_body.max())
        )
    if not hit.any():
        return False
    ix, iy = ix[hit], iy[hit]
    off = (ix < 0) | (iy < 0) | (ix >= grid.nx) | (iy >= grid.ny)
    if off.any():
        return True
    return bool(grid.lethal[iy, ix].any())


# ============================================================================ footprint tables
@dataclass(frozen=True, eq=False)
class OrientedFootprints:
    """Conservative footprint table of a vehicle on a grid of one resolution.

    Attributes
    ----------
    n_headings, n_sub, n_sub_headings : int
        Heading bins (bin ``k`` centred on ``2 pi k / n_headings``), sub-cell squares per axis,
        sample headings per bin used to build the table.
    resolution_m : float
        Cell size the table is for, metres.
    margin_cells : float
        The heading-bin margin ``rho`` in cells.
    start : int64 array, shape (n_headings * n_sub**2 + 1,)
        CSR row pointers; row ``(k * n_sub + sy) * n_sub + sx``.
    dx, dy : int64 arrays, shape (nnz,)
        Cell offsets from the cell that holds the rear-axle centre.
    """

    n_headings: int
    n_sub: int
    n_sub_headings: int
    resolution_m: float
    margin_cells: float
    start: np.ndarray
    dx: np.ndarray
    dy: np.ndarray

    def offsets(self, k: int, sx: int = 0, sy: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """``(dx, dy)`` of heading bin ``k`` and sub-cell square ``(sx, sy)``."""
        row = (int(k) * self.n_sub + int(sy)) * self.n_sub + int(sx)
        a, b = self.start[row], self.start[row + 1]
        return self.dx[a:b], self.dy[a:b]

    def cells_per_pose(self) -> float:
        """Mean number of table cells checked per pose."""
        return float(len(self.dx)) / (len(self.start) - 1)

    def collides(self, grid: GridMap, pose: Sequence[float]) -> bool:
        """Conservative check of a world pose ``(x, y, yaw)`` (metres, radians) on ``grid``."""
        if grid.resolution != self.resolution_m:
            raise InvalidParameter(
                f"grid.resolution: the footprint table is for {self.resolution_m} m cells, got {grid.resolution}"
            )
        x, y, yaw = parse_pose("pose", pose)
        gx, gy = grid.world_to_grid((x, y))
        return bool(
            _fp.footprint_collides(
                grid.lethal,
                float(gx),
                float(gy),
                yaw,
                self.n_headings,
                self.n_sub,
                self.start,
                self.dx,
                self.dy,
            )
        )


def oriented_footprints(
    vehicle: Vehicle,
    resolution_m: float,
    n_headings: int = 72,
    *,
    n_sub: int | None = None,
    n_sub_headings: int | None = None,
    max_bytes: int | None = None,
) -> OrientedFootprints:
    """Precompute the conservative oriented footprints of ``vehicle`` on ``resolution_m`` cells.

    Parameters
    ----------
    vehicle : Vehicle
    resolution_m : float
        Cell side, metres (> 0).
    n_headings : int, default 72
        Heading bins (5 degrees each by default).
    n_sub : int or None
        Sub-cell squares per axis (1-16). ``None``: ``ceil(resolution_m / 0.125 m)`` clipped to
        [1, 8], so the position slack is at most 0.125 m (or one cell on a fine map). A body
        narrower than two cells for which that slack is more than a quarter of its width (a
        small robot on a coarse map) gets squares of an eighth of its width instead, up to 16
        per axis, so that the slack does not swell a body that fits in one cell into three (a
        0.18 m wide robot in a corridor one 0.25 m cell wide); the quad bike on 1 m cells keeps
        its 8.
    n_sub_headings : int or None
        Sample headings per bin (1-64). ``None``: enough for ``rho <= min(0.01 m, 0.05 cell)``,
        or ``rho <= r_c / 400`` (0.25 % of the body's circumscribed radius) where that is more:
        a body many cells long then needs about 18 sample headings instead of 64, and its table
        is built several times faster for a margin of a fraction of a cell.
    max_bytes : int or None
        Size limit of the table and its build mask, bytes (default :data:`MAX_TABLE_BYTES`):
        the size follows from the body's cells, ``n_headings`` and ``n_sub`` and is checked
        before anything is built.

    Returns
    -------
    OrientedFootprints

    Raises
    ------
    InvalidParameter
        The body spans more than :data:`MAX_BODY_CELLS` cells (:func:`check_body_cells`), or
        its table would exceed ``max_bytes``.
    """
    v = _check_vehicle(vehicle)
    unit = _unit_grid(resolution_m)
    check_body_cells(v, unit.resolution)
    nh = check_int_range("n_headings", n_headings, 4, 3600)
    if n_sub is None:
        res = unit.resolution
        ns = int(min(8, max(1, math.ceil(res / 0.125 - 1e-9))))
        if v.width_m < 2.0 * res and res / ns > v.width_m / 4.0:  # a small body, coarse cells
            ns = int(min(16, math.ceil(res / (v.width_m / 8.0) - 1e-9)))
    else:
        ns = check_int_range("n_sub", n_sub, 1, 16)
    assert v.rear_overhang_m is not None
    rear = -unit.metres_to_cells(v.rear_overhang_m)
    front = unit.metres_to_cells(v.length_m - v.rear_overhang_m)
    hw = unit.metres_to_cells(v.width_m / 2.0)
    rc = unit.metres_to_cells(v.circumscribed_radius_m)
    half_bin = math.pi / nh
    if n_sub_headings is None:
        target = max(min(unit.metres_to_cells(0.01), 0.05), rc / 400.0)
        nsh = int(min(64, max(1, math.ceil(rc * half_bin / target))))
    else:
        nsh = check_int_range("n_sub_headings", n_sub_headings, 1, 64)
    margin = rc * half_bin / nsh
    # Size first: the build mask (one byte per row and cell of the body's square) and the CSR
    # table (two int64 per cell a pose may touch: about the body's area grown by a cell).
    m_est = math.ceil(rc + margin + 1e-9) + 2
    rows_n = nh * ns * ns
    touched = (front - rear + 2.0 + 2.0 * margin) * (2.0 * hw + 2.0 + 2.0 * margin)
    _check_table_bytes(
        f"the footprint table of a {v.length_m:g} x {v.width_m:g} m body on "
        f"{unit.resolution:g} m cells ({nh} headings, {ns} x {ns} sub-cells)",
        rows_n * ((2 * m_est + 1) ** 2 + 16.0 * touched),
        max_bytes,
        "use coarser cells or fewer n_headings",
    )
    mask, m = _fp.build_footprint_mask(rear, front, hw, nh, ns, nsh, margin, 1e-9)
    rows = mask.reshape(nh * ns * ns, -1)
    counts = rows.sum(axis=1)
    start = np.zeros(len(counts) + 1, dtype=np.int64)
    np.cumsum(counts, out=start[1:])
    r_idx, flat = np.nonzero(rows)  # row-major: grouped by row, then by dy, then by dx
    width = 2 * m + 1
    dy = (flat // width - m).astype(np.int64)
    dx = (flat % width - m).astype(np.int64)
    for a in (start, dx, dy):
        a.flags.writeable = False
    return OrientedFootprints(
        n_headings=nh,
        n_sub=ns,
        n_sub_headings=nsh,
        resolution_m=unit.resolution,
        margin_cells=margin,
        start=start,
        dx=dx,
        dy=dy,
    )


# ============================================================================ arc primitives
@dataclass(frozen=True, eq=False)
class ArcPrimitives:
    """Motion primitives per heading bin, in cell units.

    ``P`` primitives per bin (``n_steer`` forward, then ``n_steer`` reverse if enabled), each
    sampled at ``S`` poses after the start (the last one is the end pose).

    Attributes
    ----------
    n_headings : int
    dx, dy : float64 arrays, shape (n_headings, P)
        End position minus start position, cells.
    dyaw : float64 array, shape (P,)
        Heading change, radians (signed; the same in every bin).
    dbin : int64 array, shape (P,)
        Heading change in bins (``dyaw = dbin * 2 pi / n_headings`` exactly, to rounding).
    length_cells : float64 array, shape (P,)
        Arc length driven, cells (> 0, also in reverse).
    steer_rad : float64 array, shape (P,)
        Steering angle, radians (> 0 left).
    steer_index : int64 array, shape (P,)
        Index into the ``n_steer`` steering angles, 0 = hardest right.
    direction : int8 array, shape (P,)
        +1 forward, -1 reverse.
    samples : float64 array, shape (n_headings, P, S, 3)
        ``(dx, dy, yaw)`` along each primitive: offsets in cells from the start, absolute yaw in
        ``[-pi, pi)``; at most ``sample_step_cells`` apart along the arc.
    """

    n_headings: int
    dx: np.ndarray
    dy: np.ndarray
    dyaw: np.ndarray
    dbin: np.ndarray
    length_cells: np.ndarray
    steer_rad: np.ndarray
    steer_index: np.ndarray
    direction: np.ndarray
    samples: np.ndarray

    @property
    def n_primitives(self) -> int:
        return int(self.dyaw.shape[0])


def arc_primitives(
    vehicle: Vehicle,
    resolution_m: float,
    n_headings: int = 72,
    n_steer: int = 3,
    chord_cells: float = math.sqrt(2.0),
    reverse: bool = False,
    *,
    sample_step_cells: float = 0.5,
    max_bytes: int | None = None,
) -> ArcPrimitives:
    """Constant-steering arc primitives for every heading bin (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        Gives the wheelbase and the minimum turning radius ``R``.
    resolution_m : float
        Cell side, metres.
    n_headings : int, default 72
    n_steer : int, default 3
        Steering angles, odd and >= 3 (straight included), with curvatures
        ``j * D / s`` for integers ``j`` evenly spread over ``[-m, m]`` (``m`` is raised to
        ``(n_steer - 1) / 2`` when the chord alone would allow fewer distinct turns).
    chord_cells : float, default sqrt(2)
        Least chord of the sharpest arc, cells (>= sqrt(2): a primitive leaves its cell's
        neighbourhood).
    reverse : bool
        Also the same arcs driven backwards.
    sample_step_cells : float, default 0.5
        Largest spacing of the collision-check samples along an arc, cells.
    max_bytes : int or None
        Size limit of the samples, bytes (default :data:`MAX_TABLE_BYTES`), checked before
        they are computed: a vehicle that can hardly steer (a lock of 1e-6 degrees: a turning
        radius of 50,000 km) has primitives as long as a bin of its turning circle, with a
        sample every ``sample_step_cells``.

    Raises
    ------
    InvalidParameter
        If ``n_steer`` is even or < 3, if no arc of radius ``R`` has the requested chord
        (``2 R < chord``), or if the samples would exceed ``max_bytes``.
    """
    v = _check_vehicle(vehicle)
    unit = _unit_grid(resolution_m)
    nh = check_int_range("n_headings", n_headings, 4, 3600)
    ns = check_int_range("n_steer", n_steer, 3, 101)
    if ns % 2 == 0:
        raise InvalidParameter(f"n_steer: must be odd (straight included), got {n_steer!r}")
    chord = check_range("chord_cells", chord_cells, math.sqrt(2.0) - 1e-12)
    step = check_positive("sample_step_cells", sample_step_cells)
    if not isinstance(reverse, bool):
        raise InvalidParameter(f"reverse: must be a bool, got {reverse!r}")
    radius = unit.metres_to_cells(v.min_turn_radius)
    wheelbase = unit.metres_to_cells(v.wheelbase_m)
    bin_rad = 2.0 * math.pi / nh
    if 2.0 * radius < chord:
        raise InvalidParameter(
            f"chord_cells: {chord_cells!r} is longer than the turning circle's diameter "
            f"({2.0 * radius:.3f} cells at {unit.resolution} m)"
        )
    # smallest whole number of bins m whose arc of radius R has the chord
    m = 1
    while 2.0 * radius * math.sin(0.5 * m * bin_rad) < chord - 1e-12 and m * bin_rad < math.pi:
        m += 1
    # n_steer distinct whole-bin turns need m >= (n_steer - 1) / 2 (a longer arc on fine maps)
    m = max(m, (ns - 1) // 2)
    length = radius * m * bin_rad
    turns = np.round(np.linspace(-m, m, ns)).astype(np.int64)  # spaced >= 1: distinct
    kappa = turns * bin_rad / length
    steer = np.arctan(kappa * wheelbase)
    gears = [1, -1] if reverse else [1]
    n_prim = ns * len(gears)
    n_samp_f = max(1.0, math.ceil(length / step))
    _check_table_bytes(
        f"a turning radius of {v.min_turn_radius:.4g} m (max_steer_deg={v.max_steer_deg:g}) "
        f"makes arc primitives {unit.cells_to_metres(length):.4g} m long: their "
        f"{nh * n_prim * n_samp_f:.4g} samples",
        nh * n_prim * n_samp_f * 3 * 8.0,
        max_bytes,
        "steer more sharply, use coarser cells, a larger sample_step_cells or fewer n_headings",
    )
    n_samp = int(n_samp_f)
    dyaw = np.empty(n_prim)
    dbin = np.empty(n_prim, dtype=np.int64)
    steer_rad = np.empty(n_prim)
    steer_index = np.empty(n_prim, dtype=np.int64)
    direction = np.empty(n_prim, dtype=np.int8)
    for g_i, gear in enumerate(gears):
        for i in range(ns):
            p = g_i * ns + i
            dbin[p] = gear * turns[i]
            dyaw[p] = dbin[p] * bin_rad
            steer_rad[p] = steer[i]
            steer_index[p] = i
            direction[p] = gear
    # imported here: only Hybrid A* builds primitives, and the warm-up's reach of the modules
    # a drive imports (the body check) must not count this kernel as one a drive calls
    from .._core.hybrid_astar import arc_samples

    samples = arc_samples(
        nh, steer_rad, direction.astype(np.float64), float(length), n_samp, float(wheelbase)
    )
    out = ArcPrimitives(
        n_headings=nh,
        dx=samples[:, :, -1, 0].copy(),
        dy=samples[:, :, -1, 1].copy(),
        dyaw=dyaw,
        dbin=dbin,
        length_cells=np.full(n_prim, length),
        steer_rad=steer_rad,
        steer_index=steer_index,
        direction=direction,
        samples=samples,
    )
    for a in (
        out.dx,
        out.dy,
        dyaw,
        dbin,
        out.length_cells,
        steer_rad,
        steer_index,
        direction,
        samples,
    ):
        a.flags.writeable = False
    return out
