"""``[outputs]``: validation with dotted keys, the large-run rule, and the CBR table."""

from __future__ import annotations

from pathlib import Path

import pytest

from cosim.config.outputs_section import OutputsSection
from cosim.config.scenario import load_scenario
from cosim.errors import ScenarioError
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


def test_cbr_figure_follows_the_medium_s_tracker(tmp_path: Path) -> None:
    """An EDCA run draws the CBR distribution of ``sim.channel_busy()``; the ideal link, which
    measures no CBR, draws none."""
    from cosim.run import run_scenario

    scenario = load_scenario(PAIR, ["scenario.duration_s=3"])
    busy = simulate(scenario).sim.channel_busy()
    assert busy is not None and busy[0].shape == (2, 30)
    run_scenario(scenario, tmp_path / "edca", plots=True)
    assert (tmp_path / "edca" / "cbr.png").is_file()
    ideal = load_scenario(PAIR, ["scenario.duration_s=3", "radio.ideal=true"])
    assert simulate(ideal).sim.channel_busy() is None
    run_scenario(ideal, tmp_path / "ideal", plots=True)
    assert not (tmp_path / "ideal" / "cbr.png").exists()
