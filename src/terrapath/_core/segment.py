"""Exact line integral of cell cost along a segment, and line of sight, on a cost grid.

Everything here works in *cell units*: continuous coordinates in which cell ``(ix, iy)`` spans
``[ix, ix+1) x [iy, iy+1)`` and cell corners are integer points. ``cost[iy, ix]`` is the cost per
unit length of cell ``(ix, iy)``, finite > 0 or ``+inf`` (lethal). The map is the rectangle
``[0, nx] x [0, ny]``.

The walk is the grid traversal of Amanatides and Woo ("A fast voxel traversal algorithm for ray
tracing", Eurographics 1987): the segment ``P(t) = P0 + t (P1 - P0)``, ``t in [0, 1]``, is cut at
its crossings of the integer lines ``x = k`` and ``y = m``; between two consecutive crossings it
lies in one cell (or, for a segment lying exactly on a grid line, on one cell edge). Unlike the
classic incremental form, each crossing parameter is recomputed from its line index,
``t = (k - x0) / dx``, so errors do not accumulate along long segments, and the number of lines
crossed is counted from the integer cell indices of the two endpoints, so the walk never steps
outside the cells the segment really touches.

Cost rules (docs/conventions.md, Cost)
--------------------------------------
* In the interior of a cell the cell's cost counts, times the length of the piece.
* On the edge between two cells (a segment lying exactly on a grid line) the cheaper of the two
  cells counts; on the map border only the inside cell exists.
* A corner point has zero length.

Blocking rules (the segment's integral is then ``+inf``)
--------------------------------------------------------
The obstacle set is: the open interior of every lethal cell; every open edge whose two sides are
lethal (cells off the map count as lethal here, so a border edge of a lethal cell is blocked); and
every *pinch corner*, a grid corner whose two diagonally opposite cells (SW and NE, or NW and SE)
are both lethal. A segment is blocked if its *relative interior* (the segment minus its two
endpoints) meets the obstacle set, or if it leaves the map.

* Passing *through* a pinch corner is blocked whatever the direction, including along a grid line
  (the two lethal cells touch there and form a wall).
* An endpoint lying exactly on a pinch corner is *not* passing through it: a segment that starts
  or ends there, coming from a free cell, is allowed. Any-angle paths on the corner lattice need
  to turn at such corners. A polyline could then squeeze through a pinch corner as a vertex, so
  :func:`polyline_cost` adds the vertex rule: at a vertex on a pinch corner, the path is blocked if
  it arrives from one side of the wall formed by the two lethal cells and leaves on the other side
  (see :func:`vertex_crosses_pinch`).
* A zero-length segment (a single point) costs 0, and is blocked only if every on-map cell whose
  closed square contains the point is lethal (the point is not in the closure of free space).

Floating-point robustness
-------------------------
Endpoint coordinates within ``SNAP_CELLS`` of an integer are snapped onto it, so points converted
from world metres (``(x - x0) / r``) that are meant to lie on grid lines or corners do. Two
crossings closer than ``CORNER_TOL_CELLS`` along the segment are treated as one simultaneous
crossing of a corner.

Where a path is blocked
-----------------------
:func:`polyline_first_blocked` answers "is this path still free, and if not, where does it stop
being free" with the same walk: it tests each segment as :func:`segment_cost` does and walks a
blocked one again in a third mode of the walk, which reports the first blocked stretch (pieces
in lethal cells or on edges between two lethal cells, pinch corners, the part off the map)
instead of the integral. A path is blocked there exactly when :func:`polyline_cost` is ``+inf``.

The kernels allocate nothing (but a 6-float scratch array in :func:`polyline_first_blocked`);
they also run with ``NUMBA_DISABLE_JIT=1``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "CORNER_TOL_CELLS",
    "SNAP_CELLS",
    "pinch_corner",
    "polyline_blocked",
    "polyline_cost",
    "polyline_first_blocked",
    "segment_blocked",
    "segment_cells",
    "segment_cells_capacity",
    "segment_cost",
    "snap",
    "vertex_crosses_pinch",
]

#: Endpoint coordinates closer than this (cells) to an integer are snapped onto it.
SNAP_CELLS = 1e-9
#: Crossings of an x line and a y line closer than this (cells, along the segment) are one corner.
CORNER_TOL_CELLS = 1e-9

_INF = np.inf


@njit(cache=True, nogil=True, inline="always")
def snap(v):
    """``v`` snapped to the nearest integer if it lies within ``SNAP_CELLS`` of it.

    Every kernel that tests whether a point lies on a grid line or corner snaps it first, so
    they all agree with the segment walk.
    """
    if not abs(v) < 1e15:  # NaN, inf and huge values stay as they are (and fail the map test)
        return v
    r = math.floor(v + 0.5)
    if abs(v - r) <= SNAP_CELLS:
        return r
    return v


@njit(cache=True, nogil=True, inline="always")
def _lethal(cost, ix, iy):
    """True if cell (ix, iy) is lethal or off the map."""
    ny, nx = cost.shape
    if ix < 0 or iy < 0 or ix >= nx or iy >= ny:
        return True
    return cost[iy, ix] == _INF


@njit(cache=True, nogil=True, inline="always")
def _cell(cost, ix, iy):
    """Cost of cell (ix, iy), ``+inf`` off the map."""
    ny, nx = cost.shape
    if ix < 0 or iy < 0 or ix >= nx or iy >= ny:
        return _INF
    return cost[iy, ix]


@njit(cache=True, nogil=True, inline="always")
def pinch_corner(cost, cx, cy):
    """Which diagonal pairs of the four cells around corner (cx, cy) are both lethal.

    Returns a bit mask: 1 if SW (cx-1, cy-1) and NE (cx, cy) are lethal, 2 if NW (cx-1, cy) and
    SE (cx, cy-1) are lethal; 0 if the corner is not a pinch corner.
    """
    m = 0
    if _lethal(cost, cx - 1, cy - 1) and _lethal(cost, cx, cy):
        m |= 1
    if _lethal(cost, cx - 1, cy) and _lethal(cost, cx, cy - 1):
        m |= 2
    return m


@njit(cache=True, nogil=True, inline="always")
def _edge_cost(cost, ix, iy, line):
    """Cost along a grid-line piece: the cheaper of the two cells beside it (inf off the map).

    ``line == 1``: the horizontal line y = iy, beside cells (ix, iy - 1) and (ix, iy);
    ``line == 2``: the vertical line x = ix, beside cells (ix - 1, iy) and (ix, iy).
    """
    if line == 1:
        return min(_cell(cost, ix, iy - 1), _cell(cost, ix, iy))
    return min(_cell(cost, ix - 1, iy), _cell(cost, ix, iy))


@njit(cache=True, nogil=True)
def _edge_cell(cost, ix, iy, line):
    """The on-map cell whose cost a piece counts (for :func:`segment_cells`)."""
    ny, nx = cost.shape
    if line == 0:
        return ix, iy
    if line == 1:
        lo, hi = _cell(cost, ix, iy - 1), _cell(cost, ix, iy)
        if lo < hi or (lo == hi and iy >= ny):
            return ix, iy - 1
        return ix, iy
    lo, hi = _cell(cost, ix - 1, iy), _cell(cost, ix, iy)
    if lo < hi or (lo == hi and ix >= nx):
        return ix - 1, iy
    return ix, iy


@njit(cache=True, nogil=True)
def _point_blocked(cost, x, y):
    """True if no free cell's closed square contains the on-map point (x, y) (cell units)."""
    fx = math.floor(x)
    fy = math.floor(y)
    ix_lo = int(fx) - 1 if fx == x else int(fx)
    iy_lo = int(fy) - 1 if fy == y else int(fy)
    for iy in range(iy_lo, int(fy) + 1):
        for ix in range(ix_lo, int(fx) + 1):
            if not _lethal(cost, ix, iy):
                return False
    return True


