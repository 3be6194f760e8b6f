"""Reception models: decisions against plain per-receiver loops, causes, overrides, statistics."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from channel.errors import ChannelParameterError
from channel.nist import snr_for_per_db
from channel.protocols import LossCause
from channel.rates import RATES, RATES_MBPS
from channel.reception import SinrReception, ThresholdReception

BOLTZMANN = 1.380649e-23

# Pure-Python NIST model, written from the formulas (not from channel.nist), for the loops.
SPECTRA = {
    (1, 2): (1, [(10 + 2 * i, c) for i, c in enumerate(
        [36, 211, 1404, 11633, 77433, 502690, 3322763, 21292910, 134365911])]),
    (2, 3): (2, [(6 + i, c) for i, c in enumerate(
        [3, 70, 285, 1276, 6160, 27128, 117019, 498860, 2103891, 8784123])]),
    (3, 4): (3, [(5 + i, c) for i, c in enumerate(
        [42, 201, 1492, 10469, 62935, 379644, 2253373, 13073811, 75152755, 428005675])]),
}  # fmt: skip


def loop_psr(rate_mbps: float, snr: float, n_bits: int) -> float:
    r = RATES[rate_mbps]
    if r.modulation == "BPSK":
        p = 0.5 * math.erfc(math.sqrt(snr))
    elif r.modulation == "QPSK":
        p = 0.5 * math.erfc(math.sqrt(snr / 2))
    elif r.modulation == "16QAM":
        p = 0.375 * math.erfc(math.sqrt(snr / 10))
    else:
        p = 7 / 24 * math.erfc(math.sqrt(snr / 42))
    b, spectrum = SPECTRA[(r.code_rate.numerator, r.code_rate.denominator)]
    d = math.sqrt(4 * p * (1 - p))
    pe = min(1.0, sum(c * d**k for k, c in spectrum) / (2 * b))
    return (1 - pe) ** n_bits


def loop_threshold(
    rx_dbm: list[float], i_mw: list[float], rate_mbps: float, capture_db: float
) -> list[tuple[bool, int]]:
    out = []
    for p, i in zip(rx_dbm, i_mw, strict=True):
        if p < RATES[rate_mbps].sensitivity_dbm:
            out.append((False, int(LossCause.PRO)))
        elif i > 0 and p - 10 * math.log10(i) < capture_db:
            out.append((False, int(LossCause.COL)))
        else:
            out.append((True, int(LossCause.NONE)))
    return out


def loop_sinr(
    rx_dbm: list[float],
    i_mw: list[float],
    u: list[float],
    rate_mbps: float,
    frame_bytes: int,
) -> list[tuple[bool, int]]:
    noise_mw = BOLTZMANN * 290 * 10e6 * 1e3 * 10**0.7
    out = []
    for p_dbm, i, ui in zip(rx_dbm, i_mw, u, strict=True):
        p = 10 ** (p_dbm / 10)
        if ui < loop_psr(rate_mbps, p / (noise_mw + i), 8 * frame_bytes):
            out.append((True, int(LossCause.NONE)))
        elif i > 0 and ui < loop_psr(rate_mbps, p / noise_mw, 8 * frame_bytes):
            out.append((False, int(LossCause.COL)))
        else:
            out.append((False, int(LossCause.PRO)))
    return out


def random_inputs(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    rx_dbm = rng.uniform(-100.0, -55.0, n)
    # Half the receivers see an interferer, spanning strong to weak.
    i_dbm = rng.uniform(-110.0, -60.0, n)
    i_mw = np.where(rng.random(n) < 0.5, 10 ** (i_dbm / 10), 0.0)
    return rx_dbm, i_mw


@pytest.mark.parametrize("rate_mbps", RATES_MBPS)
def test_threshold_vectorised_equals_loop(rate_mbps: float) -> None:
    rx_dbm, i_mw = random_inputs(int(rate_mbps * 10), 2000)
    model = ThresholdReception()
    got = model.decide(rx_dbm, i_mw, rate_mbps, 74, np.random.default_rng(0))
    want = loop_threshold(rx_dbm.tolist(), i_mw.tolist(), rate_mbps, snr_for_per_db(rate_mbps, 74))
    assert list(zip(got.decoded.tolist(), got.cause.tolist(), strict=True)) == want
    assert {int(c) for c in got.cause} == {0, LossCause.PRO, LossCause.COL}


@pytest.mark.parametrize("rate_mbps", RATES_MBPS)
def test_sinr_vectorised_equals_loop(rate_mbps: float) -> None:
    rx_dbm, i_mw = random_inputs(int(rate_mbps * 10) + 1, 3000)
    # No sensitivity cut: put half the receivers near the PER edge of this rate (noise floor
    # −96.98 dBm), where noise alone loses frames (PRO).
    edge_dbm = -96.98 + snr_for_per_db(rate_mbps, 200) + np.linspace(-2.0, 2.0, rx_dbm.size)
    rx_dbm = np.where(np.arange(rx_dbm.size) % 2 == 0, rx_dbm, edge_dbm)
    model = SinrReception()
    got = model.decide(rx_dbm, i_mw, rate_mbps, 200, np.random.default_rng(99))
    u = np.random.default_rng(99).random(rx_dbm.size)
    want = loop_sinr(rx_dbm.tolist(), i_mw.tolist(), u.tolist(), rate_mbps, 200)
    got_pairs = list(zip(got.decoded.tolist(), got.cause.tolist(), strict=True))
    assert got_pairs == want
    assert {c for _, c in want} == {0, LossCause.PRO, LossCause.COL}


def test_threshold_reports_signal_to_interference_ratio() -> None:
    out = ThresholdReception().decide(
        np.array([-70.0, -70.0]), np.array([0.0, 1e-8]), 3.0, 74, np.random.default_rng(0)
    )
    assert out.sinr_db[0] == math.inf
    assert out.sinr_db[1] == pytest.approx(10.0)


def test_threshold_ratio_and_types_when_a_fade_is_total() -> None:
    # A zero fading gain gives rx = −inf dBm: below sensitivity, and the ratio stays +inf where
    # nothing overlaps even though another receiver of the frame has an interferer.
    rx = np.array([-np.inf, -70.0, -np.inf])
    i_mw = np.array([0.0, 1e-8, 1e-8])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning from −inf arithmetic
        out = ThresholdReception().decide(rx, i_mw, 3.0, 74, np.random.default_rng(0))
    assert out.sinr_db[0] == math.inf
    assert out.sinr_db[1] == pytest.approx(10.0)
    assert out.sinr_db[2] == -math.inf
    assert out.cause.tolist() == [LossCause.PRO, 0, LossCause.PRO]
    assert out.cause.dtype == np.int8 and out.decoded.dtype == np.bool_
    assert out.decoded.tolist() == [False, True, False]


def test_threshold_capture_boundary_and_override() -> None:
    rx = np.array([-60.0, -60.0, -60.0])
    # SIR 3.2 / 3.0 / 25 dB at 3 Mbps: the default capture threshold is 3.09 dB for 74 B.
    i_mw = 10 ** ((rx - np.array([3.2, 3.0, 25.0])) / 10)
    default = ThresholdReception().decide(rx, i_mw, 3.0, 74, np.random.default_rng(0))
    assert default.cause.tolist() == [0, 2, 0]
    strict = ThresholdReception(capture_threshold_db=30.0)
    assert strict.decide(rx, i_mw, 3.0, 74, np.random.default_rng(0)).cause.tolist() == [2, 2, 2]
    # A longer frame needs a higher SIR at the same rate.
    long_frame = ThresholdReception().decide(rx, i_mw, 3.0, 1500, np.random.default_rng(0))
    assert long_frame.cause.tolist() == [2, 2, 0]


def test_below_sensitivity_takes_priority_over_interference() -> None:
    out = ThresholdReception().decide(
        np.array([-86.0, -84.0]), np.array([1e-6, 0.0]), 3.0, 74, np.random.default_rng(0)
    )
    assert out.cause.tolist() == [LossCause.PRO, LossCause.NONE]


@pytest.mark.parametrize(
    ("rate_mbps", "sensitivity"), [(3.0, -85), (9.0, -80), (18.0, -73), (27.0, -68)]
)
def test_rate_sensitivity_is_the_paper_table(rate_mbps: float, sensitivity: float) -> None:
    assert ThresholdReception().rate_sensitivity_dbm(rate_mbps) == sensitivity
    assert SinrReception().rate_sensitivity_dbm(rate_mbps) == sensitivity  # reference only
    assert ThresholdReception(sensitivity_dbm=-90.0).rate_sensitivity_dbm(rate_mbps) == -90.0


def test_sensitivity_override_changes_decisions() -> None:
    rx = np.array([-88.0])
    zero = np.zeros(1)
    assert not ThresholdReception().decide(rx, zero, 3.0, 74, np.random.default_rng(0)).decoded[0]
    lowered = ThresholdReception(sensitivity_dbm=-90.0)
    assert lowered.decide(rx, zero, 3.0, 74, np.random.default_rng(0)).decoded[0]


def test_sinr_success_frequency_matches_psr() -> None:
    # One SINR where PSR ≈ 0.5 for 74 B at 9 Mbps; decoded fraction ~ Binomial(n, PSR).
    n = 100_000
    model = SinrReception()
    snr_db = snr_for_per_db(9.0, 74, 0.5)
    rx = np.full(n, model.noise_dbm + snr_db)
    out = model.decide(rx, np.zeros(n), 9.0, 74, np.random.default_rng(3))
    assert abs(out.decoded.mean() - 0.5) < 4.5 * math.sqrt(0.25 / n)
    assert set(out.cause[~out.decoded].tolist()) == {int(LossCause.PRO)}
    np.testing.assert_allclose(out.sinr_db, snr_db, atol=1e-9)


def test_sinr_interference_rule() -> None:
    model = SinrReception()
    rx = np.full(4, -70.0)  # 27 dB above noise: decodes surely without interference at 3 Mbps
    i_mw = 10 ** (np.array([-60.0, -66.0, -90.0, -200.0]) / 10)
    out = model.decide(rx, i_mw, 3.0, 74, np.random.default_rng(0))
    assert out.cause.tolist() == [2, 2, 0, 0]
    assert model.noise_dbm == pytest.approx(-96.98, abs=0.005)


def test_sinr_draws_one_uniform_per_receiver_and_is_reproducible() -> None:
    rx_dbm, i_mw = random_inputs(5, 500)
    model = SinrReception()
    a_rng, b_rng = np.random.default_rng(8), np.random.default_rng(8)
    a = model.decide(rx_dbm, i_mw, 6.0, 74, a_rng)
    b = model.decide(rx_dbm, i_mw, 6.0, 74, b_rng)
    np.testing.assert_array_equal(a.cause, b.cause)
    reference = np.random.default_rng(8)
    reference.random(500)
    assert a_rng.random() == reference.random()


@pytest.mark.parametrize("model", [ThresholdReception(), SinrReception()])
def test_unknown_rate_and_bad_frame_size_raise(model: object) -> None:
    decide = model.decide  # type: ignore[attr-defined]
    with pytest.raises(ChannelParameterError) as info:
        decide(np.array([-60.0]), np.zeros(1), 7.0, 74, np.random.default_rng(0))
    assert info.value.problems[0][0] == "rate_mbps"
    assert "expected one of 3, 4.5" in info.value.problems[0][1]
    with pytest.raises(ChannelParameterError, match="frame_bytes"):
        decide(np.array([-60.0]), np.zeros(1), 3.0, 0, np.random.default_rng(0))


@pytest.mark.parametrize(
    ("factory", "key"),
    [
        (lambda: ThresholdReception(capture_per=1.5), "capture_per"),
        (lambda: ThresholdReception(capture_threshold_db=float("nan")), "capture_threshold_db"),
        (lambda: SinrReception(noise_figure_db=-1.0), "noise_figure_db"),
        (lambda: SinrReception(bandwidth_hz=0.0), "bandwidth_hz"),
        (lambda: SinrReception(temperature_k=-5.0), "temperature_k"),
    ],
)
def test_bad_reception_parameters_raise(factory: object, key: str) -> None:
    with pytest.raises(ChannelParameterError) as info:
        factory()  # type: ignore[operator]
    assert [k for k, _ in info.value.problems] == [key]
