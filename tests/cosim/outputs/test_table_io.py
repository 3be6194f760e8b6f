"""Streaming table writers and the one reader: CSV text as written whole, Parquet exact."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim.outputs.table_io import CsvWriter, ParquetWriter, RawWriter, open_writer
from cosim.outputs.table_read import find_table, iter_table, read_table
from cosim.outputs.tables import table_to_csv

DTYPES = {"i": np.int64, "small": np.int8, "x": np.float64, "flag": np.bool_, "name": object}


def sample_table(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.normal(0.0, 1e3, n)
    x[::7] = np.nan
    x[::11] = np.inf
    return {
        "i": np.arange(n, dtype=np.int64) * 3 - 5,
        "small": rng.integers(-3, 7, n).astype(np.int8),
        "x": x,
        "flag": rng.random(n) < 0.5,
        "name": np.asarray([f"v{k % 5}" for k in range(n)], dtype=object),
    }


def write_in_blocks(writer: CsvWriter | ParquetWriter, table: dict, sizes: list[int]) -> None:
    start = 0
    for size in sizes:
        writer.write({k: v[start : start + size] for k, v in table.items()})
        start += size
    writer.close()


def test_csv_written_in_blocks_is_the_text_written_whole(tmp_path: Path) -> None:
    table = sample_table(10_000)
    path = tmp_path / "t.csv"
    write_in_blocks(CsvWriter(path, list(DTYPES)), table, [1, 4999, 0, 5000])
    assert path.read_text(encoding="utf-8") == table_to_csv(table)
    assert not (tmp_path / "t.csv.part").exists()


def test_parquet_and_csv_read_back_the_same_rows(tmp_path: Path) -> None:
    table = sample_table(3000, seed=1)
    write_in_blocks(CsvWriter(tmp_path / "t.csv", list(DTYPES)), table, [1000, 2000])
    write_in_blocks(ParquetWriter(tmp_path / "t.parquet", DTYPES), table, [7, 2993])
    from_csv = read_table(tmp_path / "t.csv", DTYPES)
    from_parquet = read_table(tmp_path / "t.parquet", DTYPES)
    for name, values in table.items():
        assert from_parquet[name].dtype == np.dtype(DTYPES[name])
        if name == "x":
            np.testing.assert_array_equal(from_parquet[name], values)  # exact, NaN and inf kept
            np.testing.assert_allclose(from_csv[name], values, rtol=5e-10)
        else:
            assert from_csv[name].tolist() == values.tolist() == from_parquet[name].tolist()


def test_csv_types_are_inferred_without_a_schema(tmp_path: Path) -> None:
    table = sample_table(50)
    write_in_blocks(CsvWriter(tmp_path / "t.csv", list(DTYPES)), table, [50])
    got = read_table(tmp_path / "t.csv")
    assert got["i"].dtype == np.int64 and got["x"].dtype == np.float64
    assert got["name"].dtype == object and np.isnan(got["x"][7]) and np.isinf(got["x"][11])


def test_empty_tables_keep_their_columns(tmp_path: Path) -> None:
    for fmt in ("csv", "parquet"):
        writer = open_writer(tmp_path, f"e_{fmt}", fmt, DTYPES)
        writer.close()
        path = find_table(tmp_path, f"e_{fmt}")
        assert path is not None
        got = read_table(path, DTYPES)
        assert list(got) == list(DTYPES) and all(v.size == 0 for v in got.values())


def test_blocks_are_read_back_bounded(tmp_path: Path) -> None:
    table = sample_table(2500)
    write_in_blocks(ParquetWriter(tmp_path / "t.parquet", DTYPES), table, [2500])
    sizes = [b["i"].size for b in iter_table(tmp_path / "t.parquet", DTYPES, block_rows=1000)]
    assert max(sizes) <= 1000 and sum(sizes) == 2500


def test_raw_copy_is_exact_and_discardable(tmp_path: Path) -> None:
    table = sample_table(1000, seed=3)
    raw = RawWriter(tmp_path / "spill" / "t.raw", DTYPES)
    raw.write({k: v[:400] for k, v in table.items()})
    raw.write({k: v[400:] for k, v in table.items()})
    got = raw.read(["i", "x", "flag"])
    np.testing.assert_array_equal(got["x"], table["x"])
    assert got["i"].tolist() == table["i"].tolist()
    assert got["flag"].tolist() == table["flag"].tolist()
    raw.discard()
    assert not (tmp_path / "spill" / "t.raw").exists()


def test_unknown_suffix_and_format_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"\.csv or \.parquet"):
        read_table(tmp_path / "t.txt")
    with pytest.raises(ValueError, match="csv, parquet or none"):
        open_writer(tmp_path, "t", "xlsx", DTYPES)
    assert find_table(tmp_path, "missing") is None
