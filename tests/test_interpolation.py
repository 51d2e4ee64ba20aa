"""interp_scalar and interp_scalar_pair against numpy.interp: the same doubles, bit for bit."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from reachpark.interpolation import interp_scalar, interp_scalar_pair

finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or np.float64(a).tobytes() == np.float64(b).tobytes()


@given(
    st.lists(finite, min_size=1, max_size=30),
    st.lists(finite, min_size=30, max_size=30),
    st.lists(finite, min_size=1, max_size=10),
)
def test_bit_identical_to_numpy(xs, fs, queries):
    xp = sorted(xs)  # non-decreasing, duplicates allowed
    fp = fs[: len(xp)]
    # query inside, outside, and exactly at the samples
    for x in [*queries, *xp, xp[0] - 1.0, xp[-1] + 1.0]:
        want = float(np.interp(x, np.array(xp), np.array(fp)))
        assert _same(interp_scalar(x, xp, fp), want), (x, xp, fp)


def test_closed_form_and_ends():
    xp, fp = [0.0, 1.0, 3.0], [1.0, 3.0, -1.0]
    assert interp_scalar(0.5, xp, fp) == 2.0
    assert interp_scalar(2.0, xp, fp) == 1.0
    assert interp_scalar(-5.0, xp, fp) == 1.0
    assert interp_scalar(7.0, xp, fp) == -1.0
    assert interp_scalar(3.0, xp, fp) == -1.0


def test_duplicate_samples_take_the_last_one():
    # a repeated position: numpy (and interp_scalar) use the later value from there
    xp, fp = [0.0, 1.0, 1.0, 2.0], [0.0, 1.0, 5.0, 7.0]
    for x in (1.0, 1.5):
        assert interp_scalar(x, xp, fp) == float(np.interp(x, xp, fp))
    assert interp_scalar(1.5, xp, fp) == 6.0


def test_non_finite_values():
    inf = math.inf
    xp = [0.0, 1.0, 2.0]
    for fp in ([inf, inf, 0.0], [0.0, inf, 1.0], [-inf, inf, 0.0]):
        for x in (0.0, 0.5, 1.0, 1.5, 2.0):
            assert _same(interp_scalar(x, xp, fp), float(np.interp(x, xp, fp))), (x, fp)
    assert math.isnan(interp_scalar(math.nan, xp, [0.0, 1.0, 2.0]))


@given(
    st.lists(finite, min_size=1, max_size=30),
    st.lists(finite, min_size=30, max_size=30),
    st.lists(finite, min_size=30, max_size=30),
    st.lists(finite, min_size=1, max_size=10),
)
def test_pair_is_two_numpy_calls(xs, fa, fb, queries):
    xp = sorted(xs)
    fa, fb = fa[: len(xp)], fb[: len(xp)]
    for x in [*queries, *xp, xp[0] - 1.0, xp[-1] + 1.0]:
        a, b = interp_scalar_pair(x, xp, fa, fb)
        assert _same(a, float(np.interp(x, np.array(xp), np.array(fa)))), (x, xp, fa)
        assert _same(b, float(np.interp(x, np.array(xp), np.array(fb)))), (x, xp, fb)


def test_pair_non_finite_values_and_nan_query():
    inf = math.inf
    xp = [0.0, 1.0, 2.0]
    for fp in ([inf, inf, 0.0], [0.0, inf, 1.0], [-inf, inf, 0.0]):
        for x in (0.0, 0.5, 1.0, 1.5, 2.0):
            a, b = interp_scalar_pair(x, xp, fp, [1.0, 2.0, 4.0])
            assert _same(a, float(np.interp(x, xp, fp))), (x, fp)
            assert b == float(np.interp(x, xp, [1.0, 2.0, 4.0]))
    assert all(math.isnan(v) for v in interp_scalar_pair(math.nan, xp, xp, xp))
