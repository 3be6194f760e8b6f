"""The calibration procedure, run on the training scenario only, produces the shipped defaults."""

from __future__ import annotations

import numpy as np
import pytest
from awareness_paths import SCENARIOS

from agents.calibration import CalibrationError, Grids, knee_index
from cosim.awareness.calibration import calibrate_scenario, report_text
from cosim.config.awareness_section import DEFAULT_FILTER, AwarenessSection
from cosim.config.scenario import load_scenario

NEIGHBOURS = Grids(
    state=(20, 35, 45),
    derivative=(2, 4, 6),
    scale=(4.0, 8.0),
    jump=(0.0, 0.002),
    window=(0, 1200, 2400),  # 0 (off) is skipped by design: see agents.calibration
)
"""The defaults and their neighbours on each grid (the full grids: ~3 min CPU, see the docs)."""


def test_procedure_on_the_training_scenario_gives_the_defaults() -> None:
    training = load_scenario(SCENARIOS / "perimeter_monitoring.toml")
    report = calibrate_scenario(training, grids=NEIGHBOURS)
    chosen = (
        report.state_nodes,
        report.derivative_nodes,
        report.obs_noise_scale,
        report.jump_probability,
        report.noise_window,
    )
    want = (
        DEFAULT_FILTER.state_nodes,
        DEFAULT_FILTER.derivative_nodes,
        DEFAULT_FILTER.obs_noise_scale,
        DEFAULT_FILTER.jump_probability,
        DEFAULT_FILTER.noise_window,
    )
    assert chosen == want, report_text(report)
    section = AwarenessSection()
    assert (
        section.state_nodes,
        section.derivative_nodes,
        section.obs_noise_scale,
        section.jump_probability,
        section.noise_window,
        section.aggregate,
    ) == (*want, DEFAULT_FILTER.aggregate)
    # the criteria behind it: the dwell rule rejected 6 derivative nodes, the θ constraint
    # rejected the narrower R, and the likelihood preferred 35 state nodes to 20 and 45
    assert report.median_dwell_steps[(35, 6)] < 2.0 <= report.median_dwell_steps[(35, 4)]
    admissible = [p for p in report.grid if p.admissible]
    assert all(p.obs_noise_scale == 8.0 for p in admissible)
    best = max(admissible, key=lambda p: p.log_likelihood)
    others = [p for p in admissible if p.state_nodes != best.state_nodes]
    assert best.log_likelihood > max(p.log_likelihood for p in others)
    # stage 3: on a run with the training noise the estimator's cost falls as the window grows,
    # and at the chosen window it is about 1 % of the held-out likelihood without adaptation
    by_window = {p.noise_window: p.log_likelihood for p in report.window_grid}
    assert sorted(by_window) == [1200, 2400]
    assert by_window[1200] < by_window[2400]
    assert 0.0 < best.log_likelihood - by_window[2400] < 0.02 * best.log_likelihood


def test_kneedle_on_a_known_curve() -> None:
    x = np.array([1, 2, 3, 4, 5, 6, 7, 8], dtype=float)
    y = 1.0 / x  # the normalised curve is farthest below the chord at x = 3
    assert knee_index(x, y) == 2
    with pytest.raises(CalibrationError):
        knee_index([1.0, 2.0], [1.0, 0.5])
