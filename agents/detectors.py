"""Abnormality detectors other than the MJPF: the plug-in Protocol and a Kalman baseline.

A detector scores one observed vehicle for one observer. The co-simulation makes one per
(observer, observed) pair at any time in a run, fits it on the observed vehicle's training
series (normal driving, raw units, the ``awareness.observe`` columns) with its own random stream,
then feeds it, in sample order, every delivered observation (:meth:`Detector.step`) and every
lost sample (:meth:`Detector.step_gap`). Its current score (θ in [0, 1], higher = more abnormal)
is readable at any time (:attr:`Detector.score`); an abnormality-only frame carries that score
(and no word: non-MJPF detectors have none).

``awareness.detector`` names the built-in ``"mjpf"`` (the default, :mod:`agents.mjpf`), the
built-in ``"kalman"`` (:class:`KalmanInnovationDetector`) or a plug-in class as
``"package.module:Class"`` (see ``docs/examples/slowdown_detector.py``).
"""

from __future__ import annotations

import importlib
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

PROTOCOL_MEMBERS = ("fit", "step", "step_gap", "score")
"""What a detector class must have."""


class DetectorSpecError(ValueError):
    """An ``awareness.detector`` value does not name a usable detector class."""


@runtime_checkable
class Detector(Protocol):
    """One observer's abnormality detector of one observed vehicle."""

    def fit(self, training: FloatArray, dt_s: float, rng: np.random.Generator) -> None:
        """Learn from the observed vehicle's normal training series (T, d), raw units."""

    def step(self, index: int, observation: FloatArray) -> float:
        """Process the observation (d,) of sample ``index``; return the new score in [0, 1]."""

    def step_gap(self, index: int) -> None:
        """Sample ``index`` was lost: advance without an observation (score unchanged)."""

    @property
    def score(self) -> float:
        """The current score θ in [0, 1] (0 before the first observation)."""


class KalmanInnovationDetector:
    """Baseline: one constant-velocity Kalman filter per column, θ from its normalised innovation.

    State per column ``[z, ż]``; piecewise-constant acceleration noise of variance ``q`` and
    observation noise ``r`` per column, fitted on the training series by a moment match of its
    second differences ``Δ²z``: white observation noise of variance r gives them a lag-1
    autocovariance of −4r and a variance of 6r, the acceleration roughly q Δt⁴ more. The score of an
    observation is θ = 1 − exp(−NIS / c) with NIS = yᵀS⁻¹y the normalised innovation squared
    over the d columns: 0 for a perfect prediction, → 1 far from it. The scale c is set in
    :meth:`fit` so that the mean θ over the training run is :data:`NORMAL_THETA` (the paper's
    normal level, as the MJPF's calibration does): a constant-velocity model is far from
    consistent on a track with corners, so c = 8d (θ ≈ 0.12 at NIS = d) would leave normal θ
    near 0.6. A lost sample is predicted only. No random numbers are drawn.
    """

    def __init__(self) -> None:
        self._dt = 0.1
        self._q = np.ones(1)
        self._r = np.ones(1)
        self._x: FloatArray | None = None
        self._p = np.zeros((1, 2, 2))
        self._score = 0.0

    def fit(self, training: FloatArray, dt_s: float, rng: np.random.Generator) -> None:
        """Fit q and r per column from the training series (T ≥ 4, d)."""
        z = np.asarray(training, dtype=np.float64)
        if z.ndim != 2 or z.shape[0] < 4 or not np.all(np.isfinite(z)):
            raise ValueError(f"expected a finite (T >= 4, d) training series, got {z.shape}")
        d2 = np.diff(z, n=2, axis=0)
        centred = d2 - d2.mean(axis=0)
        var = np.mean(centred**2, axis=0)
        lag1 = np.mean(centred[1:] * centred[:-1], axis=0)
        r = np.clip(-lag1 / 4.0, 1e-12 + 1e-6 * var, None)
        q = np.clip((var - 6.0 * r) / dt_s**4, 1e-6 * var / dt_s**4 + 1e-12, None)
        self._dt, self._q, self._r = float(dt_s), q, r
        self._scale = 8.0 * z.shape[1]
        self._x = None
        nis = np.array([self._nis(row) for row in z[1:]])
        self._scale = scale_for_mean(nis, NORMAL_THETA)
        self._x = None
        self._score = 0.0

    def _predict(self) -> None:
        if self._x is None:
            return
        dt = self._dt
        f = np.array([[1.0, dt], [0.0, 1.0]])
        g = np.array([[0.25 * dt**4, 0.5 * dt**3], [0.5 * dt**3, dt**2]])
        self._x = self._x @ f.T
        self._p = f @ self._p @ f.T + self._q[:, None, None] * g

    def _nis(self, z: FloatArray) -> float:
        """Predict and update with ``z``; the normalised innovation squared (0 at the start)."""
        if self._x is None:
            self._x = np.stack([z, np.zeros_like(z)], axis=1)
            self._p = np.zeros((z.size, 2, 2))
            self._p[:, 0, 0] = self._r
            self._p[:, 1, 1] = 1e3 * self._r / self._dt**2
            return 0.0
        self._predict()
        s = self._p[:, 0, 0] + self._r
        y = z - self._x[:, 0]
        nis = float(np.sum(y**2 / s))
        gain = self._p[:, :, 0] / s[:, None]
        self._x = self._x + gain * y[:, None]
        self._p = self._p - gain[:, :, None] * self._p[:, 0, None, :]
        return nis

    def step(self, index: int, observation: FloatArray) -> float:
        """Predict, update with ``observation`` (d,) and score it."""
        nis = self._nis(np.asarray(observation, dtype=np.float64))
        self._score = float(-np.expm1(-nis / self._scale))
        return self._score

    def step_gap(self, index: int) -> None:
        """Predict through a lost sample."""
        self._predict()

    @property
    def score(self) -> float:
        """The last score."""
        return self._score


