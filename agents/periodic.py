"""Distances on a periodic axis: the short way round a road that wraps around (no imports of the
worlds, so the medium can use it cheaply)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray


def wrapped_offsets_m(dx_m: ArrayLike, length_m: float) -> NDArray[np.float64]:
    """Signed x offsets folded into [−length_m/2, length_m/2) (m): the short way round.

    Parameters
    ----------
    dx_m : array_like
        Offsets along the periodic axis (m), any shape.
    length_m : float
        Period (m, > 0).
    """
    return np.mod(np.asarray(dx_m, dtype=np.float64) + 0.5 * length_m, length_m) - 0.5 * length_m


@runtime_checkable
class PeriodicWorld(Protocol):
    """A world whose x axis wraps around: the medium folds x offsets with ``period_x_m``.

    Attributes
    ----------
    period_x_m : float
        Period of x (m): x and x + period_x_m are the same place.
    """

    period_x_m: float
