"""Conservative oriented-footprint tables of a rectangular vehicle, and the pose collision check.

Everything is in *cell units* (cell ``(ix, iy)`` spans ``[ix, ix+1) x [iy, iy+1)``); ``lethal`` is
the ``(ny, nx)`` boolean mask of lethal cells. The body is the rectangle
``[rear, front] x [-half_width, half_width]`` in the frame of the pose (rear-axle centre, x along
the heading), with ``rear < 0 < front``.

Table (precomputed once per vehicle, resolution and number of heading bins)
---------------------------------------------------------------------------
A pose ``(gx, gy, yaw)`` falls in cell ``(ix, iy) = floor(gx, gy)``, in the sub-cell square
``(sx, sy) = floor(frac(gx, gy) * n_sub)`` of side ``h = 1 / n_sub``, and in heading bin
``k = round(yaw / D) mod n_headings`` (``D = 2 pi / n_headings``; bin ``k`` covers
``[k D - D/2, k D + D/2)``). The table row ``(k, sy, sx)`` lists the offsets ``(dx, dy)`` of every
cell that the closed body can touch for *any* pose in that sub-cell square and heading bin, so the
check is conservative (never misses a lethal cell the body overlaps) whatever the continuous pose:

* Position: the body at ``p`` meets cell ``C`` for some ``p`` in the sub-square ``P`` iff the body at
  the origin meets the box ``C - P`` (a square of side ``1 + h``), an exact Minkowski argument.
* Heading: the bin is covered by ``n_sub_headings`` sample headings ``theta_j`` spaced
  ``e = D / n_sub_headings``; a body point at distance ``r <= r_c`` (the circumscribed radius about
  the rear axle) moves at most ``r_c e / 2`` when the heading changes by ``e / 2``, so the body at
  any heading of the bin lies within ``rho = r_c e / 2`` of the body at the nearest ``theta_j``. A
  cell is kept if ``dist(body(theta_j), C - P) <= rho + eps`` for some ``j``.

``dist`` between the rotated rectangle and the axis-aligned box is exact: 0 when the separating
axis test finds no separating axis, else the least vertex-to-polygon distance either way (the
closest points of two disjoint convex polygons include a vertex of one of them). The looseness is
bounded by ``h`` in position and ``rho`` in heading, both chosen small by the adapter.

Cells off the map count as lethal: the body must stay on the map.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "build_footprint_mask",
    "first_colliding_pose",
    "footprint_collides",
    "heading_bin",
]

_TWO_PI = 2.0 * math.pi


@njit(cache=True, nogil=True)
def heading_bin(yaw, n_headings):
    """Heading bin ``round(yaw / (2 pi / n)) mod n`` of any yaw (bin 0 is centred on east)."""
    k = math.floor(yaw * (n_headings / _TWO_PI) + 0.5) % n_headings
    if k < 0:
        k += n_headings
    return k


@njit(cache=True, nogil=True)
def _rect_box_dist(c, s, rear, front, hw, bx0, bx1, by0, by1):
    """Distance between the rectangle (heading ``(c, s)``, at the origin) and the box.

    Scalars only (no arrays allocated): the table build calls it millions of times.
    """
    # rectangle corners in the world frame: rear-right, front-right, front-left, rear-left
    x0 = rear * c + hw * s
    y0 = rear * s - hw * c
    x1 = front * c + hw * s
    y1 = front * s - hw * c
    x2 = front * c - hw * s
    y2 = front * s + hw * c
    x3 = rear * c - hw * s
    y3 = rear * s + hw * c
    # separating axis test: x, y (the box's axes), then the rectangle's own axes
    separated = (
        max(x0, x1, x2, x3) < bx0
        or min(x0, x1, x2, x3) > bx1
        or max(y0, y1, y2, y3) < by0
        or min(y0, y1, y2, y3) > by1
    )
    if not separated:
        u0 = bx0 * c + by0 * s
        u1 = bx1 * c + by0 * s
        u2 = bx1 * c + by1 * s
        u3 = bx0 * c + by1 * s
        v0 = -bx0 * s + by0 * c
        v1 = -bx1 * s + by0 * c
        v2 = -bx1 * s + by1 * c
        v3 = -bx0 * s + by1 * c
        separated = (
            max(u0, u1, u2, u3) < rear
            or min(u0, u1, u2, u3) > front
            or max(v0, v1, v2, v3) < -hw
            or min(v0, v1, v2, v3) > hw
        )
        if not separated:
            return 0.0
    best = np.inf
    for i in range(4):  # rectangle corners to the box
        if i == 0:
            px, py = x0, y0
        elif i == 1:
            px, py = x1, y1
        elif i == 2:
            px, py = x2, y2
        else:
            px, py = x3, y3
        ddx = max(bx0 - px, 0.0, px - bx1)
        ddy = max(by0 - py, 0.0, py - by1)
        best = min(best, math.hypot(ddx, ddy))
    for i in range(4):  # box corners to the rectangle, in its frame
        px = bx0 if i == 0 or i == 3 else bx1
        py = by0 if i < 2 else by1
        u = px * c + py * s
        v = -px * s + py * c
        du = max(rear - u, 0.0, u - front)
        dv = max(-hw - v, 0.0, v - hw)
        best = min(best, math.hypot(du, dv))
    return best


@njit(cache=True, nogil=True)
def _slab_extent(cxs, cys, y0, y1):
    """``(lo, hi)`` in x of the convex polygon ``(cxs, cys)`` (4 vertices, in order) within the
    slab ``y0 <= y <= y1``; ``lo > hi`` when they do not meet.

    The polygon's part in the slab is convex and its vertices lie on the polygon's edges
    clipped to the slab, so their clipped end points give the extent exactly.
    """
    lo = np.inf
    hi = -np.inf
    for i in range(4):
        ax = cxs[i]
        ay = cys[i]
        bx = cxs[(i + 1) % 4]
        by = cys[(i + 1) % 4]
        t0 = 0.0
        t1 = 1.0
        dy = by - ay
        if dy == 0.0:
            if ay < y0 or ay > y1:
                continue
        else:
            ta = (y0 - ay) / dy
            tb = (y1 - ay) / dy
            if ta > tb:
                ta, tb = tb, ta
            t0 = max(t0, ta)
            t1 = min(t1, tb)
            if t0 > t1:
                continue
        xa = ax + t0 * (bx - ax)
        xb = ax + t1 * (bx - ax)
        lo = min(lo, xa, xb)
        hi = max(hi, xa, xb)
    return lo, hi


@njit(cache=True, nogil=True)
def build_footprint_mask(rear, front, hw, n_headings, n_sub, n_sub_headings, margin, eps):
    """Boolean table ``mask[k, sy, sx, dy + M, dx + M]`` of the cells a pose can touch.

    Parameters
    ----------
    rear, front, hw : float
        Body extent behind / ahead of the rear axle and half width, cells (``rear < 0 < front``).
    n_headings, n_sub, n_sub_headings : int
        Heading bins, sub-cell squares per axis, sample headings per bin.
    margin : float
        ``rho``, the heading-sampling margin in cells (``r_c * D / (2 n_sub_headings)``).
    eps : float
        Extra margin (cells) for rounding.

    Returns
    -------
    mask : bool array, shape (n_headings, n_sub, n_sub, 2M+1, 2M+1)
    M : int
        Offset of the (0, 0) cell in the last two axes.

    Distance tests grow with the body's perimeter, not its area: in each row the boxes ``C - P``
    that meet the body itself follow from its extent in the row's slab (:func:`_slab_extent`)
    with no test, and only the few cells beyond them that the body's extent in the slab grown
    by the reach can touch are tested with :func:`_rect_box_dist`. The table is the one the
    test of every cell of the bounding box gives (the test suite compares them).
    """
    rc = math.sqrt(max(front, -rear) ** 2 + hw * hw)
    M = math.ceil(rc + margin + eps) + 2
    W = 2 * M + 1
    mask = np.zeros((n_headings, n_sub, n_sub, W, W), dtype=np.bool_)
    D = _TWO_PI / n_headings
    e = D / n_sub_headings
    h = 1.0 / n_sub
    reach = margin + eps
    cxs = np.empty(4)
    cys = np.empty(4)
    us = (rear, front, front, rear)
    vs = (-hw, -hw, hw, hw)
    for k in range(n_headings):
        for j in range(n_sub_headings):
            th = k * D - 0.5 * D + (j + 0.5) * e
            c = math.cos(th)
            s = math.sin(th)
            for i in range(4):
                cxs[i] = us[i] * c - vs[i] * s
                cys[i] = us[i] * s + vs[i] * c
            xmin = cxs.min()
            xmax = cxs.max()
            ymin = cys.min()
            ymax = cys.max()
            for sy in range(n_sub):
                b = sy * h
                for sx in range(n_sub):
                    a = sx * h
                    row = mask[k, sy, sx]
                    cx0 = max(math.floor(xmin - reach - 1.0 + a), -M)
                    cx1 = min(math.ceil(xmax + reach + a + h), M)
                    cy0 = max(math.floor(ymin - reach - 1.0 + b), -M)
                    cy1 = min(math.ceil(ymax + reach + b + h), M)
                    for cy in range(cy0, cy1 + 1):
                        by0 = cy - b - h
                        by1 = cy + 1.0 - b
                        # a superset of the run: the body within reach of the slab, grown
                        glo, ghi = _slab_extent(cxs, cys, by0 - reach, by1 + reach)
                        if glo > ghi:
                            continue
                        g0 = max(math.ceil(glo - reach + a - 1.0), cx0)
                        g1 = min(math.floor(ghi + reach + a + h), cx1)
                        # the boxes [cx - a - h, cx + 1 - a] meeting the body itself: distance 0
                        lo, hi = _slab_extent(cxs, cys, by0, by1)
                        r0 = math.ceil(lo + a - 1.0) if lo <= hi else g1 + 1
                        r1 = math.floor(hi + a + h) if lo <= hi else g1
                        for cx in range(g0, g1 + 1):
                            if r0 <= cx <= r1:
                                row[cy + M, cx + M] = True
                            elif not row[cy + M, cx + M]:
                                d = _rect_box_dist(
                                    c, s, rear, front, hw, cx - a - h, cx + 1.0 - a, by0, by1
                                )
                                if d <= reach:
                                    row[cy + M, cx + M] = True
    return mask, M


@njit(cache=True, nogil=True)
def footprint_collides(lethal, gx, gy, yaw, n_headings, n_sub, start, dx, dy):
    """Whether the body at pose ``(gx, gy, yaw)`` (cell units) may touch a lethal or off-map cell.

    ``start`` (``n_headings * n_sub * n_sub + 1``), ``dx`` and ``dy`` are the CSR table of
    :class:`terrapath.motion.primitives.OrientedFootprints`: row ``(k * n_sub + sy) * n_sub + sx``.
    Conservative: a ``False`` answer guarantees that the closed body meets no lethal cell.
    """
    ny, nx = lethal.shape
    fx = math.floor(gx)
    fy = math.floor(gy)
    ix = int(fx)
    iy = int(fy)
    sx = min(max(int((gx - fx) * n_sub), 0), n_sub - 1)
    sy = min(max(int((gy - fy) * n_sub), 0), n_sub - 1)
    row = (heading_bin(yaw, n_headings) * n_sub + sy) * n_sub + sx
    for i in range(start[row], start[row + 1]):
        cx = ix + dx[i]
        cy = iy + dy[i]
        if cx < 0 or cy < 0 or cx >= nx or cy >= ny:
            return True
        if lethal[cy, cx]:
            return True
    return False


@njit(cache=True, nogil=True)
def first_colliding_pose(lethal, poses, n_headings, n_sub, start, dx, dy):
    """Index of the first pose of ``poses`` (N, 3; cell units) whose body may collide, else -1."""
    for i in range(poses.shape[0]):
        if footprint_collides(
            lethal, poses[i, 0], poses[i, 1], poses[i, 2], n_headings, n_sub, start, dx, dy
        ):
            return i
    return -1
