"""The worked plug-in in docs/examples (Weibull fading) loads by "module:Class" and is right."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from channel.errors import ChannelParameterError
from channel.link import Channel
from channel.protocols import FadingModel
from channel.registry import build, parameters

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"
SPEC = "weibull_fading:WeibullFading"
Z = 4.5


@pytest.fixture(autouse=True)
def examples_on_path(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.syspath_prepend(str(EXAMPLES))


def test_example_lists_its_parameters() -> None:
    assert parameters("fading", SPEC) == {
        "shape": (float, 2.0, "envelope Weibull shape β (dimensionless, > 0; 2 = Rayleigh)")
    }


@pytest.mark.parametrize("beta", [1.2, 2.0, 3.5])
def test_example_moments(beta: float) -> None:
    model = build("fading", SPEC, {"shape": beta})
    assert isinstance(model, FadingModel)
    n = 200_000
    zeta = model.power_gain(np.random.default_rng(5), n)
    g1 = math.gamma(1 + 2 / beta)
    e2 = math.gamma(1 + 4 / beta) / g1**2
    e4 = math.gamma(1 + 8 / beta) / g1**4
    assert abs(zeta.mean() - 1.0) < Z * math.sqrt((e2 - 1) / n)
    assert abs((zeta**2).mean() - e2) < Z * math.sqrt((e4 - e2**2) / n)


def test_example_shape_2_is_rayleigh() -> None:
    zeta = build("fading", SPEC, {"shape": 2}).power_gain(np.random.default_rng(6), 50_000)
    assert stats.kstest(zeta, stats.expon.cdf).pvalue > 1e-3


def test_example_through_channel_matches_its_outage_closed_form() -> None:
    beta, margin_db, n = 1.6, 10.0, 400_000
    channel = Channel.from_names("friis", SPEC, "threshold", fading_params={"shape": beta})
    # Mean power 10 dB above the 3 Mbps sensitivity (−85 dBm) with 20 dBm and Friis.
    distance_m = 10 ** ((20.0 - 47.86482345 - (-85.0 + margin_db)) / 20)
    rng = np.random.default_rng(9)
    rx = channel.rx_power_dbm(20.0, np.full(n, distance_m), 5.9e9, rng)
    lost = ~channel.decide(rx, np.zeros(n), 3.0, 74, rng).decoded
    g = 10 ** (-margin_db / 10)
    expected = -math.expm1(-((g * math.gamma(1 + 2 / beta)) ** (beta / 2)))
    assert abs(lost.mean() - expected) < Z * math.sqrt(expected * (1 - expected) / n)


def test_example_rejects_bad_shape_naming_the_key() -> None:
    with pytest.raises(ChannelParameterError) as info:
        build("fading", SPEC, {"shape": -1.0, "scale": 2.0})
    problems = dict(info.value.problems)
    assert set(problems) == {"shape", "scale"}
    assert "> 0" in problems["shape"]
    assert "valid parameters: shape" in problems["scale"]
