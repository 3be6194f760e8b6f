"""Abnormality figures: one legend that explains every mark, ROC curves that stay visible."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.patches import Patch

from agents.evaluation import roc_curve
from cosim.awareness.evaluation import PairSeries
from cosim.outputs.awareness_plots import MAX_PAIRS, roc_figure, theta_figure


def curves(n_vehicles: int, seed: int = 2) -> dict[tuple[int, int], Any]:
    """Every (observer, observed) pair; an observer's view equals the vehicle's own filter."""
    rng = np.random.default_rng(seed)
    time_s = np.arange(300) * 0.1
    out = {}
    for j in range(n_vehicles):
        label = (time_s > 10) & (time_s < 15)
        score = np.clip(rng.normal(0.3, 0.1, time_s.size) + 0.3 * label, 0, 1)
        for i in range(n_vehicles):
            series = PairSeries(i, j, time_s, score, label, np.ones(time_s.size, dtype=bool))
            out[(i, j)] = (series, roc_curve(score, label))
    return out


@pytest.fixture(autouse=True)
def close_figures() -> Any:
    yield
    plt.close("all")


def test_theta_figure_has_one_legend_for_every_panel_with_interval_and_held_theta() -> None:
    fig = theta_figure(curves(2), ["leader", "follower"], 0.4)
    assert len(fig.axes) == 4
    assert all(ax.get_legend() is None for ax in fig.axes)
    (legend,) = fig.legends
    labels = [t.get_text() for t in legend.get_texts()]
    assert any("held" in label and "lost" in label for label in labels)
    assert "detection threshold 0.4" in labels
    patches = [h for h in legend.legend_handles if isinstance(h, Patch)]
    assert len(patches) == 1
    assert "abnormal" in labels[legend.legend_handles.index(patches[0])]
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    box = legend.get_window_extent(renderer)
    for ax in fig.axes:
        # the shared legend sits above the panels, overlapping none of them
        assert box.y0 >= ax.get_window_extent(renderer).y1


def test_roc_lines_of_one_observed_vehicle_are_distinguishable() -> None:
    fig = roc_figure(curves(2), ["leader", "follower"])
    ax = fig.axes[0]
    lines = [line for line in ax.lines if line.get_label() != "chance"]
    assert len(lines) == 4
    for observed in ("leader", "follower"):
        group = [ln for ln in lines if str(ln.get_label()).startswith(observed + ",")]
        assert len(group) == 2
        own, other = group
        np.testing.assert_array_equal(own.get_xydata(), other.get_xydata())
        assert own.get_linewidth() > 2 * other.get_linewidth()
        assert own.get_linestyle() != other.get_linestyle()


def test_many_pairs_are_capped_and_the_title_says_so() -> None:
    n = 5  # 25 pairs
    fig = roc_figure(curves(n), [f"v{i}" for i in range(n)])
    lines = [line for line in fig.axes[0].lines if line.get_label() != "chance"]
    assert len(lines) == MAX_PAIRS
    assert f"first {MAX_PAIRS} of {n * n} pairs" in fig.axes[0].get_title()
    theta = theta_figure(curves(n), [f"v{i}" for i in range(n)], 0.4)
    assert len(theta.axes) == MAX_PAIRS
    assert f"first {MAX_PAIRS} of {n * n} pairs" in theta.texts[0].get_text()
