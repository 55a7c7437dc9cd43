"""Dubins and Reeds-Shepp shortest paths, their sampling, and the exact bicycle arc step.

Kernels for the Hybrid A* hot loop (heuristic and analytic expansion): scalars and small arrays
in, tuples or arrays out; they work in any length unit as long as positions and the turning
radius share it (the planner uses cells).

Segments
--------
A path is a sequence of segments, each a type (``+1`` left arc, ``0`` straight, ``-1`` right arc,
see ``SEG_L``, ``SEG_S``, ``SEG_R``) and a *normalised* signed length: arc length divided by the
turning radius ``R`` (for an arc, the heading change in radians). A negative length is driven in
reverse. From pose ``(x, y, th)`` a segment of normalised length ``s`` of type ``k`` ends at

* arc (``k = +-1``): ``x + R (sin(th + k s) - sin th) / k``, ``y - R (cos(th + k s) - cos th) / k``,
  ``th + k s`` (the same formula in both driving directions);
* straight: ``x + R s cos th``, ``y + R s sin th``, ``th``.

Dubins (forward only)
---------------------
L. E. Dubins, "On curves of minimal length with a constraint on average curvature", Amer. J. Math.
79 (1957): a shortest path is one of the six words LSL, RSR, LSR, RSL, RLR, LRL. Each word has a
closed form in the normalised frame (Shkel and Lumelsky, "Classification of the Dubins set",
Robotics and Autonomous Systems 34 (2001)): with ``d = D / R`` the normalised start-goal distance,
``theta`` the bearing from start to goal, ``alpha = th0 - theta`` and ``beta = th1 - theta``, every
word gives ``(t, p, q)`` or "infeasible". :func:`dubins_shortest` evaluates all six and keeps the
shortest (plain evaluation; the classification only prunes).

Reeds-Shepp (forward and reverse)
---------------------------------
J. A. Reeds and L. A. Shepp, "Optimal paths for a car that goes both forwards and backwards",
Pacific J. Math. 145 (1990): a shortest path is one of 48 words in the families CSC, CCC, CCCC,
CCSC and CCSCC (with cusps between C segments where the sign flips, and the fixed quarter turns
of CCSC/CCSCC). The paper gives 12 base formulas (8.1-8.11, two corrected as in OMPL's
``ReedsSheppStateSpace``) for words starting with a forward left arc; the other words follow from
the *time flip* (``(x, y, phi) -> (-x, y, -phi)``, all lengths negated), the *reflection*
(``(x, y, phi) -> (x, -y, -phi)``, left and right swapped) and, for CCC and CCSC, the *backwards*
transform (the path read from the goal back to the start: the goal expressed in the start frame
becomes ``(x cos phi + y sin phi, x sin phi - y cos phi, phi)`` and the segment order reverses).
The 18 segment patterns of ``RS_TYPES`` with signed lengths cover all 48 words.
:func:`rs_shortest` works in the start's frame with ``R = 1`` and keeps the shortest candidate.

Bicycle step
------------
:func:`bicycle_step` integrates the kinematic bicycle (rear-axle reference) exactly for constant
steering: curvature ``kappa = tan(steer) / wheelbase``, heading change ``kappa s``, and the chord
``s sinc(kappa s / 2)`` along the mean heading, which stays accurate as ``kappa -> 0``.

All kernels also run with ``NUMBA_DISABLE_JIT=1``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "DUBINS_TYPES",
    "DUBINS_WORDS",
    "RS_NSEG",
    "RS_TYPES",
    "SEG_L",
    "SEG_R",
    "SEG_S",
    "bicycle_step",
    "dubins_distance",
    "dubins_sample",
    "dubins_shortest",
    "dubins_word_sample",
    "dubins_words",
    "rs_distance",
    "rs_sample",
    "rs_shortest",
    "rs_shortest_local",
    "sample_segments",
    "segment_end",
    "wrap_angle",
]

SEG_L = 1
SEG_S = 0
SEG_R = -1

TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi
#: A Dubins angle within this of 2 pi (or below 0) is read as 0: rounding must not add a full turn.
_ANGLE_SNAP = 1e-10
#: Sign tolerance of the Reeds-Shepp base formulas (as in OMPL: 10 machine epsilons).
_RS_ZERO = 10.0 * np.finfo(np.float64).eps
_INF = np.inf

#: Dubins words: index -> segment types (LSL, RSR, LSR, RSL, RLR, LRL)
DUBINS_WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
DUBINS_TYPES = np.array(
    [[1, 0, 1], [-1, 0, -1], [1, 0, -1], [-1, 0, 1], [-1, 1, -1], [1, -1, 1]], dtype=np.int64
)

#: Reeds-Shepp segment patterns (unused trailing entries are 0 with length 0).
RS_TYPES = np.array(
    [
        [1, -1, 1, 0, 0],  # 0  LRL
        [-1, 1, -1, 0, 0],  # 1  RLR
        [1, -1, 1, -1, 0],  # 2  LRLR
        [-1, 1, -1, 1, 0],  # 3  RLRL
        [1, -1, 0, 1, 0],  # 4  LRSL
        [-1, 1, 0, -1, 0],  # 5  RLSR
        [1, 0, -1, 1, 0],  # 6  LSRL
        [-1, 0, 1, -1, 0],  # 7  RSLR
        [1, -1, 0, -1, 0],  # 8  LRSR
        [-1, 1, 0, 1, 0],  # 9  RLSL
        [-1, 0, -1, 1, 0],  # 10 RSRL
        [1, 0, 1, -1, 0],  # 11 LSLR
        [1, 0, -1, 0, 0],  # 12 LSR
        [-1, 0, 1, 0, 0],  # 13 RSL
        [1, 0, 1, 0, 0],  # 14 LSL
        [-1, 0, -1, 0, 0],  # 15 RSR
        [1, -1, 0, 1, -1],  # 16 LRSLR
        [-1, 1, 0, -1, 1],  # 17 RLSRL
    ],
    dtype=np.int64,
)
#: Number of segments of each pattern of ``RS_TYPES``.
RS_NSEG = np.array([3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 3, 3, 3, 3, 5, 5], dtype=np.int64)


# ----------------------------------------------------------------------------- angles and poses
@njit(cache=True, nogil=True)
def wrap_angle(a):
    """``a`` normalised to ``[-pi, pi)``."""
    r = a - TWO_PI * math.floor((a + math.pi) / TWO_PI)
    # Rounding can leave r at +pi (or a hair below -pi); fold it into the half-open range.
    if r >= math.pi:
        r -= TWO_PI
    elif r < -math.pi:
        r += TWO_PI
    return r


@njit(cache=True, nogil=True)
def _mod2pi(a):
    """``a`` in ``[0, 2 pi)``, with values within ``_ANGLE_SNAP`` of a full turn read as 0."""
    v = a - TWO_PI * math.floor(a / TWO_PI)
    if v > TWO_PI - _ANGLE_SNAP or v < 0.0:
        return 0.0
    return v


@njit(cache=True, nogil=True)
def _pi2pi(a):
    """``a`` in ``(-pi, pi]`` (the Reeds-Shepp formulas' angle range)."""
    v = a - TWO_PI * math.floor(a / TWO_PI)
    if v > math.pi:
        v -= TWO_PI
    return v


@njit(cache=True, nogil=True)
def segment_end(x, y, th, kind, s, radius):
    """Pose after a segment of type ``kind`` and normalised signed length ``s`` (module docstring)."""
    if kind == 0:
        d = s * radius
        return x + d * math.cos(th), y + d * math.sin(th), th
    k = float(kind)
    t1 = th + k * s
    return (
        x + radius * k * (math.sin(t1) - math.sin(th)),
        y - radius * k * (math.cos(t1) - math.cos(th)),
        t1,
    )


@njit(cache=True, nogil=True)
def sample_segments(x0, y0, th0, types, lengths, radius, step):
    """Poses along a segment sequence, at most ``step`` apart along the path.

    Parameters
    ----------
    x0, y0, th0 : float
        Start pose (length unit of ``radius``; radians).
    types : int64 array, shape (K,)
        Segment types (+1 left, 0 straight, -1 right).
    lengths : float64 array, shape (K,)
        Normalised signed lengths (arc length / radius); zero-length segments are skipped.
    radius, step : float
        Turning radius and the largest spacing between samples (same unit, > 0).

    Returns
    -------
    poses : float64 array, shape (N, 3)
        ``(x, y, yaw)`` with yaw in ``[-pi, pi)``. Every segment is cut into ``ceil(len / step)``
        equal pieces, so segment junctions (and cusps) are samples; the first sample is the start.
    dirs : int8 array, shape (N,)
        Gear of the motion *arriving* at each sample (+1 forward, -1 reverse); ``dirs[0]`` is the
        gear of the first motion. A cusp is a sample ``i`` with ``dirs[i + 1] != dirs[i]``.
    """
    count = 1
    for i in range(types.shape[0]):
        seg = abs(lengths[i]) * radius
        if seg > 0.0:
            count += max(1, math.ceil(seg / step))
    poses = np.empty((count, 3))
    dirs = np.empty(count, dtype=np.int8)
    poses[0, 0] = x0
    poses[0, 1] = y0
    poses[0, 2] = wrap_angle(th0)
    dirs[0] = 1
    first = True
    x, y, th = x0, y0, th0
    k = 1
    for i in range(types.shape[0]):
        s = lengths[i]
        seg = abs(s) * radius
        if seg <= 0.0:
            continue
        gear = 1 if s > 0.0 else -1
        if first:
            dirs[0] = gear
            first = False
        m = max(1, math.ceil(seg / step))
        ex, ey, eth = x, y, th
        for j in range(1, m + 1):
            # each sample from the segment's start pose: no error builds up inside a segment
            ex, ey, eth = segment_end(x, y, th, types[i], s * (j / m), radius)
            poses[k, 0] = ex
            poses[k, 1] = ey
            poses[k, 2] = wrap_angle(eth)
            dirs[k] = gear
            k += 1
        x, y, th = ex, ey, eth
    return poses, dirs


# ----------------------------------------------------------------------------- Dubins
@njit(cache=True, nogil=True)
def _dubins_word(w, d, a, b, sa, sb, ca, cb, cab):
    """Normalised ``(ok, t, p, q)`` of Dubins word ``w`` (index into ``DUBINS_WORDS``).

    ``sa, sb, ca, cb, cab`` are ``sin a, sin b, cos a, cos b, cos(a - b)``. A squared straight
    length that rounding pushed just below 0 (a tangent word with no straight part) is read as 0.
    The middle arc of RLR/LRL is ``2 pi - acos(c)`` in ``[pi, 2 pi]`` and is not wrapped.
    """
    tol = 4e-15 * (4.0 + d * d)
    if w == 0:  # LSL
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)
        if p2 < -tol:
            return False, 0.0, 0.0, 0.0
        p2 = max(p2, 0.0)
        phi = math.atan2(cb - ca, d + sa - sb)
        return True, _mod2pi(phi - a), math.sqrt(p2), _mod2pi(b - phi)
    if w == 1:  # RSR
        p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)
        if p2 < -tol:
            return False, 0.0, 0.0, 0.0
        p2 = max(p2, 0.0)
        phi = math.atan2(ca - cb, d - sa + sb)
        return True, _mod2pi(a - phi), math.sqrt(p2), _mod2pi(phi - b)
    if w == 2:  # LSR
        p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)
        if p2 < -tol:
            return False, 0.0, 0.0, 0.0
        p2 = max(p2, 0.0)
        p = math.sqrt(p2)
        phi = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        return True, _mod2pi(phi - a), p, _mod2pi(phi - b)
    if w == 3:  # RSL
        p2 = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb)
        if p2 < -tol:
            return False, 0.0, 0.0, 0.0
        p2 = max(p2, 0.0)
        p = math.sqrt(p2)
        phi = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        return True, _mod2pi(a - phi), p, _mod2pi(b - phi)
    if w == 4:  # RLR
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
        if abs(c) > 1.0 + tol:
            return False, 0.0, 0.0, 0.0
        p = TWO_PI - math.acos(min(max(c, -1.0), 1.0))
        phi = math.atan2(ca - cb, d - sa + sb)
        t = _mod2pi(a - phi + 0.5 * p)
        return True, t, p, _mod2pi(a - b - t + p)
    # LRL
    c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
    if abs(c) > 1.0 + tol:
        return False, 0.0, 0.0, 0.0
    p = TWO_PI - math.acos(min(max(c, -1.0), 1.0))
    phi = math.atan2(ca - cb, d + sa - sb)
    t = _mod2pi(-a - phi + 0.5 * p)
    return True, t, p, _mod2pi(b - a - t + p)


