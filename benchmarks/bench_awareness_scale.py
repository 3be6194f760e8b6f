"""Benchmark: 50 vehicles with neighbour-limited awareness (k = 4, 200 particles) against real time.

Run from the repository root: ``python benchmarks/bench_awareness_scale.py [--vehicles 50]
[--duration 30] [--repeats 2] [--out FILE]``. The world is ``scenarios/highway_platoon.toml``
with ``--vehicles`` vehicles (no incident, so every run drives normally), each vehicle filtering
its ``neighbour_count = 4`` nearest neighbours with 200 particles; the models are learned once
from ``highway_platoon_training.toml`` with the same vehicle count into a temporary directory.
The runs use a fixed threshold (``awareness.threshold = 0.4``): the ``"paper"`` rule filters
every vehicle's held-out run once before the simulation starts (a setup cost that grows with
N and the held-out run's length, not with the simulated time); it is timed on its own
(``threshold_setup_s``).

Each repeat runs, interleaved, the same scenario twice: with awareness (``full``) and with
``awareness.enabled = false`` (``network``: the same frames, channel and MAC). The awareness
part's cost is the difference. For each we report wall and process CPU time, and the real-time
factor (simulated seconds per second; ≥ 1 is faster than real time) by wall and by CPU: on a
shared machine wall time includes waiting for a core, CPU time does not. The machine load
(``os.getloadavg``) is recorded before and after. Figures go to JSON (default
``benchmarks/results/awareness_scale.json``); docs/performance.md quotes them.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim.api import train  # noqa: E402
from cosim.awareness.models import load_models  # noqa: E402
from cosim.awareness.threshold import operating_thresholds  # noqa: E402
from cosim.config.scenario import load_scenario  # noqa: E402
from cosim.run import simulate  # noqa: E402

PLATOON = ROOT / "scenarios" / "highway_platoon.toml"
TRAINING = ROOT / "scenarios" / "highway_platoon_training.toml"


def overrides(vehicles: int, duration_s: float, models: Path, awareness: bool) -> list[str]:
    """The benchmark's scenario: no incident, k = 4 nearest, 200 particles, no per-frame logs."""
    return [
        f"mobility.followers={vehicles - 1}",
        f"scenario.duration_s={duration_s}",
        "mobility.pedestrian.enabled=false",
        f"awareness.enabled={'true' if awareness else 'false'}",
        f"awareness.model_dir={models}",
        "awareness.neighbours=nearest",
        "awareness.neighbour_count=4",
        "awareness.n_particles=200",
        "awareness.threshold=0.4",
        "outputs.frames=none",
    ]


def timed(vehicles: int, duration_s: float, models: Path, awareness: bool) -> dict[str, Any]:
    """One run: wall and CPU seconds, filter counts."""
    scenario = load_scenario(PLATOON, overrides(vehicles, duration_s, models, awareness))
    wall0, cpu0 = time.perf_counter(), time.process_time()
    done = simulate(scenario)
    wall_s, cpu_s = time.perf_counter() - wall0, time.process_time() - cpu0
    out: dict[str, Any] = {"wall_s": wall_s, "cpu_s": cpu_s}
    if done.bank is not None:
        out["filters"] = dict(done.bank.filter_counts)
        out["view_rows"] = len(done.bank.views.rows)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicles", type=int, default=50)
    parser.add_argument("--duration", type=float, default=30.0, help="simulated seconds")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument(
        "--models", type=Path, default=None, help="reuse models trained for --vehicles vehicles"
    )
    parser.add_argument(
        "--out", type=Path, default=ROOT / "benchmarks/results/awareness_scale.json"
    )
    args = parser.parse_args()
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        models = args.models or Path(tmp) / "models"
        t0 = time.perf_counter()
        if args.models is None:
            training = load_scenario(TRAINING, [f"mobility.followers={args.vehicles - 1}"])
            train(training, models)
        train_s = time.perf_counter() - t0
        models_set = load_models(models)
        t0 = time.perf_counter()
        operating_thresholds(models_set, load_scenario(PLATOON).awareness)
        threshold_setup_s = time.perf_counter() - t0
        runs: dict[str, list[dict[str, Any]]] = {"full": [], "network": []}
        for _ in range(args.repeats):
            runs["network"].append(timed(args.vehicles, args.duration, models, False))
            runs["full"].append(timed(args.vehicles, args.duration, models, True))
    best = {kind: min(r["wall_s"] for r in rs) for kind, rs in runs.items()}
    best_cpu = {kind: min(r["cpu_s"] for r in rs) for kind, rs in runs.items()}
    sim_s = args.duration
    aware_wall = max(best["full"] - best["network"], 1e-9)
    aware_cpu = max(best_cpu["full"] - best_cpu["network"], 1e-9)
    result = {
        "vehicles": args.vehicles,
        "neighbour_count": 4,
        "n_particles": 200,
        "simulated_s": sim_s,
        "training_wall_s": train_s,
        "threshold_setup_s": threshold_setup_s,
        "runs": runs,
        "real_time_factor": {
            "full_wall": sim_s / best["full"],
            "full_cpu": sim_s / best_cpu["full"],
            "network_wall": sim_s / best["network"],
            "network_cpu": sim_s / best_cpu["network"],
            "awareness_alone_wall": sim_s / aware_wall,
            "awareness_alone_cpu": sim_s / aware_cpu,
        },
        "load_average_before": list(load_before),
        "load_average_after": list(os.getloadavg()),
        "cpu_count": os.cpu_count(),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    print(json.dumps(result["real_time_factor"], indent=2))
    print("filters:", runs["full"][0].get("filters"), "load:", load_before, os.getloadavg())


if __name__ == "__main__":
    main()
