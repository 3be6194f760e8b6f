"""The public Python API behind the CLI: load, validate, run and describe."""

from __future__ import annotations

from pathlib import Path

import channel
from cosim.awareness.models import ModelSet, cache_key, save_models, train_models
from cosim.config.scenario import Scenario, load_scenario
from cosim.run import RunResult, run_scenario

__all__ = [
    "ModelSet",
    "RunResult",
    "Scenario",
    "describe_channels",
    "load_scenario",
    "run",
    "train",
]


def run(
    scenario: Scenario,
    out_dir: str | Path,
    *,
    force: bool = False,
    progress: bool = False,
    plots: bool = True,
) -> RunResult:
    """Simulate ``scenario`` and write its results to ``out_dir`` atomically.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario (see :func:`load_scenario`).
    out_dir : str or Path
        Results directory; refused if it already holds results unless ``force``.
    force : bool
        Replace existing results.
    progress : bool
        Show a progress bar (on a terminal).
    plots : bool
        Draw the PNG figures (sweeps skip them: the tables and CSVs hold the numbers).
    """
    return run_scenario(scenario, Path(out_dir), force=force, progress=progress, plots=plots)


def train(scenario: Scenario, out_dir: str | Path, *, force: bool = False) -> ModelSet:
    """Learn one DBN per vehicle of a training ``scenario`` and save them to ``out_dir``.

    The learning keys (``awareness.observe``, ``state_nodes``, ``derivative_nodes``) are read
    from the training scenario's own ``[awareness]`` table.
    """
    models = train_models(scenario, scenario.awareness)
    save_models(models, Path(out_dir), force=force, key=cache_key(scenario, scenario.awareness))
    return models


def describe_channels() -> str:
    """Text listing every registered channel model per stage with its parameters."""
    return channel.describe()