@njit(cache=True, nogil=True)
def _walk(cost, x0, y0, x1, y1, out_ix, out_iy, out_len):
    """The one grid walk behind every kernel of this module.

    Parameters
    ----------
    cost : ndarray of float64, shape (ny, nx)
    x0, y0, x1, y1 : float
        Segment endpoints, cell units (snapped here).
    out_ix, out_iy : ndarray of int64, shape (cap,), or None
    out_len : ndarray of float64, shape (cap,), or None
        When given, each piece's cell and length (cell units) are written there (for a piece on
        an edge, the cell whose cost counts) and the walk goes on to the end of a blocked
        segment. ``None`` compiles a specialisation that records nothing and returns as soon as
        the segment is blocked (numba prunes the ``is None`` branches).

    Returns
    -------
    integral : float
        Integral of cost along the segment in cell units (length in cells x cost), ``+inf`` if
        blocked or off the map.
    n : int
        Number of pieces walked; -1 if the segment leaves the map, -2 if the out arrays are too
        short (nothing beyond their capacity is written).
    """
    ny, nx = cost.shape
    x0 = snap(x0)
    y0 = snap(y0)
    x1 = snap(x1)
    y1 = snap(y1)
    # The map is convex: the segment stays on it iff both endpoints do (NaN fails too).
    if not (0.0 <= x0 <= nx and 0.0 <= y0 <= ny and 0.0 <= x1 <= nx and 0.0 <= y1 <= ny):
        return _INF, -1
    dx = x1 - x0
    dy = y1 - y0
    if dx == 0.0 and dy == 0.0:
        return (_INF if _point_blocked(cost, x0, y0) else 0.0), 0
    return _dispatch(cost, x0, y0, x1, y1, out_ix, out_iy, out_len, None)


