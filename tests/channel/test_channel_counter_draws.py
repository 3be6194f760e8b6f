"""Counter-based draws: SplitMix64 against its published outputs, the statistics of the draws
(uniformity, normality, independence across keys and counters, KS and χ² tests at fixed seeds),
draws addressed by link, and the state's vectorised slot map against a dict-of-links loop.

Statistical thresholds: p-values above 10⁻⁴ (KS, χ²) and |r| below 4.5 standard errors, each a
false-alarm probability of about 10⁻⁵ per assertion for a correct generator.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from channel.counter_rng import (
    complex_normal_block,
    complex_normals,
    counter_words,
    link_keys,
    mix64,
)
from channel.errors import ChannelParameterError
from channel.link_state import (
    DIRECT_MARGIN,
    REAL_COUNTERS,
    LinkState,
    vehicle_key,
    vehicle_keys,
)

P_MIN = 1e-4
Z = 4.5
MASK64 = 2**64 - 1
GAMMA = 0x9E3779B97F4A7C15


def splitmix64(seed: int, count: int) -> list[int]:
    """The reference generator, in plain Python integers (Steele, Lea & Flood 2014)."""
    out, x = [], seed
    for _ in range(count):
        x = (x + GAMMA) & MASK64
        z = x
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
        out.append(z ^ (z >> 31))
    return out


def test_mix64_is_splitmix64() -> None:
    # SplitMix64 seeded with 0: its first three outputs as published
    assert splitmix64(0, 3) == [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]
    for seed in (0, 1, 0xDEADBEEF, MASK64):
        states = np.array([(seed + k * GAMMA) & MASK64 for k in range(50)], dtype=np.uint64)
        assert mix64(states).tolist() == splitmix64(seed, 50)


def test_counter_words_are_the_documented_hash() -> None:
    keys = link_keys(9, 2, 4, np.arange(5, dtype=np.int64))
    got = counter_words(keys, np.arange(7, dtype=np.int64)[:, None])
    for k in range(7):
        (hk,) = splitmix64(k, 1)
        for j, key in enumerate(keys.tolist()):
            assert int(got[k, j]) == splitmix64((int(key) + hk) & MASK64, 1)[0]


def uniforms() -> tuple[np.ndarray, np.ndarray]:
    """The two 32-bit halves of 400 links × 500 counters as uniforms on [0, 1), (500, 400)."""
    keys = link_keys(2024, 1, 77, np.arange(400, dtype=np.int64))
    w = counter_words(keys, np.arange(500, dtype=np.int64)[:, None])
    return (w >> np.uint64(32)).astype(float) / 2.0**32, (w & np.uint64(0xFFFFFFFF)).astype(
        float
    ) / 2.0**32


def test_words_are_uniform() -> None:
    hi, lo = uniforms()
    for u in (hi, lo):
        assert stats.kstest(u.ravel(), "uniform").pvalue > P_MIN
        # every byte value equally likely in the low byte (a χ² over 256 cells)
        counts = np.bincount((u.ravel() * 2**32).astype(np.int64) & 0xFF, minlength=256)
        assert stats.chisquare(counts).pvalue > P_MIN


@pytest.mark.parametrize("axis", [0, 1])
def test_neighbours_are_independent(axis: int) -> None:
    """Successive counters of a link (axis 0) and neighbouring keys at a counter (axis 1):
    uncorrelated, and the pairs uniform on a 16 × 16 grid (χ²)."""
    hi, lo = uniforms()
    for u in (hi, lo):
        a, b = (u[:-1], u[1:]) if axis == 0 else (u[:, :-1], u[:, 1:])
        a, b = a.ravel(), b.ravel()
        assert abs(np.corrcoef(a, b)[0, 1]) < Z / math.sqrt(a.size)
        cells = np.bincount((a * 16).astype(int) * 16 + (b * 16).astype(int), minlength=256)
        assert stats.chisquare(cells).pvalue > P_MIN
    # the two halves of one word are independent of each other
    assert abs(np.corrcoef(hi.ravel(), lo.ravel())[0, 1]) < Z / math.sqrt(hi.size)


def test_neighbouring_transmitters_and_streams_are_independent() -> None:
    rx = np.arange(2000, dtype=np.int64)
    base = complex_normals(link_keys(5, 1, 10, rx), 3)
    for other in (link_keys(5, 1, 11, rx), link_keys(5, 2, 10, rx), link_keys(6, 1, 10, rx)):
        r = complex(np.mean(base * np.conj(complex_normals(other, 3))))
        assert abs(r) < Z * math.sqrt(1.0 / rx.size)


def test_normals_pass_ks_against_their_laws() -> None:
    keys = link_keys(31, 2, 8, np.arange(300, dtype=np.int64))
    w = complex_normal_block(keys, 0, 200).ravel()
    for part in (w.real, w.imag):
        assert stats.kstest(part, "norm", args=(0.0, math.sqrt(0.5))).pvalue > P_MIN
    assert stats.kstest(np.abs(w) ** 2, "expon").pvalue > P_MIN
    assert stats.kstest(np.angle(w), "uniform", args=(-math.pi, 2 * math.pi)).pvalue > P_MIN


def test_complex_normals_are_cn01() -> None:
    keys = link_keys(123, 0, 5, np.arange(2000, dtype=np.int64))
    w = complex_normals(keys, np.arange(50, dtype=np.int64)[:, None]).ravel()
    n = w.size
    z = 4.5
    assert abs(np.mean(np.abs(w) ** 2) - 1.0) < z / math.sqrt(n)  # |w|² ~ Exp(1), var 1
    assert abs(np.mean(w.real)) < z * math.sqrt(0.5 / n)
    assert abs(np.mean(w.real * w.imag)) < z * 0.5 / math.sqrt(n)
    assert abs(np.mean(w.real**2) - 0.5) < z * math.sqrt(0.5 / n)


def state_draws(rx_sets: list[np.ndarray], per_block: int) -> dict[tuple[int, int], list[complex]]:
    """Draws per link from a LinkState fed with the receiver sets in turn."""
    state = LinkState((), seed=77, stream=3, draws_per_block=per_block)
    out: dict[tuple[int, int], list[complex]] = {}
    for rx in rx_sets:
        rows = state.rows(42, rx)
        for key, w in zip(rx.tolist(), rows.normals().tolist(), strict=True):
            out.setdefault((42, key), []).append(w)
    return out


def test_draws_do_not_depend_on_other_links_or_blocks() -> None:
    everyone = np.arange(10, 30, dtype=np.int64)
    few = np.array([12, 17], dtype=np.int64)
    shuffled = np.array([29, 17, 10, 12], dtype=np.int64)
    full = state_draws([everyone] * 5, 8192)
    partial = state_draws([few] * 5, 8192)
    unblocked = state_draws([everyone] * 5, 1)
    mixed = state_draws([everyone, few, shuffled, everyone[::-1], few], 8192)
    for key in ((42, 12), (42, 17)):
        assert partial[key] == full[key] == unblocked[key] == mixed[key]
    # the k-th update of link (42, r) is draw number k: a direct call
    keys = link_keys(77, 3, 42, np.array([17], dtype=np.int64))
    direct = [complex(complex_normals(keys, k).ravel()[0]) for k in range(5)]
    assert full[(42, 17)] == pytest.approx(direct, abs=0)


def test_late_vehicle_gets_the_same_draws_as_if_present() -> None:
    early = np.arange(1, 6, dtype=np.int64)
    late = np.arange(1, 9, dtype=np.int64)
    mixed = state_draws([early, early, late, late], 8192)
    always = state_draws([late] * 4, 8192)
    assert mixed[(42, 3)] == always[(42, 3)]
    assert mixed[(42, 8)] == always[(42, 8)][2:]  # counters 2, 3: the transmitter's updates


def test_vehicle_keys_are_stable_and_distinct() -> None:
    assert vehicle_key("leader") == vehicle_key("leader")
    keys = vehicle_keys([f"car{i}" for i in range(600)])
    assert np.unique(keys).size == 600 and keys.max() < 2**32
    with pytest.raises(ChannelParameterError, match="share link key"):
        vehicle_keys(["a", "b", "a"])


def test_block_equals_direct_draws_at_any_start() -> None:
    keys = link_keys(5, 1, 2, np.arange(7, dtype=np.int64))
    for start, rows in ((0, 5), (3, 4), (10, 1), (7, 9)):
        block = complex_normal_block(keys, start, rows)
        direct = complex_normals(keys, np.arange(start, start + rows, dtype=np.int64)[:, None])
        np.testing.assert_array_equal(block, direct)


def test_direct_draws_for_few_receivers_equal_the_block() -> None:
    """With many vehicles seen, a call for a few receivers hashes them directly: same numbers."""
    everyone = np.arange(1000, 1000 + DIRECT_MARGIN + 50, dtype=np.int64)
    few = everyone[[3, 40, 7]]
    direct = state_draws([everyone, few, few, everyone, few], 8192)
    blocked = state_draws([everyone] * 5, 8192)
    for key in few.tolist():
        assert direct[(42, key)] == blocked[(42, key)]


def test_fresh_says_whether_a_link_was_never_stored() -> None:
    for reciprocal in (False, True):
        state = LinkState(("x",), 1, 0, reciprocal=reciprocal)
        rx = np.array([5, 6, 7], dtype=np.int64)
        rows = state.rows(1, rx)
        assert rows.fresh and np.isnan(rows.values).all()
        rows.store(np.ones((1, 3)))
        assert not state.rows(1, rx).fresh
        assert state.rows(1, rx[:2].copy()).fresh is False
        assert state.rows(1, np.array([7, 8], dtype=np.int64)).fresh  # 8 is new
        # the pair 1–6 was stored from 1's side: from 6's side it is known only if reciprocal
        assert state.rows(6, np.array([1], dtype=np.int64)).fresh is (not reciprocal)


@pytest.mark.parametrize("reciprocal", [False, True])
def test_state_equals_a_dict_of_links(reciprocal: bool) -> None:
    """Random transmitters, random receiver subsets in random order (vehicles joining on the
    way): what each call reads and its draws equal a dict keyed by link, filled in a loop."""
    rng = np.random.default_rng(8)
    vehicles = rng.choice(2**32, size=40, replace=False).astype(np.int64)
    state = LinkState(("a", "b"), 3, 1, reciprocal=reciprocal)
    stored: dict[tuple[int, int], tuple[float, float]] = {}
    updates: dict[int, int] = {}
    for step in range(300):
        pool = vehicles[: 10 + step // 10]  # vehicles keep arriving
        tx = int(rng.choice(pool))
        others = pool[pool != tx]
        rx = rng.permutation(others)[: int(rng.integers(0, others.size + 1))]
        if step % 7 == 0:
            rx = others  # the same keys again, sometimes
        rows = state.rows(tx, rx)
        k = updates.get(tx, 0)
        updates[tx] = k + 1
        keys = link_keys(3, 1, tx, rx)
        want_w = [complex(complex_normals(keys[j : j + 1], k)[0]) for j in range(rx.size)]
        assert rows.normals().tolist() == want_w
        for j, r in enumerate(rx.tolist()):
            link = (min(tx, r), max(tx, r)) if reciprocal else (tx, r)
            want = stored.get(link, (math.nan, math.nan))
            np.testing.assert_array_equal(rows.values[:, j], want)
        assert rows.fresh == any(
            ((min(tx, r), max(tx, r)) if reciprocal else (tx, r)) not in stored for r in rx.tolist()
        )
        new = rng.normal(size=(2, rx.size))
        rows.store(new)
        for j, r in enumerate(rx.tolist()):
            link = (min(tx, r), max(tx, r)) if reciprocal else (tx, r)
            stored[link] = (float(new[0, j]), float(new[1, j]))


def real_draws(rx_sets: list[np.ndarray], per_block: int = 8192) -> dict[int, list[float]]:
    state = LinkState((), seed=5, stream=1, reciprocal=True, draws_per_block=per_block)
    out: dict[int, list[float]] = {}
    for rx in rx_sets:
        for key, x in zip(rx.tolist(), state.rows(3, rx).real_normals().tolist(), strict=True):
            out.setdefault(key, []).append(x)
    return out


def test_real_normals_are_addressed_like_the_complex_ones() -> None:
    everyone = np.arange(100, 100 + DIRECT_MARGIN + 40, dtype=np.int64)
    few = everyone[[5, 9]]
    full = real_draws([everyone] * 7)
    assert real_draws([few] * 7)[105] == full[105] == real_draws([everyone] * 7, 1)[105]
    assert real_draws([everyone, few, everyone[::-1], few, few, everyone, few])[109] == full[109]
    # draw k: √2 × Re (k even) or Im (k odd) of complex draw REAL_COUNTERS + k // 2
    keys = link_keys(5, 1, 3, np.array([105], dtype=np.int64))
    pairs = [complex(complex_normals(keys, REAL_COUNTERS + k)[0]) for k in range(4)]
    want = [math.sqrt(2) * (p.real, p.imag)[k % 2] for k in range(7) for p in [pairs[k // 2]]]
    assert full[105] == pytest.approx(want, abs=0)


def test_real_normals_are_standard_and_independent() -> None:
    rx = np.arange(500, dtype=np.int64)
    state = LinkState((), seed=12, stream=4, reciprocal=True)
    x = np.array([state.rows(8, rx).real_normals() for _ in range(200)])  # (updates, links)
    assert stats.kstest(x.ravel(), "norm").pvalue > P_MIN
    for a, b in ((x[:-1], x[1:]), (x[:, :-1], x[:, 1:])):  # successive updates, neighbours
        assert abs(np.corrcoef(a.ravel(), b.ravel())[0, 1]) < Z / math.sqrt(a.size)
    # not the complex draws of the same links and updates
    w = LinkState((), seed=12, stream=4, reciprocal=True).rows(8, rx).normals()
    assert abs(np.corrcoef(x[0], w.real)[0, 1]) < Z / math.sqrt(rx.size)


def test_together_only_for_the_same_links_of_the_previous_store() -> None:
    state = LinkState(("t",), 1, 0)
    rx = np.array([4, 5, 6], dtype=np.int64)
    rows = state.rows(1, rx)
    assert not rows.together
    rows.store(np.zeros((1, 3)))
    assert state.rows(1, rx).together  # not stored: the previous store is still the last
    assert not state.rows(1, rx[:2].copy()).together
    assert not LinkState(("t",), 1, 0, reciprocal=True).rows(1, rx).together


def test_a_store_survives_the_state_growing_in_between() -> None:
    state = LinkState(("x",), 1, 0)
    rx = np.arange(3, dtype=np.int64)
    rows = state.rows(100, rx)
    state.rows(101, np.arange(3, 20, dtype=np.int64))  # new vehicles: the arrays grow
    rows.values[0] = 7.0
    rows.store(rows.values)
    np.testing.assert_array_equal(state.rows(100, rx).values[0], 7.0)
