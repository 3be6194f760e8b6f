"""The NIST OFDM error-rate model (Pei & Henderson), as ns-3's ``NistErrorRateModel`` has it.

Uncoded bit error rate per modulation at SNR γ (linear):

- BPSK ``½ erfc √γ``; QPSK ``½ erfc √(γ/2)``;
- M-QAM ``((√M − 1) / (√M log2 √M)) erfc √(γ / (2(M − 1)/3))`` with ns-3's integer division
  (16QAM: ``0.375 erfc √(γ/10)``; 64QAM: ``(7/24) erfc √(γ/42)``).

Coded (hard-decision Viterbi) bit error rate: the union bound
``P_b ≤ (1/(2b)) Σ_d c_d D^d`` with ``D = √(4p(1 − p))`` and ns-3's distance spectra for the
rate-½ (b = 1), ⅔ (b = 2) and ¾ (b = 3) codes, capped at 1. A chunk of ``n`` bits succeeds
with probability ``(1 − P_b)^n``. All functions are vectorised over SNR.
"""

from __future__ import annotations

import functools
import math
from fractions import Fraction

import numpy as np
from scipy.optimize import brentq
from scipy.special import erfc

from channel.errors import ChannelParameterError
from channel.protocols import FloatArray
from channel.rates import rate as lookup_rate

# (b, first free distance d_free, step between listed distances, spectrum c_d) per code rate.
_SPECTRA: dict[Fraction, tuple[int, int, int, tuple[float, ...]]] = {
    Fraction(1, 2): (
        1, 10, 2,
        (36.0, 211.0, 1404.0, 11633.0, 77433.0, 502690.0, 3322763.0, 21292910.0, 134365911.0),
    ),
    Fraction(2, 3): (
        2, 6, 1,
        (3.0, 70.0, 285.0, 1276.0, 6160.0, 27128.0, 117019.0, 498860.0, 2103891.0, 8784123.0),
    ),
    Fraction(3, 4): (
        3, 5, 1,
        (42.0, 201.0, 1492.0, 10469.0, 62935.0, 379644.0, 2253373.0, 13073811.0, 75152755.0,
         428005675.0),
    ),
}  # fmt: skip


def uncoded_ber(modulation: str, snr: FloatArray) -> FloatArray:
    """Uncoded bit error rate of ``modulation`` at linear SNR ``snr`` (shape kept)."""
    if modulation == "BPSK":
        return 0.5 * erfc(np.sqrt(snr))
    if modulation == "QPSK":
        return 0.5 * erfc(np.sqrt(snr / 2.0))
    sizes = {"16QAM": 16, "64QAM": 64}
    if modulation not in sizes:
        raise ChannelParameterError(
            [("modulation", f"{modulation!r} is not one of BPSK, QPSK, 16QAM, 64QAM")]
        )
    m = sizes[modulation]
    root_m = math.isqrt(m)
    coefficient = (root_m - 1) / (root_m * math.log2(root_m))
    return coefficient * erfc(np.sqrt(snr / float((2 * (m - 1)) // 3)))


def coded_ber(uncoded: FloatArray, code_rate: Fraction) -> FloatArray:
    """Union bound on the Viterbi-decoded bit error rate, capped at 1 (shape kept)."""
    spectrum = _SPECTRA.get(code_rate)
    if spectrum is None:
        raise ChannelParameterError([("code_rate", f"{code_rate} is not one of 1/2, 2/3, 3/4")])
    b, d_free, step, coefficients = spectrum
    p = np.asarray(uncoded, dtype=np.float64)
    d2 = p * (1.0 - p)
    d2 *= 4.0  # D² = 4p(1 − p)
    # Σ c_k D^(d_free + step k) = D^d_free · poly(D^step), by Horner's rule in place.
    x = d2 if step == 2 else np.sqrt(d2)
    pe = np.full(p.shape, coefficients[-1])
    for c in coefficients[-2::-1]:
        pe *= x
        pe += c
    pe *= _integer_power(d2, x, d_free)
    pe *= 1.0 / (2.0 * b)
    return np.minimum(pe, 1.0, out=pe)


def _integer_power(d2: FloatArray, d: FloatArray, k: int) -> FloatArray:
    """``D^k`` from ``D²`` (and ``D`` for odd ``k``) by repeated squaring, without ``pow``."""
    result = d.copy() if k % 2 else np.ones_like(d2)
    base = d2.copy()
    half = k // 2
    while half:
        if half & 1:
            result *= base
        half >>= 1
        if half:
            base *= base
    return result


def chunk_success_rate(rate_mbps: float, snr: FloatArray, n_bits: int) -> FloatArray:
    """Probability that ``n_bits`` bits at ``rate_mbps`` and linear SNR ``snr`` all decode.

    Parameters
    ----------
    rate_mbps : float
        802.11p rate (Mbps), one of :data:`channel.rates.RATES_MBPS`.
    snr : ndarray, shape (n,)
        Signal to interference-plus-noise ratio (linear, ≥ 0).
    n_bits : int
        Bits in the chunk (for a whole frame, ``8 × PSDU bytes`` as ns-3's tests use).

    Returns
    -------
    ndarray, shape (n,)
        ``(1 − P_b)^n_bits`` in [0, 1].
    """
    r = lookup_rate(rate_mbps)
    pe = coded_ber(uncoded_ber(r.modulation, snr), r.code_rate)
    return np.power(1.0 - pe, n_bits)


@functools.lru_cache(maxsize=64)
def certain_success_snr(rate_mbps: float) -> float:
    """A linear SNR at and above which the chunk success rate is exactly 1.0 for any length.

    Above it the coded bit error rate is below 2⁻⁶⁰, so ``1 − P_b`` rounds to exactly 1.0 in
    double precision (anything below 2⁻⁵⁴ does); receivers there need no error-rate evaluation
    and get exactly what the full computation gives. P_b falls monotonically with SNR.
    """
    r = lookup_rate(rate_mbps)

    def log_excess(snr_db: float) -> float:
        snr = np.array([10.0 ** (snr_db / 10.0)])
        pe = float(coded_ber(uncoded_ber(r.modulation, snr), r.code_rate)[0])
        return math.log2(pe) + 60.0 if pe > 0.0 else -1.0e3

    snr_db = float(brentq(log_excess, -10.0, 60.0, xtol=1e-9))
    return 10.0 ** ((snr_db + 0.01) / 10.0)


@functools.lru_cache(maxsize=1024)
def snr_for_per_db(rate_mbps: float, frame_bytes: int, per: float = 0.1) -> float:
    """SNR (dB) at which a ``frame_bytes``-byte frame has packet error rate ``per`` under NIST.

    Solved by bracketing on [−10, 60] dB (PER falls monotonically with SNR); cached.
    """
    if not 0.0 < per < 1.0:
        raise ChannelParameterError([("per", f"must be in (0, 1), got {per!r}")])
    if frame_bytes < 1:
        raise ChannelParameterError([("frame_bytes", f"must be ≥ 1 byte, got {frame_bytes!r}")])
    n_bits = 8 * int(frame_bytes)
    lookup_rate(rate_mbps)

    def excess_success(snr_db: float) -> float:
        snr = np.array([10.0 ** (snr_db / 10.0)])
        return float(chunk_success_rate(rate_mbps, snr, n_bits)[0]) - (1.0 - per)

    return float(brentq(excess_success, -10.0, 60.0, xtol=1e-6))
