"""Exactly rounded sums (core/exact_sum.py): equal to math.fsum, whatever the order or split."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sphvortex.core.exact_sum import _SHORT, exact_sum, exact_sums, fsum, limbs, total

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@settings(max_examples=300, deadline=None)
@given(st.lists(finite, max_size=60), st.integers(0, 60), st.randoms())
def test_exact_sum_is_fsum_for_any_order_and_split(xs, cut, rnd):
    try:
        ref = math.fsum(xs)
    except OverflowError:  # the exact sum itself exceeds the doubles
        return
    assert exact_sum(np.array(xs)) == ref
    shuffled = list(xs)
    rnd.shuffle(shuffled)
    k = min(cut, len(shuffled))
    parts = [limbs(np.array(shuffled[:k])), limbs(np.array(shuffled[k:]))]
    assert total(parts) == ref


def test_cancellation_and_subnormals_are_exact():
    tiny = 5e-324
    x = np.array([1e308, tiny, -1e308, 3 * tiny, 1.0, -1.0])
    assert exact_sum(x) == 4 * tiny  # naive summation gives 0 or 1e292-scale garbage
    rng = np.random.default_rng(1)
    v = rng.standard_normal(50_000) * 10.0 ** rng.integers(-200, 200, 50_000)
    assert exact_sum(v) == math.fsum(v)
    assert exact_sums(np.vstack([v, -v, 0.5 * v])) == [
        math.fsum(v),
        math.fsum(-v),
        math.fsum(0.5 * v),
    ]


def test_non_finite_values_follow_ieee():
    assert math.isnan(exact_sum([1.0, np.nan]))
    assert exact_sum([1.0, np.inf]) == np.inf
    assert math.isnan(exact_sum([np.inf, -np.inf]))
    assert exact_sum([]) == 0.0


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 3 * _SHORT), st.integers(-300, 300), st.integers(0, 2**32 - 1))
def test_fsum_is_math_fsum_to_the_bit_on_both_sides_of_the_short_cut(n, scale, seed):
    # the short path is math.fsum itself, the long one the accumulator: the same number
    v = np.random.default_rng(seed).standard_normal(n) * 10.0**scale
    try:
        ref = math.fsum(v)
    except OverflowError:
        return
    got = fsum(v)
    assert got == ref and math.copysign(1.0, got) == math.copysign(1.0, ref)


def test_fsum_rounds_where_math_fsum_raises():
    # math.fsum overflows in an intermediate sum; the exact sum is representable
    assert fsum([1e308, 1e308, -1e308]) == 1e308
    assert math.isnan(fsum([math.inf, -math.inf]))
    assert fsum(np.full(2 * _SHORT, 0.1)) == math.fsum([0.1] * (2 * _SHORT))
