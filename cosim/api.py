"""The public Python API behind the CLI: load, validate, run and describe."""

from __future__ import annotations

from pathlib import Path

import channel
from cosim.awareness.models import ModelSet, cache_key, save_models, train_models
from cosim.config.scenario import Scenario, load_scenario, read_toml
from cosim.errors import ScenarioError
from cosim.run import RunResult, run_scenario

__all__ = [
    "ModelSet",
    "RunResult",
    "Scenario",
    "default_out_dir",
    "describe_channels",
    "is_sweep_file",
    "load_scenario",
    "run",
    "train",
    "validate_sweep",
]


def default_out_dir(scenario: Scenario, seed: int | None = None) -> Path:
    """``results/<scenario>/``, or ``results/<scenario>-seed<N>/`` when a seed was given."""
    name = scenario.name if seed is None else f"{scenario.name}-seed{seed}"
    return Path("results") / name


def is_sweep_file(path: str | Path) -> bool:
    """True when ``path`` is a sweep file: a ``[sweep]`` table and no ``[scenario]`` table.

    A file that cannot be read or parsed is not a sweep file here: loading it as a scenario
    reports the problem.
    """
    try:
        table = read_toml(Path(path))
    except ScenarioError:
        return False
    return "sweep" in table and "scenario" not in table


def validate_sweep(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> str:
    """Validate a sweep file and every scenario it expands to; return a one-line description.

    ``overrides`` assign the sweep file's own keys (``sweep.seeds=1``,
    ``fixed.scenario.duration_s=10``).

    Raises
    ------
    ScenarioError
        Any problem of the sweep file, of an override or of an expanded scenario.
    """
    from cosim.sweep.expand import expand
    from cosim.sweep.spec import load_sweep

    plan = expand(load_sweep(path, overrides))
    n_config, n_seeds = len(plan.configurations), len(plan.spec.seeds)
    return (
        f"{path}: valid sweep ({plan.spec.name}: {n_config} configurations × {n_seeds} "
        f"seed{'s' if n_seeds != 1 else ''} = {len(plan.runs)} runs, base {plan.spec.base.name})"
    )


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
        Show progress: a bar on a terminal; otherwise, for a long run, an early estimate of its
        length and a line per quarter (``cosim.progress.run`` log lines).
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
