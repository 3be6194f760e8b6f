"""Hidden pairs: a receiver between two stations that cannot sense each other loses a frame
whenever the other's frame starts within its airtime T before or after it: the vulnerable
period 2T, so the loss ratio is 2T / P for beacons of period P with independent phases.

Many independent triples A–R–B share one network (30 km apart: beyond each other's cut-off),
each with its own random phases; the interval is over triples, not frames (the frames of one
pair are strongly correlated through its phase difference).
"""

from __future__ import annotations

import math

import numpy as np
import simpy
from net_builders import make_network

from channel.protocols import LossCause
from cosim.net.phy import airtime_s
from cosim.net.station import Station

STEEP: dict[str, object] = {"exponent": 4.0, "reference_distance_m": 100.0}
PERIOD_S = 0.1
SIZE_BYTES = 1000
RATE_MBPS = 3.0


def _triples(k: int) -> np.ndarray:
    # A at 0, R at 300 m, B at 600 m: R gets each at −76.9 dBm (30 dBm), A and B get −89 dBm
    # from each other, under the −85 dBm preamble detection and the −65 dBm ED.
    rows = [[[0.0, 30e3 * j], [300.0, 30e3 * j], [600.0, 30e3 * j]] for j in range(k)]
    return np.asarray(rows, dtype=np.float64).reshape(-1, 2)


def _loss_per_triple(k: int, jitter_s: float, duration_s: float, seed: int) -> np.ndarray:
    net = make_network(
        _triples(k),
        seed=seed,
        path_loss=("log_distance", STEEP),
        rate_mbps=RATE_MBPS,
        tx_power_dbm=30.0,
    )
    timing = np.random.default_rng(seed + 500)
    env = net.env

    def beacon(station: Station, phase_s: float) -> simpy.events.ProcessGenerator:
        n = 0
        while True:
            due_s = phase_s + n * PERIOD_S + float(timing.uniform(0.0, jitter_s or 1e-300))
            yield env.timeout(max(0.0, due_s - env.now))
            station.send(SIZE_BYTES)
            n += 1

    for j in range(k):
        for i in (3 * j, 3 * j + 2):
            env.process(beacon(net.stations[i], float(timing.uniform(0.0, PERIOD_S))))
    env.run(until=duration_s)
    rx = net.log.receptions()
    at_r = rx["receiver"] % 3 == 1
    cause = rx["cause"][at_r]
    assert set(np.unique(cause).tolist()) <= {LossCause.NONE, LossCause.COL, LossCause.RXB}
    assert not np.any((rx["receiver"] % 3 != 1) & (rx["cause"] != LossCause.SEN))
    triple = rx["receiver"][at_r] // 3
    lost = np.bincount(triple, weights=(cause != LossCause.NONE), minlength=k)
    total = np.bincount(triple, minlength=k)
    assert np.all(total > 0)
    return lost / total


def test_loss_at_the_middle_receiver_follows_the_vulnerable_period_over_pairs() -> None:
    t_s = airtime_s(SIZE_BYTES, RATE_MBPS)  # 2720 µs
    expected = 2.0 * t_s / PERIOD_S  # 0.0544
    f = _loss_per_triple(k=120, jitter_s=0.05, duration_s=15.0, seed=3)
    mean, se = f.mean(), f.std(ddof=1) / math.sqrt(f.size)
    assert abs(mean - expected) <= 4.0 * se, (mean, expected, se)
    assert 4.0 * se < 0.3 * expected  # an interval tight enough to mean something


def test_strictly_periodic_hidden_pairs_always_or_never_collide() -> None:
    # Without jitter the phase difference never changes: each pair loses (almost) every frame
    # or none — why traffic.jitter_s exists and why intervals must be over pairs.
    f = _loss_per_triple(k=40, jitter_s=0.0, duration_s=3.0, seed=4)
    assert np.all((f < 0.03) | (f > 0.97)), np.sort(f)
    assert np.any(f > 0.97) and np.any(f < 0.03)
