"""Same seed ⇒ the same episode; different seeds differ; reset() draws seeds from np_random."""

from __future__ import annotations

from typing import Any

import numpy as np

from cosim.awareness.models import ModelSet
from cosim.gym.env import AwarenessBudgetEnv
from cosim.gym.policies import RandomPolicy
from cosim.gym.spaces import RATE_SET_MBPS


def episode(
    env: AwarenessBudgetEnv, seed: int | None
) -> tuple[list[Any], list[float], list[dict[str, Any]]]:
    policy = RandomPolicy(env.action_space, seed=11)
    obs, info = env.reset(seed=seed)
    observations, rewards, infos = [obs], [], [info]
    while True:
        obs, reward, _, truncated, info = env.step(policy(obs))
        observations.append(obs)
        rewards.append(float(reward))
        infos.append(info)
        if truncated:
            return observations, rewards, infos


def test_same_seed_same_episode(short: list[str], models: ModelSet) -> None:
    kwargs: dict[str, Any] = {"overrides": short, "models": models, "rates_mbps": RATE_SET_MBPS}
    a = episode(AwarenessBudgetEnv("emergency_stop", **kwargs), 5)
    b = episode(AwarenessBudgetEnv("emergency_stop", **kwargs), 5)
    assert len(a[0]) == len(b[0]) > 50
    for x, y in zip(a[0], b[0], strict=True):
        np.testing.assert_array_equal(x, y)
    assert a[1] == b[1]
    assert a[2] == b[2]
    c = episode(AwarenessBudgetEnv("emergency_stop", **kwargs), 6)
    assert c[1] != a[1]
    assert any(not np.array_equal(x, y) for x, y in zip(a[0], c[0], strict=False))


def test_reset_without_seed_takes_the_next_seed_from_np_random(
    short: list[str], models: ModelSet
) -> None:
    seeds = []
    for _ in range(2):
        env = AwarenessBudgetEnv("emergency_stop", overrides=short, models=models)
        env.reset(seed=21)
        expected = np.random.Generator(np.random.PCG64(np.random.SeedSequence(21))).integers(
            0, 2**31 - 1, size=2
        )
        drawn = [env.reset()[1]["seed"], env.reset()[1]["seed"]]
        assert drawn == expected.tolist()  # Gymnasium's np_random is PCG64(SeedSequence(seed))
        seeds.append(drawn)
    assert seeds[0] == seeds[1]
    env = AwarenessBudgetEnv("emergency_stop", overrides=short, models=models)
    env.reset(seed=seeds[0][0])
    obs_a = env.step(2)[0]
    env.reset(seed=21)
    env.reset()  # the same run as reset(seed=seeds[0][0])
    np.testing.assert_array_equal(env.step(2)[0], obs_a)
