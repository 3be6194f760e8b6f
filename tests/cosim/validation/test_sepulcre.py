"""Reading the published highway curves and measuring a simulated curve against them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim.validation.sepulcre import (
    HEADER_BYTES,
    Curve,
    HighwayConfig,
    ReferenceError,
    deviation,
    load_reference,
)

REFERENCE = (
    Path(__file__).resolve().parents[4] / "shared/reference/data/sepulcre2022_pdr_vs_distance.csv"
)


def test_names_parse_and_print_back() -> None:
    config = HighwayConfig.parse("0.12vehm_18Mbps_25Hz_Pt23_500Bytes")
    assert config == HighwayConfig(0.12, 18.0, 25.0, 23.0, 500)
    assert config.name == "0.12vehm_18Mbps_25Hz_Pt23_500Bytes"
    assert f"traffic.header_bytes={HEADER_BYTES}" in config.overrides()
    with pytest.raises(ReferenceError, match="expected"):
        HighwayConfig.parse("fast_highway")


@pytest.mark.skipif(not REFERENCE.is_file(), reason="shared/ is not beside this checkout")
def test_the_shared_reference_has_22_monotone_curves() -> None:
    curves = load_reference(REFERENCE)
    assert len(curves) == 22
    for config, curve in curves.items():
        np.testing.assert_array_equal(curve.distance_m, np.arange(0.0, 501.0, 25.0))
        assert 0.0 <= curve.pdr.min() and curve.pdr.max() <= 1.0, config
        # 0.81 next to the sender in the most loaded configuration (6 Mbps, 25 Hz, 500 B)
        assert curve.pdr[0] > 0.8 and curve.pdr[-1] < curve.pdr[0], config


def test_deviation_compares_at_bin_centres() -> None:
    ref = Curve(np.array([0.0, 100.0, 200.0]), np.array([1.0, 0.8, 0.2]))
    centres = np.array([50.0, 150.0, 250.0])  # 250 m is outside the reference: not compared
    sim = np.array([0.9, 0.4, 0.0])  # reference there: 0.9, 0.5
    dev = deviation(centres, sim, ref)
    assert dev.bins == 2
    assert dev.mean_abs == pytest.approx(0.05)
    assert dev.max_abs == pytest.approx(0.1) and dev.at_max_m == 150.0


def test_a_missing_file_is_one_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ReferenceError, match="cannot read"):
        load_reference(tmp_path / "nope.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(ReferenceError, match="expected the columns"):
        load_reference(bad)
