"""Run a scenario end to end: simulate, summarise, write atomically, report."""

from __future__ import annotations

import logging
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim.kernel import Simulation
from cosim.outputs.atomic import staged_directory
from cosim.outputs.report import format_report
from cosim.outputs.results import build_summary, write_run
from cosim.scenario import Scenario

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunResult:
    """What a finished run produced.

    Attributes
    ----------
    out_dir : Path
        Where the results were published.
    summary : dict
        The content of ``summary.json``.
    wall_s : float
        Wall-clock time of the simulation and writing (s).
    """

    out_dir: Path
    summary: dict[str, Any]
    wall_s: float

    def report(self) -> str:
        """The table printed at the end of ``cosim run``."""
        return format_report(self.summary, self.wall_s)


def simulate(scenario: Scenario, *, progress: bool = False) -> Simulation:
    """Build and run the simulation of ``scenario`` (no files written)."""
    sim = Simulation(scenario)
    duration_s = scenario.scenario.duration_s
    if not progress:
        sim.run()
        return sim
    from tqdm import tqdm

    with tqdm(total=duration_s, unit="sim s", file=sys.stderr, desc=scenario.name) as bar:

        def advance(now_s: float) -> None:
            bar.update(now_s - bar.n)

        sim.run(progress=advance)
    return sim


def run_scenario(
    scenario: Scenario, out_dir: Path, *, force: bool = False, progress: bool = False
) -> RunResult:
    """Simulate ``scenario`` and publish its results in ``out_dir`` (see :func:`cosim.api.run`)."""
    start = time.perf_counter()
    with staged_directory(out_dir, force=force) as staging:
        sim = simulate(scenario, progress=progress)
        summary = build_summary(sim)
        write_run(sim, staging, summary)
    wall_s = time.perf_counter() - start
    logger.info(
        "%s: %.1f s simulated in %.2f s wall", scenario.name, scenario.scenario.duration_s, wall_s
    )
    return RunResult(out_dir=out_dir, summary=summary, wall_s=wall_s)
