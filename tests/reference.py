"""Slow, plain-Python reference planners: the oracles of the test suite.

Written for clarity, not speed (``heapq`` and dicts, no numba), and independently of the kernels in
:mod:`terrapath._core`, so that agreement between the two means something. This module belongs to
the tests, not to the installed package: test modules import it as ``reference`` (pyproject.toml's
``[tool.pytest.ini_options] pythonpath`` puts ``tests/`` on the import path).
"""

from __future__ import annotations

import heapq
import itertools
import math
import os
from collections.abc import Callable

import numpy as np

__all__ = ["reference_astar", "subprocess_env"]


def subprocess_env(**extra: str) -> dict[str, str]:
    """``os.environ`` plus ``extra``, with this module's folder first on ``PYTHONPATH``.

    For tests that run a script in a fresh interpreter (``NUMBA_DISABLE_JIT=1``) which imports
    ``reference`` too: pytest's ``pythonpath`` setting reaches only its own process.

    >>> env = subprocess_env(NUMBA_DISABLE_JIT="1")
    >>> env["NUMBA_DISABLE_JIT"], os.path.basename(env["PYTHONPATH"].split(os.pathsep)[0])
    ('1', 'tests')
    """
    here = os.path.dirname(os.path.abspath(__file__))
    paths = [here, *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))]
    return {**os.environ, **extra, "PYTHONPATH": os.pathsep.join(paths)}


# ---------------------------------------------------------------------------- grid A*
_SQRT2 = math.sqrt(2.0)
_MOVES = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)]


def reference_astar(
    cost: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    heuristic_weight: float = 1.0,
) -> tuple[float, list[tuple[int, int]] | None]:
    """8-connected A* over cell centres with the Moving AI corner rule.

    Parameters
    ----------
    cost : ndarray, shape (ny, nx)
        Cost per cell unit of each cell, ``inf`` for lethal (indexed ``cost[iy, ix]``).
    start, goal : (ix, iy)
        Cells; both must be free.
    heuristic_weight : float
        ``w >= 1``; the heuristic is ``w x octile distance x min free cost``.

    Returns
    -------
    (cost, path)
        Path cost in cell units (edge cost = step length x mean of the two cell costs) and the
        cells ``[(ix, iy), ...]`` from start to goal; ``(inf, None)`` when the goal is unreachable.
    """
    c = np.asarray(cost, dtype=float)
    ny, nx = c.shape
    free_costs = c[np.isfinite(c)]
    cmin = float(free_costs.min()) if free_costs.size else 1.0

    def passable(x: int, y: int) -> bool:
        return 0 <= x < nx and 0 <= y < ny and math.isfinite(c[y, x])

    def h(x: int, y: int) -> float:
        dx, dy = abs(x - goal[0]), abs(y - goal[1])
        return heuristic_weight * cmin * (max(dx, dy) + (_SQRT2 - 1.0) * min(dx, dy))

    g = {start: 0.0}
    parent: dict[tuple[int, int], tuple[int, int] | None] = {start: None}
    closed: set[tuple[int, int]] = set()
    # (f, -g, cell): ties in f go to the larger g, like the kernel (not needed for correctness).
    heap = [(h(*start), -0.0, start)]
    while heap:
        _, _, cell = heapq.heappop(heap)
        if cell in closed:
            continue
        closed.add(cell)
        if cell == goal:
            path = []
            node: tuple[int, int] | None = cell
            while node is not None:
                path.append(node)
                node = parent[node]
            return g[cell], path[::-1]
        x, y = cell
        for dx, dy in _MOVES:
            nxt = (x + dx, y + dy)
            if not passable(*nxt) or nxt in closed:
                continue
            if dx and dy and not (passable(x + dx, y) and passable(x, y + dy)):
                continue  # no corner cutting
            step = _SQRT2 if dx and dy else 1.0
            ng = g[cell] + step * (c[y, x] + c[nxt[1], nxt[0]]) / 2.0
            if ng < g.get(nxt, math.inf):
                g[nxt] = ng
                parent[nxt] = cell
                heapq.heappush(heap, (ng + h(*nxt), -ng, nxt))
    return math.inf, None


