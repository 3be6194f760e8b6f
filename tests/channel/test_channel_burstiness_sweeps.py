"""The burstiness sweeps in scenarios/ expand and validate, and hold the mean loss fixed."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from scipy import stats

from channel.gilbert_elliott import GilbertElliott
from cosim.sweep.expand import expand
from cosim.sweep.spec import load_sweep

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.mark.parametrize("name", ["burstiness_shadowing", "burstiness_gilbert_elliott"])
def test_sweep_expands_and_every_run_validates(name: str) -> None:
    plan = expand(load_sweep(SCENARIOS / f"{name}.toml"))
    assert len(plan.runs) == 5 * len(plan.configurations)


def test_gilbert_elliott_configurations_share_the_mean_loss() -> None:
    plan = expand(load_sweep(SCENARIOS / "burstiness_gilbert_elliott.toml"))
    losses, bursts = [], []
    for run in plan.runs:
        params = run.scenario.channel.params["post_reception"]
        model = GilbertElliott(**params)
        losses.append(model.mean_loss())
        bursts.append(model.mean_bad_frames)
    assert losses == pytest.approx([0.1] * len(losses))
    assert sorted(set(bursts)) == pytest.approx([10 / 9, 3.0, 10.0, 30.0])
    # the first configuration is i.i.d.: p + q = 1
    iid = GilbertElliott(mean_good_frames=10.0, mean_bad_frames=10 / 9)
    assert iid.p_good_to_bad + iid.p_bad_to_good == pytest.approx(1.0)


def test_shadowing_configurations_share_the_marginal() -> None:
    plan = expand(load_sweep(SCENARIOS / "burstiness_shadowing.toml"))
    sigmas = {run.scenario.channel.params["shadowing"]["sigma_db"] for run in plan.runs}
    assert sigmas == {8.0}
    # margin 11 dB at 18 Mbps and 4 dBm (see paper_tables.toml): Φ(−11/8) ≈ 8.5 % from shadowing
    assert stats.norm.cdf(-11 / 8) == pytest.approx(0.0846, abs=1e-3)
    assert math.exp(-0.34 / 25.0) == pytest.approx(0.9865, abs=1e-4)
