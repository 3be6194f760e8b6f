"""``cosim/AwarenessBudget-v0``: when and what one vehicle shares to keep collective awareness.

One step is one decision period of the ego vehicle — ``decision_samples`` beacon intervals
(default one, 100 ms at 10 Hz). The step starts 1 µs before the ego's next sensor sample: the
action sets the content (and optionally power and rate) of the ego's frames for the samples of
that period, then the SimPy kernel runs (:meth:`Simulation.run` with ``until_s``) to 1 µs before
the sample after them. Everything else — the other members, background traffic, contention,
fading, the filters — runs as in ``cosim run``; the other members send what the scenario's
``awareness.share`` says.

The episode ends at the scenario's duration, a time limit: it is reported as ``truncated``
(``terminated`` is always False), since the time left is not part of the observation and
nothing in the task ends it. Spaces, observation layout and reward are documented in
:mod:`cosim.gym.spaces` and ``docs/gym.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from cosim.awareness.bank import ShareDecision
from cosim.awareness.models import ModelSet, obtain_models
from cosim.config.scenario import Scenario
from cosim.gym.episode import Episode
from cosim.gym.scenario import GymScenario, load_gym_scenario
from cosim.gym.spaces import (
    CONTENTS,
    NEIGHBOUR_FEATURES,
    OWN_FEATURES,
    POWER_SET_DBM,
    RATE_SET_MBPS,
    GymConfigError,
    RewardWeights,
)

GUARD_S = 1e-6
"""Steps stop this long before the ego's sample, so float rounding never moves it across."""


class ActionCodec:
    """Maps actions to :class:`ShareDecision` and builds the action space.

    Parameters
    ----------
    tx_powers_dbm, rates_mbps : sequence of float, optional
        Choices of transmit power and data rate; without either the space is ``Discrete(3)``.
    """

    def __init__(
        self, tx_powers_dbm: Sequence[float] | None, rates_mbps: Sequence[float] | None
    ) -> None:
        problems = []
        if rates_mbps is not None:
            bad = [r for r in rates_mbps if r not in RATE_SET_MBPS]
            if bad or not rates_mbps:
                problems.append(
                    f"rates_mbps: expected a non-empty subset of {RATE_SET_MBPS}, "
                    f"got {list(rates_mbps)}"
                )
        if tx_powers_dbm is not None:
            bad_p = [
                p for p in tx_powers_dbm if not (isinstance(p, int | float) and -30 <= p <= 44.8)
            ]
            if bad_p or not tx_powers_dbm:
                problems.append(
                    f"tx_powers_dbm: expected non-empty dBm values in [-30, 44.8] "
                    f"(e.g. {POWER_SET_DBM}), got {list(tx_powers_dbm)}"
                )
        if problems:
            raise GymConfigError("; ".join(problems))
        self.powers: tuple[float | None, ...] = (
            tuple(float(p) for p in tx_powers_dbm) if tx_powers_dbm is not None else (None,)
        )
        self.rates: tuple[float | None, ...] = (
            tuple(float(r) for r in rates_mbps) if rates_mbps is not None else (None,)
        )
        self.simple = tx_powers_dbm is None and rates_mbps is None
        self.space: spaces.Space[Any] = (
            spaces.Discrete(len(CONTENTS))
            if self.simple
            else spaces.MultiDiscrete([len(CONTENTS), len(self.powers), len(self.rates)])
        )

    def decode(self, action: Any) -> ShareDecision:
        """The decision an action stands for; :class:`GymConfigError` if outside the space."""
        if not self.space.contains(np.asarray(action) if not self.simple else _as_int(action)):
            raise GymConfigError(f"action {action!r} is outside the action space {self.space}")
        if self.simple:
            return ShareDecision(CONTENTS[_as_int(action)])
        c, p, r = (int(x) for x in np.asarray(action).ravel())
        return ShareDecision(CONTENTS[c], rate_mbps=self.rates[r], tx_power_dbm=self.powers[p])


def _as_int(action: Any) -> Any:
    if isinstance(action, np.ndarray) and action.shape == ():
        return action.item() if np.issubdtype(action.dtype, np.integer) else action
    return action


