"""The one reader of column tables on disk: CSV or Parquet (by suffix) into NumPy columns.

Every part of cosim that reads a run's tables (figures, sweeps, awareness scoring, the logs read
back) goes through :func:`read_table` or :func:`iter_table`; :func:`find_table` finds
``<stem>.csv`` or ``<stem>.parquet`` in a run directory.
"""

from __future__ import annotations

import csv
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import DTypeLike, NDArray

SUFFIXES = {"csv": ".csv", "parquet": ".parquet"}


def find_table(directory: Path, stem: str) -> Path | None:
    """``directory/<stem>.csv`` or ``.parquet``, whichever exists (None if neither)."""
    for suffix in SUFFIXES.values():
        path = directory / f"{stem}{suffix}"
        if path.is_file():
            return path
    return None


def read_table(
    path: Path,
    dtypes: Mapping[str, DTypeLike] | None = None,
    columns: Sequence[str] | None = None,
) -> dict[str, NDArray[Any]]:
    """Every row of a CSV or Parquet table as NumPy columns.

    Parameters
    ----------
    path : Path
        A ``.csv`` or ``.parquet`` file.
    dtypes : mapping of str to dtype, optional
        Types of known columns. Without, CSV columns are integers if every field is one, else
        floats (empty = NaN) if every field is one, else strings; Parquet keeps its types.
    columns : sequence of str, optional
        Only these columns (default: all). Parquet reads nothing else, so memory is bounded by
        the columns asked for.
    """
    blocks = list(iter_table(path, dtypes, columns=columns))
    if not blocks:
        return {}
    if len(blocks) == 1:
        return blocks[0]
    return {name: np.concatenate([b[name] for b in blocks]) for name in blocks[0]}


def iter_table(
    path: Path,
    dtypes: Mapping[str, DTypeLike] | None = None,
    block_rows: int = 65536,
    columns: Sequence[str] | None = None,
) -> Iterator[dict[str, NDArray[Any]]]:
    """The rows of a CSV or Parquet table (only ``columns`` if given), a block of at most
    ``block_rows`` at a time."""
    if path.suffix == ".parquet":
        yield from _iter_parquet(path, dtypes, block_rows, columns)
    elif path.suffix == ".csv":
        for block in _iter_csv(path, dtypes, block_rows):
            yield block if columns is None else {name: block[name] for name in columns}
    else:
        raise ValueError(f"{path}: expected a .csv or .parquet table")


def _iter_parquet(
    path: Path,
    dtypes: Mapping[str, DTypeLike] | None,
    block_rows: int,
    columns: Sequence[str] | None = None,
) -> Iterator[dict[str, NDArray[Any]]]:
    import pyarrow.parquet as pq

    handle = pq.ParquetFile(path)
    names = handle.schema_arrow.names if columns is None else list(columns)
    empty = True
    for batch in handle.iter_batches(batch_size=block_rows, columns=names):
        empty = False
        out: dict[str, NDArray[Any]] = {}
        for name, column in zip(names, batch.columns, strict=True):
            values = column.to_numpy(zero_copy_only=False)
            if hasattr(values, "dtype") and values.dtype.kind == "O":
                values = np.asarray(column.to_pylist(), dtype=object)
            out[name] = _cast(values, dtypes, name)
        yield out
    if empty:
        yield {
            name: np.empty(
                0, dtype=_empty_dtype(dtypes, name, handle.schema_arrow.field(name).type)
            )
            for name in names
        }


def _empty_dtype(dtypes: Mapping[str, DTypeLike] | None, name: str, arrow_type: Any) -> Any:
    if dtypes is not None and name in dtypes:
        return dtypes[name]
    try:
        return arrow_type.to_pandas_dtype()
    except (NotImplementedError, TypeError):
        return object


def _iter_csv(
    path: Path, dtypes: Mapping[str, DTypeLike] | None, block_rows: int
) -> Iterator[dict[str, NDArray[Any]]]:
    with path.open(encoding="utf-8", newline="") as handle:
        reader = csv.reader(handle)
        try:
            names = next(reader)
        except StopIteration:
            return
        rows: list[list[str]] = []
        yielded = False
        for row in reader:
            rows.append(row)
            if len(rows) >= block_rows:
                yield _csv_block(names, rows, dtypes)
                yielded = True
                rows = []
        if rows or not yielded:
            yield _csv_block(names, rows, dtypes)


def _csv_block(
    names: Sequence[str], rows: list[list[str]], dtypes: Mapping[str, DTypeLike] | None
) -> dict[str, NDArray[Any]]:
    columns = list(zip(*rows, strict=True)) if rows else [() for _ in names]
    return {
        name: parse_column(list(values), None if dtypes is None else dtypes.get(name))
        for name, values in zip(names, columns, strict=True)
    }


def parse_column(texts: list[str], dtype: DTypeLike | None = None) -> NDArray[Any]:
    """Values of one CSV column: as ``dtype`` if given, else the narrowest of int, float, str."""
    if dtype is not None:
        dt = np.dtype(dtype)
        if dt.kind == "f":
            return np.array([float(t) if t else np.nan for t in texts], dtype=dt)
        if dt.kind == "b":
            return np.array([t not in ("0", "False", "") for t in texts], dtype=dt)
        if dt.kind in "iu":
            return np.array([int(t) for t in texts], dtype=dt)
        return np.array(texts, dtype=object)
    try:
        return np.array([int(t) for t in texts], dtype=np.int64)
    except ValueError:
        pass
    try:
        return np.array([float(t) if t else np.nan for t in texts], dtype=np.float64)
    except ValueError:
        return np.array(texts, dtype=object)


def _cast(values: Any, dtypes: Mapping[str, DTypeLike] | None, name: str) -> NDArray[Any]:
    array = np.asarray(values)
    if dtypes is None or name not in dtypes:
        return array
    return array.astype(dtypes[name], copy=False)
