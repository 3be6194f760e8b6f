"""A run's streamed logs and aggregates against the whole in-memory log of the same simulation.

Block sizes are made small here so that every log is written in many blocks (and samples spilled
many times) within a short run.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import cosim.engine.records as records
import cosim.outputs.aggregates as aggregates
import cosim.outputs.frame_log as frame_log
from channel.protocols import LossCause
from cosim.config.scenario import Scenario, load_scenario
from cosim.outputs.aggregates import RunAggregates
from cosim.outputs.frame_log import RECEPTION_FILE_COLUMNS, with_cause_names
from cosim.outputs.link_stats import link_summary
from cosim.outputs.run_outputs import LOG_COLUMNS, read_run_log
from cosim.outputs.table_read import read_table
from cosim.outputs.tables import table_to_csv
from cosim.run import run_scenario, simulate

LINE = """
[scenario]
seed = 5
duration_s = 3.0
[radio]
data_rate_mbps = 6
[mobility]
kind = "parked"
[mobility.parked]
layout = "line"
count = 6
length_m = 700.0
"""


@pytest.fixture(autouse=True)
def small_blocks(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(frame_log, "BLOCK_ROWS", 97)
    monkeypatch.setattr(frame_log, "FRAME_BLOCK_ROWS", 13)
    monkeypatch.setattr(records, "SPILL_ROWS", 29)
    monkeypatch.setattr(records, "BLOCK_ROWS", 31)
    monkeypatch.setattr(aggregates, "BLOCK_ROWS", 89)


def line(tmp_path: Path, *overrides: str) -> Scenario:
    path = tmp_path / "line.toml"
    path.write_text(LINE, encoding="utf-8")
    return load_scenario(path, overrides)


def logs(out: Path) -> dict[str, dict[str, np.ndarray]]:
    return {stem: read_run_log(out, stem) for stem in LOG_COLUMNS}


def test_streamed_csv_is_the_whole_log_written_at_once(tmp_path: Path) -> None:
    scenario = line(tmp_path)
    run_scenario(scenario, tmp_path / "out", plots=False)
    sim = simulate(scenario).sim  # same seed, logs in memory
    rx = sim.log.receptions()
    assert rx["frame_id"].size > 5 * frame_log.BLOCK_ROWS  # many blocks
    samples = sim.samples.columns()
    names = np.asarray(sim.names, dtype=object)
    named = {}
    for key, values in samples.items():
        named[key] = values
        if key == "vehicle":
            named["name"] = names[values]
    out = tmp_path / "out"
    assert (out / "frames.csv").read_text() == table_to_csv(with_cause_names(rx))
    assert (out / "transmissions.csv").read_text() == table_to_csv(sim.log.frames())
    assert (out / "samples.csv").read_text() == table_to_csv(named)
    assert not (out / ".spill").exists()


def test_parquet_and_csv_hold_the_same_rows(tmp_path: Path) -> None:
    csv_dir, parquet_dir = tmp_path / "csv", tmp_path / "parquet"
    run_scenario(line(tmp_path), csv_dir, plots=False)
    parquet = line(tmp_path, "outputs.frames=parquet", "outputs.samples=parquet")
    run_scenario(parquet, parquet_dir, plots=False)
    assert {p.suffix for p in parquet_dir.iterdir() if p.stem in ("frames", "samples")} == {
        ".parquet"
    }
    a, b = logs(csv_dir), logs(parquet_dir)
    assert a.keys() == b.keys() == {"frames", "transmissions", "samples"}
    for stem in a:
        assert list(a[stem]) == list(b[stem])
        for name in a[stem]:
            x, y = a[stem][name], b[stem][name]
            assert x.shape == y.shape and x.size > 0
            if x.dtype.kind == "f":
                np.testing.assert_allclose(x, y, rtol=5e-10, atol=0)  # CSV keeps 10 digits
            else:
                assert x.tolist() == y.tolist(), (stem, name)
    summary = json.loads((csv_dir / "summary.json").read_text())
    assert summary == json.loads((parquet_dir / "summary.json").read_text())


def test_parquet_log_reads_back_exactly(tmp_path: Path) -> None:
    scenario = line(tmp_path, "outputs.frames=parquet")
    run_scenario(scenario, tmp_path / "out", plots=False)
    rx = simulate(scenario).sim.log.receptions()
    got = read_table(tmp_path / "out" / "frames.parquet", RECEPTION_FILE_COLUMNS)
    for name, values in rx.items():
        np.testing.assert_array_equal(got[name], values)
        assert got[name].dtype == values.dtype


def test_exact_aggregates_equal_those_of_the_whole_log(tmp_path: Path) -> None:
    scenario = line(tmp_path)
    run_scenario(scenario, tmp_path / "out", plots=False)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    sim = simulate(scenario).sim
    expected = link_summary(sim.log.receptions(), sim.names)
    assert len(expected) == 30  # every directed link of 6 vehicles
    assert summary["links"] == json.loads(json.dumps(expected))  # counters and percentiles exact
    assert "delay_percentiles" not in summary


@pytest.mark.parametrize("why", ["large run", "long small run"])
def test_histogram_delays_are_within_one_bin_and_counters_exact(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, why: str
) -> None:
    bin_s = 2e-5
    settings = [f"outputs.delay_bin_s={bin_s}", "outputs.frames=parquet"]
    if why == "large run":
        settings.append("outputs.large_run_vehicles=3")
    else:  # exact delays until there are too many, histograms after
        monkeypatch.setattr(aggregates, "EXACT_DELAYS_MAX", 300)
    run_scenario(line(tmp_path, *settings), tmp_path / "out", plots=False)
    out = tmp_path / "out"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["delay_percentiles"] == {"method": "histogram", "bin_s": bin_s}
    rx = read_table(out / "frames.parquet", RECEPTION_FILE_COLUMNS)
    exact = link_summary(rx, summary["vehicles"])
    errors = []
    for got, want in zip(summary["links"], exact, strict=True):
        for key in ("sender", "receiver", "frames_sent", "frames_received", "lost_by_cause"):
            assert got[key] == want[key]
        assert got["packet_loss_ratio"] == want["packet_loss_ratio"]
        if want["delay_s"] is None:
            assert got["delay_s"] is None
            continue
        assert got["delay_s"]["max"] == want["delay_s"]["max"]
        assert got["delay_s"]["mean"] == pytest.approx(want["delay_s"]["mean"], rel=1e-12)
        for q in ("p50", "p99"):
            errors.append(abs(got["delay_s"][q] - want["delay_s"][q]))
    assert max(errors) <= bin_s / 2 * (1 + 1e-9)  # the stated resolution: half a bin
    assert max(errors) > 0  # the histogram path was taken


def test_distance_bins_equal_a_count_over_the_whole_log(tmp_path: Path) -> None:
    width = 40.0
    scenario = line(tmp_path, f"outputs.distance_bin_m={width}")
    run_scenario(scenario, tmp_path / "out", plots=False)
    table = read_table(tmp_path / "out" / "distance_bins.csv")
    rx = simulate(scenario).sim.log.receptions()
    expected: dict[int, dict[str, int]] = {}
    columns = (rx["distance_m"].tolist(), rx["cause"].tolist(), rx["rx_time_s"].tolist())
    for d, cause, t in zip(*columns, strict=True):
        row = expected.setdefault(int(d // width), {"rows": 0, "received": 0, "sum_m": 0})
        row["rows"] += 1
        row["sum_m"] += d
        row["received"] += t == t  # not NaN
        name = f"lost_{LossCause(cause).name.lower()}"
        if cause != LossCause.NONE:
            row[name] = row.get(name, 0) + 1
    bins = sorted(expected)
    assert table["distance_lo_m"].tolist() == [b * width for b in bins]
    assert table["rows"].tolist() == [expected[b]["rows"] for b in bins]
    assert table["received"].tolist() == [expected[b]["received"] for b in bins]
    mean_m = [expected[b]["sum_m"] / expected[b]["rows"] for b in bins]
    np.testing.assert_allclose(table["distance_mean_m"], mean_m, rtol=1e-9)
    for c in LossCause:
        if c is LossCause.NONE:
            continue
        name = f"lost_{c.name.lower()}"
        assert table[name].tolist() == [expected[b].get(name, 0) for b in bins]
    pdr = table["received"] / table["rows"]
    np.testing.assert_allclose(table["pdr"], pdr, rtol=1e-9)
    assert np.all((table["pdr_lo"] <= pdr) & (pdr <= table["pdr_hi"]))
    assert 0.0 < pdr.min() < 0.5 < pdr.max()  # the line spans close and far links


def test_aggregates_of_a_table_in_one_piece_or_many_blocks_agree(tmp_path: Path) -> None:
    sim = simulate(line(tmp_path)).sim
    rx = sim.log.receptions()
    whole = RunAggregates.of_table(rx, 25.0)
    streamed = RunAggregates(25.0)
    for start in range(0, rx["frame_id"].size, 50):
        streamed.add_block({k: v[start : start + 50] for k, v in rx.items()})
    assert whole.links(sim.names) == streamed.links(sim.names)
    for key, values in whole.distance_table().items():
        if key == "distance_mean_m":  # a float sum, in another order
            np.testing.assert_allclose(values, streamed.distance_table()[key], rtol=1e-12)
        else:
            assert values.tolist() == streamed.distance_table()[key].tolist()


def test_parquet_logs_are_byte_identical_for_one_seed(tmp_path: Path) -> None:
    scenario = line(tmp_path, "outputs.frames=parquet", "outputs.samples=parquet")
    for name in ("a", "b"):
        run_scenario(scenario, tmp_path / name, plots=False)
    for stem in ("frames", "transmissions", "samples"):
        a = (tmp_path / "a" / f"{stem}.parquet").read_bytes()
        assert a == (tmp_path / "b" / f"{stem}.parquet").read_bytes()


def test_logs_set_to_none_are_not_written_and_the_aggregates_stay(tmp_path: Path) -> None:
    run_scenario(line(tmp_path), tmp_path / "csv", plots=False)
    quiet = line(tmp_path, "outputs.frames=none", "outputs.samples=none")
    run_scenario(quiet, tmp_path / "none", plots=True)
    names = {p.name for p in (tmp_path / "none").iterdir()}
    assert not names & {"frames.csv", "transmissions.csv", "samples.csv", "delay.png"}
    assert {"summary.json", "distance_bins.csv", "pdr_distance.png"} <= names
    for name in ("summary.json", "distance_bins.csv"):
        assert (tmp_path / "none" / name).read_bytes() == (tmp_path / "csv" / name).read_bytes()
