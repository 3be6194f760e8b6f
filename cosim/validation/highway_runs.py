"""Run the highway validation sweep: every configuration × seed of a sweep file, one directory each.

The sweep file (``scenarios/highway_validation.toml``) is expanded by :mod:`cosim.sweep.expand`;
each run goes to ``OUT/<configuration>/seed<N>/`` as ``cosim run`` writes it (only
``distance_bins.csv``, ``cbr.csv`` and ``summary.json`` are read back). A run whose
``summary.json`` exists is skipped, so an interrupted validation resumes. Configurations with the
same resolved scenario (the grid point and the reference equal to it) run once.
"""

from __future__ import annotations

import logging
from pathlib import Path

from cosim.config.scenario import Scenario
from cosim.errors import CosimError
from cosim.sweep.executors import make_executor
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


def planned(
    sweep_file: Path, overrides: tuple[str, ...] = (), only: tuple[str, ...] = ()
) -> list[tuple[Path, Scenario]]:
    """(relative run directory, scenario) of every distinct run of ``sweep_file`` (of the
    configurations named in ``only``, if given)."""
    plan = expand(load_sweep(sweep_file, overrides))
    seen: set[str] = set()
    out: list[tuple[Path, Scenario]] = []
    for run in plan.runs:
        if run.key in seen:
            continue
        seen.add(run.key)
        if only and config_of(run.scenario).name not in only:
            continue
        out.append((Path(config_of(run.scenario).name) / f"seed{run.seed}", run.scenario))
    return out


def _one(item: tuple[Path, Scenario]) -> Path:
    from cosim.run import run_scenario  # imports the engine in the worker

    out_dir, scenario = item
    if not (out_dir / "summary.json").exists():
        run_scenario(scenario, out_dir, force=True, plots=False)
    return out_dir


def run_all(
    sweep_file: Path,
    out: Path,
    *,
    workers: int = 1,
    dask_address: str | None = None,
    overrides: tuple[str, ...] = (),
    only: tuple[str, ...] = (),
) -> list[Path]:
    """Run every distinct run of ``sweep_file`` under ``out``: ``workers`` local processes, or
    on the Dask scheduler ``dask_address`` (``tcp://host:8786`` or ``local``), as ``cosim
    sweep`` does (:func:`cosim.sweep.executors.make_executor`). A failed run is logged and the
    others go on; raises :class:`RunsFailed` at the end if any failed."""
    runs = planned(sweep_file, overrides, only)
    todo = [(out / rel, sc) for rel, sc in runs if not (out / rel / "summary.json").exists()]
    logger.info("%d runs, %d to do", len(runs), len(todo))
    done: list[Path] = []
    failed: list[str] = []
    with make_executor(workers, dask_address) as executor:
        for index, outcome in executor.map_unordered(_one, todo):
            if isinstance(outcome, Exception):
                failed.append(f"{todo[index][0]}: {type(outcome).__name__}: {outcome}")
                logger.error("%s", failed[-1])
            else:
                done.append(outcome)
                logger.info("done %s (%d of %d)", outcome, len(done), len(todo))
    if failed:
        raise RunsFailed(f"{len(failed)} of {len(todo)} runs failed; first: {failed[0]}")
    return done


class RunsFailed(CosimError):
    """Some validation runs raised."""
