"""Filter steps of the neighbour-limited bank, run late and in batches, exactly.

In the neighbour-limited bank a remote filter's results feed nothing but the view log: no frame,
no neighbour choice and no other filter reads them during the run. Nor do a vehicle's own
filter's results when every frame carries observations whatever θ is (``share =
"observations"`` and no share rule); those then join the batch of their model (the observers'
filters of the same vehicle). Such steps can run later than the sample or frame that triggered
them, as long as each filter sees its inputs in order and each result lands in the view log
where it would have been appended. This queue does that: a frame reserves the view rows of the
steps it implies (the gap steps, then the observed one) and queues the inputs;
:meth:`DeferredSteps.flush` runs the queued steps round by round — in each round every filter
with queued steps takes its next one — through :func:`agents.mjpf_batch.step_many`, which steps
the filters of one model together with the floats of stepping them one by one. The rows are
filled in place, so the log is the one the immediate bank writes, row for row.

The queue is flushed when it holds ``batch_steps`` steps and whenever the view log is read.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from agents.mjpf import MJPF, LateObservationError
from agents.mjpf_batch import step_many
from cosim.awareness.views import ViewLog, ViewSource

DEFAULT_BATCH_STEPS = 512
"""Queued steps that trigger a flush: a few simulated seconds of a 50-vehicle, k = 4 bank,
enough for several filters of each model per round."""


class DeferredSteps:
    """Queue of remote MJPF steps with their reserved view rows (see module).

    Parameters
    ----------
    views : ViewLog
        The bank's log; its ``before_read`` is set to :meth:`flush`.
    zero_fill : bool
        Lost samples are processed as all-zero observations instead of predicted through.
    batch_steps : int
        Queued steps that trigger a flush.
    """

    def __init__(
        self, views: ViewLog, zero_fill: bool, batch_steps: int = DEFAULT_BATCH_STEPS
    ) -> None:
        self.views = views
        self.zero_fill = zero_fill
        self.batch_steps = batch_steps
        self._queues: dict[int, tuple[MJPF, list[tuple[NDArray[np.float64] | None, int]]]] = {}
        self._rows: dict[int, tuple[int, int, float, int]] = {}
        """Reserved row slot → (observer, observed, time_s, source)."""
        self._next: dict[int, int] = {}
        self._queued = 0
        views.before_read = self.flush

    def step_index(self, filt: MJPF) -> int:
        """The step ``filt`` will have reached once its queued steps ran."""
        return self._next.get(id(filt), filt.step_index)

    def add(
        self,
        filt: MJPF,
        observer: int,
        observed: int,
        time_s: float,
        index: int,
        observation: NDArray[np.float64],
        source: int = ViewSource.REMOTE_FILTER,
    ) -> None:
        """Queue what ``filt.step_at(index, observation)`` (or its zero-filled variant) does.

        An own filter (``source = ViewSource.OWN_FILTER``) predicts through lost samples, as
        :meth:`agents.mjpf.MJPF.step_at` does; a remote one zero-fills them if asked.
        """
        last = self.step_index(filt)
        if index <= last:
            raise LateObservationError(f"expected a step after {last}, got {index}")
        zero_fill = self.zero_fill and source == ViewSource.REMOTE_FILTER
        gap: NDArray[np.float64] | None = np.zeros_like(observation) if zero_fill else None
        _, queue = self._queues.setdefault(id(filt), (filt, []))
        for k in range(last + 1, index + 1):
            slot = self.views.reserve()
            self._rows[slot] = (observer, observed, time_s, source)
            queue.append((observation if k == index else gap, slot))
        self._next[id(filt)] = index
        self._queued += index - last
        if self._queued >= self.batch_steps:
            self.flush()

    def flush(self) -> None:
        """Run every queued step (round by round, batched) and fill its reserved row."""
        if not self._queued:
            return
        queues = list(self._queues.values())
        self._queues, self._next, self._queued = {}, {}, 0
        depth = max(len(q) for _, q in queues)
        for r in range(depth):
            active = [(filt, q[r]) for filt, q in queues if r < len(q)]
            results = step_many([f for f, _ in active], [item[0] for _, item in active])
            for (_, (_, slot)), result in zip(active, results, strict=True):
                observer, observed, time_s, source = self._rows.pop(slot)
                self.views.put(slot, observer, observed, time_s, result, source)