# ---------------------------------------------------------------------------- segment integral
# Oracle for terrapath._core.segment: collects every crossing of the segment with an integer grid
# line, sorts them, and classifies each piece by its midpoint. No cell walking, no shared code.
__all__ += ["reference_segment_cost"]

_REF_SNAP = 1e-9  # endpoint coordinates this close to an integer are on it (cells)
_REF_CORNER_TOL = 1e-9  # crossings this close along the segment are one corner (cells)


def _ref_snap(v: float) -> float:
    if not math.isfinite(v):
        return v
    r = round(v)
    return float(r) if abs(v - r) <= _REF_SNAP else float(v)


def reference_segment_cost(cost: np.ndarray, x0: float, y0: float, x1: float, y1: float) -> float:
    """Integral of cell cost along a segment in cell units, by sorting its grid-line crossings.

    Same contract as :func:`terrapath._core.segment.segment_cost` (docs/conventions.md, Cost): cell
    interiors count their cost, a piece on a grid line counts the cheaper neighbour (off-map cells
    do not exist), corners have zero length; ``inf`` if the segment leaves the map, runs through a
    lethal cell, along an edge with no free side, or through (not merely to) a grid corner whose
    two diagonally opposite cells are lethal (off-map cells count as lethal for that test). A
    single point costs 0 unless no free cell's closed square contains it.
    """
    c = np.asarray(cost, dtype=float)
    ny, nx = c.shape
    x0, y0, x1, y1 = (_ref_snap(float(v)) for v in (x0, y0, x1, y1))
    for v, hi in ((x0, nx), (y0, ny), (x1, nx), (y1, ny)):
        if not 0.0 <= v <= hi:
            return math.inf

    def cell(ix: int, iy: int) -> float:
        return float(c[iy, ix]) if 0 <= ix < nx and 0 <= iy < ny else math.inf

    def around(v: float) -> list[int]:
        # indices of the cells whose closed extent along one axis contains coordinate v
        f = math.floor(v)
        return [f - 1, f] if f == v else [f]

    dx, dy = x1 - x0, y1 - y0
    length = math.hypot(dx, dy)
    if length == 0.0:
        free = any(math.isfinite(cell(i, j)) for i in around(x0) for j in around(y0))
        return 0.0 if free else math.inf

    crossings: list[float] = []
    for p0, d in ((x0, dx), (y0, dy)):
        if d == 0.0:
            continue
        lo, hi = sorted((p0, p0 + d))
        for k in range(math.floor(lo), math.ceil(hi) + 1):
            if lo < k < hi:
                crossings.append((k - p0) / d)
    crossings.sort()
    bounds = [0.0]
    last = None
    for t in crossings:
        if last is not None and (t - last) * length <= _REF_CORNER_TOL:
            continue  # a simultaneous crossing: a corner
        bounds.append(t)
        last = t
    bounds.append(1.0)

    total = 0.0
    for i in range(len(bounds) - 1):
        a, b = bounds[i], bounds[i + 1]
        tm = 0.5 * (a + b)
        mx, my = x0 + tm * dx, y0 + tm * dy
        if dy == 0.0 and my == math.floor(my):  # on a horizontal grid line
            col = math.floor(mx)
            piece = min(cell(col, int(my) - 1), cell(col, int(my)))
        elif dx == 0.0 and mx == math.floor(mx):  # on a vertical grid line
            row = math.floor(my)
            piece = min(cell(int(mx) - 1, row), cell(int(mx), row))
        else:
            piece = cell(math.floor(mx), math.floor(my))
        if math.isinf(piece):
            return math.inf
        total += piece * (b - a) * length

    def lethal(ix: int, iy: int) -> bool:
        return math.isinf(cell(ix, iy))

    for t in bounds[1:-1]:
        px, py = x0 + t * dx, y0 + t * dy
        kx, ky = round(px), round(py)
        if abs(px - kx) <= _REF_CORNER_TOL and abs(py - ky) <= _REF_CORNER_TOL:
            sw, ne = lethal(kx - 1, ky - 1), lethal(kx, ky)
            nw, se = lethal(kx - 1, ky), lethal(kx, ky - 1)
            if (sw and ne) or (nw and se):
                return math.inf
    return total


