"""IEEE 802.11p OFDM PHY timing at 10 MHz channel spacing (clause 17 of the standard)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from channel.path_loss import SPEED_OF_LIGHT_MPS
from channel.rates import rate

SLOT_S: float = 13e-6
"""Slot time (s) at 10 MHz."""

SIFS_S: float = 32e-6
"""Short inter-frame space (s) at 10 MHz."""

PREAMBLE_AND_SIGNAL_US: int = 40
"""PLCP preamble (32 µs) plus SIGNAL field (one 8 µs symbol)."""

SYMBOL_US: int = 8
"""OFDM symbol duration (µs) at 10 MHz."""

SERVICE_BITS: int = 16
TAIL_BITS: int = 6


def n_symbols(size_bytes: int, rate_mbps: float) -> int:
    """Number of data OFDM symbols of an ``size_bytes`` PSDU at ``rate_mbps``.

    ``ceil((16 + 8 L + 6) / N_DBPS)``, computed in integers.

    Raises
    ------
    channel.errors.ChannelParameterError
        If ``rate_mbps`` is not an 802.11p rate.
    ValueError
        If ``size_bytes`` is negative.
    """
    if size_bytes < 0:
        raise ValueError(f"size_bytes must be >= 0, got {size_bytes!r}")
    n_dbps = rate(rate_mbps).n_dbps
    bits = SERVICE_BITS + 8 * int(size_bytes) + TAIL_BITS
    return -(-bits // n_dbps)


def airtime_us(size_bytes: int, rate_mbps: float) -> int:
    """Airtime of a PSDU (µs, exact integer): ``40 + 8 ceil((16 + 8 L + 6) / N_DBPS)``."""
    return PREAMBLE_AND_SIGNAL_US + SYMBOL_US * n_symbols(size_bytes, rate_mbps)


def airtime_s(size_bytes: int, rate_mbps: float) -> float:
    """Airtime of a PSDU of ``size_bytes`` bytes at ``rate_mbps`` (s), 10 MHz channel.

    Parameters
    ----------
    size_bytes : int
        PSDU length on air (bytes): MAC header, payload and FCS.
    rate_mbps : float
        802.11p data rate (Mbps), one of :data:`channel.rates.RATES_MBPS`.

    Returns
    -------
    float
        Duration from the first preamble symbol to the end of the last data symbol (s).
    """
    return airtime_us(size_bytes, rate_mbps) * 1e-6


def propagation_delay_s(distance_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Propagation delay ``d / c`` (s) for distances ``distance_m`` (m), any shape."""
    return np.asarray(distance_m, dtype=np.float64) / SPEED_OF_LIGHT_MPS
