"""Versioned stages: v1 plug-ins run unchanged through the v2 call and in a run; the vectorised
correlated update equals a per-link loop; a run with every new stage is reproducible."""

from __future__ import annotations

import cmath
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.special import j0

from channel.correlated_fading import CorrelatedRicianFading
from channel.link_state import LinkState, vehicle_keys
from channel.path_loss import SPEED_OF_LIGHT_MPS
from channel.registry import build
from channel.stages import LinkBatch, StatelessFading, as_link_fading
from cosim.net.link_stages import LinkStages
from cosim.net.links import FadingDraws

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"


@pytest.fixture(autouse=True)
def examples_on_path(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.syspath_prepend(str(EXAMPLES))


def links(n: int, t: float, d: np.ndarray, v_rx: np.ndarray) -> LinkBatch:
    return LinkBatch(
        t, 9, np.arange(n, dtype=np.int64), d, 12.0, v_rx, np.zeros(2), np.zeros((n, 2)),
        5.9e9, 0.0, np.zeros(n),
    )  # fmt: skip


def test_v1_plugin_through_the_adapter_is_unchanged() -> None:
    weibull = build("fading", "weibull_fading:WeibullFading", {"shape": 1.6})
    adapted = as_link_fading(weibull, np.random.Generator(np.random.PCG64(3)))
    assert isinstance(adapted, StatelessFading)
    state = LinkState((), 1, 0)
    batch = links(50, 0.0, np.full(50, 10.0), np.zeros(50))
    got = np.concatenate(
        [adapted.link_power_gain(batch, state.rows(9, batch.rx_keys)) for _ in range(3)]
    )
    direct = np.concatenate(
        [
            weibull.power_gain(rng, 50)
            for rng in [np.random.Generator(np.random.PCG64(3))]
            for _ in range(3)
        ]
    )
    np.testing.assert_array_equal(got, direct)


def test_v1_fading_in_link_stages_draws_what_fading_draws_draws() -> None:
    """Turning shadowing on does not change a stateless model's fading draws."""
    weibull = build("fading", "weibull_fading:WeibullFading", {"shape": 1.6})
    n = 6
    plain = FadingDraws(weibull, [np.random.Generator(np.random.PCG64(i)) for i in range(n)], n)
    staged = LinkStages(
        weibull, build("shadowing", "log_normal", {}),
        [np.random.Generator(np.random.PCG64(i)) for i in range(n)],
        [f"car{i}" for i in range(n)], lambda: 0.0, 5.9e9, 5,
    )  # fmt: skip
    staged.on_motion(np.arange(2 * n, dtype=float).reshape(n, 2), np.zeros(n))
    for sender in (0, 3, 0, 5):
        zeta, _ = plain.next_row(sender)
        zeta_s, db_s = staged.next_row(sender)
        shadow_db = db_s - 10 * np.log10(zeta)
        np.testing.assert_allclose(zeta_s, zeta * 10 ** (shadow_db / 10), rtol=1e-12)
        assert np.all(np.abs(shadow_db) < 6 * 3.0)


@pytest.mark.parametrize("subsets", [False, True])
def test_correlated_rician_equals_a_per_link_loop(subsets: bool) -> None:
    """The vectorised step against a loop over links; with ``subsets`` each frame reaches a
    random subset of the receivers in random order (lags differ per link, some links new)."""
    n, k = 40, 2.0
    model = CorrelatedRicianFading(k_factor=k)
    state = LinkState(model.state_fields, 11, 0)
    loop_state = LinkState(model.state_fields, 11, 0)  # only for the same draws
    rng = np.random.Generator(np.random.PCG64(0))
    g = [0j] * n
    last: list = [None] * n  # type: ignore[type-arg]
    los, dif = math.sqrt(k / (k + 1)), math.sqrt(1 / (k + 1))
    t = 0.0
    for _ in range(12 if subsets else 6):
        t += float(rng.uniform(0.0, 0.004))
        d = rng.uniform(5.0, 300.0, n)
        v = rng.uniform(0.0, 40.0, n)
        batch = links(n, t, d, v)
        if subsets:
            pick = rng.permutation(n)[: int(rng.integers(1, n + 1))]
            batch = batch._replace(
                rx_keys=batch.rx_keys[pick], distance_m=d[pick], rx_speed_mps=v[pick],
                rx_position_m=batch.rx_position_m[pick], rx_travelled_m=np.zeros(pick.size),
            )  # fmt: skip
        else:
            pick = np.arange(n)
        zeta = model.link_power_gain(batch, state.rows(9, batch.rx_keys))
        w = loop_state.rows(9, batch.rx_keys).normals()
        f1 = 12.0 * 5.9e9 / SPEED_OF_LIGHT_MPS
        for j, i in enumerate(pick.tolist()):
            f2 = float(v[i]) * 5.9e9 / SPEED_OF_LIGHT_MPS
            rho = (
                0.0
                if last[i] is None
                else float(
                    j0(2 * math.pi * f1 * (t - last[i])) * j0(2 * math.pi * f2 * (t - last[i]))
                )
            )
            g[i] = rho * g[i] + math.sqrt(1 - rho * rho) * complex(w[j])
            last[i] = t
            h = (
                los * cmath.exp(-2j * math.pi * float(d[i]) * 5.9e9 / SPEED_OF_LIGHT_MPS)
                + dif * g[i]
            )
            assert zeta[j] == pytest.approx(abs(h) ** 2, rel=1e-9, abs=1e-12)


def test_run_with_every_new_stage_is_reproducible(tmp_path: Path) -> None:
    from cosim.cli import main

    scenario = Path(__file__).resolve().parents[2] / "scenarios" / "parked_pair.toml"
    args = ["run", str(scenario), "--no-progress", "--set", "scenario.duration_s=5",
            "--set", "channel.fading=correlated_rician", "--set", "channel.shadowing=log_normal",
            "--set", "channel.post_reception=gilbert_elliott", "--set", "channel.doppler_hz=20.0",
            "--set", "channel.path_loss=winner_b1"]  # fmt: skip
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    frames_a = (tmp_path / "a" / "frames.csv").read_bytes()
    assert frames_a == (tmp_path / "b" / "frames.csv").read_bytes()
    assert frames_a.count(b"\n") > 90


def test_vehicle_keys_are_the_state_keys() -> None:
    keys = vehicle_keys(["leader", "follower"])
    assert keys.dtype == np.int64 and keys[0] != keys[1]


def test_a_reused_slot_inherits_no_state() -> None:
    """With fading off the row is the shadowing: a→b keeps its value while nobody moves; the
    vehicle that takes over slot 2 gets a fresh pair state."""
    rngs = [np.random.Generator(np.random.PCG64(i)) for i in range(3)]
    stages = LinkStages(
        build("fading", "none", {}), build("shadowing", "log_normal", {}), rngs,
        ["a", "b", "c"], lambda: 0.0, 5.9e9, 1,
    )  # fmt: skip
    stages.on_motion(np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]]), np.zeros(3))
    first = stages.next_row(0)[1]
    np.testing.assert_array_equal(stages.next_row(0)[1], first)
    stages.set_vehicle_ids(["a", "b", "d"])
    after = stages.next_row(0)[1]
    assert after[1] == first[1]
    assert after[2] != first[2]


