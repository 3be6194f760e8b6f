"""``cosim sweep``: parameter sweeps over scenarios, run resumably on a pool or Dask, aggregated.

Entry point: :func:`run_sweep`. The pieces: :mod:`~cosim.sweep.spec` (sweep files),
:mod:`~cosim.sweep.expand` (configurations, runs, keys), :mod:`~cosim.sweep.executors`,
:mod:`~cosim.sweep.execute` (resumable execution), :mod:`~cosim.sweep.directory` (whose a
`DIR` is, its lock and leftovers), :mod:`~cosim.sweep.aggregate` (mean and CI),
:mod:`~cosim.sweep.tables` and :mod:`~cosim.sweep.figures`.
"""

from cosim.sweep.aggregate import MissingRunError, mean_ci
from cosim.sweep.execute import (
    SweepIncompleteError,
    SweepInterrupted,
    SweepLockedError,
    SweepOutputError,
    SweepResult,
    run_plan,
    run_sweep,
)
from cosim.sweep.executors import ExecutorError, make_executor
from cosim.sweep.expand import expand
from cosim.sweep.spec import load_sweep

__all__ = [
    "ExecutorError",
    "MissingRunError",
    "SweepIncompleteError",
    "SweepInterrupted",
    "SweepLockedError",
    "SweepOutputError",
    "SweepResult",
    "expand",
    "load_sweep",
    "make_executor",
    "mean_ci",
    "run_plan",
    "run_sweep",
]