@njit(cache=True, nogil=True)
def dubins_shortest(x0, y0, th0, x1, y1, th1, radius):
    """Shortest Dubins path between two poses.

    Returns
    -------
    word : int
        Index into ``DUBINS_WORDS`` / ``DUBINS_TYPES``.
    t, p, q : float
        Normalised segment lengths (>= 0): arc angles in radians, the straight part (or the middle
        arc of RLR/LRL) divided by ``radius``. The length is ``radius * (t + p + q)``.
    """
    dx = (x1 - x0) / radius
    dy = (y1 - y0) / radius
    d = math.sqrt(dx * dx + dy * dy)
    theta = math.atan2(dy, dx) if d > 0.0 else 0.0
    a = _mod2pi(th0 - theta)
    b = _mod2pi(th1 - theta)
    if d < 1e-12 and abs(wrap_angle(th1 - th0)) < 1e-12:
        return 0, 0.0, 0.0, 0.0
    best = _INF
    bw = -1
    bt = 0.0
    bp = 0.0
    bq = 0.0
    sa = math.sin(a)
    sb = math.sin(b)
    ca = math.cos(a)
    cb = math.cos(b)
    cab = ca * cb + sa * sb
    for w in range(6):
        ok, t, p, q = _dubins_word(w, d, a, b, sa, sb, ca, cb, cab)
        if ok:
            total = t + p + q
            if total < best:
                best = total
                bw = w
                bt = t
                bp = p
                bq = q
    return bw, bt, bp, bq


