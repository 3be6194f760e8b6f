"""Regenerate the shipped CSV logs from cosim track runs (`python scenarios/logs/make_logs.py`).

Each log is a run's ``motion.csv`` (true states at every 0.02 s motion step) resampled the way
a real logger would give it: irregular instants (10 Hz nominal, ±20 ms jitter, seeded), only the
columns a cart logs (position from odometry at 1 mm, wheel speed at 1 mm/s, the abnormal
label), so heading, acceleration, steering and power are derived on replay.
"""

from __future__ import annotations

import csv
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from agents.worlds.trace_csv import read_trace_csv

HERE = Path(__file__).resolve().parent
RUNS = {
    "perimeter_log.csv": HERE.parent / "perimeter_monitoring.toml",
    "emergency_log.csv": HERE.parent / "emergency_stop.toml",
}


def resample(motion: Path, out: Path, seed: int) -> None:
    rng = np.random.default_rng(seed)
    rows = []
    for log in read_trace_csv(motion):
        t = log.times_s
        nominal = np.arange(t[0], t[-1], 0.1)
        wanted = np.clip(nominal + rng.uniform(-0.02, 0.02, size=nominal.size), t[0], t[-1])
        wanted[0] = t[0]  # present from the run's start
        wanted = np.unique(np.round(wanted, 3))
        x = np.interp(wanted, t, log.channels["x_m"])
        y = np.interp(wanted, t, log.channels["y_m"])
        v = np.interp(wanted, t, log.channels["speed_mps"])
        k = np.searchsorted(t, wanted, side="right") - 1
        lab = log.abnormal[k]
        for row in zip(wanted, x, y, v, lab, strict=True):
            rows.append((row[0], log.name, *row[1:]))
    rows.sort(key=lambda r: (r[0], r[1] != "leader"))
    with out.open("w", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(["time_s", "vehicle", "x_m", "y_m", "speed_mps", "abnormal"])
        for t, name, x, y, v, lab in rows:
            writer.writerow([f"{t:.3f}", name, f"{x:.3f}", f"{y:.3f}", f"{v:.3f}", int(lab)])


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for seed, (name, scenario) in enumerate(RUNS.items()):
            run_dir = Path(tmp) / name
            command = [sys.executable, "-m", "cosim", "run", str(scenario), "--out", str(run_dir)]
            command += ["--set", "mobility.record_motion=true", "--set", "awareness.enabled=false"]
            subprocess.run(
                [*command, "--no-progress"],
                check=True,
                stdout=subprocess.DEVNULL,
            )
            resample(run_dir / "motion.csv", HERE / name, seed)


if __name__ == "__main__":
    main()