NORMAL_THETA = 0.2
"""Mean θ the Kalman baseline's scale gives on its own training run (the paper's level)."""


def scale_for_mean(nis: FloatArray, target: float) -> float:
    """The c with mean(1 − exp(−nis / c)) = target (bisection on log c; nis ≥ 0, not all 0)."""
    lo, hi = -30.0, 30.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        mean = float(np.mean(-np.expm1(-nis / np.exp(mid))))
        lo, hi = (mid, hi) if mean > target else (lo, mid)
    return float(np.exp(0.5 * (lo + hi)))


BUILTIN = {"kalman": KalmanInnovationDetector}
"""Built-in plug-in detectors by name (the MJPF, ``"mjpf"``, is the bank's own path)."""


def resolve_detector(spec: str) -> type:
    """The detector class of a built-in name or a ``"package.module:Class"`` string.

    Raises
    ------
    DetectorSpecError
        Unknown name, a module that does not import, a missing attribute, not a class, or a
        class without the Protocol's members.
    """
    if spec in BUILTIN:
        return BUILTIN[spec]
    module_name, colon, class_name = spec.partition(":")
    if not colon or not module_name or not class_name:
        raise DetectorSpecError(
            f"expected 'mjpf', one of {sorted(BUILTIN)} or 'package.module:Class', got {spec!r}"
        )
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # any import failure of user code is a configuration problem
        raise DetectorSpecError(
            f"cannot import {module_name!r}: {type(exc).__name__}: {exc}"
        ) from None
    obj: Any = module
    for part in class_name.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            raise DetectorSpecError(f"module {module_name!r} has no attribute {class_name!r}")
    if not isinstance(obj, type):
        raise DetectorSpecError(f"{spec!r} is not a class")
    missing = [m for m in PROTOCOL_MEMBERS if not hasattr(obj, m)]
    if missing:
        raise DetectorSpecError(
            f"{spec!r} does not satisfy the Detector protocol: missing {', '.join(missing)}"
        )
    return obj
