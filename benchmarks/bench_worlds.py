"""SUMO traffic against the same vehicles replayed from a trace: mobility cost and whole runs.

    python benchmarks/bench_worlds.py [--seconds 60] [--run-seconds 5] \
        [--markdown docs/perf/worlds.md]

A 5 km, four-lane highway (netconvert) is filled at t ≈ 1 s with 300 cars at random free
positions, then fed by a flow of 1.8 cars/s, so about 300 vehicles are present throughout.
Steps of 0.1 s, SUMO's and the kernel's.

- **mobility alone**: :class:`SumoWorld` stepped ``--seconds`` of simulated time (libsumo, one
  subscription of position, speed, angle, acceleration and length per vehicle), then a
  :class:`LogWorld` replaying the states recorded from that same SUMO run (every step, every
  vehicle, all sensor columns), stepped over the same instants.
- **whole run**: the co-simulation (802.11p EDCA, 74 B frames at 10 Hz per vehicle, Friis,
  Rician K = 3, threshold reception, awareness off) for ``--run-seconds`` on each world.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from agents.worlds.log_world import LogWorld
from agents.worlds.sumo_world import SumoWorld, SumoWorldConfig, build_network
from agents.worlds.trace_csv import read_trace_csv, write_trace_csv
from cosim.config.scenario import validate_table
from cosim.engine.kernel import Simulation
from cosim.engine.worlds import close_world, sumo_seed

NODES = '<nodes><node id="w" x="0" y="0"/><node id="e" x="5000" y="0"/></nodes>'
EDGES = '<edges><edge id="hw" from="w" to="e" numLanes="4" speed="33.33"/></edges>'
ROUTES = """<routes>
  <vType id="car" length="4.5" sigma="0.5"/>
  <route id="r" edges="hw"/>
  <flow id="fill" type="car" route="r" begin="0" end="1" number="300"
        departPos="random_free" departLane="random" departSpeed="desired"/>
  <flow id="feed" type="car" route="r" begin="1" end="100000" vehsPerHour="6480"
        departLane="random" departSpeed="desired"/>
</routes>"""
STEP_S = 0.1
SLOTS = 420


def write_inputs(tmp: Path) -> dict[str, Path]:
    files = {"nodes": tmp / "hw.nod.xml", "edges": tmp / "hw.edg.xml", "routes": tmp / "hw.rou.xml"}
    files["nodes"].write_text(NODES)
    files["edges"].write_text(EDGES)
    files["routes"].write_text(ROUTES)
    files["net"] = tmp / "hw.net.xml"
    build_network(files["nodes"], files["edges"], files["net"])
    return files


def scenario_table(files: dict[str, Path], trace: Path | None, seconds: float) -> dict:
    """The whole run's scenario: SUMO, or (``trace``) the same vehicles replayed."""
    mobility: dict = {
        "kind": "sumo",
        "motion_step_s": STEP_S,
        "sumo": {
            "net_file": str(files["net"]),
            "route_file": str(files["routes"]),
            "max_vehicles": SLOTS,
        },
    }
    if trace is not None:
        mobility = {"kind": "trace", "motion_step_s": STEP_S, "trace": {"path": str(trace)}}
    return {
        "scenario": {"seed": 1, "duration_s": seconds},
        "radio": {"data_rate_mbps": 6},
        "channel": {"path_loss": "friis", "fading": "rician", "k_factor": 3.0},
        "mobility": mobility,
    }