@njit(cache=True, nogil=True)
def dubins_distance(x0, y0, th0, x1, y1, th1, radius):
    """Length of the shortest Dubins path (unit of the inputs)."""
    _, t, p, q = dubins_shortest(x0, y0, th0, x1, y1, th1, radius)
    return radius * (t + p + q)


@njit(cache=True, nogil=True)
def dubins_sample(x0, y0, th0, x1, y1, th1, radius, step):
    """Shortest Dubins path sampled at most ``step`` apart: ``(poses (N, 3), length)``."""
    w, t, p, q = dubins_shortest(x0, y0, th0, x1, y1, th1, radius)
    lengths = np.array([t, p, q])
    poses, _ = sample_segments(x0, y0, th0, DUBINS_TYPES[w], lengths, radius, step)
    return poses, radius * (t + p + q)


@njit(cache=True, nogil=True)
def dubins_words(x0, y0, th0, x1, y1, th1, radius):
    """Every Dubins word between two poses: ``(total (6,), tpq (6, 3))``, normalised.

    ``total[w]`` is ``t + p + q`` of word ``w`` (index into ``DUBINS_WORDS``), ``inf`` where the
    word is infeasible; the path length of a word is ``radius * total[w]``. The shortest of them
    is :func:`dubins_shortest`'s (Hybrid A*'s analytic expansion tries the others when the
    shortest collides).
    """
    total = np.full(6, _INF)
    tpq = np.zeros((6, 3))
    dx = (x1 - x0) / radius
    dy = (y1 - y0) / radius
    d = math.sqrt(dx * dx + dy * dy)
    theta = math.atan2(dy, dx) if d > 0.0 else 0.0
    a = _mod2pi(th0 - theta)
    b = _mod2pi(th1 - theta)
    if d < 1e-12 and abs(wrap_angle(th1 - th0)) < 1e-12:
        total[0] = 0.0
        return total, tpq
    sa = math.sin(a)
    sb = math.sin(b)
    ca = math.cos(a)
    cb = math.cos(b)
    cab = ca * cb + sa * sb
    for w in range(6):
        ok, t, p, q = _dubins_word(w, d, a, b, sa, sb, ca, cb, cab)
        if ok:
            total[w] = t + p + q
            tpq[w, 0] = t
            tpq[w, 1] = p
            tpq[w, 2] = q
    return total, tpq


