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
    delay = pair.get("detection_delay_s")
    if delay is not None:
        return f"{delay:.2f}"
    if pair.get("abnormal_from_s") is None:
        return f"{NONE}, run ended before the event"
    return f"{NONE}, θ never reached the threshold"


def format_detection(detection: Sequence[Mapping[str, Any]]) -> str:
    """Detection quality per (observer, observed) pair as a table, with a key to its columns."""
    rows = [
        [
            str(d["observer"]),
            str(d["observed"]),
            number(d["auc"]),
            number(d["acc"]),
            detection_delay(d),
            number(d["mean_theta_normal"], 3),
            number(d["evidence_ratio"], 4),
        ]
        for d in detection
    ]
    header = [
        "observer",
        "observed",
        "AUC",
        "ACC",
        "detection delay (s)",
        "mean θ while normal",
        "evidence ratio",
    ]
    threshold = next((d["threshold"] for d in detection if "threshold" in d), None)
    at = f" θ ≥ {threshold:g}" if threshold is not None else " the threshold"
    key = [
        "AUC: area under the ROC curve of θ against the observed vehicle's ground truth;",
        f"ACC: share of samples classified right by{at};",
        f"detection delay: from the abnormality's onset to the observer's first{at};",
        "evidence ratio: share of the observed vehicle's samples the observer computed θ for",
        "  (own sample, or its frame arrived); for the others it held its last θ.",
    ]
    return format_table(header, rows) + "\n" + "\n".join(key)
