"""Per directed link statistics (loss ratio, delay percentiles, loss causes) from a frame log."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from channel.protocols import LossCause


def link_summary(columns: Mapping[str, NDArray[Any]], names: Sequence[str]) -> list[dict[str, Any]]:
    """Summarise every directed link (sender → receiver) that had at least one frame.

    Parameters
    ----------
    columns : mapping of str to ndarray, each shape (rows,)
        The frame log, one row per (frame, receiver): ``sender``, ``receiver`` (station
        indices), ``created_s``, ``rx_time_s`` (NaN if lost), ``cause`` (:class:`LossCause`).
    names : sequence of str
        Vehicle names by station index.

    Returns
    -------
    list of dict
        One dict per link, sorted by (sender, receiver): ``frames_sent``, ``frames_received``,
        ``packet_loss_ratio``, ``delay_s`` (mean, p50, p99, max over received frames; ``None``
        when nothing arrived) and ``lost_by_cause``.
    """
    sender = np.asarray(columns["sender"])
    receiver = np.asarray(columns["receiver"])
    rx_time = np.asarray(columns["rx_time_s"], dtype=float)
    created = np.asarray(columns["created_s"], dtype=float)
    cause = np.asarray(columns["cause"])
    out: list[dict[str, Any]] = []
    if sender.size == 0:
        return out
    pairs = np.unique(np.stack([sender, receiver], axis=1), axis=0)
    for s, r in pairs:
        rows = (sender == s) & (receiver == r)
        received = rows & ~np.isnan(rx_time)
        sent = int(rows.sum())
        got = int(received.sum())
        delays = rx_time[received] - created[received]
        causes = {
            c.name.lower(): int(np.count_nonzero(rows & (cause == c.value)))
            for c in LossCause
            if c is not LossCause.NONE
        }
        out.append(
            {
                "sender": names[int(s)],
                "receiver": names[int(r)],
                "frames_sent": sent,
                "frames_received": got,
                "packet_loss_ratio": (sent - got) / sent,
                "delay_s": delay_stats(delays),
                "lost_by_cause": {k: v for k, v in causes.items() if v},
            }
        )
    return out


def delay_stats(delays_s: NDArray[np.float64]) -> dict[str, float] | None:
    """Mean, median, 99th percentile and maximum of delays (s); ``None`` for none."""
    if delays_s.size == 0:
        return None
    return {
        "mean": float(np.mean(delays_s)),
        "p50": float(np.percentile(delays_s, 50)),
        "p99": float(np.percentile(delays_s, 99)),
        "max": float(np.max(delays_s)),
    }
