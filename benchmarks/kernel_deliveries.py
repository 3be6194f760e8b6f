"""Kernel cost with and without a delivery subscriber: 100 parked stations on a 100 m line, 6 Mbps.

    python benchmarks/kernel_deliveries.py

Without a subscriber the medium schedules no delivery events (``Medium(wants_deliveries=...)``);
with one (here a no-op, as the awareness bank would be) it schedules one per distinct arrival
time. Prints CPU seconds per simulated second, alternating the two, twice.
"""

import json
import sys
import tempfile
import time
from pathlib import Path

sys.path[:0] = [str(Path(__file__).resolve().parents[1])]
from cosim.config.scenario import load_scenario  # noqa: E402
from cosim.engine.kernel import Simulation  # noqa: E402
from cosim.engine.worlds import build_world  # noqa: E402
from cosim.outputs.run_outputs import RunOutputs  # noqa: E402

n, sim_s = 100, 5.0
sets = [
    "mobility.parked.layout='line'",
    f"mobility.parked.count={n}",
    "mobility.parked.length_m=100.0",
    "channel.path_loss='log_distance'",
    "channel.exponent=3.0",
    "channel.reception='threshold'",
    "radio.data_rate_mbps=6",
    "radio.tx_power_dbm=20.0",
    "radio.access_category='AC_BE'",
    f"scenario.duration_s={sim_s}",
    "outputs.frames='none'",
    "outputs.samples='none'",
]
for _rep in range(2):
    for sub in (False, True):
        sc = load_scenario(
            str(Path(__file__).resolve().parents[1] / "scenarios/parked_pair.toml"), sets
        )
        with tempfile.TemporaryDirectory() as tmp:
            out = RunOutputs(sc, build_world(sc), Path(tmp))
            sim = Simulation(sc, out.world, frame_subscribers=out.frame_subscribers, records=out)
            if sub:
                sim.subscribe_deliveries(lambda *a: None)
            c0 = time.process_time()
            sim.run()
            cpu = time.process_time() - c0
        print(
            json.dumps({"deliveries_subscribed": sub, "cpu_s_per_sim_s": cpu / sim_s}), flush=True
        )
