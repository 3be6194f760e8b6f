"""ns-3 3.44 beside cosim on N parked stations on a 100 m line, runs interleaved.

    python benchmarks/ns3_vs_cosim.py [--n 100] [--sim-s 10] [--repeat 2]

Each repetition runs, one after the other in fresh processes: ns-3 (``benchmarks/ns3_line.py``:
802.11p 6 Mbps, 10 MHz, log-distance exponent 3, 20 dBm, 10 Hz, 12 B UDP payload), cosim's
network alone (``bench_network.beaconing_run``: the same setup, Rician K = 3, threshold and SINR
receivers) and cosim's whole kernel (``Simulation`` on ``scenarios/parked_pair.toml`` as a 100 m
line of N, same channel, no per-frame logs). Interleaving lets the three see the same machine
load; the figure kept is the best of the repetitions (wall time of the simulation loop only).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

_COSIM = """
import json, sys, tempfile, time
sys.path[:0] = [{root!r}, {here!r}]
mode, n, sim_s, rec = {mode!r}, {n}, {sim_s}, {rec!r}
if mode == "network":
    from bench_network import beaconing_run, line
    r = beaconing_run(line(n, 100.0), sim_s, reception=rec, path_loss="log_distance")
    print(json.dumps({{"wall_s": r.wall_s, "cpu_s": r.cpu_s, "frames": r.frames}}))
else:
    from pathlib import Path
    from cosim.config.scenario import load_scenario
    from cosim.engine.kernel import Simulation
    from cosim.engine.worlds import build_world
    from cosim.outputs.run_outputs import RunOutputs
    sets = ["mobility.parked.layout='line'", f"mobility.parked.count={{n}}",
            "mobility.parked.length_m=100.0", "channel.path_loss='log_distance'",
            "channel.exponent=3.0", f"channel.reception={{rec!r}}", "radio.data_rate_mbps=6",
            "radio.tx_power_dbm=20.0", "radio.access_category='AC_BE'",
            f"scenario.duration_s={{sim_s}}", "outputs.frames='none'", "outputs.samples='none'"]
    sc = load_scenario({root!r} + "/scenarios/parked_pair.toml", sets)
    with tempfile.TemporaryDirectory() as tmp:
        out = RunOutputs(sc, build_world(sc), Path(tmp))
        sim = Simulation(sc, out.world, frame_subscribers=out.frame_subscribers, records=out)
        t0, c0 = time.perf_counter(), time.process_time()
        sim.run()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    frames = sum(st.counters.transmitted for st in sim.stations)
    print(json.dumps({{"wall_s": wall, "cpu_s": cpu, "frames": frames}}))
"""


def cosim(mode: str, n: int, sim_s: float, rec: str) -> dict[str, float]:
    code = _COSIM.format(root=str(ROOT), here=str(HERE), mode=mode, n=n, sim_s=sim_s, rec=rec)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def ns3(n: int, sim_s: float) -> dict[str, float]:
    out = subprocess.run(
        [sys.executable, str(HERE / "ns3_line.py"), str(n), str(sim_s)],
        capture_output=True,
        text=True,
        check=True,
    )
    fields = dict(kv.split("=") for kv in out.stdout.split() if "=" in kv)
    return {"wall_s": float(fields["run_s"]), "cpu_s": float("nan"), "frames": float("nan")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--n", type=int, default=100)
    parser.add_argument("--sim-s", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    best: dict[str, dict[str, float]] = {}
    for rep in range(args.repeat):
        cases = {
            "ns-3 3.44 (YANS, NIST)": lambda: ns3(args.n, args.sim_s),
            "cosim network, threshold": lambda: cosim("network", args.n, args.sim_s, "threshold"),
            "cosim network, SINR": lambda: cosim("network", args.n, args.sim_s, "sinr"),
            "cosim kernel, threshold": lambda: cosim("kernel", args.n, args.sim_s, "threshold"),
            "cosim kernel, SINR": lambda: cosim("kernel", args.n, args.sim_s, "sinr"),
        }
        for name, fn in cases.items():
            r = fn()
            r["load"] = os.getloadavg()[0]
            print(json.dumps({"rep": rep, "case": name, **r}), flush=True)
            if name not in best or r["wall_s"] < best[name]["wall_s"]:
                best[name] = r
    print(f"| case (N = {args.n}, {args.sim_s:g} s simulated) | wall s | × real time | load |")
    print("|---|---|---|---|")
    for name, r in best.items():
        print(f"| {name} | {r['wall_s']:.2f} | {args.sim_s / r['wall_s']:.2f} | {r['load']:.1f} |")


if __name__ == "__main__":
    main()
