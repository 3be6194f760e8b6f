"""The shipped gym scenarios run, and the loaded one loads the channel as its file says."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim.awareness.models import ModelSet
from cosim.gym.env import AwarenessBudgetEnv
from cosim.gym.scenario import GYM_SCENARIOS_DIR, load_gym_scenario
from cosim.gym.spaces import OBSERVATIONS
from cosim.net.phy import airtime_s

GYM_SCENARIOS = sorted(GYM_SCENARIOS_DIR.glob("*.toml"))


@pytest.mark.parametrize("path", GYM_SCENARIOS, ids=lambda p: p.stem)
def test_gym_scenario_runs_shortened(path: Path, model_cache: str, models: ModelSet) -> None:
    env = AwarenessBudgetEnv(path, overrides=[model_cache, "scenario.duration_s=2"], models=models)
    obs, _ = env.reset(seed=1)
    steps = 0
    while True:
        obs, reward, _, truncated, _ = env.step(OBSERVATIONS)
        assert env.observation_space.contains(obs) and np.isfinite(reward)
        steps += 1
        if truncated:
            break
    assert 19 <= steps <= 20


def test_loaded_scenario_binds_the_channel(model_cache: str, models: ModelSet) -> None:
    """50 parked vehicles × 10 Hz × 1100 B at 6 Mbps (1.512 ms): 0.756 of the air offered.

    Frames that overlap (simultaneous backoff expiry with AC_VO's CW of 3) are counted once, so
    the CBR at the ego is below the offered load but above the 0.6 target, and equal to the
    union of the on-air intervals of the frame log (every lot vehicle is heard at ≥ −85 dBm).
    """
    gym = load_gym_scenario("loaded", [model_cache, "scenario.duration_s=3"])
    assert gym.gym.background.count == 50
    bg_airtime = airtime_s(gym.gym.background.frame_bytes, gym.gym.background.rate_mbps)
    assert bg_airtime == pytest.approx(1.512e-3)
    offered = 50 * 10 * bg_airtime + 2 * 10 * airtime_s(74, 18.0)
    env = AwarenessBudgetEnv(gym, models=models)
    env.reset(seed=2)
    cbrs = []
    while True:
        _, _, _, truncated, info = env.step(OBSERVATIONS)
        cbrs.append(info["cbr"])
        if truncated:
            break
    episode = env.episode
    assert episode is not None
    assert len(episode.sim.names) == 52 and episode.sim.names[2] == "parked_00"
    mean_cbr = float(np.mean(cbrs[10:]))
    assert 0.6 < mean_cbr < offered
    log = episode.sim.log.frames()
    on_air = np.isfinite(log["tx_start_s"])
    start, end = log["tx_start_s"][on_air], log["tx_end_s"][on_air]
    order = np.argsort(start)
    busy, reach = 0.0, 1.0
    for a, b in zip(start[order], end[order], strict=True):
        a, b = max(a, reach), min(b, 3.0)
        if b > a:
            busy, reach = busy + b - a, b
    assert mean_cbr == pytest.approx(busy / 2.0, abs=0.03)
    # only the carts are filtered: the bank's views are of (leader, follower) pairs only
    views = episode.bank.views.columns()
    assert set(views["observer"].tolist()) == {0, 1} and set(views["observed"].tolist()) == {0, 1}


def test_render_draws_track_vehicles_and_links(model_cache: str, models: ModelSet) -> None:
    env = AwarenessBudgetEnv(
        "loaded",
        overrides=[model_cache, "scenario.duration_s=2"],
        models=models,
        render_mode="rgb_array",
    )
    assert env.render() is None  # before reset
    env.reset(seed=1)
    env.step(OBSERVATIONS)
    image = env.render()
    assert image is not None and image.shape == (400, 480, 3) and image.dtype == np.uint8
    green = (image[..., 1] > 100) & (image[..., 0] < 80) & (image[..., 2] < 80)
    assert green.sum() > 20  # the delivered link between the carts
    grey = np.abs(image.astype(int) - 140).max(axis=-1) < 8
    assert grey.sum() > 50 * 9  # 50 parked squares of at least 3 × 3 pixels
    assert AwarenessBudgetEnv("loaded", overrides=[model_cache], models=models).render() is None