# ---------------------------------------------------------------------------- Theta*
# Oracle for terrapath._core.theta_star (eager Theta*, Nash, Daniel, Koenig and Felner 2010) on the
# corner lattice with exact segment costs from reference_segment_cost above. Same graph and
# relaxation rule as the kernel, written with tuples, dicts and heapq.
__all__ += ["reference_theta_star"]


def _ref_corners_around(v: float, hi: int) -> range:
    """Lattice coordinates of the corners of the cells whose closed extent contains ``v``."""
    return range(max(math.ceil(v) - 1, 0), min(math.floor(v) + 1, hi) + 1)


def _ref_turn_crosses_pinch(
    c: np.ndarray, corner: tuple[float, float], came: tuple[float, float], to: tuple[float, float]
) -> bool:
    """Whether a path arriving at ``corner`` from ``came`` and leaving to ``to`` squeezes through
    the two diagonally touching lethal cells there (blocking rule, docs/conventions.md, Cost)."""
    x, y = corner
    if x != math.floor(x) or y != math.floor(y):
        return False
    kx, ky = int(x), int(y)
    ny, nx = c.shape

    def lethal(ix: int, iy: int) -> bool:
        return not (0 <= ix < nx and 0 <= iy < ny) or math.isinf(c[iy, ix])

    ax, ay = x - came[0], y - came[1]
    bx, by = to[0] - x, to[1] - y
    # Wall SW-NE (along y = x): the free sides NW and SE are told apart by d . (-1, 1).
    if lethal(kx - 1, ky - 1) and lethal(kx, ky) and (ay - ax) * (by - bx) > 0.0:
        return True
    # Wall NW-SE (along y = -x): the sides SW and NE by d . (1, 1).
    return lethal(kx - 1, ky) and lethal(kx, ky - 1) and (ax + ay) * (bx + by) > 0.0


