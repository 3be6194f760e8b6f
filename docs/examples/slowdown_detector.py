"""An example detector plug-in: "abnormal" = moving more slowly than in normal driving.

Use it in a scenario when this directory is on ``sys.path`` (e.g.
``PYTHONPATH=docs/examples cosim run ...``)::

    [awareness]
    enabled = true
    training = "perimeter_monitoring.toml"
    detector = "slowdown_detector:SlowdownDetector"

It needs the x and y columns first in ``awareness.observe`` (the default). It satisfies
:class:`agents.detectors.Detector`: ``fit`` on the observed vehicle's training series, ``step``
per delivered observation, ``step_gap`` per lost one, ``score`` at any time.
"""

from __future__ import annotations

import numpy as np


class SlowdownDetector:
    """θ = 1 − (distance moved per sample) / (its training mean), clipped to [0, 1]."""

    def __init__(self) -> None:
        self.mean_step_m = 1.0
        self.last_xy: np.ndarray | None = None
        self.last_index = -1
        self._score = 0.0

    def fit(self, training: np.ndarray, dt_s: float, rng: np.random.Generator) -> None:
        steps = np.hypot(*np.diff(training[:, :2], axis=0).T)
        self.mean_step_m = float(np.mean(steps))

    def step(self, index: int, observation: np.ndarray) -> float:
        xy = np.asarray(observation[:2], dtype=float)
        if self.last_xy is not None:
            per_sample = float(np.hypot(*(xy - self.last_xy))) / (index - self.last_index)
            self._score = float(np.clip(1.0 - per_sample / self.mean_step_m, 0.0, 1.0))
        self.last_xy, self.last_index = xy, index
        return self._score

    def step_gap(self, index: int) -> None:
        """A lost sample: nothing to do (the next step divides by the samples elapsed)."""

    @property
    def score(self) -> float:
        return self._score
