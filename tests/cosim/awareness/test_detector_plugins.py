"""Detector plug-ins: the Kalman baseline, the example in docs/examples, broken plug-ins."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from awareness_paths import EMERGENCY, ROOT, SHORT

from agents.detectors import Detector, KalmanInnovationDetector
from cosim.api import load_scenario
from cosim.cli import main
from cosim.errors import ScenarioError
from cosim.run import simulate

EXAMPLES = ROOT / "docs" / "examples"
BROKEN = Path(__file__).resolve().parent / "plugins"


@pytest.fixture(autouse=True)
def plugins_on_path(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.syspath_prepend(str(EXAMPLES))
    monkeypatch.syspath_prepend(str(BROKEN))


def test_kalman_baseline_fits_the_noise_and_scores_normal_driving_low() -> None:
    rng = np.random.default_rng(11)
    t = np.arange(20_000) * 0.1
    sigma = np.array([0.02, 0.05, 0.003, 10.0])
    truth = np.outer(t, [1.7, -0.4, 0.0, 2.0]) + np.array([3.0, 1.0, 0.1, 150.0])
    series = truth + rng.normal(0.0, sigma, truth.shape)
    det = KalmanInnovationDetector()
    assert isinstance(det, Detector)
    det.fit(series[:10_000], 0.1, rng)
    # second-difference moments: r within a few % of the true variance (10 000 samples)
    np.testing.assert_allclose(det._r, sigma**2, rtol=0.1)
    scores = np.array([det.step(k, z) for k, z in enumerate(series[10_000:])])[50:]
    # a consistent filter has NIS ~ χ²₄, so c solves E[1 − exp(−NIS/c)] = 1 − (1 + 2/c)^(−2) = 0.2
    # (q's moment fit is approximate, so NIS is χ²₄ only to within ~10 %: measured c 15.3)
    c = 2.0 / (0.8**-0.5 - 1.0)
    assert det._scale == pytest.approx(c, rel=0.15)
    # on data it was not fitted on, mean θ stays at the level c was set for (SE ≈ 0.002)
    assert scores.mean() == pytest.approx(0.2, abs=0.01)
    jump = series[10_500] + np.array([1.0, 0, 0, 0])  # a 1 m jump is far from the prediction
    det.step_gap(20_000)
    assert det.step(20_001, jump) > 0.99


def pair(overrides: list[str]) -> dict[str, object]:
    done = simulate(load_scenario(EMERGENCY, overrides))
    assert done.bank is not None
    metrics, _ = done.bank.evaluate()
    (m,) = [m for m in metrics if (m["observer"], m["observed"]) == ("follower", "leader")]
    return m


@pytest.mark.parametrize(
    ("spec", "floor"),
    [("kalman", 0.7), ("slowdown_detector:SlowdownDetector", 0.9)],  # measured 0.76, SLOWDOWN
)
def test_plugin_detectors_run_end_to_end(model_dir: Path, spec: str, floor: float) -> None:
    m = pair([*SHORT, f"awareness.model_dir={model_dir}", f"awareness.detector={spec}"])
    assert float(m["auc"]) >= floor, m
    assert 0.0 < float(m["threshold"]) < 1.0  # the paper's rule on the detector's own θ
    assert m["detected"]


def test_broken_plugins_are_rejected_in_one_line(
    model_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for spec, expect in [
        ("broken_detectors:NoScore", "missing step_gap, score"),
        ("no_such_module:X", "cannot import"),
        ("broken_detectors:Nope", "has no attribute"),
        ("kalmann", "package.module:Class"),
    ]:
        with pytest.raises(ScenarioError) as info:
            load_scenario(EMERGENCY, [f"awareness.detector={spec}"])
        (problem,) = info.value.problems
        assert problem.key == "awareness.detector" and expect in problem.message
    for spec, expect in [
        ("broken_detectors:Raises", "raised RuntimeError: sensor model exploded"),
        ("broken_detectors:Garbage", "returned 2.5, expected a number in [0, 1]"),
    ]:
        code = main(
            [
                "run",
                str(EMERGENCY),
                "--out",
                str(tmp_path / spec.replace(":", "_")),
                "--set",
                f"awareness.model_dir={model_dir}",
                "--set",
                f"awareness.detector={spec}",
                "--set",
                "scenario.duration_s=5",
            ]
        )
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2
        assert len(err) == 1 and expect in err[0], err
