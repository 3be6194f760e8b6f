"""Airtime, inter-frame spaces and propagation delay against the standard's numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from channel.errors import ChannelParameterError
from cosim.net.edca import ACCESS_CATEGORIES, access_category
from cosim.net.phy import SIFS_S, SLOT_S, airtime_s, airtime_us, propagation_delay_s

# The standard's table for a 74-byte PSDU at 10 MHz (µs).
AIRTIME_74B_US = {3.0: 248, 4.5: 184, 6.0: 144, 9.0: 112, 12.0: 96, 18.0: 80, 24.0: 72, 27.0: 64}


@pytest.mark.parametrize(("rate_mbps", "expected_us"), sorted(AIRTIME_74B_US.items()))
def test_airtime_of_74_bytes_matches_the_standard_table(rate_mbps: float, expected_us: int) -> None:
    assert airtime_us(74, rate_mbps) == expected_us
    assert airtime_s(74, rate_mbps) == pytest.approx(expected_us * 1e-6, abs=1e-15)


# Hand-computed: bits = 16 + 8 L + 6, symbols = ceil(bits / N_DBPS), T = 40 + 8 symbols.
@pytest.mark.parametrize(
    ("size_bytes", "rate_mbps", "expected_us"),
    [
        (0, 27.0, 48),  # 22 bits -> 1 symbol
        (1, 3.0, 56),  # 30 / 24 -> 2 symbols
        (100, 12.0, 112),  # 822 / 96 = 8.56 -> 9
        (200, 4.5, 408),  # 1622 / 36 = 45.06 -> 46
        (300, 9.0, 312),  # 2422 / 72 = 33.6 -> 34
        (1500, 6.0, 2048),  # 12022 / 48 = 250.5 -> 251
        (2304, 18.0, 1072),  # 18454 / 144 = 128.2 -> 129
        (26, 24.0, 56),  # 230 / 192 = 1.2 -> 2
    ],
)
def test_airtime_other_sizes_against_hand_computed_formula(
    size_bytes: int, rate_mbps: float, expected_us: int
) -> None:
    bits = 16 + 8 * size_bytes + 6
    n_dbps = {3.0: 24, 4.5: 36, 6.0: 48, 9.0: 72, 12.0: 96, 18.0: 144, 24.0: 192, 27.0: 216}
    by_formula = 40 + 8 * math.ceil(bits / n_dbps[rate_mbps])
    assert by_formula == expected_us
    assert airtime_us(size_bytes, rate_mbps) == expected_us


def test_airtime_rejects_a_rate_80211p_does_not_have_and_a_negative_size() -> None:
    with pytest.raises(ChannelParameterError):
        airtime_s(74, 11.0)
    with pytest.raises(ValueError, match="size_bytes"):
        airtime_s(-1, 6.0)


def test_slot_sifs_and_aifs_per_access_category() -> None:
    assert SLOT_S == 13e-6
    assert SIFS_S == 32e-6
    expected_us = {"AC_BK": 32 + 9 * 13, "AC_BE": 32 + 6 * 13, "AC_VI": 32 + 3 * 13, "AC_VO": 58}
    for name, us in expected_us.items():
        assert access_category(name).aifs_s == pytest.approx(us * 1e-6, abs=1e-15)
    assert {n: (a.cw_min, a.cw_max) for n, a in ACCESS_CATEGORIES.items()} == {
        "AC_BK": (15, 1023),
        "AC_BE": (15, 1023),
        "AC_VI": (7, 15),
        "AC_VO": (3, 7),
    }
    with pytest.raises(ValueError, match="AC_BE"):
        access_category("AC_XX")


def test_propagation_delay_is_distance_over_c() -> None:
    d = np.array([0.0, 1.0, 299.792458, 1000.0])
    expected_s = [0.0, 1 / 299_792_458, 1e-6, 1000.0 / 299_792_458]
    np.testing.assert_allclose(propagation_delay_s(d), expected_s, rtol=1e-15)
