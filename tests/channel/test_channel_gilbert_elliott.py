"""Gilbert–Elliott against its closed forms: geometric sojourns, mean loss, loss-run lengths.

2 000 independent directed links (20 transmitters × 100 receivers) × 500 frames each.
Tolerances: Z = 4.5 standard errors; for run-length frequencies the runs are nearly
independent (each starts after a received frame), so their counts are binomial.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from channel.errors import ChannelParameterError
from channel.gilbert_elliott import GilbertElliott
from channel.link_state import LinkState
from channel.stages import LinkBatch

N_TX, N_RX, FRAMES = 20, 100, 500
Z = 4.5
RX = np.arange(500, 500 + N_RX, dtype=np.int64)


def simulate(model: GilbertElliott, seed: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Losses and states, each (links, frames) of bool."""
    state = LinkState(model.state_fields, seed, 5)
    lost = np.empty((N_TX * N_RX, FRAMES), dtype=bool)
    bad = np.empty_like(lost)
    for tx in range(N_TX):
        rows_of = slice(tx * N_RX, (tx + 1) * N_RX)
        for k in range(FRAMES):
            links = LinkBatch(
                0.1 * k, tx, RX, np.full(N_RX, 50.0), 0.0, np.zeros(N_RX),
                np.zeros(2), np.zeros((N_RX, 2)), 5.9e9, 0.0, np.zeros(N_RX),
            )  # fmt: skip
            lost[rows_of, k] = model.link_losses(links, state.rows(tx, RX))
            bad[rows_of, k] = state.rows(tx, RX).values[0] > 0.5
    return lost, bad


def windowed(pmf: np.ndarray) -> np.ndarray:
    """The pmf of *complete* runs seen in a window of FRAMES frames: a run of length k fits in
    FRAMES − k − 1 places, so long runs are under-represented (length bias)."""
    k = np.arange(1, pmf.size + 1)
    w = pmf * np.maximum(FRAMES - k - 1, 0)
    return w / w.sum()


def geometric(mean: float) -> np.ndarray:
    p = 1.0 / mean
    k = np.arange(1, FRAMES)
    return (1 - p) ** (k - 1) * p


def runs(x: np.ndarray) -> list[int]:
    """Lengths of the complete runs of True in each row (not touching either end)."""
    out: list[int] = []
    for row in x:
        edges = np.diff(np.concatenate(([0], row.astype(np.int8), [0])))
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        for a, b in zip(starts, stops, strict=True):
            if a > 0 and b < row.size:
                out.append(int(b - a))
    return out


@pytest.fixture(scope="module")
def classic() -> tuple[GilbertElliott, np.ndarray, np.ndarray]:
    model = GilbertElliott(mean_good_frames=20.0, mean_bad_frames=4.0)
    lost, bad = simulate(model)
    return model, lost, bad


def test_sojourns_are_geometric_with_the_configured_means(
    classic: tuple[GilbertElliott, np.ndarray, np.ndarray],
) -> None:
    _, _, bad = classic
    for runs_of, mean in ((runs(bad), 4.0), (runs(~bad), 20.0)):
        n = len(runs_of)
        length = np.array(runs_of)
        seen = windowed(geometric(mean))
        k = np.arange(1, seen.size + 1)
        seen_mean = float((k * seen).sum())
        seen_var = float((k * k * seen).sum()) - seen_mean**2
        assert abs(length.mean() - seen_mean) < Z * math.sqrt(seen_var / n)
        for j in (1, 2, 3, 5, 10):
            e = float(seen[j - 1])
            assert abs(np.mean(length == j) - e) < Z * math.sqrt(e * (1 - e) / n)
    # leaving probabilities, from the transitions themselves (no window bias)
    was, now = bad[:, :-1], bad[:, 1:]
    for state, leave in ((True, 0.25), (False, 0.05)):
        at = was == state
        n = int(at.sum())
        rate = float(np.mean(now[at] != state))
        assert abs(rate - leave) < Z * math.sqrt(leave * (1 - leave) / n)


def test_classic_mean_loss_and_run_lengths(
    classic: tuple[GilbertElliott, np.ndarray, np.ndarray],
) -> None:
    model, lost, bad = classic
    assert model.mean_loss() == pytest.approx(4.0 / 24.0)
    # every frame in the bad state is lost, none in the good one
    np.testing.assert_array_equal(lost, bad)
    # per-link loss ratios are independent across links: SE from their spread
    ratios = lost.mean(axis=1)
    assert abs(ratios.mean() - model.mean_loss()) < Z * ratios.std(ddof=1) / math.sqrt(ratios.size)
    pmf = model.run_length_pmf(6)
    np.testing.assert_allclose(pmf, [(0.75 ** (k - 1)) * 0.25 for k in range(1, 7)], rtol=1e-12)


def test_partial_losses_mean_and_run_length_closed_form() -> None:
    """e_G, e_B not 0/1: loss runs are no longer geometric; check against the matrix form."""
    model = GilbertElliott(mean_good_frames=10.0, mean_bad_frames=5.0, loss_good=0.05, loss_bad=0.7)
    lost, _ = simulate(model, seed=7)
    ratios = lost.mean(axis=1)
    expected_mean = (2 / 3) * 0.05 + (1 / 3) * 0.7
    assert model.mean_loss() == pytest.approx(expected_mean)
    assert abs(ratios.mean() - expected_mean) < Z * ratios.std(ddof=1) / math.sqrt(ratios.size)
    length = np.array(runs(lost))
    n = length.size
    pmf = model.run_length_pmf(FRAMES - 1)
    assert pmf.sum() == pytest.approx(1.0) and pmf[0] > pmf[1] > pmf[2]
    # it is not geometric: the ratio P(k+1)/P(k) rises with k (bursts lengthen in the bad state)
    assert pmf[1] / pmf[0] < pmf[4] / pmf[3]
    seen = windowed(pmf)
    for k in range(1, 7):
        e = float(seen[k - 1])
        assert abs(np.mean(length == k) - e) < Z * math.sqrt(e * (1 - e) / n)


def test_hand_computed_run_length_pmf() -> None:
    """P(L=1) for p = 0.1, q = 0.2, e_G = 0.05, e_B = 0.7, worked out by hand.

    π = (2/3, 1/3). Start s = π D₀ P D₁: π D₀ = (0.6333…, 0.1); times P = (0.59, 0.14333…);
    times D₁ = (0.0295, 0.100333…), sum 0.129833…. End vector P D₀ 1 = (0.885, 0.43).
    P(L=1) = (0.0295·0.885 + 0.100333·0.43)/0.129833 = 0.0692508/0.129833 = 0.533383.
    """
    model = GilbertElliott(mean_good_frames=10.0, mean_bad_frames=5.0, loss_good=0.05, loss_bad=0.7)
    assert model.run_length_pmf(1)[0] == pytest.approx(0.533383, abs=1e-6)


def test_parameters_are_checked() -> None:
    with pytest.raises(ChannelParameterError) as info:
        GilbertElliott(mean_good_frames=0.5, loss_bad=1.5)
    keys = {k for k, _ in info.value.problems}
    assert keys == {"mean_good_frames", "loss_bad"}
