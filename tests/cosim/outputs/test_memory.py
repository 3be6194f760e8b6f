"""Peak memory of a run is bounded by its vehicles, not by its frames.

The same scenario (50 parked vehicles beaconing at 10 Hz, outputs and figures on) runs for T and
3T simulated seconds, each in a fresh interpreter; the peak resident set of the longer run may
exceed the shorter one's by at most a margin (below). The frame log has 24 500 reception rows
per simulated second (50 × 10 Hz × 49 receivers): 73 500 for T = 3 s, 220 500 for 3T. The code
before streaming held them in memory and wrote the CSV text at once, ~1 kB of peak memory per
row (measured: +96 MB from 2 s to 6 s of this scenario), which would put the growth near 140 MB.

Two things do grow with frames, by design and by a few bytes per row: the exact delays the
aggregates keep for percentiles (a link id and a delay, 16 B per delivered row, up to
``EXACT_DELAYS_MAX``) and the ONE report's latencies (8 B per delivered row, sorted: twice that
at its peak). The margin is a fixed :data:`FIXED_MARGIN_MB` plus those bytes for the extra rows.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
T_S = 3.0
FIXED_MARGIN_MB = 16.0
PER_ROW_BYTES = 16 + 2 * 8
"""Aggregated delay (link id, delay) plus the ONE report's latency and its sorted copy."""

SCENARIO = """
[scenario]
seed = 3
[radio]
data_rate_mbps = 6
[mobility]
kind = "parked"
[mobility.parked]
layout = "line"
count = 50
length_m = 980.0
"""

SCRIPT = """
import json, resource, sys
from pathlib import Path
from cosim.config.scenario import load_scenario
from cosim.run import run_scenario
scenario = load_scenario(sys.argv[1], [f"scenario.duration_s={sys.argv[2]}"])
result = run_scenario(scenario, Path(sys.argv[3]))
rows = sum(link["frames_sent"] for link in result.summary["links"])
print(json.dumps({"peak_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "rows": rows}))
"""


def peak(tmp_path: Path, duration_s: float) -> dict[str, int]:
    scenario = tmp_path / "fifty.toml"
    scenario.write_text(SCENARIO, encoding="utf-8")
    out = tmp_path / f"out-{duration_s:g}"
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(scenario), str(duration_s), str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    return dict(json.loads(done.stdout.strip().splitlines()[-1]))


def test_peak_memory_does_not_grow_with_frames(tmp_path: Path) -> None:
    short = peak(tmp_path, T_S)
    long = peak(tmp_path, 3 * T_S)
    assert 70_000 < short["rows"] <= 73_500 and long["rows"] > 2.9 * short["rows"]
    growth_mb = (long["peak_kb"] - short["peak_kb"]) / 1024
    margin_mb = FIXED_MARGIN_MB + (long["rows"] - short["rows"]) * PER_ROW_BYTES / 2**20
    assert growth_mb < margin_mb, f"peak RSS grew {growth_mb:.1f} MB for {long['rows']} rows"
    assert (tmp_path / "out-9" / "frames.parquet").is_file()
