"""Average ROC curves over seeds by vertical averaging (Fawcett 2006, §7.1).

Each seed's ROC curve (the points of ``roc.csv``, in threshold order, joined by straight lines)
is read as TPR at every FPR of a common grid; the average curve is the mean TPR per grid FPR.
Where a curve has a vertical segment (several points at one FPR) it is taken at its top, as a
classifier at that FPR can reach the highest TPR of the segment.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cosim.outputs.table_read import read_table

FPR_GRID = np.linspace(0.0, 1.0, 201)


def tpr_at(
    fpr: NDArray[np.float64], tpr: NDArray[np.float64], grid: NDArray[np.float64]
) -> NDArray[np.float64]:
    """TPR of the piecewise-linear ROC curve through ``(fpr, tpr)`` at each ``grid`` FPR.

    Parameters
    ----------
    fpr, tpr : ndarray, shape (P,)
        ROC points, non-decreasing in both (threshold descending), from (0, ·) to (1, 1).
    grid : ndarray, shape (G,)
        FPR values in [0, 1].

    Returns
    -------
    ndarray, shape (G,)
        At an FPR with several points, the largest TPR; between two FPRs, the line from the
        highest point at the left FPR to the lowest point at the right FPR.
    """
    order = np.lexsort((tpr, fpr))
    f, t = fpr[order], tpr[order]
    unique, first = np.unique(f, return_index=True)
    last = np.append(first[1:], f.size) - 1
    top, bottom = t[last], t[first]
    j = np.clip(np.searchsorted(unique, grid, side="right") - 1, 0, unique.size - 1)
    nxt = np.minimum(j + 1, unique.size - 1)
    span = unique[nxt] - unique[j]
    frac = np.divide(grid - unique[j], span, out=np.zeros_like(grid), where=span > 0)
    frac = np.clip(frac, 0.0, 1.0)
    out = np.where(grid == unique[j], top[j], top[j] + frac * (bottom[nxt] - top[j]))
    return np.asarray(out, dtype=float)


ROC_COLUMNS = {
    "observer": object,
    "observed": object,
    "threshold": np.float64,
    "fpr": np.float64,
    "tpr": np.float64,
}


def read_roc(
    path: Path | None, observer: str, observed: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """The ``(fpr, tpr)`` points of one pair from a run's ROC table, CSV or Parquet (None if
    absent)."""
    if path is None or not path.is_file():
        return None
    table = read_table(path, ROC_COLUMNS)
    if not table or table["fpr"].size == 0:
        return None
    rows = (table["observer"] == observer) & (table["observed"] == observed)
    if not rows.any():
        return None
    return table["fpr"][rows].astype(float), table["tpr"][rows].astype(float)


def vertical_average(
    curves: list[tuple[NDArray[np.float64], NDArray[np.float64]]],
    grid: NDArray[np.float64] = FPR_GRID,
) -> NDArray[np.float64]:
    """Mean TPR over ``curves`` at each grid FPR, shape (G,); NaN when there is no curve."""
    if not curves:
        return np.full(grid.shape, np.nan)
    return np.mean([tpr_at(f, t, grid) for f, t in curves], axis=0)
