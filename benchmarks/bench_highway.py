"""Speed and memory at highway scale: the kernel and the network alone, per vehicle count.

Plain script (the machine may be shared: figures are noisy, print ``uptime`` beside them)::

    python benchmarks/bench_highway.py target [--sim-s 5]            # 600 vehicles, 5 km
    python benchmarks/bench_highway.py ab --baseline DIR [--sim-s 5] # the same, A B A B
    python benchmarks/bench_highway.py growth [--sim-s 2]            # N = 100 … 1200
    python benchmarks/bench_highway.py cutoff [--sim-s 5]            # PDR with / without it
    python benchmarks/bench_highway.py profile [--sim-s 2] [--mode network|kernel]

``--baseline DIR`` is another checkout (e.g. ``git archive main | tar -x -C DIR``): each run
is a fresh process with that tree first on ``sys.path`` (environment ``COSIM_BENCH_CODE``),
alternating with this one.

Setup: ``scenarios/highway.toml`` (WINNER+ B1, 3 dB log-normal shadowing, no fast fading,
−85 dBm CCA, −95 dBm noise, 190 B + 30 B at 10 Hz, 18 Mbps, 23 dBm, parked vehicles at equal
spacing on a wrapped road; cut-off −120 dBm for the SINR receiver, −100 dBm for the threshold
receiver), ``outputs.frames = "none"``, no awareness. "kernel" is
:class:`cosim.engine.kernel.Simulation` (sensors, sample log, motion ticks, content policy);
"network" is the same :class:`~cosim.net.medium.Medium`, stations and channel stages with a bare
beacon process per station — what the MAC/PHY costs alone. Timings are of ``env.run`` only
(construction excluded); peak memory is the process's maximum resident set.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, cast

import numpy as np
import simpy

ROOT = Path(__file__).resolve().parents[1]
CODE = Path(os.environ.get("COSIM_BENCH_CODE", str(ROOT)))
sys.path.insert(0, str(CODE))

from agents.worlds.highway_world import HighwayWorld  # noqa: E402
from cosim.config.overrides import apply_overrides  # noqa: E402
from cosim.config.scenario import Scenario, read_toml, validate_table  # noqa: E402
from cosim.engine.kernel import Simulation  # noqa: E402
from cosim.engine.seeds import Purpose, Streams  # noqa: E402
from cosim.engine.worlds import build_world  # noqa: E402
from cosim.net.link_stages import LinkStages  # noqa: E402
from cosim.net.medium import Medium  # noqa: E402
from cosim.net.station import Station  # noqa: E402
from cosim.outputs.run_outputs import RunOutputs  # noqa: E402

SCENARIO = ROOT / "scenarios" / "highway.toml"


def scenario(
    n: int, length_m: float, reception: str, sim_s: float, extra: tuple[str, ...] = ()
) -> Scenario:
    """The highway scenario with ``n`` vehicles on ``length_m`` (density n / length)."""
    sets = [
        f"mobility.highway.length_m={length_m}",
        f"mobility.highway.density_per_m={n / length_m!r}",
        f"channel.reception={reception!r}",
        f"scenario.duration_s={sim_s}",
        *extra,
    ]
    table = apply_overrides(read_toml(SCENARIO), sets)
    if reception == "threshold":  # the SINR receiver's keys are not the threshold's
        for key in ("error_model", "noise_figure_db"):
            table["channel"].pop(key, None)
        if not any(s.startswith("radio.cutoff_dbm=") for s in extra):
            # Interference under -89 dBm (16 dB SIR at the -73 dBm sensitivity of 18 Mbps)
            # never changes a threshold decision, and a link of mean -100 dBm reaches -89 only
            # with an 11 dB (3.7 sigma) shadow: at -100 dBm the PDR per bin differs from a run
            # without cut-off (`cutoff`) by a mean 1.4e-5 (max 1.2e-4), with 162 candidates per
            # frame instead of 290 at -110.
            table["radio"]["cutoff_dbm"] = -100.0
    return validate_table(table, str(SCENARIO), "highway", SCENARIO.parent)


def kernel_run(sc: Any) -> dict[str, float]:
    """Time ``Simulation.run`` of ``sc`` (logs streamed to a temporary directory, none kept)."""
    with tempfile.TemporaryDirectory() as tmp:
        outputs = RunOutputs(sc, build_world(sc), Path(tmp))
        sim = Simulation(
            sc, outputs.world, frame_subscribers=outputs.frame_subscribers, records=outputs
        )
        t0, c0 = time.perf_counter(), time.process_time()
        sim.run()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        frames = sum(st.counters.transmitted for st in sim.stations)
        outputs.aggregates.finish()
        received = int(outputs.aggregates.distance_table()["received"].sum())
    return {"wall_s": wall, "cpu_s": cpu, "frames": frames, "received": received}


def network_run(sc: Any) -> dict[str, float]:
    """The same medium, stations and channel stages with a bare 10 Hz beacon per station."""
    world = build_world(sc)
    names = tuple(world.names)
    n = len(names)
    env = simpy.Environment()
    streams = Streams(sc.scenario.seed)
    radio = sc.radio
    path_loss, fading, reception = sc.channel.models()
    link_rngs = streams.generators(Purpose.LINK_FADING, names)
    shadowing = sc.channel.build("shadowing")
    key = streams.counter_key(Purpose.CHANNEL_STATE)
    stages = LinkStages(
        fading, shadowing, link_rngs, names, lambda: env.now, radio.frequency_hz,
        int(key[0]) | int(key[1]) << 64,
    )  # fmt: skip
    stages.on_motion(world.positions_m(), world.states().speed_mps)
    received = [0]

    class Count:
        wants_out_of_range = False

        def on_frame(self, frame: Any, cause: Any = None) -> None:
            pass

        def on_receptions(self, frame: Any, receiver: Any, rx_time_s: Any, *rest: Any) -> None:
            received[0] += int(np.count_nonzero(np.isfinite(rx_time_s)))

    medium = Medium(
        env, world.positions_m, path_loss, stages, reception,
        freq_hz=radio.frequency_hz, tx_power_dbm=np.full(n, radio.tx_power_dbm),
        link_rngs=link_rngs, decision_rngs=streams.generators(Purpose.RX_DECISION, names),
        cca_threshold_dbm=radio.cca_threshold_dbm, cutoff_dbm=radio.cutoff_dbm,
        subscribers=(Count(),), period_x_m=cast(HighwayWorld, world).period_x_m,
    )  # fmt: skip
    stations = [
        Station(env, medium, i, radio.access_category, radio.data_rate_mbps,
                rng=streams.generator(Purpose.MAC_BACKOFF, names[i]))
        for i in range(n)
    ]  # fmt: skip
    period = 1.0 / sc.traffic.sample_rate_hz
    jitter = sc.traffic.jitter_s
    size = sc.traffic.frame_bytes

    def beacon(station: Station, rng: np.random.Generator) -> Any:
        phase = float(rng.uniform(0, period))
        k = 0
        while True:
            due = phase + k * period + float(rng.uniform(0.0, jitter))
            yield env.timeout(max(0.0, due - env.now))
            k += 1
            station.send(size, None)

    for i, st in enumerate(stations):
        env.process(beacon(st, streams.generator(Purpose.SAMPLING_PHASE, names[i])))
    t0, c0 = time.perf_counter(), time.process_time()
    env.run(until=sc.scenario.duration_s)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    frames = sum(st.counters.transmitted for st in stations)
    return {"wall_s": wall, "cpu_s": cpu, "frames": frames, "received": received[0]}


def _row(label: str, n: int, sim_s: float, r: dict[str, float]) -> dict[str, Any]:
    rx = max(r["received"], 1)
    return {
        "case": label,
        "n": n,
        "x_real_time_cpu": sim_s / r["cpu_s"],
        "x_real_time_wall": sim_s / r["wall_s"],
        "cpu_s_per_sim_s": r["cpu_s"] / sim_s,
        "us_per_delivered": r["cpu_s"] / rx * 1e6,
        "frames": r["frames"],
        "delivered": r["received"],
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def _subprocess(args: list[str], code: Path | None = None) -> dict[str, Any]:
    """One measurement in a fresh process (so peak memory is its own), of ``code``'s tree."""
    env = dict(os.environ)
    if code is not None:
        env["COSIM_BENCH_CODE"] = str(code)
    out = subprocess.run(
        [sys.executable, __file__, "one", *args],
        capture_output=True,
        text=True,
        check=True,
        env=env,
    )
    row = json.loads(out.stdout.strip().splitlines()[-1])
    row["load_1min"] = os.getloadavg()[0]
    return cast(dict[str, Any], row)


