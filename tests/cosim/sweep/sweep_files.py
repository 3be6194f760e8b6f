"""Sweep files and paths shared by the sweep tests."""

from __future__ import annotations

import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
SCENARIOS = ROOT / "scenarios"
EMERGENCY = SCENARIOS / "emergency_stop.toml"
MODEL_CACHE = Path(tempfile.gettempdir()) / "cosim-test-model-cache"
"""Models learned for the sweep tests (content-keyed, so sharing it between runs is safe)."""

SMALL_SWEEP = f"""
[sweep]
name = "small"
base = "{EMERGENCY}"
seeds = 2

[fixed]
scenario.duration_s = 10.0
mobility.pedestrian.time_s = 4.0
mobility.pedestrian.crossing_duration_s = 3.0
awareness.n_particles = 10
radio.tx_power_dbm = 4.0
awareness.cache_dir = "{MODEL_CACHE}"

[grid]
channel.k_factor = [0, 3]
radio.data_rate_mbps = [18, 27]
"""
"""2 x 2 grid x 2 seeds of a 10 s emergency stop with 10 particles (8 runs, ~1.5 s each)."""


def write_sweep(directory: Path, text: str, name: str = "sweep.toml") -> Path:
    """Write a sweep file into ``directory`` and return its path."""
    path = directory / name
    path.write_text(text, encoding="utf-8")
    return path


def summaries(out_dir: Path) -> dict[str, bytes]:
    """``summary.json`` bytes of every run directory of a sweep, by directory name."""
    found = sorted((out_dir / "runs").glob("*/summary.json"))
    # staging directories (".<name>.<random>.staging") are not published runs
    return {p.parent.name: p.read_bytes() for p in found if not p.parent.name.startswith(".")}
