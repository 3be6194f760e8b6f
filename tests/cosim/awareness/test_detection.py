"""Detection quality of the bank of filters on the emergency stop, and its trend with K."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from awareness_paths import EMERGENCY, SHORT

from cosim.api import load_scenario
from cosim.run import simulate


def metrics_of(scenario_overrides: list[str]) -> dict[tuple[str, str], dict[str, object]]:
    done = simulate(load_scenario(EMERGENCY, scenario_overrides))
    assert done.bank is not None
    metrics, _ = done.bank.evaluate()
    return {(str(m["observer"]), str(m["observed"])): m for m in metrics}


def test_default_emergency_stop_is_detected_by_both_vehicles(model_dir: Path) -> None:
    m = metrics_of([f"awareness.model_dir={model_dir}"])
    own_leader = m[("leader", "leader")]
    seen_leader = m[("follower", "leader")]
    own_follower = m[("follower", "follower")]
    assert float(own_leader["auc"]) >= 0.85
    assert float(seen_leader["auc"]) >= 0.85
    assert seen_leader["detection_delay_s"] is not None
    assert float(seen_leader["detection_delay_s"]) < 2.0
    # the follower's own model registers its own slow-down
    assert float(own_follower["auc"]) >= 0.7
    assert float(own_follower["mean_theta_abnormal"]) > float(own_follower["mean_theta_normal"])


def test_auc_does_not_increase_as_k_decreases(model_dir: Path) -> None:
    """Mean AUC of the follower's view of the leader over 3 seeds, at a ~10 dB link margin."""
    k_factors = (3.0, 2.6, 1.8, 0.0)
    auc = np.empty((len(k_factors), 3))
    for a, k in enumerate(k_factors):
        for b, seed in enumerate((1, 2, 3)):
            m = metrics_of(
                [
                    *SHORT,
                    f"awareness.model_dir={model_dir}",
                    "radio.tx_power_dbm=3",
                    f"channel.k_factor={k}",
                    f"scenario.seed={seed}",
                ]
            )
            auc[a, b] = float(m[("follower", "leader")]["auc"])
    mean = auc.mean(axis=1)
    noise = auc.std(axis=1, ddof=1) / np.sqrt(auc.shape[1])
    for hi, lo in zip(range(len(k_factors) - 1), range(1, len(k_factors)), strict=True):
        tolerance = 2 * np.hypot(noise[hi], noise[lo]) + 1e-3
        assert mean[lo] <= mean[hi] + tolerance, (k_factors[lo], mean)
    assert mean[-1] < mean[0]  # Rayleigh (K = 0) is worse than K = 3
