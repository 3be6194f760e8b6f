"""The figures drawn from aggregates: written for any run size, CBR only when measured."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim.outputs.aggregates import RunAggregates
from cosim.outputs.distance_stats import distance_table
from cosim.outputs.scale_plots import plot_scale

PNG = b"\x89PNG\r\n\x1a\n"


def aggregates() -> RunAggregates:
    rng = np.random.default_rng(4)
    n = 4000
    distance = rng.uniform(0.0, 600.0, n)
    lost = rng.random(n) < distance / 700.0
    cause = np.where(lost, rng.choice([1, 2, 5], n), 0).astype(np.int8)
    created = np.sort(rng.uniform(0.0, 10.0, n))
    agg = RunAggregates(50.0)
    agg.add_block(
        {
            "sender": rng.integers(0, 5, n),
            "receiver": rng.integers(5, 10, n),
            "created_s": created,
            "rx_time_s": np.where(lost, np.nan, created + 3e-4),
            "cause": cause,
            "distance_m": distance,
        }
    )
    return agg


def test_distance_table_shares_add_up_to_the_rows() -> None:
    table = distance_table(aggregates())
    lost = sum(v for k, v in table.items() if k.startswith("lost_"))
    assert (table["received"] + lost).tolist() == table["rows"].tolist()
    assert table["distance_lo_m"].tolist() == [50.0 * b for b in range(12)]
    assert np.all(np.diff(table["pdr"][[0, -1]]) < 0)  # fewer arrive far away


def test_figures_are_written_with_and_without_cbr(tmp_path: Path) -> None:
    table = distance_table(aggregates())
    paths = plot_scale(table, None, tmp_path / ".")
    assert [p.name for p in paths] == ["pdr_distance.png", "loss_causes.png"]
    ratios = np.random.default_rng(1).beta(2.0, 9.0, size=(30, 100))
    paths = plot_scale(table, ratios, tmp_path)
    assert [p.name for p in paths][-1] == "cbr.png"
    for path in paths:
        assert path.read_bytes().startswith(PNG)
