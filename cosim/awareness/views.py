"""What a vehicle's bank keeps as the run goes: its estimate of each link and every θ it saw."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.mjpf import StepResult
from cosim.awareness.plugins import DetectorResult


class ViewSource:
    """Where a recorded θ came from."""

    OWN_FILTER = 0
    REMOTE_FILTER = 1
    ADOPTED = 2
    GAP_FILLED = 3
    """Reported by a live lost-sample policy for a sample without θ (cosim.awareness.gaps)."""


@dataclass(frozen=True, slots=True)
class SharedAbnormality:
    """Payload of an abnormality frame: the sender's own view of itself at sample ``index``."""

    vehicle: int
    index: int
    time_s: float
    theta: float
    word: int


class LinkEstimator:
    """A vehicle's estimate of its links from what it hears (for the adaptive strategy).

    Every vehicle samples at the same rate, so by its own sample ``k`` a neighbour has sent its
    samples up to about ``k`` too: the loss ratio of a neighbour is the share of its samples
    ``k − window .. k − 1`` that never arrived — a neighbour never heard at all counts as lost
    entirely. The distance uses the neighbour's last reported position.

    Parameters
    ----------
    n_vehicles : int
        Vehicles in the platoon (all known to each other).
    window : int
        Samples the loss ratio is estimated over.
    """

    def __init__(self, n_vehicles: int, window: int) -> None:
        self.window = window
        self.heard: list[deque[int]] = [deque(maxlen=2 * window) for _ in range(n_vehicles)]
        self.position_m: list[tuple[float, float] | None] = [None] * n_vehicles

    def hear(self, sender: int, index: int, position_m: tuple[float, float] | None) -> None:
        """Record a frame of ``sender`` carrying sample ``index`` (and its position, if any)."""
        self.heard[sender].append(index)
        if position_m is not None:
            self.position_m[sender] = position_m

    def loss_ratio(self, neighbour: int, own_index: int) -> float:
        """Estimated loss ratio from ``neighbour`` over the window before ``own_index``."""
        expected = min(self.window, own_index)
        if expected == 0:
            return 0.0
        first = own_index - expected
        got = sum(1 for k in self.heard[neighbour] if first <= k < own_index)
        return max(0.0, 1.0 - got / expected)

    def worst_loss_ratio(self, own: int, own_index: int) -> float:
        """Largest estimated loss ratio over all neighbours."""
        ratios = [self.loss_ratio(j, own_index) for j in range(len(self.heard)) if j != own]
        return max(ratios, default=0.0)

    def farthest_m(self, own: int, own_position_m: tuple[float, float]) -> float:
        """Distance to the farthest neighbour whose position is known (0 if none)."""
        far = 0.0
        for j, pos in enumerate(self.position_m):
            if j != own and pos is not None:
                far = max(far, math.dist(pos, own_position_m))
        return far


class ViewLog:
    """Rows (observer, observed, step, time, θ, discrete, word, source), appended as they happen."""

    def __init__(self) -> None:
        self._rows: list[Any] = []
        self.before_read: Callable[[], None] | None = None
        """Called before the rows are read: a bank that runs filter steps late (in batches,
        :mod:`cosim.awareness.deferred`) fills the rows it reserved for them."""

    @property
    def rows(self) -> list[tuple[int, int, int, float, float, float, int, int]]:
        """Every row so far, in the order the steps happened."""
        if self.before_read is not None:
            self.before_read()
        return self._rows

    def reserve(self) -> int:
        """Append a place for a row that :meth:`put` fills later; returns its position."""
        self._rows.append(None)
        return len(self._rows) - 1

    def put(
        self,
        slot: int,
        observer: int,
        observed: int,
        time_s: float,
        result: StepResult | DetectorResult,
        source: int,
    ) -> None:
        """Fill the row reserved at ``slot`` (as :meth:`add` would have appended it)."""
        self._rows[slot] = _step_row(observer, observed, time_s, result, source)

    def add(
        self,
        observer: int,
        observed: int,
        time_s: float,
        result: StepResult | DetectorResult,
        source: int,
    ) -> None:
        """Record one filter step's outcome."""
        self._rows.append(_step_row(observer, observed, time_s, result, source))

    def adopt(self, observer: int, shared: SharedAbnormality, time_s: float) -> None:
        """Record a θ received in an abnormality frame."""
        self._rows.append(
            (
                observer,
                shared.vehicle,
                shared.index,
                time_s,
                shared.theta,
                math.nan,
                shared.word,
                ViewSource.ADOPTED,
            )
        )

    def fill(self, observer: int, observed: int, step: int, time_s: float, theta: float) -> None:
        """Record the θ a live lost-sample policy reports for sample ``step``."""
        self._rows.append(
            (observer, observed, step, time_s, theta, math.nan, -1, ViewSource.GAP_FILLED)
        )

    def columns(self) -> dict[str, NDArray[Any]]:
        """The rows as columns (in the order they happened)."""
        names = (
            "observer",
            "observed",
            "step",
            "time_s",
            "theta",
            "discrete_abnormality",
            "word",
            "source",
        )
        kinds = (
            np.int32,
            np.int32,
            np.int64,
            np.float64,
            np.float64,
            np.float64,
            np.int64,
            np.int8,
        )
        rows = self.rows
        if not rows:
            return {n: np.empty(0, dtype=k) for n, k in zip(names, kinds, strict=True)}
        table = list(zip(*rows, strict=True))
        return {n: np.asarray(c, dtype=k) for n, c, k in zip(names, table, kinds, strict=True)}


def _step_row(
    observer: int,
    observed: int,
    time_s: float,
    result: StepResult | DetectorResult,
    source: int,
) -> tuple[Any, ...]:
    """One filter step's row, in the view log's column order."""
    return (
        observer,
        observed,
        result.step,
        time_s,
        result.theta,
        result.discrete_abnormality,
        result.word,
        source,
    )
