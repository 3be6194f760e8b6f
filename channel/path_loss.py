"""Large-scale path-loss models: free space (Friis), log-distance and two-ray ground.

All return the mean path gain ``10 log10(P_r / P_t)`` in dB (negative), antenna gains
included, vectorised over receivers. Distances must be strictly positive; the check is one
``min()`` over the array so it costs little on the per-frame hot path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from channel.errors import ChannelParameterError
from channel.params import Problems, derived, param, raise_if_any, require_finite, require_positive
from channel.protocols import FloatArray

SPEED_OF_LIGHT_MPS = 299_792_458.0


def free_space_gain_at_1m_db(freq_hz: float) -> float:
    """``20 log10(λ / 4π)`` with ``λ = c / f``: free-space gain at 1 m (dB, isotropic antennas)."""
    if not freq_hz > 0.0:
        raise ChannelParameterError([("freq_hz", f"must be > 0 Hz, got {freq_hz!r}")])
    return 20.0 * math.log10(SPEED_OF_LIGHT_MPS / (4.0 * math.pi * freq_hz))


def checked_log10_distance(distance_m: FloatArray) -> FloatArray:
    """``log10(distance_m)`` as a new float64 array, after checking every distance is > 0.

    Raises
    ------
    ChannelParameterError
        If any distance is ≤ 0 or NaN (key ``distance_m``).
    """
    d = np.asarray(distance_m, dtype=np.float64)
    if d.size and not d.min() > 0.0:
        bad = d[~(d > 0.0)]
        raise ChannelParameterError(
            [
                (
                    "distance_m",
                    f"distances must be > 0 m; got {bad.size} bad value(s), e.g. {bad[0]!r}",
                )
            ]
        )
    return np.log10(d)


def _check_antennas(problems: Problems, tx_gain_dbi: float, rx_gain_dbi: float) -> None:
    require_finite(problems, "tx_antenna_gain_dbi", tx_gain_dbi)
    require_finite(problems, "rx_antenna_gain_dbi", rx_gain_dbi)


@dataclass(frozen=True)
class FriisPathLoss:
    """Free space with a path-loss exponent: ``P_L = λ² G_T G_R / ((4π)² d^α)``, ``λ = c/f``.

    With ``α = 2`` this is Friis' equation: 47.86 dB loss at 1 m and 5.9 GHz. The paper's
    ``λ = 2πf`` is a misprint for ``λ = c/f``.
    """

    path_loss_exponent: float = param(2.0, "path-loss exponent α (dimensionless, > 0)")
    tx_antenna_gain_dbi: float = param(0.0, "transmit antenna gain G_T (dBi)")
    rx_antenna_gain_dbi: float = param(0.0, "receive antenna gain G_R (dBi)")
    _minus_10_alpha: float = derived()
    _antenna_db: float = derived()

    def validate(self) -> Problems:
        """Every problem with the parameters, as ``(key, message)``."""
        problems: Problems = []
        require_positive(problems, "path_loss_exponent", self.path_loss_exponent)
        _check_antennas(problems, self.tx_antenna_gain_dbi, self.rx_antenna_gain_dbi)
        return problems

    def __post_init__(self) -> None:
        raise_if_any(self.validate())
        object.__setattr__(self, "_minus_10_alpha", -10.0 * self.path_loss_exponent)
        object.__setattr__(self, "_antenna_db", self.tx_antenna_gain_dbi + self.rx_antenna_gain_dbi)

    def gain_db(self, distance_m: FloatArray, freq_hz: float) -> FloatArray:
        """Mean path gain (dB), same shape as ``distance_m`` (see ``PathLossModel``)."""
        gain = checked_log10_distance(distance_m)
        gain *= self._minus_10_alpha
        gain += free_space_gain_at_1m_db(freq_hz) + self._antenna_db
        return gain


@dataclass(frozen=True)
class LogDistancePathLoss:
    """Log-distance: ``PL(d) = PL(d0) + 10 n log10(d / d0)`` for ``d ≥ d0``, ``PL(d0)`` below.

    ``PL(d0)`` defaults to the free-space (Friis, α = 2) loss at ``d0`` for the carrier
    frequency of the call. Distances below ``d0`` get the reference loss (as ns-3 does): the
    formula would otherwise predict gain rising without bound as ``d → 0``.
    """

    exponent: float = param(3.0, "path-loss exponent n (dimensionless, > 0)")
    reference_distance_m: float = param(1.0, "reference distance d0 (m, > 0)")
    reference_loss_db: float | None = param(
        None, "loss at d0 (dB); None: free-space loss at d0 for the frequency"
    )
    tx_antenna_gain_dbi: float = param(0.0, "transmit antenna gain G_T (dBi)")
    rx_antenna_gain_dbi: float = param(0.0, "receive antenna gain G_R (dBi)")
    _minus_10n: float = derived()
    _log10_d0: float = derived()
    _antenna_db: float = derived()

    def validate(self) -> Problems:
        """Every problem with the parameters, as ``(key, message)``."""
        problems: Problems = []
        require_positive(problems, "exponent", self.exponent)
        require_positive(problems, "reference_distance_m", self.reference_distance_m)
        if self.reference_loss_db is not None:
            require_finite(problems, "reference_loss_db", self.reference_loss_db)
        _check_antennas(problems, self.tx_antenna_gain_dbi, self.rx_antenna_gain_dbi)
        return problems

    def __post_init__(self) -> None:
        raise_if_any(self.validate())
        object.__setattr__(self, "_minus_10n", -10.0 * self.exponent)
        object.__setattr__(self, "_log10_d0", math.log10(self.reference_distance_m))
        object.__setattr__(self, "_antenna_db", self.tx_antenna_gain_dbi + self.rx_antenna_gain_dbi)

    def reference_gain_db(self, freq_hz: float) -> float:
        """``-PL(d0)`` (dB) at this frequency, antenna gains excluded."""
        if self.reference_loss_db is not None:
            return -self.reference_loss_db
        return free_space_gain_at_1m_db(freq_hz) - 20.0 * self._log10_d0

    def gain_db(self, distance_m: FloatArray, freq_hz: float) -> FloatArray:
        """Mean path gain (dB), same shape as ``distance_m`` (see ``PathLossModel``)."""
        excess = checked_log10_distance(distance_m)
        excess -= self._log10_d0
        np.maximum(excess, 0.0, out=excess)
        excess *= self._minus_10n
        excess += self.reference_gain_db(freq_hz) + self._antenna_db
        return excess


@dataclass(frozen=True)
class TwoRayGroundPathLoss:
    """Two-ray ground reflection: Friis below the crossover, ``G h_t² h_r² / d⁴`` beyond it.

    The crossover distance ``d_c = 4π h_t h_r / λ`` is where the two branches are equal, so the
    gain is continuous (its slope jumps from −20 to −40 dB/decade there).
    """

    tx_height_m: float = param(1.5, "transmit antenna height above ground h_t (m, > 0)")
    rx_height_m: float = param(1.5, "receive antenna height above ground h_r (m, > 0)")
    tx_antenna_gain_dbi: float = param(0.0, "transmit antenna gain G_T (dBi)")
    rx_antenna_gain_dbi: float = param(0.0, "receive antenna gain G_R (dBi)")
    _heights_db: float = derived()
    _antenna_db: float = derived()

    def validate(self) -> Problems:
        """Every problem with the parameters, as ``(key, message)``."""
        problems: Problems = []
        require_positive(problems, "tx_height_m", self.tx_height_m)
        require_positive(problems, "rx_height_m", self.rx_height_m)
        _check_antennas(problems, self.tx_antenna_gain_dbi, self.rx_antenna_gain_dbi)
        return problems

    def __post_init__(self) -> None:
        raise_if_any(self.validate())
        object.__setattr__(
            self, "_heights_db", 20.0 * math.log10(self.tx_height_m * self.rx_height_m)
        )
        object.__setattr__(self, "_antenna_db", self.tx_antenna_gain_dbi + self.rx_antenna_gain_dbi)

    def crossover_distance_m(self, freq_hz: float) -> float:
        """``d_c = 4π h_t h_r f / c`` (m)."""
        return 4.0 * math.pi * self.tx_height_m * self.rx_height_m * freq_hz / SPEED_OF_LIGHT_MPS

    def gain_db(self, distance_m: FloatArray, freq_hz: float) -> FloatArray:
        """Mean path gain (dB), same shape as ``distance_m`` (see ``PathLossModel``)."""
        log_d = checked_log10_distance(distance_m)
        friis = free_space_gain_at_1m_db(freq_hz) - 20.0 * log_d
        ground = self._heights_db - 40.0 * log_d
        # Beyond d_c the ground branch is the smaller of the two, below it Friis is.
        gain = np.minimum(friis, ground, out=friis)
        gain += self._antenna_db
        return gain