class _ConstantFading:
    """A v2 fading stage returning fixed gains (for the run-time guard)."""

    state_fields: tuple[str, ...] = ()

    def __init__(self, value: float) -> None:
        self.value = value

    def link_power_gain(self, links: LinkBatch, rows: object) -> np.ndarray:
        out = np.ones(links.size)
        out[1] = self.value
        return out


class _ConstantShadowing:
    """A v2 shadowing stage returning fixed dB values (for the run-time guard)."""

    state_fields: tuple[str, ...] = ()

    def __init__(self, value: float) -> None:
        self.value = value

    def link_shadow_db(self, links: LinkBatch, rows: object) -> np.ndarray:
        out = np.zeros(links.size)
        out[2] = self.value
        return out


def _stages(fading: object, shadowing: object) -> LinkStages:
    rngs = [np.random.Generator(np.random.PCG64(i)) for i in range(4)]
    stages = LinkStages(
        fading,
        shadowing,
        rngs,
        ["a", "b", "c", "d"],
        lambda: 0.0,
        5.9e9,
        1,  # type: ignore[arg-type]
    )
    stages.on_motion(np.arange(8, dtype=float).reshape(4, 2), np.zeros(4))
    return stages


@pytest.mark.parametrize(
    ("fading", "shadow", "stage", "what"),
    [
        (math.nan, 0.0, "fading", "non-finite"),
        (math.inf, 0.0, "fading", "non-finite"),
        (-1.0, 0.0, "fading", "negative"),
        (1.0, math.nan, "shadowing", "non-finite"),
        (1.0, math.inf, "shadowing", "non-finite"),
        (1.0, -math.inf, "shadowing", "non-finite"),
        (0.0, math.nan, "shadowing", "non-finite"),
    ],
)
def test_guard_names_the_stage_at_fault(
    fading: float, shadow: float, stage: str, what: str
) -> None:
    """The two-reduction good path of ``next_row`` falls back to the per-stage checks."""
    from channel.errors import ChannelStageError

    stages = _stages(_ConstantFading(fading), _ConstantShadowing(shadow))
    with pytest.raises(ChannelStageError, match=what) as info:
        stages.next_row(0)
    assert info.value.stage == stage


def test_zero_gain_is_minus_inf_db_not_an_error() -> None:
    for shadowing in (_ConstantShadowing(2.0), build("shadowing", "none", {})):
        gain, db = _stages(_ConstantFading(0.0), shadowing).next_row(0)
        assert gain[1] == 0.0 and db[1] == -math.inf
        assert np.all(np.isfinite(db[[0, 2, 3]]))
        np.testing.assert_allclose(gain[[0, 2, 3]], 10 ** (db[[0, 2, 3]] / 10), rtol=1e-12)
