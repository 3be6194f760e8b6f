"""The discrete-event core: one SimPy environment drives motion, sensing and the radio.

Processes of a run (all in one :class:`simpy.Environment`, time in seconds):

- **motion** — steps the world's kinematics every ``mobility.motion_step_s``;
- **sampling**, one per vehicle — at ``traffic.sample_rate_hz`` with a random phase per vehicle
  (vehicles' clocks are not synchronised), records the vehicle's sensor sample and hands one
  frame carrying it to the vehicle's 802.11p station;
- the **medium** and **stations** (:mod:`cosim.net`) — contention, airtime, the channel, and
  delivery of each decoded frame to the receivers' consumers at its arrival time.

A consumer is any callable ``consumer(frame, receiver_index, rx_time_s)``; the awareness layer
plugs its filters in there. Nothing outside the medium decides whether or when a frame arrives.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
import simpy
from numpy.typing import NDArray

from agents.sensing import SensorNoise, VehicleSensor
from agents.worlds.base import World
from cosim.config.scenario import Scenario
from cosim.engine.records import Sample, SampleRecorder
from cosim.engine.seeds import Purpose, Role, Streams
from cosim.engine.worlds import build_world
from cosim.net.frames import Frame, FrameLog, StationCounters
from cosim.net.ideal import IdealNetwork, IdealStation
from cosim.net.links import LinkStages, needs_link_stages
from cosim.net.medium import Medium
from cosim.net.station import Station

logger = logging.getLogger(__name__)

LOG_ALL_RECEIVERS_UP_TO = 16
"""Up to this many vehicles, every directed link gets a log row per frame, in range or not."""

Consumer = Callable[[Frame, int, float], None]


class Sender(Protocol):
    """A vehicle's radio interface: an EDCA station or an ideal link."""

    counters: StationCounters

    def send(self, size_bytes: int, payload: object = None) -> Frame | None:
        """Hand a frame to the radio now."""
        ...


