"""Observation features and reward terms against closed forms of the scenario."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.awareness.models import ModelSet
from cosim.gym.env import AwarenessBudgetEnv
from cosim.gym.spaces import NEIGHBOUR_FEATURES, OBSERVATIONS, OWN_FEATURES, SKIP, RewardWeights
from cosim.net.phy import airtime_s

T = 0.1
SPEED_MPS = 1.7
NOISE_M = 0.02


def test_position_error_grows_with_skipped_beacons(short: list[str], models: ModelSet) -> None:
    """Skipping k beacons: the follower's last known leader position is k·T·v behind.

    The leader cruises at 1.7 m/s; the error is the chord travelled since its last sample
    (its odometry noise σ = 2 cm per axis, the chord shortens by < 1 % on the 3.5 m corners
    over 1 s) plus the time from the last sample to the decision instant (< T).
    """
    env = AwarenessBudgetEnv("emergency_stop", overrides=short, models=models)
    env.reset(seed=9)
    for _ in range(5):
        env.step(OBSERVATIONS)
    episode = env.episode
    assert episode is not None
    for k in range(1, 9):
        _, _, _, _, info = env.step(SKIP)
        last_sent_age_s = k * T + (episode.now_s - (episode.next_sample_s(0) - T))
        expected = SPEED_MPS * last_sent_age_s
        assert info["position_error_m"] == pytest.approx(
            expected, abs=5 * NOISE_M + 0.02 * expected
        )
        assert info["airtime_ms"] == 0.0


def test_age_of_information_and_loss_ratio_features(short: list[str], models: ModelSet) -> None:
    """The leader's view of the follower on a loss-free 6 m link: age < T, loss ratio 0."""
    env = AwarenessBudgetEnv(
        "emergency_stop", overrides=[*short, "radio.ideal=true"], models=models
    )
    env.reset(seed=4)
    for _ in range(30):
        obs, _, _, _, _info = env.step(OBSERVATIONS)
    slot = obs[OWN_FEATURES : OWN_FEATURES + NEIGHBOUR_FEATURES]
    mask, theta, age_s, plr, distance_m = slot.tolist()
    assert mask == 1.0
    assert 0.0 < age_s < T
    assert plr == 0.0
    # the follower is 6 m (bumper to bumper) behind: centre distance gap + car length, ± chord
    assert 5.0 < distance_m < 9.0
    assert 0.0 <= theta <= 1.0


def test_cbr_of_two_carts_is_their_airtime_share(short: list[str], models: ModelSet) -> None:
    """Alone on the channel, each cart sends one 74 B frame at 18 Mbps per 100 ms window, and
    the ego counts its own frame and the follower's: CBR = 2 × 80 µs / 100 ms = 0.0016 exactly
    in every window that holds both frames whole."""
    env = AwarenessBudgetEnv("emergency_stop", overrides=short, models=models)
    env.reset(seed=1)
    cbrs = []
    for _ in range(40):
        obs, _, _, _, info = env.step(OBSERVATIONS)
        cbrs.append(info["cbr"])
        assert obs[1] == np.float32(info["cbr"])
    expected = 2 * airtime_s(74, 18.0) / T
    assert expected == pytest.approx(0.0016)
    values = np.array(cbrs[1:])
    assert np.mean(np.isclose(values, expected, rtol=1e-9)) > 0.9
    assert np.all(values <= expected + 1e-12)


def test_reward_is_the_weighted_sum_of_its_terms(short: list[str], models: ModelSet) -> None:
    weights = RewardWeights(theta=2.0, position_m=0.3, airtime_ms=0.5, cbr=40.0, cbr_target=0.001)
    env = AwarenessBudgetEnv(
        "emergency_stop", overrides=short, models=models, reward_weights=weights
    )
    env.reset(seed=2)
    for action in [OBSERVATIONS, SKIP, OBSERVATIONS, SKIP, SKIP, OBSERVATIONS]:
        _, reward, _, _, info = env.step(action)
        excess = max(0.0, info["cbr"] - 0.001)
        assert info["cbr_excess"] == pytest.approx(excess)
        expected = -(
            2.0 * info["theta_error"]
            + 0.3 * min(info["position_error_m"], 10.0)
            + (0.5 + 40.0 * excess) * info["airtime_ms"]
        )
        assert reward == pytest.approx(expected, abs=1e-12)
        assert math.isfinite(reward)
