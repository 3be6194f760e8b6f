"""One episode of a gym environment: a cosim run advanced decision by decision.

:class:`Episode` builds the :class:`~cosim.engine.kernel.Simulation` of a gym scenario with the
awareness bank as content policy (background vehicles, if any, beacon around it), lets agents
set the content, power and rate of their next frames through the bank's ``share_rule``, and
reads what each member knows — θ of every view (the bank's :class:`ViewLog` rows), the frames
it received, its link estimates — to build observations and rewards. Nothing here decides
whether a frame arrives: :meth:`Episode.run_until` only advances the SimPy kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from agents.worlds.base import World
from cosim.awareness.bank import AwarenessBank, ShareDecision
from cosim.awareness.models import ModelSet
from cosim.awareness.views import SharedAbnormality
from cosim.engine.hooks import ContentPolicy, Engine, FrameRequest
from cosim.engine.kernel import Simulation
from cosim.engine.records import Sample
from cosim.engine.worlds import build_world
from cosim.gym.busy import AirMeter
from cosim.gym.scenario import BackgroundSection, GymScenario
from cosim.gym.spaces import NEIGHBOUR_FEATURES, OWN_FEATURES, RewardWeights
from cosim.gym.world import WithParked
from cosim.net.frames import Frame
from cosim.net.station import Station

FloatArray = NDArray[np.float64]


class BackgroundBeacons:
    """Content policy: members' samples go to the awareness bank, the others' out as beacons.

    Parameters
    ----------
    bank : AwarenessBank
        Built with ``members``; filters stations ``0 .. members − 1``.
    members : int
        Number of awareness members.
    background : BackgroundSection
        Frame size and rate of the background beacons.
    """

    def __init__(self, bank: AwarenessBank, members: int, background: BackgroundSection) -> None:
        self.bank = bank
        self.members = members
        self.background = background
        self._sim: Engine | None = None

    def attach(self, sim: Engine) -> None:
        """Attach the bank to ``sim``."""
        self._sim = sim
        self.bank.attach(sim)

    def on_sample(self, sample: Sample) -> None:
        """Filter a member's sample; send a background vehicle's as a beacon."""
        if sample.vehicle < self.members:
            self.bank.on_sample(sample)
            return
        if self._sim is None:
            raise RuntimeError("BackgroundBeacons.on_sample called before attach")
        bg = self.background
        self._sim.transmit(
            sample.vehicle, FrameRequest(sample, bg.frame_bytes, rate_mbps=bg.rate_mbps)
        )


class Episode:
    """A run of ``gym_scenario`` whose members' frames are decided from outside.

    Parameters
    ----------
    gym_scenario : GymScenario
        The scenario (its seed is this episode's) and background traffic.
    models : ModelSet
        The members' models (:func:`cosim.awareness.models.obtain_models`).
    max_neighbours : int
        Neighbour slots of an observation.
    age_cap_s, distance_cap_m : float
        Upper bounds of the age-of-information and distance features (s, m).
    weights : RewardWeights
        Reward weights.
    """

    def __init__(
        self,
        gym_scenario: GymScenario,
        models: ModelSet,
        *,
        max_neighbours: int,
        age_cap_s: float,
        distance_cap_m: float,
        weights: RewardWeights,
    ) -> None:
        scenario = gym_scenario.scenario
        background = gym_scenario.gym.background
        world: World = build_world(scenario)
        self.members = len(world.names)
        self.bank = AwarenessBank(
            models, members=self.members if background.count else None, share_rule=self._rule
        )
        policy: ContentPolicy = self.bank
        if background.count:
            world = WithParked(world, background.positions_m())
            policy = BackgroundBeacons(self.bank, self.members, background)
        self.meter = AirMeter(self.members)
        self.sim = Simulation(
            scenario, world=world, content_policy=policy, frame_subscribers=(self.meter,)
        )
        self.scenario = scenario
        self.duration_s = scenario.scenario.duration_s
        self.period_s = self.sim.period_s
        self.max_neighbours = max_neighbours
        self.age_cap_s = age_cap_s
        self.distance_cap_m = distance_cap_m
        self.weights = weights
        self.queue_limit = scenario.radio.queue_limit
        m = self.members
        self.decisions: list[ShareDecision | None] = [None] * m
        self.theta = np.zeros((m, m))
        self.last_heard_s = np.full((m, m), -math.inf)
        self.own_index = np.zeros(m, dtype=np.int64)
        self.own_xy = np.full((m, 2), np.nan)
        self._view_cursor = 0
        self._airtime_mark_s = np.zeros(m)
        self.sim.subscribe_deliveries(self._on_delivery)
        self.sim.subscribe_samples(self._on_sample)

    @property
    def now_s(self) -> float:
        """Simulated time reached (s)."""
        return float(self.sim.env.now)

    @property
    def done(self) -> bool:
        """True once the scenario's duration is reached."""
        return self.now_s >= self.duration_s

    def _rule(self, vehicle: int, sample: Sample, own: object) -> ShareDecision | None:
        return self.decisions[vehicle]

    def _on_sample(self, sample: Sample) -> None:
        v = sample.vehicle
        if v < self.members:
            self.own_index[v] = sample.index + 1
            self.own_xy[v] = sample.observation[:2]

    def _on_delivery(self, frame: Frame, receiver: int, rx_time_s: float) -> None:
        if receiver >= self.members or frame.sender >= self.members:
            return
        payload = frame.payload
        if isinstance(payload, Sample | SharedAbnormality):
            self.last_heard_s[receiver, frame.sender] = payload.time_s

    def cbr(self, agent: int) -> float:
        """``agent``'s channel busy ratio of the last complete 100 ms window (ETSI TS 102 687).

        From the medium's tracker (:mod:`cosim.net.cbr`); an ideal link has no medium, and there
        the gym's own meter gives the busy share of the last 100 ms.
        """
        now = self.now_s
        if self.scenario.radio.ideal:
            return self.meter.cbr(agent, now)
        ratios = self.sim.medium.cbr.ratios(now)
        return float(ratios[agent, -1]) if ratios.shape[1] else 0.0

    def next_sample_s(self, vehicle: int) -> float:
        """Time of ``vehicle``'s first sample after now (s)."""
        phase = self.sim.sampling_phase_s[vehicle]
        k = math.floor((self.now_s - phase) / self.period_s) + 1
        return phase + max(k, 0) * self.period_s

    def run_until(self, until_s: float) -> None:
        """Advance the kernel to ``min(until_s, duration)`` and update the views read so far."""
        target = min(until_s, self.duration_s)
        if target > self.now_s:
            self.sim.run(until_s=target)
        rows = self.bank.views.rows
        for row in rows[self._view_cursor :]:
            theta = row[4]
            if math.isfinite(theta):
                self.theta[row[0], row[1]] = theta
        self._view_cursor = len(rows)

    def observation(self, agent: int) -> FloatArray:
        """The observation of member ``agent`` now (see :mod:`cosim.gym.spaces`)."""
        k = self.max_neighbours
        obs = np.zeros(OWN_FEATURES + NEIGHBOUR_FEATURES * k)
        now = self.now_s
        obs[0] = self.theta[agent, agent]
        obs[1] = self.cbr(agent)
        station = self.sim.stations[agent]
        obs[2] = min(station.queue_length, self.queue_limit) if isinstance(station, Station) else 0
        links = self.bank.links[agent]
        neighbours = [j for j in range(self.members) if j != agent][:k]
        for s, j in enumerate(neighbours):
            base = OWN_FEATURES + NEIGHBOUR_FEATURES * s
            heard = self.last_heard_s[agent, j]
            position = links.position_m[j]
            own = self.own_xy[agent]
            distance = (
                math.dist(position, own)
                if position is not None and np.all(np.isfinite(own))
                else self.distance_cap_m
            )
            obs[base] = 1.0
            obs[base + 1] = self.theta[agent, j]
            obs[base + 2] = min(now - heard, self.age_cap_s)
            heard_any = math.isfinite(heard)
            plr = links.loss_ratio(j, int(self.own_index[agent])) if heard_any else 1.0
            obs[base + 3] = plr
            obs[base + 4] = min(distance, self.distance_cap_m)
        return obs

    def reward(self, agent: int) -> tuple[float, dict[str, float]]:
        """Reward of ``agent`` for the step just ended, and its terms (see RewardWeights)."""
        w = self.weights
        observers = [o for o in range(self.members) if o != agent]
        own_theta = self.theta[agent, agent]
        state = self.sim.world.state_of(agent)
        theta_err = 0.0
        pos_err = 0.0
        for o in observers:
            theta_err += abs(self.theta[o, agent] - own_theta)
            known = self.bank.links[o].position_m[agent]
            err = math.dist(known, (state.x_m, state.y_m)) if known is not None else math.inf
            pos_err += min(err, w.position_cap_m)
        if observers:
            theta_err /= len(observers)
            pos_err /= len(observers)
        airtime_ms = 1e3 * (self.meter.airtime_s[agent] - self._airtime_mark_s[agent])
        self._airtime_mark_s[agent] = self.meter.airtime_s[agent]
        cbr = self.cbr(agent)
        excess = max(0.0, cbr - w.cbr_target)
        price_per_ms = w.airtime_ms + w.cbr * excess
        reward = -(w.theta * theta_err + w.position_m * pos_err + price_per_ms * airtime_ms)
        terms = {
            "theta_error": float(theta_err),
            "position_error_m": float(pos_err),
            "airtime_ms": float(airtime_ms),
            "cbr": float(cbr),
            "cbr_excess": float(excess),
        }
        return float(reward), terms
