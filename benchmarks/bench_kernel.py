"""The network part alone: emergency_stop with motion replayed from a recorded trace.

    python benchmarks/bench_kernel.py [--repeat 5] [--markdown docs/perf/kernel.md]

The emergency-stop world is recorded once at 10 Hz and replayed (TraceWorld, stepped at 10 Hz)
in three runs, with the scenario's radio and channel (18 Mbps, Friis, Rician K = 3, threshold):

- **network alone**: the replayed positions drive the 802.11p stations and the medium directly;
  each vehicle beacons a 74 B frame at 10 Hz from a random phase, every decoded frame goes to a
  consumer at its arrival time; no sensing. This is the network part the target is about.
- **kernel, replayed motion**: :class:`cosim.engine.kernel.Simulation` with the replayed world and
  awareness off, so sensing, the sample recorder and the frame log come on top.
- **events and channel calls only**: the same events per frame (beacon, access after AIFS, end
  of airtime, delivery, motion tick), the replayed positions, the sender's distances, one
  ``path_loss.gain_db``, its fading row and one ``reception.decide``, as this design does them
  (each frame's links computed when it starts); no MAC state, carrier sense, overlap
  book-keeping or log. What the network-alone run spends above it is the MAC and the medium.

Side by side, in the same process: a bare SimPy loop doing the same number of events (one
process yielding timeouts), the least any SimPy model pays per event; and the cost of single
calls: one ``reception.decide``, one ``path_loss.gain_db`` on the sender's distances, one
frame through a station's MAC on an always-idle medium, and one timer like the MAC's.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import cast

import numpy as np
import simpy
from call_cost import bare_loop_s, best_mean_call_s, decide_call_s
from numpy.typing import NDArray

from agents.worlds import TraceWorld, build_world, record_trace
from cosim.config.mobility_checks import world_config
from cosim.config.scenario import Scenario, load_scenario
from cosim.engine.kernel import Simulation
from cosim.engine.seeds import Purpose, Role, Streams
from cosim.net.edca import access_category
from cosim.net.frames import Frame
from cosim.net.links import FadingDraws
from cosim.net.medium import CarrierSense, Medium
from cosim.net.phy import SPEED_OF_LIGHT_MPS, airtime_s
from cosim.net.station import Station
from cosim.outputs.frame_log import FrameLog

ROOT = Path(__file__).resolve().parents[1]
FloatArray = NDArray[np.float64]
FLOOR = "events and channel calls only"
OVERRIDES = ["awareness.enabled=false", "mobility.motion_step_s=0.1"]


def events_processed(env: simpy.Environment) -> int:
    """Events scheduled so far (SimPy numbers every scheduled event)."""
    return next(env._eid)  # benchmark-only peek at SimPy's event counter


def replay_run(trace_world: TraceWorld) -> tuple[float, int, float]:
    """(wall s, events, simulated s) of one replayed emergency-stop run."""
    scenario = load_scenario(ROOT / "scenarios" / "emergency_stop.toml", OVERRIDES)
    start = time.perf_counter()
    sim = Simulation(scenario, world=trace_world)
    sim.run()
    wall = time.perf_counter() - start
    return wall, events_processed(sim.env), scenario.scenario.duration_s


def beacon_phases_s(streams: Streams, names: tuple[str, ...], period_s: float) -> list[float]:
    """Each vehicle's first beacon time (s), uniform in one period, from its own stream."""
    return [
        float(streams.generator(Purpose.SAMPLING_PHASE, name).uniform(0.0, period_s))
        for name in names
    ]


def run_replayed(
    env: simpy.Environment,
    trace_world: TraceWorld,
    scenario: Scenario,
    start_s: float,
    delivered: list[int],
) -> tuple[float, int, float]:
    """Add the motion tick, run to the scenario's end; (wall s since ``start_s``, events, sim s).

    Raises if nothing was delivered (the run would not be measuring the network).
    """

    def motion(dt_s: float) -> simpy.events.ProcessGenerator:
        while True:
            yield env.timeout(dt_s)
            trace_world.step(dt_s)

    env.process(motion(scenario.mobility.motion_step_s))
    env.run(until=scenario.scenario.duration_s)
    wall = time.perf_counter() - start_s
    if delivered[0] == 0:
        raise RuntimeError("no frame was delivered: the benchmark is not measuring the network")
    return wall, events_processed(env), scenario.scenario.duration_s


