"""The multi-agent version: every awareness member decides its own frames (PettingZoo).

:class:`AwarenessBudgetParallelEnv` is a PettingZoo ``ParallelEnv`` whose agents are the
scenario's awareness members (the carts; background vehicles are exogenous traffic). A step is
one beacon interval ``[k·T, (k+1)·T)`` of the common clock (T = 1 / ``traffic.sample_rate_hz``):
each member samples exactly once in it (its phase is in [0, T)), and that frame's content,
power and rate are the member's action. Observations are taken at the interval's start, so a
member's is up to T older than its decision instant (the single-agent env aligns steps to the
ego's samples instead). Rewards are per member, as in the single-agent env. The episode ends at
the scenario's duration: every agent is ``truncated`` and ``agents`` becomes empty.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from numpy.typing import NDArray
from pettingzoo import ParallelEnv

from cosim.awareness.models import ModelSet
from cosim.config.scenario import Scenario
from cosim.gym.env import ActionCodec, check_common, make_weights, observation_space, prepare
from cosim.gym.episode import Episode
from cosim.gym.scenario import GymScenario
from cosim.gym.spaces import GymConfigError, RewardWeights

Obs = NDArray[np.float32]


class AwarenessBudgetParallelEnv(ParallelEnv[str, Obs, Any]):
    """Every member vehicle chooses what its next frame carries.

    Parameters are those of :class:`cosim.gym.env.AwarenessBudgetEnv` without ``ego`` and
    ``decision_samples``.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "name": "cosim_awareness_budget_v0",
        "render_modes": ["rgb_array"],
        "render_fps": 10,
    }

    def __init__(
        self,
        scenario: str | Path | Scenario | GymScenario = "emergency_stop",
        *,
        overrides: Sequence[str] = (),
        max_neighbours: int = 4,
        age_cap_s: float = 5.0,
        distance_cap_m: float = 200.0,
        tx_powers_dbm: Sequence[float] | None = None,
        rates_mbps: Sequence[float] | None = None,
        reward_weights: RewardWeights | Mapping[str, float] | None = None,
        render_mode: str | None = None,
        models: ModelSet | None = None,
    ) -> None:
        check_common(max_neighbours, age_cap_s, distance_cap_m, 1)
        if render_mode not in (None, "rgb_array"):
            raise GymConfigError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.weights = make_weights(reward_weights)
        self.codec = ActionCodec(tx_powers_dbm, rates_mbps)
        self.gym_scenario, self.models = prepare(scenario, overrides, models)
        self.possible_agents = list(self.models.names)
        self.agents: list[str] = []
        self.max_neighbours = max_neighbours
        self.age_cap_s = float(age_cap_s)
        self.distance_cap_m = float(distance_cap_m)
        self.render_mode = render_mode
        queue_limit = self.gym_scenario.scenario.radio.queue_limit
        self._obs_space = observation_space(max_neighbours, queue_limit, age_cap_s, distance_cap_m)
        self.observation_spaces = {a: self._obs_space for a in self.possible_agents}
        self.action_spaces = {a: self.codec.space for a in self.possible_agents}
        self.episode: Episode | None = None
        self._links: list[tuple[int, int, bool]] = []
        self._np_random, _ = seeding.np_random()
        self._step = 0

    def observation_space(self, agent: str) -> spaces.Space[Any]:
        """The same ``float32`` Box for every agent."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space[Any]:
        """The same action space for every agent."""
        return self.action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Obs], dict[str, dict[str, Any]]]:
        """Start a run with ``scenario.seed = seed`` (or the next seed of the env's generator)."""
        if seed is not None:
            self._np_random, _ = seeding.np_random(seed)  # as Gymnasium's Env.reset
            run_seed = int(seed)
        else:
            run_seed = int(self._np_random.integers(0, 2**31 - 1))
        self.episode = Episode(
            self.gym_scenario.with_seed(run_seed),
            self.models,
            max_neighbours=self.max_neighbours,
            age_cap_s=self.age_cap_s,
            distance_cap_m=self.distance_cap_m,
            weights=self.weights,
        )
        self.agents = list(self.possible_agents)
        self._step = 0
        self._links = []
        observations = {a: self._observation(i) for i, a in enumerate(self.possible_agents)}
        infos = {a: {"seed": run_seed, "time_s": 0.0} for a in self.agents}
        return observations, infos

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[
        dict[str, Obs],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """Apply every agent's action to its frame of the next beacon interval and run it."""
        episode = self.episode
        if episode is None or not self.agents:
            raise RuntimeError("call reset() before step() (the episode is over)")
        missing = [a for a in self.agents if a not in actions]
        unknown = [a for a in actions if a not in self.agents]
        if missing or unknown:
            raise GymConfigError(f"actions: missing for {missing}, unknown agents {unknown}")
        decisions = {a: self.codec.decode(actions[a]) for a in self.agents}
        for i, a in enumerate(self.possible_agents):
            episode.decisions[i] = decisions[a]
        self._step += 1
        episode.run_until(self._step * episode.period_s)
        self._links = episode.meter.take_links()
        done = episode.done
        observations, rewards, infos = {}, {}, {}
        for i, a in enumerate(self.possible_agents):
            observations[a] = self._observation(i)
            rewards[a], terms = episode.reward(i)
            infos[a] = {"time_s": episode.now_s, "content": decisions[a].kind, **terms}
        terminations = {a: False for a in self.agents}
        truncations = {a: done for a in self.agents}
        if done:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def _observation(self, agent: int) -> Obs:
        if self.episode is None:
            raise RuntimeError("no episode: call reset()")
        obs = self.episode.observation(agent).astype(np.float32)
        return np.clip(obs, self._obs_space.low, self._obs_space.high)

    def render(self) -> NDArray[np.uint8] | None:
        """An RGB image of the track, the vehicles and the last step's links."""
        if self.render_mode is None or self.episode is None:
            return None
        from cosim.gym.render import draw

        return draw(self.episode, self._links, highlight=tuple(range(self.episode.members)))

    def state(self) -> NDArray[np.float32]:
        """All agents' observations, concatenated (for centralised training)."""
        if self.episode is None:
            raise RuntimeError("no episode: call reset()")
        return np.concatenate([self._observation(i) for i in range(len(self.possible_agents))])
