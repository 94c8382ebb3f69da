"""Counter-based random numbers: Philox words, keying, invariance, statistics.

The contract of :mod:`sphvortex.core.rng` is that the draws of particle ``i`` at
step ``n`` are a function of ``(seed, n, stream, i)`` only. The tests check the
Philox words against numpy bit for bit, the invariance under reordering,
subsetting and thread count, and the first moments of 1e6 draws within
5-sigma bands (all seeds fixed, so the statistical tests are deterministic).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import sphvortex as sv
from sphvortex.core import rng as svrng

U64 = np.uint64
N_STAT = 1_000_000


def numpy_words(counter, key):
    """numpy's Philox4x64-10 block for a 256-bit ``counter`` and 128-bit ``key``.

    numpy increments its counter *before* each block, so start one below.
    """
    c = sum(int(w) << (64 * i) for i, w in enumerate(counter))
    k = int(key[0]) | (int(key[1]) << 64)
    bg = np.random.Philox(counter=(c - 1) % 2**256, key=k)
    return bg.random_raw(4)


COUNTERS = [
    (0, 0, 0, 0),
    (1, 0, 0, 0),
    (5, 7, 11, 13),
    (2**64 - 1, 2**64 - 1, 2**64 - 1, 2**64 - 1),
    (0, 2**63, 1, 0),
    (123456789, 42, 3, 1),
]
KEYS = [(0, 0), (17, 19), (2**64 - 1, 2**64 - 1), (20140101, 0)]


@pytest.mark.parametrize("counter", COUNTERS)
@pytest.mark.parametrize("key", KEYS)
def test_philox_block_matches_numpy_bitwise(counter, key):
    ours = svrng.philox4x64(*(U64(w) for w in counter), U64(key[0]), U64(key[1]))
    assert [int(w) for w in ours] == [int(w) for w in numpy_words(counter, key)]


def test_uniform_is_numpy_philox_with_the_documented_layout():
    # Counter (particle id, step, stream, block), key (seed, 0); uniforms from
    # the top 52 bits of each word, four per block.
    seed, step, stream, ids = 9, 31, 2, np.array([0, 3, 1000, 2**40])
    got = sv.rng.uniform(seed, step, ids, ncols=6, stream=stream)
    for row, pid in enumerate(ids):
        words = np.concatenate([numpy_words((pid, step, stream, b), (seed, 0)) for b in (0, 1)])
        ref = ((words >> U64(12)).astype(np.float64) + 0.5) / 2.0**52
        assert np.array_equal(got[row], ref[:6])


def test_normal_is_box_muller_on_the_first_two_words():
    seed, step, ids = 4, 8, np.arange(50)
    got = sv.rng.normal(seed, step, ids, ncols=3)
    for row, pid in enumerate(ids):
        for b in (0, 1):
            w = numpy_words((pid, step, 0, b), (seed, 0))
            u0, u1 = (((w[:2] >> U64(12)).astype(np.float64) + 0.5) / 2.0**52).tolist()
            r, th = math.sqrt(-2.0 * math.log(u0)), 2.0 * math.pi * u1
            # numba's and the C library's log/cos may differ in the last bit.
            np.testing.assert_allclose(got[row, 2 * b], r * math.cos(th), rtol=1e-14, atol=1e-15)
            if b == 0:
                np.testing.assert_allclose(got[row, 1], r * math.sin(th), rtol=1e-14, atol=1e-15)


# ---- keying and invariance ---------------------------------------------------
@pytest.mark.parametrize("draw", [sv.rng.normal, sv.rng.uniform], ids=["normal", "uniform"])
def test_rows_depend_on_the_particle_id_only(draw):
    rng = np.random.default_rng(0)
    ids = rng.choice(10**9, size=5000, replace=False)
    full = draw(7, 3, ids, ncols=3)
    perm = rng.permutation(ids.size)
    assert np.array_equal(draw(7, 3, ids[perm], ncols=3), full[perm])
    assert np.array_equal(draw(7, 3, ids[:17], ncols=3), full[:17])
    # Columns are blocks of the same counter: more columns extend, never change.
    assert np.array_equal(draw(7, 3, ids, ncols=7)[:, :3], full)


@pytest.mark.parametrize("draw", [sv.rng.normal, sv.rng.uniform], ids=["normal", "uniform"])
def test_draws_do_not_depend_on_thread_count(draw, on_threads):
    ids = np.arange(200_000)
    one, two = (on_threads(n, lambda: draw(11, 5, ids, ncols=2)) for n in (1, 2))
    assert np.array_equal(one, two)


@pytest.mark.parametrize(
    "other", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (2**40, 0, 0), (0, 2**40, 7)], ids=str
)
def test_different_seed_step_or_stream_give_different_streams(other):
    ids = np.arange(20_000)
    a = sv.rng.normal(0, 0, ids, ncols=2, stream=0).ravel()
    seed, step, stream = other
    b = sv.rng.normal(seed, step, ids, ncols=2, stream=stream).ravel()
    assert not np.any(a == b)
    # Uncorrelated: |r| < 5 / sqrt(n) (5 sigma).
    assert abs(np.corrcoef(a, b)[0, 1]) < 5.0 / math.sqrt(a.size)


def test_neighbouring_ids_give_uncorrelated_draws():
    z = sv.rng.normal(3, 0, np.arange(N_STAT // 2), ncols=2)
    n = z.shape[0] - 1
    assert abs(np.mean(z[:-1, 0] * z[1:, 0])) < 5.0 / math.sqrt(n)  # id i vs i + 1
    assert abs(np.mean(z[:, 0] * z[:, 1])) < 5.0 / math.sqrt(n)  # the Box–Muller pair


def test_sample_seed_generators_are_keyed_by_seed_and_stream():
    a = sv.rng.sample_seed(5, 0).random(8)
    assert np.array_equal(a, sv.rng.sample_seed(5, 0).random(8))
    assert not np.any(a == sv.rng.sample_seed(5, 1).random(8))
    assert not np.any(a == sv.rng.sample_seed(6, 0).random(8))


@pytest.mark.parametrize("bad", [{"seed": -1}, {"step": -2}, {"stream": -3}, {"ids": [0, -1]}])
def test_negative_keys_are_rejected(bad):
    args = {"seed": 0, "step": 0, "ids": [0, 1], "stream": 0, **bad}
    with pytest.raises(ValueError, match=">= 0"):
        sv.rng.normal(args["seed"], args["step"], args["ids"], stream=args["stream"])


# ---- statistics (1e6 draws, 5-sigma bands) -------------------------------------
def test_normal_moments_within_five_sigma():
    z = sv.rng.normal(2014, 17, np.arange(N_STAT // 2), ncols=2).ravel()
    n = z.size
    # Standard errors of the sample mean, variance and fourth moment of N(0, 1):
    # 1/sqrt(n), sqrt(2/n), sqrt((105 - 9)/n).
    assert abs(z.mean()) < 5.0 / math.sqrt(n)
    assert abs(z.var() - 1.0) < 5.0 * math.sqrt(2.0 / n)
    assert abs(np.mean(z**4) - 3.0) < 5.0 * math.sqrt(96.0 / n)
    assert abs(np.mean(z**3)) < 5.0 * math.sqrt(15.0 / n)


def test_uniform_moments_and_range():
    u = sv.rng.uniform(2014, 17, np.arange(N_STAT // 4), ncols=4).ravel()
    n = u.size
    assert 0.0 < u.min() and u.max() < 1.0
    # Mean 1/2 (sd 1/sqrt(12 n)), variance 1/12 (sd sqrt(1/180 n)).
    assert abs(u.mean() - 0.5) < 5.0 / math.sqrt(12.0 * n)
    assert abs(u.var() - 1.0 / 12.0) < 5.0 * math.sqrt(1.0 / (180.0 * n))
    # Equal-width bins: each count within 5 sigma of n/20.
    counts = np.bincount((u * 20).astype(int), minlength=20)
    p = 1.0 / 20
    assert counts.size == 20
    assert np.all(np.abs(counts - n * p) < 5.0 * math.sqrt(n * p * (1 - p)))


def test_unit_interval_is_open_for_extreme_words():
    # The extreme words occur with probability 2^-53 per draw: test them directly.
    top = svrng._unit(U64(2**64 - 1))
    bottom = svrng._unit(U64(0))
    assert 0.0 < bottom and top < 1.0
