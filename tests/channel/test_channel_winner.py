"""WINNER+ B1 LOS as Sepulcre et al. 2022 use it, against values worked out by hand.

At 5.89 GHz, h = 1.5 m, h_env = 0.5 m: d_BP = 4·1·1·5.89e9/3e8 = 78.533 m, and
near = 22.7 log d + 27 + 20 log 5.89 = 22.7 log d + 42.4023,
far = 40 log d + 7.56 + 2.7 log 5.89 = 40 log d + 9.6393,
free = 20 log d + 46.4 + 20 log(5.89/5) = 20 log d + 47.8229.
"""

from __future__ import annotations

import numpy as np
import pytest

from channel.errors import ChannelParameterError
from channel.registry import build
from channel.winner import WinnerB1LosPathLoss

F = 5.89e9


def test_breakpoint() -> None:
    assert WinnerB1LosPathLoss().breakpoint_m(F) == pytest.approx(78.5333, abs=1e-4)
    assert WinnerB1LosPathLoss(tx_height_m=2.5, rx_height_m=2.5).breakpoint_m(F) == (
        pytest.approx(314.1333, abs=1e-4)
    )


@pytest.mark.parametrize(
    ("d", "loss"),
    [
        (10.0, 67.8229),  # below d_BP the free-space floor binds (near branch 65.1023)
        (50.0, 81.8023),  # floor (near 80.9689)
        (78.0, 85.6648),  # floor (near 85.3529)
        (80.0, 85.8847),  # beyond d_BP, floor still binds (far 85.7629)
        (81.5, 86.0856),  # far branch above the floor (free 86.0461)
        (100.0, 89.6393),
        (200.0, 101.6805),
        (500.0, 117.5981),
        (1000.0, 129.6393),
    ],
)
def test_against_hand_values(d: float, loss: float) -> None:
    got = WinnerB1LosPathLoss().loss_db(np.array([d]), F)[0]
    assert got == pytest.approx(loss, abs=1e-4)


def test_near_branch_without_floor_and_other_heights() -> None:
    model = WinnerB1LosPathLoss(free_space_floor=False)
    np.testing.assert_allclose(
        model.loss_db(np.array([10.0, 50.0, 78.0, 80.0]), F),
        [65.1023, 80.9689, 85.3529, 85.7629],
        atol=1e-4,
    )
    tall = WinnerB1LosPathLoss(tx_height_m=2.5, rx_height_m=2.5)  # h' = 2 m, d_BP = 314 m
    # d = 200 m: near 94.6357 > free 93.8435; d = 500 m: 40·2.69897 + 7.56 − 34.6·0.30103 + 2.0793
    np.testing.assert_allclose(
        tall.loss_db(np.array([200.0, 500.0]), F), [94.6357, 107.1825], atol=1e-4
    )


def test_clamp_below_3_m_and_gain_sign() -> None:
    model = WinnerB1LosPathLoss()
    loss = model.loss_db(np.array([0.5, 1.0, 2.9, 3.0]), F)
    np.testing.assert_allclose(loss, 57.3653, atol=1e-4)
    gain = build("path_loss", "winner_b1", {"tx_antenna_gain_dbi": 2.0}).gain_db(
        np.array([100.0]), F
    )
    assert gain[0] == pytest.approx(-89.6393 + 2.0, abs=1e-4)


def test_rejects_heights_below_the_offset_and_bad_distances() -> None:
    with pytest.raises(ChannelParameterError, match="tx_height_m"):
        WinnerB1LosPathLoss(tx_height_m=0.4)
    with pytest.raises(ChannelParameterError, match="distance_m"):
        WinnerB1LosPathLoss().loss_db(np.array([10.0, np.nan]), F)