class Simulation:
    """One run of a scenario: builds the world, the radio and the processes.

    Parameters
    ----------
    scenario : Scenario
        The validated scenario.
    world : World, optional
        Use this world instead of building one from ``scenario.mobility`` (e.g. a replayed
        trace, to measure the network alone).
    role : Role
        ``Role.TRAINING`` when the run produces training data (its own random streams).
    """

    def __init__(
        self, scenario: Scenario, world: World | None = None, role: Role = Role.RUN
    ) -> None:
        self.scenario = scenario
        self.streams = Streams(scenario.scenario.seed, role)
        self.env = simpy.Environment()
        self.world: World = world if world is not None else build_world(scenario)
        self.names = tuple(self.world.names)
        n = len(self.names)
        radio = scenario.radio
        path_loss, fading, reception = scenario.channel.models()
        self.path_loss = path_loss
        self.reception = reception
        self.log = FrameLog(log_out_of_range=n <= LOG_ALL_RECEIVERS_UP_TO)
        self.link_stages: LinkStages | None = None
        """Time-, id- and kinematics-aware channel stages, when the scenario uses any."""
        self.consumers: list[Consumer] = []
        self.stations: list[Sender] = (
            self._ideal_stations(n) if radio.ideal else self._edca_stations(n, fading, reception)
        )
        sensing = scenario.sensing
        noise = SensorNoise(
            position_std_m=sensing.position_noise_m,
            steering_std_rad=sensing.steering_noise_rad,
            power_std_w=sensing.power_noise_w,
            power_mode=sensing.power_mode,
        )
        self.sensors = [
            VehicleSensor(self.world, i, noise, self.streams.generator(Purpose.SENSOR, i))
            for i in range(n)
        ]
        self.samples = SampleRecorder(n)
        self.frame_bytes = scenario.traffic.frame_bytes
        self.period_s = 1.0 / scenario.traffic.sample_rate_hz
        self.sample_sink: Callable[[Sample], None] = self.send_observation
        """Where each new sample goes; by default its frame is handed to the MAC at once."""
        self.env.process(self._motion(scenario.mobility.motion_step_s))
        for i in range(n):
            phase_s = float(
                self.streams.generator(Purpose.SAMPLING_PHASE, i).uniform(0, self.period_s)
            )
            self.env.process(self._sampling(i, phase_s))

    def _edca_stations(self, n: int, fading: Any, reception: Any) -> list[Sender]:
        radio = self.scenario.radio
        link_rngs = self.streams.generators(Purpose.LINK_FADING, n)
        shadowing = self.scenario.channel.build("shadowing")
        if needs_link_stages(fading, shadowing):
            seed = self.streams.sequence(Purpose.LINK_STATE).generate_state(1, np.uint64)[0]
            stages = LinkStages(
                fading, shadowing, link_rngs, self.names, lambda: self.env.now,
                radio.frequency_hz, int(seed),
            )  # fmt: skip
            self.link_stages = stages
            stages.on_motion(self.world.positions_m(), self.world.states().speed_mps)
            fading = stages
        self.medium = Medium(
            self.env,
            self.world.positions_m,
            self.path_loss,
            fading,
            reception,
            freq_hz=radio.frequency_hz,
            tx_power_dbm=np.full(n, radio.tx_power_dbm),
            link_rngs=link_rngs,
            decision_rngs=self.streams.generators(Purpose.RX_DECISION, n),
            ed_threshold_dbm=radio.ed_threshold_dbm,
            cutoff_dbm=radio.cutoff_dbm,
            log=self.log,
            on_deliver=self._deliver,
        )
        return [
            Station(
                self.env,
                self.medium,
                i,
                radio.access_category,
                radio.data_rate_mbps,
                rng=self.streams.generator(Purpose.MAC_BACKOFF, i),
                queue_limit=radio.queue_limit,
            )
            for i in range(n)
        ]

    def _ideal_stations(self, n: int) -> list[Sender]:
        radio = self.scenario.radio
        network = IdealNetwork(
            self.env,
            self.world.positions_m,
            self.path_loss,
            radio.frequency_hz,
            radio.tx_power_dbm,
            self.log,
            self._deliver,
        )
        return [IdealStation(network, i, radio.data_rate_mbps) for i in range(n)]

    def send_observation(self, sample: Sample) -> None:
        """Hand a frame carrying ``sample`` to its vehicle's station."""
        self.stations[sample.vehicle].send(self.frame_bytes, sample)

    def add_consumer(self, consumer: Consumer) -> None:
        """Call ``consumer(frame, receiver, rx_time_s)`` for every delivered frame."""
        self.consumers.append(consumer)

    def _deliver(self, frame: Frame, receiver: int, rx_time_s: float) -> None:
        for consumer in self.consumers:
            consumer(frame, receiver, rx_time_s)

    def _motion(self, dt_s: float) -> Any:
        step = 0
        start_s = self.env.now
        while True:
            step += 1
            # absolute times, so float error does not accumulate over many steps
            yield self.env.timeout(start_s + step * dt_s - self.env.now)
            self.world.step(dt_s)
            if self.link_stages is not None:
                self.link_stages.on_motion(self.world.positions_m(), self.world.states().speed_mps)

    def _sampling(self, vehicle: int, phase_s: float) -> Any:
        sensor = self.sensors[vehicle]
        k = 0
        while True:
            due_s = phase_s + k * self.period_s
            yield self.env.timeout(max(0.0, due_s - self.env.now))
            state = self.world.state_of(vehicle)
            obs = sensor.sample(state)
            observation = np.array(obs[:4])
            sample = Sample(vehicle, k, self.env.now, observation, obs.abnormal)
            self.samples.append(sample, state)
            self.sample_sink(sample)
            k += 1

    def run(
        self, until_s: float | None = None, progress: Callable[[float], None] | None = None
    ) -> None:
        """Run to ``until_s`` (default: the scenario's duration).

        Parameters
        ----------
        until_s : float, optional
            Simulated end time (s).
        progress : callable, optional
            Called with the simulated time reached after each chunk (about 1 % of the run).
        """
        end_s = self.scenario.scenario.duration_s if until_s is None else until_s
        if progress is None:
            self.env.run(until=end_s)
            return
        chunks = 100
        for c in range(1, chunks + 1):
            target = end_s * c / chunks
            if target > self.env.now:
                self.env.run(until=target)
            progress(self.env.now)

    def mean_rx_power_dbm(self, distance_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Mean received power without fading at ``distance_m`` (dBm), for plots."""
        d = np.maximum(np.asarray(distance_m, dtype=float), 1e-3)
        gain = self.path_loss.gain_db(d, self.scenario.radio.frequency_hz)
        return self.scenario.radio.tx_power_dbm + np.asarray(gain, dtype=float)

    @property
    def sensitivity_dbm(self) -> float:
        """The reception model's sync threshold at the scenario's rate (dBm)."""
        return float(self.reception.sync_threshold_dbm(self.scenario.radio.data_rate_mbps))
