"""Grid expansion: Cartesian product, references on the axes they do not set, keys and labels."""

from __future__ import annotations

from pathlib import Path

from sweep_files import EMERGENCY, write_sweep

from cosim.api import load_scenario
from cosim.sweep import expand, load_sweep
from cosim.sweep.expand import run_key

TEXT = f"""
[sweep]
base = "{EMERGENCY}"
seeds = [3, 7]
[fixed]
radio.tx_power_dbm = 4.0
[grid]
channel.k_factor = [0, 1.8, 3]
radio.data_rate_mbps = [18, 27]
[references.no_loss]
radio.ideal = true
channel.k_factor = 3
[references.quiet]
radio.tx_power_dbm = 20.0
"""


def test_product_references_and_order(tmp_path: Path) -> None:
    plan = expand(load_sweep(write_sweep(tmp_path, TEXT)))
    labels = [c.label for c in plan.configurations]
    # grid: 3 x 2, first axis slowest; no_loss pins K -> one per rate; quiet spans both axes
    assert labels[:6] == [
        f"k_factor-{k}__data_rate_mbps-{r}" for k in ("0", "1.8", "3") for r in ("18", "27")
    ]
    assert labels[6:8] == ["no_loss__data_rate_mbps-18", "no_loss__data_rate_mbps-27"]
    assert len(labels[8:]) == 6 and all(
        label.startswith("quiet__k_factor-") for label in labels[8:]
    )
    assert len(plan.runs) == len(labels) * 2
    assert [r.seed for r in plan.runs[:2]] == [3, 7]
    no_loss = plan.configurations[7]
    assert no_loss.axis_values == (("channel.k_factor", 3), ("radio.data_rate_mbps", 27))
    assert no_loss.overrides == (
        "radio.tx_power_dbm=4.0",
        "radio.data_rate_mbps=27",
        "radio.ideal=true",
        "channel.k_factor=3",
    )


def test_scenarios_equal_the_cli_overrides_and_keys_identify_them(tmp_path: Path) -> None:
    plan = expand(load_sweep(write_sweep(tmp_path, TEXT)))
    for run in plan.runs[::5]:
        direct = load_scenario(EMERGENCY, list(run.overrides))
        assert direct.to_table() == run.scenario.to_table()
        assert run_key(direct) == run.key
    quiet = next(r for r in plan.runs if r.config.reference == "quiet")
    assert quiet.scenario.radio.tx_power_dbm == 20.0  # the reference overrides [fixed]
    assert len({r.key for r in plan.runs}) == len(plan.runs)
    assert len({r.dir_name for r in plan.runs}) == len(plan.runs)
    again = expand(load_sweep(write_sweep(tmp_path, TEXT, "copy.toml")))
    assert [r.key for r in again.runs] == [r.key for r in plan.runs]
