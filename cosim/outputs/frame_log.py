"""The run's frame log: a frame subscriber streaming its two tables to writers, a block at a time.

``receptions`` has one row per (frame, candidate receiver), written when the frame ends:
``rx_time_s`` is the arrival time (tx end + d/c) where decoded and NaN where lost, ``cause`` a
:class:`channel.protocols.LossCause` value. ``transmissions`` has one row per frame put on the
air (at its tx start) or refused by a full queue (``cause == QUEUE_FULL``, times NaN). Columns
and types are those of :data:`cosim.net.frames.RECEPTION_COLUMNS` and
:data:`cosim.net.frames.FRAME_COLUMNS` (their one home); files add a readable ``cause_name``
after ``cause``.

Rows are buffered until a block of :data:`BLOCK_ROWS` reception rows (or
:data:`FRAME_BLOCK_ROWS` frames) is complete, then handed to the writer and dropped, so the log
holds at most one block whatever the length of the run. Without writers the blocks are kept in
memory (tests, training runs, benchmarks).
"""

from __future__ import annotations

import operator
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import DTypeLike, NDArray

from channel.protocols import LossCause
from cosim.net.frames import FRAME_COLUMNS, FROM_FRAME, RECEPTION_COLUMNS, Frame
from cosim.outputs.table_io import MemoryWriter, NullWriter, TableWriter, TeeWriter, read_back
from cosim.outputs.table_read import iter_table

BLOCK_ROWS = 65_536
"""Reception rows per block (one Parquet row group; ~4 MB of columns)."""
FRAME_BLOCK_ROWS = 16_384
"""Transmission rows per block."""

PER_RECEIVER: tuple[str, ...] = tuple(c for c in RECEPTION_COLUMNS if c not in FROM_FRAME)
"""Reception columns passed as arrays to ``on_receptions``, in that order."""
_FROM_FRAME_GETTER = operator.attrgetter(*FROM_FRAME)
_FRAME_ROW_GETTER = operator.attrgetter(*(c for c in FRAME_COLUMNS if c != "cause"))


def cause_names(cause: NDArray[Any]) -> NDArray[np.object_]:
    """Lower-case :class:`LossCause` names of ``cause`` values (shape kept)."""
    table = np.empty(max(c.value for c in LossCause) + 1, dtype=object)
    for c in LossCause:  # canonical members only (aliases are not iterated)
        table[c.value] = c.name.lower()
    return table[np.asarray(cause, dtype=np.intp)]


def with_cause_names(columns: Mapping[str, NDArray[Any]]) -> dict[str, NDArray[Any]]:
    """Columns with a readable ``cause_name`` after the numeric ``cause``."""
    out: dict[str, NDArray[Any]] = {}
    for name, values in columns.items():
        out[name] = values
        if name == "cause":
            out["cause_name"] = cause_names(values)
    return out


def file_dtypes(dtypes: Mapping[str, DTypeLike]) -> dict[str, DTypeLike]:
    """Column types of a log's file: ``dtypes`` with ``cause_name`` (strings) after ``cause``."""
    out: dict[str, DTypeLike] = {}
    for name, dt in dtypes.items():
        out[name] = dt
        if name == "cause":
            out["cause_name"] = object
    return out


RECEPTION_FILE_COLUMNS = file_dtypes(RECEPTION_COLUMNS)
"""Columns of ``frames.csv`` / ``frames.parquet``."""
FRAME_FILE_COLUMNS: dict[str, DTypeLike] = dict(FRAME_COLUMNS)
"""Columns of ``transmissions.csv`` / ``transmissions.parquet``: those of the table (a numeric
``cause`` only, as in earlier versions)."""


