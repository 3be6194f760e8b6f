"""SINR reception without interference follows the NIST packet error rate, per SNR.

The reference below is written from the formulas in ``../shared/reference`` (uncoded BER per
modulation, the convolutional code's union bound with its distance spectrum, PSR = (1 − P_b)^n),
not from :mod:`channel.nist`. Receivers are parked at powers between the −85 dBm preamble
detection and the rate's NIST transition; the medium locks them on every frame (no sensitivity
cut) and the fraction lost must be the closed-form PER within 4 binomial standard errors
(independent Bernoulli draws, one per frame and receiver).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from net_builders import make_network

from channel.protocols import LossCause
from channel.registry import build

FREQ_HZ = 5.9e9
FRAME_BYTES = 74
NOISE_DBM = 10 * math.log10(1.380649e-23 * 290 * 10e6 * 1e3) + 7.0
MODULATION = {12.0: ("16QAM", (1, 2)), 18.0: ("16QAM", (3, 4)), 24.0: ("64QAM", (2, 3)),
              27.0: ("64QAM", (3, 4))}  # fmt: skip
SPECTRA = {
    (1, 2): (1, [(10 + 2 * i, c) for i, c in enumerate(
        [36, 211, 1404, 11633, 77433, 502690, 3322763, 21292910, 134365911])]),
    (2, 3): (2, [(6 + i, c) for i, c in enumerate(
        [3, 70, 285, 1276, 6160, 27128, 117019, 498860, 2103891, 8784123])]),
    (3, 4): (3, [(5 + i, c) for i, c in enumerate(
        [42, 201, 1492, 10469, 62935, 379644, 2253373, 13073811, 75152755, 428005675])]),
}  # fmt: skip


def nist_per(rate_mbps: float, snr_db: float) -> float:
    """Packet error rate of a 74-byte frame at ``snr_db`` under the NIST model."""
    modulation, code = MODULATION[rate_mbps]
    snr = 10 ** (snr_db / 10)
    if modulation == "16QAM":
        p = 0.375 * math.erfc(math.sqrt(snr / 10))
    else:
        p = 7 / 24 * math.erfc(math.sqrt(snr / 42))
    b, spectrum = SPECTRA[code]
    d = math.sqrt(4 * p * (1 - p))
    pe = min(1.0, sum(c * d**k for k, c in spectrum) / (2 * b))
    return 1.0 - (1.0 - pe) ** (8 * FRAME_BYTES)


def snr_at_per(rate_mbps: float, per: float) -> float:
    lo, hi = -5.0, 40.0
    for _ in range(80):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if nist_per(rate_mbps, mid) > per else (lo, mid)
    return (lo + hi) / 2


@pytest.mark.parametrize("rate_mbps", [12.0, 18.0, 24.0, 27.0])
def test_sinr_loss_without_interference_is_the_nist_per(rate_mbps: float) -> None:
    levels_dbm = [NOISE_DBM + snr_at_per(rate_mbps, per) for per in (0.8, 0.5, 0.2, 0.05)]
    levels_dbm = [p for p in levels_dbm if p >= -85.0]
    assert len(levels_dbm) >= 2
    top_dbm = NOISE_DBM + snr_at_per(rate_mbps, 0.01) + 10.0  # far above the transition
    below_dbm = -85.5  # not detected
    targets = [*levels_dbm, top_dbm, below_dbm]
    friis = build("path_loss", "friis", {})
    at_1m = float(friis.gain_db(np.array([1.0]), FREQ_HZ)[0])
    tx_dbm = 20.0
    radius = [10 ** ((tx_dbm + at_1m - p) / 20) for p in targets]
    angle = np.linspace(0.0, math.pi, len(targets))
    pos = np.r_[[[0.0, 0.0]], np.c_[np.cos(angle) * radius, np.sin(angle) * radius]]
    net = make_network(pos, reception=("sinr", {}), rate_mbps=rate_mbps, seed=int(rate_mbps))
    n_frames = 3000
    for k in range(n_frames):
        net.send_at(0.01 + 0.001 * k, 0)
    net.env.run()
    rx = net.log.receptions()
    for j, target in enumerate(targets):
        mine = rx["receiver"] == j + 1
        assert mine.sum() == n_frames
        np.testing.assert_allclose(rx["rx_power_dbm"][mine], target, atol=1e-6)
        lost = rx["cause"][mine] != LossCause.NONE
        if target == below_dbm:
            assert np.all(rx["cause"][mine] == LossCause.SEN)
            continue
        assert set(np.unique(rx["cause"][mine][lost]).tolist()) <= {LossCause.PRO}
        per = nist_per(rate_mbps, target - NOISE_DBM)
        if target == top_dbm:
            assert per < 1e-6 and not lost.any()
            continue
        tolerance = 4.0 * math.sqrt(per * (1 - per) / n_frames)
        assert abs(lost.mean() - per) <= tolerance, (rate_mbps, target, lost.mean(), per)
