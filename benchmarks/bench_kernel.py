"""The kernel's network part alone: emergency_stop with motion replayed from a recorded trace.

    python benchmarks/bench_kernel.py [--repeat 5] [--markdown docs/perf/kernel.md]

The emergency-stop world is recorded once at 10 Hz; the run then replays it (TraceWorld, stepped
at 10 Hz) with awareness off, so the cost is sampling, 802.11p access, the channel and the
frame log. Side by side, in the same process: a bare SimPy loop doing the same number of events
(one process yielding timeouts), which is the floor any SimPy model pays per event.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import simpy

from agents.worlds import TraceWorld, build_world, record_trace
from cosim.kernel import Simulation
from cosim.scenario import load_scenario
from cosim.worlds import world_config

ROOT = Path(__file__).resolve().parents[1]
OVERRIDES = ["awareness.enabled=false", "mobility.motion_step_s=0.1"]


def events_processed(env: simpy.Environment) -> int:
    """Events scheduled so far (SimPy numbers every scheduled event)."""
    return next(env._eid)  # type: ignore[attr-defined]  # benchmark-only peek


def replay_run(trace_world: TraceWorld) -> tuple[float, int, float]:
    """(wall s, events, simulated s) of one replayed emergency-stop run."""
    scenario = load_scenario(ROOT / "scenarios" / "emergency_stop.toml", OVERRIDES)
    start = time.perf_counter()
    sim = Simulation(scenario, world=trace_world)
    sim.run()
    wall = time.perf_counter() - start
    return wall, events_processed(sim.env), scenario.scenario.duration_s


def bare_loop_s(n_events: int) -> float:
    """Wall time of a bare SimPy process yielding ``n_events`` timeouts."""
    env = simpy.Environment()

    def loop() -> simpy.events.ProcessGenerator:
        for _ in range(n_events):
            yield env.timeout(1e-3)

    env.process(loop())
    start = time.perf_counter()
    env.run()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--markdown", type=Path)
    args = parser.parse_args()
    scenario = load_scenario(ROOT / "scenarios" / "emergency_stop.toml", OVERRIDES)
    world = build_world(world_config(scenario.mobility))
    lap_m = world.track.length_m  # type: ignore[attr-defined]
    trace = record_trace(world, 0.02, int(scenario.scenario.duration_s / 0.02) + 50, record_every=5)
    best: tuple[float, int, float] | None = None
    bare = float("inf")
    for _ in range(args.repeat):
        result = replay_run(TraceWorld(trace, arc_period_m=lap_m))
        if best is None or result[0] < best[0]:
            best = result
        bare = min(bare, bare_loop_s(result[1]))
    if best is None:
        raise SystemExit("--repeat must be at least 1")
    wall, events, sim_s = best
    per_event = wall / events * 1e6
    bare_per_event = bare / events * 1e6
    lines = [
        "## Kernel, network part alone (`benchmarks/bench_kernel.py`)",
        "",
        "emergency_stop (2 vehicles, 10 Hz samples in frames of 74 B, 18 Mbps, Friis + Rician",
        "K = 3, threshold reception), motion replayed from a 10 Hz trace, awareness off; best of",
        f"{args.repeat}; the bare SimPy loop is measured in the same process.",
        "",
        "| simulated (s) | wall (s) | × real time | events | µs per event "
        "| bare SimPy µs per event | ratio | target |",
        "|---|---|---|---|---|---|---|---|",
        f"| {sim_s:g} | {wall:.3f} | {sim_s / wall:,.0f} | {events} | {per_event:.2f} | "
        f"{bare_per_event:.2f} | {per_event / bare_per_event:.1f} | ≥ 2000× real time; ratio ≤ 3 |",
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.markdown:
        args.markdown.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
