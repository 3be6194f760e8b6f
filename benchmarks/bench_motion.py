"""Cost of vehicle motion per integration step, against a bare highway-env loop on the same carts.

Run from the repository root::

    python benchmarks/bench_motion.py [--repeats 3] [--output docs/perf/motion.md]

Prints a Markdown section (and writes it to ``--output`` if given). Every figure is the best of
``--repeats`` runs, measured side by side in one process with ``time.perf_counter``.
"""

from __future__ import annotations

import argparse
import platform
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.kinematics import Vehicle

from agents.sensing import SensorNoise, VehicleSensor
from agents.worlds import (
    TraceWorld,
    TrackWorld,
    TrackWorldConfig,
    emergency_stop_config,
    record_trace,
)

DT_S = 0.02  # 50 Hz


def best_of(repeats: int, run: Callable[[], float]) -> float:
    """Smallest of ``repeats`` timings (s) returned by ``run``."""
    return min(run() for _ in range(repeats))


def time_world(config: TrackWorldConfig, n_steps: int) -> float:
    world = TrackWorld(config)
    start = time.perf_counter()
    for _ in range(n_steps):
        world.step(DT_S)
    return time.perf_counter() - start


def time_bare_highway(config: TrackWorldConfig, n_steps: int) -> float:
    """highway-env ``Vehicle.step`` with a fixed action on the same carts (no control at all)."""
    world = TrackWorld(config)
    bare = []
    for cart in world.carts:
        v = Vehicle(world.track.road, cart.position.copy(), cart.heading, cart.speed)
        v.LENGTH = cart.LENGTH
        v.act({"steering": 0.0, "acceleration": 0.0})
        bare.append(v)
    start = time.perf_counter()
    for _ in range(n_steps):
        for v in bare:
            v.step(DT_S)
    return time.perf_counter() - start


def time_highway_idm(config: TrackWorldConfig, n_steps: int) -> float:
    """highway-env's own IDMVehicle platoon: ``road.act(); road.step(dt)``, with collisions."""
    world = TrackWorld(config)
    road = world.track.road
    road.vehicles = []
    for cart in world.carts:
        v = IDMVehicle(
            road,
            cart.position.copy(),
            cart.heading,
            cart.speed,
            target_speed=config.cruise_speed_mps,
            enable_lane_change=False,
        )
        v.LENGTH = cart.LENGTH
        road.vehicles.append(v)
    start = time.perf_counter()
    for _ in range(n_steps):
        road.act()
        road.step(DT_S)
    return time.perf_counter() - start


def time_calls(call: Callable[[], object], n_calls: int) -> float:
    start = time.perf_counter()
    for _ in range(n_calls):
        call()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--output", type=Path, default=None)
    args = parser.parse_args()
    r = args.repeats

    lines = [
        "## Vehicle motion (agents/)",
        "",
        f"Best of {r}; "
        f"Python {platform.python_version()}, NumPy {np.__version__}. "
        "Integration step 50 Hz (dt = 0.02 s).",
        "",
    ]

    emergency_steps = 10_000  # 200 s simulated
    total = best_of(r, lambda: time_world(emergency_stop_config(), emergency_steps))
    lines += [
        f"**Whole emergency-stop run** (2 vehicles, loop, 10 000 steps = 200 s simulated): "
        f"{total:.2f} s wall ({total / emergency_steps * 1e6:.0f} µs per step, "
        f"{200.0 / total:.0f}× real time).",
        "",
    ]

    lines += [
        "| vehicles | track | ours: µs/step | µs/vehicle-step | bare highway-env "
        "`Vehicle.step`: µs/step | highway-env IDMVehicle platoon: µs/step | ours / bare |",
        "|---:|---|---:|---:|---:|---:|---:|",
    ]
    cases = [(2, "loop"), (10, "loop"), (50, "straight")]
    for n, geometry in cases:
        config = TrackWorldConfig(n_vehicles=n, geometry=geometry)
        steps = max(500, 20_000 // n)
        ours = best_of(r, partial(time_world, config, steps)) / steps * 1e6
        bare = best_of(r, partial(time_bare_highway, config, steps)) / steps * 1e6
        idm = best_of(r, partial(time_highway_idm, config, steps // 4)) / (steps // 4) * 1e6
        lines.append(
            f"| {n} | {geometry} | {ours:.0f} | {ours / n:.1f} | {bare:.0f} | "
            f"{idm:.0f} | {ours / bare:.2f} |"
        )
    lines.append("")

    world = TrackWorld(emergency_stop_config())
    for _ in range(100):
        world.step(DT_S)
    sensor = VehicleSensor(world, 0, SensorNoise(), np.random.default_rng(0))
    n_calls = 20_000

    def step_only() -> None:
        world.step(DT_S)

    def step_and_states() -> None:
        world.step(DT_S)
        world.states()

    trace = record_trace(TrackWorld(emergency_stop_config()), DT_S, 5000, record_every=5)
    replay = TraceWorld(trace, arc_period_m=world.track.length_m)
    per_call = {
        "`TrackWorld.positions_m()` (2 vehicles)": best_of(
            r, lambda: time_calls(world.positions_m, n_calls)
        ),
        "`TrackWorld.state_of(i)`": best_of(
            r, lambda: time_calls(lambda: world.state_of(0), n_calls)
        ),
        "`TrackWorld.step()` (2 vehicles)": best_of(
            r, lambda: time_calls(step_only, n_calls // 4) * 4
        ),
        "`TrackWorld.step()` then `states()`": best_of(
            r, lambda: time_calls(step_and_states, n_calls // 4) * 4
        ),
        "`VehicleSensor.sample()`": best_of(r, lambda: time_calls(sensor.sample, n_calls)),
        # (replay steps of 1 µs keep every call inside the trace; cost does not depend on dt)
        "`TraceWorld.step()` then `positions_m()` (2 vehicles)": best_of(
            r, lambda: time_calls(lambda: (replay.step(1e-6), replay.positions_m()), n_calls)
        ),
        "`TraceWorld.step()` then `states()` (2 vehicles)": best_of(
            r, lambda: time_calls(lambda: (replay.step(1e-6), replay.states()), n_calls)
        ),
    }
    lines += ["| call | µs per call |", "|---|---:|"]
    lines += [f"| {name} | {t / n_calls * 1e6:.1f} |" for name, t in per_call.items()]
    lines += [
        "",
        "`states()` builds fresh arrays once per step (cached until the next step); "
        "bare highway-env steps a fixed action (no controllers) but runs its global "
        "closest-lane search in every step; the "
        "IDMVehicle row is highway-env's own control (IDM + lane keeping + neighbour "
        "search with connected lanes) and collision checks. Ours is cheaper than the bare "
        "loop on the 8-lane loop because arc tracking from the previous segment replaces "
        "that search; on the 1-lane road the search is one lane and ours pays for its "
        "controllers.",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    if args.output is not None:
        args.output.write_text(text)


if __name__ == "__main__":
    main()
