"""Plug-in detectors (``awareness.detector``) inside the bank: an adapter with the MJPF's shape.

The bank drives every filter through ``step_at(index, observation)`` and reads ``step_index``;
:class:`PluginFilter` gives a :class:`agents.detectors.Detector` that shape, calling
``step_gap`` for each lost sample before ``step``, and checks what the plug-in returns. A plug-in
that raises, or returns anything but a number in [0, 1], stops the run with a
:class:`DetectorError` (one line, exit 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from agents.detectors import DetectorSpecError, resolve_detector
from cosim.errors import CosimError

MJPF = "mjpf"
"""The built-in MJPF (the bank's own path)."""


class DetectorError(CosimError):
    """A plug-in detector raised or returned something that is not a score in [0, 1]."""


@dataclass(frozen=True, slots=True)
class DetectorResult:
    """One step of a plug-in detector, with the fields the bank's view log reads."""

    step: int
    theta: float
    discrete_abnormality: float = math.nan
    word: int = -1


class PluginFilter:
    """A fitted plug-in detector with the bank's ``step_at`` / ``step_index`` interface.

    Parameters
    ----------
    spec : str
        ``awareness.detector`` (a built-in name or ``"package.module:Class"``).
    training : (T, d) float array
        The observed vehicle's training series, raw units.
    dt_s : float
    rng : numpy Generator
        The detector's own random stream.
    """

    def __init__(
        self, spec: str, training: NDArray[np.float64], dt_s: float, rng: np.random.Generator
    ) -> None:
        try:
            cls = resolve_detector(spec)
        except DetectorSpecError as exc:
            raise DetectorError(f"awareness.detector: {exc}") from None
        self.spec = spec
        self.step_index = -1
        try:
            self.detector = cls()
            self.detector.fit(np.array(training, dtype=np.float64), dt_s, rng)
        except Exception as exc:  # user code: any failure is reported, not a traceback
            raise DetectorError(
                f"awareness.detector: {spec} failed to fit: {type(exc).__name__}: {exc}"
            ) from None

    def _checked(self, value: object, what: str) -> float:
        try:
            theta = float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            theta = math.nan
        if not 0.0 <= theta <= 1.0:  # also rejects NaN
            raise DetectorError(
                f"awareness.detector: {self.spec}.{what} returned {value!r}, expected a number "
                "in [0, 1]"
            )
        return theta

    def step_at(self, index: int, observation: NDArray[np.float64]) -> list[DetectorResult]:
        """Lost samples up to ``index`` (step_gap), then ``observation`` at ``index`` (step)."""
        out = []
        try:
            for k in range(self.step_index + 1, index):
                self.detector.step_gap(k)
                out.append(DetectorResult(k, math.nan))
            value = self.detector.step(index, np.array(observation, dtype=np.float64))
        except DetectorError:
            raise
        except Exception as exc:  # user code
            raise DetectorError(
                f"awareness.detector: {self.spec} raised {type(exc).__name__}: {exc}"
            ) from None
        self.step_index = index
        out.append(DetectorResult(index, self._checked(value, "step")))
        return out

    @property
    def score(self) -> float:
        """The detector's current score."""
        return self._checked(self.detector.score, "score")