def network_run(trace_world: TraceWorld, scenario: Scenario) -> tuple[float, int, float]:
    """(wall s, events, simulated s) of the stations and medium alone on replayed positions."""
    start = time.perf_counter()
    env = simpy.Environment()
    radio = scenario.radio
    names = tuple(trace_world.names)
    n = len(names)
    streams = Streams(scenario.scenario.seed, Role.RUN)
    path_loss, fading, reception = scenario.channel.models()
    delivered = [0]

    def consume(frame: Frame, receiver: int, rx_time_s: float) -> None:
        delivered[0] += 1

    medium = Medium(
        env,
        trace_world.positions_m,
        path_loss,
        fading,
        reception,
        freq_hz=radio.frequency_hz,
        tx_power_dbm=np.full(n, radio.tx_power_dbm),
        link_rngs=streams.generators(Purpose.LINK_FADING, names),
        decision_rngs=streams.generators(Purpose.RX_DECISION, names),
        cca_threshold_dbm=radio.cca_threshold_dbm,
        ed_threshold_dbm=radio.ed_threshold_dbm,
        cca_time_s=radio.cca_time_s,
        rx_tx_turnaround_s=radio.rx_tx_turnaround_s,
        cutoff_dbm=radio.cutoff_dbm,
        subscribers=(FrameLog(wants_out_of_range=True),),
        on_deliver=consume,
    )
    period_s = 1.0 / scenario.traffic.sample_rate_hz
    frame_bytes = scenario.traffic.frame_bytes

    def beacon(station: Station, phase_s: float) -> simpy.events.ProcessGenerator:
        yield env.timeout(phase_s)
        while True:
            station.send(frame_bytes, None)
            yield env.timeout(period_s)

    for i, phase_s in enumerate(beacon_phases_s(streams, names, period_s)):
        station = Station(
            env,
            medium,
            i,
            radio.access_category,
            radio.data_rate_mbps,
            rng=streams.generator(Purpose.MAC_BACKOFF, names[i]),
            queue_limit=radio.queue_limit,
        )
        env.process(beacon(station, phase_s))
    return run_replayed(env, trace_world, scenario, start, delivered)


def floor_run(trace_world: TraceWorld, scenario: Scenario) -> tuple[float, int, float]:
    """(wall s, events, simulated s) of the events and channel calls alone, per frame.

    Written for two vehicles: each frame has one receiver, so at most one delivery event.
    """
    if len(trace_world.names) != 2:
        raise ValueError("the events-and-channel-calls run is written for two vehicles")
    start = time.perf_counter()
    env = simpy.Environment()
    radio = scenario.radio
    names = tuple(trace_world.names)
    n = len(names)
    streams = Streams(scenario.scenario.seed, Role.RUN)
    path_loss, fading, reception = scenario.channel.models()
    fading_rows = FadingDraws(fading, streams.generators(Purpose.LINK_FADING, names), n)
    decision_rngs = streams.generators(Purpose.RX_DECISION, names)
    others = [np.array([j for j in range(n) if j != i]) for i in range(n)]
    no_interference = np.zeros(n - 1)
    rate_mbps, frame_bytes = radio.data_rate_mbps, scenario.traffic.frame_bytes
    airtime = airtime_s(frame_bytes, rate_mbps)
    aifs_s = access_category(radio.access_category).aifs_s
    period_s = 1.0 / scenario.traffic.sample_rate_hz
    delivered = [0]

    def deliver(event: simpy.Event) -> None:
        delivered[0] += 1

    def end(event: simpy.Event) -> None:
        sender, rx_dbm, delay_s = cast(tuple[int, FloatArray, FloatArray], event.value)
        outcome = reception.decide(
            rx_dbm, no_interference, rate_mbps, frame_bytes, decision_rngs[sender]
        )
        if np.count_nonzero(outcome.decoded):
            env.timeout(float(delay_s[0]), value=sender).callbacks.append(deliver)

    def access(event: simpy.Event) -> None:
        sender = cast(int, event.value)
        pos = trace_world.positions_m()
        delta = pos - pos[sender]
        dist = np.sqrt(np.einsum("ij,ij->i", delta, delta))
        mean_dbm = path_loss.gain_db(np.maximum(dist, 1.0), radio.frequency_hz)
        _, fade_db = fading_rows.next_row(sender)
        cand = others[sender]
        rx_dbm = (mean_dbm + radio.tx_power_dbm + fade_db)[cand]
        timeout = env.timeout(airtime, value=(sender, rx_dbm, dist[cand] / SPEED_OF_LIGHT_MPS))
        timeout.callbacks.append(end)

    def beacon(sender: int, phase_s: float) -> simpy.events.ProcessGenerator:
        yield env.timeout(phase_s)
        while True:
            env.timeout(aifs_s, value=sender).callbacks.append(access)
            yield env.timeout(period_s)

    for i, phase_s in enumerate(beacon_phases_s(streams, names, period_s)):
        env.process(beacon(i, phase_s))
    return run_replayed(env, trace_world, scenario, start, delivered)