@njit(cache=True, nogil=True, inline="always")
def _dispatch(cost, x0, y0, x1, y1, out_ix, out_iy, out_len, span):
    """:func:`_steps` for a non-degenerate on-map segment (snapped), by the kind of its pieces."""
    # Pieces lie in cell interiors unless the segment runs exactly along a grid line: along
    # the horizontal line y = iy (edge = 1) or the vertical line x = ix (edge = 2). The two
    # cases share one walk compiled twice: with edge=None the edge branches are pruned and the
    # loop is as tight as a plain Amanatides-Woo walk.
    if y1 == y0 and y0 == math.floor(y0):
        return _steps(cost, x0, y0, x1, y1, 1, out_ix, out_iy, out_len, span)
    if x1 == x0 and x0 == math.floor(x0):
        return _steps(cost, x0, y0, x1, y1, 2, out_ix, out_iy, out_len, span)
    return _steps(cost, x0, y0, x1, y1, None, out_ix, out_iy, out_len, span)


@njit(cache=True, nogil=True)
def _steps(cost, x0, y0, x1, y1, edge, out_ix, out_iy, out_len, span):
    """The stepping loop of :func:`_walk` for a non-degenerate on-map segment (snapped).

    ``span`` is None, or (for :func:`_walk_span`) a float64 array of 6 that receives the first
    blocked stretch instead of the integral being returned (see :func:`_span_add`); the piece
    parameters ``t`` of this walk map to ``span[3] + t * span[4]`` there.
    """
    dx = x1 - x0
    dy = y1 - y0
    length = math.sqrt(dx * dx + dy * dy)
    # Current cell (or line) index and the index of the last one, per axis. Moving in +x from
    # x0 the first cell is floor(x0); moving in -x it is ceil(x0) - 1 (so a start on a line
    # belongs to the cell the segment enters). The lines crossed strictly inside the segment
    # are then exactly |i_end - i| in number, so the walk never steps past the last cell.
    if dx > 0.0:
        sx = 1
        ix = math.floor(x0)
        ix_end = math.ceil(x1) - 1
        inv_dx = 1.0 / dx
    elif dx < 0.0:
        sx = -1
        ix = math.ceil(x0) - 1
        ix_end = math.floor(x1)
        inv_dx = 1.0 / dx
    else:
        sx = 0
        ix = math.floor(x0)
        ix_end = ix
        inv_dx = 0.0
    if dy > 0.0:
        sy = 1
        iy = math.floor(y0)
        iy_end = math.ceil(y1) - 1
        inv_dy = 1.0 / dy
    elif dy < 0.0:
        sy = -1
        iy = math.ceil(y0) - 1
        iy_end = math.floor(y1)
        inv_dy = 1.0 / dy
    else:
        sy = 0
        iy = math.floor(y0)
        iy_end = iy
        inv_dy = 0.0
    nsx = abs(ix_end - ix)
    nsy = abs(iy_end - iy)
    # The next x line is x = ix + ox (ox = 1 going east, 0 going west), likewise y = iy + oy;
    # tx, ty are their parameters, recomputed from the line index (no accumulated error), and
    # inf once no line is left to cross.
    ox = 1 if sx > 0 else 0
    oy = 1 if sy > 0 else 0
    tx = (ix + ox - x0) * inv_dx if nsx > 0 else _INF
    ty = (iy + oy - y0) * inv_dy if nsy > 0 else _INF
    tol_t = CORNER_TOL_CELLS / length

    cap = 0
    if out_len is not None:
        cap = min(out_len.shape[0], out_ix.shape[0], out_iy.shape[0])
    acc = 0.0
    t_prev = 0.0
    n = 0
    blocked = False
    while True:
        last = nsx == 0 and nsy == 0
        if edge is None:
            c = cost[iy, ix]
        else:
            c = _edge_cost(cost, ix, iy, edge)
        t = 1.0 if last else min(tx, ty)
        if c == _INF:
            if span is not None:
                _span_add(span, t_prev, t)
            elif out_len is None:
                return _INF, n + 1
            blocked = True
        else:
            acc += c * (t - t_prev)
            if span is not None:
                if span[1] >= 0.0 and t > t_prev:
                    span[5] = 1.0  # a free piece: the first blocked stretch has ended
                    return _INF, n + 1
        if out_len is not None:
            if n >= cap:
                return (_INF if blocked else acc * length), -2
            if edge is None:
                out_ix[n] = ix
                out_iy[n] = iy
            else:
                cx, cy = _edge_cell(cost, ix, iy, edge)
                out_ix[n] = cx
                out_iy[n] = cy
            out_len[n] = (t - t_prev) * length
        n += 1
        if last:
            break
        t_prev = t
        if tx + tol_t < ty:
            # Crossing an x line; along a horizontal grid line, that point is a corner.
            if edge is not None:
                if pinch_corner(cost, ix + ox, iy) != 0:
                    if span is not None:
                        _span_add(span, t_prev, t_prev)
                    elif out_len is None:
                        return _INF, n
                    blocked = True
            ix += sx
            nsx -= 1
            tx = (ix + ox - x0) * inv_dx if nsx > 0 else _INF
        elif ty + tol_t < tx:
            if edge is not None:
                if pinch_corner(cost, ix, iy + oy) != 0:
                    if span is not None:
                        _span_add(span, t_prev, t_prev)
                    elif out_len is None:
                        return _INF, n
                    blocked = True
            iy += sy
            nsy -= 1
            ty = (iy + oy - y0) * inv_dy if nsy > 0 else _INF
        else:
            # Both lines at once: the segment passes through the corner (ix + ox, iy + oy) into
            # the diagonal cell, never entering the two side cells.
            if pinch_corner(cost, ix + ox, iy + oy) != 0:
                if span is not None:
                    _span_add(span, t_prev, t_prev)
                elif out_len is None:
                    return _INF, n
                blocked = True
            ix += sx
            nsx -= 1
            tx = (ix + ox - x0) * inv_dx if nsx > 0 else _INF
            iy += sy
            nsy -= 1
            ty = (iy + oy - y0) * inv_dy if nsy > 0 else _INF

    if blocked:
        return _INF, n
    return acc * length, n


