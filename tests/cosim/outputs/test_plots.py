"""Communication figures: per-link curves that stay readable, aggregates that scale with links."""

from __future__ import annotations

import itertools
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure
from numpy.typing import NDArray

from cosim.outputs.fleet_plots import binned_percentiles
from cosim.outputs.plots import MAX_LINK_CURVES, communication_figures, plot_communication

PROPAGATION_S = 1.38e-4


def frame_log(n_vehicles: int, frames_each: int = 50, seed: int = 3) -> dict[str, NDArray[Any]]:
    """A synthetic frame log: every vehicle beacons at 10 Hz to every other one."""
    rng = np.random.default_rng(seed)
    rows: dict[str, list[float]] = {
        k: []
        for k in (
            "sender",
            "receiver",
            "tx_start_s",
            "created_s",
            "rx_time_s",
            "distance_m",
            "rx_power_dbm",
        )
    }
    for s, r in itertools.permutations(range(n_vehicles), 2):
        t = np.arange(frames_each) * 0.1 + 0.01 * s
        # symmetric geometry: both directions of a link see the same distance and delay
        distance = np.full(frames_each, 10.0 * abs(s - r))
        lost = rng.random(frames_each) < 0.1
        rows["sender"] += [s] * frames_each
        rows["receiver"] += [r] * frames_each
        rows["tx_start_s"] += t.tolist()
        rows["created_s"] += t.tolist()
        rows["rx_time_s"] += np.where(lost, np.nan, t + PROPAGATION_S + 1e-9 * s).tolist()
        rows["distance_m"] += distance.tolist()
        rows["rx_power_dbm"] += (-50.0 - 0.2 * distance + rng.normal(0, 3, frames_each)).tolist()
    return {k: np.asarray(v, dtype=float) for k, v in rows.items()}


def mean_power(distance_m: NDArray[np.float64]) -> NDArray[np.float64]:
    return -50.0 - 0.2 * np.asarray(distance_m, dtype=float)


def figures(n_vehicles: int) -> dict[str, Figure]:
    names = [f"v{i}" for i in range(n_vehicles)]
    return communication_figures(frame_log(n_vehicles), names, -73.0, mean_power)


def artists(fig: Figure) -> int:
    return sum(len(ax.lines) + len(ax.collections) for ax in fig.axes)


@pytest.fixture(autouse=True)
def close_figures() -> Any:
    yield
    plt.close("all")


def test_two_vehicles_get_one_curve_per_link_with_distinct_styles() -> None:
    fig = figures(2)["delay.png"]
    ax = fig.axes[0]
    assert len(ax.lines) == 2
    first, second = ax.lines
    # both directions coincide: the second is drawn thinner and dashed on top of the first
    for line in (first, second):
        np.testing.assert_allclose(line.get_ydata(), PROPAGATION_S * 1e3, rtol=1e-4)
    assert first.get_linewidth() > 2 * second.get_linewidth()
    assert first.get_linestyle() != second.get_linestyle()


def test_delay_is_in_ms_from_zero_without_offset_notation() -> None:
    fig = figures(2)["delay.png"]
    ax = fig.axes[0]
    fig.canvas.draw()
    assert "(ms)" in ax.get_ylabel()
    assert ax.yaxis.get_major_formatter().get_offset() == ""
    np.testing.assert_allclose(ax.lines[0].get_ydata(), PROPAGATION_S * 1e3, rtol=1e-4)
    low, high = ax.get_ylim()
    assert low == 0.0
    # the curve sits well inside the axes, not on its frame
    assert 1.1 * PROPAGATION_S * 1e3 < high < 2 * PROPAGATION_S * 1e3


def overlaps(a: Any, b: Any) -> bool:
    return bool(a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1)


@pytest.mark.parametrize("name", ["distance.png", "delay.png", "rx_power.png"])
def test_legends_do_not_cover_the_axes(name: str) -> None:
    fig = figures(3)[name]
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    ax = fig.axes[0]
    legend = ax.get_legend()
    assert legend is not None
    assert not overlaps(legend.get_window_extent(renderer), ax.get_window_extent(renderer))


def test_rx_power_names_the_link_of_every_loss_count_and_shows_no_fading_once_per_pair() -> None:
    log = frame_log(2)
    fig = communication_figures(log, ["a", "b"], -73.0, mean_power)["rx_power.png"]
    labels = [text.get_text() for text in fig.axes[0].get_legend().get_texts()]
    lost = {
        (s, r): int(np.isnan(log["rx_time_s"][(log["sender"] == s) & (log["receiver"] == r)]).sum())
        for s, r in ((0, 1), (1, 0))
    }
    assert f"lost frames a → b: {lost[(0, 1)]}" in labels
    assert f"lost frames b → a: {lost[(1, 0)]}" in labels
    no_fading = [label for label in labels if label.startswith("no fading")]
    assert no_fading == ["no fading (mean), a ↔ b"]
    line = next(ln for ln in fig.axes[0].lines if ln.get_label() == no_fading[0])
    assert line.get_zorder() > max(ln.get_zorder() for ln in fig.axes[0].lines if ln is not line)


def test_above_the_link_limit_the_artist_count_does_not_grow_with_links() -> None:
    small, large = 5, 12  # 20 and 132 directed links, both above the limit
    assert small * (small - 1) > MAX_LINK_CURVES
    few, many = figures(small), figures(large)
    for name in ("distance.png", "delay.png", "rx_power.png"):
        assert artists(few[name]) == artists(many[name]), name
        assert artists(many[name]) <= 6, name


def test_at_the_link_limit_every_link_has_its_own_delay_curve() -> None:
    n = 4  # 12 directed links
    assert n * (n - 1) == MAX_LINK_CURVES
    assert len(figures(n)["delay.png"].axes[0].lines) == MAX_LINK_CURVES


def test_binned_percentiles_equal_a_loop_over_bins() -> None:
    rng = np.random.default_rng(5)
    x = rng.uniform(0, 10, 2000)
    y = rng.normal(0, 1, 2000)
    edges = np.linspace(0, 10, 23)
    qs = [0.0, 5.0, 50.0, 99.0, 100.0]
    centres, got = binned_percentiles(x, y, edges, qs)
    for b in range(edges.size - 1):
        inside = (x >= edges[b]) & (x < edges[b + 1]) if b < edges.size - 2 else (x >= edges[b])
        np.testing.assert_allclose(got[:, b], np.percentile(y[inside], qs))
    np.testing.assert_allclose(centres, 0.5 * (edges[:-1] + edges[1:]))


def test_binned_percentiles_leave_empty_bins_nan() -> None:
    _, got = binned_percentiles(np.array([0.5]), np.array([2.0]), np.array([0.0, 1.0, 2.0]), [50])
    assert got[0, 0] == 2.0
    assert np.isnan(got[0, 1])


def test_plot_communication_writes_the_three_pngs(tmp_path: Any) -> None:
    paths = plot_communication(
        frame_log(6), [f"v{i}" for i in range(6)], -73.0, mean_power, tmp_path
    )
    assert sorted(p.name for p in paths) == ["delay.png", "distance.png", "rx_power.png"]
    for path in paths:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