@njit(cache=True, nogil=True)
def dubins_word_sample(x0, y0, th0, tpq, word, radius, step):
    """Dubins word ``word`` of normalised lengths ``tpq`` (3,) sampled at most ``step`` apart:
    ``(poses (N, 3), length)`` (:func:`dubins_words` gives the lengths)."""
    poses, _ = sample_segments(x0, y0, th0, DUBINS_TYPES[word], tpq, radius, step)
    return poses, radius * (tpq[0] + tpq[1] + tpq[2])


# ----------------------------------------------------------------------------- Reeds-Shepp
@njit(cache=True, nogil=True)
def _polar(x, y):
    return math.sqrt(x * x + y * y), math.atan2(y, x)


@njit(cache=True, nogil=True)
def _tau_omega(u, v, xi, eta, phi):
    delta = _pi2pi(u - v)
    a = math.sin(u) - math.sin(delta)
    b = math.cos(u) - math.cos(delta) - 1.0
    t1 = math.atan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (math.cos(delta) - math.cos(v) - math.cos(u)) + 3.0
    tau = _pi2pi(t1 + math.pi) if t2 < 0.0 else _pi2pi(t1)
    omega = _pi2pi(tau - u + v - phi)
    return tau, omega


@njit(cache=True, nogil=True)
def _lp_sp_lp(x, y, phi, sphi, cphi):  # formula 8.1
    u, t = _polar(x - sphi, y - 1.0 + cphi)
    if t >= -_RS_ZERO:
        v = _pi2pi(phi - t)
        if v >= -_RS_ZERO:
            return True, t, u, v
    return False, 0.0, 0.0, 0.0