class FrameLog:
    """Records of a run as they happen, streamed to two table writers a block at a time.

    Parameters
    ----------
    wants_out_of_range : bool
        Also get a ``BELOW_SENSITIVITY`` row for every station outside a frame's power cut-off.
    receptions, transmissions : TableWriter, optional
        Where the blocks go (files get ``cause_name`` in the receptions); default: kept in
        memory and returned by :meth:`receptions` / :meth:`frames`.
    """

    def __init__(
        self,
        wants_out_of_range: bool = False,
        *,
        receptions: TableWriter | None = None,
        transmissions: TableWriter | None = None,
    ) -> None:
        self.wants_out_of_range = wants_out_of_range
        self._rx_writer: TableWriter = receptions if receptions is not None else MemoryWriter()
        self._tx_writer: TableWriter = (
            transmissions if transmissions is not None else MemoryWriter()
        )
        self._names_in_file = receptions is not None
        self._discard_receptions = isinstance(self._rx_writer, NullWriter)
        self._pending: list[tuple[Any, ...]] = []
        self._pending_rows = 0
        self._rows_written = 0
        self._frame_rows: list[tuple[Any, ...]] = []
        self._finished = False

    def on_frame(self, frame: Frame, cause: LossCause = LossCause.NONE) -> None:
        """Append one row to the transmission table."""
        self._frame_rows.append((*_FRAME_ROW_GETTER(frame), int(cause)))
        if len(self._frame_rows) >= FRAME_BLOCK_ROWS:
            self._flush_frames()

    def on_receptions(self, frame: Frame, *per_receiver: NDArray[Any]) -> None:
        """Append one row per receiver of ``frame``.

        ``per_receiver`` are the arrays of :data:`PER_RECEIVER` (shape (n,) each), as the
        medium passes them; they are buffered by reference until the block is written.
        """
        n = per_receiver[0].shape[0]
        if n == 0:
            return
        if self._finished:
            raise RuntimeError("the frame log is finished")
        if self._discard_receptions:  # outputs.frames = "none": only the count is kept
            self._rows_written += n
            return
        self._pending.append((*_FROM_FRAME_GETTER(frame), n, *per_receiver))
        self._pending_rows += n
        if self._pending_rows >= BLOCK_ROWS:
            self._flush_receptions()

    def _flush_receptions(self) -> None:
        pending = self._pending
        if not pending:
            return
        counts = [p[len(FROM_FRAME)] for p in pending]
        block: dict[str, NDArray[Any]] = {}
        for k, name in enumerate(FROM_FRAME):
            values = np.asarray([p[k] for p in pending], dtype=RECEPTION_COLUMNS[name])
            block[name] = np.repeat(values, counts)
        for k, name in enumerate(PER_RECEIVER, start=len(FROM_FRAME) + 1):
            block[name] = np.concatenate([p[k] for p in pending]).astype(
                RECEPTION_COLUMNS[name], copy=False
            )
        ordered = {name: block[name] for name in RECEPTION_COLUMNS}
        self._rx_writer.write(with_cause_names(ordered) if self._names_in_file else ordered)
        self._rows_written += self._pending_rows
        self._pending = []
        self._pending_rows = 0

    def _flush_frames(self) -> None:
        rows = self._frame_rows
        if not rows:
            return
        columns = list(zip(*rows, strict=True))
        block = {
            name: np.asarray(values, dtype=dt)
            for (name, dt), values in zip(FRAME_COLUMNS.items(), columns, strict=True)
        }
        self._tx_writer.write(block)
        self._frame_rows = []

    @property
    def n_receptions(self) -> int:
        """Number of reception rows so far."""
        return self._rows_written + self._pending_rows

    def finish(self) -> None:
        """Write the last blocks and close the writers (idempotent; no rows may follow)."""
        if self._finished:
            return
        self._flush_receptions()
        self._flush_frames()
        self._rx_writer.close()
        self._tx_writer.close()
        self._finished = True

    def frames(self) -> dict[str, NDArray[Any]]:
        """Transmission table: columns of :data:`FRAME_COLUMNS`, shape (rows,) each.

        A log streamed to files is finished and read back from its file (the whole table in
        memory: for small runs and tests).
        """
        return self._table(self._tx_writer, FRAME_COLUMNS, self._flush_frames)

    def receptions(self, columns: Sequence[str] | None = None) -> dict[str, NDArray[Any]]:
        """Reception table: columns of :data:`RECEPTION_COLUMNS` (only ``columns`` if given),
        shape (rows,) each (as :meth:`frames`, a streamed log is finished and read back)."""
        dtypes = (
            RECEPTION_COLUMNS
            if columns is None
            else {name: RECEPTION_COLUMNS[name] for name in columns}
        )
        return self._table(self._rx_writer, dtypes, self._flush_receptions)

    def iter_receptions(self, columns: Sequence[str]) -> Iterator[dict[str, NDArray[Any]]]:
        """The reception table's ``columns``, a block at a time: a streamed Parquet or CSV log
        is read back block by block, so memory is bounded by a block, not by the run."""
        writer = self._rx_writer
        if isinstance(writer, (MemoryWriter, TeeWriter)) or writer.path is None:
            yield self.receptions(columns)
            return
        self.finish()
        dtypes = {name: RECEPTION_COLUMNS[name] for name in columns}
        yield from iter_table(writer.path, dtypes, columns=columns)

    def _table(
        self, writer: TableWriter, dtypes: Mapping[str, DTypeLike], flush: Any
    ) -> dict[str, NDArray[Any]]:
        if isinstance(writer, MemoryWriter):
            flush()
            return writer.table(dtypes)
        self.finish()
        return read_back(writer, dtypes)
