"""Paths and overrides shared by the awareness tests."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
SCENARIOS = ROOT / "scenarios"
EMERGENCY = SCENARIOS / "emergency_stop.toml"

SHORT = ("mobility.pedestrian.time_s=30", "scenario.duration_s=60", "awareness.n_particles=100")
"""A shortened emergency stop: the pedestrian at 30 s, 60 s in all."""
