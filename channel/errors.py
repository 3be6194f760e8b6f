"""Typed errors of the channel package."""

from __future__ import annotations

from collections.abc import Iterable


class ChannelParameterError(ValueError):
    """One or more channel parameters are invalid.

    Parameters
    ----------
    problems : iterable of (key, message)
        Every problem found, each naming the parameter (relative key, e.g. ``"k_factor"``) and
        what was expected. Callers that know where the parameters came from (a scenario file)
        prefix the keys with their dotted path.
    """

    def __init__(self, problems: Iterable[tuple[str, str]]) -> None:
        self.problems: list[tuple[str, str]] = list(problems)
        super().__init__("; ".join(f"{key}: {msg}" for key, msg in self.problems))


class UnknownModelError(ChannelParameterError):
    """A model name is neither registered nor an importable ``"package.module:Class"``."""


class ChannelStageError(ChannelParameterError):
    """A model misbehaved during a run: it raised, or returned a wrong shape or bad values.

    Parameters
    ----------
    stage : str
        The stage (``"path_loss"``, ``"shadowing"``, ``"fading"``, ``"reception"``).
    model : str
        The model, as ``package.module:Class``.
    what : str
        What was wrong.
    """

    def __init__(self, stage: str, model: str, what: str) -> None:
        self.stage = stage
        self.model = model
        self.what = what
        super().__init__([(stage, f"model {model}: {what}")])
        # SimPy re-raises a failed process's exception as type(exc)(*exc.args): keep it rebuildable
        self.args = (stage, model, what)

    def __str__(self) -> str:
        return f"{self.stage}: model {self.model}: {self.what}"
