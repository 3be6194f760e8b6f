"""The highway validation report on results written like the runs' (binomial draws around the
analytical model): the comparison, its pass rule, intervals and the loss-cause columns."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from cosim.validation.highway_report import t_interval, write_report
from cosim.validation.sepulcre import HighwayConfig
from cosim.validation.sepulcre_model import ModelResult, model

ROOT = Path(__file__).resolve().parents[3]
REFERENCE = ROOT.parent / "shared/reference/data/sepulcre2022_pdr_vs_distance.csv"
CONFIG = HighwayConfig(0.06, 18.0, 10.0, 23.0, 190)
FRACTION = 0.1
"""Share of the model's received frames the synthetic runs lose to PRO instead."""
ROWS = 20_000


def _write_run(directory: Path, rng: np.random.Generator, m: ModelResult) -> None:
    lo = np.arange(0.0, 1000.0, 25.0)
    lost = FRACTION * m.pdr
    p = np.vstack([m.pdr - lost, m.sen, m.rxb, m.pro + lost, m.col])
    p = p[:, np.minimum(np.arange(lo.size), m.pdr.size - 1)].clip(0, 1)
    p /= p.sum(axis=0)
    counts = np.array([rng.multinomial(ROWS, p[:, k]) for k in range(lo.size)])
    directory.mkdir(parents=True)
    with (directory / "distance_bins.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["distance_lo_m", "distance_hi_m", "rows", "received", "lost_sen", "lost_rxb",
                    "lost_pro", "lost_col", "lost_half_duplex", "lost_queue_full"])  # fmt: skip
        for k in range(lo.size):
            got, sen, rxb, pro, col = counts[k]
            w.writerow([lo[k], lo[k] + 25, ROWS, got, sen, rxb, pro, col, 0, 0])
    with (directory / "cbr.csv").open("w", newline="") as fh:
        fh.write(
            "window_start_s,station,name,cbr\n0,0,v0,0.1\n0,1,v1,0.07\n0.1,0,v0,0.1\n0.1,1,v1,0.09\n"
        )


@pytest.mark.skipif(not REFERENCE.exists(), reason="shared/ reference data not beside the clone")
def test_report_compares_with_paper_and_model(tmp_path: Path) -> None:
    rng = np.random.default_rng(4)
    m = model(0.06, 10.0, 23.0, 190, 18.0, np.arange(12.5, 500.0, 25.0))
    for seed in (1, 2, 3):
        _write_run(tmp_path / "runs" / CONFIG.name / f"seed{seed}", rng, m)
    out = tmp_path / "docs" / "validation.md"
    (c,) = write_report(tmp_path / "runs", out, tmp_path / "docs" / "figures", REFERENCE)
    sd = np.sqrt(0.25 / ROWS / 3)  # binomial s.d. of a bin's mean over 3 seeds, at most
    # the runs lose FRACTION of the model's PDR: |ΔPDR| = FRACTION · PDR per bin
    assert c.vs_model[0] == pytest.approx(FRACTION * m.pdr.mean(), abs=4 * sd)
    assert c.vs_model[1] == pytest.approx(FRACTION * m.pdr.max(), abs=4 * sd)
    passes = False  # 0.1 × mean PDR ≈ 0.05 > 0.03 against the paper too
    assert c.vs_paper[0] > 0.03 and c.passed is passes
    assert c.result.cbr == pytest.approx(0.09)
    assert c.result.centre_m[-1] == 487.5  # bins past 500 m are not compared
    np.testing.assert_allclose(c.result.causes["sen"], c.analytical.sen, atol=6 * sd)
    np.testing.assert_allclose(c.result.causes["pro"], m.pro + FRACTION * m.pdr, atol=6 * sd)
    text = out.read_text()
    assert f"`{CONFIG.name}`" in text and ("**no**" in text) is not passes
    for png in ("pdr", "causes", "cbr"):
        assert (tmp_path / "docs" / "figures" / f"validation_highway_{png}.png").stat().st_size


def test_seed_interval_is_student_t_and_clipped() -> None:
    x = np.array([[0.90, 0.999], [0.92, 1.0], [0.94, 1.0]])
    lo, hi = t_interval(x)
    half = 4.302652729911275 * 0.02 / np.sqrt(3)  # t(0.975, 2) · s / √n
    assert lo[0] == pytest.approx(0.92 - half) and hi[0] == pytest.approx(0.92 + half)
    assert hi[1] == 1.0
