"""The discrete-event core: one SimPy environment drives motion, sensing and the radio.

Processes of a run (all in one :class:`simpy.Environment`, time in seconds):

- **motion** — steps the world's kinematics every ``mobility.motion_step_s``;
- **sampling**, one per vehicle — at ``traffic.sample_rate_hz`` with a random phase per vehicle
  (vehicles' clocks are not synchronised), records the vehicle's sensor sample, tells the sample
  subscribers and hands it to the content policy, which decides the frame
  (:mod:`cosim.engine.hooks`);
- the **medium** and **stations** (:mod:`cosim.net`) — contention, airtime, the channel, and
  delivery of each decoded frame to the delivery subscribers at its arrival time (none are
  scheduled while nobody subscribes).

Why this module is long: it wires every part of a run (world, medium and its stages, stations,
sensors, records, subscribers) in one place, so that the order of construction is visible.

Every extension point is in :mod:`cosim.engine.hooks`. Nothing outside the medium decides
whether or when a frame arrives.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np
import simpy
from numpy.typing import NDArray

from agents.periodic import PeriodicWorld
from agents.sensing import SensorNoise, VehicleSensor
from agents.worlds.base import World
from cosim.config.scenario import Scenario
from cosim.engine.hooks import (
    BoolArray,
    ChangingPopulation,
    ContentPolicy,
    DeliverySubscriber,
    FrameRequest,
    ObservationFrames,
    PopulationSubscriber,
    SampleSubscriber,
    TickSubscriber,
)
from cosim.engine.records import RecordSinks, Sample, SampleRecorder
from cosim.engine.seeds import Purpose, Role, Streams
from cosim.engine.worlds import build_world
from cosim.net.frames import Frame, FrameSubscriber, StationCounters
from cosim.net.ideal import IdealNetwork, IdealStation
from cosim.net.link_stages import LinkStages, needs_link_stages
from cosim.net.medium import Medium
from cosim.net.station import Station
from cosim.outputs.frame_log import FrameLog

logger = logging.getLogger(__name__)

LOG_ALL_RECEIVERS_UP_TO = 16
"""Up to this many vehicles, every directed link gets a log row per frame, in range or not."""


class Sender(Protocol):
    """A vehicle's radio interface: an EDCA station or an ideal link."""

    counters: StationCounters

    def send(
        self,
        size_bytes: int,
        payload: object = None,
        *,
        rate_mbps: float | None = None,
        tx_power_dbm: float | None = None,
    ) -> Frame | None:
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
    content_policy : ContentPolicy, optional
        Decides per sample whether a frame is sent and what it carries (default
        :class:`~cosim.engine.hooks.ObservationFrames`); attached at the end of construction.
    frame_subscribers : sequence of FrameSubscriber
        Told of every frame and its per-receiver outcomes, besides the run's frame log.
    records : RecordSinks, optional
        Where the frame and sample logs go (the run's files); default: kept in memory.
    """

    def __init__(
        self,
        scenario: Scenario,
        world: World | None = None,
        role: Role = Role.RUN,
        *,
        content_policy: ContentPolicy | None = None,
        frame_subscribers: Sequence[FrameSubscriber] = (),
        records: RecordSinks | None = None,
    ) -> None:
        self.scenario = scenario
        self.streams = Streams(scenario.scenario.seed, role)
        self.env = simpy.Environment()
        self.world: World = world if world is not None else build_world(scenario)
        self.names = tuple(self.world.names)
        n = len(self.names)
        if len(set(self.names)) != n:
            raise ValueError(f"vehicle ids must be unique (they key random streams): {self.names}")
        radio = scenario.radio
        path_loss, fading, reception = scenario.channel.models()
        self.path_loss = path_loss
        self.reception = reception
        log_all = n <= LOG_ALL_RECEIVERS_UP_TO
        self.log = (
            records.frame_log(log_all)
            if records is not None
            else FrameLog(wants_out_of_range=log_all)
        )
        self.frame_subscribers: tuple[FrameSubscriber, ...] = (self.log, *frame_subscribers)
        self._delivery_subscribers: list[DeliverySubscriber] = []
        self._sample_subscribers: list[SampleSubscriber] = []
        self._tick_subscribers: list[TickSubscriber] = []
        self._population_subscribers: list[PopulationSubscriber] = []
        self._keyed_by = list(self.names)  # the id each slot's per-vehicle streams are keyed by
        self.active: BoolArray = np.ones(n, dtype=np.bool_)
        """Which stations exist now (all, unless the world is a ChangingPopulation)."""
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
            VehicleSensor(self.world, i, noise, self.streams.generator(Purpose.SENSOR, name))
            for i, name in enumerate(self.names)
        ]
        self.samples = records.sample_log() if records is not None else SampleRecorder(n)
        self.frame_bytes = scenario.traffic.frame_bytes
        self.period_s = 1.0 / scenario.traffic.sample_rate_hz
        self._population: ChangingPopulation | None = (
            self.world if isinstance(self.world, ChangingPopulation) else None
        )
        if self._population is not None:
            self.active = np.array(self._population.active(), dtype=np.bool_)
            if not radio.ideal:
                self.medium.set_active(self.active)
        self.env.process(self._motion(scenario.mobility.motion_step_s))
        self.jitter_s = scenario.traffic.jitter_s
        # a vehicle's timing stream gives its phase, then its beacons' jitter
        self._timing = [self.streams.generator(Purpose.SAMPLING_PHASE, name) for name in self.names]
        self._phase_s = [float(t.uniform(0, self.period_s)) for t in self._timing]
        self._samplers = [self.env.process(self._sampling(i)) for i in range(n)]
        self.content_policy: ContentPolicy = (
            content_policy if content_policy is not None else ObservationFrames()
        )
        self.content_policy.attach(self)

    def _edca_stations(self, n: int, fading: Any, reception: Any) -> list[Sender]:
        radio = self.scenario.radio
        link_rngs = self.streams.generators(Purpose.LINK_FADING, self.names)
        shadowing = self.scenario.channel.build("shadowing")
        post = self.scenario.channel.build("post_reception")
        post_reception = None
        if needs_link_stages(fading, shadowing, post):
            key = self.streams.counter_key(Purpose.CHANNEL_STATE)
            stages = LinkStages(
                fading, shadowing, link_rngs, self.names, lambda: self.env.now,
                radio.frequency_hz, int(key[0]) | int(key[1]) << 64, post,
            )  # fmt: skip
            if stages.has_post_reception:
                post_reception = stages.post_reception_losses
            world = self.world
            stages.on_motion(world.positions_m(), world.states().speed_mps)
            self.subscribe_ticks(lambda _now_s: stages.on_motion(
                world.positions_m(), world.states().speed_mps
            ))  # fmt: skip
            self.subscribe_population(lambda *_: stages.set_vehicle_ids(tuple(world.names)))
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
            decision_rngs=self.streams.generators(Purpose.RX_DECISION, self.names),
            cca_threshold_dbm=radio.cca_threshold_dbm,
            ed_threshold_dbm=radio.ed_threshold_dbm,
            cca_time_s=radio.cca_time_s,
            rx_tx_turnaround_s=radio.rx_tx_turnaround_s,
            frame_capture_db=radio.frame_capture_db,
            cutoff_dbm=radio.cutoff_dbm,
            subscribers=self.frame_subscribers,
            on_deliver=self._deliver,
            wants_deliveries=lambda: bool(self._delivery_subscribers),
            period_x_m=self.world.period_x_m if isinstance(self.world, PeriodicWorld) else None,
            post_reception=post_reception,
        )
        return [
            Station(
                self.env,
                self.medium,
                i,
                radio.access_category,
                radio.data_rate_mbps,
                rng=self.streams.generator(Purpose.MAC_BACKOFF, self.names[i]),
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
            self.frame_subscribers,
            self._deliver,
        )
        return [IdealStation(network, i, radio.data_rate_mbps) for i in range(n)]

    @property
    def sampling_phase_s(self) -> tuple[float, ...]:
        """Vehicle i's beacon k is due at ``sampling_phase_s[i] + k · period_s`` (+ jitter) (s).

        A slot that a new vehicle takes gets that vehicle's own phase.
        """
        return tuple(self._phase_s)

    def transmit(self, vehicle: int, request: FrameRequest) -> Frame | None:
        """Hand the frame ``request`` describes to ``vehicle``'s radio now.

        Returns the queued frame, or ``None`` when the vehicle has left or its queue is full.
        """
        if not self.active[vehicle]:
            return None
        return self.stations[vehicle].send(
            request.size_bytes,
            request.payload,
            rate_mbps=request.rate_mbps,
            tx_power_dbm=request.tx_power_dbm,
        )

    def subscribe_samples(self, subscriber: SampleSubscriber) -> None:
        """Call ``subscriber(sample)`` for every sensor sample, before the content policy."""
        self._sample_subscribers.append(subscriber)

    def subscribe_deliveries(self, subscriber: DeliverySubscriber) -> None:
        """Call ``subscriber(frame, receiver, rx_time_s)`` for every decoded frame, on arrival."""
        self._delivery_subscribers.append(subscriber)

    def subscribe_ticks(self, subscriber: TickSubscriber) -> None:
        """Call ``subscriber(now_s)`` after every motion step."""
        self._tick_subscribers.append(subscriber)

    def subscribe_population(self, subscriber: PopulationSubscriber) -> None:
        """Call ``subscriber(active, entered, left, now_s)`` when vehicles enter or leave."""
        self._population_subscribers.append(subscriber)

    def _deliver(self, frame: Frame, receiver: int, rx_time_s: float) -> None:
        if not self.active[receiver]:
            return
        for subscriber in self._delivery_subscribers:
            subscriber(frame, receiver, rx_time_s)

    def _update_population(self, population: ChangingPopulation) -> None:
        active = np.array(population.active(), dtype=np.bool_)
        if np.array_equal(active, self.active):
            return
        entered = tuple(np.flatnonzero(active & ~self.active).tolist())
        left = tuple(np.flatnonzero(~active & self.active).tolist())
        self.active = active
        if isinstance(getattr(self, "medium", None), Medium):
            self.medium.set_active(active)
        if entered:
            self._rekey(entered)
        now = self.env.now
        for subscriber in self._population_subscribers:
            subscriber(active, entered, left, now)

    def _rekey(self, slots: tuple[int, ...]) -> None:
        """Key the sensor noise, sampling phase and MAC backoff of reused slots by new ids."""
        names = self.world.names
        for i in slots:
            vehicle_id = names[i]
            if vehicle_id == self._keyed_by[i]:
                continue
            self._keyed_by[i] = vehicle_id
            self.sensors[i].rekey(self.streams.generator(Purpose.SENSOR, vehicle_id))
            self._timing[i] = self.streams.generator(Purpose.SAMPLING_PHASE, vehicle_id)
            self._phase_s[i] = float(self._timing[i].uniform(0, self.period_s))
            self._samplers[i].interrupt()
            station = self.stations[i]
            if isinstance(station, Station):
                station.rekey(self.streams.generator(Purpose.MAC_BACKOFF, vehicle_id))

    def _motion(self, dt_s: float) -> Any:
        step = 0
        start_s = self.env.now
        while True:
            step += 1
            # absolute times, so float error does not accumulate over many steps
            yield self.env.timeout(start_s + step * dt_s - self.env.now)
            self.world.step(dt_s)
            if self._population is not None:
                self._update_population(self._population)
            for subscriber in self._tick_subscribers:
                subscriber(self.env.now)

    def _sampling(self, vehicle: int) -> Any:
        """Sample and send beacon k of ``vehicle`` at phase + k·period + U(0, jitter).

        The jitter (``traffic.jitter_s``), drawn from the vehicle's timing stream after its
        phase, keeps two vehicles with close phases from colliding on every beacon of the run.
        A slot re-keyed for a new vehicle is interrupted and replays the new vehicle's grid
        from k = 0 (drawing the same jitters) up to the first beacon not before now, so the
        vehicle samples as it would have in a slot of its own.
        """
        sensor = self.sensors[vehicle]
        jitter_s = self.jitter_s
        k = 0
        catching_up = False
        while True:
            due_s = self._phase_s[vehicle] + k * self.period_s
            if jitter_s > 0.0:
                due_s += float(self._timing[vehicle].uniform(0.0, jitter_s))
            if catching_up and due_s < self.env.now:
                k += 1
                continue
            catching_up = False
            try:
                yield self.env.timeout(max(0.0, due_s - self.env.now))
            except simpy.Interrupt:
                k, catching_up = 0, True
                continue
            k += 1
            if not self.active[vehicle]:
                continue
            state = self.world.state_of(vehicle)
            obs = sensor.sample(state)
            observation = np.array(obs[:4])
            sample = Sample(vehicle, k - 1, self.env.now, observation, obs.abnormal)
            self.samples.append(sample, state)
            for subscriber in self._sample_subscribers:
                subscriber(sample)
            self.content_policy.on_sample(sample)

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

    def channel_busy(self) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """CBR per station and 100 ms window (N, K) and carrier-sense busy time (s, shape (N,))
        up to now; ``None`` for the ideal link (no medium)."""
        medium = getattr(self, "medium", None)
        if not isinstance(medium, Medium):
            return None
        return medium.cbr.ratios(self.env.now), medium.busy_time_s()

    @property
    def sensitivity_dbm(self) -> float:
        """The reception model's sensitivity at the scenario's rate (dBm)."""
        return float(self.reception.rate_sensitivity_dbm(self.scenario.radio.data_rate_mbps))
