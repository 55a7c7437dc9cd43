"""Reeds-Shepp shortest paths: OMPL's distances, bounds, and the sampled curve with its cusps."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_dubins import RADII, check_sampled_geometry, random_pairs

from terrapath._core import curves
from terrapath.errors import InvalidParameter
from terrapath.motion.dubins import dubins_distance
from terrapath.motion.reeds_shepp import reeds_shepp_distance, reeds_shepp_path


def test_distance_matches_ompl():
    ob = pytest.importorskip(
        "ompl.base", reason="ompl (PyPI wheels) is not installed: pip install ompl"
    )
    rng = np.random.default_rng(4242)
    for radius in RADII:
        space = ob.ReedsSheppStateSpace(radius)
        a, b = space.allocState(), space.allocState()
        for p in random_pairs(rng, 300, radius):
            a.setXY(p[0], p[1])
            a.setYaw(p[2])
            b.setXY(p[3], p[4])
            b.setYaw(p[5])
            ref = space.distance(a, b)
            got = reeds_shepp_distance(p[:3], p[3:], radius)
            assert got == pytest.approx(ref, rel=1e-6, abs=1e-9), (radius, p)


@pytest.mark.parametrize("radius", RADII)
def test_closed_form_cases(radius):
    # straight ahead and straight back
    assert reeds_shepp_distance((0, 0, 0), (4, 0, 0), radius) == pytest.approx(4)
    p = reeds_shepp_path((0, 0, 0), (-4, 0, 0), radius)
    assert p.length_m == pytest.approx(4)
    assert all(v <= 0 for v in p.lengths_m)
    # a quarter turn, forward or reversing into it
    assert reeds_shepp_distance((0, 0, 0), (radius, radius, math.pi / 2), radius) == pytest.approx(
        math.pi * radius / 2
    )
    assert reeds_shepp_distance(
        (0, 0, 0), (-radius, radius, -math.pi / 2), radius
    ) == pytest.approx(math.pi * radius / 2)
    assert reeds_shepp_distance((1, 1, 1), (1, 1, 1), radius) == pytest.approx(0.0, abs=1e-12)


def test_bounds_symmetry_and_consistency():
    rng = np.random.default_rng(11)
    for radius in RADII:
        for p in random_pairs(rng, 100, radius):
            a, b = p[:3], p[3:]
            d = reeds_shepp_distance(a, b, radius)
            path = reeds_shepp_path(a, b, radius)
            assert path.length_m == pytest.approx(d, rel=1e-12, abs=1e-12)
            assert sum(abs(v) for v in path.lengths_m) == pytest.approx(d, rel=1e-12, abs=1e-12)
            assert 3 <= len(path.segments) <= 5
            assert (
                math.hypot(b[0] - a[0], b[1] - a[1]) - 1e-9
                <= d
                <= dubins_distance(a, b, radius) + 1e-9
            )
            # reversibility: the path back is the same path driven backwards
            assert reeds_shepp_distance(b, a, radius) == pytest.approx(d, rel=1e-9, abs=1e-9)


@settings(max_examples=80, deadline=None)
@given(
    st.tuples(*[st.floats(-10, 10)] * 2, st.floats(-math.pi, math.pi)),
    st.tuples(*[st.floats(-10, 10)] * 2, st.floats(-math.pi, math.pi)),
    st.sampled_from(RADII),
    st.sampled_from((0.05, 0.3, 1.0)),
)
def test_sample_geometry_and_cusps(start, goal, radius, step):
    path = reeds_shepp_path(start, goal, radius)
    poses, dirs = path.sample(step)
    assert set(np.unique(dirs).tolist()) <= {-1, 1}
    check_sampled_geometry(poses, dirs, start, goal, radius, step, path.length_m)
    # cusps: where the gear flips, matching the word's sign changes
    assert int((np.diff(dirs.astype(int)) != 0).sum()) == path.n_cusps
    first = next((v for v in path.lengths_m if v != 0.0), 1.0)
    assert dirs[0] == (1 if first > 0 else -1)


def test_cusp_is_a_sample():
    # parallel parking: sideways by one radius needs reversing
    path = reeds_shepp_path((0, 0, 0), (0, 1.0, 0), 1.0)
    assert path.n_cusps >= 1
    poses, dirs = path.sample(0.1)
    cusp = np.flatnonzero(np.diff(dirs.astype(int)) != 0)
    assert len(cusp) == path.n_cusps
    # sample i with dirs[i] != dirs[i + 1] is the cusp: the end of the first gear's segments
    x, y, th = 0.0, 0.0, 0.0
    kinds = {"L": 1, "S": 0, "R": -1}
    for k, s in zip(path.segments, path.lengths_m, strict=True):
        if s != 0.0 and np.sign(s) != dirs[0]:
            break
        x, y, th = curves.segment_end(x, y, th, kinds[k], s / path.radius_m, path.radius_m)
    assert np.allclose(poses[cusp[0], :2], (x, y), atol=1e-9, rtol=0)
    assert abs(curves.wrap_angle(poses[cusp[0], 2] - th)) < 1e-9
    assert dirs[cusp[0]] == dirs[0] and dirs[cusp[0] + 1] == -dirs[0]


def test_word_string():
    assert reeds_shepp_path((0, 0, 0), (-3, 0, 0), 2.0).word == "L-S-L-"
    assert reeds_shepp_path((0, 0, 0), (3, 0, 0), 2.0).word == "L+S+L+"


def test_bad_input():
    with pytest.raises(InvalidParameter, match="radius"):
        reeds_shepp_path((0, 0, 0), (1, 1, 0), 0.0)
    with pytest.raises(InvalidParameter, match="start"):
        reeds_shepp_distance((0, 0, 0, 0), (1, 1, 0), 1.0)
    with pytest.raises(InvalidParameter, match="step_m"):
        reeds_shepp_path((0, 0, 0), (1, 1, 0), 1.0).sample(-1.0)


_NOJIT_SCRIPT = """
import numpy as np
from terrapath._core import curves as C
rng = np.random.default_rng(3)
out = []
for p in rng.uniform(-5, 5, (40, 6)):
    out.append(C.dubins_distance(*p, 1.3))
    out.append(C.rs_distance(*p, 1.3))
    out.append(C.rs_sample(*p, 1.3, 0.25)[0][-1].sum())
    out.append(sum(C.bicycle_step(p[0], p[1], p[2], 0.3, p[3], 0.87)))
print(repr(out))
"""


def test_kernels_without_jit():
    """The kernels give the same numbers as plain Python (NUMBA_DISABLE_JIT=1)."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    res = subprocess.run(
        [sys.executable, "-c", _NOJIT_SCRIPT], env=env, capture_output=True, text=True, check=True
    )
    plain = np.array(eval(res.stdout))
    rng = np.random.default_rng(3)
    jit = []
    for p in rng.uniform(-5, 5, (40, 6)):
        jit.append(curves.dubins_distance(*p, 1.3))
        jit.append(curves.rs_distance(*p, 1.3))
        jit.append(curves.rs_sample(*p, 1.3, 0.25)[0][-1].sum())
        jit.append(sum(curves.bicycle_step(p[0], p[1], p[2], 0.3, p[3], 0.87)))
    assert np.allclose(plain, np.array(jit), rtol=1e-12, atol=1e-12)
