"""The plain-text table printed at the end of ``cosim run``."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any


def format_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Left-aligned columns separated by two spaces, with a rule under the header."""
    widths = [
        max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)
    ]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines.extend("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows)
    return "\n".join(lines)


NONE = "—"
"""Printed for a value that does not exist (nothing received, one class only)."""


def ms(value: float | None) -> str:
    """Seconds as milliseconds text, or a dash."""
    return NONE if value is None else f"{value * 1e3:.3f}"


def format_report(summary: Mapping[str, Any], wall_s: float) -> str:
    """Links (loss, delay) of a run's summary as a table."""
    rows = []
    for link in summary["links"]:
        delay = link["delay_s"] or {}
        rows.append(
            [
                f"{link['sender']} -> {link['receiver']}",
                str(link["frames_sent"]),
                str(link["frames_received"]),
                f"{link['packet_loss_ratio']:.4f}",
                ms(delay.get("mean")),
                ms(delay.get("p99")),
                ms(delay.get("max")),
            ]
        )
    header = [
        "link",
        "frames sent",
        "received",
        "packet loss ratio",
        "delay mean (ms)",
        "delay p99 (ms)",
        "delay max (ms)",
    ]
    title = (
        f"{summary['scenario']} (seed {summary['seed']}): {summary['duration_s']:g} s simulated "
        f"in {wall_s:.2f} s wall"
    )
    text = f"{title}\n{format_table(header, rows)}"
    text += "\ndelay: from a frame's creation to its reception, over the frames received"
    if "detection" in summary:
        text += "\n\n" + format_detection(summary["detection"])
    return text


def number(value: float | None, digits: int = 4) -> str:
    """A number with ``digits`` decimals, or a dash."""
    return NONE if value is None else f"{value:.{digits}f}"


def detection_delay(pair: Mapping[str, Any]) -> str:
    """The detection delay (s), or why there is none."""
    if pair.get("abnormal_from_s") is None:
        return f"{NONE}, run ended before the event"
    delay = pair.get("detection_delay_s")
    if pair.get("detected", delay is not None) and delay is not None:
        return f"{delay:.2f}"
    return f"{NONE}, not detected before the abnormality ended"


def format_detection(detection: Sequence[Mapping[str, Any]]) -> str:
    """Detection quality per (observer, observed) pair as a table, with a key to its columns."""
    rows = [
        [
            str(d["observer"]),
            str(d["observed"]),
            number(d.get("auc")),
            number(d.get("tpr_at_fpr_0.05"), 3),
            number(d.get("threshold"), 3),
            number(d.get("acc")),
            number(d.get("acc_never_fire")),
            number(d.get("acc_alarm_state")),
            detection_delay(d),
            number(d.get("false_alarms_per_minute"), 2),
            number(d.get("mean_theta_normal"), 3),
            number(d.get("evidence_ratio"), 4),
        ]
        for d in detection
    ]
    m = detection[0].get("detection_samples", 1) if detection else 1
    header = [
        "observer",
        "observed",
        "AUC",
        "TPR at FPR≤0.05",
        "threshold",
        "ACC",
        "ACC never-fire",
        "ACC alarm",
        "detection delay (s)",
        "false alarms/min",
        "mean θ while normal",
        "evidence ratio",
    ]
    key = [
        "AUC: area under the ROC curve of θ against the observed vehicle's ground truth;",
        "TPR at FPR≤0.05: share of abnormal samples flagged by a threshold flagging at most 5 %",
        "  of normal ones;",
        'threshold: the operating threshold on θ (awareness.threshold; "paper" = 2 × mean θ',
        "  of the held-out normal run), per observed vehicle;",
        "ACC: share of samples classified right at the threshold; ACC never-fire: the same for",
        "  a detector that never fires (the share of normal samples); ACC alarm: the same for",
        f"  the alarm the detector declares (on once {m} consecutive samples are at or above the",
        "  threshold, until θ falls below it: the rule of the delay and the false alarms);",
        "detection delay: from the abnormality's onset to the last of "
        f"{m} consecutive samples at or",
        "  above the threshold, as the observer got it (not detected if not before it ended);",
        "false alarms/min: alarms raised in normal driving per minute of it;",
        "evidence ratio: share of the observed vehicle's samples the observer computed θ for",
        "  (own sample, or its frame arrived); for the others it held its last θ.",
    ]
    return format_table(header, rows) + "\n" + "\n".join(key)