def pdr_by_distance(sc: Any, bin_m: float = 25.0, max_m: float = 500.0) -> dict[str, Any]:
    """Run the kernel on ``sc``; PDR (received ÷ transmitted-to rows) per distance bin."""
    with tempfile.TemporaryDirectory() as tmp:
        outputs = RunOutputs(sc, build_world(sc), Path(tmp))
        sim = Simulation(
            sc, outputs.world, frame_subscribers=outputs.frame_subscribers, records=outputs
        )
        sim.run()
        outputs.aggregates.finish()
        table = outputs.aggregates.distance_table()
    lo = table["distance_lo_m"]
    bins = round(max_m / bin_m)
    width = float(table["distance_hi_m"][0] - lo[0])
    per = max(1, round(bin_m / width))
    rows = np.zeros(bins)
    received = np.zeros(bins)
    for k in range(bins):
        sel = slice(k * per, (k + 1) * per)
        rows[k] = table["rows"][sel].sum()
        received[k] = table["received"][sel].sum()
    return {"bin_lo_m": (np.arange(bins) * bin_m).tolist(), "rows": rows.tolist(),
            "received": received.tolist()}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("what", choices=("target", "ab", "growth", "cutoff", "profile", "one"))
    parser.add_argument("rest", nargs="*")
    parser.add_argument("--sim-s", type=float, default=3.0)
    parser.add_argument("--baseline", type=Path, default=None)
    parser.add_argument("--mode", choices=("network", "kernel"), default="network")
    parser.add_argument("--reception", choices=("threshold", "sinr"), default="threshold")
    args = parser.parse_args()
    print(f"# uptime: {os.popen('uptime').read().strip()}", file=sys.stderr)
    if args.what == "one":
        mode, n, length, reception, sim_s, *extra = args.rest
        sc = scenario(int(n), float(length), reception, float(sim_s), tuple(extra))
        r = kernel_run(sc) if mode == "kernel" else network_run(sc)
        print(json.dumps(_row(f"{mode} {reception}", int(n), float(sim_s), r)))
        return
    if args.what == "target":
        for rec in ("threshold", "sinr"):
            for mode in ("kernel", "network"):
                row = _subprocess([mode, "600", "5000", rec, str(args.sim_s)])
                print(json.dumps(row), flush=True)
        return
    if args.what == "ab":
        if args.baseline is None:
            raise SystemExit("ab needs --baseline DIR (another checkout)")
        for k in range(2):
            for label, code in (("baseline", args.baseline), ("this", ROOT)):
                for rec in ("threshold", "sinr"):
                    for mode in ("network", "kernel"):
                        row = _subprocess([mode, "600", "5000", rec, str(args.sim_s)], code)
                        row["code"] = label
                        row["round"] = k + 1
                        print(json.dumps(row), flush=True)
        return
    if args.what == "growth":
        for n in (100, 300, 600, 1200):
            for label, length in (("density", n / 0.12), ("length", 5000.0)):
                for mode in ("kernel", "network"):
                    row = _subprocess([mode, str(n), str(length), args.reception, str(args.sim_s)])
                    row["constant"] = label
                    print(json.dumps(row), flush=True)
        return
    if args.what == "profile":
        sc = scenario(600, 5000.0, args.reception, args.sim_s)
        prof = cProfile.Profile()
        prof.enable()
        kernel_run(sc) if args.mode == "kernel" else network_run(sc)
        prof.disable()
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(25)
        print(buf.getvalue())
        return
    if args.what == "cutoff":
        # The kernel's PDR per 25 m bin at the scenario's cut-off and with none (−200 dBm: every
        # station a receiver and an interferer of every frame), same seed.
        for rec, cutoffs in (
            ("threshold", (-100.0, -110.0, -200.0)),
            ("sinr", (-120.0, -110.0, -200.0)),
        ):
            for cutoff in cutoffs:
                sc = scenario(600, 5000.0, rec, args.sim_s, (f"radio.cutoff_dbm={cutoff}",))
                got = pdr_by_distance(sc)
                got.update(reception=rec, cutoff_dbm=cutoff, load_1min=os.getloadavg()[0])
                print(json.dumps(got), flush=True)
        return


if __name__ == "__main__":
    main()
