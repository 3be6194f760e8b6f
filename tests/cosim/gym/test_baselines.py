"""Baselines: the table is reproducible and shows the airtime-vs-awareness trade-off."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim.awareness.models import ModelSet
from cosim.gym.env import AwarenessBudgetEnv
from cosim.gym.evaluate import EpisodeResult, evaluate, format_table
from cosim.gym.policies import BASELINES, AdaptiveRule, AlwaysObservations, EveryNth, RandomPolicy

ROOT = Path(__file__).resolve().parents[3]


def by_policy(results: list[EpisodeResult]) -> dict[str, EpisodeResult]:
    return {r.policy: r for r in results}


@pytest.fixture(scope="module")
def loaded_results(model_cache: str, models: ModelSet) -> list[EpisodeResult]:
    env = AwarenessBudgetEnv(
        "loaded", overrides=[model_cache, "scenario.duration_s=3"], models=models
    )
    return evaluate(env, BASELINES, [1])


def test_table_is_reproducible(
    loaded_results: list[EpisodeResult], model_cache: str, models: ModelSet
) -> None:
    env = AwarenessBudgetEnv(
        "loaded", overrides=[model_cache, "scenario.duration_s=3"], models=models
    )
    again = evaluate(env, BASELINES, [1])
    assert again == loaded_results
    assert format_table(again) == format_table(loaded_results)
    assert format_table(again).count("\n") == 1 + len(BASELINES)


def test_airtime_versus_awareness_trade_off(loaded_results: list[EpisodeResult]) -> None:
    r = by_policy(loaded_results)
    obs, half, rnd = r["always_observations"], r["every_2nd"], r["random"]
    frame_ms = 0.08  # 74 B at 18 Mbps
    assert obs.airtime_ms_per_s == pytest.approx(10 * frame_ms, rel=0.05)
    assert half.airtime_ms_per_s == pytest.approx(5 * frame_ms, rel=0.1)
    assert obs.position_error_m < half.position_error_m < rnd.position_error_m + 1.0
    # every second beacon missing: on average 0.5 T more of travel at 1.7 m/s
    assert half.position_error_m - obs.position_error_m == pytest.approx(1.7 * 0.05, rel=0.35)
    # abnormality frames carry θ (adopted exactly) but no position
    ab = r["always_abnormality"]
    assert ab.theta_error <= obs.theta_error + 1e-12
    assert ab.position_error_m == pytest.approx(10.0)  # the reward's position cap
    # on the loaded channel airtime is surcharged: sending half as often pays
    assert all(x.cbr > 0.6 for x in loaded_results)
    assert half.mean_reward > obs.mean_reward


def test_on_a_free_channel_sending_every_beacon_pays(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetEnv("emergency_stop", overrides=short, models=models)
    r = by_policy(evaluate(env, {"obs": AlwaysObservations, "half": EveryNth}, [1, 2]))
    assert r["obs"].cbr < 0.01
    assert r["obs"].mean_reward > r["half"].mean_reward


def test_adaptive_rule_follows_the_link_features(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetEnv("emergency_stop", overrides=short, models=models)
    rule = AdaptiveRule(env.action_space, loss_ratio=0.1, distance_m=80.0, probe_every=10)
    obs = np.zeros(env.observation_space.shape, dtype=np.float32)
    obs[3:8] = [1, 0.2, 0.1, 0.0, 10.0]  # good link
    assert [rule(obs) for _ in range(3)] == [2, 2, 2]
    obs[6] = 0.5  # loss ratio above 0.1: abnormality except every 10th (probe)
    rule.reset()
    assert [rule(obs) for _ in range(11)] == [2] + [1] * 9 + [2]
    obs[6], obs[7] = 0.0, 120.0  # too far
    assert rule(obs) == 1


def test_random_policy_does_not_touch_the_env_space(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetEnv(
        "emergency_stop", overrides=short, models=models, rates_mbps=(3.0, 27.0)
    )
    a, b = RandomPolicy(env.action_space, seed=3), RandomPolicy(env.action_space, seed=3)
    obs = np.zeros(env.observation_space.shape, dtype=np.float32)
    draws = [a(obs) for _ in range(20)]
    assert all(env.action_space.contains(d) for d in draws)
    assert [d.tolist() for d in draws] == [b(obs).tolist() for _ in range(20)]


def test_example_script_prints_the_table(model_cache: str) -> None:
    out = subprocess.run(
        [
            sys.executable,
            "docs/examples/gym_baselines.py",
            "--scenario",
            "emergency_stop",
            "--seeds",
            "1",
            "--duration",
            "1",
            "--set",
            model_cache,
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},  # this checkout, not an installed cosim
    )
    lines = out.stdout.splitlines()
    assert lines[1].startswith("| policy | reward/step")
    assert [line.split(" | ")[0].lstrip("| ") for line in lines[3:]] == list(BASELINES)
