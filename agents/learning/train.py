"""Offline learning of a switching DBN from one vehicle's observation series."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from agents.learning.errors import LearningError
from agents.learning.gng import GNGConfig, fit_gng, nearest_node
from agents.learning.model import DBNModel
from agents.learning.normalisation import check_observations, fit_bounds
from agents.learning.null_force import null_force_filter
from agents.learning.words import (
    build_words,
    compact_letters,
    mean_dwell_steps,
    node_gaussians,
    one_step_error_var,
    transition_matrix,
    word_dynamics,
)
from agents.noise_scale import noise_reference

FloatArray = NDArray[np.float64]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrainConfig:
    """Parameters of :func:`train`. Variances are in normalised units (raw / training span).

    Attributes
    ----------
    state_gng, derivative_gng : GNGConfig
        The two GNG-U (the paper: 35 nodes each).
    state_feature_weights : (float, float)
        Weights (w_X, w_Ẋ) of the min-max normalised state and derivative halves in the feature
        vector clustered by the state GNG. Default (1, 0): states only.
    derivative_feature_weights : (float, float)
        Same for the derivative GNG. Default (0.15, 0.85), as the public code of this line:
        mostly the derivative, a little of the state so dynamics are state-dependent.
    null_force_process_var, null_force_obs_var : float
        Noise variances of the null-force initial filter.
    state_cov_floor_var : float
        Added to every state-letter covariance, normalised².
    derivative_cov_floor_var : float
        Added to every derivative-letter covariance, (1/s)².
    process_floor_pos_var, process_floor_rate_var : float
        Diagonal floor of each word's process noise Q, position block (normalised²) and rate block
        ((1/s)²). The position floor is a guard, far below the one-step errors (1e-8 is 4 mm
        on a 38 m track; the former 1e-5, 0.12 m, tripled the carts' position errors and made
        position irrelevant to θ).
    innovation_floor_var : float
        Added to the training one-step error variance stored as ``innovation_var``, normalised².
        Only a guard against a zero variance: it must stay far below the errors (a floor of
        1e-5 is a 0.12 m standard deviation on a 38 m track, three times the carts' errors).
    column_names : sequence of str, optional
        Names of the observed columns (default c0, c1, ...).
    """

    state_gng: GNGConfig = field(default_factory=GNGConfig)
    derivative_gng: GNGConfig = field(default_factory=GNGConfig)
    state_feature_weights: tuple[float, float] = (1.0, 0.0)
    derivative_feature_weights: tuple[float, float] = (0.15, 0.85)
    null_force_process_var: float = 1e-2
    null_force_obs_var: float = 1e-6
    state_cov_floor_var: float = 1e-5
    derivative_cov_floor_var: float = 1e-4
    process_floor_pos_var: float = 1e-8
    process_floor_rate_var: float = 1e-4
    innovation_floor_var: float = 1e-10
    column_names: Sequence[str] | None = None

    def __post_init__(self) -> None:
        for name in ("state_feature_weights", "derivative_feature_weights"):
            w = getattr(self, name)
            if len(w) != 2 or min(w) < 0.0 or max(w) <= 0.0:
                raise LearningError(f"expected {name} = two non-negative weights, got {w}")
        for name in (
            "null_force_process_var",
            "null_force_obs_var",
            "state_cov_floor_var",
            "derivative_cov_floor_var",
            "process_floor_pos_var",
            "process_floor_rate_var",
            "innovation_floor_var",
        ):
            if not getattr(self, name) > 0.0:
                raise LearningError(f"expected {name} > 0, got {getattr(self, name)}")


def _features(
    states: FloatArray, rates_unit: FloatArray, weights: tuple[float, float]
) -> FloatArray:
    parts = [w * x for w, x in zip(weights, (states, rates_unit), strict=True) if w > 0.0]
    return np.hstack(parts)


@dataclass(frozen=True)
class TrainingFeatures:
    """What the two GNGs cluster, from one training series (T - 1 rows each).

    Attributes
    ----------
    states : (T - 1, d) float array
        Null-force filtered states X, normalised units.
    rates : (T - 1, d) float array
        Derivatives Ẋ, normalised units per second.
    state_features, derivative_features : (T - 1, m) float arrays
        The weighted feature vectors of the state and the derivative GNG.
    """

    states: FloatArray
    rates: FloatArray
    state_features: FloatArray
    derivative_features: FloatArray


def training_features(
    observations: FloatArray, dt_s: float, config: TrainConfig
) -> TrainingFeatures:
    """Normalise, null-force filter and weight one raw series (T, d) as :func:`train` does."""
    raw = check_observations(observations, min_rows=3)
    z = fit_bounds(raw).normalise(raw)
    nf = null_force_filter(z, config.null_force_process_var, config.null_force_obs_var)
    states = nf.states[1:]
    rates = nf.innovations[1:] / dt_s
    rates_unit = fit_bounds(rates).normalise(rates)
    return TrainingFeatures(
        states=states,
        rates=rates,
        state_features=_features(states, rates_unit, config.state_feature_weights),
        derivative_features=_features(states, rates_unit, config.derivative_feature_weights),
    )


def train(
    observations: FloatArray, dt_s: float, config: TrainConfig, rng: np.random.Generator
) -> DBNModel:
    """Learn a switching DBN (vocabularies, words, dynamics, transitions) from one series.

    Parameters
    ----------
    observations : (T, d) float array
        Raw observations at a uniform sampling period, e.g. columns x_m, y_m, steering_rad,
        power_w. T >= 3, finite.
    dt_s : float
        Sampling period, s.
    config : TrainConfig
    rng : numpy Generator
        Drives both GNGs; the same seed gives a bit-identical model.

    Returns
    -------
    DBNModel
    """
    raw = check_observations(observations, min_rows=3)
    if not dt_s > 0.0:
        raise LearningError(f"expected a positive sampling period dt_s, got {dt_s}")
    d = raw.shape[1]
    names = list(config.column_names) if config.column_names else [f"c{i}" for i in range(d)]
    if len(names) != d:
        raise LearningError(f"expected {d} column names, got {len(names)}")

    bounds = fit_bounds(raw)
    features = training_features(raw, dt_s, config)
    states, rates = features.states, features.rates
    state_feat, deriv_feat = features.state_features, features.derivative_features

    state_cb = fit_gng(state_feat, config.state_gng, rng)
    deriv_cb = fit_gng(deriv_feat, config.derivative_gng, rng)
    state_letters, _ = compact_letters(nearest_node(state_feat, state_cb.nodes)[0])
    deriv_letters, _ = compact_letters(nearest_node(deriv_feat, deriv_cb.nodes)[0])
    n_s = int(state_letters.max()) + 1
    n_d = int(deriv_letters.max()) + 1

    state_g = node_gaussians(states, state_letters, n_s, config.state_cov_floor_var)
    deriv_g = node_gaussians(rates, deriv_letters, n_d, config.derivative_cov_floor_var)
    words = build_words(state_letters, deriv_letters, n_d)
    n_w = words.state_letter.shape[0]
    control, process_cov = word_dynamics(
        rates,
        words.of_sample,
        n_w,
        dt_s,
        config.process_floor_pos_var,
        config.process_floor_rate_var,
    )
    logger.info("trained DBN: %d state letters, %d derivative letters, %d words", n_s, n_d, n_w)
    return DBNModel(
        dt_s=dt_s,
        column_names=np.asarray(names, dtype=np.str_),
        bounds_low=bounds.low,
        bounds_span=bounds.span,
        state_means=state_g.means,
        state_covs=state_g.covs,
        state_counts=state_g.counts,
        derivative_means=deriv_g.means,
        derivative_covs=deriv_g.covs,
        derivative_counts=deriv_g.counts,
        word_state_letter=words.state_letter,
        word_derivative_letter=words.derivative_letter,
        word_counts=np.bincount(words.of_sample, minlength=n_w).astype(np.int64),
        word_control=control,
        word_process_cov=process_cov,
        transition=transition_matrix(words.of_sample, n_w),
        word_mean_dwell_steps=mean_dwell_steps(words.of_sample, n_w),
        innovation_var=one_step_error_var(rates, words.of_sample, control, dt_s)
        + config.innovation_floor_var,
        noise_reference=noise_reference(bounds.normalise(raw)) + config.innovation_floor_var,
    )
