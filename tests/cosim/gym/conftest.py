"""Fixtures of the gym tests: shortened scenarios and models learned once per session."""

from __future__ import annotations

import pytest

from cosim.awareness.models import ModelSet, obtain_models
from cosim.gym.scenario import load_gym_scenario

SHORT_S = 6.0
"""Simulated seconds of the shortened test episodes (60 decisions)."""


@pytest.fixture(scope="session")
def short(model_cache: str) -> list[str]:
    """Overrides: the session's model cache and a 6 s run."""
    return [model_cache, f"scenario.duration_s={SHORT_S}"]


@pytest.fixture(scope="session")
def models(short: list[str]) -> ModelSet:
    """The carts' models (learned once into the session's cache)."""
    return obtain_models(load_gym_scenario("emergency_stop", short).scenario)
