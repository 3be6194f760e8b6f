"""Typed errors of the co-simulation layer; the CLI maps each to a message and an exit code."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


class CosimError(Exception):
    """Base class of every error cosim reports to a user rather than as a traceback."""


@dataclass(frozen=True, slots=True)
class Problem:
    """One thing wrong with an input, at a dotted key (``"channel.k_factor"``)."""

    key: str
    message: str
    origin: str = ""
    """Where the value came from when not from the file (``"--set"``, ``"--seed"``)."""

    def __str__(self) -> str:
        return f"{self.key}: {self.message}" if self.key else self.message


class ScenarioError(CosimError):
    """A scenario (or sweep) file is missing, malformed or invalid.

    Parameters
    ----------
    source : str
        The file the problems are in (or ``"<overrides>"``).
    problems : iterable of Problem
        Every problem found; validation collects them all before raising.
    """

    def __init__(self, source: str, problems: Iterable[Problem]) -> None:
        self.source = source
        self.problems = list(problems)
        super().__init__("\n".join(f"{p.origin or source}: {p}" for p in self.problems))


class OutputDirectoryError(CosimError):
    """An output directory cannot be used: no name, unwritable, or holding files cosim did not
    write."""


class OutputExistsError(OutputDirectoryError):
    """The output directory already holds results and overwriting was not asked for."""


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM, raised in the main thread so that every ``finally`` runs (staging
    directories are removed, workers stopped) as for Ctrl-C.

    Parameters
    ----------
    signum : int
        The signal (``signal.SIGINT`` = 2, ``signal.SIGTERM`` = 15); the exit code is 128 + it.
    what : str
        What the interrupted command left, for its one line (``"nothing written"``).
    """

    def __init__(self, signum: int = 2, what: str = "") -> None:
        super().__init__(signum, what)
        self.signum = signum
        self.what = what


class ModelFileError(CosimError):
    """A saved model could not be used for this scenario."""


class TrainingError(CosimError):
    """The training scenario does not give the learner what it needs."""
