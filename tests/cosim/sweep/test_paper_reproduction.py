"""scenarios/paper_reproduction.toml: what it expands to, and a shortened run through the report."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from scipy import stats

from cosim.api import load_scenario
from cosim.sweep import run_sweep
from cosim.sweep.expand import expand
from cosim.sweep.loss_ratio import loss_interval, ratio_interval
from cosim.sweep.paper_values import deep_fade_ratio_bound, effective_k
from cosim.sweep.reproduction import main
from cosim.sweep.spec import load_sweep

SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"
SWEEP = SCENARIOS / "paper_reproduction.toml"
AXES = ("channel.k_factor", "channel.k_convention", "radio.data_rate_mbps", "scenario.seed")


def without(table: dict[str, Any], dotted: tuple[str, ...]) -> dict[str, Any]:
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in table.items()}
    for key in dotted:
        section, name = key.split(".", 1)
        out[section].pop(name, None)
    return out


def test_the_sweep_runs_the_shipped_scenarios_over_the_papers_axes() -> None:
    plan = expand(load_sweep(SWEEP))
    assert len(plan.runs) == 5 * 42
    by_ref: dict[str, list[Any]] = {}
    for run in plan.runs:
        by_ref.setdefault(run.config.reference, []).append(run)
    assert {k: len(v) for k, v in by_ref.items()} == {
        "": 24 * 5,  # 3 conventions x 4 K x 2 rates: the distance study
        "stop": 8 * 5,
        "zero_observation": 8 * 5,
        "no_loss": 2 * 5,
    }
    # the stop references are the shipped emergency stop at 4 dBm, but for the swept keys
    stop = load_scenario(SCENARIOS / "emergency_stop.toml", ["radio.tx_power_dbm=4"])
    for ref, policy in (("stop", "hold"), ("zero_observation", "zero_observation")):
        want = without(stop.to_table(), (*AXES, "awareness.lost_samples"))
        for run in by_ref[ref]:
            assert run.scenario.awareness.lost_samples == policy
            table = run.scenario.to_table()
            assert without(table, (*AXES, "awareness.lost_samples")) == want
    # the distance study is scenarios/varying_distance.toml at 20 dBm on the same radio
    distance = load_scenario(SCENARIOS / "varying_distance.toml").to_table()
    assert not distance["mobility"].pop("pedestrian")["enabled"]
    for run in by_ref[""]:
        table = run.scenario.to_table()
        assert not table["mobility"].pop("pedestrian")["enabled"]  # its time does not matter
        assert table["mobility"] == distance["mobility"]
        assert table["radio"]["tx_power_dbm"] == 20.0
        assert table["scenario"]["duration_s"] == distance["scenario"]["duration_s"]
        assert not table["awareness"]["enabled"]


def test_loss_interval_and_the_deep_fade_bound_against_closed_forms() -> None:
    # exact binomial limits against scipy's own Clopper–Pearson implementation
    for lost, sent in ((10, 1000), (0, 300), (1636, 6000), (300, 300)):
        want = stats.binomtest(lost, sent).proportion_ci(0.95, method="exact")
        assert loss_interval(lost, sent) == pytest.approx((want.low, want.high), abs=1e-9)
    # Katz: log ratio ± z·sqrt(1/a − 1/n + 1/b − 1/m); equal samples give ratio 1 inside
    ratio, low, high = ratio_interval(100, 1000, 10, 1000)
    se = math.sqrt(1 / 100 - 1 / 1000 + 1 / 10 - 1 / 1000)
    assert (ratio, low, high) == pytest.approx(
        (10.0, 10 * math.exp(-1.96 * se), 10 * math.exp(1.96 * se)), rel=1e-3
    )
    assert math.isnan(ratio_interval(0, 10, 3, 10)[0])
    # the bound is the ratio of Rician outage CDFs (scipy's non-central χ²) as the margin grows
    for convention, bound in (("linear", math.exp(3) / 4), ("db", None), ("amplitude", None)):
        k0, k3 = effective_k(0.0, convention), effective_k(3.0, convention)
        g = 1e-7
        ratio = stats.ncx2.cdf(2 * (k0 + 1) * g, 2, 2 * k0 + 1e-12) / stats.ncx2.cdf(
            2 * (k3 + 1) * g, 2, 2 * k3
        )
        assert deep_fade_ratio_bound(convention) == pytest.approx(ratio, rel=1e-4)
        if bound is not None:
            assert deep_fade_ratio_bound(convention) == pytest.approx(bound, rel=1e-12)
    assert effective_k(3.0, "db") == pytest.approx(10**0.3)
    assert effective_k(3.0, "amplitude") == 9.0


SHORTENED = [
    "sweep.seeds=1",
    "fixed.scenario.duration_s=30",
    "fixed.awareness.n_particles=50",
    'grid.channel.k_convention=["linear", "amplitude"]',
    "grid.channel.k_factor=[0, 3]",
    "grid.radio.data_rate_mbps=[27]",
    *(
        f"references.{ref}.{key}"
        for ref in ("stop", "zero_observation", "no_loss")
        for key in ("scenario.duration_s=60", "mobility.pedestrian.time_s=30")
    ),
]


def test_shortened_sweep_and_its_reproduction_report(tmp_path: Path, model_cache: str) -> None:
    out = tmp_path / "repro"
    cache = model_cache.split("=", 1)[1]
    result = run_sweep(
        SWEEP, out, workers=1, overrides=[*SHORTENED, f"fixed.awareness.cache_dir={cache}"]
    )
    assert len(result.plan.runs) == 4 + 2 + 2 + 1
    assert main([str(out)]) == 0
    data = json.loads((out / "reproduction.json").read_text())
    losses = {(r["convention"], r["k_factor"]): r for r in data["packet_loss"]}
    assert set(losses) == {("linear", 0.0), ("linear", 3.0), ("amplitude", 0.0), ("amplitude", 3.0)}
    for row in losses.values():
        assert row["low"] <= row["packet_loss_ratio"] <= row["high"]
        assert row["sent"] == 300  # 30 s at 10 Hz, one seed
    # K = 0 reads the same in both conventions: same streams, same losses
    assert losses[("linear", 0.0)]["lost"] == losses[("amplitude", 0.0)]["lost"]
    roc = {(r["mechanism"], r["window"], r["k_factor"]): r for r in data["roc"]}
    for mechanism in ("hold", "drop", "zero", "zero_observation"):
        for window in (0, 806, 1611):
            assert roc[(mechanism, window, "0")]["auc"]["n"] == 1
    assert roc[("no loss", 0, "no loss")]["auc_drop"]["mean"] == 0.0
    assert roc[("no loss", 0, "no loss")]["loss_ratio"]["mean"] == 0.0
    assert roc[("hold", 0, "0")]["loss_ratio"]["mean"] > 0.05  # 4 dBm, K = 0, 27 Mbps
    text = (out / "reproduction.md").read_text()
    assert "K = 0 / K = 3" in text and "zero-observation feed" in text
    assert main([str(tmp_path / "nothing")]) == 2
