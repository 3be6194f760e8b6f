"""WINNER+ B1 line-of-sight path loss, as Sepulcre et al. (2022) use it for highway V2V.

With effective antenna heights ``h' = h − h_env`` and the breakpoint ``d_BP = 4 h'_t h'_r f_c / c``
(c = 3·10⁸ m/s, as in the published model; 78.5 m at 1.5 m antennas, h_env = 0.5 m, 5.89 GHz),
the loss in dB is, with f_c in GHz,

    PL = 22.7 log10 d + 27 + 20 log10 f_c                                        d < d_BP
    PL = 40 log10 d + 7.56 − 17.3 log10 h'_t − 17.3 log10 h'_r + 2.7 log10 f_c     d ≥ d_BP

after clamping d to at least 3 m, and never below free space
``20 log10 d + 46.4 + 20 log10(f_c / 5 GHz)``. This follows the equations of ``get_PL_SH.m`` in
the authors' repository (msepulcre/IEEE802.11p-model). WINNER+ D5.3 itself uses ``h − 1 m``
and states validity from 10 m; NLOS (street-canyon geometry) is not provided.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from channel.params import Problems, derived, param, raise_if_any, require_finite, require_positive
from channel.path_loss import checked_log10_distance
from channel.protocols import FloatArray

SEPULCRE_C_MPS = 3.0e8
"""Speed of light of the published breakpoint (``c = 3e8``)."""


@dataclass(frozen=True)
class WinnerB1LosPathLoss:
    """WINNER+ B1 LOS, as in Sepulcre et al. 2022: h − 0.5 m, d ≥ 3 m, floored at free space."""

    tx_height_m: float = param(1.5, "transmit antenna height h_t (m, > effective_height_offset_m)")
    rx_height_m: float = param(1.5, "receive antenna height h_r (m, > effective_height_offset_m)")
    effective_height_offset_m: float = param(
        0.5, "environment height subtracted from each antenna (m; WINNER+ D5.3 uses 1.0)"
    )
    min_distance_m: float = param(3.0, "distances below this are clamped to it (m, > 0)")
    free_space_floor: bool = param(True, "floor the loss at free space (boolean)")
    tx_antenna_gain_dbi: float = param(0.0, "transmit antenna gain G_T (dBi)")
    rx_antenna_gain_dbi: float = param(0.0, "receive antenna gain G_R (dBi)")
    _h_t: float = derived()
    _h_r: float = derived()

    def validate(self) -> Problems:
        """Every problem with the parameters, as ``(key, message)``."""
        problems: Problems = []
        require_finite(problems, "effective_height_offset_m", self.effective_height_offset_m)
        require_positive(problems, "min_distance_m", self.min_distance_m)
        for key, h in (("tx_height_m", self.tx_height_m), ("rx_height_m", self.rx_height_m)):
            if not (h - self.effective_height_offset_m > 0.0 and h < math.inf):
                problems.append(
                    (key, f"must exceed effective_height_offset_m "
                          f"({self.effective_height_offset_m!r} m), got {h!r}")
                )  # fmt: skip
        require_finite(problems, "tx_antenna_gain_dbi", self.tx_antenna_gain_dbi)
        require_finite(problems, "rx_antenna_gain_dbi", self.rx_antenna_gain_dbi)
        return problems

    def __post_init__(self) -> None:
        raise_if_any(self.validate())
        object.__setattr__(self, "_h_t", self.tx_height_m - self.effective_height_offset_m)
        object.__setattr__(self, "_h_r", self.rx_height_m - self.effective_height_offset_m)

    def breakpoint_m(self, freq_hz: float) -> float:
        """``d_BP = 4 h'_t h'_r f_c / c`` (m), c = 3·10⁸ m/s."""
        return 4.0 * self._h_t * self._h_r * freq_hz / SEPULCRE_C_MPS

    def loss_db(self, distance_m: FloatArray, freq_hz: float) -> FloatArray:
        """Path loss PL (dB, positive), antenna gains excluded, same shape as ``distance_m``."""
        log_d = checked_log10_distance(distance_m)
        np.maximum(log_d, math.log10(self.min_distance_m), out=log_d)
        log_f = math.log10(freq_hz / 1e9)
        near = 22.7 * log_d + (27.0 + 20.0 * log_f)
        far = 40.0 * log_d + (
            7.56 - 17.3 * math.log10(self._h_t) - 17.3 * math.log10(self._h_r) + 2.7 * log_f
        )
        loss = np.where(log_d < math.log10(self.breakpoint_m(freq_hz)), near, far)
        if self.free_space_floor:
            free = 20.0 * log_d + (46.4 + 20.0 * math.log10(freq_hz / 5e9))
            np.maximum(loss, free, out=loss)
        return loss

    def gain_db(self, distance_m: FloatArray, freq_hz: float) -> FloatArray:
        """Mean path gain ``−PL + G_T + G_R`` (dB), same shape as ``distance_m``."""
        gain = self.loss_db(distance_m, freq_hz)
        np.negative(gain, out=gain)
        gain += self.tx_antenna_gain_dbi + self.rx_antenna_gain_dbi
        return gain
