"""Run a scenario end to end: simulate, summarise, write atomically, report."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim.awareness.bank import AwarenessBank
from cosim.awareness.models import obtain_models
from cosim.config.scenario import Scenario
from cosim.engine.completed import CompletedRun
from cosim.engine.kernel import Simulation
from cosim.engine.worlds import build_world, close_world
from cosim.outputs.atomic import staged_directory
from cosim.outputs.motion_log import MotionRecorder, PopulationHistory
from cosim.outputs.report import format_report
from cosim.outputs.results import build_summary, write_run
from cosim.outputs.run_outputs import RunOutputs
from cosim.progress import RunBar, RunLog, bars_wanted, run_in_chunks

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
    models_origin : str or None
        Where the awareness models came from (``trained``, ``cache``, ``model_dir``), if any.
    """

    out_dir: Path
    summary: dict[str, Any]
    wall_s: float
    models_origin: str | None = None

    def report(self) -> str:
        """The table printed at the end of ``cosim run``."""
        return format_report(self.summary, self.wall_s)


def simulate(
    scenario: Scenario, *, progress: bool = False, outputs: RunOutputs | None = None
) -> CompletedRun:
    """Build and run the simulation of ``scenario``; its logs stream to ``outputs`` if given
    (else they are kept in memory and no file is written)."""
    bank: AwarenessBank | None = None
    origin: str | None = None
    if scenario.awareness.enabled:
        models = obtain_models(scenario)
        bank = AwarenessBank(models)
        origin = models.origin
    sim = Simulation(
        scenario,
        outputs.world if outputs is not None else None,
        content_policy=bank,
        frame_subscribers=outputs.frame_subscribers if outputs is not None else (),
        records=outputs,
    )
    motion = MotionRecorder(sim) if scenario.mobility.record_motion else None
    done = CompletedRun(sim, bank, origin, PopulationHistory(sim), motion)
    try:
        run_simulation(sim, scenario, progress)
    finally:
        close_world(sim.world)
    return done


def run_simulation(sim: Simulation, scenario: Scenario, progress: bool) -> None:
    """Run ``sim`` to the scenario's end, with a progress bar if asked."""
    if not progress:
        sim.run()
        return
    # the bar moves by wall time (a chunk of about half a second each), not by 1 % of the run;
    # off a terminal a long run logs an early estimate of its length and its quarters instead
    reporter = RunBar if bars_wanted() else RunLog
    bar = reporter(scenario.name, scenario.scenario.duration_s)
    try:
        run_in_chunks(
            lambda until_s: sim.run(until_s=until_s), 0.0, scenario.scenario.duration_s, bar
        )
    finally:
        bar.close()


def run_scenario(
    scenario: Scenario,
    out_dir: Path,
    *,
    force: bool = False,
    progress: bool = False,
    plots: bool = True,
) -> RunResult:
    """Simulate ``scenario`` and publish its results in ``out_dir`` (see :func:`cosim.api.run`)."""
    start = time.perf_counter()
    with staged_directory(out_dir, force=force) as staging:
        outputs = RunOutputs(scenario, build_world(scenario), staging)
        done = simulate(scenario, progress=progress, outputs=outputs)
        summary = build_summary(done, outputs.aggregates)
        write_run(done, staging, summary, outputs, plots=plots)
    wall_s = time.perf_counter() - start
    logger.info(
        "%s: %.1f s simulated in %.2f s wall", scenario.name, scenario.scenario.duration_s, wall_s
    )
    return RunResult(
        out_dir=out_dir, summary=summary, wall_s=wall_s, models_origin=done.models_origin
    )
