"""Counter-based random draws: Philox4x32-10, vectorised over links, keyed by (seed, link).

A counter-based generator maps ``(key, counter)`` to random bits with no state in between
(Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", SC 2011). Keying each directed
link by a hash of ``(seed, stream, tx_key, rx_key)`` and using the link's update number as the
counter gives every draw a fixed address: a link's draws do not depend on which other links
were evaluated, in which order, or how many vehicles exist, and no link needs a ``Generator``
object (600 vehicles would otherwise need 360 000 of them).

:func:`philox4x32` is the Random123 round function, written in NumPy from the published
algorithm and checked against Random123's known-answer vectors in the tests. 32-bit words are
held in ``uint64`` arrays so that the 32×32 → 64-bit products of each round are exact.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

U64Array = NDArray[np.uint64]

_M0 = np.uint64(0xD2511F53)
_M1 = np.uint64(0xCD9E8D57)
_W0 = np.uint64(0x9E3779B9)
_W1 = np.uint64(0xBB67AE85)
_MASK32 = np.uint64(0xFFFFFFFF)
_S32 = np.uint64(32)
ROUNDS = 10

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


def philox4x32(counter: U64Array, key: U64Array, rounds: int = ROUNDS) -> U64Array:
    """Philox4x32 with ``rounds`` rounds, element-wise.

    Parameters
    ----------
    counter : ndarray of uint64, shape (4, ...)
        Four 32-bit counter words per element (values < 2³²).
    key : ndarray of uint64, shape (2, ...)
        Two 32-bit key words per element, broadcastable against ``counter[0]``.
    rounds : int
        Number of rounds (10 is Random123's default and what the draws use).

    Returns
    -------
    ndarray of uint64, shape (4, ...)
        Four 32-bit output words per element.
    """
    k0 = np.asarray(key[0], dtype=np.uint64)
    k1 = np.asarray(key[1], dtype=np.uint64)
    shape = np.broadcast_shapes(np.shape(counter[0]), k0.shape)
    x0, x1, x2, x3 = (np.broadcast_to(np.asarray(w, dtype=np.uint64), shape) for w in counter)
    for r in range(rounds):
        if r:
            k0 = (k0 + _W0) & _MASK32
            k1 = (k1 + _W1) & _MASK32
        p0 = x0 * _M0
        p1 = x2 * _M1
        hi1 = p1 >> _S32
        hi1 ^= x1
        hi1 ^= k0
        hi0 = p0 >> _S32
        hi0 ^= x3
        hi0 ^= k1
        p1 &= _MASK32
        p0 &= _MASK32
        x0, x1, x2, x3 = hi1, p1, hi0, p0
    return np.stack((x0, x1, x2, x3))


def mix64(x: U64Array | np.uint64) -> U64Array:
    """SplitMix64's finaliser (a bijection of uint64 with full avalanche), element-wise."""
    with np.errstate(over="ignore"):
        z = np.asarray(x, dtype=np.uint64) + _GOLDEN
        z = (z ^ (z >> np.uint64(30))) * _MIX1
        z = (z ^ (z >> np.uint64(27))) * _MIX2
    return np.asarray(z ^ (z >> np.uint64(31)), dtype=np.uint64)


def link_keys(seed: int, stream: int, tx_key: int, rx_keys: NDArray[np.int64]) -> U64Array:
    """Philox keys of the links ``tx_key → rx_keys``: shape (2, n), two 32-bit words each.

    The 64-bit key is a chained SplitMix64 hash of ``(seed, stream, tx_key, rx_key)``; a seed
    of up to 128 bits enters through both of its 64-bit halves.
    """
    lo, hi = np.uint64(seed % 2**64), np.uint64((seed >> 64) % 2**64)
    with np.errstate(over="ignore"):
        root = mix64(mix64(lo) ^ hi)
        base = mix64(mix64(root ^ mix64(np.uint64(stream % 2**64))) ^ np.uint64(tx_key % 2**64))
        h = mix64(base ^ np.asarray(rx_keys, dtype=np.int64).astype(np.uint64))
    return np.stack((h & _MASK32, h >> _S32))


_TWO_M32 = 2.0**-32


def _box_muller(w_radius: U64Array, w_phase: U64Array) -> NDArray[np.complex128]:
    """``√(−ln u₁) e^{2πi u₂}`` from 32-bit words, ``u₁ = (w + 1)/2³² ∈ (0, 1]``, ``u₂ = w/2³²``."""
    radius = np.sqrt(-np.log((w_radius.astype(np.float64) + 1.0) * _TWO_M32))
    phase = w_phase.astype(np.float64) * (2.0 * np.pi * _TWO_M32)
    out = np.empty(radius.shape, dtype=np.complex128)
    np.multiply(radius, np.cos(phase), out=out.real)
    np.multiply(radius, np.sin(phase), out=out.imag)
    return out


def _philox_words(keys: U64Array, counters: NDArray[np.int64]) -> U64Array:
    c = np.asarray(counters).astype(np.uint64)
    zero = np.zeros_like(c)
    return philox4x32(np.stack((c & _MASK32, c >> _S32, zero, zero)), keys[:, None, :])


def complex_normals(keys: U64Array, counters: NDArray[np.int64]) -> NDArray[np.complex128]:
    """Circular complex normals ``w ~ CN(0, 1)`` (``E|w|² = 1``) of draw numbers ``counters``.

    Draw ``k`` of a link is Box–Muller on one half of the Philox output at counter ``k >> 1``:
    words 0, 1 for even ``k``, words 2, 3 for odd ``k`` (32-bit uniforms), so one Philox call
    serves two draws. ``|w|²`` is Exp(1) (truncated at 32 ln 2 = 22.2, probability 2⁻³²) and
    the phase uniform, so real and imaginary parts are independent N(0, ½).

    Parameters
    ----------
    keys : ndarray of uint64, shape (2, n)
        Link keys (:func:`link_keys`).
    counters : ndarray of int64, shape (m, 1) or (m, n) or scalar
        Draw numbers (≥ 0); broadcast against the links.

    Returns
    -------
    ndarray of complex128, shape (m, n) (the broadcast shape)
    """
    c = np.asarray(counters, dtype=np.int64)
    out = _philox_words(keys, c >> 1)
    odd = (c & 1).astype(bool)
    return _box_muller(np.where(odd, out[2], out[0]), np.where(odd, out[3], out[1]))


def complex_normal_block(keys: U64Array, start: int, rows: int) -> NDArray[np.complex128]:
    """``complex_normals(keys, arange(start, start + rows)[:, None])``, shape (rows, n), with
    one Philox call per pair of draws."""
    first, last = start >> 1, (start + rows - 1) >> 1
    out = _philox_words(keys, np.arange(first, last + 1, dtype=np.int64)[:, None])
    pairs, n = out.shape[1], out.shape[2]
    radius = np.empty((pairs, 2, n), dtype=np.uint64)
    radius[:, 0], radius[:, 1] = out[0], out[2]
    phase = np.empty((pairs, 2, n), dtype=np.uint64)
    phase[:, 0], phase[:, 1] = out[1], out[3]
    skip = start & 1
    rows_of = slice(skip, skip + rows)
    return _box_muller(radius.reshape(2 * pairs, n)[rows_of], phase.reshape(2 * pairs, n)[rows_of])
