"""Which neighbours a vehicle runs a filter for: the ones it hears, nearest first.

With ``awareness.neighbours = "all"`` every vehicle filters every vehicle (N² filters). With
``"radius"`` or ``"nearest"`` a vehicle keeps a filter only for neighbours it hears, so the
number of filters grows as N·k:

- **selection** — at each of its own samples, observer *i* ranks the neighbours heard within
  ``neighbour_timeout_s`` by the distance between its own sampled position and their last
  reported one; ``"radius"`` selects those within ``neighbour_radius_m``, ``"nearest"`` the
  ``neighbour_count`` closest (ties broken by vehicle index);
- **creation** — a frame from a neighbour without a filter creates one at once if that neighbour
  would be selected now: within the radius; selected at the last own sample, or closer than
  the k-th nearest candidate then (while fewer than k candidates were known: if fewer than k
  filters are held). The first frame heard from a vehicle can therefore create its filter
  (once the observer knows its own position, i.e. after its first sample: before that no
  distance is known, and filling the k slots with whoever is heard first would only create
  filters to retire them a timeout later);
- **retirement** — a filter is retired at the observer's first own sample more than
  ``neighbour_timeout_s`` after its neighbour was last heard or last selected. A neighbour
  heard again later gets a new filter (a new *generation*, with its own random stream).

Positions come from the frames (observation columns x, y), never from ground truth; an
abnormality-only frame carries none and neither creates nor feeds a filter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cosim.config.awareness_section import NEIGHBOUR_MODES


@dataclass(frozen=True, slots=True)
class NeighbourRule:
    """How an observer chooses the neighbours it filters (``awareness.neighbour*`` keys).

    Attributes
    ----------
    mode : {"all", "radius", "nearest"}
    radius_m : float
        ``"radius"``: largest distance to a selected neighbour (m).
    count : int
        ``"nearest"``: how many neighbours are selected (k).
    timeout_s : float
        A neighbour not heard, or not selected, for longer than this loses its filter (s).
    """

    mode: str = "all"
    radius_m: float = 300.0
    count: int = 4
    timeout_s: float = 1.0

    def __post_init__(self) -> None:
        if self.mode not in NEIGHBOUR_MODES:
            raise ValueError(f"expected a mode in {NEIGHBOUR_MODES}, got {self.mode!r}")
        if not self.radius_m > 0.0 or self.count < 1 or not self.timeout_s > 0.0:
            raise ValueError(f"expected radius_m > 0, count >= 1, timeout_s > 0: {self}")


class NeighbourTable:
    """One observer's view of who is around: last position and time heard, filters held.

    Parameters
    ----------
    owner : int
        The observer's station index (never its own neighbour).
    n_vehicles : int
        Station slots of the run.
    rule : NeighbourRule
    """

    def __init__(self, owner: int, n_vehicles: int, rule: NeighbourRule) -> None:
        self.owner = owner
        self.rule = rule
        self.position_m = np.full((n_vehicles, 2), np.nan)
        self.heard_s = np.full(n_vehicles, -math.inf)
        self.selected_s = np.full(n_vehicles, -math.inf)
        self.tracked: set[int] = set()
        self.generation = np.zeros(n_vehicles, dtype=np.int64)
        """Filters created so far per neighbour (the next one's stream index)."""
        self.own_position_m: tuple[float, float] | None = None
        self.cutoff_m = math.inf
        self.chosen: set[int] = set()
        """The neighbours selected at the last own sample."""
        """Distance of the k-th nearest selected neighbour at the last own sample."""

    def _distance_m(self, position_m: tuple[float, float]) -> float:
        if self.own_position_m is None:
            return math.inf
        return math.dist(position_m, self.own_position_m)

    def hear(self, sender: int, now_s: float, position_m: tuple[float, float]) -> bool:
        """A frame of ``sender`` at ``now_s`` reporting ``position_m``; whether to create a filter.

        Returns True when ``sender`` has no filter and qualifies for one now; the caller then
        creates it and calls :meth:`track`.
        """
        self.position_m[sender] = position_m
        self.heard_s[sender] = now_s
        if sender in self.tracked or sender == self.owner:
            return False
        if self.rule.mode == "all":
            return True
        if self.own_position_m is None:  # no distance yet: wait for the observer's first sample
            return False
        distance_m = self._distance_m(position_m)
        if self.rule.mode == "radius":
            return distance_m <= self.rule.radius_m
        if math.isinf(self.cutoff_m):  # fewer than k candidates at the last own sample
            return len(self.tracked) < self.rule.count
        return sender in self.chosen or distance_m < self.cutoff_m

    def track(self, sender: int, now_s: float) -> int:
        """Record that ``sender`` now has a filter; returns its generation (0 for the first)."""
        self.tracked.add(sender)
        self.selected_s[sender] = now_s
        generation = int(self.generation[sender])
        self.generation[sender] += 1
        return generation

    def selection(self, now_s: float) -> NDArray[np.int64]:
        """Neighbours the rule selects now (heard within the timeout), nearest first."""
        if self.own_position_m is None:
            return np.empty(0, dtype=np.int64)
        recent = self.heard_s >= now_s - self.rule.timeout_s
        recent[self.owner] = False
        candidates = np.flatnonzero(recent)
        delta = self.position_m[candidates] - np.asarray(self.own_position_m)
        distance_m = np.hypot(delta[:, 0], delta[:, 1])
        order = np.lexsort((candidates, distance_m))
        candidates, distance_m = candidates[order], distance_m[order]
        if self.rule.mode == "radius":
            return candidates[distance_m <= self.rule.radius_m]
        chosen = candidates[: self.rule.count]
        full = chosen.size == self.rule.count
        self.cutoff_m = float(distance_m[self.rule.count - 1]) if full else math.inf
        return chosen

    def own_sample(self, now_s: float, position_m: tuple[float, float]) -> list[int]:
        """The observer sampled at ``now_s`` at ``position_m``: re-select; returns retired ones."""
        self.own_position_m = position_m
        if self.rule.mode == "all":
            return []
        chosen = self.selection(now_s)
        self.chosen = set(chosen.tolist())
        self.selected_s[chosen] = now_s
        limit_s = now_s - self.rule.timeout_s
        retired = sorted(
            j for j in self.tracked if self.heard_s[j] < limit_s or self.selected_s[j] < limit_s
        )
        self.tracked.difference_update(retired)
        return retired
