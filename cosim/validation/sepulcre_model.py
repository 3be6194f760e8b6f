"""The analytical model of IEEE 802.11p V2V performance of Sepulcre et al. 2022, in NumPy.

M. Sepulcre, M. Gonzalez-Martín, J. Gozalvez, R. Molina-Masegosa, B. Coll-Perales, "Analytical
Models of the Performance of IEEE 802.11p Vehicle to Vehicle Communications", IEEE TVT 71(1),
2022 (arXiv:2104.07923). Equation numbers below are the paper's. The model gives, per
transmitter–receiver distance, the probability of each loss type in the order the paper defines
them — SEN (received below the sensing threshold), RXB (receiver busy with another packet), PRO
(propagation: the frame-error curve at the SNR), COL (collision: the SINR with one more
interferer) — and the channel busy ratio. Its assumptions: vehicles equally spaced at 1/β on a
line, WINNER+ B1 LOS path loss with log-normal shadowing independent per packet, a sensing
threshold, background noise, the Goubet et al. frame-error curve (:mod:`channel.goubet`).

The paper's numerics are kept: SNR and SINR densities on a 0.1 dB grid, interferers up to
1000 m on each side, the PSR autocorrelation of eq. 20 on a 1 m grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.signal import fftconvolve
from scipy.special import erf

from channel.goubet import eb_n0_db, frame_error_rate

FloatArray = NDArray[np.float64]

BANDWIDTH_HZ = 10e6
SLOT_S = 13e-6
HEADER_BYTES = 30


@dataclass(frozen=True, slots=True)
class WinnerB1:
    """WINNER+ B1 LOS path loss as the model's authors apply it (their ``get_PL_SH``).

    Effective antenna heights ``h − environment_height_m``; breakpoint
    ``4 h'_t h'_r f_c / c`` (78.5 m at 1.5 m antennas and c = 3·10⁸ m/s, as they use);
    distances below 3 m clamped to 3 m; the loss floored at free space
    ``20 log10 d + 46.4 + 20 log10(f_c / 5 GHz)``; shadowing σ the same on both sides.
    """

    freq_hz: float = 5.89e9
    tx_height_m: float = 1.5
    rx_height_m: float = 1.5
    environment_height_m: float = 0.5
    shadowing_db: float = 3.0
    light_speed_mps: float = 3e8

    @property
    def breakpoint_m(self) -> float:
        """Breakpoint distance (m)."""
        ht = self.tx_height_m - self.environment_height_m
        hr = self.rx_height_m - self.environment_height_m
        return 4.0 * ht * hr * self.freq_hz / self.light_speed_mps

    def loss_db(self, distance_m: FloatArray) -> FloatArray:
        """Path loss (dB, positive) at ``distance_m`` (any sign: the absolute value is used)."""
        d = np.maximum(np.abs(np.asarray(distance_m, dtype=np.float64)), 3.0)
        f_ghz = self.freq_hz / 1e9
        ht = self.tx_height_m - self.environment_height_m
        hr = self.rx_height_m - self.environment_height_m
        near = 22.7 * np.log10(d) + 27.0 + 20.0 * math.log10(f_ghz)
        far = (
            40.0 * np.log10(d)
            + 7.56
            - 17.3 * math.log10(ht)
            - 17.3 * math.log10(hr)
            + 2.7 * math.log10(f_ghz)
        )
        loss = np.where(d < self.breakpoint_m, near, far)
        free = 20.0 * np.log10(d) + 46.4 + 20.0 * math.log10(f_ghz / 5.0)
        return np.maximum(loss, free)


@dataclass(frozen=True, slots=True)
class ModelResult:
    """Per-distance probabilities (shape (D,)) and the channel busy ratio."""

    distance_m: FloatArray
    pdr: FloatArray
    sen: FloatArray
    rxb: FloatArray
    pro: FloatArray
    col: FloatArray
    cbr: float


def _sensed(mean_dbm: FloatArray, sensing_dbm: float, sigma_db: float) -> FloatArray:
    """P(received power ≥ the sensing threshold) under log-normal shadowing (eq. 13)."""
    return 0.5 * (1.0 + erf((mean_dbm - sensing_dbm) / (sigma_db * math.sqrt(2.0))))


class _Grid:
    """The 0.1 dB grid on which received-power and SINR densities are built."""

    def __init__(self, step_db: float = 0.1, lo_db: float = -200.0, hi_db: float = 200.0) -> None:
        self.step = step_db
        self.x = np.arange(lo_db, hi_db + step_db / 2, step_db)

    def signal(self, mean_dbm: float, sigma_db: float, sensing_dbm: float) -> FloatArray:
        """Density of the wanted signal's power (dBm), truncated below the sensing threshold."""
        pdf = np.exp(-0.5 * ((self.x - mean_dbm) / sigma_db) ** 2)
        pdf[self.x < sensing_dbm] = 0.0
        total = pdf.sum() * self.step
        return pdf / total if total > 0 else pdf

    def interference_plus_noise(
        self, mean_dbm: float, sigma_db: float, noise_dbm: float
    ) -> FloatArray:
        """Density of 10 log10(I + N) (dBm) for log-normal I of median ``mean_dbm``."""
        pdf = np.zeros_like(self.x)
        above = self.x > noise_dbm
        total_mw = 10.0 ** (self.x[above] / 10.0)
        noise_mw = 10.0 ** (noise_dbm / 10.0)
        i_db = 10.0 * np.log10(total_mw - noise_mw)
        # change of variable y = 10 log10(I + N): dI/dy = (I + N)/I in dB terms
        pdf[above] = (total_mw / (total_mw - noise_mw)) * np.exp(
            -0.5 * ((i_db - mean_dbm) / sigma_db) ** 2
        )
        total = pdf.sum() * self.step
        return pdf / total if total > 0 else pdf

    def noise(self, noise_dbm: float) -> FloatArray:
        """A point mass at the noise level."""
        pdf = np.zeros_like(self.x)
        pdf[round((noise_dbm - self.x[0]) / self.step)] = 1.0 / self.step
        return pdf

    def mean_fer(self, signal: FloatArray, denominator: FloatArray, rate_mbps: float) -> float:
        """E[FER] of SINR = signal − denominator (dB), the two independent (eq. 24, 30)."""
        # density of the difference: correlation of the two densities
        pdf = fftconvolve(signal, denominator[::-1], mode="full")
        pdf = np.maximum(pdf, 0.0)
        total = pdf.sum()
        if total <= 0.0:
            return 1.0
        n = self.x.size
        sinr = (np.arange(pdf.size) - (n - 1)) * self.step
        fer = frame_error_rate(eb_n0_db(sinr, rate_mbps, BANDWIDTH_HZ))
        return float(np.dot(pdf, fer) / total)


