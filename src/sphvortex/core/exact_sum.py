r"""Exactly rounded sums of float64 arrays that split across ranks without changing a bit.

A floating-point sum depends on the order of its terms; a run split over
ranks adds its particles in another order than the serial run. This module
adds exactly instead: every finite double is :math:`M\,2^{E}` with integer
:math:`|M| < 2^{53}` and :math:`-1074 \le E \le 971`, so the sum of any set
of doubles is an integer multiple of :math:`2^{-1074}`. Each term's
:math:`M` is added into a fixed-point accumulator of 32-bit limbs (a Kulisch
accumulator, here 70 signed int64 limbs from :math:`2^{-1138}`, which absorb
:math:`2^{30}` terms before they could overflow); accumulators of several parts add limb by limb,
exactly; the total is rounded to the nearest double once, at the end
(Python's integer division is correctly rounded). The result is the exactly
rounded sum (as :func:`math.fsum`), whatever the order or the split:

.. math:: \mathrm{fl}\Big(\sum_i x_i\Big) = \mathrm{fl}\Big(\sum_r \sum_{i \in r} x_i\Big).

NaN and infinities bypass the accumulator and give the IEEE result.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

__all__ = ["exact_sum", "exact_sums", "fsum", "limbs", "total"]

# bit 0 of the accumulator weighs 2^-_OFFSET: 64 bits below the smallest
# subnormal, so that the mantissa of any double starts at a position >= 0
_OFFSET = 1074 + 64
_LIMBS = 70  # bit positions up to 2^1024 plus the 84 bits a shifted mantissa spans
# below this many terms math.fsum is faster than a call into the accumulator (it is
# 10x slower at 45k terms: 3 ms, a fifth of a vortex-method diagnostics row)
_SHORT = 256


@nb.njit(cache=True)
def _accumulate(v, acc):
    """Add every finite value of ``v`` into ``acc``; returns the sum of the others."""
    rest = 0.0
    for x in v:
        if x == 0.0:
            continue
        if not math.isfinite(x):
            rest += x
            continue
        m, e = math.frexp(x)
        big = np.int64(abs(m) * 9007199254740992.0)  # |m| 2^53, exact
        b = e - 53 + 1138  # bit position of big's lowest bit (_OFFSET = 1138)
        limb = b >> 5
        r = b & 31
        lo = (big & 0xFFFFFFFF) << r
        hi = (big >> 32) << r
        s = np.int64(1) if m > 0.0 else np.int64(-1)
        acc[limb] += s * (lo & 0xFFFFFFFF)
        acc[limb + 1] += s * ((lo >> 32) + (hi & 0xFFFFFFFF))
        acc[limb + 2] += s * (hi >> 32)
    return rest


def limbs(values) -> tuple[np.ndarray, float]:
    """The accumulator of ``values`` (flattened) and the sum of their non-finite ones."""
    v = np.ascontiguousarray(values, dtype=np.float64).ravel()
    acc = np.zeros(_LIMBS, dtype=np.int64)
    rest = _accumulate(v, acc)
    return acc, float(rest)


def total(parts) -> float:
    """The correctly rounded sum of accumulators ``parts`` (from :func:`limbs`)."""
    parts = list(parts)
    rests = [r for _, r in parts if r != 0.0]
    if rests:
        return float(sum(rests))  # NaN or inf: IEEE arithmetic decides
    n = 0
    for acc, _ in parts:
        for k in range(_LIMBS - 1, -1, -1):
            n += int(acc[k]) << (32 * k)
    try:
        return float(n / (1 << _OFFSET))
    except OverflowError:  # beyond the doubles: what IEEE addition would give
        return math.copysign(math.inf, n)


def exact_sum(values, comm=None) -> float:
    """Exactly rounded sum of ``values``; with ``comm``, of every rank's ``values``."""
    part = limbs(values)
    if comm is None or comm.size == 1:
        return total([part])
    return total(comm.allgather(part))


def fsum(values) -> float:
    r"""The exactly rounded sum of ``values`` (flattened), the number :func:`math.fsum` gives.

    Both round the exact sum :math:`\sum_i x_i` once, to nearest even, so the
    result is the same to the bit; long arrays go through the accumulator,
    which is about 10 times faster than :func:`math.fsum` at 45k terms. Where
    :func:`math.fsum` would raise (an intermediate overflow, or ``inf - inf``)
    the result is the correctly rounded one, or NaN.
    """
    v = np.ascontiguousarray(values, dtype=np.float64).ravel()
    if v.size < _SHORT:
        try:
            return math.fsum(v)
        except (OverflowError, ValueError):
            pass
    return exact_sum(v)


def exact_sums(columns, comm=None) -> list[float]:
    """:func:`exact_sum` of each row of a 2D array (or each array of a list), one exchange."""
    parts = [limbs(c) for c in columns]
    if comm is None or comm.size == 1:
        return [total([p]) for p in parts]
    every = comm.allgather(parts)
    return [total([rank[j] for rank in every]) for j in range(len(parts))]
