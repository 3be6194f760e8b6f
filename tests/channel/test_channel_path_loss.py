"""Path-loss models against golden values (paper, Veins) and hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from channel.errors import ChannelParameterError
from channel.path_loss import (
    SPEED_OF_LIGHT_MPS,
    FriisPathLoss,
    LogDistancePathLoss,
    TwoRayGroundPathLoss,
)

F_HZ = 5.9e9
LAMBDA_M = SPEED_OF_LIGHT_MPS / F_HZ


def test_friis_loss_at_1m_is_47_86_db() -> None:
    gain = FriisPathLoss().gain_db(np.array([1.0]), F_HZ)
    assert gain[0] == pytest.approx(-47.86, abs=0.005)


@pytest.mark.parametrize(("distance_m", "veins_gain"), [(2.0, 4.0874e-6), (100.0, 1.634e-9)])
def test_friis_matches_veins_linear_gain(distance_m: float, veins_gain: float) -> None:
    gain = 10.0 ** (FriisPathLoss().gain_db(np.array([distance_m]), F_HZ)[0] / 10.0)
    # Veins' published values carry 5 and 4 significant digits.
    assert gain == pytest.approx(veins_gain, rel=2e-4 if distance_m == 2.0 else 5e-4)


def test_friis_exponent_and_antenna_gains_by_hand() -> None:
    model = FriisPathLoss(path_loss_exponent=2.7, tx_antenna_gain_dbi=3.0, rx_antenna_gain_dbi=2.0)
    d = np.array([0.5, 10.0, 350.0])
    expected = [
        10 * math.log10(LAMBDA_M**2 / ((4 * math.pi) ** 2 * x**2.7)) + 5.0 for x in d.tolist()
    ]
    np.testing.assert_allclose(model.gain_db(d, F_HZ), expected, rtol=0, atol=1e-9)


def test_log_distance_defaults_are_friis_at_1m_then_exponent_3() -> None:
    d = np.array([1.0, 10.0, 100.0, 1000.0])
    expected = -47.8648 - 30.0 * np.log10(d)
    np.testing.assert_allclose(LogDistancePathLoss().gain_db(d, F_HZ), expected, atol=1e-3)


def test_log_distance_reference_loss_and_distance_by_hand() -> None:
    model = LogDistancePathLoss(exponent=2.5, reference_distance_m=10.0, reference_loss_db=40.0)
    d = np.array([1.0, 10.0, 100.0, 1000.0])
    # Below d0 the reference loss applies; 10 n log10(d / d0) beyond.
    np.testing.assert_allclose(model.gain_db(d, F_HZ), [-40.0, -40.0, -65.0, -90.0], atol=1e-12)


def test_log_distance_default_reference_loss_is_friis_at_d0() -> None:
    model = LogDistancePathLoss(exponent=2.0, reference_distance_m=5.0)
    d = np.array([5.0, 50.0, 500.0])
    np.testing.assert_allclose(
        model.gain_db(d, F_HZ), FriisPathLoss().gain_db(d, F_HZ), rtol=0, atol=1e-9
    )


def test_two_ray_crossover_distance_by_hand() -> None:
    model = TwoRayGroundPathLoss(tx_height_m=1.5, rx_height_m=2.0)
    assert model.crossover_distance_m(F_HZ) == pytest.approx(
        4 * math.pi * 1.5 * 2.0 / LAMBDA_M, rel=1e-12
    )
    assert model.crossover_distance_m(F_HZ) == pytest.approx(741.9, abs=0.1)


def test_two_ray_is_friis_below_and_d4_beyond_crossover() -> None:
    model = TwoRayGroundPathLoss(tx_height_m=1.5, rx_height_m=1.5, tx_antenna_gain_dbi=1.0)
    d_c = model.crossover_distance_m(F_HZ)
    near = np.array([1.0, 50.0, 0.99 * d_c])
    np.testing.assert_allclose(
        model.gain_db(near, F_HZ), FriisPathLoss().gain_db(near, F_HZ) + 1.0, atol=1e-9
    )
    far = np.array([1.01 * d_c, 1000.0, 5000.0])
    by_hand = [10 * math.log10(1.5**4 / x**4) + 1.0 for x in far.tolist()]
    np.testing.assert_allclose(model.gain_db(far, F_HZ), by_hand, atol=1e-9)


def test_two_ray_is_continuous_at_crossover_with_slope_change() -> None:
    model = TwoRayGroundPathLoss()
    d_c = model.crossover_distance_m(F_HZ)
    eps = 1e-9
    below, above = model.gain_db(np.array([d_c * (1 - eps), d_c * (1 + eps)]), F_HZ)
    assert abs(below - above) < 1e-6
    # Slopes over a decade either side of d_c: −20 dB/decade (Friis) and −40 dB/decade.
    g = model.gain_db(np.array([d_c / 10.0, d_c, 10.0 * d_c]), F_HZ)
    assert g[1] - g[0] == pytest.approx(-20.0, abs=1e-9)
    assert g[2] - g[1] == pytest.approx(-40.0, abs=1e-9)


@pytest.mark.parametrize("model", [FriisPathLoss(), LogDistancePathLoss(), TwoRayGroundPathLoss()])
@pytest.mark.parametrize("bad", [0.0, -3.0, float("nan")])
def test_non_positive_distance_raises_typed_error(model: object, bad: float) -> None:
    with pytest.raises(ChannelParameterError) as info:
        model.gain_db(np.array([10.0, bad, 20.0]), F_HZ)  # type: ignore[attr-defined]
    assert info.value.problems[0][0] == "distance_m"
    assert "> 0 m" in info.value.problems[0][1]


def test_non_positive_frequency_raises() -> None:
    with pytest.raises(ChannelParameterError, match="freq_hz"):
        FriisPathLoss().gain_db(np.array([10.0]), 0.0)


@pytest.mark.parametrize(
    ("factory", "key"),
    [
        (lambda: FriisPathLoss(path_loss_exponent=0.0), "path_loss_exponent"),
        (lambda: FriisPathLoss(path_loss_exponent=-2.0), "path_loss_exponent"),
        (lambda: LogDistancePathLoss(reference_distance_m=0.0), "reference_distance_m"),
        (lambda: TwoRayGroundPathLoss(rx_height_m=-1.0), "rx_height_m"),
        (lambda: FriisPathLoss(tx_antenna_gain_dbi=float("inf")), "tx_antenna_gain_dbi"),
    ],
)
def test_out_of_range_parameters_raise_naming_the_key(factory: object, key: str) -> None:
    with pytest.raises(ChannelParameterError) as info:
        factory()  # type: ignore[operator]
    assert [k for k, _ in info.value.problems] == [key]
