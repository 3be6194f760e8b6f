"""A bad sweep file is rejected with every problem at its dotted key, before any run starts."""

from __future__ import annotations

from pathlib import Path

import pytest
from sweep_files import EMERGENCY, write_sweep

from cosim.errors import ScenarioError
from cosim.sweep import load_sweep, run_sweep

HEAD = f'[sweep]\nbase = "{EMERGENCY}"\nseeds = 2\n'
GRID = "[grid]\nchannel.k_factor = [0, 3]\n"


def problems_of(tmp_path: Path, text: str) -> list[str]:
    """Run the sweep; return the problems it was rejected with (and check nothing was made)."""
    path = write_sweep(tmp_path, text)
    out = tmp_path / "out"
    with pytest.raises(ScenarioError) as info:
        run_sweep(path, out, workers=1)
    assert not out.exists(), "a rejected sweep must not create its output directory"
    assert info.value.source == str(path)
    return [str(p) for p in info.value.problems]


def test_unknown_top_level_and_sweep_keys_suggest_the_right_one(tmp_path: Path) -> None:
    text = f'[sweep]\nbase = "{EMERGENCY}"\nseed = 3\n{GRID}[grids]\nx = [1]\n'
    found = problems_of(tmp_path, text)
    assert any(f.startswith("sweep.seed: unknown key (did you mean 'seeds'?)") for f in found)
    assert any(f.startswith("grids: unknown key (did you mean 'grid'?)") for f in found)
    assert len(found) == 2


def test_empty_axis_and_empty_grid_are_rejected(tmp_path: Path) -> None:
    found = problems_of(
        tmp_path, HEAD + "[grid]\nchannel.k_factor = []\nradio.data_rate_mbps = 18\n"
    )
    assert found == [
        "grid.channel.k_factor: empty axis: expected at least one value",
        "grid.radio.data_rate_mbps: expected a list of values, got 18",
    ]
    (tmp_path / "again").mkdir()
    assert problems_of(tmp_path / "again", HEAD + "[grid]\n") == [
        "grid: empty grid: expected at least one axis of values"
    ]


@pytest.mark.parametrize(
    ("seeds", "message"),
    [
        ("0", "sweep.seeds: 0 is out of range: expected 1 ≤ seeds ≤ 10000"),
        ("[]", "sweep.seeds: empty list: expected at least one seed"),
        ("[1, 1]", "sweep.seeds: seeds repeat: [1, 1]"),
        ("[1, -2]", "sweep.seeds: expected integers ≥ 0, got [-2]"),
        ('"five"', "sweep.seeds: expected an integer ≥ 1 or a list of seeds, got 'five'"),
    ],
)
def test_bad_seeds(tmp_path: Path, seeds: str, message: str) -> None:
    text = f'[sweep]\nbase = "{EMERGENCY}"\nseeds = {seeds}\n{GRID}'
    assert problems_of(tmp_path, text) == [message]


def test_grid_keys_and_values_are_validated_against_the_scenario(tmp_path: Path) -> None:
    text = (
        HEAD
        + "[fixed]\nradio.tx_power_dbm = 99\n"
        + "[grid]\nchannel.k_factr = [0, 3]\nradio.data_rate_mbps = [18, 19]\n"
        + "[references.ideal]\nradio.idel = true\n"
    )
    found = problems_of(tmp_path, text)
    key = [f for f in found if f.startswith("grid.channel.k_factr: ")]
    assert len(key) == 1 and "(did you mean 'k_factor'?)" in key[0] and "(in " not in key[0]
    ideal = [f for f in found if f.startswith("references.ideal.radio.idel: unknown key")]
    assert len(ideal) == 1 and "(did you mean 'ideal'?)" in ideal[0] and "(in " not in ideal[0]
    assert any(
        f.startswith("fixed.radio.tx_power_dbm: 99.0 is out of range: expected ≤ 44.8")
        for f in found
    )
    rate = [f for f in found if f.startswith("grid.radio.data_rate_mbps: 19.0 is not one of")]
    # once, naming the configurations it is in, not once per configuration and seed
    assert len(rate) == 1, found
    assert "k_factr-0__data_rate_mbps-19, k_factr-3__data_rate_mbps-19" in rate[0]
    assert "mbps-18" not in rate[0]
    assert len(found) == 4


def test_seed_is_not_an_override_and_base_must_exist(tmp_path: Path) -> None:
    text = '[sweep]\nbase = "nowhere.toml"\n[grid]\nscenario.seed = [1, 2]\n'
    found = problems_of(tmp_path, text)
    assert found[0] == f"sweep.base: file not found: {(tmp_path / 'nowhere.toml').resolve()}"
    assert found[1] == "grid.scenario.seed: the seed is set by sweep.seeds, not as an override"
    assert len(found) == 2


def test_aggregated_pair_must_name_vehicles(tmp_path: Path) -> None:
    text = HEAD + GRID + '[aggregate]\nobserver = "folower"\n'
    assert problems_of(tmp_path, text) == [
        "aggregate.observer: no vehicle 'folower' in k_factor-0 (vehicles: leader, follower)"
    ]


def test_valid_file_with_quoted_and_nested_keys_is_the_same(tmp_path: Path) -> None:
    dotted = write_sweep(tmp_path, HEAD + GRID, "dotted.toml")
    quoted = write_sweep(tmp_path, HEAD + '[grid]\n"channel.k_factor" = [0, 3]\n', "quoted.toml")
    nested = write_sweep(tmp_path, HEAD + "[grid.channel]\nk_factor = [0, 3]\n", "nested.toml")
    grids = {load_sweep(p).grid for p in (dotted, quoted, nested)}
    assert grids == {(("channel.k_factor", (0, 3)),)}
    assert load_sweep(dotted).seeds == (1, 2)


def test_values_that_would_share_a_label_are_rejected(tmp_path: Path) -> None:
    found = problems_of(tmp_path, HEAD + "[grid]\nchannel.k_factor = [3, 3.0000001]\n")
    assert len(found) == 1 and "share a label" in found[0]


def test_non_finite_grid_values_are_validation_errors(tmp_path: Path) -> None:
    found = problems_of(tmp_path, HEAD + "[grid]\nchannel.k_factor = [0, inf]\n")
    assert any("grid.channel.k_factor" in f and "finite" in f for f in found), found
