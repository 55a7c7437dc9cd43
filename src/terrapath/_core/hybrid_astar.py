"""Hybrid A* search kernel (Dolgov, Thrun, Montemerlo and Diebel, IJRR 29(5), 2010) and its smoother.

Everything is in *cell units* (cell ``(ix, iy)`` spans ``[ix, ix+1) x [iy, iy+1)``); costs are
line integrals of cell cost in cells x cost per cell unit. The adapter
(:mod:`terrapath.search.hybrid_astar`) converts, builds the tables and interprets the result.

States and buckets
------------------
A node is a continuous rear-axle pose ``(x, y, yaw)`` with ``yaw = k D + delta``: ``k`` is the
node's heading bin (``D = 2 pi / n_headings``) and ``delta`` (``|delta| <= D/2``) is the start
heading's offset from its bin centre. The arc primitives (tables built by
:func:`terrapath.motion.primitives.arc_primitives`, rotated by ``delta`` in the adapter) turn by a
whole number of bins, so every node keeps the same ``delta`` and the primitive of bin ``k``
applies exactly (a rigid rotation of the bin-centre arc), with no rounding of the continuous
state. A *bucket* is ``(cell of (x, y), k)``; it holds at most one node: the first state that
reaches it, replaced by a later one of smaller cost-so-far while the bucket is open. Once a
bucket is expanded (closed), later states falling into it are pruned (classic Hybrid A*: this
pruning is what makes the search fast and also what makes it non-optimal and only
resolution-complete). Buckets are keys of an open-addressing hash table (linear probing), so the
memory grows with the states visited, not with cells x headings.

Edges
-----
Cost of a primitive = the exact line integral of cell cost along the polyline of its samples
(:func:`terrapath._core.segment.segment_cost`), times ``non_straight`` for a turning arc, times
``steer_change`` when its steering differs from the parent's, times ``reverse`` when driven
backwards, plus the additive ``gear_change`` when the driving direction switches (a cusp). Every
sample pose is checked with the conservative oriented-footprint table
(:func:`terrapath._core.footprint.footprint_collides`).

Heuristic
---------
``h = max(h_curve, h_2d)``: ``h_curve`` is the Dubins (forward only) or Reeds-Shepp length to the
goal pose times the least cell cost (for "either" goal heading the smaller of the two; for "any",
the Euclidean distance); ``h_2d`` is the 8-connected grid cost-to-go from the goal (the graph of
:mod:`terrapath._core.dijkstra`), scaled by ``h2d_scale`` and lowered by the least cost times the
offsets of the state and the goal from their cell centres. The cost-to-go comes either from a full
field (``cost_to_go``) or from a *lazy* backward A* from the goal, ordered towards the start cell
(with the consistent octile heuristic) and resumed only until the queried cell is closed: with a
consistent heuristic a closed cell's value is exact, so the lazy values equal the full field's,
while the search touches only the cells between goal and start.

Analytic expansion
------------------
Every ``interval`` expansions (``interval = max(1, floor(d / (ratio R)))``, ``d`` the straight
distance to the goal, so shots get more frequent as the goal nears, as nav2's analytic expansion
ratio), the kernel tries the shortest Dubins/Reeds-Shepp curve from the expanded state to the goal
pose, checks its footprint at every sample, and accepts it when it is collision-free and (when
``cost_ratio > 0``) its penalised cost is at most ``cost_ratio`` x the state's heuristic.

With ``ip[I_INCUMBENT]`` (the time objective) a collision-free shot does not end the search:
``g + shot`` becomes the *incumbent* when it is below the best so far, and the search ends when
the least key of the open list, ``g + w h``, reaches it (or the open list empties), so the
incumbent is within the weight of every path through an open state, as weighted A*'s own
bound. States whose key reaches the incumbent are not pushed, and a state whose ``g + h``
cannot beat it tries no shot. (The time heuristic ignores the slope's slowdown, by up to a
factor 2 on a steep hill, so "shot <= ratio x h" accepted shots far slower than the search's
best: the cause of a time path slower than the cost path.)

Smoother
--------
:func:`smooth_segment` smooths one same-direction run of a path (nav2's simple smoother terms:
``w_data`` towards the original point, ``w_smooth`` towards the neighbours' midpoint), in rounds
of free iterations after which every point is validated (Menger curvature of each triple <= the
bound, oriented footprint free at the pose with its central-difference heading); violating points
revert to the last valid round's positions until the whole run is valid again.

Every kernel runs with ``NUMBA_DISABLE_JIT=1`` too.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .attitude import OBJ_TIME
from .attitude import P_OBJECTIVE as A_OBJECTIVE  # a slot of weight_at's params, not of fp
from .curves import (
    DUBINS_TYPES,
    bicycle_step,
    dubins_distance,
    dubins_sample,
    dubins_word_sample,
    dubins_words,
    rs_distance,
    rs_sample,
    segment_end,
    wrap_angle,
)
from .footprint import footprint_collides
from .heap import heap_grow, heap_pop, heap_push
from .protocol import (
    EXHAUSTED,
    FOUND,
    FS_BEST_H,
    GROW,
    LIMIT,
    OCT,
    RUNNING,
    SQRT2,
    ST_EXPANSIONS,
    ST_HEAP_SIZE,
    ST_NODE,
    ST_STATUS,
)
from .segment import segment_cost
from .terrain_moves import pose_weight, segment_terrain

# The status codes are those of :mod:`.protocol`, re-exported here for the adapter.
__all__ = [
    "EXHAUSTED",
    "FOUND",
    "GROW",
    "LIMIT",
    "REACHED_SHOT",
    "REACHED_TOLERANCE",
    "arc_samples",
    "backward_advance",
    "backward_value",
    "curve_heuristic",
    "extract_poses",
    "hash_new",
    "hash_rehash",
    "hash_slot",
    "hybrid_search",
    "smooth_segment",
]

_INF = np.inf
_TWO_PI = 2.0 * math.pi

#: how the goal was reached (``state[S_REACHED]``)
REACHED_TOLERANCE = 1
REACHED_SHOT = 2

# int64 state slots: the shared ones of :mod:`.protocol` (status codes there too), then this
# kernel's own
S_HEAP = ST_HEAP_SIZE
S_EXP = ST_EXPANSIONS
S_BEST = ST_NODE
S_STATUS = ST_STATUS
S_NODES = ST_STATUS + 1  # nodes in the node arrays
S_FOUND = ST_STATUS + 2  # the node that reached the goal (when FOUND)
S_REACHED = ST_STATUS + 3  # REACHED_TOLERANCE or REACHED_SHOT (when FOUND)
S_SINCE = ST_STATUS + 4  # expansions since the last analytic shot
S_HASH = ST_STATUS + 5  # entries in the bucket hash table
S_SHOTS = ST_STATUS + 6  # analytic shots tried
S_BSIZE = ST_STATUS + 7
S_BSTATUS = ST_STATUS + 8
S_BEXP = ST_STATUS + 9
S_INC = ST_STATUS + 10  # incumbent node + 1 (0: none; ``I_INCUMBENT`` searches only)
N_STATE = ST_STATUS + 11

# float64 state slots
F_BEST_H = FS_BEST_H
F_SHOT_YAW = 1
F_SHOT_COST = 2
F_INC_COST = 3  # the incumbent's total: its node's g plus its shot's cost
F_INC_YAW = 4  # the incumbent shot's goal yaw
F_INC_SHOT = 5  # the incumbent shot's cost
F_SHOT_WORD = 6  # the shot's Dubins word (-1: the shortest curve, as ``shot_poses`` finds it)
F_INC_WORD = 7  # the incumbent shot's word
N_FSTATE = 8

# float64 parameter slots
P_GX = 0
P_GY = 1
P_GYAW = 2
P_GYAW2 = 3
P_TOL = 4
P_TOL_YAW = 5
P_RADIUS = 6
P_MINC = 7
P_W = 8
P_NONSTRAIGHT = 9
P_STEERCHANGE = 10
P_REVERSE = 11
P_GEAR = 12
P_RATIO = 13
P_MAXLEN = 14
P_COSTRATIO = 15
P_H2D_SCALE = 16
P_GOAL_OFF = 17
P_STEP = 18
P_DELTA = 19
P_REACH = 20  # cells: the farthest cell (Chebyshev) the footprint table tests from a pose's cell
P_PRIM_REACH = 21  # cells: the farthest sample (Chebyshev) of any primitive from its start
N_PARAMS = 22

# int64 parameter slots
I_MODE = 0  # goal heading mode: 0 fixed, 1 either, 2 any
I_RS = 1  # 1: Reeds-Shepp curves, 0: Dubins
I_ANALYTIC = 2
I_H2D = 3  # 0 none, 1 lazy backward A*, 2 full field, 3 the lazy search's bound (no resuming)
I_W = 4  # padded row stride of the backward search arrays
I_TARGET = 5  # padded flat index of the start cell (ordering of the lazy search)
I_STRAIGHT = 6  # steering index of the straight primitive
I_INCUMBENT = 7  # 1: a shot is an incumbent, not the end of the search (time objective)
I_ALL_WORDS = 8  # 1: a Dubins shot tries every word, shortest first (not only the shortest)
I_H2D_NEAR = 9  # mode 3: cells (Chebyshev) from the start within which the bound answers
N_IPARAMS = 10

#: bstate slots of the lazy backward search (the shared layout of :mod:`.protocol`; seed it with
#: ``protocol.new_state(1)``)
B_SIZE = ST_HEAP_SIZE
B_EXP = ST_EXPANSIONS
B_STATUS = ST_STATUS

_HASH_MUL = 2654435761
#: quantum of the lazy backward search's keys (:func:`_backward_run`)
_KEY_Q = 4294967296.0
_KEY_QINV = 1.0 / 4294967296.0
#: "No expansion limit" of the lazy backward search (an int64 it never reaches).
_NO_STOP = 1 << 62


# ============================================================================ primitives
@njit(cache=True, nogil=True)
def arc_samples(n_headings, steer, gears, length, n_samp, wheelbase):
    """Sample poses of constant-steering arcs from every bin centre (the primitives' table).

    ``samples[k, p, j]`` is :func:`~terrapath._core.curves.bicycle_step` from ``(0, 0,
    wrap(k D))`` at steering ``steer[p]`` over the signed distance ``gears[p] x length x (j + 1)
    / n_samp`` (``D = 2 pi / n_headings``): the loop :func:`terrapath.motion.primitives.
    arc_primitives` ran in Python, compiled (the same function, so the same rounding).
    """
    n_prim = steer.shape[0]
    out = np.empty((n_headings, n_prim, n_samp, 3))
    bin_rad = _TWO_PI / n_headings
    for k in range(n_headings):
        th = wrap_angle(k * bin_rad)
        for p in range(n_prim):
            for j in range(n_samp):
                sx, sy, syaw = bicycle_step(
                    0.0, 0.0, th, steer[p], gears[p] * length * (j + 1) / n_samp, wheelbase
                )
                out[k, p, j, 0] = sx
                out[k, p, j, 1] = sy
                out[k, p, j, 2] = syaw
    return out


# ============================================================================ hash table
def hash_new(capacity: int) -> tuple[np.ndarray, np.ndarray]:
    """Empty hash table ``(keys int64 = -1, vals int32)`` with a power-of-two capacity."""
    cap = 1 << max(4, int(capacity - 1).bit_length())
    return np.full(cap, -1, dtype=np.int64), np.empty(cap, dtype=np.int32)


@njit(cache=True, nogil=True, inline="always")
def hash_slot(hkeys, key):
    """Slot of ``key`` in the table, or the empty slot where it would go (linear probing)."""
    mask = hkeys.shape[0] - 1
    # 27 bits of the mixed key times a 32-bit odd constant stays below 2**59: no overflow, so
    # compiled and pure-Python runs hash alike
    h = ((((key ^ (key >> 17)) & 0x7FFFFFF) * _HASH_MUL) >> 7) & mask
    while True:
        k = hkeys[h]
        if k == key or k == -1:
            return h
        h = (h + 1) & mask


@njit(cache=True, nogil=True)
def hash_rehash(hkeys, hvals, capacity):
    """A copy of the table with ``capacity`` (a power of two) slots."""
    nk = np.full(capacity, -1, dtype=np.int64)
    nv = np.empty(capacity, dtype=np.int32)
    for i in range(hkeys.shape[0]):
        k = hkeys[i]
        if k != -1:
            s = hash_slot(nk, k)
            nk[s] = k
            nv[s] = hvals[i]
    return nk, nv


# ============================================================================ lazy cost-to-go
@njit(cache=True, nogil=True)
def _backward_run(
    hcost, mask, W, target, hscale, bg, bstamp, keys, ties, items, bstate, query, stop_exp
):
    """Resume the backward A* until ``query`` is closed, the heap is empty, it needs to grow,
    or its expansion count reaches ``stop_exp`` (status ``LIMIT``).

    ``bstamp``: 0 unseen, 1 open, 2 closed. Keys are ``g + hscale x octile(cell, target)``
    (consistent), so each closed cell's ``bg`` is its exact cost-to-go.
    """
    dxs = (1, -1, 0, 0, 1, -1, 1, -1)
    dys = (0, 0, 1, -1, 1, 1, -1, -1)
    ty = target // W
    tx = target - ty * W
    size = bstate[B_SIZE]
    exp = bstate[B_EXP]
    cap = keys.shape[0]
    status = RUNNING
    while bstamp[query] != 2:
        if size == 0:
            status = EXHAUSTED
            break
        if exp >= stop_exp:
            status = LIMIT
            break
        if size + 8 > cap:
            status = GROW
            break
        p = items[0]
        size = heap_pop(keys, ties, items, size)
        if bstamp[p] == 2:
            continue
        bstamp[p] = 2
        exp += 1
        m = mask[p]
        if m == 0:
            continue
        gp = bg[p]
        cp = hcost[p]
        py = p // W
        px = p - py * W
        for k in range(8):
            if ((m >> k) & 1) == 0:
                continue
            dx = dxs[k]
            dy = dys[k]
            q = p + dx + dy * W
            sq = bstamp[q]
            if sq == 2:
                continue
            step = SQRT2 if k >= 4 else 1.0
            ng = gp + step * (cp + hcost[q])
            if sq == 1 and ng >= bg[q]:
                continue
            bg[q] = ng
            bstamp[q] = 1
            ax = abs(px + dx - tx)
            ay = abs(py + dy - ty)
            h = ax + OCT * ay if ax > ay else ay + OCT * ax
            # keys rounded down to a multiple of 2**-32: the octile key is the same along every
            # octile path in exact arithmetic, but the sums of 1s and sqrt(2)s differ by rounding,
            # and the ties (larger g first, straight to the target) then never apply: closing a
            # start 300 cells off at an odd angle expanded the whole parallelogram between
            # (23000 cells, against 300 with the ties)
            key = math.floor((ng + hscale * h) * _KEY_Q) * _KEY_QINV
            size = heap_push(keys, ties, items, size, key, ng, q)
    bstate[B_SIZE] = size
    bstate[B_EXP] = exp
    if status != RUNNING:
        bstate[B_STATUS] = status


@njit(cache=True, nogil=True)
def backward_value(hcost, mask, W, target, hscale, bg, bstamp, keys, ties, items, bstate, query):
    """Exact grid cost-to-go (cell units) of padded cell ``query``, resuming the lazy search.

    Returns ``(value, keys, ties, items)``: ``inf`` when the goal cannot be reached from ``query``;
    the heap arrays are new ones when the heap had to grow.
    """
    while True:
        if bstamp[query] == 2:
            return bg[query], keys, ties, items
        if bstate[B_STATUS] == EXHAUSTED:
            return _INF, keys, ties, items
        bstate[B_STATUS] = RUNNING
        _backward_run(
            hcost, mask, W, target, hscale, bg, bstamp, keys, ties, items, bstate, query, _NO_STOP
        )
        if bstate[B_STATUS] == GROW:
            keys, ties, items = heap_grow(keys, ties, items, bstate[B_SIZE])
            bstate[B_STATUS] = RUNNING


@njit(cache=True, nogil=True)
def backward_advance(
    hcost, mask, W, target, hscale, bg, bstamp, keys, ties, items, bstate, query, todo
):
    """Resume the lazy search for at most ``todo`` expansions towards closing ``query``.

    The adapter calls it in chunks between clock checks before the search starts, so that the
    start's heuristic value (the one lookup that may run the backward search across the whole
    map) counts against ``max_time_s``. Returns ``(done, keys, ties, items)``: ``done`` is 1
    once ``query`` is closed or the search is exhausted (:func:`backward_value` then answers at
    once), 0 when ``todo`` ran out first.
    """
    stop = bstate[B_EXP] + todo
    while True:
        if bstamp[query] == 2 or bstate[B_STATUS] == EXHAUSTED:
            return 1, keys, ties, items
        if bstate[B_EXP] >= stop:
            return 0, keys, ties, items
        bstate[B_STATUS] = RUNNING
        _backward_run(
            hcost, mask, W, target, hscale, bg, bstamp, keys, ties, items, bstate, query, stop
        )
        if bstate[B_STATUS] == GROW:
            keys, ties, items = heap_grow(keys, ties, items, bstate[B_SIZE])
            bstate[B_STATUS] = RUNNING
        elif bstate[B_STATUS] == LIMIT:
            bstate[B_STATUS] = RUNNING
            return 0, keys, ties, items


@njit(cache=True, nogil=True, inline="always")
def backward_bound(W, target, hscale, bg, bstamp, keys, bstate, query):
    """A lower bound of the grid cost-to-go of padded cell ``query`` that never resumes the lazy
    search: the exact value of a closed cell, ``inf`` for a cell the exhausted search never
    closed, and otherwise ``keys[0] - hscale x octile(query, target)``, at least 0.

    The bound holds because the search's key ``g + hscale x octile(cell, target)`` is consistent:
    a cell not yet closed has ``g* + hscale x octile >= `` the least key of the open list, which
    ``keys[0]`` (the heap's top, perhaps a stale entry with a smaller key) does not exceed. Near
    the start (the target) it is close to the exact value; the lazy search resumed for a
    neighbour of the start can expand thousands of cells, each query.
    """
    if bstamp[query] == 2:
        return bg[query]
    if bstate[B_STATUS] == EXHAUSTED or bstate[B_SIZE] == 0:
        return _INF
    ty = target // W
    tx = target - ty * W
    qy = query // W
    qx = query - qy * W
    ax = abs(qx - tx)
    ay = abs(qy - ty)
    h = ax + OCT * ay if ax > ay else ay + OCT * ax
    return max(0.0, keys[0] - hscale * h)


# ============================================================================ search helpers
@njit(cache=True, nogil=True)
def _curve_distance(x, y, yaw, gx, gy, gyaw, radius, rs):
    if rs:
        return rs_distance(x, y, yaw, gx, gy, gyaw, radius)
    return dubins_distance(x, y, yaw, gx, gy, gyaw, radius)


@njit(cache=True, nogil=True)
def curve_heuristic(x, y, yaw, fp, ip):
    """Curve part of the heuristic: least curve length to the goal (cells), unweighted."""
    mode = ip[I_MODE]
    gx = fp[P_GX]
    gy = fp[P_GY]
    if mode == 2:
        return math.hypot(gx - x, gy - y)
    d = _curve_distance(x, y, yaw, gx, gy, fp[P_GYAW], fp[P_RADIUS], ip[I_RS] != 0)
    if mode == 1:
        d = min(d, _curve_distance(x, y, yaw, gx, gy, fp[P_GYAW2], fp[P_RADIUS], ip[I_RS] != 0))
    return d


@njit(cache=True, nogil=True)
def _at_goal(x, y, yaw, fp, ip):
    """Goal test by tolerance: position within ``P_TOL`` cells, heading within ``P_TOL_YAW``."""
    if math.hypot(fp[P_GX] - x, fp[P_GY] - y) > fp[P_TOL]:
        return False
    mode = ip[I_MODE]
    if mode == 2:
        return True
    if abs(wrap_angle(yaw - fp[P_GYAW])) <= fp[P_TOL_YAW]:
        return True
    return mode == 1 and abs(wrap_angle(yaw - fp[P_GYAW2])) <= fp[P_TOL_YAW]


@njit(cache=True, nogil=True)
def shot_poses(x, y, yaw, gx, gy, gyaw, radius, step, rs, word=-1):
    """The analytic curve sampled: ``(poses (N, 3), dirs (N,) int8, length)`` (cells).

    ``word`` >= 0 (Dubins only) picks that word of ``DUBINS_WORDS`` instead of the shortest."""
    if rs:
        return rs_sample(x, y, yaw, gx, gy, gyaw, radius, step)
    if word >= 0:
        _total, tpq = dubins_words(x, y, yaw, gx, gy, gyaw, radius)
        poses, length = dubins_word_sample(x, y, yaw, tpq[word], word, radius, step)
    else:
        poses, length = dubins_sample(x, y, yaw, gx, gy, gyaw, radius, step)
    return poses, np.ones(poses.shape[0], dtype=np.int8), length


@njit(cache=True, nogil=True, inline="always")
def _ramp(kr, a, b):
    """Least time (kernel units) over distances ``[a, b]`` (cells) from a point of rest, at the
    acceleration (or braking) limit behind ``kr = sqrt(2 / (accel x resolution))``: the speed
    there is at most ``sqrt(2 accel s)``, as in ``tp.drive_time``'s profile."""
    return kr * (math.sqrt(b) - math.sqrt(a))


@njit(cache=True, nogil=True, inline="always")
def _primitive_terrain(cost, c, terr, x, y, k, p, psamp, s0):
    """Primitive ``p`` from ``(x, y)`` in bin ``k`` on sloped terrain (``terr`` of
    :func:`hybrid_search`): ``inf`` if the attitude is infeasible at a sample pose (its yaw) or
    on a chord between samples (its direction, in every cell it enters); else its line integral
    ``c`` (cost objective) or its time, the chords' integral of ``max(weight, 1 / v_curv)``,
    each chord no faster than the acceleration from rest at the start allows (``s0``: the
    primitive's distance from the start, cells; only checked within ``terr[14]`` of it)."""
    tgx, tgy, tspeed, tpar, pcs, ppace, ccs = (
        terr[0], terr[1], terr[2], terr[3], terr[4], terr[5], terr[6],
    )  # fmt: skip
    floor = ppace[p]
    s_acc = terr[14]
    t = 0.0
    s = s0
    px = x
    py = y
    for j in range(psamp.shape[2]):
        qx = x + psamp[k, p, j, 0]
        qy = y + psamp[k, p, j, 1]
        wt = pose_weight(cost, tgx, tgy, tspeed, tpar, qx, qy, pcs[k, p, j, 0], pcs[k, p, j, 1])
        if wt == _INF:
            return _INF
        ct = segment_terrain(
            cost, tgx, tgy, tspeed, tpar, px, py, qx, qy, ccs[k, p, j, 0], ccs[k, p, j, 1],
            floor, terr[9], terr[10], terr[11],
        )  # fmt: skip
        if ct == _INF:
            return _INF
        if s < s_acc:
            d = math.hypot(qx - px, qy - py)
            ct = max(ct, _ramp(terr[12], s, s + d))
            s += d
        t += ct
        px = qx
        py = qy
    if tpar[A_OBJECTIVE] != OBJ_TIME:
        return c
    return t


@njit(cache=True, nogil=True)
def _shot_cost(cost, poses, dirs, node_dir, fp, terr=None, s0=0.0):
    """Penalised line integral along a sampled shot (cells x cost), ``inf`` if blocked.

    With ``terr`` (:func:`hybrid_search`) every sample pose must pass the attitude rule in its
    cell, and so must every chord between samples in every cell it enters
    (:func:`terrapath._core.terrain_moves.segment_terrain`); for the time objective a chord
    costs its integral of ``max(weight, pace)`` (``pace``: ``terr[7]`` on the turning arcs of
    radius R, ``terr[8]`` on straights), and no less than the acceleration from rest at the
    start (the shot begins ``s0`` cells from it) and the braking to rest at the goal allow.
    """
    total = 0.0
    gears = 0
    if node_dir != 0 and dirs[0] != node_dir:
        gears += 1
    s = s0  # distance from the start, and to the goal (time objective)
    rem = 0.0
    if terr is not None and terr[3][A_OBJECTIVE] == OBJ_TIME:
        for i in range(1, poses.shape[0]):
            rem += math.hypot(poses[i, 0] - poses[i - 1, 0], poses[i, 1] - poses[i - 1, 1])
    for i in range(1, poses.shape[0]):
        c = segment_cost(cost, poses[i - 1, 0], poses[i - 1, 1], poses[i, 0], poses[i, 1])
        if c == _INF:
            return _INF
        if terr is not None:
            a = poses[i, 2] + (math.pi if dirs[i] < 0 else 0.0)
            wt = pose_weight(
                cost, terr[0], terr[1], terr[2], terr[3], poses[i, 0], poses[i, 1],
                math.cos(a), math.sin(a),
            )  # fmt: skip
            if wt == _INF:
                return _INF
            time_obj = terr[3][A_OBJECTIVE] == OBJ_TIME
            pace = 0.0
            if time_obj:
                turning = abs(wrap_angle(poses[i, 2] - poses[i - 1, 2])) > 1e-9
                pace = terr[7] if turning else terr[8]
            ddx = poses[i, 0] - poses[i - 1, 0]
            ddy = poses[i, 1] - poses[i - 1, 1]
            dd = math.hypot(ddx, ddy)
            if dd > 0.0:
                ct = segment_terrain(
                    cost, terr[0], terr[1], terr[2], terr[3], poses[i - 1, 0], poses[i - 1, 1],
                    poses[i, 0], poses[i, 1], ddx / dd, ddy / dd, pace, terr[9], terr[10],
                    terr[11],
                )  # fmt: skip
                if ct == _INF:
                    return _INF
                if time_obj:
                    if s < terr[14]:
                        ct = max(ct, _ramp(terr[12], s, s + dd))
                    rem1 = max(rem - dd, 0.0)
                    if rem1 < terr[15]:
                        ct = max(ct, _ramp(terr[13], rem1, rem))
                    s += dd
                    rem = rem1
                    c = ct
        if abs(wrap_angle(poses[i, 2] - poses[i - 1, 2])) > 1e-9:
            c *= fp[P_NONSTRAIGHT]
        if dirs[i] < 0:
            c *= fp[P_REVERSE]
        if i >= 2 and dirs[i] != dirs[i - 1]:
            gears += 1
        total += c
    return total + gears * fp[P_GEAR]


@njit(cache=True, nogil=True)
def clearance(lethal):
    """Chebyshev distance (cells, capped at 255) from each cell to the nearest lethal or off-map
    cell: uint8 ``(ny, nx)``, two raster passes (the chessboard distance transform, exact).

    A pose in a cell whose clearance exceeds the footprint table's Chebyshev reach has a "free"
    table answer (:func:`_known_free`)."""
    ny, nx = lethal.shape
    d = np.empty((ny, nx), dtype=np.int16)
    for i in range(ny):
        edge_i = min(i + 1, ny - i, 255)
        for j in range(nx):
            if lethal[i, j]:
                d[i, j] = 0
                continue
            v = min(edge_i, j + 1, nx - j)
            if j > 0:
                v = min(v, d[i, j - 1] + 1)
            if i > 0:
                v = min(v, d[i - 1, j] + 1)
                if j > 0:
                    v = min(v, d[i - 1, j - 1] + 1)
                if j + 1 < nx:
                    v = min(v, d[i - 1, j + 1] + 1)
            d[i, j] = v
    out = np.empty((ny, nx), dtype=np.uint8)
    for i in range(ny - 1, -1, -1):
        for j in range(nx - 1, -1, -1):
            v = d[i, j]
            if v > 0:
                if j + 1 < nx:
                    v = min(v, d[i, j + 1] + 1)
                if i + 1 < ny:
                    v = min(v, d[i + 1, j] + 1)
                    if j > 0:
                        v = min(v, d[i + 1, j - 1] + 1)
                    if j + 1 < nx:
                        v = min(v, d[i + 1, j + 1] + 1)
                d[i, j] = v
            out[i, j] = v
    return out


@njit(cache=True, nogil=True)
def _known_free(clear, x, y, reach):
    """Whether the footprint table's answer at a pose in the cell of ``(x, y)`` is known to be
    "free" without reading it: the cell's clearance (``clear``, :func:`clearance`) exceeds
    ``reach``, the farthest cell (Chebyshev) any row of the table tests from the pose's cell
    (``P_REACH``). A 1 x 1 ``clear`` of zeros never answers."""
    ny, nx = clear.shape
    ix = math.floor(x)
    iy = math.floor(y)
    if ix < 0 or iy < 0 or ix >= nx or iy >= ny:
        return False
    return clear[iy, ix] > reach


@njit(cache=True, nogil=True)
def _shot_collides(lethal, clear, reach, poses, fnh, fns, fstart, fdx, fdy):
    """Whether the body may collide at any pose of a sampled shot: every 8th pose first, from
    the goal end (a blocked shot is mostly blocked near an awkward goal, and a coarse pass finds
    a wall in a few tests), then the others; poses in cells of known clearance are skipped
    (:func:`_known_free`)."""
    n = poses.shape[0]
    i = n - 1
    while i >= 0:
        if _known_free(clear, poses[i, 0], poses[i, 1], reach):
            i -= 8
            continue
        if footprint_collides(
            lethal, poses[i, 0], poses[i, 1], poses[i, 2], fnh, fns, fstart, fdx, fdy
        ):
            return True
        i -= 8
    for i in range(n):
        if (n - 1 - i) % 8 == 0 or _known_free(clear, poses[i, 0], poses[i, 1], reach):
            continue
        if footprint_collides(
            lethal, poses[i, 0], poses[i, 1], poses[i, 2], fnh, fns, fstart, fdx, fdy
        ):
            return True
    return False


@njit(cache=True, nogil=True)
def _coarse_collides(
    lethal,
    clear,
    reach,
    x0,
    y0,
    th0,
    types,
    lengths,
    radius,
    step,
    stride,
    fnh,
    fns,
    fstart,
    fdx,
    fdy,
):
    """Whether the body may collide at one in ``stride`` of the poses (and each segment's end)
    that :func:`~terrapath._core.curves.sample_segments` would sample along the curve, computed
    by the same formula without sampling the rest: a blocked shot is mostly rejected here, in a
    few tests, and a pose it tests is one the full check would test."""
    x = x0
    y = y0
    th = th0
    for i in range(types.shape[0]):
        sl = lengths[i]
        seg = abs(sl) * radius
        if seg <= 0.0:
            continue
        m = max(1, math.ceil(seg / step))
        j = stride
        while True:
            if j > m:
                j = m
            ex, ey, eth = segment_end(x, y, th, types[i], sl * (j / m), radius)
            if not _known_free(clear, ex, ey, reach) and footprint_collides(
                lethal, ex, ey, wrap_angle(eth), fnh, fns, fstart, fdx, fdy
            ):
                return True
            if j == m:
                x, y, th = ex, ey, eth
                break
            j += stride
    return False


@njit(cache=True, nogil=True)
def _poses_collide(lethal, clear, reach, poses, fnh, fns, fstart, fdx, fdy):
    """Whether the body may collide at any pose (cells of known clearance skipped)."""
    for i in range(poses.shape[0]):
        if _known_free(clear, poses[i, 0], poses[i, 1], reach):
            continue
        if footprint_collides(
            lethal, poses[i, 0], poses[i, 1], poses[i, 2], fnh, fns, fstart, fdx, fdy
        ):
            return True
    return False


@njit(cache=True, nogil=True)
def _try_words(
    cost, lethal, clear, x, y, yaw, node_dir, h, fp, ip, fnh, fns, fstart, fdx, fdy, terr, s0
):
    """Dubins analytic expansion over every word to the goal heading(s), shortest first:
    ``(ok, goal yaw, penalised cost, word)``. A word whose length alone (times the least cost,
    which no penalty lowers) breaks the cost ratio is not sampled."""
    radius = fp[P_RADIUS]
    gx = fp[P_GX]
    gy = fp[P_GY]
    n_goal = 2 if ip[I_MODE] == 1 else 1
    lens = np.empty(12)
    yaws = np.empty(12)
    tpqs = np.empty((12, 3))
    words = np.empty(12, dtype=np.int64)
    n = 0
    for gi in range(n_goal):
        gyaw = fp[P_GYAW] if gi == 0 else fp[P_GYAW2]
        total, tpq = dubins_words(x, y, yaw, gx, gy, gyaw, radius)
        for w in range(6):
            if total[w] == _INF:
                continue
            # insertion, shortest first
            length = radius * total[w]
            j = n
            while j > 0 and lens[j - 1] > length:
                lens[j] = lens[j - 1]
                yaws[j] = yaws[j - 1]
                words[j] = words[j - 1]
                tpqs[j, 0] = tpqs[j - 1, 0]
                tpqs[j, 1] = tpqs[j - 1, 1]
                tpqs[j, 2] = tpqs[j - 1, 2]
                j -= 1
            lens[j] = length
            yaws[j] = gyaw
            words[j] = w
            tpqs[j, 0] = tpq[w, 0]
            tpqs[j, 1] = tpq[w, 1]
            tpqs[j, 2] = tpq[w, 2]
            n += 1
    ratio = fp[P_COSTRATIO]
    for j in range(n):
        if fp[P_MAXLEN] > 0.0 and lens[j] > fp[P_MAXLEN]:
            break
        if ratio > 0.0 and lens[j] * fp[P_MINC] > ratio * h:
            break
        if j > 0 and lens[j] > lens[0] + _TWO_PI * radius:
            break  # more than a loop longer than the shortest: let the search find better
        if _coarse_collides(
            lethal, clear, fp[P_REACH], x, y, yaw, DUBINS_TYPES[words[j]], tpqs[j], radius,
            fp[P_STEP], 8, fnh, fns, fstart, fdx, fdy,
        ):  # fmt: skip
            continue
        poses, _length = dubins_word_sample(x, y, yaw, tpqs[j], words[j], radius, fp[P_STEP])
        if _poses_collide(lethal, clear, fp[P_REACH], poses, fnh, fns, fstart, fdx, fdy):
            continue
        dirs = np.ones(poses.shape[0], dtype=np.int8)
        c = _shot_cost(cost, poses, dirs, node_dir, fp, terr, s0)
        if c == _INF:
            continue
        if ratio > 0.0 and c > ratio * h:
            continue
        return True, yaws[j], c, words[j]
    return False, 0.0, 0.0, np.int64(-1)


@njit(cache=True, nogil=True)
def _try_shot(
    cost,
    lethal,
    clear,
    x,
    y,
    yaw,
    node_dir,
    h,
    fp,
    ip,
    fnh,
    fns,
    fstart,
    fdx,
    fdy,
    terr=None,
    s0=0.0,
):
    """Analytic expansion from a state (``s0`` cells from the start): ``(ok, goal yaw, penalised
    cost, word)``; ``word`` is -1 for the shortest curve (Reeds-Shepp, "any", or without
    ``I_ALL_WORDS``), else the Dubins word tried by :func:`_try_words`."""
    mode = ip[I_MODE]
    if ip[I_ALL_WORDS] != 0 and ip[I_RS] == 0 and mode != 2:
        return _try_words(
            cost,
            lethal,
            clear,
            x,
            y,
            yaw,
            node_dir,
            h,
            fp,
            ip,
            fnh,
            fns,
            fstart,
            fdx,
            fdy,
            terr,
            s0,
        )
    rs = ip[I_RS] != 0
    radius = fp[P_RADIUS]
    gx = fp[P_GX]
    gy = fp[P_GY]
    # candidate goal headings, shortest curve first
    cand = np.empty(16)
    clen = np.empty(16)
    n = 0
    if mode == 2:
        # "any": the bearing to the goal, the state's heading and 12 evenly spaced headings
        cand[0] = math.atan2(gy - y, gx - x)
        cand[1] = yaw
        n = 2
        for j in range(12):
            cand[n] = wrap_angle(j * _TWO_PI / 12.0)
            n += 1
        best = 0
        for j in range(n):
            clen[j] = _curve_distance(x, y, yaw, gx, gy, cand[j], radius, rs)
            if clen[j] < clen[best]:
                best = j
        cand[0] = cand[best]
        clen[0] = clen[best]
        n = 1
    else:
        cand[0] = fp[P_GYAW]
        clen[0] = _curve_distance(x, y, yaw, gx, gy, cand[0], radius, rs)
        n = 1
        if mode == 1:
            cand[1] = fp[P_GYAW2]
            clen[1] = _curve_distance(x, y, yaw, gx, gy, cand[1], radius, rs)
            n = 2
            if clen[1] < clen[0]:
                cand[0], cand[1] = cand[1], cand[0]
                clen[0], clen[1] = clen[1], clen[0]
    for j in range(n):
        if fp[P_MAXLEN] > 0.0 and clen[j] > fp[P_MAXLEN]:
            continue
        poses, dirs, _length = shot_poses(x, y, yaw, gx, gy, cand[j], radius, fp[P_STEP], rs)
        if _shot_collides(lethal, clear, fp[P_REACH], poses, fnh, fns, fstart, fdx, fdy):
            continue
        c = _shot_cost(cost, poses, dirs, node_dir, fp, terr, s0)
        if c == _INF:
            continue
        if fp[P_COSTRATIO] > 0.0 and c > fp[P_COSTRATIO] * h:
            continue
        return True, cand[j], c, np.int64(-1)
    return False, 0.0, 0.0, np.int64(-1)


# ============================================================================ the search
@njit(cache=True, nogil=True)
def _run(
    cost,
    lethal,
    clear,
    pdx,
    pdy,
    pdbin,
    psteer,
    pdir,
    psamp,
    fnh,
    fns,
    fstart,
    fdx,
    fdy,
    fp,
    ip,
    hcost,
    bmask,
    hfield,
    nxs,
    nys,
    nks,
    ngs,
    nfs,
    nhs,
    npar,
    nprim,
    nclosed,
    hkeys,
    hvals,
    keys,
    ties,
    items,
    bg,
    bstamp,
    bkeys,
    bties,
    bitems,
    bstate,
    state,
    fstate,
    limit,
    terr=None,
):
    ny, nxm = cost.shape
    nh = pdx.shape[0]
    P = pdx.shape[1]
    S = psamp.shape[2]
    D = _TWO_PI / nh
    delta = fp[P_DELTA]
    w = fp[P_W]
    minc = fp[P_MINC]
    radius = fp[P_RADIUS]
    h2d_mode = ip[I_H2D]
    W = ip[I_W]
    target = ip[I_TARGET]
    straight = ip[I_STRAIGHT]
    scale = fp[P_H2D_SCALE]
    goal_off = fp[P_GOAL_OFF]
    reach = fp[P_REACH]
    ty = target // W
    tx = target - ty * W
    size = state[S_HEAP]
    nn = state[S_NODES]
    exps = state[S_EXP]
    stop = exps + limit
    hcount = state[S_HASH]
    since = state[S_SINCE]
    status = RUNNING
    best_h = _INF
    best = state[S_BEST]
    if best >= 0:
        best_h = nhs[best]
    ncap = nxs.shape[0]
    hcap = hkeys.shape[0]
    kcap = keys.shape[0]
    # per-expansion candidates
    c_p = np.empty(P, dtype=np.int64)
    c_x = np.empty(P)
    c_y = np.empty(P)
    c_k = np.empty(P, dtype=np.int64)
    c_b = np.empty(P, dtype=np.int64)
    c_g = np.empty(P)
    shot_yaw = 0.0
    shot_cost = 0.0
    shot_word = np.int64(-1)
    reached = 0
    found = -1
    # the incumbent (module docstring, Analytic expansion): the best shot so far
    inc_mode = ip[I_INCUMBENT] != 0
    inc = state[S_INC] - 1
    inc_cost = fstate[F_INC_COST] if inc >= 0 else _INF
    # The search of Dolgov et al. 2010 (section 2), over (cell, heading bin) buckets:
    while True:
        # 1. Stop when the open list is empty (no path, or the incumbent), the chunk is done,
        # or the node arrays, hash table or heap need room (the adapter grows them and calls
        # again).
        if size == 0:
            status = EXHAUSTED
            if inc >= 0:
                status = FOUND
                found = inc
                reached = REACHED_SHOT
                shot_yaw = fstate[F_INC_YAW]
                shot_cost = fstate[F_INC_SHOT]
                shot_word = np.int64(fstate[F_INC_WORD])
            break
        if exps >= stop:
            status = LIMIT
            break
        if size + P + 1 > kcap or nn + P > ncap or 2 * (hcount + P) > hcap:
            status = GROW
            break
        # 2. Pop the node of least f; skip stale entries.
        node = items[0]
        key = keys[0]
        size = heap_pop(keys, ties, items, size)
        if nclosed[node] != 0 or key != nfs[node]:
            continue  # expanded already, or a stale entry of a state replaced in its bucket
        if key >= inc_cost:
            # no open state's key is below the incumbent's total: it is the path
            status = FOUND
            found = inc
            reached = REACHED_SHOT
            shot_yaw = fstate[F_INC_YAW]
            shot_cost = fstate[F_INC_SHOT]
            shot_word = np.int64(fstate[F_INC_WORD])
            break
        # 3. Close its bucket, track the best node, and test the goal tolerance.
        nclosed[node] = 1
        exps += 1
        x = nxs[node]
        y = nys[node]
        k = nks[node]
        yaw = wrap_angle(k * D + delta)
        g = ngs[node]
        h = nhs[node]
        pr = nprim[node]
        node_dir = 0 if pr < 0 else np.int64(pdir[pr])
        node_steer = -1 if pr < 0 else psteer[pr]
        # distance from the start (primitives have one length), while the time objective's
        # acceleration ramp from rest can bind (terr[14] cells; 0 otherwise)
        s_node = 0.0
        if terr is not None:
            q = node
            while npar[q] >= 0 and s_node < terr[14]:
                s_node += terr[16]
                q = npar[q]
        if h < best_h:
            best_h = h
            best = node
        if _at_goal(x, y, yaw, fp, ip):
            status = FOUND
            found = node
            reached = REACHED_TOLERANCE
            break
        # 4. Analytic expansion: every ``interval`` expansions, try the Dubins / Reeds-Shepp
        # shot to the goal pose; a collision-free (and cheap enough) shot ends the search, or
        # (I_INCUMBENT) becomes the incumbent when it beats it; a state whose g + h cannot
        # beat the incumbent tries none.
        if ip[I_ANALYTIC] != 0:
            since += 1
            d = math.hypot(fp[P_GX] - x, fp[P_GY] - y)
            interval = max(1, int(d / (fp[P_RATIO] * radius)))
            if since >= interval and (not inc_mode or g + h < inc_cost):
                since = 0
                state[S_SHOTS] += 1
                ok, syaw, scost, sword = _try_shot(
                    cost, lethal, clear, x, y, yaw, node_dir, h, fp, ip, fnh, fns, fstart, fdx, fdy,
                    terr,
                    s_node,
                )  # fmt: skip
                if ok and inc_mode:
                    if g + scost < inc_cost:
                        inc = node
                        inc_cost = g + scost
                        fstate[F_INC_COST] = inc_cost
                        fstate[F_INC_YAW] = syaw
                        fstate[F_INC_SHOT] = scost
                        fstate[F_INC_WORD] = sword
                elif ok:
                    status = FOUND
                    found = node
                    reached = REACHED_SHOT
                    shot_yaw = syaw
                    shot_cost = scost
                    shot_word = sword
                    break
        # 5. Successors (one per motion primitive): bucket test (closed buckets prune),
        # footprint at every sample (end pose first), penalised cost. Samples in cells of known
        # clearance skip the table (:func:`_known_free`), and all of them when the node's cell
        # is clear by the table's reach plus the primitives' (``P_PRIM_REACH``, Chebyshev) and
        # one cell (a sample's cell is at most that far from the node's).
        open_area = _known_free(clear, x, y, reach + fp[P_PRIM_REACH] + 1.0)
        nc = 0
        for p in range(P):
            ex = x + pdx[k, p]
            ey = y + pdy[k, p]
            if not (0.0 <= ex < nxm and 0.0 <= ey < ny):
                continue
            cx = int(ex)
            cy = int(ey)
            ek = (k + pdbin[p]) % nh
            if ek < 0:
                ek += nh
            bucket = (np.int64(cy) * nxm + cx) * nh + ek
            s = hash_slot(hkeys, bucket)
            exist = hvals[s] if hkeys[s] == bucket else -1
            if exist >= 0 and nclosed[exist] != 0:
                continue
            hit = False
            for jj in range(S):
                if open_area:
                    break
                j = S - 1 - jj
                if _known_free(clear, x + psamp[k, p, j, 0], y + psamp[k, p, j, 1], reach):
                    continue
                if footprint_collides(
                    lethal,
                    x + psamp[k, p, j, 0],
                    y + psamp[k, p, j, 1],
                    psamp[k, p, j, 2],
                    fnh,
                    fns,
                    fstart,
                    fdx,
                    fdy,
                ):
                    hit = True
                    break
            if hit:
                continue
            c = 0.0
            px = x
            py = y
            for j in range(S):
                qx = x + psamp[k, p, j, 0]
                qy = y + psamp[k, p, j, 1]
                c += segment_cost(cost, px, py, qx, qy)
                px = qx
                py = qy
            if c == _INF:
                continue
            if terr is not None:
                c = _primitive_terrain(cost, c, terr, x, y, k, p, psamp, s_node)
                if c == _INF:
                    continue
            if psteer[p] != straight:
                c *= fp[P_NONSTRAIGHT]
            if node_steer >= 0 and psteer[p] != node_steer:
                c *= fp[P_STEERCHANGE]
            if pdir[p] < 0:
                c *= fp[P_REVERSE]
            if node_dir != 0 and pdir[p] != node_dir:
                c += fp[P_GEAR]
            ng = g + c
            if exist >= 0 and ng >= ngs[exist]:
                continue
            c_p[nc] = p
            c_x[nc] = ex
            c_y[nc] = ey
            c_k[nc] = ek
            c_b[nc] = bucket
            c_g[nc] = ng
            nc += 1
        # 6. Heuristic of each survivor, max(h_curve, h_2d) (module docstring); the bucket keeps
        # the cheaper state, pushed with f = g + w h.
        for i in range(nc):
            ex = c_x[i]
            ey = c_y[i]
            ek = c_k[i]
            eyaw = wrap_angle(ek * D + delta)
            hn = curve_heuristic(ex, ey, eyaw, fp, ip) * minc
            if h2d_mode != 0:
                cx = int(ex)
                cy = int(ey)
                bq = (cy + 1) * W + cx + 1
                near = h2d_mode == 3 and max(abs(bq % W - tx), abs(bq // W - ty)) <= ip[I_H2D_NEAR]
                if near:
                    v = backward_bound(W, target, minc, bg, bstamp, bkeys, bstate, bq)
                elif h2d_mode != 2:
                    v, bkeys, bties, bitems = backward_value(
                        hcost,
                        bmask,
                        W,
                        target,
                        minc,
                        bg,
                        bstamp,
                        bkeys,
                        bties,
                        bitems,
                        bstate,
                        (cy + 1) * W + cx + 1,
                    )
                else:
                    v = hfield[cy * nxm + cx]
                if v == _INF:
                    continue  # the grid cannot reach the goal from here, nor can the car
                off = math.hypot(ex - (cx + 0.5), ey - (cy + 0.5))
                hn = max(hn, scale * v - minc * (off + goal_off))
            if inc_mode and c_g[i] + w * hn >= inc_cost:
                continue  # would never be popped before the incumbent ends the search
            bucket = c_b[i]
            s = hash_slot(hkeys, bucket)
            if hkeys[s] == bucket:
                q = hvals[s]
                if nclosed[q] != 0 or c_g[i] >= ngs[q]:
                    continue
            else:
                q = nn
                nn += 1
                hkeys[s] = bucket
                hvals[s] = q
                hcount += 1
            nxs[q] = ex
            nys[q] = ey
            nks[q] = ek
            ngs[q] = c_g[i]
            nhs[q] = hn
            f = c_g[i] + w * hn
            nfs[q] = f
            npar[q] = node
            nprim[q] = c_p[i]
            nclosed[q] = 0
            size = heap_push(keys, ties, items, size, f, c_g[i], q)
    state[S_HEAP] = size
    state[S_NODES] = nn
    state[S_EXP] = exps
    state[S_STATUS] = status
    state[S_BEST] = best
    state[S_HASH] = hcount
    state[S_SINCE] = since
    state[S_INC] = inc + 1
    if status == FOUND:
        state[S_FOUND] = found
        state[S_REACHED] = reached
    return bkeys, bties, bitems, shot_yaw, shot_cost, shot_word


@njit(cache=True, nogil=True)
def hybrid_search(
    cost,
    lethal,
    clear,
    pdx,
    pdy,
    pdbin,
    psteer,
    pdir,
    psamp,
    fnh,
    fns,
    fstart,
    fdx,
    fdy,
    fp,
    ip,
    hcost,
    bmask,
    hfield,
    nxs,
    nys,
    nks,
    ngs,
    nfs,
    nhs,
    npar,
    nprim,
    nclosed,
    hkeys,
    hvals,
    keys,
    ties,
    items,
    bg,
    bstamp,
    bkeys,
    bties,
    bitems,
    bstate,
    state,
    fstate,
    limit,
    terr=None,
):
    """Run (or resume) Hybrid A* for at most ``limit`` expansions.

    Parameters
    ----------
    cost : float64 (ny, nx)
        Cell cost per cell unit, ``inf`` lethal.
    lethal : bool (ny, nx)
    clear : uint8 (ny, nx), or (1, 1) zeros
        :func:`clearance` of ``lethal``: a pose in a cell clearer than ``P_REACH`` needs no
        footprint test (:func:`_known_free`); the answers are the table's.
    pdx, pdy : float64 (n_headings, P)
        Primitive end offsets per heading bin (cells, already rotated by ``delta``).
    pdbin, psteer : int64 (P,)
        Heading change in bins and steering index of each primitive.
    pdir : int8 (P,)
        +1 forward, -1 reverse.
    psamp : float64 (n_headings, P, S, 3)
        ``(dx, dy, yaw)`` of the samples of each primitive (the last is its end).
    fnh, fns, fstart, fdx, fdy
        Footprint table (:class:`terrapath.motion.primitives.OrientedFootprints`).
    fp : float64 (N_PARAMS,), ip : int64 (N_IPARAMS,)
        Scalar parameters (module constants ``P_*`` and ``I_*``).
    hcost, bmask : padded grid arrays of the backward search (half cell cost, move mask).
    hfield : float64 (ny * nx,)
        Full cost-to-go field (cells) when ``ip[I_H2D] == 2``; otherwise unused.
    nxs ... nclosed : node arrays (capacity C): x, y, heading bin, g, f, unweighted h, parent,
        primitive (-1 for the start), closed flag.
    hkeys, hvals : bucket hash table.
    keys, ties, items : open-list heap (:mod:`.heap`), ``state[S_HEAP]`` entries.
    bg, bstamp, bkeys, bties, bitems, bstate : the lazy backward search's arrays.
    state : int64 (N_STATE,), fstate : float64 (N_FSTATE,)
        Search state; ``state[S_STATUS]`` ends as FOUND, EXHAUSTED, LIMIT or GROW (grow the node
        arrays, hash or heap and call again).
    limit : int
        Most expansions in this call.
    terr : None or tuple
        ``None``: the plain search (the code compiled for it has no terrain test). On sloped
        terrain or for the time objective, ``(gx, gy, speed, params, pcs, ppace, ccs,
        shot_pace, min_pace, bix, biy, blen, k_acc, k_dec, s_acc, s_dec, prim_len)``: the
        cells' Horn gradient and terrain speed, the
        :func:`terrapath._core.attitude.weight_at` scalars, ``pcs[k, p, j]`` = (cos, sin) of
        the direction of *travel* at sample ``j`` of primitive ``p`` in bin ``k`` (the yaw, + pi
        in reverse), ``ppace[p]`` the pace floor ``1 / v_curv`` of primitive ``p`` (0 for the
        cost objective), ``ccs[k, p, j]`` the unit direction of the chord arriving at sample
        ``j``, the floors on the shots' arcs and straights, and the segment walk's scratch.
        Every sample pose (its yaw, in its cell) and every chord (its direction, in every cell it
        enters) of a primitive or shot must pass the rule (else the move is dropped); with the
        time objective a primitive costs the chords' integral of ``max(weight, ppace)``
        (seconds per metre x cells) instead of its line integral, before penalties, and no
        chord less than the ramp from rest at the start and (on a shot) to rest at the goal:
        ``k sqrt(s)`` between its distances ``s`` (cells) from the point of rest, with
        ``k_acc = sqrt(2 / (accel x resolution))`` (``k_dec`` with the braking limit), checked
        within ``s_acc`` / ``s_dec`` cells (``top^2 / (2 accel)``, 0 for the cost objective);
        ``prim_len`` is the primitives' arc length (cells), for a node's distance from the start.

    Returns
    -------
    (bkeys, bties, bitems)
        The backward heap arrays (new ones if they grew).
    """
    bkeys, bties, bitems, syaw, scost, sword = _run(
        cost,
        lethal,
        clear,
        pdx,
        pdy,
        pdbin,
        psteer,
        pdir,
        psamp,
        fnh,
        fns,
        fstart,
        fdx,
        fdy,
        fp,
        ip,
        hcost,
        bmask,
        hfield,
        nxs,
        nys,
        nks,
        ngs,
        nfs,
        nhs,
        npar,
        nprim,
        nclosed,
        hkeys,
        hvals,
        keys,
        ties,
        items,
        bg,
        bstamp,
        bkeys,
        bties,
        bitems,
        bstate,
        state,
        fstate,
        limit,
        terr,
    )
    if state[S_BEST] >= 0:
        fstate[F_BEST_H] = nhs[state[S_BEST]]
    if state[S_STATUS] == FOUND and state[S_REACHED] == REACHED_SHOT:
        fstate[F_SHOT_YAW] = syaw
        fstate[F_SHOT_COST] = scost
        fstate[F_SHOT_WORD] = sword
    return bkeys, bties, bitems


@njit(cache=True, nogil=True)
def extract_poses(nxs, nys, nks, npar, nprim, psamp, pdir, node, delta, n_headings):
    """Sampled poses from the start to ``node``: ``(poses (N, 3) cells, dirs (N,) int8)``.

    ``dirs[i]`` is the gear of the motion arriving at sample ``i``; ``dirs[0]`` that of the first
    motion (+1 for a path of one pose).
    """
    S = psamp.shape[2]
    D = _TWO_PI / n_headings
    depth = 0
    p = node
    while npar[p] >= 0:
        depth += 1
        p = npar[p]
    n = 1 + depth * S
    poses = np.empty((n, 3))
    dirs = np.ones(n, dtype=np.int8)
    p = node
    i = n - 1
    while npar[p] >= 0:
        q = npar[p]
        pr = nprim[p]
        kq = nks[q]
        for jj in range(S):
            j = S - 1 - jj
            poses[i, 0] = nxs[q] + psamp[kq, pr, j, 0]
            poses[i, 1] = nys[q] + psamp[kq, pr, j, 1]
            poses[i, 2] = psamp[kq, pr, j, 2]
            dirs[i] = pdir[pr]
            i -= 1
        p = q
    poses[0, 0] = nxs[p]
    poses[0, 1] = nys[p]
    poses[0, 2] = wrap_angle(nks[p] * D + delta)
    if n > 1:
        dirs[0] = dirs[1]
    return poses, dirs


# ============================================================================ smoother
@njit(cache=True, nogil=True, inline="always")
def _menger(ax, ay, bx, by, cx, cy):
    """Unsigned curvature of the circle through three points (0 if two coincide)."""
    abx = bx - ax
    aby = by - ay
    bcx = cx - bx
    bcy = cy - by
    cross = abx * bcy - aby * bcx
    den = math.hypot(abx, aby) * math.hypot(bcx, bcy) * math.hypot(cx - ax, cy - ay)
    if den <= 0.0:
        return 0.0
    return 2.0 * abs(cross) / den


@njit(cache=True, nogil=True)
def _point_yaw(xs, ys, ox, oy, oyaw, i, gear):
    """Yaw of pose ``i``: the original one while the pose and its neighbours are unmoved, else the
    central-difference tangent (turned by pi in reverse gear); the ends keep theirs."""
    n = xs.shape[0]
    if i == 0 or i == n - 1:
        return oyaw[i]
    same = True
    for j in range(i - 1, i + 2):
        if xs[j] != ox[j] or ys[j] != oy[j]:
            same = False
    if same:
        return oyaw[i]
    a = math.atan2(ys[i + 1] - ys[i - 1], xs[i + 1] - xs[i - 1])
    if gear < 0:
        a += math.pi
    return wrap_angle(a)


@njit(cache=True, nogil=True)
def _point_ok(xs, ys, ox, oy, oyaw, i, kmax, ref_k, gear, lethal, fnh, fns, fstart, fdx, fdy):
    """Curvature of the triple centred on ``i`` within bound (or not above its value on entry) and
    footprint free at pose ``i``."""
    n = xs.shape[0]
    if 0 < i < n - 1:
        kk = _menger(xs[i - 1], ys[i - 1], xs[i], ys[i], xs[i + 1], ys[i + 1])
        if kk > max(kmax, ref_k[i]) * (1.0 + 1e-9):
            return False
    yw = _point_yaw(xs, ys, ox, oy, oyaw, i, gear)
    return not footprint_collides(lethal, xs[i], ys[i], yw, fnh, fns, fstart, fdx, fdy)


@njit(cache=True, nogil=True)
def smooth_segment(
    xs,
    ys,
    yaws,
    gear,
    kmax,
    w_smooth,
    w_data,
    rounds,
    iters_per_round,
    tol,
    lethal,
    fnh,
    fns,
    fstart,
    fdx,
    fdy,
):
    """Smooth one same-direction run of poses in place (cells); the two poses at each end stay.

    Parameters
    ----------
    xs, ys, yaws : float64 (n,)
        Poses, cell units and radians; modified in place. The run must be valid on entry: every
        pose footprint-free at its yaw (as the search leaves it).
    gear : int
        +1 forward, -1 reverse (a reversing pose faces against its direction of travel).
    kmax : float
        Curvature bound, 1/cells.
    w_smooth, w_data : float
        Weights of the pull towards the neighbours' midpoint and towards the original point.
    rounds, iters_per_round : int
        Validation rounds, and free Gauss-Seidel iterations per round.
    tol : float
        Stop when a round moves the points by less than this in total (cells).
    lethal, fnh, fns, fstart, fdx, fdy
        Lethal mask and footprint table.

    Notes
    -----
    The end poses and their neighbours keep their positions and the ends their yaws, so the path
    still leaves the start (and reaches the goal and each cusp) with the original heading. On return every pose satisfies: Menger curvature of the triple
    centred on it <= ``max(kmax, its value on entry)`` and footprint free at its (new) yaw, where
    the yaw of a moved pose is its central-difference tangent.

    Returns
    -------
    int
        Rounds run.
    """
    n = xs.shape[0]
    if n < 5:
        return 0
    ox = xs.copy()
    oy = ys.copy()
    oyaw = yaws.copy()
    ref_k = np.zeros(n)
    for i in range(1, n - 1):
        ref_k[i] = _menger(xs[i - 1], ys[i - 1], xs[i], ys[i], xs[i + 1], ys[i + 1])
    good_x = xs.copy()
    good_y = ys.copy()
    bad = np.zeros(n, dtype=np.uint8)
    r = 0
    while r < rounds:
        r += 1
        moved = 0.0
        for _it in range(iters_per_round):
            for i in range(2, n - 2):
                dx = w_data * (ox[i] - xs[i]) + w_smooth * (xs[i - 1] + xs[i + 1] - 2.0 * xs[i])
                dy = w_data * (oy[i] - ys[i]) + w_smooth * (ys[i - 1] + ys[i + 1] - 2.0 * ys[i])
                xs[i] += dx
                ys[i] += dy
                moved += abs(dx) + abs(dy)
        # validate; revert violating points (with the neighbours they depend on) to the last
        # valid round until the whole run is valid: a pose whose neighbourhood is back at valid
        # values is valid again, so this ends. After the first full pass only the poses around
        # reverted ones are checked again.
        for i in range(1, n - 1):
            bad[i] = 1
        while True:
            nbad = 0
            for i in range(1, n - 1):
                if bad[i] == 0:
                    continue
                if _point_ok(
                    xs, ys, ox, oy, oyaw, i, kmax, ref_k, gear, lethal, fnh, fns, fstart, fdx, fdy
                ):
                    bad[i] = 0
                else:
                    bad[i] = 2
                    nbad += 1
            if nbad == 0:
                break
            reverted = 0
            for i in range(1, n - 1):
                if bad[i] == 2:
                    bad[i] = 1
                    for j in range(i - 1, i + 2):
                        if xs[j] != good_x[j] or ys[j] != good_y[j]:
                            xs[j] = good_x[j]
                            ys[j] = good_y[j]
                            reverted += 1
                            # poses whose check reads pose j: j - 1, j, j + 1
                            for t in range(max(j - 1, 1), min(j + 2, n - 1)):
                                if bad[t] == 0:
                                    bad[t] = 1
            if reverted == 0:
                break
        moved = 0.0
        for i in range(n):
            moved += abs(xs[i] - good_x[i]) + abs(ys[i] - good_y[i])
            good_x[i] = xs[i]
            good_y[i] = ys[i]
        if moved < tol:
            break
    for i in range(1, n - 1):
        yaws[i] = _point_yaw(xs, ys, ox, oy, oyaw, i, gear)
    return r
