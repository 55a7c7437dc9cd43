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
    """Distance between the rectangle (heading ``(c, s)``, at the origin) and the box."""
    # rectangle corners in the world frame
    cxs = np.empty(4)
    cys = np.empty(4)
    us = (rear, front, front, rear)
    vs = (-hw, -hw, hw, hw)
    for i in range(4):
        cxs[i] = us[i] * c - vs[i] * s
        cys[i] = us[i] * s + vs[i] * c
    # separating axis test: x, y (the box's axes), then the rectangle's own axes
    separated = cxs.max() < bx0 or cxs.min() > bx1 or cys.max() < by0 or cys.min() > by1
    if not separated:
        bxs = (bx0, bx1, bx1, bx0)
        bys = (by0, by0, by1, by1)
        umin = np.inf
        umax = -np.inf
        vmin = np.inf
        vmax = -np.inf
        for i in range(4):
            u = bxs[i] * c + bys[i] * s
            v = -bxs[i] * s + bys[i] * c
            umin = min(umin, u)
            umax = max(umax, u)
            vmin = min(vmin, v)
            vmax = max(vmax, v)
        separated = umax < rear or umin > front or vmax < -hw or vmin > hw
        if not separated:
            return 0.0
    best = np.inf
    for i in range(4):  # rectangle corners to the box
        ddx = max(bx0 - cxs[i], 0.0, cxs[i] - bx1)
        ddy = max(by0 - cys[i], 0.0, cys[i] - by1)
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
    """
    rc = math.sqrt(max(front, -rear) ** 2 + hw * hw)
    M = math.ceil(rc + margin + eps) + 2
    W = 2 * M + 1
    mask = np.zeros((n_headings, n_sub, n_sub, W, W), dtype=np.bool_)
    D = _TWO_PI / n_headings
    e = D / n_sub_headings
    h = 1.0 / n_sub
    reach = margin + eps
    for k in range(n_headings):
        for j in range(n_sub_headings):
            th = k * D - 0.5 * D + (j + 0.5) * e
            c = math.cos(th)
            s = math.sin(th)
            # axis-aligned bounds of the rectangle at this heading
            xmin = np.inf
            xmax = -np.inf
            ymin = np.inf
            ymax = -np.inf
            for u in (rear, front):
                for v in (-hw, hw):
                    x = u * c - v * s
                    y = u * s + v * c
                    xmin = min(xmin, x)
                    xmax = max(xmax, x)
                    ymin = min(ymin, y)
                    ymax = max(ymax, y)
            for sy in range(n_sub):
                b = sy * h
                for sx in range(n_sub):
                    a = sx * h
                    # cells whose box C - P = [cx - a - h, cx + 1 - a] can come within reach
                    cx0 = math.floor(xmin - reach - 1.0 + a)
                    cx1 = math.ceil(xmax + reach + a + h)
                    cy0 = math.floor(ymin - reach - 1.0 + b)
                    cy1 = math.ceil(ymax + reach + b + h)
                    for cy in range(max(cy0, -M), min(cy1, M) + 1):
                        for cx in range(max(cx0, -M), min(cx1, M) + 1):
                            if mask[k, sy, sx, cy + M, cx + M]:
                                continue
                            d = _rect_box_dist(
                                c,
                                s,
                                rear,
                                front,
                                hw,
                                cx - a - h,
                                cx + 1.0 - a,
                                cy - b - h,
                                cy + 1.0 - b,
                            )
                            if d <= reach:
                                mask[k, sy, sx, cy + M, cx + M] = True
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