class _IdleMedium:
    """Just enough of a medium for one station: always idle, frames vanish on start."""

    n_stations = 1
    active = np.ones(1, dtype=bool)

    def __init__(self, env: simpy.Environment) -> None:
        self.env = env
        self._next_id = 0

    def attach(self, station: object) -> None:
        pass

    def airtime_s(self, size_bytes: int, rate_mbps: float) -> float:
        return airtime_s(size_bytes, rate_mbps)

    def new_frame(
        self,
        sender: int,
        size_bytes: int,
        rate_mbps: float,
        payload: object,
        tx_power_dbm: float | None = None,
    ) -> Frame:
        self._next_id += 1
        return Frame(self._next_id, sender, size_bytes, rate_mbps, payload, self.env.now)

    def record_drop(self, frame: Frame) -> None:
        pass

    def set_contending(self, index: int, contending: bool) -> None:
        pass

    def is_busy(self, index: int) -> bool:
        return False

    def carrier_sense(self, index: int) -> CarrierSense:
        return CarrierSense(False, 0.0, 0.0, -math.inf)

    def start_transmission(self, frame: Frame) -> None:
        pass


def mac_frame_s(scenario: Scenario, repeats: int = 7, frames: int = 20_000) -> float:
    """Best mean time (s) of one frame through a station's MAC on an idle medium, no events run.

    Per frame: ``send`` (which creates the access timer), the timer's callback and
    ``on_tx_end``. Raises if any frame took another path (dropped, or never transmitted).
    """
    env = simpy.Environment()
    radio = scenario.radio
    station = Station(
        env,
        _IdleMedium(env),  # type: ignore[arg-type]  # duck-typed stand-in, benchmark only
        0,
        radio.access_category,
        radio.data_rate_mbps,
        rng=np.random.default_rng(0),
    )
    timer = env.event()
    frame_bytes = scenario.traffic.frame_bytes

    def one_frame() -> None:
        station.send(frame_bytes, None)
        timer._value = station._generation  # the value a live access timer would carry
        station._on_timer(timer)
        station.on_tx_end(env.now)

    # the timers are never run: drop them after each repeat
    best = best_mean_call_s(one_frame, repeats, frames, after_repeat=env._queue.clear)
    counters = station.counters
    if counters.transmitted != repeats * frames or counters.dropped:
        raise RuntimeError(
            f"MAC timing took another path: {counters.transmitted} of {repeats * frames} frames "
            f"transmitted, {counters.dropped} dropped"
        )
    return best


def timer_s() -> float:
    """Best mean time (s) of creating one timeout with one callback, as the MAC's access timer."""
    env = simpy.Environment()

    def callback(event: simpy.Event) -> None:
        pass

    def one_timer() -> None:
        env.timeout(1e-4, value=0).callbacks.append(callback)

    return best_mean_call_s(one_timer, after_repeat=env._queue.clear)  # never run


