"""The operating threshold on θ and the filter settings of a run, from ``[awareness]``.

``awareness.threshold`` is a number, ``"paper"`` (twice the mean θ of the held-out normal run:
the paper's 0.4 = 2 × its normal level 0.2) or ``"false_alarm:q"`` (the value exceeded by a
fraction q of the held-out normal samples). The held-out normal run is the training scenario
with another seed (``awareness.heldout_seed_offset``), stored with the models; each vehicle's
model filters its own held-out series with the run's filter settings, so every observed vehicle
gets its own threshold, reported per pair in ``summary.json``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from agents.abnormality import Aggregate
from agents.learning.model import DBNModel
from agents.mjpf import MJPFConfig, PositionNoise, run
from cosim.awareness.models import SET_VERSION, ModelSet
from cosim.awareness.plugins import MJPF, PluginFilter
from cosim.config.awareness_section import FALSE_ALARM_PREFIX, AwarenessSection
from cosim.engine.seeds import Purpose, Role, Streams
from cosim.errors import ModelFileError

PAPER_FACTOR = 2.0
"""The paper's threshold is this multiple of the mean θ on normal driving."""


@dataclass(frozen=True)
class ThresholdRule:
    """A parsed ``awareness.threshold``.

    Attributes
    ----------
    kind : str
        ``"fixed"``, ``"paper"`` or ``"false_alarm"``.
    value : float
        The fixed threshold, or the false-alarm fraction q (unused for ``"paper"``).
    """

    kind: str
    value: float = 0.0

    @classmethod
    def parse(cls, threshold: float | str) -> ThresholdRule:
        """The rule of a validated ``awareness.threshold`` value."""
        if isinstance(threshold, float | int):
            return cls("fixed", float(threshold))
        if threshold == "paper":
            return cls("paper")
        return cls("false_alarm", float(threshold[len(FALSE_ALARM_PREFIX) :]))

    @property
    def needs_heldout(self) -> bool:
        """True when the threshold is derived from the held-out normal run."""
        return self.kind != "fixed"

    def apply(self, heldout_theta: NDArray[np.float64] | None) -> float:
        """The threshold, given the held-out normal θ of the observed vehicle's model."""
        if self.kind == "fixed":
            return self.value
        if heldout_theta is None:
            raise ValueError(f"the {self.kind} threshold needs a held-out normal θ series")
        finite = heldout_theta[np.isfinite(heldout_theta)]
        if self.kind == "paper":
            return PAPER_FACTOR * float(np.mean(finite))
        return float(np.quantile(finite, 1.0 - self.value))


def mjpf_config(awareness: AwarenessSection, model: DBNModel) -> MJPFConfig:
    """The filter settings of ``[awareness]`` for one model (absolute noise is normalised)."""
    obs_var: tuple[float, ...] | None = None
    if awareness.obs_noise_std:
        std = np.asarray(awareness.obs_noise_std, dtype=np.float64)
        obs_var = tuple(float(v) for v in (std / np.asarray(model.bounds_span)) ** 2)
    return MJPFConfig(
        obs_noise_scale=awareness.obs_noise_scale,
        obs_noise_var=obs_var,
        aggregate=Aggregate(awareness.aggregate),
        position_noise=PositionNoise(awareness.position_noise),
        jump_probability=awareness.jump_probability,
        noise_window=awareness.noise_window,
    )


def heldout_theta(
    models: Sequence[DBNModel],
    heldout: Sequence[NDArray[np.float64]],
    awareness: AwarenessSection,
    heldout_seed: int,
    names: Sequence[str],
) -> list[NDArray[np.float64]]:
    """θ of each vehicle's model on its own held-out normal series (NaN where initialising).

    The filters draw from the held-out run's own streams (training role, filter purpose), so the
    threshold does not depend on the evaluated run's seed.
    """
    streams = Streams(heldout_seed, Role.TRAINING)
    return [
        run(
            model,
            series,
            awareness.n_particles,
            streams.generator(Purpose.FILTER, name),
            mjpf_config(awareness, model),
        ).theta
        for name, model, series in zip(names, models, heldout, strict=True)
    ]


def operating_thresholds(models: ModelSet, awareness: AwarenessSection) -> list[float]:
    """One threshold per vehicle of ``models`` (the observed vehicle's), by ``awareness.threshold``.

    Raises
    ------
    ModelFileError
        The rule needs the held-out normal run and the model set has none (an older layout).
    """
    rule = ThresholdRule.parse(awareness.threshold)
    if not rule.needs_heldout:
        return [rule.value] * len(models.models)
    if models.heldout is None:
        raise ModelFileError(
            f"{models.source or 'models'}: model set version {models.set_version} carries no "
            f"held-out normal run, which awareness.threshold = {awareness.threshold!r} needs "
            f"(version {SET_VERSION}); learn the models again with cosim train, or set "
            "awareness.threshold to a number"
        )
    columns = models.column_indices()
    series = [np.asarray(h)[:, columns] for h in models.heldout]
    if awareness.detector == MJPF:
        thetas = heldout_theta(models.models, series, awareness, models.heldout_seed, models.names)
    else:
        thetas = plugin_heldout_theta(models, series, awareness)
    return [rule.apply(theta) for theta in thetas]


def plugin_heldout_theta(
    models: ModelSet, heldout: Sequence[NDArray[np.float64]], awareness: AwarenessSection
) -> list[NDArray[np.float64]]:
    """θ of a plug-in detector, fitted on each vehicle's training run, on its held-out run."""
    streams = Streams(models.heldout_seed, Role.TRAINING)
    out = []
    for name, model, series, training in zip(
        models.names, models.models, heldout, plugin_training(models, awareness), strict=True
    ):
        filt = PluginFilter(
            awareness.detector, training, model.dt_s, streams.generator(Purpose.FILTER, name)
        )
        out.append(np.array([filt.step_at(k, row)[-1].theta for k, row in enumerate(series)]))
    return out


def plugin_training(models: ModelSet, awareness: AwarenessSection) -> list[NDArray[np.float64]]:
    """Each vehicle's training series (observed columns) for fitting plug-in detectors."""
    if models.training is None:
        raise ModelFileError(
            f"{models.source or 'models'}: model set version {models.set_version} carries no "
            f"training series, which awareness.detector = {awareness.detector!r} is fitted on "
            f"(version {SET_VERSION}); learn the models again with cosim train"
        )
    columns = models.column_indices()
    return [np.asarray(t)[:, columns] for t in models.training]
