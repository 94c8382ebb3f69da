r"""Counter-based random numbers keyed by (seed, step, particle id).

The generator is Philox4x64-10 (Salmon et al. 2011), the same bit generator
as :class:`numpy.random.Philox`; ``tests/test_rng.py`` checks the words
against numpy's bit for bit. numpy draws one stream at a time, whereas a
particle method needs the draw of particle ``i`` at step ``n`` to depend on
``(seed, n, i)`` only, whatever the thread count, rank count or array order.
So the counter is laid out as ``(particle id, step, stream, block)`` and the
key as ``(seed, 0)``, and every block is computed independently here, in
parallel over particles.
"""

from __future__ import annotations

import numba as nb
import numpy as np

_M0 = np.uint64(0xD2E7470EE14C6C93)
_M1 = np.uint64(0xCA5A826395121157)
_W0 = np.uint64(0x9E3779B97F4A7C15)
_W1 = np.uint64(0xBB67AE8584CAA73B)
_MASK32 = np.uint64(0xFFFFFFFF)
_S32 = np.uint64(32)


@nb.njit(cache=True, inline="always")
def _mulhilo(a, b):
    """High and low 64-bit words of the 128-bit product ``a * b``."""
    lo = a * b
    a_lo = a & _MASK32
    a_hi = a >> _S32
    b_lo = b & _MASK32
    b_hi = b >> _S32
    t = a_lo * b_lo
    u = a_hi * b_lo + (t >> _S32)
    v = a_lo * b_hi + (u & _MASK32)
    hi = a_hi * b_hi + (u >> _S32) + (v >> _S32)
    return hi, lo


@nb.njit(cache=True)
def philox4x64(c0, c1, c2, c3, k0, k1):
    """One Philox4x64-10 block: four 64-bit words for counter ``c`` and key ``k``."""
    for r in range(10):
        if r > 0:
            k0 = k0 + _W0
            k1 = k1 + _W1
        hi0, lo0 = _mulhilo(_M0, c0)
        hi1, lo1 = _mulhilo(_M1, c2)
        c0, c1, c2, c3 = hi1 ^ c1 ^ k0, lo1, hi0 ^ c3 ^ k1, lo0
    return c0, c1, c2, c3


@nb.njit(cache=True, inline="always")
def _unit(word):
    """Uniform double in the open interval (0, 1) from the top 52 bits.

    With 53 bits, (2^53 - 1 + 1/2) / 2^53 rounds to exactly 1.0; 52 bits keep
    the largest value at 1 - 2^-53, which is representable.
    """
    return (np.float64(word >> np.uint64(12)) + 0.5) * (1.0 / 4503599627370496.0)


@nb.njit(cache=True, parallel=True)
def _draws(seed, step, stream, ids, ncols, normal, out):
    """Row ``i`` of ``out``: ``ncols`` draws of particle ``ids[i]``, normal or uniform.

    Block ``b`` of a particle is the Philox block of counter
    ``(id, step, stream, b)`` and key ``(seed, 0)``; it gives two normals
    (Box–Muller on its first two words) or four uniforms.
    """
    nblocks = (ncols + 1) // 2 if normal else (ncols + 3) // 4
    for i in nb.prange(ids.shape[0]):
        pid = np.uint64(ids[i])
        for b in range(nblocks):
            w = philox4x64(
                pid, np.uint64(step), np.uint64(stream), np.uint64(b), np.uint64(seed), np.uint64(0)
            )
            if normal:
                # Box–Muller on two independent uniforms gives two normals
                r = np.sqrt(-2.0 * np.log(_unit(w[0])))
                th = 2.0 * np.pi * _unit(w[1])
                j = 2 * b
                out[i, j] = r * np.cos(th)
                if j + 1 < ncols:
                    out[i, j + 1] = r * np.sin(th)
            else:
                for q in range(4):
                    j = 4 * b + q
                    if j < ncols:
                        out[i, j] = _unit(w[q])


def _sample(seed, step, stream, ids, ncols, normal):
    """Checked arguments through :func:`_draws`."""
    for name, v in (("seed", seed), ("step", step), ("stream", stream)):
        if int(v) < 0:
            raise ValueError(f"{name} must be >= 0, got {v}")
    ids = np.ascontiguousarray(ids, dtype=np.int64)
    if ids.size and ids.min() < 0:
        raise ValueError("particle ids must be >= 0")
    out = np.empty((ids.shape[0], ncols))
    _draws(int(seed), int(step), int(stream), ids, int(ncols), normal, out)
    return out


def normal(seed: int, step: int, ids, ncols: int = 1, stream: int = 0) -> np.ndarray:
    """Standard normal draws, one row per particle id.

    Parameters
    ----------
    seed, step : int
        Run seed and step index (both >= 0).
    ids : array_like of int
        Global particle ids (>= 0); row ``i`` depends on ``ids[i]`` only.
    ncols : int
        Draws per particle (e.g. 2 for a 2D Brownian increment).
    stream : int
        Separates independent uses within one step.

    Returns
    -------
    ndarray, shape (len(ids), ncols)
    """
    return _sample(seed, step, stream, ids, ncols, True)


def uniform(seed: int, step: int, ids, ncols: int = 1, stream: int = 0) -> np.ndarray:
    """Uniform draws in (0, 1), one row per particle id (see :func:`normal`)."""
    return _sample(seed, step, stream, ids, ncols, False)


def sample_seed(seed: int, stream: int) -> np.random.Generator:
    """A numpy Generator for one-off initial sampling, keyed by (seed, stream).

    Initial conditions drawn in bulk (e.g. N samples of f0) do not need the
    per-particle layout; they use numpy's Philox directly.
    """
    return np.random.Generator(np.random.Philox(key=[int(seed), int(stream) + 1]))
