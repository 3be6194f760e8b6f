"""Bad constructor arguments and actions give one clear error naming what is wrong."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from cosim.awareness.models import ModelSet
from cosim.errors import ScenarioError
from cosim.gym.env import AwarenessBudgetEnv
from cosim.gym.multi import AwarenessBudgetParallelEnv
from cosim.gym.spaces import GymConfigError, RewardWeights


def test_unknown_scenario_key_names_the_dotted_key(short: list[str], models: ModelSet) -> None:
    with pytest.raises(ScenarioError) as err:
        AwarenessBudgetEnv(
            "emergency_stop", overrides=[*short, "radio.data_rate=18"], models=models
        )
    assert "radio.data_rate: unknown key (did you mean 'data_rate_mbps'?)" in str(err.value)
    assert "emergency_stop.toml" in str(err.value)


def test_unknown_gym_key_and_scenario_problem_reported_together(models: ModelSet) -> None:
    with pytest.raises(ScenarioError) as err:
        AwarenessBudgetEnv(
            "loaded",
            overrides=["gym.background.cont=3", "channel.k_factor=-1"],
            models=models,
        )
    text = str(err.value)
    assert "gym.background.cont: unknown key (did you mean 'count'?)" in text
    assert "channel.k_factor" in text


def test_missing_scenario_lists_the_shipped_ones() -> None:
    with pytest.raises(ScenarioError, match=r"file not found \(shipped: .*loaded"):
        AwarenessBudgetEnv("no_such_scenario")


def test_awareness_must_be_on(tmp_path: Path, short: list[str]) -> None:
    path = tmp_path / "plain.toml"
    path.write_text("[scenario]\nduration_s = 2.0\n")
    with pytest.raises(GymConfigError, match=r"awareness\.enabled must be true"):
        AwarenessBudgetEnv(path)


@pytest.mark.parametrize(
    ("weights", "message"),
    [
        ({"theta": -1.0}, "reward_weights.theta: expected a finite number ≥ 0, got -1.0"),
        ({"cbr": float("nan")}, "reward_weights.cbr: expected a finite number ≥ 0"),
        ({"cbr_target": 1.5}, "reward_weights.cbr_target: expected ≤ 1"),
        ({"airtime": 1.0}, "reward_weights: unknown ['airtime']"),
    ],
)
def test_bad_reward_weights(
    weights: dict[str, float], message: str, short: list[str], models: ModelSet
) -> None:
    with pytest.raises(GymConfigError, match=re.escape(message)):
        AwarenessBudgetEnv("emergency_stop", overrides=short, models=models, reward_weights=weights)


def test_negative_weight_object_is_refused_at_construction() -> None:
    with pytest.raises(GymConfigError, match=r"reward_weights\.position_m"):
        RewardWeights(position_m=-0.1)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"ego": "pedestrian"}, "ego: 'pedestrian' is not an awareness member"),
        ({"ego": 5}, "ego: expected a name from"),
        ({"rates_mbps": (18.0, 20.0)}, "rates_mbps: expected a non-empty subset"),
        ({"tx_powers_dbm": (50.0,)}, "tx_powers_dbm: expected non-empty dBm values in [-30, 44.8]"),
        ({"max_neighbours": 0}, "max_neighbours: expected an integer ≥ 1"),
        ({"age_cap_s": -1.0}, "age_cap_s: expected a finite number > 0"),
        ({"decision_samples": 0}, "decision_samples: expected an integer ≥ 1"),
        ({"render_mode": "human"}, "render_mode: expected None or 'rgb_array'"),
    ],
)
def test_bad_constructor_arguments(
    kwargs: dict[str, object], message: str, short: list[str], models: ModelSet
) -> None:
    with pytest.raises(GymConfigError, match=re.escape(message)):
        AwarenessBudgetEnv("emergency_stop", overrides=short, models=models, **kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize("action", [3, -1, 1.5, "observations", [2, 0, 0]])
def test_action_outside_the_space(action: object, short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetEnv("emergency_stop", overrides=short, models=models)
    env.reset(seed=1)
    with pytest.raises(GymConfigError, match="outside the action space Discrete"):
        env.step(action)


def test_multidiscrete_action_outside_the_space(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetEnv(
        "emergency_stop", overrides=short, models=models, rates_mbps=(6.0, 27.0)
    )
    env.reset(seed=1)
    with pytest.raises(GymConfigError, match="outside the action space MultiDiscrete"):
        env.step([2, 0, 2])


def test_multi_agent_missing_action(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetParallelEnv("emergency_stop", overrides=short, models=models)
    env.reset(seed=1)
    with pytest.raises(GymConfigError, match=r"actions: missing for \['follower'\]"):
        env.step({"leader": 2})
