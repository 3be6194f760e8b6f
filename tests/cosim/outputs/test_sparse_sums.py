"""Per-link counters: the dense form, the sparse form and a switch between them count alike."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from cosim.outputs.sparse_sums import LinkCounters

SLOTS = 16


def _blocks(seed: int) -> list[tuple[np.ndarray, ...]]:
    """Blocks of rows whose station indices grow from block to block (so the dense form grows)."""
    rng = np.random.default_rng(seed)
    out = []
    for top in (5, 40, 70, 130):
        m = int(rng.integers(50, 400))
        sender = rng.integers(0, top, m)
        receiver = (sender + rng.integers(1, top, m)) % top
        cause = rng.integers(0, 6, m)
        received = rng.random(m) < 0.6
        out.append((sender, receiver, cause, received))
    return out


def _loop_counts(blocks: list[tuple[np.ndarray, ...]]) -> dict[tuple[int, int, int], int]:
    counts: Counter[tuple[int, int, int]] = Counter()
    for sender, receiver, cause, received in blocks:
        for s, r, c, got in zip(sender, receiver, cause, received, strict=True):
            counts[int(s), int(r), int(c)] += 1
            if got:
                counts[int(s), int(r), SLOTS - 1] += 1
    return dict(counts)


@pytest.mark.parametrize("dense_max_entries", [1 << 24, 64 * 64 * SLOTS, 0])
def test_counts_equal_a_loop_whether_dense_sparse_or_switched(dense_max_entries: int) -> None:
    blocks = _blocks(3)
    counters = LinkCounters(SLOTS, dense_max_entries=dense_max_entries)
    for block in blocks:
        counters.add(*block)
    links, counts = counters.counts()
    expected = _loop_counts(blocks)
    got = {
        (int(s), int(r), k): int(counts[i, k])
        for i, (s, r) in enumerate(links.tolist())
        for k in range(SLOTS)
        if counts[i, k]
    }
    assert got == expected
    assert links.tolist() == sorted(links.tolist())
    assert len(links) == len({(s, r) for s, r, _ in expected})
