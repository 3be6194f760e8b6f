"""Counter-based draws: Philox4x32-10 against Random123's known answers; draws addressed by link.

The known-answer vectors are Random123's ``kat_vectors`` (counter, key → output).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from channel.counter_rng import complex_normal_block, complex_normals, link_keys, philox4x32
from channel.errors import ChannelParameterError
from channel.link_state import LinkState, vehicle_key, vehicle_keys

KAT = [
    ("00000000 00000000 00000000 00000000", "00000000 00000000",
     "6627e8d5 e169c58d bc57ac4c 9b00dbd8"),
    ("ffffffff ffffffff ffffffff ffffffff", "ffffffff ffffffff",
     "408f276d 41c83b0e a20bc7c6 6d5451fd"),
    ("243f6a88 85a308d3 13198a2e 03707344", "a4093822 299f31d0",
     "d16cfe09 94fdcceb 5001e420 24126ea1"),
]  # fmt: skip


def words(text: str) -> np.ndarray:
    return np.array([int(w, 16) for w in text.split()], dtype=np.uint64)


def test_philox_known_answers_vectorised() -> None:
    counters = np.stack([words(c) for c, _, _ in KAT], axis=1)
    keys = np.stack([words(k) for _, k, _ in KAT], axis=1)
    out = philox4x32(counters, keys)
    for j, (_, _, expected) in enumerate(KAT):
        np.testing.assert_array_equal(out[:, j], words(expected))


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
    full = state_draws([everyone] * 5, 8192)
    partial = state_draws([few] * 5, 8192)
    unblocked = state_draws([everyone] * 5, 1)
    for key in ((42, 12), (42, 17)):
        assert partial[key] == full[key] == unblocked[key]
    # the k-th update of link (42, r) is draw number k (Philox counter k >> 1): a direct call
    keys = link_keys(77, 3, 42, np.array([17], dtype=np.int64))
    direct = [complex(complex_normals(keys, np.int64(k)).ravel()[0]) for k in range(5)]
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
