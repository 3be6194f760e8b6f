"""Intervals over seeds that stay inside each metric's range, with the coverage they claim."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import special, stats

from cosim.sweep.intervals import (
    LOGIT_EPS,
    few_seeds_note,
    logit_ci,
    mean_ci,
    metric_ci,
    nonnegative_ci,
)


def test_logit_interval_equals_scipy_t_interval_back_transformed() -> None:
    x = np.array([0.81, 0.86, 0.78, 0.90])
    z = special.logit(x)
    low, high = stats.t.interval(0.95, df=x.size - 1, loc=z.mean(), scale=stats.sem(z))
    ci = logit_ci(x.tolist())
    assert ci.mean == pytest.approx(x.mean())
    assert (ci.low, ci.high) == pytest.approx((special.expit(low), special.expit(high)), rel=1e-12)
    assert ci.half_width == pytest.approx((ci.high - ci.low) / 2)


def test_two_seeds_that_left_the_unit_interval_now_stay_inside() -> None:
    # the case: two AUCs whose plain t-interval (t(0.975, 1) = 12.7) was about -0.07..1.56
    values = [0.60, 0.89]
    plain = mean_ci(values)
    assert plain.low < 0 and plain.high > 1
    ci = logit_ci(values)
    assert 0.0 < ci.low < min(values) and max(values) < ci.high < 1.0


def test_zero_and_one_are_clipped_not_infinite() -> None:
    ci = logit_ci([0.0, 0.002, 0.001])
    assert 0.0 < ci.low < ci.high < 1.0
    # the 0 enters as logit(ε): the interval is that of the clipped values
    z = special.logit(np.array([LOGIT_EPS, 0.002, 0.001]))
    low, _ = stats.t.interval(0.95, df=2, loc=z.mean(), scale=stats.sem(z))
    assert ci.low == pytest.approx(special.expit(low), rel=1e-9)
    same = logit_ci([0.0, 0.0, 0.0])
    assert (same.mean, same.low, same.high) == (0.0, 0.0, 0.0)


def test_logit_interval_covers_the_logit_normal_median_95_percent_of_the_time() -> None:
    # proportions with logit ~ N(mu, sigma): the interval targets expit(mu); with 4000 samples of
    # n = 3 seeds, coverage 0.95 has a binomial sd of sqrt(0.95 * 0.05 / 4000) = 0.0034
    rng = np.random.default_rng(11)
    mu, sigma, trials = 1.5, 0.6, 4000
    hits = 0
    for _ in range(trials):
        ci = logit_ci(special.expit(rng.normal(mu, sigma, 3)).tolist())
        hits += ci.low <= special.expit(mu) <= ci.high
    assert hits / trials == pytest.approx(0.95, abs=4 * math.sqrt(0.95 * 0.05 / trials))


def test_single_seed_has_no_interval() -> None:
    for ci in (logit_ci([0.3]), nonnegative_ci([0.3])):
        assert ci.mean == 0.3 and ci.n == 1
        assert math.isnan(ci.low) and math.isnan(ci.high)
    assert logit_ci([math.nan]).n == 0


def test_nonnegative_interval_is_clipped_at_zero_only_when_needed() -> None:
    wide = nonnegative_ci([0.001, 0.2])
    plain = mean_ci([0.001, 0.2])
    assert plain.low < 0
    assert wide.low == 0.0 and wide.high == pytest.approx(plain.high)
    narrow = nonnegative_ci([1.0, 1.1, 1.2])
    half = 4.302653 * 0.1 / math.sqrt(3)  # t(0.975, 2), s = 0.1
    assert (narrow.low, narrow.high) == pytest.approx((1.1 - half, 1.1 + half), rel=1e-6)


def test_metrics_get_their_kind_of_interval() -> None:
    values = [0.1, 0.3]
    assert metric_ci("auc", values) == logit_ci(values)
    assert metric_ci("packet_loss_ratio", values) == logit_ci(values)
    assert metric_ci("delay_mean_s", values) == nonnegative_ci(values)


def test_few_seeds_warn() -> None:
    assert few_seeds_note(5) == ""
    assert "2 seeds" in few_seeds_note(2)
    assert few_seeds_note(1)


def test_table_cells_show_the_bounds_the_figures_draw() -> None:
    from cosim.sweep.tables import cell

    ci = logit_ci([0.60, 0.89])
    assert cell(ci) == f"{ci.mean:.4f} [{ci.low:.4f}, {ci.high:.4f}]"
    assert cell(logit_ci([0.3])) == "0.3000 [n/a]"
    assert cell(logit_ci([])) == "n/a"


def test_a_mean_outside_its_logit_interval_is_marked() -> None:
    from cosim.sweep.tables import cell

    skewed = logit_ci([0.01] * 19 + [0.9])
    assert not skewed.low <= skewed.mean <= skewed.high
    assert cell(skewed).startswith(f"{skewed.mean:.4f}† [")
    assert "†" not in cell(logit_ci([0.2, 0.25, 0.3]))
