"""The NIST error-rate model against ns-3's published golden values.

ns-3's ``wifi-error-rate-models-test.cc`` (WifiErrorRateModelsTestCaseNist) checks
``GetChunkSuccessRate`` for a 2000-byte frame (16000 bits) at 20 MHz OFDM rates; the same
modulation and code rate is the 802.11p rate at half the number: 6 → 3 Mbps (BPSK ½),
9 → 4.5 (BPSK ¾), 12 → 6 (QPSK ½), 18 → 9 (QPSK ¾), 24 → 12 (16QAM ½), 36 → 18 (16QAM ¾),
48 → 24 (64QAM ⅔), 54 → 27 (64QAM ¾). Tolerances are ns-3's own.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from channel.errors import ChannelParameterError
from channel.nist import (
    certain_success_snr,
    chunk_success_rate,
    coded_ber,
    snr_for_per_db,
    uncoded_ber,
)
from channel.rates import RATES
from channel.reception import thermal_noise_dbm

NS3_GOLDEN = [
    # (802.11p rate Mbps, SNR dB, PSR, tolerance)
    (3.0, 2.5, 2.04e-10, 1e-10),
    (3.0, 3.0, 0.020, 0.001),
    (3.0, 4.0, 0.885, 0.001),
    (3.0, 5.0, 0.997, 0.001),
    (4.5, 6.0, 0.097, 0.001),
    (4.5, 7.0, 0.918, 0.001),
    (4.5, 8.0, 0.998, 0.001),
    (6.0, 6.0, 0.0174, 0.001),
    (6.0, 7.0, 0.881, 0.001),
    (6.0, 8.0, 0.997, 0.001),
    (9.0, 8.5, 2.85e-6, 1e-6),
    (9.0, 9.5, 0.623, 0.001),
    (9.0, 10.5, 0.985, 0.001),
    (12.0, 12.0, 2.22e-7, 1e-7),
    (12.0, 13.0, 0.495, 0.001),
    (12.0, 14.0, 0.974, 0.001),
    (18.0, 15.5, 0.012, 0.001),
    (18.0, 16.5, 0.818, 0.001),
    (18.0, 17.5, 0.993, 0.001),
    (24.0, 20.0, 1.3e-4, 1e-4),
    (24.0, 21.0, 0.649, 0.001),
    (24.0, 22.0, 0.983, 0.001),
    (27.0, 21.0, 5.44e-8, 1e-8),
    (27.0, 22.0, 0.410, 0.001),
    (27.0, 23.0, 0.958, 0.001),
    (27.0, 24.0, 0.999, 0.001),
]


@pytest.mark.parametrize(("rate_mbps", "snr_db", "psr", "tol"), NS3_GOLDEN)
def test_chunk_success_matches_ns3_golden_values(
    rate_mbps: float, snr_db: float, psr: float, tol: float
) -> None:
    got = chunk_success_rate(rate_mbps, np.array([10 ** (snr_db / 10)]), 2000 * 8)
    assert got[0] == pytest.approx(psr, abs=tol)


def test_vectorised_over_snr_equals_scalar_calls() -> None:
    snr = 10 ** (np.linspace(-5.0, 30.0, 71) / 10)
    for rate_mbps in (3.0, 9.0, 18.0, 27.0):
        vector = chunk_success_rate(rate_mbps, snr, 592)
        scalar = [chunk_success_rate(rate_mbps, np.array([s]), 592)[0] for s in snr]
        np.testing.assert_array_equal(vector, scalar)
        assert np.all(np.diff(vector) >= 0.0)


def test_uncoded_ber_closed_forms() -> None:
    g = 10 ** (np.array([0.0, 5.0, 10.0]) / 10)
    erfc = np.vectorize(math.erfc)
    np.testing.assert_allclose(uncoded_ber("BPSK", g), 0.5 * erfc(np.sqrt(g)), rtol=1e-14)
    np.testing.assert_allclose(uncoded_ber("QPSK", g), 0.5 * erfc(np.sqrt(g / 2)), rtol=1e-14)
    np.testing.assert_allclose(uncoded_ber("16QAM", g), 0.375 * erfc(np.sqrt(g / 10)), rtol=1e-14)
    np.testing.assert_allclose(uncoded_ber("64QAM", g), 7 / 24 * erfc(np.sqrt(g / 42)), rtol=1e-14)


def test_union_bound_leading_term_and_cap() -> None:
    p = np.array([1e-6])
    d = math.sqrt(4 * 1e-6 * (1 - 1e-6))
    # For a small channel BER the free-distance term dominates (next term relative: ~c₂/c₁·D):
    # ½·36 D^10 for rate ½, (1/6)·42 D^5 for rate ¾, (1/4)·3 D^6 for rate ⅔.
    assert coded_ber(p, Fraction(1, 2))[0] == pytest.approx(0.5 * 36 * d**10, rel=1e-4)
    assert coded_ber(p, Fraction(3, 4))[0] == pytest.approx(42 * d**5 / 6, rel=2e-2)
    assert coded_ber(p, Fraction(2, 3))[0] == pytest.approx(3 * d**6 / 4, rel=1e-1)
    assert coded_ber(np.array([0.4]), Fraction(2, 3))[0] == 1.0


@pytest.mark.parametrize(
    ("rate_mbps", "reference_db"), [(3.0, 3.1), (9.0, 9.0), (18.0, 15.7), (27.0, 21.6)]
)
def test_snr_for_10_percent_per_of_74_bytes(rate_mbps: float, reference_db: float) -> None:
    snr_db = snr_for_per_db(rate_mbps, 74, 0.1)
    # The reference figures are rounded to 0.1 dB; ours: 3.09 / 8.95 / 15.64 / 21.60 dB.
    assert snr_db == pytest.approx(reference_db, abs=0.1)
    per = 1 - chunk_success_rate(rate_mbps, np.array([10 ** (snr_db / 10)]), 74 * 8)[0]
    assert per == pytest.approx(0.1, abs=1e-6)


def test_snr_for_per_grows_with_rate_and_frame_size() -> None:
    table = [snr_for_per_db(r, 74) for r in (3.0, 4.5, 6.0, 9.0, 12.0, 18.0, 24.0, 27.0)]
    assert table == sorted(table)
    assert snr_for_per_db(3.0, 1500) > snr_for_per_db(3.0, 74)


def test_thermal_noise_at_10_mhz_is_minus_96_98_dbm() -> None:
    assert thermal_noise_dbm(290.0, 10e6, 7.0) == pytest.approx(-96.98, abs=0.005)
    # Doubling the bandwidth adds 3.01 dB; the noise figure adds itself.
    assert thermal_noise_dbm(290.0, 20e6, 0.0) == pytest.approx(-96.98 + 3.0103 - 7.0, abs=0.005)


def test_unknown_rate_raises_typed_error() -> None:
    with pytest.raises(ChannelParameterError) as info:
        chunk_success_rate(5.0, np.array([1.0]), 100)
    ((key, message),) = info.value.problems
    assert key == "rate_mbps"
    assert "3, 4.5, 6, 9, 12, 18, 24, 27" in message


@pytest.mark.parametrize("rate_mbps", [3.0, 4.5, 6.0, 9.0, 12.0, 18.0, 24.0, 27.0])
def test_certain_success_snr_really_gives_exactly_one(rate_mbps: float) -> None:
    threshold = certain_success_snr(rate_mbps)
    above = threshold * 10 ** (np.linspace(0.0, 40.0, 401) / 10)
    assert np.all(chunk_success_rate(rate_mbps, above, 8 * 65_535) == 1.0)
    # It is not loose: 1 dB lower a long frame is no longer certain.
    below = np.array([threshold * 10 ** (-1.0 / 10)])
    assert chunk_success_rate(rate_mbps, below, 8 * 65_535)[0] < 1.0


@pytest.mark.parametrize("rate_mbps", [3.0, 4.5, 6.0, 9.0, 12.0, 18.0, 24.0, 27.0])
def test_default_sync_snr_is_beyond_certain_success(rate_mbps: float) -> None:
    # Documented consequence: with NF 7 dB and the standard's sensitivities, a locked-on frame
    # without interference always decodes under NIST (no noise-only BIT_ERRORS).
    sync_snr_db = RATES[rate_mbps].sensitivity_dbm - thermal_noise_dbm(290.0, 10e6, 7.0)
    assert 10 * math.log10(certain_success_snr(rate_mbps)) < sync_snr_db
    assert 7.0 < sync_snr_db - snr_for_per_db(rate_mbps, 74) < 9.0
