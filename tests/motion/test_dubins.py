"""Dubins shortest paths: OMPL's distances, closed-form cases and the sampled curve's geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terrapath._core import curves
from terrapath.errors import InvalidParameter
from terrapath.motion.dubins import dubins_distance, dubins_path

RADII = (0.5, 1.0, 2.1, 5.0)


def random_pairs(rng: np.random.Generator, n: int, radius: float) -> np.ndarray:
    """Pose pairs (x0, y0, th0, x1, y1, th1): far apart, and one in four within a few radii."""
    p = rng.uniform(-15.0, 15.0, (n, 6))
    p[:, 2] = rng.uniform(-math.pi, math.pi, n)
    p[:, 5] = rng.uniform(-math.pi, math.pi, n)
    near = rng.random(n) < 0.25
    p[near, 3:5] = p[near, 0:2] + rng.uniform(-2.0, 2.0, (int(near.sum()), 2)) * radius
    return p


def check_sampled_geometry(poses, dirs, start, goal, radius, step, length):
    """Shared invariants of a sampled Dubins/Reeds-Shepp path."""
    assert np.allclose(poses[0, :2], start[:2], atol=1e-9, rtol=0)
    assert abs(curves.wrap_angle(poses[0, 2] - start[2])) < 1e-9
    # The solvers snap angles within 1e-10 rad of a word's boundary, so a goal a nanometre off the
    # start (a degenerate word) may end up to a few nanometres away: 1e-8 m, not 1e-9 m.
    assert np.allclose(poses[-1, :2], goal[:2], atol=1e-8, rtol=0)
    assert abs(curves.wrap_angle(poses[-1, 2] - goal[2])) < 1e-9
    assert np.all((poses[:, 2] >= -math.pi) & (poses[:, 2] < math.pi))
    d = np.diff(poses[:, :2], axis=0)
    chord = np.hypot(d[:, 0], d[:, 1])
    assert np.all(chord <= step * (1 + 1e-12) + 1e-12)
    dyaw = np.array(
        [curves.wrap_angle(b - a) for a, b in zip(poses[:-1, 2], poses[1:, 2], strict=True)]
    )
    moving = chord > 1e-9
    # discrete curvature: heading change per chord never above 1/R (a chord is shorter than its
    # arc, so an arc of exactly 1/R reads 1/R * (1 + phi^2/24), phi <= step/R)
    phi = step / radius
    assert np.all(np.abs(dyaw[moving]) / chord[moving] <= (1.0 + phi * phi / 20.0) / radius + 1e-12)
    # exact arcs and lines: each chord points along the mean heading (forward) or against it
    mean = poses[:-1, 2] + 0.5 * dyaw
    travel = np.where(dirs[1:] > 0, mean, mean + math.pi)
    err = np.array(
        [
            abs(curves.wrap_angle(a - b))
            for a, b in zip(np.arctan2(d[:, 1], d[:, 0])[moving], travel[moving], strict=True)
        ]
    )
    assert np.all(err < 1e-6)
    # the chords add up to the length (arcs are a little longer than their chords)
    assert chord.sum() <= length + 1e-9
    assert chord.sum() >= length * (1.0 - phi * phi / 20.0) - 1e-9


# ------------------------------------------------------------------------------ OMPL oracle
def test_distance_matches_ompl():
    ob = pytest.importorskip(
        "ompl.base", reason="ompl (PyPI wheels) is not installed: pip install ompl"
    )
    rng = np.random.default_rng(42)
    for radius in RADII:
        space = ob.DubinsStateSpace(radius)
        a, b = space.allocState(), space.allocState()
        for p in random_pairs(rng, 300, radius):
            a.setXY(p[0], p[1])
            a.setYaw(p[2])
            b.setXY(p[3], p[4])
            b.setYaw(p[5])
            ref = space.distance(a, b)
            got = dubins_distance(p[:3], p[3:], radius)
            assert got == pytest.approx(ref, rel=1e-6, abs=1e-9), (radius, p)


# ------------------------------------------------------------------------------ closed forms
@pytest.mark.parametrize("radius", RADII)
def test_closed_form_cases(radius):
    # straight ahead: a line
    assert dubins_distance(
        (1, 2, 0.3), (1 + 7 * math.cos(0.3), 2 + 7 * math.sin(0.3), 0.3), radius
    ) == pytest.approx(7)
    # half a turning circle to the left, and to the right
    assert dubins_distance((0, 0, 0), (0, 2 * radius, math.pi), radius) == pytest.approx(
        math.pi * radius
    )
    assert dubins_distance((0, 0, 0), (0, -2 * radius, math.pi), radius) == pytest.approx(
        math.pi * radius
    )
    # quarter turn
    p = dubins_path((0, 0, 0), (radius, radius, math.pi / 2), radius)
    assert p.length_m == pytest.approx(math.pi * radius / 2)
    assert p.word in ("LSL", "LSR", "LRL")
    # same pose: length 0
    assert dubins_distance((3, 4, 1), (3, 4, 1 + 2 * math.pi), radius) == pytest.approx(
        0.0, abs=1e-12
    )
    # a point straight behind with the same heading: a forward car must loop (> 2 pi R - ...)
    assert dubins_distance((0, 0, 0), (-1e-3, 0, 0), radius) > 2 * math.pi * radius - 1e-2


def test_distance_bounds_and_consistency():
    rng = np.random.default_rng(7)
    for radius in RADII:
        for p in random_pairs(rng, 100, radius):
            path = dubins_path(p[:3], p[3:], radius)
            d = dubins_distance(p[:3], p[3:], radius)
            assert path.length_m == pytest.approx(d, rel=1e-12, abs=1e-12)
            assert sum(path.lengths_m) == pytest.approx(d, rel=1e-12, abs=1e-12)
            assert all(v >= 0 for v in path.lengths_m)
            assert path.word in curves.DUBINS_WORDS
            assert d >= math.hypot(p[3] - p[0], p[4] - p[1]) - 1e-9
            # a shortest path for a larger radius is never shorter (its set of paths is smaller)
            assert dubins_distance(p[:3], p[3:], radius * 1.5) >= d - 1e-9


# ------------------------------------------------------------------------------ sampling
@settings(max_examples=60, deadline=None)
@given(
    st.tuples(*[st.floats(-20, 20)] * 2, st.floats(-math.pi, math.pi)),
    st.tuples(*[st.floats(-20, 20)] * 2, st.floats(-math.pi, math.pi)),
    st.sampled_from(RADII),
    st.sampled_from((0.05, 0.3, 1.0)),
)
def test_sample_geometry(start, goal, radius, step):
    path = dubins_path(start, goal, radius)
    poses = path.sample(step)
    dirs = np.ones(len(poses), dtype=np.int8)
    check_sampled_geometry(poses, dirs, start, goal, radius, step, path.length_m)


def test_kernel_sample_matches_public_path():
    poses, length = curves.dubins_sample(0.0, 0.0, 0.0, 5.0, -3.0, 2.0, 2.1, 0.2)
    path = dubins_path((0, 0, 0), (5, -3, 2), 2.1)
    assert length == pytest.approx(path.length_m)
    assert np.allclose(poses, path.sample(0.2))


def test_word_examples():
    assert dubins_path((0, 0, 0), (10, 10, 0), 1.0).word == "LSR"
    assert dubins_path((0, 0, 0), (10, -10, 0), 1.0).word == "RSL"
    assert dubins_path((0, 0, math.pi / 2), (10, 0, -math.pi / 2), 1.0).word == "RSR"
    # goal close and turned around: a CCC word
    assert dubins_path((0, 0, 0), (0.5, 0.0, math.pi), 1.0).word in ("LRL", "RLR")


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"start": (0, 0, 0), "goal": (1, 1, 0), "radius": 0.0}, "radius"),
        ({"start": (0, 0, 0), "goal": (1, 1, 0), "radius": -2.0}, "radius"),
        ({"start": (0, 0), "goal": (1, 1, 0), "radius": 1.0}, "start"),
        ({"start": (0, 0, 0), "goal": (1, math.nan, 0), "radius": 1.0}, "goal[1]"),
    ],
)
def test_bad_input(kwargs, field):
    with pytest.raises(InvalidParameter, match=field.replace("[", r"\[").replace("]", r"\]")):
        dubins_path(**kwargs)
    with pytest.raises(InvalidParameter):
        dubins_path((0, 0, 0), (1, 1, 0), 1.0).sample(0.0)