def reference_theta_star(
    cost: np.ndarray,
    start: tuple[float, float],
    goal: tuple[float, float],
    heuristic_weight: float = 1.0,
    segment: Callable[[np.ndarray, float, float, float, float], float] | None = None,
) -> tuple[float, list[tuple[float, float]] | None]:
    """Theta* over cell corners with exact segment costs (cell units).

    Parameters
    ----------
    cost : ndarray, shape (ny, nx)
        Cost per cell unit of each cell, ``inf`` lethal.
    start, goal : (x, y)
        Points in cell units, anywhere on the map (joined to the corners of the cells whose closed
        square contains them, and to each other, by straight segments).
    heuristic_weight : float
        ``w >= 1``; ``h`` = ``w`` x Euclidean distance to the goal x min free cost.
    segment : callable, optional
        ``segment(cost, x0, y0, x1, y1)``, the segment integral; :func:`reference_segment_cost`
        by default. Two independent integrators differ in the last few bits, which can flip a
        near-tie between two routes of the same real cost and send Theta* (not an optimal
        search) down another branch; passing the kernel's integrator isolates the search logic.

    Returns
    -------
    (cost, path)
        The search's cost (cell units) and the vertices from start to goal; ``(inf, None)`` when
        the goal is unreachable. Expanding ``s`` with parent ``p`` gives each neighbour ``q`` the
        cheaper of ``g(s) + c(s, q)`` and ``g(p) + c(p, q)`` (the shortcut wins ties), ``c`` the
        exact segment integral, skipping a turn at a corner that crosses between two diagonally
        touching lethal cells. The shortcut also wins near-ties (within a relative 1e-12, the
        rounding of collinear pieces), as in the kernel.
    """
    c = np.asarray(cost, dtype=float)
    ny, nx = c.shape
    free_costs = c[np.isfinite(c)]
    cmin = float(free_costs.min()) if free_costs.size else 1.0
    S, G = ("S",), ("G",)  # the special nodes; corners are (x, y) tuples of floats
    xy = {S: (float(start[0]), float(start[1])), G: (float(goal[0]), float(goal[1]))}
    goal_corners = {
        (float(i), float(j))
        for i in _ref_corners_around(goal[0], nx)
        for j in _ref_corners_around(goal[1], ny)
    }

    def pos(n):
        return xy.get(n, n)

    def h(n) -> float:
        x, y = pos(n)
        return heuristic_weight * cmin * math.hypot(x - goal[0], y - goal[1])

    seg_fn = reference_segment_cost if segment is None else segment

    def seg(a, b) -> float:
        (x0, y0), (x1, y1) = pos(a), pos(b)
        return seg_fn(c, x0, y0, x1, y1)

    def successors(n):
        if n == S:
            for i in _ref_corners_around(start[0], nx):
                for j in _ref_corners_around(start[1], ny):
                    yield (float(i), float(j))
            yield G
            return
        x, y = n
        for dx, dy in _MOVES:
            q = (x + dx, y + dy)
            if 0 <= q[0] <= nx and 0 <= q[1] <= ny:
                yield q
        if n in goal_corners:
            yield G

    def turn_ok(v, to) -> bool:
        par = parent[v]
        if par is None or v in (S, G):
            return True
        return not _ref_turn_crosses_pinch(c, pos(v), pos(par), pos(to))

    g = {S: 0.0}
    parent: dict = {S: None}
    closed: set = set()
    heap = [(h(S), -0.0, 0, S)]
    counter = 1
    while heap:
        _, neg_g, _, s = heapq.heappop(heap)
        if s in closed or -neg_g != g[s]:
            continue
        closed.add(s)
        if s == G:
            path = []
            node = s
            while node is not None:
                path.append(pos(node))
                node = parent[node]
            return g[s], path[::-1]
        p = parent[s]
        for q in successors(s):
            if q in closed:
                continue
            e = seg(s, q)
            if math.isinf(e):
                continue
            g2 = g[s] + e if turn_ok(s, q) else math.inf
            best, best_parent = g.get(q, math.inf), None
            if g2 < best:
                best, best_parent = g2, s
            if p is not None and turn_ok(p, q):
                g1 = g[p] + seg(p, q)
                if g1 < g.get(q, math.inf) and g1 <= g2 * (1.0 + 1e-12):
                    best, best_parent = g1, p
            if best_parent is not None:
                g[q] = best
                parent[q] = best_parent
                heapq.heappush(heap, (best + h(q), -best, counter, q))
                counter += 1
    return math.inf, None


# ---------------------------------------------------------------------------- steering lattice
# Oracle for terrapath._core.steering_lattice (the report's steering-limited interpolated search
# with Hybrid-A*-style (cell, heading bin) buckets). Written from the definition: successors by
# walking the square one cell out, angles compared in degrees, buckets in a dict, heapq.
__all__ += ["reference_steering_lattice"]


