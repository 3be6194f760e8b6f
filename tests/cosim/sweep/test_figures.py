"""Sweep figures: titled, intervals inside the metric's range, no bar hidden under another."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pytest

from cosim.sweep.aggregate import METRICS, ConfigStats
from cosim.sweep.expand import Configuration
from cosim.sweep.figures import metric_vs_k_figure
from cosim.sweep.intervals import metric_ci

# per (K, rate): two seeds' AUC; their plain t-interval leaves [0, 1]
AUC = {(0, 18): [0.60, 0.89], (0, 27): [0.70, 0.86], (3, 18): [0.75, 0.80], (3, 27): [0.80, 0.84]}


def stats(seeds: dict[tuple[int, int], list[float]]) -> list[ConfigStats]:
    out = []
    for (k, rate), values in seeds.items():
        config = Configuration(
            label=f"k{k}_r{rate}",
            reference="",
            axis_values=(("channel.k_factor", k), ("radio.data_rate_mbps", rate)),
            overrides=(),
        )
        metrics = {m: metric_ci(m, values if m == "auc" else [np.nan]) for m in METRICS}
        out.append(ConfigStats(config, metrics))
    return out


@pytest.fixture(autouse=True)
def close_figures() -> Any:
    yield
    plt.close("all")


def test_auc_bars_stay_inside_the_unit_interval_and_the_title_warns() -> None:
    fig = metric_vs_k_figure(stats(AUC), "auc", "AUC", "AUC vs K")
    ax = fig.axes[0]
    title = ax.get_title()
    assert title.startswith("AUC vs K")
    assert "only 2 seeds (< 5)" in title
    segments = [seg for coll in ax.collections for seg in coll.get_segments()]
    assert len(segments) == len(AUC)
    for seg in segments:
        low, high = sorted(seg[:, 1])
        assert 0.0 < low < high < 1.0
    expected = metric_ci("auc", AUC[(0, 18)])
    assert any(np.allclose(sorted(seg[:, 1]), [expected.low, expected.high]) for seg in segments)


def test_rates_at_one_k_are_drawn_apart() -> None:
    fig = metric_vs_k_figure(stats(AUC), "auc", "AUC", "AUC vs K")
    xs = [seg[0, 0] for coll in fig.axes[0].collections for seg in coll.get_segments()]
    assert len(set(np.round(xs, 9))) == len(AUC)
    # ... but each stays next to its K
    assert all(min(abs(x - 0), abs(x - 3)) < 0.1 for x in xs)


def test_five_seeds_give_no_warning() -> None:
    five = {key: [*values, 0.8, 0.81, 0.79] for key, values in AUC.items()}
    fig = metric_vs_k_figure(stats(five), "auc", "AUC", "AUC vs K")
    assert "warning" not in fig.axes[0].get_title()
