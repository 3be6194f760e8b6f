"""Speed of the 802.11p MAC/PHY (cosim.net): per-event cost and real-time factors.

Plain script: ``python benchmarks/bench_network.py [--quick] [--write docs/perf/network.md]
[--baseline DIR]``. Every figure is the best of ``--repeat`` runs (the machine may be shared).
``--baseline DIR`` (a checkout of another version, e.g. ``git worktree add DIR <commit>``) also
runs the line scenarios with that code, alternating with this one in the same run, so that
both see the same machine load.

Scenarios: parked vehicles beaconing 74 B at 10 Hz (random phase), 6 Mbps, AC_BE, 20 dBm, Rician
K = 3, the threshold (paper) or SINR reception model; Friis for the two-vehicle case, log-distance
(exponent 3) for the N-vehicle sweep.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import simpy
from call_cost import bare_loop_s, decide_call_s
from simpy.core import EventPriority
from simpy.events import NORMAL

from channel.registry import build
from cosim.net.cbr import BusyRatioTracker
from cosim.net.frames import Frame
from cosim.net.medium import Medium
from cosim.net.station import Station
from cosim.outputs.frame_log import FrameLog

BEACON_PERIOD_S = 0.1
FRAME_BYTES = 74
RATE_MBPS = 6.0


@dataclass
class Result:
    sim_s: float
    wall_s: float
    cpu_s: float
    frames: int
    rows: int
    events: int

    @property
    def speedup(self) -> float:
        """Simulated seconds per CPU second of this process."""
        return self.sim_s / self.cpu_s

    @property
    def wall_speedup(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.sim_s / self.wall_s


def _counting(env: simpy.Environment, counter: list[int]) -> None:
    """Count every event scheduled on ``env`` (used in a separate run, not the timed one)."""
    schedule = env.schedule

    def counted(event: simpy.Event, priority: EventPriority = NORMAL, delay: float = 0.0) -> None:
        counter[0] += 1
        schedule(event, priority, delay)

    env.schedule = counted  # type: ignore[method-assign]


def beaconing_run(
    positions_m: np.ndarray,
    sim_s: float,
    *,
    reception: str = "threshold",
    path_loss: str = "friis",
    deliver: bool = False,
    seed: int = 1,
    count_events: bool = False,
    speed_mps: float = 0.0,
    tick_s: float = 0.1,
) -> Result:
    """Every station beacons at 10 Hz from a random phase; returns timings and counts.

    With ``speed_mps > 0`` all vehicles move along x at that speed, positions updated every
    ``tick_s`` by a SimPy process (a stand-in for the kernel's motion tick), so each sender's
    first frame after a tick recomputes that sender's links (see ``cosim.net.links``).
    """
    n = positions_m.shape[0]
    env = simpy.Environment()
    positions_m = positions_m.copy()
    counter = [0]
    if count_events:
        _counting(env, counter)
    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(3 * n + 1)]
    log = FrameLog()
    delivered = [0]

    def on_deliver(frame: Frame, receiver: int, rx_time_s: float) -> None:
        delivered[0] += 1

    medium = Medium(
        env,
        lambda: positions_m,
        build("path_loss", path_loss, {}),
        build("fading", "rician", {"k_factor": 3.0}),
        build("reception", reception, {}),
        5.9e9,
        np.full(n, 20.0),
        streams[:n],
        streams[n : 2 * n],
        subscribers=(log,),
        on_deliver=on_deliver if deliver else None,
    )
    stations = [
        Station(env, medium, i, "AC_BE", RATE_MBPS, rng=streams[2 * n + i]) for i in range(n)
    ]
    phases = streams[3 * n].uniform(0.0, BEACON_PERIOD_S, n)

    def beacon(station: Station, phase_s: float) -> simpy.events.ProcessGenerator:
        yield env.timeout(phase_s)
        while True:
            station.send(FRAME_BYTES, None)
            yield env.timeout(BEACON_PERIOD_S)

    for st, ph in zip(stations, phases.tolist(), strict=True):
        env.process(beacon(st, ph))

    def motion() -> simpy.events.ProcessGenerator:
        while True:
            yield env.timeout(tick_s)
            positions_m[:, 0] += speed_mps * tick_s

    if speed_mps > 0.0:
        env.process(motion())
    t0, c0 = time.perf_counter(), time.process_time()
    env.run(until=sim_s)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    frames = sum(st.counters.transmitted for st in stations)
    return Result(sim_s, wall, cpu, frames, log.n_receptions, counter[0])


_LINE_SNIPPET = """
import json, sys
sys.path[:0] = [{tree!r}, {tree!r} + "/benchmarks"]
from bench_network import beaconing_run, line
out = {{}}
for n in (50, 100):
    for rec in ("threshold", "sinr"):
        runs = [beaconing_run(line(n, 100.0), 4.0, reception=rec, path_loss="log_distance")
                for _ in range({repeat})]
        r = min(runs, key=lambda r: r.cpu_s)
        out[f"{{n}} {{rec}}"] = [r.speedup, r.cpu_s / r.frames * 1e6]
print(json.dumps(out))
"""


def line_factors(tree: Path, repeat: int) -> dict[str, list[float]]:
    """× real time and µs per frame of the 100 m line runs with the code in ``tree``."""
    code = _LINE_SNIPPET.format(tree=str(tree.resolve()), repeat=repeat)
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd="/", check=True
    )
    return json.loads(done.stdout)  # type: ignore[no-any-return]


def rule_costs_us(n_receivers: int = 49, calls: int = 20_000) -> dict[str, float]:
    """Per-frame cost (µs) of the CBR book-keeping and the collision window, per beacon of the
    jitter draw, each timed alone on arrays the size of a 50-vehicle line's frame."""
    tracker = BusyRatioTracker(n_receivers + 1)
    stations = np.arange(1, n_receivers + 1, dtype=np.intp)
    window = np.full(n_receivers, 1e-5)
    edge_window = np.zeros(n_receivers + 1)
    turned = np.ones(n_receivers, dtype=bool)
    rng = np.random.default_rng(0)

    def cbr() -> None:
        for k in range(calls):
            t = k * 1e-3
            tracker.busy_alone(0, stations, t)
            tracker.idle_alone(t + 1e-4)

    def collision_window() -> None:
        for _ in range(calls):
            edge_window[stations] = window[turned]

    def jitter() -> None:
        for _ in range(calls):
            float(rng.uniform(0.0, 0.001))

    out = {}
    for name, fn in (("cbr", cbr), ("window", collision_window), ("jitter", jitter)):
        best_s = min(_timed(fn) for _ in range(3))
        out[name] = best_s / calls * 1e6
    return out


def _timed(fn: Callable[[], None]) -> float:
    start = time.process_time()
    fn()
    return time.process_time() - start


def best(repeat: int, fn: Callable[[], Result]) -> Result:
    """The run with the least CPU time."""
    runs = [fn() for _ in range(repeat)]
    return min(runs, key=lambda r: r.cpu_s)


def line(n: int, length_m: float) -> np.ndarray:
    return np.c_[np.linspace(0.0, length_m, n), np.zeros(n)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="shorter runs")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--write", type=Path, default=None, help="write the Markdown section here")
    parser.add_argument(
        "--baseline", type=Path, default=None, help="another checkout to compare the lines with"
    )
    args = parser.parse_args()
    scale = 0.25 if args.quick else 1.0
    out: list[str] = []

    def emit(text: str = "") -> None:
        out.append(text)
        print(text, flush=True)

    emit("## Network (cosim.net, 802.11p MAC/PHY)")
    emit()
    emit(
        f"Best of {args.repeat} "
        "by CPU time of this process (wall-clock also shown); "
        f"Python {platform.python_version()}, numpy {np.__version__}, simpy {simpy.__version__}. "
        f"Beacons of {FRAME_BYTES} B at {RATE_MBPS:g} Mbps, 10 Hz, random phase, AC_BE, Friis + "
        "Rician K = 3, 20 dBm; no `on_deliver` consumer unless said."
    )
    emit()

    # 1. Two parked vehicles, 200 s.
    two = np.array([[0.0, 0.0], [20.0, 0.0]])
    sim = 200.0 * scale
    emit("### Two parked vehicles 20 m apart, 200 s simulated")
    emit()
    emit(
        "| reception | on_deliver | CPU (s) | × real time (CPU) | × real time (wall) | "
        "µs per frame | events | µs per event | bare SimPy µs per event | ratio |"
    )
    emit("|---|---|---|---|---|---|---|---|---|---|")
    key: dict[str, float] = {}
    for reception in ("threshold", "sinr"):
        for deliver in (False, True):

            def run(rec: str = reception, dlv: bool = deliver) -> Result:
                return beaconing_run(two, sim, reception=rec, deliver=dlv)

            r = best(args.repeat, run)
            counted = beaconing_run(
                two, sim, reception=reception, deliver=deliver, count_events=True
            )
            bare = min(bare_loop_s(counted.events, time.process_time) for _ in range(args.repeat))
            per_event = r.cpu_s / counted.events * 1e6
            bare_per_event = bare / counted.events * 1e6
            emit(
                f"| {reception} | {'yes' if deliver else 'no'} | {r.cpu_s:.3f} | "
                f"{r.speedup:,.0f} | {r.wall_speedup:,.0f} | {r.cpu_s / r.frames * 1e6:.1f} | "
                f"{counted.events} | {per_event:.2f} | {bare_per_event:.2f} | "
                f"{per_event / bare_per_event:.1f} |"
            )
            if reception == "threshold" and not deliver:
                key["two"] = r.speedup
                key["ratio"] = per_event / bare_per_event
                key["bare_us"] = bare_per_event
    emit()

    # 2. N vehicles.
    emit("### N vehicles beaconing at 10 Hz")
    emit()
    emit(
        "Log-distance path loss (exponent 3, free space to 1 m): the −110 dBm cut-off is then "
        "≈ 550 m. `line` = all on a 100 m line (every frame reaches every station, the worst "
        "case); `road` = 20 m spacing (N·20 m of road, ≤ ≈ 55 candidate receivers per frame); "
        "`road, moving` = the same at 30 m/s with positions updated by a 10 Hz motion tick, so "
        "each sender's first frame after a tick recomputes its distances and path gains "
        "(parked layouts reuse them). `rows` = (frame, receiver) records."
    )
    emit()
    emit(
        "| N | layout | reception | sim (s) | CPU (s) | × real time (CPU) | × real time (wall) "
        "| frames | rows | µs per frame | µs per row |"
    )
    emit("|---|---|---|---|---|---|---|---|---|---|---|")
    for n in (10, 50, 100, 200):
        layouts = (
            ("line", line(n, 100.0), 0.0),
            ("road", line(n, 20.0 * (n - 1)), 0.0),
            ("road, moving", line(n, 20.0 * (n - 1)), 30.0),
        )
        for layout, pos, speed in layouts:
            for reception in ("threshold", "sinr"):
                sim_n = max(1.0, 40.0 / n) * 4.0 * scale

                def run_n(
                    p: np.ndarray = pos, t: float = sim_n, rec: str = reception, v: float = speed
                ) -> Result:
                    return beaconing_run(p, t, reception=rec, path_loss="log_distance", speed_mps=v)

                r = best(args.repeat, run_n)
                if layout == "line" and reception == "threshold":
                    key[f"line{n}"] = r.speedup
                emit(
                    f"| {n} | {layout} | {reception} | {sim_n:g} | {r.cpu_s:.3f} | "
                    f"{r.speedup:.1f} | {r.wall_speedup:.1f} | {r.frames} | {r.rows} | "
                    f"{r.cpu_s / r.frames * 1e6:.0f} | {r.cpu_s / max(r.rows, 1) * 1e6:.2f} |"
                )
    emit()
    emit("### Against the targets (threshold model, CPU time)")
    emit()
    checks = (
        ("per-event cost ≤ 3× a bare SimPy loop", key["ratio"], 3.0, False),
        ("2 parked vehicles ≥ 2000× real time", key["two"], 2000.0, True),
        ("50 vehicles on a 100 m line ≥ 25× real time", key["line50"], 25.0, True),
        ("100 vehicles on a 100 m line ≥ 5× real time", key["line100"], 5.0, True),
    )
    for label, value, target, higher in checks:
        met = value >= target if higher else value <= target
        emit(f"- {label}: {value:,.1f} — {'met' if met else 'NOT met'}")
    emit()
    decide_us = {
        name: decide_call_s(build("reception", name, {}), RATE_MBPS, FRAME_BYTES) * 1e6
        for name in ("threshold", "sinr")
    }
    bare_us = key["bare_us"]
    emit(
        "Where the time goes (two vehicles): per frame three SimPy events (the beacon "
        "driver's timeout, the access timer, the end of transmission), about 20 NumPy calls on "
        "tiny arrays (~0.3–1 µs each) and one `reception.decide` call, measured alone in this "
        f"run: {decide_us['threshold']:.1f} µs for the threshold model, "
        f"{decide_us['sinr']:.1f} µs for SINR/NIST on one receiver. `decide` alone takes "
        f"{decide_us['threshold'] / (3 * 3 * bare_us):.0%} of the "
        f"{3 * 3 * bare_us:.1f} µs per frame a ratio of 3 allows (3 events × 3 × "
        f"{bare_us:.2f} µs), so a per-event ratio ≤ 3× is out of reach while the channel "
        "is called once per frame through NumPy; the per-row cost (µs per row) is what "
        "vectorisation buys as N grows. Costs grow with the number of (frame, receiver) rows: "
        "all-in-range lines grow ~N² per simulated second, the 20 m-spaced road ~N. ns-3 for "
        "scale: 50 vehicles ≈ 2.5× real time, 100 vehicles ≈ 0.15× on this machine."
    )
    emit()
    costs = rule_costs_us()
    emit(
        "Cost of the radio rules, each timed alone on a 50-vehicle line's frame (49 receivers): "
        f"CBR book-keeping {costs['cbr']:.1f} µs per frame (a frame alone on the air: one "
        f"array operation at its start, one at its end), collision window {costs['window']:.1f} "
        "µs per frame (each busy edge stores its window; the windows are cached with the links), "
        f"beacon jitter {costs['jitter']:.1f} µs per beacon (one uniform draw)."
    )
    emit()
    if args.baseline is not None:
        emit(f"### This code against `{args.baseline}`, alternating in one run")
        emit()
        emit("| run | code | 50 threshold | 50 sinr | 100 threshold | 100 sinr | load (1 min) |")
        emit("|---|---|---|---|---|---|---|")
        here = Path(__file__).resolve().parents[1]
        for k in range(2):
            for label, tree in (("baseline", args.baseline), ("this", here)):
                got = line_factors(tree, args.repeat)
                cells = " | ".join(
                    f"{got[key][0]:.1f}× ({got[key][1]:.0f} µs/frame)"
                    for key in ("50 threshold", "50 sinr", "100 threshold", "100 sinr")
                )
                emit(f"| {k + 1} | {label} | {cells} | {os.getloadavg()[0]:.1f} |")
        emit()
    if args.write is not None:
        args.write.parent.mkdir(parents=True, exist_ok=True)
        args.write.write_text("\n".join(out) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
