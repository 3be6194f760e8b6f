"""The optimised MJPF step gives the reference step's floats bit for bit (see mjpf_reference).

Both filters start from the same rng state and see the same observations (gaps, a NaN row, the
emergency stop that moves the noise scale λ); every output and the whole particle state must be
equal, not close: one different rounding would move resampling decisions and then θ.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

from agents.abnormality import Aggregate
from agents.mjpf import MJPF, MJPFConfig, PositionNoise, StepResult
from agents.noise_scale import NoiseScaleEstimator, column_median
from tests.agents.learning.synthetic import standard_scenario
from tests.agents.mjpf_reference import ReferenceMJPF, ReferenceNoiseScale

FIELDS = ("step", "observed", "word", "theta", "discrete_abnormality", "effective_sample_size",
          "resampled", "log_likelihood", "predicted_state", "updated_state")  # fmt: skip


def assert_same(got: StepResult, want: StepResult) -> None:
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)


@pytest.mark.parametrize(
    ("noise", "jump", "window", "agg"),
    [
        (PositionNoise.POOLED, 0.0, 2400, Aggregate.MINIMUM),  # the shipped defaults
        (PositionNoise.POOLED, 0.02, 30, Aggregate.WEIGHTED_MEAN),  # the window wraps
        (PositionNoise.WORD, 0.0, 40, Aggregate.MAP),
        (PositionNoise.WORD, 0.05, 2400, Aggregate.MINIMUM),
        (PositionNoise.POOLED, 0.0, 0, Aggregate.MINIMUM),  # no noise adaptation
    ],
)
def test_optimised_step_equals_the_reference_bit_for_bit(
    noise: PositionNoise, jump: float, window: int, agg: Aggregate
) -> None:
    sc = standard_scenario()
    obs = sc.stop_run.observations[300:520].copy()
    obs[57] = np.nan  # a sample without a finite value: predicted through, like a gap
    config = MJPFConfig(
        position_noise=noise, jump_probability=jump, noise_window=window, aggregate=agg
    )
    rng = np.random.default_rng(7)
    fast = MJPF(sc.model, 60, copy.deepcopy(rng), config)
    slow = ReferenceMJPF(sc.model, 60, copy.deepcopy(rng), config)
    n_rescaled = n_resampled = 0
    k = 0
    while k < obs.shape[0]:
        lost = k % 7 == 3 or 100 <= k < 104
        z = None if lost else obs[k]
        got, want = fast.step_at(k, z), slow.step_at(k, z)
        assert len(got) == len(want)
        for g, w in zip(got, want, strict=True):
            assert_same(g, w)
            n_resampled += int(w.resampled)
        n_rescaled += int(not np.array_equal(fast.noise_scale, np.ones(fast.d)))
        np.testing.assert_array_equal(fast.words, slow.words)
        np.testing.assert_array_equal(fast.means, slow.means)
        np.testing.assert_array_equal(fast.log_weights, slow.log_weights)
        np.testing.assert_array_equal(fast.particle_position_covs(), slow.particle_position_covs())
        np.testing.assert_array_equal(fast.obs_cov, slow.obs_cov)
        k += 3 if k % 11 == 5 else 1  # also jump over samples (a lost frame: step_at predicts)
    assert n_resampled >= 5
    assert (n_rescaled > 0) == (window > 0)  # λ moved, so R, Q and the letters were rebuilt


@pytest.mark.parametrize("window", [1, 2, 7, 50, 400])
def test_incremental_median_equals_the_partition_on_random_data(window: int) -> None:
    rng = np.random.default_rng(window)
    ref = np.array([0.3, 0.01, 2.0])
    z = rng.normal(0.0, [1.0, 0.1, 3.0], size=(1500, 3))
    z[:, 1] = np.round(z[:, 1], 2)  # ties in the window
    z[700:720, 2] = 5.0  # a constant stretch: zero second differences, many equal values
    fast = NoiseScaleEstimator(ref, window, min_samples=5)
    slow = ReferenceNoiseScale(ref, window, min_samples=5)
    for k in range(z.shape[0]):
        if rng.random() < 0.08:
            continue  # a lost sample restarts the chain of second differences
        np.testing.assert_array_equal(fast.push(k, z[k]), slow.push(k, z[k]))
    # the sorted columns hold exactly the window's values
    n = min(fast._count, window)
    assert fast._sorted is not None
    for j, column in enumerate(fast._sorted):
        np.testing.assert_array_equal(column, np.sort(fast._buffer[j, :n]))
    np.testing.assert_array_equal(fast._median(n), column_median(fast._buffer[:, :n]))
    np.testing.assert_array_equal(fast._median(n), np.median(fast._buffer[:, :n], axis=1))


def test_a_non_finite_value_falls_back_to_the_partition() -> None:
    ref = np.array([1.0, 1.0])
    fast = NoiseScaleEstimator(ref, 10, min_samples=3)
    slow = ReferenceNoiseScale(ref, 10, min_samples=3)
    rng = np.random.default_rng(1)
    for k in range(60):
        z = rng.normal(size=2) * 10.0
        if k == 20:
            z[0] = 1e200  # its square overflows to inf; the next second differences give nan
        np.testing.assert_array_equal(fast.push(k, z), slow.push(k, z))
    assert fast._sorted is None
