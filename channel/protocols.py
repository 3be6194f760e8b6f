"""The three stages of a radio channel, as structural types.

A transmitted frame is handled by one call per stage over all its candidate receivers at once:

1. :class:`PathLossModel` turns distances into mean path gains (dB).
2. :class:`FadingModel` draws one small-scale power gain per link for this frame.
3. :class:`ReceptionModel` decides, per receiver, whether the frame is decoded and why not.

Any class with these methods (and a frozen-dataclass ``Params`` describing its parameters, see
:mod:`channel.registry`) can be named in a scenario, by its registered name or as
``"package.module:Class"``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class LossCause(enum.IntEnum):
    """Why a frame was not decoded at a receiver (``NONE`` when it was)."""

    NONE = 0
    BELOW_SENSITIVITY = 1
    """Received power below what the receiver can decode at this rate."""
    INTERFERENCE = 2
    """Enough power, but overlapping frames pushed the SINR below what the rate tolerates."""
    BIT_ERRORS = 3
    """The error-rate model's draw failed (SINR model only)."""
    HALF_DUPLEX = 4
    """The receiver was transmitting during (part of) the frame."""
    NOT_SYNCHRONISED = 5
    """The receiver was already locked on to another frame when this one started."""
    QUEUE_FULL = 6
    """The sender's queue was full: the frame never reached the air."""


@dataclass(frozen=True, slots=True)
class Reception:
    """Per-receiver outcome of one frame.

    Attributes
    ----------
    decoded : ndarray of bool, shape (n,)
        True where the frame was decoded.
    cause : ndarray of int8, shape (n,)
        A :class:`LossCause` value per receiver (``NONE`` where decoded).
    sinr_db : ndarray of float, shape (n,)
        Signal to interference-plus-noise ratio the decision used (dB). Models without a
        noise floor report the signal-to-interference ratio (``inf`` without interferers).
    """

    decoded: BoolArray
    cause: NDArray[np.int8]
    sinr_db: FloatArray


@runtime_checkable
class PathLossModel(Protocol):
    """Large-scale propagation: mean path gain as a function of distance."""

    def gain_db(self, distance_m: FloatArray, freq_hz: float) -> FloatArray:
        """Mean path gain in dB (negative for a loss), antenna gains included.

        Parameters
        ----------
        distance_m : ndarray, shape (n,)
            Transmitter–receiver distances (m), strictly positive.
        freq_hz : float
            Carrier frequency (Hz).

        Returns
        -------
        ndarray, shape (n,)
            ``10 log10(P_r / P_t)`` before fading (dB).
        """
        ...


@runtime_checkable
class FadingModel(Protocol):
    """Small-scale fading: a linear power gain ζ with E[ζ] = 1, drawn per frame and link."""

    def power_gain(self, rng: np.random.Generator, size: int) -> FloatArray:
        """Draw ``size`` independent power gains ζ (linear, mean 1).

        Parameters
        ----------
        rng : numpy.random.Generator
            The caller's stream (one per transmitting link set); the model keeps no state.
        size : int
            Number of links (receivers) for this frame.

        Returns
        -------
        ndarray, shape (size,)
            Power gains ζ ≥ 0 (linear).
        """
        ...


@runtime_checkable
class ReceptionModel(Protocol):
    """Decision rule: is a frame decoded at each receiver?"""

    def sync_threshold_dbm(self, rate_mbps: float) -> float:
        """Weakest received power (dBm) at which a receiver locks on to a frame of this rate.

        Below it the frame is only energy on the medium (it counts as interference and towards
        energy-detection carrier sense, but the receiver never starts decoding it).
        """
        ...

    def decide(
        self,
        rx_power_dbm: FloatArray,
        interference_mw: FloatArray,
        rate_mbps: float,
        frame_bytes: int,
        rng: np.random.Generator,
    ) -> Reception:
        """Decide reception of one frame at ``n`` receivers.

        Parameters
        ----------
        rx_power_dbm : ndarray, shape (n,)
            Received power of the wanted frame, fading included (dBm).
        interference_mw : ndarray, shape (n,)
            Peak summed power of other frames overlapping it at each receiver (mW, ≥ 0).
        rate_mbps : float
            802.11p data rate of the frame (Mbps), one of :data:`channel.rates.RATES_MBPS`.
        frame_bytes : int
            PSDU length on air (bytes).
        rng : numpy.random.Generator
            Stream for stochastic decisions (bit errors); deterministic models ignore it.

        Returns
        -------
        Reception
        """
        ...