def mobility_alone(files: dict[str, Path], seconds: float, trace: Path) -> dict[str, float]:
    # the seed the whole SUMO run below gets, so that the trace holds the same vehicles
    seed = sumo_seed(validate_table(scenario_table(files, None, seconds), "sumo"))
    world = SumoWorld(
        SumoWorldConfig(
            route_file=files["routes"], net_file=files["net"], seed=seed, max_vehicles=SLOTS
        )
    )
    steps = round(seconds / STEP_S)
    rows: dict[str, list] = {k: [] for k in ("t", "v", "x", "y", "h", "s", "a", "d")}
    present = []
    wall = 0.0
    try:
        for k in range(steps + 1):
            if k:
                start = time.perf_counter()
                world.step(STEP_S)
                wall += time.perf_counter() - start
            st = world.states()
            ids = world.vehicle_ids()
            present.append(len(ids))
            for vid, slot in ids.items():
                for key, col in zip(
                    "xyhsad",
                    (st.x_m, st.y_m, st.heading_rad, st.speed_mps, st.accel_mps2, st.steering_rad),
                    strict=True,
                ):
                    rows[key].append(col[slot])
                rows["t"].append(round(k * STEP_S, 9))
                rows["v"].append(vid)
    finally:
        world.close()
    write_trace_csv(
        trace,
        np.array(rows["t"]),
        rows["v"],
        {
            "x_m": np.array(rows["x"]),
            "y_m": np.array(rows["y"]),
            "heading_rad": np.array(rows["h"]),
            "speed_mps": np.array(rows["s"]),
            "accel_mps2": np.array(rows["a"]),
            "steering_rad": np.array(rows["d"]),
        },
    )
    logs = read_trace_csv(trace)
    replay = LogWorld(logs)
    start = time.perf_counter()
    for _ in range(steps):
        replay.step(STEP_S)
    replay_wall = time.perf_counter() - start
    return {
        "vehicles_mean": float(np.mean(present)),
        "vehicles_max": float(np.max(present)),
        "distinct": float(len(logs)),
        "sumo_ms_per_step": 1e3 * wall / steps,
        "sumo_ms_per_sim_s": 1e3 * wall / seconds,
        "trace_ms_per_step": 1e3 * replay_wall / steps,
        "trace_ms_per_sim_s": 1e3 * replay_wall / seconds,
    }


def whole_run(files: dict[str, Path], trace: Path, seconds: float) -> dict[str, float]:
    out: dict[str, float] = {}
    for label, replayed in (("sumo", None), ("trace", trace)):
        scenario = validate_table(scenario_table(files, replayed, seconds), label)
        start = time.perf_counter()
        sim = Simulation(scenario)
        built = time.perf_counter()
        try:
            sim.run()
        finally:
            close_world(sim.world)
        out[f"{label}_build_s"] = built - start
        out[f"{label}_wall_s"] = time.perf_counter() - built
        out[f"{label}_frames"] = float(sim.log.frames()["frame_id"].size)
        out[f"{label}_receptions"] = float(sim.log.receptions()["frame_id"].size)
        out[f"{label}_stations"] = float(len(sim.names))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--run-seconds", type=float, default=5.0)
    parser.add_argument("--markdown", type=Path)
    args = parser.parse_args()
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        files = write_inputs(Path(tmp))
        trace = Path(tmp) / "trace.csv"
        mob = mobility_alone(files, args.seconds, trace)
        runs = whole_run(files, trace, args.run_seconds)
    load_after = os.getloadavg()
    uptime = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    lines = [
        "# SUMO world against the same vehicles replayed from a trace",
        "",
        f"`python benchmarks/bench_worlds.py --seconds {args.seconds:g} --run-seconds "
        f"{args.run_seconds:g}`; load average {load_before[0]:.1f} before, {load_after[0]:.1f} "
        f"after (`{uptime}`), 2 cores shared with other jobs: figures are noisy.",
        "",
        f"Vehicles present: mean {mob['vehicles_mean']:.0f}, max {mob['vehicles_max']:.0f} "
        f"({mob['distinct']:.0f} distinct over {args.seconds:g} s); steps of {STEP_S} s.",
        "",
        "| mobility alone | ms per 0.1 s step | ms per simulated s |",
        "|---|---|---|",
        f"| SUMO (libsumo, subscriptions) | {mob['sumo_ms_per_step']:.2f} "
        f"| {mob['sumo_ms_per_sim_s']:.1f} |",
        f"| trace replay (LogWorld) | {mob['trace_ms_per_step']:.2f} "
        f"| {mob['trace_ms_per_sim_s']:.1f} |",
        "",
        f"| whole run ({args.run_seconds:g} s simulated, EDCA, awareness off) | stations "
        "| frames | reception rows | build s | run wall s | run wall s per simulated s |",
        "|---|---|---|---|---|---|---|",
        *(
            f"| {name} | {runs[key + '_stations']:.0f} | {runs[key + '_frames']:.0f} "
            f"| {runs[key + '_receptions']:.0f} "
            f"| {runs[key + '_build_s']:.2f} | {runs[key + '_wall_s']:.1f} "
            f"| {runs[key + '_wall_s'] / args.run_seconds:.2f} |"
            for name, key in (("SUMO", "sumo"), ("trace replay", "trace"))
        ),
        "",
        "Build: SUMO starts and inserts its first vehicles (netconvert ran before); the trace "
        "is read and its derived channels computed. Stations: SUMO has `max_vehicles` slots, "
        "the trace one station per distinct vehicle. The trace covers the mobility run's "
        f"{args.seconds:g} s; the whole runs use its first {args.run_seconds:g} s.",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    if args.markdown:
        args.markdown.write_text(text)


if __name__ == "__main__":
    main()