@njit(cache=True, nogil=True, inline="always")
def _span_add(span, ta, tb):
    """Add the blocked part ``[ta, tb]`` of a walk to the first blocked stretch kept in ``span``.

    ``span`` is ``[t_lo, a, b, u0, du, closed]``: a walk's parameter ``t`` is the segment's
    ``u0 + t du``; only the blocked parts reaching beyond ``t_lo`` count (one that starts at or
    after it, a single point included), cut to begin at ``t_lo``. The stretch is ``[a, b]``
    (``a < 0``: none yet); the walk sets ``closed`` when a free piece ends it. Blocked parts come
    in order and touch until then, so adding one only moves ``b``.
    """
    a = span[3] + ta * span[4]
    b = span[3] + tb * span[4]
    if b > span[0] or a >= span[0]:
        if span[1] < 0.0:
            span[1] = max(a, span[0])
        span[2] = b


@njit(cache=True, nogil=True)
def _walk_span(cost, x0, y0, x1, y1, t_lo, span):
    """The first blocked stretch of the segment from parameter ``t_lo`` on (written to ``span``).

    The same walk and rules as :func:`segment_cost`, but the part of the segment off the map is
    a blocked stretch like any other (the walk covers the part on it). On return ``span[1]`` is
    where the stretch begins (-1: none at or after ``t_lo``), ``span[2]`` where it ends and
    ``span[5]`` is 1 if the segment is free again after it, 0 if it stays blocked to its end;
    parameters run over ``[0, 1]`` along the segment.
    """
    ny, nx = cost.shape
    x0 = snap(x0)
    y0 = snap(y0)
    x1 = snap(x1)
    y1 = snap(y1)
    span[0] = t_lo
    span[1] = -1.0
    span[2] = -1.0
    span[3] = 0.0
    span[4] = 1.0
    span[5] = 0.0
    on0 = 0.0 <= x0 <= nx and 0.0 <= y0 <= ny
    on1 = 0.0 <= x1 <= nx and 0.0 <= y1 <= ny
    dx = x1 - x0
    dy = y1 - y0
    if dx == 0.0 and dy == 0.0:
        if not on0 or _point_blocked(cost, x0, y0):
            _span_add(span, 0.0, 0.0)
        return
    # The part on the map, [u0, u1] (Liang-Barsky clipping; the map is convex).
    u0 = 0.0
    u1 = 1.0
    if not (on0 and on1):
        if not (abs(x0) < 1e15 and abs(y0) < 1e15 and abs(x1) < 1e15 and abs(y1) < 1e15):
            u1 = -1.0  # NaN or huge: all off the map
        for axis in range(2):
            p0 = x0 if axis == 0 else y0
            d = dx if axis == 0 else dy
            hi = nx if axis == 0 else ny
            if d == 0.0:
                if not 0.0 <= p0 <= hi:
                    u1 = -1.0
            else:
                ua = (0.0 - p0) / d
                ub = (hi - p0) / d
                u0 = max(u0, min(ua, ub))
                u1 = min(u1, max(ua, ub))
    if u0 >= u1:
        _span_add(span, 0.0, 1.0)
        return
    if u0 > 0.0:
        _span_add(span, 0.0, u0)
    ax, ay, bx, by = x0, y0, x1, y1
    if u0 > 0.0:
        ax = snap(min(max(x0 + u0 * dx, 0.0), nx))
        ay = snap(min(max(y0 + u0 * dy, 0.0), ny))
    if u1 < 1.0:
        bx = snap(min(max(x0 + u1 * dx, 0.0), nx))
        by = snap(min(max(y0 + u1 * dy, 0.0), ny))
    if ax != bx or ay != by:
        span[3] = u0
        span[4] = u1 - u0
        _dispatch(cost, ax, ay, bx, by, None, None, None, span)
        span[3] = 0.0
        span[4] = 1.0
        if span[5] != 0.0:
            return
    if u1 < 1.0:
        _span_add(span, u1, 1.0)


