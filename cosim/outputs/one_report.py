"""``one_report.txt``: a run's frame statistics in the style of ONE's ``MessageStatsReport``.

ONE counts messages per intended recipient; for cosim's single-hop broadcast a frame's
**intended receivers** are the vehicles present when it was created, minus its sender (ONE's
``hosts − 1`` for a BROADCAST message, with the population of that instant). Then

==================  ==========================================================================
key                 meaning in cosim
==================  ==========================================================================
sim_time            the run's duration (s)
created             Σ over frames created (queued or dropped) of their intended receivers
started             the same sum over frames that went on the air (transfers started)
relayed             decoded (frame, receiver) pairs: every transfer that completed
aborted             started − delivered: transfers that began and were not decoded
dropped             the same sum over frames dropped at a full queue (never on the air)
delivered           decoded (frame, receiver) pairs (single hop: every relay is a delivery)
delivery_prob       delivered / created
overhead_ratio      (relayed − delivered) / delivered: 0 for single hop (NaN if none delivered)
latency_avg, _med   reception time − creation time over delivered pairs (s); the median is
                    ONE's, the element ``n // 2`` of the sorted values
hopcount_avg, _med  1 (every delivery is direct)
==================  ==========================================================================

Omitted, as meaningless for single-hop broadcast: ``removed``, ``buffertime_avg`` and
``buffertime_med`` (ONE's store-carry-forward buffer; a frame's time in the MAC queue is part
of its latency here), ``response_prob``, ``rtt_avg`` and ``rtt_med`` (cosim frames have no
request/response). Numbers are formatted as ONE does (``%.4f``; ``NaN`` for an empty
average, 0 for an empty integer median).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from channel.protocols import LossCause

REPORT_FILE = "one_report.txt"
OMITTED_KEYS = (
    "removed",
    "buffertime_avg",
    "buffertime_med",
    "response_prob",
    "rtt_avg",
    "rtt_med",
)


ONE_REPORT_COLUMNS: tuple[str, ...] = ("cause", "rx_time_s", "created_s", "receiver")
"""The reception columns the report reads (the rest of the log is never loaded for it)."""


def _fmt(value: float) -> str:
    return "NaN" if not np.isfinite(value) else f"{value:.4f}"


def delivered_latencies_s(
    receptions: Mapping[str, NDArray[Any]], receiver_present: NDArray[np.bool_] | None = None
) -> NDArray[np.float64]:
    """Reception time − creation time (s) of the decoded rows of a reception table (or block).

    Parameters
    ----------
    receptions : mapping of str to ndarray (R,)
        ``cause``, ``created_s`` and ``rx_time_s`` per (frame, receiver).
    receiver_present : ndarray of bool, shape (R,), optional
        Whether each row's receiver existed when the frame arrived; rows where it did not are
        never deliveries (default: all existed).
    """
    cause = np.asarray(receptions["cause"])
    rx = np.asarray(receptions["rx_time_s"], dtype=float)
    decoded = (cause == LossCause.NONE.value) & ~np.isnan(rx)
    if receiver_present is not None:
        decoded &= np.asarray(receiver_present, dtype=np.bool_)
    return rx[decoded] - np.asarray(receptions["created_s"], dtype=float)[decoded]


def one_report(
    scenario_name: str,
    sim_time_s: float,
    frames: Mapping[str, NDArray[Any]],
    receptions: Mapping[str, NDArray[Any]],
    present_at_creation: NDArray[np.int64],
    receiver_present: NDArray[np.bool_] | None = None,
) -> str:
    """The report text from whole tables.

    Parameters
    ----------
    scenario_name : str
    sim_time_s : float
        Simulated duration (s).
    frames : mapping of str to ndarray (F,)
        The frame table (``cause`` per frame: ``QUEUE_FULL`` when never on the air).
    receptions : mapping of str to ndarray (R,)
        The reception table (``cause``, ``created_s``, ``rx_time_s`` per (frame, receiver)).
    present_at_creation : ndarray of int, shape (F,)
        Vehicles present when each frame was created (its sender included).
    receiver_present : ndarray of bool, shape (R,), optional
        As :func:`delivered_latencies_s`.
    """
    latencies = delivered_latencies_s(receptions, receiver_present)
    return report_text(scenario_name, sim_time_s, frames, present_at_creation, latencies)


def report_text(
    scenario_name: str,
    sim_time_s: float,
    frames: Mapping[str, NDArray[Any]],
    present_at_creation: NDArray[np.int64],
    latencies_s: NDArray[np.float64],
) -> str:
    """The report text from the frame table and the latencies (s) of every delivery, shape (D,)
    (gathered a block of the reception log at a time by :func:`delivered_latencies_s`)."""
    intended = np.maximum(np.asarray(present_at_creation, dtype=np.int64) - 1, 0)
    dropped_frame = np.asarray(frames["cause"]) == LossCause.QUEUE_FULL.value
    created = int(intended.sum())
    dropped = int(intended[dropped_frame].sum())
    started = created - dropped
    delivered = int(latencies_s.size)
    latencies = np.sort(latencies_s, kind="stable")
    lines = [
        f"Message stats for scenario {scenario_name}",
        f"sim_time: {_fmt(sim_time_s)}",
        f"created: {created}",
        f"started: {started}",
        f"relayed: {delivered}",
        f"aborted: {started - delivered}",
        f"dropped: {dropped}",
        f"delivered: {delivered}",
        f"delivery_prob: {_fmt(delivered / created if created else 0.0)}",
        f"overhead_ratio: {_fmt(0.0 if delivered else float('nan'))}",
        f"latency_avg: {_fmt(float(latencies.mean()) if delivered else float('nan'))}",
        f"latency_med: {_fmt(float(latencies[delivered // 2]) if delivered else float('nan'))}",
        f"hopcount_avg: {_fmt(1.0 if delivered else float('nan'))}",
        f"hopcount_med: {1 if delivered else 0}",
    ]
    return "\n".join(lines) + "\n"


def parse_report(text: str) -> dict[str, str]:
    """``key: value`` lines of a report (the title line skipped)."""
    out: dict[str, str] = {}
    for line in text.splitlines()[1:]:
        key, _, value = line.partition(": ")
        out[key] = value
    return out