def gain_db_call_s(scenario: Scenario) -> float:
    """Best mean time (s) of one ``path_loss.gain_db`` on a sender's two distances."""
    path_loss = scenario.channel.models()[0]
    distance_m = np.array([1.0, 12.5])
    freq_hz = scenario.radio.frequency_hz
    return best_mean_call_s(lambda: path_loss.gain_db(distance_m, freq_hz))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--markdown", type=Path)
    args = parser.parse_args()
    if args.repeat < 1:
        raise SystemExit("--repeat must be at least 1")
    scenario = load_scenario(ROOT / "scenarios" / "emergency_stop.toml", OVERRIDES)
    world = build_world(world_config(scenario.mobility))
    lap_m = world.track.length_m  # type: ignore[attr-defined]
    trace = record_trace(world, 0.02, int(scenario.scenario.duration_s / 0.02) + 50, record_every=5)
    rows = []
    frames = scenario.scenario.duration_s * scenario.traffic.sample_rate_hz * len(trace.names)
    per_frame_us: dict[str, float] = {}
    bare_frame_us: dict[str, float] = {}
    event_counts: dict[str, int] = {}
    for label, run in (
        ("network alone", lambda: network_run(TraceWorld(trace, arc_period_m=lap_m), scenario)),
        ("kernel, replayed motion", lambda: replay_run(TraceWorld(trace, arc_period_m=lap_m))),
        (FLOOR, lambda: floor_run(TraceWorld(trace, arc_period_m=lap_m), scenario)),
    ):
        results = [run() for _ in range(args.repeat)]
        wall, events, sim_s = min(results)
        bare = min(bare_loop_s(events) for _ in range(args.repeat))
        per_event = wall / events * 1e6
        bare_per_event = bare / events * 1e6
        per_frame_us[label] = wall / frames * 1e6
        bare_frame_us[label] = bare / frames * 1e6
        event_counts[label] = events
        rows.append(
            f"| {label} | {sim_s:g} | {wall:.3f} | {sim_s / wall:,.0f} | {events} | "
            f"{per_event:.2f} | {bare_per_event:.2f} | {per_event / bare_per_event:.1f} |"
        )
    if event_counts[FLOOR] != event_counts["network alone"]:
        raise RuntimeError(
            f"the {FLOOR} run made {event_counts[FLOOR]} events, the network alone "
            f"{event_counts['network alone']}: they no longer compare frame for frame"
        )
    reception = scenario.channel.models()[2]
    rate_mbps, frame_bytes = scenario.radio.data_rate_mbps, scenario.traffic.frame_bytes
    decide_us = decide_call_s(reception, rate_mbps, frame_bytes) * 1e6
    gain_us = gain_db_call_s(scenario) * 1e6
    mac_us = mac_frame_s(scenario) * 1e6
    timer_us = timer_s() * 1e6
    bare_us = bare_frame_us["network alone"]
    real_time_us = 1e6 / (2000 * scenario.traffic.sample_rate_hz * len(trace.names))
    lines = [
        "## Network part alone, emergency stop replayed (`benchmarks/bench_kernel.py`)",
        "",
        "emergency_stop (2 vehicles, 10 Hz frames of 74 B, 18 Mbps, Friis + Rician K = 3,",
        "threshold reception), motion replayed from a 10 Hz trace. *Network alone*: stations and",
        "medium on the replayed positions, beacons at 10 Hz, decoded frames to a consumer; the",
        "target (≥ 2000× real time, per-event cost ≤ 3× bare SimPy) is about this row. *Kernel*:",
        "the whole `Simulation` with the replayed world, awareness off (sensing and the sample",
        f"recorder on top). *{FLOOR.capitalize()}*: the same events, positions and channel calls",
        "per frame as this design makes them (each frame's links computed when it starts) and",
        "nothing else: no MAC state, carrier sense, overlap book-keeping or log. Wall time",
        f"includes building the run; best of {args.repeat}; the bare SimPy loop (same number of",
        "events) is measured in the same process.",
        "",
        "| run | simulated (s) | wall (s) | × real time | events | µs per event "
        "| bare SimPy µs per event | ratio |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        f"Per frame ({frames:.0f} frames): the bare SimPy loop spends {bare_us:.1f} µs, so a ratio",
        f"of 3 allows {3 * bare_us:.1f} µs for everything the network does; 2000× real time",
        f"allows {real_time_us:.1f} µs. The network-alone run spends "
        f"{per_frame_us['network alone']:.1f} µs, the {FLOOR} run",
        f"{per_frame_us[FLOOR]:.1f} µs. Single calls, measured in this process: one",
        f"`reception.decide` for the frame's single receiver {decide_us:.1f} µs (threshold model,",
        f"no overlap); one `path_loss.gain_db` on the sender's two distances {gain_us:.1f} µs;",
        "one frame through a station's MAC on an always-idle medium (send, access timer, tx end)",
        f"{mac_us:.1f} µs, of which creating the access timer (which the {FLOOR} run also",
        f"does) is {timer_us:.1f} µs.",
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.markdown:
        args.markdown.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
