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
        super().__init__("\n".join(f"{source}: {p}" for p in self.problems))


class OutputExistsError(CosimError):
    """The output directory already holds results and overwriting was not asked for."""


class ModelFileError(CosimError):
    """A saved model could not be used for this scenario."""


class TrainingError(CosimError):
    """The training scenario does not give the learner what it needs."""