def observation_space(
    max_neighbours: int, queue_limit: int, age_cap_s: float, distance_cap_m: float
) -> spaces.Box:
    """The ``float32`` Box of :mod:`cosim.gym.spaces`' layout."""
    low = np.zeros(OWN_FEATURES + NEIGHBOUR_FEATURES * max_neighbours, dtype=np.float32)
    high = np.ones_like(low)
    high[2] = queue_limit
    for s in range(max_neighbours):
        base = OWN_FEATURES + NEIGHBOUR_FEATURES * s
        high[base + 2] = age_cap_s
        high[base + 4] = distance_cap_m
    return spaces.Box(low, high, dtype=np.float32)


def check_common(
    max_neighbours: int, age_cap_s: float, distance_cap_m: float, decision_samples: int
) -> None:
    """Raise :class:`GymConfigError` for invalid shared constructor arguments."""
    problems = []
    if not isinstance(max_neighbours, int) or max_neighbours < 1:
        problems.append(f"max_neighbours: expected an integer ≥ 1, got {max_neighbours!r}")
    if not isinstance(decision_samples, int) or decision_samples < 1:
        problems.append(f"decision_samples: expected an integer ≥ 1, got {decision_samples!r}")
    for name, value in (("age_cap_s", age_cap_s), ("distance_cap_m", distance_cap_m)):
        if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0:
            problems.append(f"{name}: expected a finite number > 0, got {value!r}")
    if problems:
        raise GymConfigError("; ".join(problems))


def make_weights(weights: RewardWeights | Mapping[str, float] | None) -> RewardWeights:
    """Reward weights from an object, a mapping of overrides or the defaults."""
    if weights is None:
        return RewardWeights()
    if isinstance(weights, RewardWeights):
        return weights
    known = set(RewardWeights.__dataclass_fields__)
    unknown = sorted(set(weights) - known)
    if unknown:
        raise GymConfigError(
            f"reward_weights: unknown {unknown}; expected keys from {sorted(known)}"
        )
    return RewardWeights(**weights)


def prepare(
    scenario: str | Path | Scenario | GymScenario, overrides: Sequence[str], models: ModelSet | None
) -> tuple[GymScenario, ModelSet]:
    """Load the scenario and its members' models; awareness must be on."""
    gym_scenario = load_gym_scenario(scenario, overrides)
    if not gym_scenario.scenario.awareness.enabled:
        raise GymConfigError(
            f"scenario {gym_scenario.scenario.source}: awareness.enabled must be true "
            "(the reward and observations are the members' filters)"
        )
    return gym_scenario, models if models is not None else obtain_models(gym_scenario.scenario)