def model(
    density_per_m: float,
    beacon_hz: float,
    tx_power_dbm: float,
    packet_bytes: int,
    rate_mbps: float,
    distance_m: FloatArray | None = None,
    *,
    sensing_dbm: float = -85.0,
    noise_dbm: float = -95.0,
    path_loss: WinnerB1 | None = None,
) -> ModelResult:
    """PDR and loss probabilities per distance, and the CBR (eqs. 1–36 of the paper).

    Parameters
    ----------
    density_per_m : float
        Vehicles per metre (β).
    beacon_hz : float
        Packets per second per vehicle (λ).
    tx_power_dbm : float
        Transmit power (dBm).
    packet_bytes : int
        Packet size B (bytes); the airtime is 40 µs + (B + 30)·8 / R, unrounded, as the model.
    rate_mbps : float
        Data rate R (Mbps).
    distance_m : ndarray, optional
        Transmitter–receiver distances (m); default 0, 25, …, 500.
    """
    pl = path_loss or WinnerB1()
    sigma = pl.shadowing_db
    d = np.arange(0.0, 501.0, 25.0) if distance_m is None else np.asarray(distance_m, float)
    airtime_s = 40e-6 + (packet_bytes + HEADER_BYTES) * 8.0 / (rate_mbps * 1e6)
    grid = _Grid()

    aux = np.arange(-1500.0, 1501.0)
    psr = _sensed(tx_power_dbm - pl.loss_db(aux), sensing_dbm, sigma)
    cbr_u = density_per_m * beacon_hz * airtime_s * psr.sum()  # eq. 34
    cbr = -0.2481 * cbr_u**2 + 0.913 * cbr_u + 0.003844  # eq. 35
    auto = np.correlate(psr, psr, mode="full")[psr.size - 1 :]  # eq. 20, lags >= 0
    auto = auto / auto.max()

    mean_rx = tx_power_dbm - pl.loss_db(d)
    sen_pre = 1.0 - _sensed(mean_rx, sensing_dbm, sigma)  # eq. 12
    pro_pre = np.array(
        [
            grid.mean_fer(grid.signal(m, sigma, sensing_dbm), grid.noise(noise_dbm), rate_mbps)
            for m in mean_rx
        ]
    )  # eq. 24

    spacing = 1.0 / density_per_m
    reach = round(1000.0 * density_per_m) / density_per_m
    to_rx = np.arange(-reach, reach + spacing / 2, spacing)
    to_rx = to_rx[np.abs(to_rx) > spacing / 2]
    det_rx = _sensed(tx_power_dbm - pl.loss_db(to_rx), sensing_dbm, sigma)
    int_mean = tx_power_dbm - pl.loss_db(to_rx)
    denominators = {
        round(float(m), 6): grid.interference_plus_noise(float(m), sigma, noise_dbm)
        for m in int_mean
    }
    rxb_pre = np.zeros(d.size)
    col_pre = np.zeros(d.size)
    for k, dk in enumerate(d):
        to_tx = to_rx + dk
        det_tx = _sensed(tx_power_dbm - pl.loss_db(to_tx), sensing_dbm, sigma)
        busy = 1.0 - cbr * auto[np.minimum(np.round(np.abs(to_tx)).astype(int), auto.size - 1)]
        if pro_pre[k] >= 1.0:
            p_int = np.zeros(to_rx.size)
        else:
            signal = grid.signal(float(mean_rx[k]), sigma, sensing_dbm)
            p_sinr = np.array(
                [
                    grid.mean_fer(signal, denominators[round(float(m), 6)], rate_mbps)
                    for m in int_mean
                ]
            )  # eq. 30
            p_int = (p_sinr - pro_pre[k]) / (1.0 - pro_pre[k])  # eq. 31
        sim_ct = SLOT_S * beacon_hz * det_tx / busy  # eq. 22
        closer = np.abs(to_rx) < dk
        rxb_ct = np.where(closer, sim_ct * det_rx, 0.0)  # eq. 21
        rxb_ht = airtime_s * beacon_hz * det_rx * (1.0 - det_tx) / busy  # eq. 16
        col_ct = np.where(~closer, p_int * sim_ct, 0.0)  # eq. 32
        sim_ht = airtime_s * beacon_hz * (1.0 - det_tx) / busy  # eq. 18
        col_ht = p_int * sim_ht + p_int * sim_ht * (1.0 - det_rx)  # eq. 28
        rxb_pre[k] = 1.0 - np.prod(1.0 - (rxb_ct + rxb_ht))  # eq. 14
        col_pre[k] = 1.0 - np.prod(1.0 - (col_ct + col_ht))  # eq. 26
    sen = sen_pre  # eq. 3
    rxb = rxb_pre * (1.0 - sen_pre)  # eq. 4
    pro = pro_pre * (1.0 - sen_pre) * (1.0 - rxb_pre)  # eq. 5
    col = col_pre * (1.0 - sen_pre) * (1.0 - rxb_pre) * (1.0 - pro_pre)  # eq. 6
    return ModelResult(d, 1.0 - sen - rxb - pro - col, sen, rxb, pro, col, float(cbr))
