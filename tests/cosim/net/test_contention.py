"""EDCA contention among stations that all hear each other, against closed forms.

Tolerances are binomial: ``|p̂ − p| ≤ 4 √(p (1 − p) / n)`` (a fixed-seed run outside it would be
a 6e-5 event if the model were right).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from net_builders import make_network

from cosim.net.edca import access_category

ROUND_S = 0.01


def _circle(n: int, radius_m: float = 20.0) -> np.ndarray:
    angle = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    return np.c_[radius_m * np.cos(angle), radius_m * np.sin(angle)]


def first_collision_probability(n_stations: int, cw: int) -> float:
    """P(the first transmission after a common idle edge collides), backoffs uniform in 0..CW."""
    w = cw + 1
    unique_min = sum(
        n_stations * (1.0 / w) * ((w - 1 - k) / w) ** (n_stations - 1) for k in range(w)
    )
    return 1.0 - unique_min


def _tolerance(p: float, n: int) -> float:
    return 4.0 * math.sqrt(p * (1.0 - p) / n)


@pytest.mark.parametrize(
    ("ac", "n_contenders", "rounds"),
    [
        ("AC_VO", 2, 2500),
        ("AC_BE", 2, 4000),
        ("AC_BE", 3, 2500),
        ("AC_BE", 4, 2000),
        ("AC_BE", 5, 2000),
    ],
)
def test_stations_deferring_behind_a_busy_medium_collide_with_the_closed_form_probability(
    ac: str, n_contenders: int, rounds: int
) -> None:
    # Station 0 sends a long frame each round; the contenders get a frame while it is on air.
    net = make_network(_circle(n_contenders + 1), seed=100 + n_contenders, access_category=ac)
    for k in range(rounds):
        t0 = 0.001 + k * ROUND_S
        net.send_at(t0, 0, size_bytes=200)
        for i in range(1, n_contenders + 1):
            net.send_at(t0 + 150e-6 + 1e-6 * i, i)
    net.env.run(until=rounds * ROUND_S + 0.01)
    fr = net.log.frames()
    contender = fr["sender"] > 0
    rnd = np.floor(fr["tx_start_s"][contender] / ROUND_S).astype(int)
    start = fr["tx_start_s"][contender]
    backoff = fr["backoff_slots"][contender]
    assert np.all(backoff >= 0)  # every contender deferred and drew a backoff
    assert np.bincount(rnd, minlength=rounds).tolist() == [n_contenders] * rounds
    collided = 0
    for k in range(rounds):
        s = start[rnd == k]
        earliest = s.min()
        collided += int(np.sum(np.abs(s - earliest) < 1e-9) >= 2)
        # The first to go is a station with the smallest draw; all count from the same edge.
        b = backoff[rnd == k]
        assert np.all(b[np.abs(s - earliest) < 1e-9] == b.min())
    p = first_collision_probability(n_contenders, access_category(ac).cw_min)
    p_hat = collided / rounds
    assert abs(p_hat - p) <= _tolerance(p, rounds), (p_hat, p)


def test_closed_form_values_from_the_reference() -> None:
    assert first_collision_probability(2, 3) == pytest.approx(0.25, abs=1e-15)
    assert first_collision_probability(2, 7) == pytest.approx(0.125, abs=1e-15)
    assert first_collision_probability(2, 15) == pytest.approx(0.0625, abs=1e-15)


def slot_reference_collision_probability(
    n_stations: int, cw: int, transmissions: int, rng: np.random.Generator
) -> float:
    """The saturated model as a plain loop over busy periods (same rules as the MAC).

    Every station hears every other, so all count from the same idle edge: after each busy
    period the stations with the smallest counter transmit together, the others keep
    ``counter − min`` and the transmitters draw a fresh backoff (post-transmission backoff).
    """
    counters = [int(rng.integers(0, cw + 1)) for _ in range(n_stations)]
    sent = collided = 0
    while sent < transmissions:
        m = min(counters)
        winners = [i for i, c in enumerate(counters) if c == m]
        sent += len(winners)
        if len(winners) > 1:
            collided += len(winners)
        for i in range(n_stations):
            counters[i] = int(rng.integers(0, cw + 1)) if counters[i] == m else counters[i] - m
    return collided / sent


@pytest.mark.parametrize(
    ("ac", "n_stations"), [("AC_VO", 2), ("AC_BE", 2), ("AC_BE", 5), ("AC_BE", 10)]
)
def test_saturated_broadcast_collision_probability(ac: str, n_stations: int) -> None:
    cw = access_category(ac).cw_min
    net = make_network(
        _circle(n_stations), seed=7 + n_stations, access_category=ac, queue_limit=10**6
    )
    per_station = 1500 if n_stations <= 5 else 900
    for st in net.stations:
        for _ in range(per_station):
            st.send(74)
    net.env.run()
    fr = net.log.frames()
    start = fr["tx_start_s"]
    # Drop the first (synchronised) round and everything after the first queue ran dry.
    last = min(start[fr["sender"] == i].max() for i in range(n_stations))
    start = start[(start > start.min() + 1e-9) & (start < last)]
    _, counts = np.unique(np.round(start * 1e9).astype(np.int64), return_counts=True)
    p_hat = float(np.sum(counts[counts > 1])) / start.size
    n = start.size

    # Exact for this MAC: the straightforward slot loop, run 30x longer (its error is 5x smaller).
    p_ref = slot_reference_collision_probability(
        n_stations, cw, 30 * n, np.random.default_rng(1234)
    )
    # Transmissions in one collision are not independent: widen by the mean group size.
    groups = 1.0 + p_ref
    assert abs(p_hat - p_ref) <= 4.0 * math.sqrt(groups * p_ref * (1 - p_ref) / n), (p_hat, p_ref)

    # Bianchi's fixed-CW approximation tau = 2/(CW+2): within 0.03 for CW 15 (n <= 10) and
    # within 0.1 for CW 3 at n = 2; it overestimates as n grows (after a busy period only the
    # previous transmitter can go in the first slot, which the per-slot model ignores).
    tau = 2.0 / (cw + 2.0)
    p_bianchi = 1.0 - (1.0 - tau) ** (n_stations - 1)
    assert abs(p_ref - p_bianchi) <= (0.03 if cw == 15 else 0.1), (p_ref, p_bianchi)
    assert abs(p_hat - p_bianchi) <= (0.03 if cw == 15 else 0.1), (p_hat, p_bianchi)
