"""Frames on the air and the per-frame / per-(frame, receiver) records of a run."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import DTypeLike, NDArray

from channel.protocols import LossCause

IndexArray = NDArray[np.intp]
"""Station indices (``0 .. N-1``)."""


@dataclass(slots=True, eq=False)
class Frame:
    """One broadcast MAC frame.

    Attributes
    ----------
    frame_id : int
        Unique id within the medium (0, 1, 2, ... in order of ``send``).
    sender : int
        Index of the sending station.
    size_bytes : int
        PSDU length on air (bytes).
    rate_mbps : float
        802.11p data rate of this frame (Mbps).
    payload : object
        Opaque content (the kernel puts a sensor sample here).
    created_s : float
        Time the frame was handed to the MAC (s).
    tx_start_s, tx_end_s : float
        Start and end of its transmission at the sender (s); NaN until it goes on air.
    backoff_slots : int
        Backoff it waited for, in slots (drawn for it, or the sender's post-transmission
        backoff it arrived during); ``-1`` when it got immediate access.
    tx_power_dbm : float or None
        Transmit power of this frame (dBm); the medium always sets it (the station's power when
        the frame did not choose one); ``None`` only for frames made outside a medium.
    """

    frame_id: int
    sender: int
    size_bytes: int
    rate_mbps: float
    payload: Any
    created_s: float
    tx_start_s: float = math.nan
    tx_end_s: float = math.nan
    backoff_slots: int = -1
    tx_power_dbm: float | None = None


@dataclass(slots=True)
class StationCounters:
    """Per-station MAC counters.

    Attributes
    ----------
    queued : int
        Frames accepted into the queue.
    dropped : int
        Frames refused because the queue was full (cause ``QUEUE_FULL``).
    transmitted : int
        Frames put on the air.
    """

    queued: int = 0
    dropped: int = 0
    transmitted: int = 0


RECEPTION_COLUMNS: dict[str, DTypeLike] = {
    "frame_id": np.int64,
    "sender": np.int32,
    "receiver": np.int32,
    "created_s": np.float64,
    "tx_start_s": np.float64,
    "rx_time_s": np.float64,
    "cause": np.int8,
    "distance_m": np.float64,
    "rx_power_dbm": np.float64,
    "sinr_db": np.float64,
}
"""Columns of the reception log and their types, one row per (frame, candidate receiver).

The columns of :data:`FROM_FRAME` come from the :class:`Frame`; the others are the arrays of
:meth:`FrameSubscriber.on_receptions`, in this order."""

FROM_FRAME: tuple[str, ...] = ("frame_id", "sender", "created_s", "tx_start_s")
"""Reception columns taken from the frame (attributes of the same name)."""

FRAME_COLUMNS: dict[str, DTypeLike] = {
    "frame_id": np.int64,
    "sender": np.int32,
    "size_bytes": np.int32,
    "rate_mbps": np.float64,
    "tx_power_dbm": np.float64,
    "created_s": np.float64,
    "tx_start_s": np.float64,
    "tx_end_s": np.float64,
    "backoff_slots": np.int32,
    "cause": np.int8,
}
"""Columns of the transmission log and their types, one row per frame sent or dropped at the
queue; every column but ``cause`` is the :class:`Frame` attribute of the same name."""


class FrameSubscriber(Protocol):
    """What the medium tells about frames: the frame log is one subscriber, streams are others.

    Attributes
    ----------
    wants_out_of_range : bool
        Whether :meth:`on_receptions` should also get a ``SEN`` row for every active station
        outside a frame's power cut-off (costs a row per station and frame).
    """

    wants_out_of_range: bool

    def on_frame(self, frame: Frame, cause: LossCause) -> None:
        """A frame went on the air (``cause`` NONE, at its tx start) or was refused by a full
        queue (``QUEUE_FULL``, times NaN)."""
        ...

    def on_receptions(
        self,
        frame: Frame,
        receiver: IndexArray,
        rx_time_s: NDArray[np.float64],
        cause: NDArray[np.int8],
        distance_m: NDArray[np.float64],
        rx_power_dbm: NDArray[np.float64],
        sinr_db: NDArray[np.float64],
    ) -> None:
        """Outcome of ``frame`` at each receiver, at its tx end (arrays of shape (n,), owned by
        the caller's frame: copy them before modifying)."""
        ...
