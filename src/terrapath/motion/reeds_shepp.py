"""Reeds-Shepp shortest paths: curvature-bounded curves driven forwards and in reverse.

J. A. Reeds and L. A. Shepp, "Optimal paths for a car that goes both forwards and backwards",
Pacific Journal of Mathematics 145(2) (1990). The shortest path is one of 48 words over the
families CSC, CCC, CCCC, CCSC and CCSCC; the 12 base formulas of the paper (8.1-8.11, with the two
known misprints corrected as in OMPL's ``ReedsSheppStateSpace`` and S. M. LaValle, *Planning
Algorithms*, 2006, section 15.3) give the words that start with a forward left arc, and the time
flip, reflection and backwards transforms give the rest. The computation is the numba kernel
:func:`terrapath._core.curves.rs_shortest` (also used by Hybrid A*); this module validates input
and wraps the result.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._core import curves
from ..config import check_positive
from .dubins import Pose, parse_pose

__all__ = ["ReedsSheppPath", "reeds_shepp_distance", "reeds_shepp_path"]

_LETTER = {1: "L", 0: "S", -1: "R"}


@dataclass(frozen=True)
class ReedsSheppPath:
    """A shortest path of bounded curvature with forward and reverse driving.

    Attributes
    ----------
    start, goal : (float, float, float)
        Poses ``(x, y, yaw)``, metres and radians; yaw is the vehicle's heading (also in reverse).
    radius_m : float
        Minimum turning radius, metres.
    segments : tuple of str
        Segment types, ``"L"`` (left arc), ``"S"`` (straight), ``"R"`` (right arc), 3 to 5 of them.
    lengths_m : tuple of float
        Signed length of each segment, metres: negative is driven in reverse. A segment may have
        length 0 (a degenerate word).
    length_m : float
        Total length (sum of the absolute lengths), metres.
    """

    start: Pose
    goal: Pose
    radius_m: float
    segments: tuple[str, ...]
    lengths_m: tuple[float, ...]
    length_m: float

    @property
    def word(self) -> str:
        """The word with gears, e.g. ``"L+R-L+"`` (``+`` forward, ``-`` reverse)."""
        gears = [0 if s == 0.0 else (1 if s > 0 else -1) for s in self.lengths_m]
        # a zero-length segment takes the gear of its neighbour (before it, else after it)
        for i in [*range(len(gears)), *reversed(range(len(gears)))]:
            if gears[i] == 0:
                j = i - 1 if i > 0 and gears[i - 1] != 0 else i + 1
                if j < len(gears):
                    gears[i] = gears[j]
        return "".join(
            f"{k}{'-' if g < 0 else '+'}" for k, g in zip(self.segments, gears, strict=True)
        )

    @property
    def n_cusps(self) -> int:
        """Number of changes of driving direction along the path."""
        gears = [1 if s > 0 else -1 for s in self.lengths_m if s != 0.0]
        return sum(1 for a, b in itertools.pairwise(gears) if a != b)

    def sample(self, step_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Poses and gears along the path, at most ``step_m`` apart along it.

        Each segment is cut into equal pieces, so segment junctions and cusps are samples.

        Returns
        -------
        poses : ndarray, shape (N, 3)
            ``(x, y, yaw)``: metres, radians in ``[-pi, pi)``; first ``start``, last ``goal``.
        directions : ndarray of int8, shape (N,)
            +1 forward, -1 reverse: the gear of the motion arriving at each sample
            (``directions[0]`` is the first motion's gear). A cusp is a sample ``i`` where
            ``directions[i + 1] != directions[i]``; the vehicle stops there and changes gear.
        """
        step = check_positive("step_m", step_m)
        kinds = np.array([{"L": 1, "S": 0, "R": -1}[k] for k in self.segments], dtype=np.int64)
        lengths = np.array(self.lengths_m) / self.radius_m
        return curves.sample_segments(*self.start, kinds, lengths, self.radius_m, step)


def reeds_shepp_path(
    start: Sequence[float], goal: Sequence[float], radius: float
) -> ReedsSheppPath:
    """The shortest Reeds-Shepp path from ``start`` to ``goal``.

    Parameters
    ----------
    start, goal : (x, y, yaw)
        Poses in metres and radians.
    radius : float
        Minimum turning radius in metres (> 0), e.g. ``Vehicle.min_turn_radius``.

    Examples
    --------
    >>> p = reeds_shepp_path((0.0, 0.0, 0.0), (-3.0, 0.0, 0.0), 2.0)
    >>> p.word, round(p.length_m, 9)
    ('L-S-L-', 3.0)
    """
    s = parse_pose("start", start)
    g = parse_pose("goal", goal)
    r = check_positive("radius", radius)
    pat, l0, l1, l2, l3, l4, _ = curves.rs_shortest(*s, *g, r)
    n = int(curves.RS_NSEG[pat])
    kinds = curves.RS_TYPES[pat, :n]
    lengths = tuple(float(v) * r for v in (l0, l1, l2, l3, l4)[:n])
    return ReedsSheppPath(
        start=(s[0], s[1], float(curves.wrap_angle(s[2]))),
        goal=(g[0], g[1], float(curves.wrap_angle(g[2]))),
        radius_m=r,
        segments=tuple(_LETTER[int(k)] for k in kinds),
        lengths_m=lengths,
        length_m=math.fsum(abs(v) for v in lengths),
    )


def reeds_shepp_distance(start: Sequence[float], goal: Sequence[float], radius: float) -> float:
    """Length in metres of the shortest Reeds-Shepp path (see :func:`reeds_shepp_path`)."""
    s = parse_pose("start", start)
    g = parse_pose("goal", goal)
    r = check_positive("radius", radius)
    return float(curves.rs_distance(*s, *g, r))
