"""Threshold rules and the validation of every filter setting in ``[awareness]``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from awareness_paths import EMERGENCY

from cosim.awareness.threshold import ThresholdRule, mjpf_config
from cosim.cli import main
from cosim.config.scenario import load_scenario
from cosim.errors import ScenarioError


def test_threshold_rules_on_a_known_series() -> None:
    theta = np.concatenate([[np.nan], np.linspace(0.0, 0.4, 101)])  # mean 0.2; NaN is skipped
    assert ThresholdRule.parse("paper").apply(theta) == pytest.approx(0.4)
    assert ThresholdRule.parse(0.35).apply(None) == 0.35
    rule = ThresholdRule.parse("false_alarm:0.1")
    assert (rule.kind, rule.value) == ("false_alarm", 0.1)
    value = rule.apply(theta)
    assert np.mean(theta[1:] > value) == pytest.approx(0.1, abs=0.011)
    assert not ThresholdRule.parse(0.4).needs_heldout and rule.needs_heldout


@pytest.mark.parametrize(
    ("assignment", "key"),
    [
        ("awareness.threshold='papr'", "awareness.threshold"),
        ("awareness.threshold='false_alarm:1.5'", "awareness.threshold"),
        ("awareness.threshold=1.5", "awareness.threshold"),
        ("awareness.jump_probability=1.0", "awareness.jump_probability"),
        ("awareness.aggregate='median'", "awareness.aggregate"),
        ("awareness.obs_noise_scale=[1.0, 2.0]", "awareness.obs_noise_scale"),
        ("awareness.obs_noise_scale=-1.0", "awareness.obs_noise_scale"),
        ("awareness.obs_noise_std=[0.02, 0.02, 0.002]", "awareness.obs_noise_std"),
        ("awareness.position_noise='each'", "awareness.position_noise"),
        ("awareness.detection_samples=0", "awareness.detection_samples"),
        ("awareness.evaluation_samples=-5", "awareness.evaluation_samples"),
    ],
)
def test_bad_filter_settings_are_named(assignment: str, key: str) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(EMERGENCY, [assignment])
    assert key in {p.key for p in info.value.problems}


def test_bad_filter_setting_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(
        ["run", str(EMERGENCY), "--set", "awareness.aggregate=median", "--out", str(tmp_path / "o")]
    )
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "awareness.aggregate" in err[0]


def test_per_column_and_absolute_noise_reach_the_filter(model_dir: Path) -> None:
    from cosim.awareness.models import load_models

    model = load_models(model_dir).models[0]
    per_column = load_scenario(
        EMERGENCY, [f"awareness.model_dir={model_dir}", "awareness.obs_noise_scale=[1, 2, 3, 4]"]
    )
    config = mjpf_config(per_column.awareness, model)
    assert config.obs_noise_scale == (1.0, 2.0, 3.0, 4.0)
    absolute = load_scenario(
        EMERGENCY,
        [f"awareness.model_dir={model_dir}", "awareness.obs_noise_std=[0.02, 0.02, 0.002, 10.0]"],
    )
    config = mjpf_config(absolute.awareness, model)
    want = (np.array([0.02, 0.02, 0.002, 10.0]) / np.asarray(model.bounds_span)) ** 2
    np.testing.assert_allclose(config.obs_noise_var, want)
