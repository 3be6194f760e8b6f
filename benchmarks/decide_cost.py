"""Time of one reception decision through the channel API, shared by the network benchmarks."""

from __future__ import annotations

import time

import numpy as np

from channel.protocols import ReceptionModel


def decide_call_s(
    reception: ReceptionModel,
    rate_mbps: float,
    frame_bytes: int,
    repeats: int = 7,
    calls: int = 20_000,
) -> float:
    """Best mean time (s) of one ``reception.decide`` for one receiver with no overlap.

    That is the call the medium makes at the end of every frame of a two-vehicle run.
    """
    rx_dbm = np.array([-60.0])
    interference_mw = np.zeros(1)
    rng = np.random.default_rng(0)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            reception.decide(rx_dbm, interference_mw, rate_mbps, frame_bytes, rng)
        best = min(best, (time.perf_counter() - start) / calls)
    return best
