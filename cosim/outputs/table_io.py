"""Column tables on disk, CSV or Parquet: the streaming writers.

A *table* is a mapping of column name to a 1-D array, all of one length. Writers take it a
block of rows at a time and never keep earlier blocks: a CSV writer appends the text of each
block to the open file, a Parquet writer (pyarrow) writes each block as a row group. Both write
to ``<name>.part`` and rename it to the final name when closed, so a table that exists is
complete (and lives inside the run's staging directory, published whole).

CSV text is that of :func:`cosim.outputs.tables.format_column` (integers as such, floats with 10
significant digits, NaN as an empty field), so streamed files equal those written in one piece.

:mod:`cosim.outputs.table_read` reads either format back.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol, TextIO

import numpy as np
from numpy.typing import DTypeLike, NDArray

from cosim.outputs.table_read import read_table
from cosim.outputs.tables import format_column

Table = Mapping[str, NDArray[Any]]
CSV_BLOCK_ROWS = 4096
"""Rows formatted at once by the CSV writer (bounds the text held in memory)."""


class TableWriter(Protocol):
    """Receives a table a block of rows at a time."""

    path: Path | None

    def write(self, block: Table) -> None:
        """Append the rows of ``block`` (columns in the writer's order)."""
        ...

    def close(self) -> None:
        """Finish the file (idempotent)."""
        ...


class CsvWriter:
    """A CSV file written a block at a time (header on the first block).

    Parameters
    ----------
    path : Path
        Final file name (``.csv``).
    names : sequence of str
        Columns, in order.
    """

    def __init__(self, path: Path, names: Sequence[str]) -> None:
        self.path: Path | None = path
        self._final = path
        self.names = tuple(names)
        self._part = path.with_name(path.name + ".part")
        self._handle: TextIO | None = self._part.open("w", encoding="utf-8", newline="")
        self._handle.write(",".join(self.names) + "\n")

    def write(self, block: Table) -> None:
        """Append ``block``'s rows as CSV text."""
        if self._handle is None:
            raise ValueError(f"{self.path} is closed")
        n = _length(block, self.names)
        for start in range(0, n, CSV_BLOCK_ROWS):
            stop = min(n, start + CSV_BLOCK_ROWS)
            texts = [format_column(np.asarray(block[c])[start:stop]) for c in self.names]
            self._handle.write("".join(",".join(row) + "\n" for row in zip(*texts, strict=True)))

    def close(self) -> None:
        """Flush, close and rename to the final name."""
        if self._handle is None:
            return
        self._handle.close()
        self._handle = None
        os.replace(self._part, self._final)


class ParquetWriter:
    """A Parquet file written one row group per block (pyarrow).

    Parameters
    ----------
    path : Path
        Final file name (``.parquet``).
    dtypes : mapping of str to dtype
        Columns in order and their NumPy types; ``object`` columns are stored as
        dictionary-encoded strings.
    """

    def __init__(self, path: Path, dtypes: Mapping[str, DTypeLike]) -> None:
        import pyarrow as pa

        self.path: Path | None = path
        self._final = path
        self._pa = pa
        self.names = tuple(dtypes)
        self.schema = pa.schema([(name, _arrow_type(pa, dt)) for name, dt in dtypes.items()])
        self._part = path.with_name(path.name + ".part")
        self._writer: Any = None
        self._closed = False

    def _open(self) -> Any:
        import pyarrow.parquet as pq

        return pq.ParquetWriter(self._part, self.schema, compression="zstd")

    def write(self, block: Table) -> None:
        """Write ``block`` as one row group."""
        pa = self._pa
        if self._closed:
            raise ValueError(f"{self.path} is closed")
        if self._writer is None:
            self._writer = self._open()
        _length(block, self.names)
        arrays = [
            _arrow_array(pa, block[name], field.type)
            for name, field in zip(self.names, self.schema, strict=True)
        ]
        self._writer.write_table(pa.Table.from_arrays(arrays, schema=self.schema))

    def close(self) -> None:
        """Write the footer and rename to the final name (an empty table if nothing came)."""
        if self._closed:
            return
        if self._writer is None:
            self._writer = self._open()
        self._writer.close()
        os.replace(self._part, self._final)
        self._closed = True


class MemoryWriter:
    """Keeps every block in memory (the default of in-memory logs)."""

    path: Path | None = None

    def __init__(self) -> None:
        self._blocks: list[dict[str, NDArray[Any]]] = []

    def write(self, block: Table) -> None:
        """Keep ``block``."""
        self._blocks.append(dict(block))

    def close(self) -> None:
        """Nothing to finish: the blocks stay readable."""

    def table(self, dtypes: Mapping[str, DTypeLike]) -> dict[str, NDArray[Any]]:
        """All blocks so far as one table of the columns ``dtypes`` (typed even when empty)."""
        if not self._blocks:
            return {name: np.empty(0, dtype=dt) for name, dt in dtypes.items()}
        if len(self._blocks) == 1:
            return {name: self._blocks[0][name] for name in dtypes}
        return {name: np.concatenate([b[name] for b in self._blocks]) for name in dtypes}


class RawWriter:
    """Fixed-width binary records of a table's numeric columns, appended a block at a time.

    The exact copy kept beside a CSV file (whose text rounds floats to 10 digits) so that the
    run can read its own log back bit for bit; :meth:`discard` removes it before publishing.
    """

    def __init__(self, path: Path, dtypes: Mapping[str, DTypeLike]) -> None:
        self.path: Path | None = path
        self.dtype = np.dtype([(n, dt) for n, dt in dtypes.items() if np.dtype(dt).kind != "O"])
        path.parent.mkdir(parents=True, exist_ok=True)
        self._handle: Any = path.open("wb")

    def write(self, block: Table) -> None:
        """Append ``block``'s numeric columns."""
        names = self.dtype.names or ()
        records = np.empty(_length(block, names), dtype=self.dtype)
        for name in names:
            records[name] = block[name]
        self._handle.write(records.tobytes())

    def close(self) -> None:
        """Close the file (it stays readable)."""
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def read(self, names: Sequence[str]) -> dict[str, NDArray[Any]]:
        """Columns ``names`` of every row written (a copy in memory)."""
        self.close()
        if self.path is None:
            raise RuntimeError("the exact copy was discarded")
        if self.path.stat().st_size == 0:
            return {n: np.empty(0, dtype=self.dtype[n]) for n in names}
        records = np.memmap(self.path, dtype=self.dtype, mode="r")
        out = {n: np.array(records[n]) for n in names}
        del records
        return out

    def discard(self) -> None:
        """Remove the file."""
        self.close()
        if self.path is not None:
            self.path.unlink(missing_ok=True)
            self.path = None


class TeeWriter:
    """A file for the outputs and an exact :class:`RawWriter` copy for reading back."""

    def __init__(self, primary: TableWriter, copy: RawWriter) -> None:
        self.primary = primary
        self.copy = copy
        self.path = primary.path

    def write(self, block: Table) -> None:
        """Write ``block`` to both."""
        self.primary.write(block)
        self.copy.write(block)

    def close(self) -> None:
        """Close both (the copy stays readable until discarded)."""
        self.primary.close()
        self.copy.close()


class NullWriter:
    """Discards every block (``outputs.* = "none"``)."""

    path: Path | None = None

    def write(self, block: Table) -> None:
        """Ignore ``block``."""

    def close(self) -> None:
        """Nothing to finish."""


def open_writer(
    directory: Path,
    stem: str,
    fmt: str,
    dtypes: Mapping[str, DTypeLike],
    exact_copy: Path | None = None,
) -> TableWriter:
    """A writer of ``directory/<stem>.<fmt>`` (``fmt`` csv, parquet or none).

    With ``exact_copy``, a CSV writer is paired with a :class:`RawWriter` there (a
    :class:`TeeWriter`), so that :func:`read_back` returns the exact values.
    """
    if fmt == "none":
        return NullWriter()
    if fmt == "csv":
        csv_writer = CsvWriter(directory / f"{stem}.csv", list(dtypes))
        if exact_copy is None:
            return csv_writer
        return TeeWriter(csv_writer, RawWriter(exact_copy, dtypes))
    if fmt == "parquet":
        return ParquetWriter(directory / f"{stem}.parquet", dtypes)
    raise ValueError(f"unknown table format {fmt!r}: expected csv, parquet or none")


def _arrow_array(pa: Any, values: NDArray[Any], arrow_type: Any) -> Any:
    if pa.types.is_dictionary(arrow_type):
        strings = pa.array(np.asarray(values, dtype=object), type=pa.string())
        return strings.dictionary_encode()
    return pa.array(np.asarray(values), type=arrow_type)


def _arrow_type(pa: Any, dtype: DTypeLike) -> Any:
    dt = np.dtype(dtype)
    if dt.kind == "O" or dt.kind == "U":
        return pa.dictionary(pa.int32(), pa.string())
    return pa.from_numpy_dtype(dt)


def _length(block: Table, names: Sequence[str]) -> int:
    lengths = {np.asarray(block[c]).shape[0] for c in names}
    if len(lengths) > 1:
        raise ValueError(f"columns differ in length: {sorted(lengths)}")
    return lengths.pop() if lengths else 0


def read_back(writer: TableWriter, dtypes: Mapping[str, DTypeLike]) -> dict[str, NDArray[Any]]:
    """Every row a closed writer wrote, columns ``dtypes`` (exact values where kept)."""
    if isinstance(writer, MemoryWriter):
        return writer.table(dtypes)
    if isinstance(writer, TeeWriter) and writer.copy.path is not None:
        return writer.copy.read(list(dtypes))
    if writer.path is None:
        raise RuntimeError("this log was not kept (its format is 'none')")
    table = read_table(writer.path, dtypes, columns=list(dtypes))
    return {name: table[name] for name in dtypes}
