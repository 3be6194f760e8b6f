"""The table printed at the end of ``cosim run``: every column says what it is."""

from __future__ import annotations

from typing import Any

from cosim.outputs.report import format_detection, format_report


def pair(**changes: Any) -> dict[str, Any]:
    base = {
        "observer": "follower",
        "observed": "leader",
        "auc": 0.86,
        "acc": 0.79,
        "threshold": 0.4,
        "detection_delay_s": 0.3,
        "abnormal_from_s": 110.0,
        "mean_theta_normal": 0.34,
        "evidence_ratio": 0.999,
    }
    return {**base, **changes}


def test_missing_detection_delay_says_why() -> None:
    text = format_detection(
        [
            pair(detection_delay_s=None, abnormal_from_s=None),
            pair(observer="leader", detection_delay_s=None),
            pair(observer="x"),
        ]
    )
    rows = text.splitlines()[2:5]
    assert "—, run ended before the event" in rows[0]
    assert "—, θ never reached the threshold" in rows[1]
    assert "0.30" in rows[2]
    assert " - " not in text


def test_columns_have_units_and_a_key() -> None:
    text = format_detection([pair()])
    header = text.splitlines()[0]
    for column in ("detection delay (s)", "mean θ while normal", "evidence ratio"):
        assert column in header
    assert "θ ≥ 0.4" in text
    summary = {
        "scenario": "s",
        "seed": 1,
        "duration_s": 10.0,
        "links": [
            {
                "sender": "a",
                "receiver": "b",
                "frames_sent": 10,
                "frames_received": 0,
                "packet_loss_ratio": 1.0,
                "delay_s": None,
            }
        ],
    }
    report = format_report(summary, 1.0)
    assert "delay mean (ms)" in report.splitlines()[1]
    assert report.splitlines()[3].split()[-3:] == ["—", "—", "—"]
