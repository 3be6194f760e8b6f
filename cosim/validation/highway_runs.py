"""Run the highway validation sweep: every configuration × seed of a sweep file, one directory each.

The sweep file (``scenarios/highway_validation.toml``) is expanded by :mod:`cosim.sweep.expand`;
each run goes to ``OUT/<configuration>/seed<N>/`` as ``cosim run`` writes it (only
``distance_bins.csv``, ``cbr.csv`` and ``summary.json`` are read back). A run whose
``summary.json`` exists is skipped, so an interrupted validation resumes. Configurations with the
same resolved scenario (the grid point and the reference equal to it) run once.
"""

from __future__ import annotations

import logging
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from cosim.config.scenario import Scenario
from cosim.sweep.expand import expand
from cosim.sweep.spec import load_sweep
from cosim.validation.sepulcre import HighwayConfig

logger = logging.getLogger(__name__)


def config_of(scenario: Scenario) -> HighwayConfig:
    """The study configuration a resolved highway scenario is."""
    return HighwayConfig(
        density_per_m=scenario.mobility.highway.density_per_m,
        rate_mbps=scenario.radio.data_rate_mbps,
        beacon_hz=scenario.traffic.sample_rate_hz,
        tx_power_dbm=scenario.radio.tx_power_dbm,
        packet_bytes=scenario.traffic.payload_bytes,
    )


def planned(sweep_file: Path, overrides: tuple[str, ...] = ()) -> list[tuple[Path, Scenario]]:
    """(relative run directory, scenario) of every distinct run of ``sweep_file``."""
    plan = expand(load_sweep(sweep_file, overrides))
    seen: set[str] = set()
    out: list[tuple[Path, Scenario]] = []
    for run in plan.runs:
        if run.key in seen:
            continue
        seen.add(run.key)
        out.append((Path(config_of(run.scenario).name) / f"seed{run.seed}", run.scenario))
    return out


def _one(out_dir: Path, scenario: Scenario) -> Path:
    from cosim.run import run_scenario  # imports the engine in the worker

    if not (out_dir / "summary.json").exists():
        run_scenario(scenario, out_dir, force=True, plots=False)
    return out_dir


def run_all(
    sweep_file: Path, out: Path, *, workers: int = 1, overrides: tuple[str, ...] = ()
) -> list[Path]:
    """Run every distinct run of ``sweep_file`` under ``out`` (``workers`` processes)."""
    runs = planned(sweep_file, overrides)
    todo = [(out / rel, sc) for rel, sc in runs if not (out / rel / "summary.json").exists()]
    logger.info("%d runs, %d to do", len(runs), len(todo))
    if workers <= 1:
        return [_one(d, sc) for d, sc in todo]
    with ProcessPoolExecutor(workers) as pool:
        futures = [pool.submit(_one, d, sc) for d, sc in todo]
        return [f.result() for f in futures]
