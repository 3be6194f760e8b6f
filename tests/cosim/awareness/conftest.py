"""Models learned once per test session from the shipped perimeter-monitoring scenario."""

from __future__ import annotations

from pathlib import Path

import pytest
from awareness_paths import SCENARIOS

from cosim.api import load_scenario, train


@pytest.fixture(scope="session")
def model_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("models") / "perimeter"
    train(load_scenario(SCENARIOS / "perimeter_monitoring.toml"), out)
    return out
