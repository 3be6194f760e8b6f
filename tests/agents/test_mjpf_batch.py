"""Stepping MJPFs together (agents.mjpf_batch.step_many) equals stepping them one by one."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from agents import mjpf_batch
from agents.mjpf import MJPF, MJPFConfig, PositionNoise, SupportCache
from agents.mjpf_batch import step_many
from tests.agents.learning.synthetic import standard_scenario
from tests.agents.test_mjpf_reference import assert_same


def filters_and_inputs(
    config: MJPFConfig, count: int, seed: int
) -> tuple[list[MJPF], list[list[np.ndarray | None]]]:
    """``count`` filters of one model (own streams, some sharing one) and their observations.

    The filters share one :class:`SupportCache` (a small one, so entries are also dropped).

    Each filter sees the stop run from its own start with its own losses (and a NaN row), so
    the batch mixes initialised and uninitialised filters, observed and lost steps, and
    diverging noise scales λ.
    """
    sc = standard_scenario()
    obs = sc.stop_run.observations
    rng = np.random.default_rng(seed)
    filters, inputs = [], []
    cache = SupportCache(size=8)  # shared by the batch; each loop copy gets its own
    for b in range(count):
        stream = np.random.default_rng(1000 + b % 3)  # some filters share a stream (CRN)
        filters.append(MJPF(sc.model, 40, stream, config, cache))
        start = 280 + 7 * b
        seq: list[np.ndarray | None] = []
        for k in range(180):
            z = obs[start + k].copy()
            if k == 50 + b:
                z[1] = np.nan
            seq.append(None if rng.random() < 0.15 or k < b else z)
        inputs.append(seq)
    return filters, inputs


@pytest.mark.parametrize(
    "config",
    [
        MJPFConfig(),  # the shipped defaults: every observed step takes the batch path
        MJPFConfig(noise_window=25),
        MJPFConfig(position_noise=PositionNoise.WORD),  # delegated to the scalar step
        MJPFConfig(jump_probability=0.03),  # likewise
    ],
)
def test_step_many_equals_the_loop_bit_for_bit(
    config: MJPFConfig, monkeypatch: pytest.MonkeyPatch
) -> None:
    batched: list[int] = []
    inner = mjpf_batch._step_batch

    def counting(filters: list[MJPF], zns: list[np.ndarray]) -> list:  # type: ignore[type-arg]
        batched.append(len(filters))
        return inner(filters, zns)

    monkeypatch.setattr(mjpf_batch, "_step_batch", counting)
    batch, inputs = filters_and_inputs(config, 6, seed=3)
    loop = [copy.deepcopy(f) for f in batch]
    n_steps = len(inputs[0])
    for k in range(n_steps):
        # a different subset of the filters steps at each round
        chosen = [b for b in range(len(batch)) if (k + b) % 4 != 0]
        got = step_many([batch[b] for b in chosen], [inputs[b][k] for b in chosen])
        want = [loop[b].step(inputs[b][k]) for b in chosen]
        for g, w in zip(got, want, strict=True):
            assert_same(g, w)
    for f, g in zip(batch, loop, strict=True):
        np.testing.assert_array_equal(f.means, g.means)
        np.testing.assert_array_equal(f.log_weights, g.log_weights)
        np.testing.assert_array_equal(f.particle_position_covs(), g.particle_position_covs())
        np.testing.assert_array_equal(f.noise_scale, g.noise_scale)
        assert f.rng.bit_generator.state == g.rng.bit_generator.state
    batch_path = config.position_noise is PositionNoise.POOLED and config.jump_probability == 0
    assert (sum(batched) > 300) == batch_path  # most observed steps went through the batch
    cache = batch[0].support_cache
    assert cache is not None and cache.hits > 0 and cache.misses > 0


def test_step_many_rejects_mismatched_inputs() -> None:
    batch, _ = filters_and_inputs(MJPFConfig(), 2, seed=1)
    with pytest.raises(ValueError, match="one observation per filter"):
        step_many(batch, [None])
    with pytest.raises(ValueError, match="distinct"):
        step_many([batch[0], batch[0]], [None, None])