@njit(cache=True, nogil=True)
def segment_cost(cost, x0, y0, x1, y1):
    """Exact integral of cell cost along the segment (x0, y0)-(x1, y1), cell units.

    Parameters
    ----------
    cost : ndarray of float64, shape (ny, nx)
        Cost per unit length of each cell, ``+inf`` lethal.
    x0, y0, x1, y1 : float
        Endpoints in cell units (cell (ix, iy) spans [ix, ix+1) x [iy, iy+1)).

    Returns
    -------
    float
        Length in cells times cost, summed over the pieces; multiply by the resolution for
        metres. ``+inf`` if the segment is blocked (module docstring) or leaves the map.
    """
    c, _ = _walk(cost, x0, y0, x1, y1, None, None, None)
    return c


@njit(cache=True, nogil=True)
def segment_blocked(cost, x0, y0, x1, y1):
    """True if the segment has no line of sight (blocked or off the map); see :func:`segment_cost`."""
    c, _ = _walk(cost, x0, y0, x1, y1, None, None, None)
    return c == _INF


@njit(cache=True, nogil=True)
def segment_cells(cost, x0, y0, x1, y1, out_ix, out_iy, out_len):
    """The cells the segment crosses, in order, with the length of each crossing.

    Parameters
    ----------
    cost : ndarray of float64, shape (ny, nx)
    x0, y0, x1, y1 : float
        Endpoints, cell units.
    out_ix, out_iy : ndarray of int64, shape (cap,)
    out_len : ndarray of float64, shape (cap,)
        Filled with each piece's cell and its length in cells. For a piece lying on a grid line
        the cell whose cost counts (the cheaper neighbour) is given. A capacity of
        :func:`segment_cells_capacity` is always enough.

    Returns
    -------
    int
        Number of pieces written (0 for a zero-length segment); -1 if the segment leaves the map;
        -2 if the out arrays are too short. Blocked segments are walked to the end all the same.
    """
    _, n = _walk(cost, x0, y0, x1, y1, out_ix, out_iy, out_len)
    return n


