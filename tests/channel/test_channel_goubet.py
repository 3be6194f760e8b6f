"""The Goubet et al. 2015 frame-error curve as Sepulcre et al. 2022 tabulate it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from channel.goubet import eb_n0_db, frame_error_rate


@pytest.mark.parametrize(
    ("rate_mbps", "shift_db"),
    [(6.0, 10 * math.log10(10 / 6)), (18.0, 10 * math.log10(10 / 18)), (27.0, -4.3136)],
)
def test_eb_n0_is_sinr_shifted_by_bandwidth_over_bit_rate(
    rate_mbps: float, shift_db: float
) -> None:
    assert eb_n0_db(np.array([10.0]), rate_mbps)[0] == pytest.approx(10.0 + shift_db, abs=1e-4)


@pytest.mark.parametrize(
    ("eb_n0", "fer"),
    [
        (-3.0, 1.0),  # below the curve: always lost
        (5.0, 1.0),
        (7.5, 0.7),  # halfway between (5 dB, 1) and (10 dB, 0.4)
        (10.0, 0.4),
        (12.5, (0.4 + 0.015) / 2),
        (17.0, 0.015 + 0.4 * (0.004 - 0.015)),
        (35.0, 1e-3),
        (60.0, 1e-3),  # the floor of the published curve
    ],
)
def test_frame_error_rate_interpolates_the_published_points(eb_n0: float, fer: float) -> None:
    assert frame_error_rate(np.array([eb_n0]))[0] == pytest.approx(fer, rel=1e-12)


def test_frame_error_rate_is_non_increasing_and_keeps_nan() -> None:
    x = np.linspace(-10, 50, 601)
    fer = frame_error_rate(x)
    assert np.all(np.diff(fer) <= 0) and fer.min() == 1e-3
    assert math.isnan(frame_error_rate(np.array([math.nan]))[0])
