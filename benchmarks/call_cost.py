"""Times of single calls, shared by the network benchmarks."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import simpy

from channel.protocols import ReceptionModel


def best_mean_call_s(
    fn: Callable[[], object],
    repeats: int = 7,
    calls: int = 20_000,
    after_repeat: Callable[[], object] | None = None,
) -> float:
    """Best, over ``repeats``, of the mean time (s) of ``calls`` calls of ``fn``.

    ``after_repeat`` runs after each repeat, outside the timing (e.g. to drop scheduled events).
    """
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - start) / calls)
        if after_repeat is not None:
            after_repeat()
    return best


def bare_loop_s(n_events: int, clock: Callable[[], float] = time.perf_counter) -> float:
    """Time (s, by ``clock``) of a bare SimPy process yielding ``n_events`` timeouts.

    The least any SimPy model pays per event; the network benchmarks compare against it.
    """
    env = simpy.Environment()

    def loop() -> simpy.events.ProcessGenerator:
        for _ in range(n_events):
            yield env.timeout(1e-3)

    env.process(loop())
    start = clock()
    env.run()
    return clock() - start


def decide_call_s(reception: ReceptionModel, rate_mbps: float, frame_bytes: int) -> float:
    """Best mean time (s) of one ``reception.decide`` for one receiver with no overlap.

    That is the call the medium makes at the end of every frame of a two-vehicle run.
    """
    rx_dbm = np.array([-60.0])
    interference_mw = np.zeros(1)
    rng = np.random.default_rng(0)
    return best_mean_call_s(
        lambda: reception.decide(rx_dbm, interference_mw, rate_mbps, frame_bytes, rng)
    )
