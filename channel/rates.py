"""IEEE 802.11 OFDM rates at 10 MHz channel spacing (802.11p), clause 17 of the standard."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from channel.errors import ChannelParameterError


@dataclass(frozen=True, slots=True)
class Rate:
    """One 802.11p data rate.

    Attributes
    ----------
    rate_mbps : float
        Data rate (Mbps) at 10 MHz.
    modulation : str
        ``"BPSK"``, ``"QPSK"``, ``"16QAM"`` or ``"64QAM"``.
    code_rate : Fraction
        Convolutional code rate (1/2, 2/3 or 3/4).
    n_dbps : int
        Data bits per OFDM symbol.
    sensitivity_dbm : float
        Minimum input sensitivity (dBm): the paper's table for 3/9/18/27 Mbps, the standard's
        10 MHz column (Table 17-18, class C) for the others.
    """

    rate_mbps: float
    modulation: str
    code_rate: Fraction
    n_dbps: int
    sensitivity_dbm: float


RATES: dict[float, Rate] = {
    r.rate_mbps: r
    for r in (
        Rate(3.0, "BPSK", Fraction(1, 2), 24, -85.0),
        Rate(4.5, "BPSK", Fraction(3, 4), 36, -84.0),
        Rate(6.0, "QPSK", Fraction(1, 2), 48, -82.0),
        Rate(9.0, "QPSK", Fraction(3, 4), 72, -80.0),
        Rate(12.0, "16QAM", Fraction(1, 2), 96, -77.0),
        Rate(18.0, "16QAM", Fraction(3, 4), 144, -73.0),
        Rate(24.0, "64QAM", Fraction(2, 3), 192, -69.0),
        Rate(27.0, "64QAM", Fraction(3, 4), 216, -68.0),
    )
}

RATES_MBPS: tuple[float, ...] = tuple(RATES)


def rate(rate_mbps: float) -> Rate:
    """Look up a rate, raising :class:`ChannelParameterError` for one 802.11p does not have."""
    found = RATES.get(float(rate_mbps))
    if found is None:
        valid = ", ".join(f"{r:g}" for r in RATES_MBPS)
        raise ChannelParameterError(
            [
                (
                    "rate_mbps",
                    f"{rate_mbps!r} is not an 802.11p rate at 10 MHz; expected one of {valid}",
                )
            ]
        )
    return found
