"""The frame-error curve of Goubet et al. 2015 that Sepulcre et al. 2022 use for 802.11p.

O. Goubet et al., "Low-Complexity Scalable Iterative Algorithms for IEEE 802.11p Receivers",
IEEE TVT 64(9), 2015, Fig. 14 (L = 1), as tabulated by M. Sepulcre et al., "Analytical Models
of the Performance of IEEE 802.11p Vehicle to Vehicle Communications", IEEE TVT 71(1), 2022:
frame error rate against Eb/N0, linearly interpolated between the points (in FER, not log FER),
1 below 5 dB and 10⁻³ above 35 dB. Eb/N0 is the SINR shifted by the ratio of bandwidth to bit
rate, ``Eb/N0 = SINR + 10 log10(B / R)`` (:func:`eb_n0_db`), so one curve serves every data rate;
the frame length does not enter (the curve is for the study's frame sizes).
"""

from __future__ import annotations

import numpy as np

from channel.protocols import FloatArray

EB_N0_POINTS_DB = np.array([0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0])
"""Abscissae of the published curve (dB)."""

FER_POINTS = np.array([1.0, 1.0, 0.4, 1.5e-2, 4e-3, 3e-3, 2e-3, 1e-3])
"""Frame error rate at :data:`EB_N0_POINTS_DB` (probability)."""


def eb_n0_db(sinr_db: FloatArray, rate_mbps: float, bandwidth_hz: float = 10e6) -> FloatArray:
    """Energy per bit over noise (dB) of a frame received at ``sinr_db`` (dB), at ``rate_mbps``.

    ``Eb/N0 = SINR · B / R``: at 10 MHz, +2.2 dB at 6 Mbps, −2.6 dB at 18 Mbps, −4.3 dB at 27.
    """
    return np.asarray(sinr_db, dtype=np.float64) + 10.0 * np.log10(bandwidth_hz / (rate_mbps * 1e6))


def frame_error_rate(eb_n0: FloatArray) -> FloatArray:
    """Frame error rate (probability) at ``eb_n0`` (dB), shape preserved; NaN stays NaN."""
    x = np.asarray(eb_n0, dtype=np.float64)
    return np.interp(x, EB_N0_POINTS_DB, FER_POINTS, left=1.0, right=FER_POINTS[-1])
