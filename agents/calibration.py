"""Calibration of the learner and filter settings on normal driving only.

The procedure sees two normal runs — the training run and a held-out normal run (the training
scenario with another seed) — and never an abnormal one. Its criteria cannot be won by a
detector that sees nothing:

1. **Derivative nodes: word dwell times.** A word should be a regime the filter can follow for
   more than one sample. For each state count, the derivative count is the largest of
   :data:`DERIVATIVE_GRID` whose words last at least :data:`MIN_MEDIAN_DWELL_STEPS` samples
   (sample-weighted median run length, worst vehicle). More derivative letters than that split
   the derivative noise of steering and power into words that change every sample.
2. **State nodes, observation noise scale and jump probability: held-out one-step predictive
   log-likelihood** ln p(z_k | z_<k) (the filter's own mixture density of the next
   observation), averaged over the held-out run and the vehicles, on
   :data:`STATE_GRID` × :data:`SCALE_GRID` × :data:`JUMP_GRID`, subject to one constraint:
   the held-out mean θ of every vehicle is at most :data:`PAPER_NORMAL_THETA`, the paper's
   normal level. Without it the likelihood prefers an R narrower than the one-step errors,
   where θ (the Hellinger distance between prior and likelihood, dominated then by their
   different widths) is ≈ 0.8 on normal driving and the paper's threshold (2 × the normal
   mean) is above 1. The constraint fixes θ's scale; within it the likelihood chooses.
3. **Noise-adaptation window: held-out one-step predictive log-likelihood** at the values of
   1–2, over the windows N > 0 of :data:`WINDOW_GRID` (samples), same θ constraint. Whether
   to adapt at all is a design decision, not asked of this criterion: the held-out run has the
   training noise, so a filter fitted to that noise is best on it by construction, and no
   run with the training noise can reward robustness to other noise (measured: 10.460 nats
   without adaptation against 10.338 – 10.353 with it, 1 % less). What the criterion can
   judge is the estimator's cost when there is nothing to adapt to — the median's sampling
   noise above 1 widens R at random — which falls as the window grows. 0 (off) is chosen only
   when :attr:`Grids.window` holds nothing else.
4. **The quantisation-error knee** (Kneedle on the QE of each GNG over :data:`STATE_GRID`) is
   computed and reported but does not choose: on the carts' data it lies at 20 state nodes,
   whose held-out likelihood is lower than that of the count chosen in 2 (35).

Every value and every criterion on its grid is returned (:class:`CalibrationReport`), so the
choice can be read and checked.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from agents.abnormality import Aggregate
from agents.learning.gng import GNGConfig, fit_gng, nearest_node
from agents.learning.model import DBNModel
from agents.learning.train import TrainConfig, train, training_features
from agents.mjpf import MJPFConfig, run

FloatArray = NDArray[np.float64]

STATE_GRID = (10, 20, 35, 45)
"""State-GNG node counts tried."""
DERIVATIVE_GRID = (2, 3, 4, 6, 8, 10, 15, 20, 35)
"""Derivative-GNG node counts tried (from the largest down until the dwell condition holds)."""
SCALE_GRID = (2.0, 4.0, 8.0, 16.0)
"""R as multiples of the training one-step error variance (factors of 2: the choice is stable)."""
JUMP_GRID = (0.0, 0.002, 0.005, 0.02)
"""Jump probabilities ε tried."""
WINDOW_GRID = (300, 600, 1200, 2400)
"""Noise-adaptation windows tried, samples (30 s to 4 min at 10 Hz); 0 = off is skipped
when any other is given (see step 3 of the module docstring)."""
PAPER_NORMAL_THETA = 0.2
"""The paper's mean θ on normal driving; the paper's threshold 0.4 is twice it."""
MIN_MEDIAN_DWELL_STEPS = 2.0
"""Sample-weighted median time in a word the node counts must allow, samples."""


class CalibrationError(ValueError):
    """The calibration cannot proceed (e.g. no grid point meets the θ constraint)."""


@dataclass(frozen=True)
class Grids:
    """The candidate values the procedure searches (defaults: the module's grids)."""

    state: tuple[int, ...] = STATE_GRID
    derivative: tuple[int, ...] = DERIVATIVE_GRID
    scale: tuple[float, ...] = SCALE_GRID
    jump: tuple[float, ...] = JUMP_GRID
    window: tuple[int, ...] = WINDOW_GRID


@dataclass(frozen=True)
class GridPoint:
    """Held-out criteria of one (scale, ε) setting.

    Attributes
    ----------
    state_nodes, derivative_nodes : int
    obs_noise_scale, jump_probability : float
    log_likelihood : float
        Mean one-step predictive log density over the held-out samples and vehicles, nats.
    mean_theta : tuple of float
        Held-out mean θ of each vehicle's model on its own run.
    """

    state_nodes: int
    derivative_nodes: int
    obs_noise_scale: float
    jump_probability: float
    log_likelihood: float
    mean_theta: tuple[float, ...]
    noise_window: int = 0

    @property
    def admissible(self) -> bool:
        """True when every vehicle's held-out mean θ is at most the paper's normal level."""
        return max(self.mean_theta) <= PAPER_NORMAL_THETA


@dataclass(frozen=True)
class CalibrationReport:
    """Chosen values and the criteria behind them.

    Attributes
    ----------
    state_nodes, derivative_nodes : int
    obs_noise_scale, jump_probability : float
    noise_window : int
    state_qe : tuple of float
        Quantisation error of the state GNG at each count of the state grid, summed over
        vehicles; ``state_knee`` is the Kneedle knee of that curve (reported, not used).
    median_dwell_steps : dict of (int, int) to float
        Sample-weighted median word dwell (worst vehicle) per (state, derivative) count tried.
    grid : tuple of GridPoint
        Stage 2 (``noise_window`` 0).
    window_grid : tuple of GridPoint
        Stage 3, at the values of stage 2.
    """

    state_nodes: int
    derivative_nodes: int
    obs_noise_scale: float
    jump_probability: float
    noise_window: int
    state_qe: tuple[float, ...]
    state_knee: int
    median_dwell_steps: dict[tuple[int, int], float]
    grid: tuple[GridPoint, ...]
    window_grid: tuple[GridPoint, ...]


def knee_index(x: Sequence[float], y: Sequence[float]) -> int:
    """Kneedle knee of a decreasing curve: index farthest below its normalised chord.

    Both axes are mapped to [0, 1]; for a decreasing curve the chord runs from (0, 1) to (1, 0)
    and the knee maximises ``(1 - x̂) - ŷ``. Ties go to the smaller index.
    """
    xs = np.asarray(x, dtype=np.float64)
    ys = np.asarray(y, dtype=np.float64)
    if xs.size < 3 or ys.shape != xs.shape:
        raise CalibrationError(f"expected at least 3 points of equal length, got {xs.size}")
    xn = (xs - xs[0]) / (xs[-1] - xs[0])
    span = ys.max() - ys.min()
    yn = (ys - ys.min()) / span if span > 0.0 else np.zeros_like(ys)
    return int(np.argmax((1.0 - xn) - yn))


def median_dwell_steps(model: DBNModel) -> float:
    """Median over training samples of their word's mean run length (samples)."""
    dwell = np.asarray(model.word_mean_dwell_steps)
    return float(np.median(np.repeat(dwell, np.asarray(model.word_counts))))


def quantisation_errors(
    features: Sequence[FloatArray],
    counts: Sequence[int],
    rng_for: Callable[[int, int], np.random.Generator],
) -> tuple[float, ...]:
    """QE of a GNG-U fitted with each node count, summed over the vehicles' feature arrays.

    ``rng_for(vehicle, count)`` gives the generator of each fit.
    """
    out = []
    for count in counts:
        total = 0.0
        for v, feat in enumerate(features):
            codebook = fit_gng(feat, GNGConfig(max_nodes=count), rng_for(v, count))
            total += float(np.mean(nearest_node(feat, codebook.nodes)[1]))
        out.append(total)
    return tuple(out)


def heldout_point(
    models: Sequence[DBNModel],
    heldout: Sequence[FloatArray],
    config: MJPFConfig,
    n_particles: int,
    rng_for: Callable[[int], np.random.Generator],
) -> GridPoint:
    """Filter each vehicle's held-out run with its own model; mean log-likelihood and θ."""
    lls: list[float] = []
    thetas: list[float] = []
    for v, (model, series) in enumerate(zip(models, heldout, strict=True)):
        result = run(model, series, n_particles, rng_for(v), config)
        lls.append(float(np.nanmean(result.log_likelihood)))
        thetas.append(float(np.nanmean(result.theta)))
    scale = config.obs_noise_scale
    return GridPoint(
        state_nodes=models[0].state_means.shape[0],
        derivative_nodes=models[0].derivative_means.shape[0],
        obs_noise_scale=float(np.mean(np.asarray(scale, dtype=np.float64))),
        jump_probability=config.jump_probability,
        log_likelihood=float(np.mean(lls)),
        mean_theta=tuple(thetas),
        noise_window=config.noise_window,
    )


def with_nodes(base: TrainConfig, state_nodes: int, derivative_nodes: int) -> TrainConfig:
    """``base`` with the two GNG node budgets replaced."""
    return replace(
        base,
        state_gng=replace(base.state_gng, max_nodes=state_nodes),
        derivative_gng=replace(base.derivative_gng, max_nodes=derivative_nodes),
    )


def calibrate(
    training: Mapping[str, FloatArray],
    heldout: Mapping[str, FloatArray],
    dt_s: float,
    base: TrainConfig,
    *,
    model_rng: Callable[[int], np.random.Generator],
    fit_rng: Callable[[int, int], np.random.Generator],
    filter_rng: Callable[[int], np.random.Generator],
    n_particles: int,
    aggregate: Aggregate = Aggregate.MINIMUM,
    grids: Grids | None = None,
) -> CalibrationReport:
    """Run the procedure of this module on raw normal series (one (T, d) array per vehicle).

    Parameters
    ----------
    training, heldout : mapping of vehicle name to (T, d) float array
        Raw observations of the training run and of the held-out normal run, same vehicles.
    dt_s : float
        Sampling period, s.
    base : TrainConfig
        Learner settings other than the node counts.
    model_rng : callable
        ``model_rng(vehicle)``: a fresh generator equal to the one the run's learner uses for
        that vehicle, so the models calibrated are the models a run learns.
    fit_rng : callable
        ``fit_rng(vehicle, count)``: generator of each QE-curve fit.
    filter_rng : callable
        ``filter_rng(vehicle)``: a fresh generator for each held-out filter run.
    n_particles : int
    aggregate : Aggregate
        θ aggregation the constraint is evaluated with.
    grids : Grids, optional
        Candidate values (default: the module's grids).

    Returns
    -------
    CalibrationReport

    Raises
    ------
    CalibrationError
        When no candidate meets the θ constraint.
    """
    g = grids if grids is not None else Grids()
    names = list(training)
    feats = [training_features(training[n], dt_s, base) for n in names]
    state_qe = quantisation_errors([f.state_features for f in feats], g.state, fit_rng)
    series = [heldout[n] for n in names]
    dwell: dict[tuple[int, int], float] = {}
    points: list[GridPoint] = []
    for state_nodes in g.state:
        for derivative_nodes in sorted(g.derivative, reverse=True):
            config = with_nodes(base, state_nodes, derivative_nodes)
            models = [train(training[n], dt_s, config, model_rng(v)) for v, n in enumerate(names)]
            dwell[(state_nodes, derivative_nodes)] = min(median_dwell_steps(m) for m in models)
            if dwell[(state_nodes, derivative_nodes)] >= MIN_MEDIAN_DWELL_STEPS:
                break
        points.extend(
            replace(
                heldout_point(
                    models,
                    series,
                    MJPFConfig(
                        obs_noise_scale=scale,
                        jump_probability=eps,
                        aggregate=aggregate,
                        noise_window=0,
                    ),
                    n_particles,
                    filter_rng,
                ),
                state_nodes=state_nodes,
                derivative_nodes=derivative_nodes,
            )
            for scale in g.scale
            for eps in g.jump
        )
    admissible = [p for p in points if p.admissible]
    if not admissible:
        raise CalibrationError(
            f"no setting of the grid keeps the held-out mean θ at or below {PAPER_NORMAL_THETA}"
        )
    best = max(admissible, key=lambda p: p.log_likelihood)
    config = with_nodes(base, best.state_nodes, best.derivative_nodes)
    models = [train(training[n], dt_s, config, model_rng(v)) for v, n in enumerate(names)]
    windows = [w for w in g.window if w > 0] or [0]
    window_points = tuple(
        heldout_point(
            models,
            series,
            MJPFConfig(
                obs_noise_scale=best.obs_noise_scale,
                jump_probability=best.jump_probability,
                aggregate=aggregate,
                noise_window=window,
            ),
            n_particles,
            filter_rng,
        )
        for window in windows
    )
    chosen = max(
        (p for p in window_points if p.admissible),
        key=lambda p: p.log_likelihood,
        default=None,
    )
    if chosen is None:
        raise CalibrationError(
            f"no noise window keeps the held-out mean θ at or below {PAPER_NORMAL_THETA}"
        )
    return CalibrationReport(
        state_nodes=best.state_nodes,
        derivative_nodes=best.derivative_nodes,
        obs_noise_scale=best.obs_noise_scale,
        jump_probability=best.jump_probability,
        noise_window=chosen.noise_window,
        state_qe=state_qe,
        state_knee=g.state[knee_index(g.state, state_qe)],
        median_dwell_steps=dwell,
        grid=tuple(points),
        window_grid=window_points,
    )
