"""``[outputs]``: validation with dotted keys, the large-run rule, and the CBR table."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim.config.outputs_section import OutputsSection
from cosim.config.scenario import load_scenario
from cosim.errors import ScenarioError
from cosim.outputs.cbr_stats import cbr_table, channel_busy_ratios
from cosim.run import simulate

PAIR = Path(__file__).resolve().parents[3] / "scenarios" / "parked_pair.toml"


def test_bad_outputs_keys_name_the_dotted_key_and_what_was_expected() -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(
            PAIR,
            [
                "outputs.frames=xlsx",
                "outputs.distance_bin_m=0",
                "outputs.large_run_vehicles=0",
                "outputs.delay_bin_s=-1",
                "outputs.colour=1",
            ],
        )
    found = {p.key: p.message for p in info.value.problems}
    assert set(found) == {
        "outputs.frames",
        "outputs.distance_bin_m",
        "outputs.large_run_vehicles",
        "outputs.delay_bin_s",
        "outputs.colour",
    }
    assert "parquet" in found["outputs.frames"]


def test_auto_is_csv_up_to_the_threshold_and_parquet_above() -> None:
    settings = OutputsSection(large_run_vehicles=20)
    assert [settings.format_of("frames", n) for n in (2, 20, 21)] == ["csv", "csv", "parquet"]
    assert [settings.is_large(n) for n in (20, 21)] == [False, True]
    chosen = OutputsSection(frames="none", samples="parquet")
    assert chosen.format_of("frames", 2) == "none" and chosen.format_of("samples", 2) == "parquet"


def test_cbr_table_equals_per_station_numpy_statistics() -> None:
    rng = np.random.default_rng(2)
    ratios = rng.beta(2.0, 5.0, size=(4, 37))
    table = cbr_table(ratios, ["a", "b", "c", "d"])
    for i in range(4):
        row = sorted(ratios[i].tolist())
        assert table["mean"][i] == pytest.approx(sum(row) / len(row), rel=1e-12)
        assert table["max"][i] == row[-1]
        for q in (50, 90, 99):  # linear interpolation between order statistics, by hand
            h = q / 100 * (len(row) - 1)
            lo = int(h)
            want = row[lo] + (h - lo) * (row[min(lo + 1, len(row) - 1)] - row[lo])
            assert table[f"p{q}"][i] == pytest.approx(want, rel=1e-12)
    assert table["windows"].tolist() == [37] * 4
    empty = cbr_table(np.zeros((2, 0)), ["a", "b"])
    assert np.isnan(empty["mean"]).all()


def test_cbr_hook_reads_only_a_tracking_medium() -> None:
    done = simulate(load_scenario(PAIR, ["scenario.duration_s=1", "radio.ideal=true"]))
    assert channel_busy_ratios(done.sim) is None  # the ideal link measures no CBR


def test_cbr_of_a_tracking_medium_reaches_cbr_csv(tmp_path: Path) -> None:
    """With the medium's CBR tracker (``sim.medium.cbr``), ``cbr.csv`` has its per-station means,
    and every station is busy at least while it sends: CBR ≥ rate × its own airtime."""
    from cosim.net.phy import airtime_s
    from cosim.outputs.table_read import read_table
    from cosim.run import run_scenario

    scenario = load_scenario(PAIR, ["scenario.duration_s=3"])
    sim = simulate(scenario).sim
    ratios = channel_busy_ratios(sim)
    if ratios is None:
        pytest.skip("this medium does not track CBR yet (cosim.net.cbr)")
    run_scenario(scenario, tmp_path / "out", plots=True)
    table = read_table(tmp_path / "out" / "cbr.csv")
    np.testing.assert_allclose(table["mean"], ratios.mean(axis=1), rtol=1e-9)
    frame_s = airtime_s(scenario.traffic.frame_bytes, scenario.radio.data_rate_mbps)
    own = scenario.traffic.sample_rate_hz * frame_s
    assert np.all(table["mean"] >= own * 0.95)
    assert (tmp_path / "out" / "cbr.png").is_file()
