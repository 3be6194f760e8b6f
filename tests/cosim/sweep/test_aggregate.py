"""Mean and Student-t 95 % confidence intervals over seeds, and the metrics taken from a run."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from cosim.sweep.aggregate import mean_ci, run_metrics


def test_ci_against_hand_computed_numbers() -> None:
    # x = 0.1, 0.2, 0.4: mean 0.7/3, s^2 = (0.01778 + 0.00111 + 0.02778)/2 = 0.023333,
    # t(0.975, 2) = 4.302653 (printed t tables: 4.303) -> half-width 4.302653 * 0.152753 / √3
    ci = mean_ci([0.1, 0.2, 0.4])
    assert ci.n == 3
    assert ci.mean == pytest.approx(0.233333, abs=1e-6)
    assert ci.half_width == pytest.approx(0.379454, abs=1e-5)
    # five seeds: t(0.975, 4) = 2.776445 (tables: 2.776); s of 1..5 is √2.5
    ci5 = mean_ci([1.0, 2.0, 3.0, 4.0, 5.0])
    assert ci5.half_width == pytest.approx(2.776445 * math.sqrt(2.5) / math.sqrt(5), rel=1e-6)
    assert (ci5.low, ci5.high) == pytest.approx((3 - 1.963243, 3 + 1.963243), abs=1e-5)


def test_ci_equals_scipy_interval_for_random_samples() -> None:
    rng = np.random.default_rng(5)
    for n in (2, 3, 10, 40):
        x = rng.normal(0.8, 0.05, size=n)
        low, high = stats.t.interval(0.95, df=n - 1, loc=x.mean(), scale=stats.sem(x))
        ci = mean_ci(x.tolist())
        assert (ci.low, ci.high) == pytest.approx((low, high), rel=1e-12)


def test_single_seed_and_missing_values() -> None:
    one = mean_ci([0.25])
    assert one.mean == 0.25 and one.n == 1 and math.isnan(one.half_width)
    none = mean_ci([math.nan, math.nan])
    assert none.n == 0 and math.isnan(none.mean)
    some = mean_ci([1.0, math.nan, 3.0])
    assert some.n == 2 and some.mean == 2.0
    assert some.half_width == pytest.approx(stats.t.ppf(0.975, 1) * math.sqrt(2) / math.sqrt(2))


def test_metrics_come_from_the_observed_to_observer_link_and_pair() -> None:
    def link(sender: str, receiver: str, loss: float) -> dict[str, object]:
        return {
            "sender": sender,
            "receiver": receiver,
            "packet_loss_ratio": loss,
            "delay_s": {"mean": loss / 10, "p99": loss / 5},
        }

    summary = {
        "links": [link("follower", "leader", 0.5), link("leader", "follower", 0.02)],
        "detection": [
            {
                "observer": "leader",
                "observed": "leader",
                "auc": 0.1,
                "acc": 0.1,
                "detection_delay_s": 0.0,
            },
            {
                "observer": "follower",
                "observed": "leader",
                "auc": 0.9,
                "acc": 0.8,
                "detection_delay_s": None,
            },
        ],
    }
    m = run_metrics(summary, "follower", "leader")
    assert m["packet_loss_ratio"] == 0.02
    assert m["delay_mean_s"] == pytest.approx(0.002) and m["delay_p99_s"] == pytest.approx(0.004)
    assert (m["auc"], m["acc"]) == (0.9, 0.8)
    assert math.isnan(m["detection_delay_s"])
    no_awareness = run_metrics({"links": summary["links"]}, "follower", "leader")
    assert math.isnan(no_awareness["auc"]) and no_awareness["packet_loss_ratio"] == 0.02
