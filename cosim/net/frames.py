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


class _Columns:
    """Growable NumPy column arrays (capacity doubles), appended a block of rows at a time."""

    def __init__(self, dtypes: dict[str, DTypeLike], capacity: int = 1024) -> None:
        self._cols: dict[str, NDArray[Any]] = {
            name: np.empty(capacity, dtype=dt) for name, dt in dtypes.items()
        }
        self.size = 0
        self._capacity = capacity

    def reserve(self, n: int) -> int:
        """Make room for ``n`` more rows; return the index of the first one."""
        start = self.size
        need = start + n
        if need > self._capacity:
            cap = max(need, 2 * self._capacity)
            for name, col in self._cols.items():
                grown = np.empty(cap, dtype=col.dtype)
                grown[:start] = col[:start]
                self._cols[name] = grown
            self._capacity = cap
        self.size = need
        return start

    @property
    def columns(self) -> dict[str, NDArray[Any]]:
        """The full backing arrays (write rows ``[start, start + n)`` after reserve)."""
        return self._cols

    def export(self) -> dict[str, NDArray[Any]]:
        """Copies of the filled part of every column."""
        return {name: col[: self.size].copy() for name, col in self._cols.items()}


_ROW_COLUMNS: dict[str, DTypeLike] = {
    "frame_id": np.int64,
    "receiver": np.int32,
    "rx_time_s": np.float64,
    "cause": np.int8,
    "distance_m": np.float64,
    "rx_power_dbm": np.float64,
    "sinr_db": np.float64,
}

_ROW_COLUMNS_AFTER_ID = ("receiver", "rx_time_s", "cause", "distance_m", "rx_power_dbm", "sinr_db")
_FLUSH_FRAMES = 256
"""Frames whose reception arrays are buffered before being copied into the columns."""

RECEPTION_COLUMNS: tuple[str, ...] = (
    "frame_id",
    "sender",
    "receiver",
    "created_s",
    "tx_start_s",
    "rx_time_s",
    "cause",
    "distance_m",
    "rx_power_dbm",
    "sinr_db",
)
"""Columns of :meth:`FrameLog.receptions`, one row per (frame, candidate receiver)."""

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
"""Columns of :meth:`FrameLog.frames`, one row per frame sent or dropped at the queue."""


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


class FrameLog:
    """Records of a run, appended as they happen, exported as dicts of NumPy arrays.

    ``receptions`` has one row per (frame, candidate receiver), written when the frame ends:
    ``rx_time_s`` is the arrival time (tx end + d/c) where decoded and NaN where lost, ``cause`` a
    :class:`channel.protocols.LossCause` value. ``frames`` has one row per frame put on the air
    (written at its tx start) or refused by a full queue (``cause == QUEUE_FULL``, times NaN).
    Reception rows store the per-receiver columns; ``sender``, ``created_s`` and ``tx_start_s``
    are joined from the frame table on export.

    Parameters
    ----------
    wants_out_of_range : bool
        Also write a ``SEN`` row for every active station outside a frame's power cut-off.
    """

    def __init__(self, wants_out_of_range: bool = False) -> None:
        self.wants_out_of_range = wants_out_of_range
        self._rx = _Columns(_ROW_COLUMNS, 4096)
        self._pending: list[tuple[Any, ...]] = []
        self._pending_rows = 0
        self._frame_rows: list[
            tuple[int, int, int, float, float, float, float, float, int, int]
        ] = []

    def on_frame(self, frame: Frame, cause: LossCause = LossCause.NONE) -> None:
        """Append one row to the frame table."""
        self._frame_rows.append(
            (
                frame.frame_id,
                frame.sender,
                frame.size_bytes,
                frame.rate_mbps,
                math.nan if frame.tx_power_dbm is None else frame.tx_power_dbm,
                frame.created_s,
                frame.tx_start_s,
                frame.tx_end_s,
                frame.backoff_slots,
                int(cause),
            )
        )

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
        """Append one row per receiver of ``frame`` (all arrays shape (n,)).

        The arrays are buffered by reference and copied into the columns in batches of
        256 frames: do not modify them after the call.
        """
        n = receiver.shape[0]
        if n == 0:
            return
        self._pending.append(
            (frame.frame_id, n, receiver, rx_time_s, cause, distance_m, rx_power_dbm, sinr_db)
        )
        self._pending_rows += n
        if len(self._pending) >= _FLUSH_FRAMES:
            self._flush()

    def _flush(self) -> None:
        """Move the pending per-frame arrays into the column arrays (one concatenate each)."""
        pending = self._pending
        if not pending:
            return
        i = self._rx.reserve(self._pending_rows)
        j = i + self._pending_rows
        c = self._rx.columns
        fids, counts = zip(*((p[0], p[1]) for p in pending), strict=True)
        c["frame_id"][i:j] = np.repeat(np.asarray(fids, dtype=np.int64), counts)
        for k, name in enumerate(_ROW_COLUMNS_AFTER_ID, start=2):
            np.concatenate([p[k] for p in pending], out=c[name][i:j], casting="same_kind")
        self._pending = []
        self._pending_rows = 0

    @property
    def n_receptions(self) -> int:
        """Number of reception rows so far."""
        return self._rx.size + self._pending_rows

    def frames(self) -> dict[str, NDArray[Any]]:
        """Frame table: columns of :data:`FRAME_COLUMNS`, shape (rows,) each, in tx-start order."""
        rows = self._frame_rows
        return {
            name: np.array([row[k] for row in rows], dtype=dt)
            for k, (name, dt) in enumerate(FRAME_COLUMNS.items())
        }

    def receptions(self) -> dict[str, NDArray[Any]]:
        """Reception table: columns of :data:`RECEPTION_COLUMNS`, shape (rows,) each."""
        self._flush()
        rows = self._rx.export()
        frames = self.frames()
        fids = frames["frame_id"]
        lookup = np.full(int(fids.max()) + 1 if fids.size else 0, -1, dtype=np.int64)
        lookup[fids] = np.arange(fids.size)
        at = lookup[rows["frame_id"]]
        joined = {
            "sender": frames["sender"][at],
            "created_s": frames["created_s"][at],
            "tx_start_s": frames["tx_start_s"][at],
        }
        return {name: rows[name] if name in rows else joined[name] for name in RECEPTION_COLUMNS}