class AwarenessBudgetEnv(gymnasium.Env[NDArray[Any], Any]):
    """A single ego vehicle decides what its frames carry (see the module docstring).

    Parameters
    ----------
    scenario : str, Path, Scenario or GymScenario
        A scenario file, the stem of a shipped one (``"emergency_stop"``, ``"loaded"``) or a
        loaded scenario. Awareness must be enabled.
    overrides : sequence of str
        ``"dotted.key=value"`` overrides, as ``cosim run --set`` (also ``gym.background.*``).
    ego : str or int
        The deciding vehicle, by name or station index (default: the leader).
    decision_samples : int
        Beacon intervals per step.
    max_neighbours : int
        Neighbour slots in the observation.
    age_cap_s : float
        Cap of the age-of-information feature (s); 5 s = 50 beacons.
    distance_cap_m : float
        Cap of the distance feature and of the position error (m); 200 m is beyond the
        track's and the lot's extent, near the 18 Mbps range at 20 dBm without fading.
    tx_powers_dbm, rates_mbps : sequence of float, optional
        Power and rate choices (e.g. :data:`~cosim.gym.spaces.POWER_SET_DBM`,
        :data:`~cosim.gym.spaces.RATE_SET_MBPS`); the action becomes ``MultiDiscrete``.
    reward_weights : RewardWeights or mapping, optional
        Weights (``{"airtime_ms": 2.0}`` changes one); defaults justified in
        :class:`~cosim.gym.spaces.RewardWeights`.
    render_mode : {None, "rgb_array"}
        ``"rgb_array"``: :meth:`render` returns the track, vehicles and links as an image.
    models : ModelSet, optional
        The members' models (default: learned or read from the cache as ``cosim run`` does).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012 (Env's attribute)

    def __init__(
        self,
        scenario: str | Path | Scenario | GymScenario = "emergency_stop",
        *,
        overrides: Sequence[str] = (),
        ego: str | int = "leader",
        decision_samples: int = 1,
        max_neighbours: int = 4,
        age_cap_s: float = 5.0,
        distance_cap_m: float = 200.0,
        tx_powers_dbm: Sequence[float] | None = None,
        rates_mbps: Sequence[float] | None = None,
        reward_weights: RewardWeights | Mapping[str, float] | None = None,
        render_mode: str | None = None,
        models: ModelSet | None = None,
    ) -> None:
        check_common(max_neighbours, age_cap_s, distance_cap_m, decision_samples)
        if render_mode not in (None, "rgb_array"):
            raise GymConfigError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.weights = make_weights(reward_weights)
        self.codec = ActionCodec(tx_powers_dbm, rates_mbps)
        self.gym_scenario, self.models = prepare(scenario, overrides, models)
        names = tuple(self.models.names)
        if isinstance(ego, str):
            if ego not in names:
                raise GymConfigError(
                    f"ego: {ego!r} is not an awareness member; expected one of {list(names)}"
                )
            self.ego = names.index(ego)
        elif isinstance(ego, int) and 0 <= ego < len(names):
            self.ego = ego
        else:
            raise GymConfigError(
                f"ego: expected a name from {list(names)} or an index < {len(names)}, got {ego!r}"
            )
        self.ego_name = names[self.ego]
        self.decision_samples = decision_samples
        self.max_neighbours = max_neighbours
        self.age_cap_s = float(age_cap_s)
        self.distance_cap_m = float(distance_cap_m)
        self.render_mode = render_mode
        self.action_space = self.codec.space
        self.box = observation_space(
            max_neighbours, self.gym_scenario.scenario.radio.queue_limit, age_cap_s, distance_cap_m
        )
        self.observation_space = self.box
        self.episode: Episode | None = None
        self._links: list[tuple[int, int, bool]] = []

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start a run with ``scenario.seed = seed`` (or the next seed of ``np_random``)."""
        super().reset(seed=seed)
        run_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        self.episode = Episode(
            self.gym_scenario.with_seed(run_seed),
            self.models,
            max_neighbours=self.max_neighbours,
            age_cap_s=self.age_cap_s,
            distance_cap_m=self.distance_cap_m,
            weights=self.weights,
        )
        self.episode.run_until(self.episode.next_sample_s(self.ego) - GUARD_S)
        self._links = self.episode.meter.take_links()
        self.episode.reward(self.ego)  # starts the airtime count at the first decision
        return self._observation(), {"seed": run_seed, "time_s": self.episode.now_s}

    def step(
        self, action: Any
    ) -> tuple[NDArray[np.float32], SupportsFloat, bool, bool, dict[str, Any]]:
        """Set the ego's next frames from ``action`` and run one decision period."""
        episode = self.episode
        if episode is None:
            raise RuntimeError("call reset() before step()")
        decision = self.codec.decode(action)
        if episode.done:
            raise RuntimeError("the episode is over (truncated): call reset()")
        episode.decisions[self.ego] = decision
        sent_before = int(episode.meter.frames_sent[self.ego])
        target = episode.next_sample_s(self.ego) + (self.decision_samples - 1) * episode.period_s
        episode.run_until(target + episode.period_s - GUARD_S)
        self._links = episode.meter.take_links()
        reward, terms = episode.reward(self.ego)
        info = {
            "time_s": episode.now_s,
            "content": decision.kind,
            "frames_on_air": int(episode.meter.frames_sent[self.ego]) - sent_before,
            **terms,
        }
        return self._observation(), reward, False, episode.done, info

    def _observation(self) -> NDArray[np.float32]:
        if self.episode is None:
            raise RuntimeError("call reset() first")
        obs = self.episode.observation(self.ego).astype(np.float32)
        return np.clip(obs, self.box.low, self.box.high)

    def render(self) -> NDArray[np.uint8] | None:
        """An RGB image (H, W, 3) of the track, the vehicles and the last step's links."""
        if self.render_mode is None or self.episode is None:
            return None
        from cosim.gym.render import draw

        return draw(self.episode, self._links, highlight=(self.ego,))

    def close(self) -> None:
        """Drop the running episode."""
        self.episode = None
