"""Lost-sample policies applied live, in the observer's filter process (``lost_samples_live``).

The scoring-only policies (:mod:`cosim.awareness.evaluation`) decide afterwards, from the run's
records, what a sample without evidence scores. Here the observer decides as it goes: whenever
its view of a vehicle produces no θ for a sample — the filter predicted through a lost frame,
or it was initialising — the view reports what the policy says it would show at that sample:

- ``hold``: the last θ the view reported (0 before the first);
- ``zero``: θ = 0;
- ``drop``: nothing (the sample has no score, and is left out of scoring).

Each reported value is recorded as a row of its own (source ``GAP_FILLED``) next to the filter's
NaN row, stamped with the time the observer already knew it: when the held θ was computed (the
run's start for the initial 0 and for ``zero``). Samples lost after the last frame that arrived
are filled when the run is evaluated (:meth:`GapFill.flush`), as an observer would at the end.
A live run's records then score under ``drop`` exactly as the same run's records score under
the policy (tested in ``tests/cosim/awareness/test_live_policies.py``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from numpy.typing import NDArray

from cosim.awareness.views import ViewLog

LIVE_POLICIES = ("hold", "drop", "zero")
"""The lost-sample policies that can be applied live (``zero_observation`` always is)."""


class GapFill:
    """What one observer's view of one vehicle reports for samples it has no θ for.

    Parameters
    ----------
    policy : {"hold", "drop", "zero"}
        The lost-sample policy.
    views : ViewLog
        Where the reported values are recorded.
    observer, observed : int
        The view's pair.
    """

    def __init__(self, policy: str, views: ViewLog, observer: int, observed: int) -> None:
        if policy not in LIVE_POLICIES:
            raise ValueError(
                f"expected a live lost-sample policy in {LIVE_POLICIES}, got {policy!r}"
            )
        self.policy = policy
        self.views = views
        self.observer = observer
        self.observed = observed
        self.last_theta = 0.0
        self.last_known_s = 0.0
        self.last_step = -1

    def report(self, step: int, theta: float, time_s: float) -> None:
        """The view produced ``theta`` (NaN: none) for sample ``step`` at ``time_s`` (s)."""
        for missing in range(self.last_step + 1, step):
            self._fill(missing)  # steps the filter never returned (cannot happen with step_at)
        self.last_step = max(self.last_step, step)
        if math.isfinite(theta):
            self.last_theta = float(theta)
            self.last_known_s = float(time_s)
            return
        self._fill(step)

    def flush(self, last_step: int) -> None:
        """Fill the samples after the last one seen, up to ``last_step`` (the run ended)."""
        for missing in range(self.last_step + 1, last_step + 1):
            self._fill(missing)
        self.last_step = max(self.last_step, last_step)

    def _fill(self, step: int) -> None:
        if self.policy == "drop":
            return
        if self.policy == "hold":
            self.views.fill(self.observer, self.observed, step, self.last_known_s, self.last_theta)
        else:
            self.views.fill(self.observer, self.observed, step, 0.0, 0.0)


def gap_fills(n_vehicles: int, policy: str, views: ViewLog) -> dict[tuple[int, int], GapFill]:
    """One :class:`GapFill` per (observer, other vehicle) pair (own views never miss a sample)."""
    return {
        (i, j): GapFill(policy, views, i, j)
        for i in range(n_vehicles)
        for j in range(n_vehicles)
        if i != j
    }


def flush_all(fills: dict[tuple[int, int], GapFill], samples: Mapping[str, NDArray[Any]]) -> None:
    """Fill every view up to its observed vehicle's last sample (``samples``: the sample trace)."""
    for (_, observed), fill in fills.items():
        own = samples["k"][samples["vehicle"] == observed]
        fill.flush(int(own.max()) if own.size else -1)