def reference_steering_lattice(
    cost: np.ndarray,
    start: tuple[float, float],
    goal: tuple[float, float],
    heading: float,
    *,
    delta: int = 6,
    max_heading_change_deg: float = 22.5,
    turn_penalty_per_rad: float = 0.0,
    heuristic_weight: float = 1.0,
    goal_tolerance: float = 0.5,
    goal_heading: float | None = None,
    goal_heading_tolerance_deg: float = 10.0,
    segment: Callable[[np.ndarray, float, float, float, float], float] | None = None,
    heuristic: Callable[[float, float, tuple[int, int] | None], float] | None = None,
) -> tuple[float, list[tuple[float, float]] | None]:
    """Steering-limited lattice search in cell units, one bucket per (cell, successor heading).

    Parameters
    ----------
    cost : ndarray, shape (ny, nx)
        Cost per cell unit, ``inf`` lethal.
    start, goal : (x, y)
        Points in cell units. The path starts at ``start``; it ends with a step landing within
        ``goal_tolerance`` of ``goal``.
    heading : float
        Start heading, radians.
    delta, max_heading_change_deg, heuristic_weight, goal_heading, goal_heading_tolerance_deg
        As in :class:`terrapath.search.steering_lattice.SteeringLatticeOptions` (the heading
        bins are one per successor heading).
    turn_penalty_per_rad : float
        Penalty per radian turned, cost x cell units.
    segment : callable, optional
        The segment integral; :func:`reference_segment_cost` by default.
    heuristic : callable, optional
        ``heuristic(x, y, step)`` (unweighted, cell units) for a state at ``(x, y)`` reached by
        the step offset ``step`` (lattice units; ``None`` at the start) instead of the
        Euclidean distance to the goal disc x the minimum cost. A successor where it is ``inf``
        is dropped (after it may have reached the goal), as the kernel's cost-to-go mode does.

    Returns
    -------
    (objective, path)
        The search's cost (line integral plus turn penalties, cell units) and the points from
        start to the landing point; ``(inf, None)`` when the search exhausts every bucket.
    """
    c = np.asarray(cost, dtype=float)
    ny, nx = c.shape
    free_costs = c[np.isfinite(c)]
    cmin = float(free_costs.min()) if free_costs.size else 1.0
    seg_fn = reference_segment_cost if segment is None else segment

    # The square of half-side delta (lattice units), walked counter-clockwise from (delta, 0).
    square: list[tuple[int, int]] = []
    a, b = delta, 0
    for dx, dy, n in (
        (0, 1, delta),
        (-1, 0, 2 * delta),
        (0, -1, 2 * delta),
        (1, 0, 2 * delta),
        (0, 1, delta),
    ):
        for _ in range(n):
            square.append((a, b))
            a, b = a + dx, b + dy
    dirs = sorted(set(square))
    ang = {d: math.degrees(math.atan2(d[1], d[0])) for d in dirs}

    def turn_deg(a1: float, a2: float) -> float:
        t = abs(a1 - a2) % 360.0
        return min(t, 360.0 - t)

    def pos(i: int, j: int) -> tuple[float, float]:
        return (start[0] + i / delta, start[1] + j / delta)

    def h(x: float, y: float, step: tuple[int, int] | None = None) -> float:
        if heuristic is not None:
            return heuristic_weight * heuristic(x, y, step)
        return (
            heuristic_weight
            * cmin
            * max(math.hypot(x - goal[0], y - goal[1]) - goal_tolerance, 0.0)
        )

    def bucket(x: float, y: float, d) -> tuple[int, int, object]:
        ix = min(max(math.floor(x), 0), nx - 1)
        iy = min(max(math.floor(y), 0), ny - 1)
        return (ix, iy, d)

    start_deg = math.degrees(heading)
    start_dir = min(dirs, key=lambda d: turn_deg(ang[d], start_deg))
    # state per bucket: (g, i, j, incoming direction or None at the start, parent bucket)
    s_key = bucket(*start, start_dir)
    states: dict = {s_key: (0.0, 0, 0, None, None)}
    closed: set = set()
    GOAL = ("goal",)
    goal_state = (math.inf, None)  # (g, (parent bucket, landing lattice point))
    heap = [(h(start[0], start[1], None), -0.0, 0, s_key)]
    counter = 1
    while heap:
        _, neg_g, _, key = heapq.heappop(heap)
        if key == GOAL:
            if -neg_g == goal_state[0]:
                break
            continue
        if key in closed or -neg_g != states[key][0]:
            continue
        closed.add(key)
        gk, i, j, came, _ = states[key]
        here = pos(i, j)
        cur_deg = start_deg if came is None else ang[came]
        for d in dirs:
            turn = turn_deg(ang[d], cur_deg)
            if turn > max_heading_change_deg + 1e-9:
                continue
            qi, qj = i + d[0], j + d[1]
            there = pos(qi, qj)
            if came is not None:
                # The vertex rule at a pinch corner (coordinates meant to be integers rounded).
                corner = (round(here[0], 9), round(here[1], 9))
                before = (here[0] - came[0] / delta, here[1] - came[1] / delta)
                if _ref_turn_crosses_pinch(c, corner, before, there):
                    continue
            e = seg_fn(c, here[0], here[1], there[0], there[1])
            if math.isinf(e):
                continue
            g2 = gk + e + turn_penalty_per_rad * math.radians(turn)
            heading_ok = goal_heading is None or turn_deg(ang[d], math.degrees(goal_heading)) <= (
                goal_heading_tolerance_deg + 1e-9
            )
            if (
                heading_ok
                and math.hypot(there[0] - goal[0], there[1] - goal[1]) <= goal_tolerance
                and g2 < goal_state[0]
            ):
                goal_state = (g2, (key, (qi, qj)))
                heapq.heappush(heap, (g2, -g2, counter, GOAL))
                counter += 1
            qk = bucket(*there, d)
            if qk in closed or (qk in states and g2 >= states[qk][0]):
                continue
            hq = h(there[0], there[1], d)
            if math.isinf(hq):
                continue
            states[qk] = (g2, qi, qj, d, key)
            heapq.heappush(heap, (g2 + hq, -g2, counter, qk))
            counter += 1
    if goal_state[1] is None:
        return math.inf, None
    key, (li, lj) = goal_state[1]
    path = [pos(li, lj)]
    while key is not None:
        _, i, j, _, parent_key = states[key]
        path.append(pos(i, j))
        key = parent_key
    return goal_state[0], path[::-1]