@njit(cache=True, nogil=True)
def segment_cells_capacity(x0, y0, x1, y1):
    """An upper bound on the number of pieces :func:`segment_cells` writes."""
    return math.ceil(abs(x1 - x0)) + math.ceil(abs(y1 - y0)) + 2


@njit(cache=True, nogil=True, inline="always")
def vertex_crosses_pinch(mask, ax, ay, bx, by):
    """Whether a path turning at a pinch corner crosses the wall of its lethal diagonal pair.

    ``(ax, ay)`` is the direction of the incoming segment (towards the corner), ``(bx, by)`` the
    outgoing one. For the lethal pair SW/NE (mask bit 1) the wall runs along y = x through the
    corner and its free sides (NW, SE) are told apart by the sign of ``d . (-1, 1)``; for the
    pair NW/SE (bit 2) the wall runs along y = -x and the sides (SW, NE) by ``d . (1, 1)``.
    Arriving from a side, the incoming direction points away from that side, so the path
    crosses the wall when the incoming and outgoing directions fall on the same side. A zero dot
    product means a segment running into a lethal cell, which is blocked on its own.
    """
    if mask & 1:
        s_in = ay - ax
        s_out = by - bx
        if s_in * s_out > 0.0:
            return True
    if mask & 2:
        s_in = ax + ay
        s_out = bx + by
        if s_in * s_out > 0.0:
            return True
    return False


@njit(cache=True, nogil=True)
def _polyline(cost, xs, ys):
    """Integral along a polyline (cell units), with the vertex rule at pinch corners."""
    ny, nx = cost.shape
    n = xs.shape[0]
    if n == 0:
        return 0.0
    total = 0.0
    # Direction of the last non-degenerate segment, for the vertex rule at pinch corners.
    have_dir = False
    ax = 0.0
    ay = 0.0
    px = snap(xs[0])
    py = snap(ys[0])
    for i in range(1, n):
        qx = snap(xs[i])
        qy = snap(ys[i])
        bx = qx - px
        by = qy - py
        if bx == 0.0 and by == 0.0:
            continue
        if (
            have_dir
            and 0.0 <= px <= nx
            and 0.0 <= py <= ny
            and px == math.floor(px)
            and py == math.floor(py)
        ):
            m = pinch_corner(cost, int(px), int(py))
            if m != 0 and vertex_crosses_pinch(m, ax, ay, bx, by):
                return _INF
        c, _ = _walk(cost, px, py, qx, qy, None, None, None)
        if c == _INF:
            return _INF
        total += c
        have_dir = True
        ax = bx
        ay = by
        px = qx
        py = qy
    if not have_dir:
        # Every point is the same: a single point.
        c, _ = _walk(cost, px, py, px, py, None, None, None)
        return c
    return total


@njit(cache=True, nogil=True)
def polyline_cost(cost, xs, ys):
    """Exact integral of cell cost along the polyline through ``(xs[i], ys[i])``, cell units.

    Parameters
    ----------
    cost : ndarray of float64, shape (ny, nx)
    xs, ys : ndarray of float64, shape (N,)
        Vertices in cell units. Repeated consecutive vertices are skipped; a single point (or all
        points equal) costs 0 unless it lies inside the obstacle set (then ``+inf``).

    Returns
    -------
    float
        Sum of :func:`segment_cost` over the segments, or ``+inf`` if one is blocked or a vertex
        on a pinch corner lets the path cross between the two lethal cells.
    """
    return _polyline(cost, xs, ys)