@njit(cache=True, nogil=True)
def _lp_sp_rp(x, y, phi, sphi, cphi):  # formula 8.2
    u1, t1 = _polar(x + sphi, y - 1.0 - cphi)
    u1 = u1 * u1
    if u1 >= 4.0:
        u = math.sqrt(u1 - 4.0)
        theta = math.atan2(2.0, u)
        t = _pi2pi(t1 + theta)
        v = _pi2pi(t - phi)
        if t >= -_RS_ZERO and v >= -_RS_ZERO:
            return True, t, u, v
    return False, 0.0, 0.0, 0.0


@njit(cache=True, nogil=True)
def _lp_rm_l(x, y, phi, sphi, cphi):  # formulas 8.3/8.4 (corrected)
    xi = x - sphi
    eta = y - 1.0 + cphi
    u1, theta = _polar(xi, eta)
    if u1 <= 4.0:
        u = -2.0 * math.asin(0.25 * u1)
        t = _pi2pi(theta + 0.5 * u + math.pi)
        v = _pi2pi(phi - t + u)
        if t >= -_RS_ZERO and u <= _RS_ZERO:
            return True, t, u, v
    return False, 0.0, 0.0, 0.0


@njit(cache=True, nogil=True)
def _lp_rup_lum_rm(x, y, phi, sphi, cphi):  # formula 8.7
    xi = x + sphi
    eta = y - 1.0 - cphi
    rho = 0.25 * (2.0 + math.sqrt(xi * xi + eta * eta))
    if rho <= 1.0:
        u = math.acos(rho)
        t, v = _tau_omega(u, -u, xi, eta, phi)
        if t >= -_RS_ZERO and v <= _RS_ZERO:
            return True, t, u, v
    return False, 0.0, 0.0, 0.0


@njit(cache=True, nogil=True)
def _lp_rum_lum_rp(x, y, phi, sphi, cphi):  # formula 8.8
    xi = x + sphi
    eta = y - 1.0 - cphi
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    if 0.0 <= rho <= 1.0:
        u = -math.acos(rho)
        if u >= -HALF_PI:
            t, v = _tau_omega(u, u, xi, eta, phi)
            if t >= -_RS_ZERO and v >= -_RS_ZERO:
                return True, t, u, v
    return False, 0.0, 0.0, 0.0


@njit(cache=True, nogil=True)
def _lp_rm_sm_lm(x, y, phi, sphi, cphi):  # formula 8.9
    xi = x - sphi
    eta = y - 1.0 + cphi
    rho, theta = _polar(xi, eta)
    if rho >= 2.0:
        r = math.sqrt(rho * rho - 4.0)
        u = 2.0 - r
        t = _pi2pi(theta + math.atan2(r, -2.0))
        v = _pi2pi(phi - HALF_PI - t)
        if t >= -_RS_ZERO and u <= _RS_ZERO and v <= _RS_ZERO:
            return True, t, u, v
    return False, 0.0, 0.0, 0.0