__all__ += ["static_body_hits"]


def static_body_hits(log, scn) -> int:
    """Logged poses of a drive whose body meets a static obstacle present at that time.

    The known map, the scenario's hidden obstacles and each roulette obstacle from the time the
    log says it dropped (``true_grid`` holds every obstacle ever present; a roulette obstacle may
    appear later where the vehicle once was, so each pose is checked against the obstacles present
    at its time); moving obstacles are the drive's own check. Exact body check
    (``body_overlaps_lethal``) at every logged pose.
    """
    from terrapath.maps.obstacles import RectangleObstacle
    from terrapath.motion.primitives import body_overlaps_lethal

    lethal = np.array(scn.grid.lethal)
    for ob in scn.hidden_obstacles:
        lethal |= ob.rasterize(scn.grid)
    arrivals = sorted(
        (e["time"], RectangleObstacle(tuple(e["center"]), e["size_m"], 1.0))
        for e in log.events
        if e["kind"] == "roulette"
    )
    hits, k = 0, 0
    grid = scn.grid.with_cost(np.where(lethal, np.inf, 1.0))
    for t, pose in zip(log.times, log.poses, strict=True):
        changed = False
        while k < len(arrivals) and arrivals[k][0] <= t:
            lethal |= arrivals[k][1].rasterize(scn.grid)
            k, changed = k + 1, True
        if changed:
            grid = scn.grid.with_cost(np.where(lethal, np.inf, 1.0))
        hits += body_overlaps_lethal(grid, scn.vehicle, pose)
    assert (lethal <= log.true_grid.lethal).all()
    return hits


# ---------------------------------------------------------------------------- slopes and time
# Oracles for the terrain field (docs/conventions.md, Elevation, slope and time), written from
# the rule, not from terrapath.maps.slope or terrapath._core.attitude: Horn's gradient by padding
# and slicing, pitch and roll of a straight piece, the cells whose interior a segment enters (by
# sorting its grid-line crossings), and Dijkstra over the explicit 8-connected graph of
# direction-dependent edge weights (scipy.sparse.csgraph).
__all__ += [
    "reference_attitude_violations",
    "reference_gradient",
    "reference_grid_dijkstra",
    "reference_move_weights",
]

#: A pose this close to a limit (in tangents) counts as within it.
_REF_ATT_TOL = 1e-9


