"""Scenario validation: every problem at once, dotted keys, did-you-mean, resolved defaults."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from cosim.config.scenario import load_scenario
from cosim.errors import ScenarioError

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = sorted(
    p for p in (ROOT / "scenarios").glob("*.toml") if "sweep" not in tomllib.loads(p.read_text())
)
"""Every scenario file (sweep files, with a [sweep] table, have their own tests)."""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(text, encoding="utf-8")
    return path


def problems(path: Path, overrides: tuple[str, ...] = ()) -> dict[str, str]:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, overrides)
    assert info.value.source == str(path)
    return {p.key: p.message for p in info.value.problems}


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_every_shipped_scenario_validates(path: Path) -> None:
    scenario = load_scenario(path)
    assert scenario.name == path.stem
    assert scenario.scenario.duration_s > 0


def test_defaults_reproduce_the_paper(tmp_path: Path) -> None:
    scenario = load_scenario(write(tmp_path, "[scenario]\n"))  # an empty file is refused
    assert scenario.radio.frequency_hz == 5.9e9
    assert scenario.radio.tx_power_dbm == 20.0
    assert scenario.traffic.frame_bytes == 74
    assert scenario.traffic.sample_rate_hz == 10.0
    assert (scenario.channel.path_loss, scenario.channel.fading) == ("friis", "rician")
    table = scenario.to_table()
    assert table["channel"]["path_loss_exponent"] == 2.0
    assert table["mobility"]["track"]["length_m"] == 38.0
    assert table["mobility"]["track"]["width_m"] == 33.0


def test_all_problems_are_collected_with_dotted_keys(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        """
[scenario]
sed = 3
duration_s = -1
[radio]
data_rate_mbps = 19
tx_power_dbm = "high"
[mobility]
kind = "trak"
[mobility.track]
widht_m = 30
[channel]
k_factor = -1
""",
    )
    found = problems(path)
    assert "did you mean 'seed'" in found["scenario.sed"]
    assert "expected > 0" in found["scenario.duration_s"]
    assert "is not one of" in found["radio.data_rate_mbps"]
    assert "expected a number" in found["radio.tx_power_dbm"]
    assert "did you mean 'track'" in found["mobility.kind"]
    assert "did you mean 'width_m'" in found["mobility.track.widht_m"]
    assert "≥ 0" in found["channel.k_factor"]


def test_unknown_table_and_unknown_channel_model(tmp_path: Path) -> None:
    found = problems(write(tmp_path, '[radoi]\n[channel]\nfading = "ricean"\n'))
    assert "did you mean 'radio'" in found["radoi"]
    assert "did you mean 'rician'" in found["channel.fading"]
    assert "rayleigh" in found["channel.fading"]  # lists the registered ones


def test_parameter_of_a_model_not_chosen(tmp_path: Path) -> None:
    found = problems(write(tmp_path, '[channel]\nfading = "rayleigh"\nk_factor = 2\n'))
    assert "rician" in found["channel.k_factor"]


def test_overrides_are_validated_like_file_keys(tmp_path: Path) -> None:
    path = write(tmp_path, "[radio]\n")
    scenario = load_scenario(path, ["channel.k_factor=0", "radio.data_rate_mbps=27"])
    assert scenario.channel.params["fading"]["k_factor"] == 0
    assert scenario.radio.data_rate_mbps == 27.0
    found = problems(path, ("radio.data_rate=27",))
    assert "did you mean 'data_rate_mbps'" in found["radio.data_rate"]
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, ["radio.tx_power_dbm=99", "radio.tx_power_dbm=98"], seed=-1)
    origins = {p.key: p.origin for p in info.value.problems}
    assert origins == {"radio.tx_power_dbm": "--set", "scenario.seed": "--seed"}


def test_malformed_and_missing_files(tmp_path: Path) -> None:
    assert "not valid TOML" in problems(write(tmp_path, "[radio\n"))[""]
    assert "file not found" in problems(tmp_path / "missing.toml")[""]


def test_cross_checks(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        "[mobility.follower]\nspeed_profile = [[0, 1], [0, 2]]\n"
        "[mobility.track]\ncorner_radius_m = 20\n",
    )
    found = problems(path)
    assert "increase" in found["mobility.follower.speed_profile"]
    assert "too large" in found["mobility.track.corner_radius_m"]
