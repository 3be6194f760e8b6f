"""Column tables (dict of equal-length arrays) written as CSV, atomically."""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cosim.outputs.atomic import atomic_write_text


def format_column(values: NDArray[Any]) -> list[str]:
    """Text of one column: integers as such, floats with 10 significant digits, NaN empty."""
    if values.dtype.kind in "iub":
        return [str(int(v)) for v in values]
    if values.dtype.kind == "f":
        return ["" if np.isnan(v) else f"{v:.10g}" for v in values.tolist()]
    return [str(v) for v in values.tolist()]


def table_to_csv(columns: Mapping[str, NDArray[Any]]) -> str:
    """CSV text of a column table (header row first)."""
    names = list(columns)
    texts = [format_column(np.asarray(columns[name])) for name in names]
    lengths = {len(t) for t in texts}
    if len(lengths) > 1:
        raise ValueError(
            f"columns differ in length: {dict(zip(names, map(len, texts), strict=True))}"
        )
    buffer = io.StringIO()
    buffer.write(",".join(names) + "\n")
    for row in zip(*texts, strict=True):
        buffer.write(",".join(row) + "\n")
    return buffer.getvalue()


def write_csv(path: Path, columns: Mapping[str, NDArray[Any]]) -> None:
    """Write a column table as CSV atomically."""
    atomic_write_text(path, table_to_csv(columns))