@njit(cache=True, nogil=True)
def _lp_rm_sm_rm(x, y, phi, sphi, cphi):  # formula 8.10
    xi = x + sphi
    eta = y - 1.0 - cphi
    rho, theta = _polar(-eta, xi)
    if rho >= 2.0:
        t = theta
        u = 2.0 - rho
        v = _pi2pi(t + HALF_PI - phi)
        if t >= -_RS_ZERO and u <= _RS_ZERO and v <= _RS_ZERO:
            return True, t, u, v
    return False, 0.0, 0.0, 0.0


@njit(cache=True, nogil=True)
def _lp_rm_s_lm_rp(x, y, phi, sphi, cphi):  # formula 8.11 (corrected)
    xi = x + sphi
    eta = y - 1.0 - cphi
    rho, _ = _polar(xi, eta)
    if rho >= 2.0:
        u = 4.0 - math.sqrt(rho * rho - 4.0)
        if u <= _RS_ZERO:
            t = _pi2pi(math.atan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
            v = _pi2pi(t - phi)
            if t >= -_RS_ZERO and v >= -_RS_ZERO:
                return True, t, u, v
    return False, 0.0, 0.0, 0.0


@njit(cache=True, nogil=True)
def _base(f, x, y, phi, sphi, cphi):
    """Base formula ``f`` (0-7 in the order of the paper) at ``(x, y, phi)``; ``sphi = sin phi``."""
    if f == 0:
        return _lp_sp_lp(x, y, phi, sphi, cphi)
    if f == 1:
        return _lp_sp_rp(x, y, phi, sphi, cphi)
    if f == 2:
        return _lp_rm_l(x, y, phi, sphi, cphi)
    if f == 3:
        return _lp_rup_lum_rm(x, y, phi, sphi, cphi)
    if f == 4:
        return _lp_rum_lum_rp(x, y, phi, sphi, cphi)
    if f == 5:
        return _lp_rm_sm_lm(x, y, phi, sphi, cphi)
    if f == 6:
        return _lp_rm_sm_rm(x, y, phi, sphi, cphi)
    return _lp_rm_s_lm_rp(x, y, phi, sphi, cphi)


@njit(cache=True, nogil=True)
def _segments(f, backward, t, u, v):
    """Signed lengths (5) of base formula ``f``'s word from its parameters ``(t, u, v)``."""
    if f <= 2:  # CSC and CCC: t, u, v (backwards: v, u, t)
        if backward:
            return v, u, t, 0.0, 0.0
        return t, u, v, 0.0, 0.0
    if f == 3:  # C C|C C with equal middle arcs of opposite signs
        return t, u, -u, v, 0.0
    if f == 4:
        return t, u, u, v, 0.0
    if f <= 6:  # C C(pi/2) S C, backwards C S C(pi/2) C
        if backward:
            return v, u, -HALF_PI, t, 0.0
        return t, -HALF_PI, u, v, 0.0
    return t, -HALF_PI, u, -HALF_PI, v


#: base formula -> RS_TYPES pattern (forward read, reflected), and for the backwards read
_PATTERN = np.array(
    [[14, 15], [12, 13], [0, 1], [2, 3], [2, 3], [4, 5], [8, 9], [16, 17]], dtype=np.int64
)
_PATTERN_BACK = np.array(
    [[0, 0], [0, 0], [0, 1], [0, 0], [0, 0], [6, 7], [10, 11], [0, 0]], dtype=np.int64
)


@njit(cache=True, nogil=True)
def rs_shortest_local(x, y, phi):
    """Shortest Reeds-Shepp word to ``(x, y, phi)`` from the origin facing +x, radius 1.

    Returns
    -------
    pattern : int
        Row of ``RS_TYPES``.
    l0, l1, l2, l3, l4 : float
        Signed normalised segment lengths (negative = reverse; unused entries 0).
    length : float
        Sum of the absolute lengths (the normalised path length).
    """
    best = _INF
    bpat = 14
    b0 = 0.0
    b1 = 0.0
    b2 = 0.0
    b3 = 0.0
    b4 = 0.0
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    xb = x * cphi + y * sphi
    yb = x * sphi - y * cphi
    for f in range(8):
        # CCSC words hold a fixed quarter turn, CCSCC two: no shorter candidate can come from them
        if (f == 5 or f == 6) and best <= HALF_PI:
            continue
        if f == 7 and best <= math.pi:
            continue
        n_reads = 2 if (f == 2 or f == 5 or f == 6) else 1
        for back in range(n_reads):
            px = xb if back else x
            py = yb if back else y
            for sym in range(4):
                flip = sym == 1 or sym == 3  # time flip: (-x, y, -phi), lengths negated
                refl = sym >= 2  # reflection: (x, -y, -phi), left <-> right
                qx = -px if flip else px
                qy = -py if refl else py
                neg = flip != refl
                qphi = -phi if neg else phi
                ok, t, u, v = _base(f, qx, qy, qphi, -sphi if neg else sphi, cphi)
                if not ok:
                    continue
                s0, s1, s2, s3, s4 = _segments(f, back == 1, t, u, v)
                if flip:
                    s0, s1, s2, s3, s4 = -s0, -s1, -s2, -s3, -s4
                total = abs(s0) + abs(s1) + abs(s2) + abs(s3) + abs(s4)
                if total < best:
                    best = total
                    pat = (
                        _PATTERN_BACK[f, 1 if refl else 0]
                        if back
                        else _PATTERN[f, 1 if refl else 0]
                    )
                    bpat = pat
                    b0, b1, b2, b3, b4 = s0, s1, s2, s3, s4
    return bpat, b0, b1, b2, b3, b4, best


@njit(cache=True, nogil=True)
def _to_local(x0, y0, th0, x1, y1, th1, radius):
    dx = x1 - x0
    dy = y1 - y0
    c = math.cos(th0)
    s = math.sin(th0)
    return (c * dx + s * dy) / radius, (-s * dx + c * dy) / radius, th1 - th0


@njit(cache=True, nogil=True)
def rs_shortest(x0, y0, th0, x1, y1, th1, radius):
    """Shortest Reeds-Shepp path between two poses: ``rs_shortest_local`` in the start's frame."""
    x, y, phi = _to_local(x0, y0, th0, x1, y1, th1, radius)
    return rs_shortest_local(x, y, phi)


@njit(cache=True, nogil=True)
def rs_distance(x0, y0, th0, x1, y1, th1, radius):
    """Length of the shortest Reeds-Shepp path (unit of the inputs)."""
    x, y, phi = _to_local(x0, y0, th0, x1, y1, th1, radius)
    return radius * rs_shortest_local(x, y, phi)[6]


@njit(cache=True, nogil=True)
def rs_sample(x0, y0, th0, x1, y1, th1, radius, step):
    """Shortest Reeds-Shepp path sampled at most ``step`` apart.

    Returns ``(poses (N, 3), dirs (N,) int8, length)``; see :func:`sample_segments`.
    """
    pat, l0, l1, l2, l3, l4, total = rs_shortest(x0, y0, th0, x1, y1, th1, radius)
    lengths = np.array([l0, l1, l2, l3, l4])
    poses, dirs = sample_segments(x0, y0, th0, RS_TYPES[pat], lengths, radius, step)
    return poses, dirs, radius * total


# ----------------------------------------------------------------------------- bicycle model
@njit(cache=True, nogil=True)
def bicycle_step(x, y, yaw, steer, distance, wheelbase):
    """Exact pose after driving ``distance`` (signed; < 0 reverses) at constant ``steer``.

    Kinematic bicycle about the rear axle: ``x' = v cos yaw``, ``y' = v sin yaw``,
    ``yaw' = v tan(steer) / wheelbase``. Returns ``(x, y, yaw)`` with yaw in ``[-pi, pi)``.
    """
    kappa = math.tan(steer) / wheelbase
    dth = kappa * distance
    half = 0.5 * dth
    # chord = distance * sin(half) / half; the series keeps it exact to rounding as half -> 0
    if abs(half) < 1e-4:
        sinc = 1.0 - half * half / 6.0
    else:
        sinc = math.sin(half) / half
    chord = distance * sinc
    mid = yaw + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), wrap_angle(yaw + dth)
