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


def ms(value: float | None) -> str:
    """Seconds as milliseconds text, or a dash."""
    return "-" if value is None else f"{value * 1e3:.3f}"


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
    header = ["link", "sent", "received", "loss ratio", "delay mean ms", "p99 ms", "max ms"]
    title = (
        f"{summary['scenario']} (seed {summary['seed']}): {summary['duration_s']:g} s simulated "
        f"in {wall_s:.2f} s wall"
    )
    text = f"{title}\n{format_table(header, rows)}"
    if "detection" in summary:
        text += "\n\n" + format_detection(summary["detection"])
    return text


def number(value: float | None, digits: int = 4) -> str:
    """A number with ``digits`` decimals, or a dash."""
    return "-" if value is None else f"{value:.{digits}f}"


def delay_text(d: Mapping[str, Any]) -> str:
    """Detection delay in seconds, "not detected", or a dash without an abnormal interval."""
    if d.get("abnormal_samples", 0) == 0:
        return "-"
    return number(d.get("detection_delay_s"), 2) if d.get("detected") else "not detected"


def format_detection(detection: Sequence[Mapping[str, Any]]) -> str:
    """Detection quality per (observer, observed) pair as a table."""
    rows = [
        [
            str(d["observer"]),
            str(d["observed"]),
            number(d.get("auc")),
            number(d.get("tpr_at_fpr_0.05"), 3),
            number(d.get("threshold"), 3),
            number(d.get("acc")),
            number(d.get("acc_never_fire")),
            delay_text(d),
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
        "TPR@FPR≤.05",
        "threshold",
        "ACC",
        "ACC never-fire",
        f"delay s ({m} in a row)",
        "false alarms/min",
        "mean θ normal",
        "evidence",
    ]
    return format_table(header, rows)
