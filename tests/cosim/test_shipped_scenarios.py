"""Every scenario in scenarios/ runs (shortened) and writes complete, consistent results."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from cosim.api import run
from cosim.config.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = sorted(
    p for p in (ROOT / "scenarios").glob("*.toml") if "sweep" not in tomllib.loads(p.read_text())
)
"""Every scenario file (sweep files, with a [sweep] table, have their own tests)."""
SHORTER = {"highway": ["mobility.highway.length_m=300"]}
"""Extra overrides of scenarios too large for a test at full size (36 vehicles instead of 600)."""


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_scenario_runs_shortened(path: Path, tmp_path: Path, model_cache: str) -> None:
    scenario = load_scenario(
        path, ["scenario.duration_s=15", model_cache, *SHORTER.get(path.stem, [])]
    )
    result = run(scenario, tmp_path / "out")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary == result.summary
    n = len(summary["vehicles"])
    expected = 15 * scenario.traffic.sample_rate_hz
    if scenario.mobility.kind == "sumo":  # slots: vehicles come and go
        assert 0 < len(summary["links"]) <= n * (n - 1)
        assert 0 < max(summary["samples_per_vehicle"].values()) <= expected + 1
    else:
        assert len(summary["links"]) == n * (n - 1)
        for count in summary["samples_per_vehicle"].values():
            assert count == pytest.approx(expected, abs=1)
    for link in summary["links"]:
        assert 0 <= link["packet_loss_ratio"] <= 1
        assert link["frames_received"] <= link["frames_sent"]
    resolved = load_scenario(tmp_path / "out" / "scenario.toml")
    assert resolved.to_table() == scenario.to_table()
