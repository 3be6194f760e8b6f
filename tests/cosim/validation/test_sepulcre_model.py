"""The analytical model of Sepulcre et al. 2022, checked against the paper's own simulations.

The paper reports its model within a few per cent of its simulations; our NumPy version of the
model must reproduce the published simulated curves as closely (measured: mean |ΔPDR| 0.001–0.028
over the 22 configurations, the largest at CBR > 0.6 where the paper's CBR fit is least exact).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim.validation.sepulcre import HighwayConfig, load_reference
from cosim.validation.sepulcre_model import WinnerB1, model

REFERENCE = (
    Path(__file__).resolve().parents[4] / "shared/reference/data/sepulcre2022_pdr_vs_distance.csv"
)


def test_winner_b1_as_the_authors_apply_it() -> None:
    pl = WinnerB1()
    assert pl.breakpoint_m == pytest.approx(78.53, abs=0.01)
    # by hand: below the breakpoint 22.7 log10 d + 27 + 20 log10 5.89; above 40 log10 d + 7.56
    # + 2.7 log10 5.89 (effective heights 1 m); floored at free space; 3 m clamp
    f = 5.89

    def free(d: float) -> float:
        return 20 * np.log10(d) + 46.4 + 20 * np.log10(f / 5)

    expected = {
        1.0: free(3.0),  # clamped to 3 m, where free space is the larger loss
        # below ~81 m free space exceeds both B1 formulas (at 50 m: 81.80 dB against 80.97 dB)
        20.0: free(20.0),
        50.0: free(50.0),
        79.0: free(79.0),  # past the breakpoint, the far formula (85.54 dB) is still below
        100.0: 40 * np.log10(100) + 7.56 + 2.7 * np.log10(f),
        500.0: 40 * np.log10(500) + 7.56 + 2.7 * np.log10(f),
    }
    for d, loss in expected.items():
        assert pl.loss_db(np.array([d]))[0] == pytest.approx(loss, abs=1e-9), d


@pytest.mark.skipif(not REFERENCE.is_file(), reason="shared/ is not beside this checkout")
@pytest.mark.parametrize(
    ("name", "mean_abs", "cbr"),
    [
        ("0.06vehm_18Mbps_10Hz_Pt23_190Bytes", 0.004, (0.04, 0.06)),
        ("0.06vehm_6Mbps_10Hz_Pt23_500Bytes", 0.012, (0.20, 0.25)),
    ],
)
def test_model_reproduces_the_published_simulations(
    name: str, mean_abs: float, cbr: tuple[float, float]
) -> None:
    config = HighwayConfig.parse(name)
    reference = load_reference(REFERENCE)[config]
    result = model(
        config.density_per_m,
        config.beacon_hz,
        config.tx_power_dbm,
        config.packet_bytes,
        config.rate_mbps,
    )
    deviation = np.abs(result.pdr - reference.at(result.distance_m))
    assert deviation.mean() <= mean_abs
    assert cbr[0] <= result.cbr <= cbr[1]
    total = result.pdr + result.sen + result.rxb + result.pro + result.col
    np.testing.assert_allclose(total, 1.0, atol=1e-12)
    # SEN grows with distance; next to the sender nothing is lost to sensing
    assert result.sen[0] < 1e-6 and np.all(np.diff(result.sen) >= -1e-12)