@njit(cache=True, nogil=True)
def polyline_blocked(cost, xs, ys):
    """True if :func:`polyline_cost` is ``+inf``."""
    return _polyline(cost, xs, ys) == _INF


@njit(cache=True, nogil=True)
def polyline_first_blocked(cost, xs, ys, s, s_from):
    """The first blocked stretch of a polyline at or after arc length ``s_from``.

    The same walk and the same rules as :func:`polyline_cost` (the vertex rule at pinch corners
    included), so the polyline has a blocked stretch (from ``s_from = s[0]``) exactly when
    :func:`polyline_cost` is ``+inf``. Every segment is first tested as :func:`segment_cost`
    does; only a blocked one is walked again to find where its blocked part lies.

    Parameters
    ----------
    cost : ndarray of float64, shape (ny, nx)
    xs, ys : ndarray of float64, shape (N,)
        Vertices in cell units.
    s : ndarray of float64, shape (N,)
        Arc length at each vertex (any unit, non-decreasing); positions inside a segment are
        interpolated linearly.
    s_from : float
        Blocked parts that end before ``s_from`` are ignored; one that straddles it begins
        there.

    Returns
    -------
    status : int
        0 if nothing is blocked at or after ``s_from``; 1 if a blocked stretch begins at ``s_in``
        and the polyline is free again after ``s_out``; 2 if it stays blocked to its end.
    s_in, s_out : float
        Where the stretch begins and ends (``s_out = s[N-1]`` for status 2; 0, 0 for status 0).
        A stretch may be a single point (``s_in == s_out``: through a pinch corner).
    """
    ny, nx = cost.shape
    n = xs.shape[0]
    if n == 0:
        return 0, 0.0, 0.0
    span = np.empty(6)
    is_open = False
    s_in = 0.0
    have_dir = False
    ax = 0.0
    ay = 0.0
    px = snap(xs[0])
    py = snap(ys[0])
    sp = s[0]
    for i in range(1, n):
        qx = snap(xs[i])
        qy = snap(ys[i])
        sq = s[i]
        bx = qx - px
        by = qy - py
        if bx == 0.0 and by == 0.0:
            continue
        if sq >= s_from:
            if (
                not is_open
                and have_dir
                and sp >= s_from
                and 0.0 <= px <= nx
                and 0.0 <= py <= ny
                and px == math.floor(px)
                and py == math.floor(py)
            ):
                m = pinch_corner(cost, int(px), int(py))
                if m != 0 and vertex_crosses_pinch(m, ax, ay, bx, by):
                    is_open = True
                    s_in = sp
            ds = sq - sp
            c, _ = _walk(cost, px, py, qx, qy, None, None, None)
            if is_open:
                if c != _INF:
                    return 1, s_in, sp
                _walk_span(cost, px, py, qx, qy, 0.0, span)
                if span[1] != 0.0:  # free where it leaves the vertex: the stretch ended there
                    return 1, s_in, sp
                if span[5] != 0.0:
                    return 1, s_in, sp + span[2] * ds
            elif c == _INF:
                t_lo = 0.0
                if s_from > sp and ds > 0.0:
                    t_lo = min((s_from - sp) / ds, 1.0)
                _walk_span(cost, px, py, qx, qy, t_lo, span)
                if span[1] >= 0.0:
                    s_in = max(sp + span[1] * ds, s_from)
                    if span[5] != 0.0:
                        return 1, s_in, max(sp + span[2] * ds, s_in)
                    is_open = True
        have_dir = True
        ax = bx
        ay = by
        px = qx
        py = qy
        sp = sq
    if not have_dir:
        # Every point is the same: a single point, blocked when it lies in the obstacle set.
        c, _ = _walk(cost, px, py, px, py, None, None, None)
        if c == _INF and s[n - 1] >= s_from:
            return 2, s[n - 1], s[n - 1]
        return 0, 0.0, 0.0
    if is_open:
        return 2, s_in, s[n - 1]
    return 0, 0.0, 0.0
