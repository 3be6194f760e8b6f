"""Gymnasium and PettingZoo environments on cosim: learn when and what to share.

Importing this package registers ``cosim/AwarenessBudget-v0`` (single ego vehicle,
:class:`~cosim.gym.env.AwarenessBudgetEnv`);
``gymnasium.make("cosim.gym:cosim/AwarenessBudget-v0")`` imports it on demand. The multi-agent
version is :class:`~cosim.gym.multi.AwarenessBudgetParallelEnv` (PettingZoo, an optional
dependency); baselines are in :mod:`cosim.gym.policies`. See ``docs/gym.md``.
"""

from __future__ import annotations

import gymnasium

from cosim.gym.env import AwarenessBudgetEnv
from cosim.gym.scenario import GymScenario, load_gym_scenario
from cosim.gym.spaces import GymConfigError, RewardWeights

ENV_ID = "cosim/AwarenessBudget-v0"

__all__ = [
    "ENV_ID",
    "AwarenessBudgetEnv",
    "GymConfigError",
    "GymScenario",
    "RewardWeights",
    "load_gym_scenario",
]

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="cosim.gym.env:AwarenessBudgetEnv")
