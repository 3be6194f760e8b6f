"""Counter-based random draws: a SplitMix64 hash of (link key, counter), vectorised over links.

A counter-based generator maps ``(key, counter)`` to random bits with no state in between
(Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", SC 2011). Keying each directed
link by a hash of ``(seed, stream, tx_key, rx_key)`` and using the link's update number as the
counter gives every draw a fixed address: a link's draws do not depend on which other links
were evaluated, in which order, or how many vehicles exist, and no link needs a ``Generator``
object (600 vehicles would otherwise need 360 000 of them).

The 64 random bits of draw ``k`` of the link with key ``K`` are

    word(K, k) = mix64(K + mix64(k))   (mod 2⁶⁴),

``mix64`` SplitMix64's output function (Steele, Lea & Flood, OOPSLA 2014; Stafford's "mix 13"
finaliser): a bijection of 64-bit words with full avalanche, the generator that seeds
xoshiro and passes BigCrush on a Weyl counter. Hashing the counter before adding it keeps two
links from ever walking the same sequence shifted by a few steps (``K + k·γ`` would, for keys
``jγ`` apart). A whole block of ``rows × n`` draws is 14 uint64 array operations, about seven
times cheaper per draw than the Philox4x32-10 these draws used before (one 32-bit Philox round
costs about as much in NumPy as the whole hash). ``tests/channel/test_channel_counter_draws.py``
checks ``mix64`` against SplitMix64's published outputs and the draws' statistics (uniformity,
normality, independence across keys and counters).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

U64Array = NDArray[np.uint64]

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_MASK32 = np.uint64(0xFFFFFFFF)
_MASK16 = np.uint64(0xFFFF)
_S16 = np.uint64(16)
_S27 = np.uint64(27)
_S30 = np.uint64(30)
_S31 = np.uint64(31)
_S32 = np.uint64(32)
_TWO_M32 = 2.0**-32


def mix64(x: U64Array | np.uint64) -> U64Array:
    """SplitMix64's output for state ``x``: ``x + γ`` through its finaliser, element-wise.

    ``mix64(s + k·γ)`` is the ``(k+1)``-th output of SplitMix64 seeded with ``s``
    (γ = 0x9E3779B97F4A7C15).
    """
    with np.errstate(over="ignore"):
        z = np.asarray(x, dtype=np.uint64) + _GOLDEN
        z = (z ^ (z >> _S30)) * _MIX1
        z = (z ^ (z >> _S27)) * _MIX2
    return np.asarray(z ^ (z >> _S31), dtype=np.uint64)


def link_keys(seed: int, stream: int, tx_key: int, rx_keys: NDArray[np.int64]) -> U64Array:
    """64-bit keys of the links ``tx_key → rx_keys``, shape (n,) uint64.

    A chained SplitMix64 hash of ``(seed, stream, tx_key, rx_key)``; a seed of up to 128 bits
    enters through both of its 64-bit halves.
    """
    lo, hi = np.uint64(seed % 2**64), np.uint64((seed >> 64) % 2**64)
    root = mix64(mix64(lo) ^ hi)
    base = mix64(mix64(root ^ mix64(np.uint64(stream % 2**64))) ^ np.uint64(tx_key % 2**64))
    return mix64(base ^ np.asarray(rx_keys, dtype=np.int64).astype(np.uint64))


def counter_words(keys: U64Array, counters: NDArray[np.int64] | int) -> U64Array:
    """The 64 random bits ``mix64(key + mix64(counter))`` of each (counter, link), broadcast.

    Parameters
    ----------
    keys : ndarray of uint64, shape (n,)
        Link keys (:func:`link_keys`).
    counters : ndarray of int64, shape (m, 1) or (m, n), or an int
        Draw numbers (≥ 0).

    Returns
    -------
    ndarray of uint64, the broadcast shape of ``counters`` and ``keys``
    """
    c = mix64(np.asarray(counters, dtype=np.int64).astype(np.uint64))
    with np.errstate(over="ignore"):
        return mix64(np.asarray(keys, dtype=np.uint64) + c)


def _unit_phasors(bits: int) -> NDArray[np.complex128]:
    """``exp(2πi j / 2^bits)`` for ``j = 0 .. 2¹⁶ − 1`` (read-only)."""
    table = np.exp((2j * math.pi / 2.0**bits) * np.arange(1 << 16))
    table.flags.writeable = False
    return table


_COARSE = _unit_phasors(16)
"""e^{2πi a/2¹⁶}: with :data:`_FINE`, e^{2πi u/2³²} = _COARSE[u >> 16] · _FINE[u & 0xFFFF]."""
_FINE = _unit_phasors(32)


def complex_normals(keys: U64Array, counters: NDArray[np.int64] | int) -> NDArray[np.complex128]:
    """Circular complex normals ``w ~ CN(0, 1)`` (``E|w|² = 1``) of draw numbers ``counters``.

    Box–Muller on the two 32-bit halves of :func:`counter_words`: ``|w|² = −ln u₁`` with
    ``u₁ = (high + 1)/2³² ∈ (0, 1]`` (Exp(1), truncated at 32 ln 2 = 22.2, probability 2⁻³²)
    and phase ``2π low/2³²``, the phasor taken from two 2¹⁶-entry tables (no trigonometric call:
    ``cos`` and ``sin`` would cost more than the hash). Real and imaginary parts are independent
    N(0, ½).

    Parameters
    ----------
    keys : ndarray of uint64, shape (n,)
        Link keys (:func:`link_keys`).
    counters : ndarray of int64, shape (m, 1) or (m, n), or an int
        Draw numbers (≥ 0); broadcast against the links.

    Returns
    -------
    ndarray of complex128, the broadcast shape (``(n,)`` for an int counter)
    """
    words = counter_words(keys, counters)
    radius = np.sqrt(-np.log(((words >> _S32).astype(np.float64) + 1.0) * _TWO_M32))
    low = words & _MASK32
    coarse = _COARSE[(low >> _S16).astype(np.intp)]
    fine = _FINE[(low & _MASK16).astype(np.intp)]
    # The rotation in real arithmetic, one rounding per step: NumPy's complex product may fuse
    # multiply-adds in its vector loop but not in its tail, which would make a draw's last bit
    # depend on where it sits in the array (and so on which other links were drawn with it).
    ca, sa, cb, sb = coarse.real, coarse.imag, fine.real, fine.imag
    out = np.empty(radius.shape, dtype=np.complex128)
    re, im = out.real, out.imag
    np.multiply(ca, cb, out=re)
    re -= sa * sb
    re *= radius
    np.multiply(sa, cb, out=im)
    im += ca * sb
    im *= radius
    return out


def complex_normal_block(keys: U64Array, start: int, rows: int) -> NDArray[np.complex128]:
    """Draws ``start .. start + rows − 1`` of every link, shape (rows, n): the same numbers as
    ``complex_normals(keys, arange(start, start + rows)[:, None])``."""
    return complex_normals(keys, np.arange(start, start + rows, dtype=np.int64)[:, None])
