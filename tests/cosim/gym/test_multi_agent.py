"""The PettingZoo version: API test, every member decides, determinism."""

from __future__ import annotations

import numpy as np
from pettingzoo.test import parallel_api_test

from cosim.awareness.models import ModelSet
from cosim.gym.multi import AwarenessBudgetParallelEnv
from cosim.gym.spaces import ABNORMALITY, OBSERVATIONS, SKIP


def test_parallel_api_test_passes(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetParallelEnv("emergency_stop", overrides=short, models=models)
    parallel_api_test(env, num_cycles=1000)  # runs the 60 steps to truncation


def test_parallel_api_test_on_the_loaded_scenario(model_cache: str, models: ModelSet) -> None:
    env = AwarenessBudgetParallelEnv(
        "loaded",
        overrides=[model_cache, "scenario.duration_s=1"],
        models=models,
        rates_mbps=(6.0, 18.0),
    )
    parallel_api_test(env, num_cycles=20)
    assert env.possible_agents == ["leader", "follower"]


def test_every_member_decides_its_own_frames(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetParallelEnv("emergency_stop", overrides=short, models=models)
    env.reset(seed=3)
    sizes: dict[int, list[int]] = {0: [], 1: []}
    for _ in range(10):
        before = len(env.episode.sim.log.frames()["frame_id"])  # type: ignore[union-attr]
        env.step({"leader": SKIP, "follower": ABNORMALITY})
        log = env.episode.sim.log.frames()  # type: ignore[union-attr]
        for sender, size in zip(log["sender"][before:], log["size_bytes"][before:], strict=True):
            sizes[int(sender)].append(int(size))
    assert sizes[0] == []
    assert sizes[1] == [70] * 10  # one frame per member per beacon interval


def test_same_seed_same_multi_agent_episode(short: list[str], models: ModelSet) -> None:
    def run(seed: int) -> list[tuple[object, ...]]:
        env = AwarenessBudgetParallelEnv("emergency_stop", overrides=short, models=models)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(0)
        out = []
        while env.agents:
            actions = {a: int(rng.integers(3)) for a in env.agents}
            obs, rewards, _, _truncations, infos = env.step(actions)
            out.append(
                (tuple(o.tobytes() for o in obs.values()), tuple(rewards.values()), str(infos))
            )
        return out

    a, b, c = run(4), run(4), run(5)
    assert a == b
    assert a != c
    assert len(a) == 60


def test_state_concatenates_the_agents_observations(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetParallelEnv("emergency_stop", overrides=short, models=models)
    obs, _ = env.reset(seed=1)
    obs, *_ = env.step({"leader": OBSERVATIONS, "follower": OBSERVATIONS})
    np.testing.assert_array_equal(env.state(), np.concatenate([obs["leader"], obs["follower"]]))
