"""The environment is the simulator: with "always observations" it reproduces ``cosim run``.

``cosim run`` simulates with :func:`cosim.run.simulate`; the episode must hold the same frame
log, samples, filter outputs and detection results, array for array.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim.config.scenario import load_scenario
from cosim.gym.env import AwarenessBudgetEnv
from cosim.gym.policies import AlwaysObservations
from cosim.run import simulate

ROOT = Path(__file__).resolve().parents[3]


def assert_columns_equal(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize("seed", [3, 8])
def test_always_observations_gives_cosim_run_results(seed: int, model_cache: str) -> None:
    path = ROOT / "scenarios" / "emergency_stop.toml"
    overrides = ["scenario.duration_s=8", model_cache]
    done = simulate(load_scenario(path, [*overrides, f"scenario.seed={seed}"]))
    env = AwarenessBudgetEnv(path, overrides=overrides)
    policy = AlwaysObservations(env.action_space)
    obs, info = env.reset(seed=seed)
    assert info["seed"] == seed
    while not env.step(policy(obs))[3]:
        pass
    episode = env.episode
    assert episode is not None and done.bank is not None
    assert_columns_equal(episode.sim.log.frames(), done.sim.log.frames())
    assert_columns_equal(episode.sim.log.receptions(), done.sim.log.receptions())
    assert_columns_equal(episode.sim.samples.columns(), done.sim.samples.columns())
    assert_columns_equal(episode.bank.views.columns(), done.bank.views.columns())
    assert episode.bank.evaluate()[0] == done.bank.evaluate()[0]
    assert episode.bank.sent_kinds == done.bank.sent_kinds
