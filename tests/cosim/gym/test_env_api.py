"""The single-agent environment follows the Gymnasium API: registration, spaces, checker."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import cosim.gym
from cosim.awareness.models import ModelSet
from cosim.gym.env import AwarenessBudgetEnv
from cosim.gym.spaces import NEIGHBOUR_FEATURES, OWN_FEATURES, POWER_SET_DBM, RATE_SET_MBPS

ROOT = Path(__file__).resolve().parents[3]


def test_import_registers_the_id(short: list[str], models: ModelSet) -> None:
    assert cosim.gym.ENV_ID in gymnasium.registry
    env = gymnasium.make(
        cosim.gym.ENV_ID, scenario="emergency_stop", overrides=short, models=models
    )
    assert isinstance(env.unwrapped, AwarenessBudgetEnv)
    env.close()


def test_make_with_module_prefix_needs_no_import(model_cache: str, tmp_path: Path) -> None:
    code = (
        "import sys, gymnasium\n"
        "assert 'cosim.gym' not in sys.modules\n"
        "env = gymnasium.make('cosim.gym:cosim/AwarenessBudget-v0', scenario='emergency_stop', "
        f"overrides=[{model_cache!r}, 'scenario.duration_s=1'])\n"
        "obs, info = env.reset(seed=2)\n"
        "print(type(env.unwrapped).__name__, obs.shape, info['seed'])\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == [
        "AwarenessBudgetEnv",
        f"({OWN_FEATURES + 4 * NEIGHBOUR_FEATURES},)",
        "2",
    ]


def test_check_env_passes(short: list[str], models: ModelSet) -> None:
    check_env(
        AwarenessBudgetEnv("emergency_stop", overrides=short, models=models), skip_render_check=True
    )


def test_check_env_with_power_and_rate(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetEnv(
        "emergency_stop",
        overrides=short,
        models=models,
        tx_powers_dbm=POWER_SET_DBM,
        rates_mbps=RATE_SET_MBPS,
        render_mode="rgb_array",
    )
    assert env.action_space == gymnasium.spaces.MultiDiscrete(
        [3, len(POWER_SET_DBM), len(RATE_SET_MBPS)]
    )
    check_env(env)


def test_observation_bounds_are_finite_float32(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetEnv("emergency_stop", overrides=short, models=models, max_neighbours=3)
    space = env.observation_space
    assert space.dtype == np.float32
    assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    assert space.shape == (OWN_FEATURES + 3 * NEIGHBOUR_FEATURES,)
    obs, _ = env.reset(seed=1)
    masks = obs[OWN_FEATURES::NEIGHBOUR_FEATURES]
    assert masks.tolist() == [1.0, 0.0, 0.0]  # one neighbour (the follower), two empty slots


def test_episode_is_truncated_at_the_duration(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetEnv("emergency_stop", overrides=short, models=models)
    _, info = env.reset(seed=4)
    phase = env.episode.sim.sampling_phase_s[env.ego]  # type: ignore[union-attr]
    steps = 0
    while True:
        _, _, terminated, truncated, info = env.step(2)
        steps += 1
        assert not terminated
        if truncated:
            break
    # one decision per ego sample in [0, duration): samples at phase + k·T
    assert steps == int(np.ceil((6.0 - phase) / 0.1))
    assert info["time_s"] == 6.0
    with pytest.raises(RuntimeError, match="over"):
        env.step(2)
