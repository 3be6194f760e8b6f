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
    """Why a frame was not decoded at a receiver (``NONE`` when it was).

    The names follow Sepulcre et al., "Analytical Models of the Performance of IEEE 802.11p
    Vehicle to Vehicle Communications", IEEE TVT 71(1), 2022, whose errors are applied in the
    order SEN, RXB, PRO, COL; ``HALF_DUPLEX`` (the receiver was transmitting) is reported
    separately, after SEN and before RXB (see :data:`LOSS_PRECEDENCE`). The numeric values are
    those of version 1 of this enum; the version-1 names remain as aliases for plug-ins written
    against it (``BELOW_SENSITIVITY`` is ``SEN``, ``INTERFERENCE`` is ``COL``, ``BIT_ERRORS`` is
    ``PRO``, ``NOT_SYNCHRONISED`` is ``RXB``), and :func:`channel.reception.as_reception_model`
    maps the causes such a plug-in returns to their version-2 meaning.
    """

    NONE = 0
    SEN = 1
    """Received power below the preamble-detection threshold: the receiver never saw the frame."""
    COL = 2
    """Lost to interference: it would have been decoded without the overlapping frames."""
    PRO = 3
    """Propagation: detected, but not decodable even without interference (threshold receiver:
    below the rate's sensitivity; SINR receiver: the error model's draw fails on the SNR)."""
    HALF_DUPLEX = 4
    """The receiver was transmitting during (part of) the frame."""
    RXB = 5
    """Receiver busy: it was locked on another frame when this one started."""
    QUEUE_FULL = 6
    """The sender's queue was full: the frame never reached the air."""

    BELOW_SENSITIVITY = 1
    INTERFERENCE = 2
    BIT_ERRORS = 3
    NOT_SYNCHRONISED = 5


LOSS_PRECEDENCE: tuple[LossCause, ...] = (
    LossCause.SEN,
    LossCause.HALF_DUPLEX,
    LossCause.RXB,
    LossCause.PRO,
    LossCause.COL,
)
"""When several causes apply at a receiver, the first of these is reported."""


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
    """Decision rule (version 2): is a detected frame decoded at each receiver?

    Preamble detection belongs to the medium (``radio.cca_threshold_dbm``): a receiver locks on
    any preamble at or above it, whatever the data rate, and stays busy for the frame. The
    model then decides, per receiver, from the frame's power and the interference overlapping
    it; its causes are ``NONE``, ``PRO`` (not decodable without interference) or ``COL``
    (interference). The medium overrides them with ``SEN``, ``HALF_DUPLEX`` and ``RXB`` where
    those apply, so the model may decide every receiver it is given.

    Version-1 plug-ins (``sync_threshold_dbm`` and ``decide``) are adapted by
    :func:`channel.reception.as_reception_model`.
    """

    def rate_sensitivity_dbm(self, rate_mbps: float) -> float:
        """The weakest power (dBm) this model decodes at ``rate_mbps`` without interference.

        The threshold receiver's cut; for models without a cut (SINR) a reference level for
        plots and summaries only.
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
            Causes ``NONE``, ``PRO`` or ``COL`` per receiver.
        """
        ...


@runtime_checkable
class ReceptionModelV1(Protocol):
    """Version 1 of the decision rule: the receiver locks only above ``sync_threshold_dbm``.

    Kept so that plug-ins written against it keep working; see
    :func:`channel.reception.as_reception_model` for how they are interpreted now.
    """

    def sync_threshold_dbm(self, rate_mbps: float) -> float:
        """Weakest received power (dBm) at which the model decodes a frame of this rate."""
        ...

    def decide(
        self,
        rx_power_dbm: FloatArray,
        interference_mw: FloatArray,
        rate_mbps: float,
        frame_bytes: int,
        rng: np.random.Generator,
    ) -> Reception:
        """As :meth:`ReceptionModel.decide`, with version-1 causes."""
        ...