def reference_gradient(z: np.ndarray, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """Horn's ``(dz/dx, dz/dy)`` per cell, rows from the south, border cells repeat their edge."""
    p = np.pad(np.asarray(z, dtype=float), 1, mode="edge")
    # p[1:-1, 2:] is the east neighbour, p[2:, 1:-1] the north one (row 0 south)
    ne, e, se = p[2:, 2:], p[1:-1, 2:], p[:-2, 2:]
    nw, w, sw = p[2:, :-2], p[1:-1, :-2], p[:-2, :-2]
    n, s = p[2:, 1:-1], p[:-2, 1:-1]
    gx = ((ne + 2 * e + se) - (nw + 2 * w + sw)) / (8.0 * resolution)
    gy = ((nw + 2 * n + ne) - (sw + 2 * s + se)) / (8.0 * resolution)
    return gx, gy


def _ref_interior_cells(x0: float, y0: float, x1: float, y1: float) -> list[tuple[int, int]]:
    """Cells (ix, iy) whose open interior the segment (cell units) passes through."""
    dx, dy = x1 - x0, y1 - y0
    ts = [0.0, 1.0]
    for p0, d in ((x0, dx), (y0, dy)):
        if d != 0.0:
            lo, hi = sorted((p0, p0 + d))
            ts += [(k - p0) / d for k in range(math.floor(lo), math.ceil(hi) + 1) if lo < k < hi]
    ts.sort()
    out = []
    for a, b in itertools.pairwise(ts):
        if (b - a) * math.hypot(dx, dy) <= 1e-9:
            continue
        mx, my = x0 + 0.5 * (a + b) * dx, y0 + 0.5 * (a + b) * dy
        on_line = (dy == 0.0 and abs(my - round(my)) < 1e-9) or (
            dx == 0.0 and abs(mx - round(mx)) < 1e-9
        )
        if not on_line:
            out.append((math.floor(mx), math.floor(my)))
    return out


def reference_attitude_violations(
    elevation: np.ndarray,
    resolution: float,
    origin: tuple[float, float],
    xy: np.ndarray,
    max_tan_pitch: float,
    max_tan_roll: float,
) -> list[tuple[int, int, int, float, float]]:
    """Every (segment, ix, iy, tan pitch, tan roll) of a polyline that breaks the attitude limits.

    A straight piece heads along its own direction; in every cell whose interior it passes
    through (not along a grid line, not merely through a corner) it must keep
    ``|tan pitch| <= max_tan_pitch`` and ``|tan roll| <= max_tan_roll``; an unknown (NaN)
    gradient breaks both. ``xy`` in world metres.
    """
    gx, gy = reference_gradient(elevation, resolution)
    ny, nx = gx.shape
    pts = (np.asarray(xy, dtype=float) - np.asarray(origin, dtype=float)) / resolution
    bad = []
    for i in range(len(pts) - 1):
        (ax, ay), (bx, by) = pts[i], pts[i + 1]
        d = math.hypot(bx - ax, by - ay)
        if d == 0.0:
            continue
        c, s = (bx - ax) / d, (by - ay) / d
        for ix, iy in _ref_interior_cells(ax, ay, bx, by):
            ix, iy = min(max(ix, 0), nx - 1), min(max(iy, 0), ny - 1)
            tpitch = gx[iy, ix] * c + gy[iy, ix] * s
            troll = -gx[iy, ix] * s + gy[iy, ix] * c
            if not (
                abs(tpitch) <= max_tan_pitch + _REF_ATT_TOL
                and abs(troll) <= max_tan_roll + _REF_ATT_TOL
            ):
                bad.append((i, ix, iy, float(tpitch), float(troll)))
    return bad


def reference_move_weights(
    gx: np.ndarray,
    gy: np.ndarray,
    cost: np.ndarray,
    speed: np.ndarray | None,
    c: float,
    s: float,
    max_tan_pitch: float,
    max_tan_roll: float,
    uphill: float = 0.5,
    downhill: float = 0.3,
) -> np.ndarray:
    """Per-cell weight per metre of travel in direction (c, s); ``inf`` where infeasible.

    ``speed`` None: the cost objective (the cell's cost where the attitude is within the
    limits). Else seconds per metre, ``1 / (speed (1 - slowdown min(1, |tan pitch| / max)))``
    with the uphill slowdown when climbing (tan pitch >= 0) and the downhill one descending.
    """
    tpitch = gx * c + gy * s
    troll = -gx * s + gy * c
    with np.errstate(invalid="ignore"):
        ok = (np.abs(tpitch) <= max_tan_pitch + _REF_ATT_TOL) & (
            np.abs(troll) <= max_tan_roll + _REF_ATT_TOL
        )
    ok &= np.isfinite(cost)
    if speed is None:
        return np.where(ok, cost, np.inf)
    frac = np.minimum(np.abs(np.nan_to_num(tpitch)) / max_tan_pitch, 1.0)
    v = speed * (1.0 - np.where(tpitch >= 0.0, uphill, downhill) * frac)
    with np.errstate(divide="ignore"):
        return np.where(ok & (v > 0.0), 1.0 / np.where(v > 0.0, v, 1.0), np.inf)


def reference_grid_dijkstra(
    weights: Callable[[float, float], np.ndarray],
    cost: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    resolution: float,
) -> float:
    """Optimum of the 8-connected grid with direction-dependent weights, by scipy's Dijkstra.

    ``weights(c, s)`` gives the per-cell weight per metre for travel in direction (c, s) (see
    :func:`reference_move_weights`); a move from cell a to neighbour b of length L metres weighs
    ``L (w_a + w_b) / 2``. A diagonal move needs both orthogonal neighbours non-lethal (``cost``
    finite). Returns the objective in weight x metres (``inf`` if unreachable).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    ny, nx = cost.shape
    idx = np.arange(ny * nx).reshape(ny, nx)
    free = np.isfinite(cost)
    rows, cols, vals = [], [], []
    for dx, dy in _MOVES:
        L = math.hypot(dx, dy) * resolution
        w = weights(dx / math.hypot(dx, dy), dy / math.hypot(dx, dy))
        # source cells a = (ix, iy), targets b = (ix + dx, iy + dy), both on the map
        ya = slice(max(0, -dy), ny - max(0, dy))
        xa = slice(max(0, -dx), nx - max(0, dx))
        yb = slice(max(0, dy), ny - max(0, -dy))
        xb = slice(max(0, dx), nx - max(0, -dx))
        e = 0.5 * L * (w[ya, xa] + w[yb, xb])
        ok = np.isfinite(e) & free[ya, xa] & free[yb, xb]
        if dx and dy:  # no corner cutting: both orthogonal neighbours free
            ok &= free[ya, xb] & free[yb, xa]
        rows.append(idx[ya, xa][ok])
        cols.append(idx[yb, xb][ok])
        vals.append(e[ok])
    n = ny * nx
    m = coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    ).tocsr()
    d = dijkstra(m, directed=True, indices=idx[start[1], start[0]])
    return float(d[idx[goal[1], goal[0]]])


def grid_graph(cost: np.ndarray):
    """The 8-connected no-corner-cutting graph of a cost array (``inf``: lethal), for scipy.

    Edge cost = step length (1 or sqrt 2 cells) x the mean of the two cell costs; a diagonal needs
    both orthogonal cells free. Each edge is stored once: search it with ``directed=False``.
    """
    from scipy.sparse import coo_matrix

    ny, nx = cost.shape
    free = np.isfinite(cost)
    idx = np.arange(ny * nx).reshape(ny, nx)
    rows, cols, w = [], [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (-1, 1)):
        for y in range(ny):
            for x in range(nx):
                x2, y2 = x + dx, y + dy
                if not (0 <= x2 < nx and 0 <= y2 < ny) or not (free[y, x] and free[y2, x2]):
                    continue
                if dx and dy and not (free[y, x2] and free[y2, x]):
                    continue
                rows.append(idx[y, x])
                cols.append(idx[y2, x2])
                w.append((math.sqrt(2.0) if dx and dy else 1.0) * (cost[y, x] + cost[y2, x2]) / 2.0)
    return coo_matrix((w, (rows, cols)), shape=(ny * nx, ny * nx)).tocsr()


def raw_pgm(path: str | os.PathLike[str]) -> np.ndarray:
    """An 8-bit P5 (PGM) raster, row 0 at the top: a parser of its own, for the ROS map oracles."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:2] == b"P5"
    fields: list[int] = []
    pos = 2
    while len(fields) < 3:
        while data[pos : pos + 1].isspace():
            pos += 1
        if data[pos : pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end : end + 1].isspace():
            end += 1
        fields.append(int(data[pos:end]))
        pos = end
    w, h, maxval = fields
    assert maxval == 255
    return np.frombuffer(data[pos + 1 : pos + 1 + w * h], dtype=np.uint8).reshape(h, w)
