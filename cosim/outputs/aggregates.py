"""Aggregates of the frame log computed while the run goes: per link, and per distance bin.

:class:`RunAggregates` is a frame subscriber. Every block of :data:`BLOCK_ROWS` reception rows is
reduced at once (a few NumPy calls) into

- per directed link (sender → receiver): rows, rows received (``rx_time_s`` not NaN), rows per
  :class:`~channel.protocols.LossCause`, and the delays of the received frames;
- per distance bin of ``distance_bin_m``: the same counts (PDR and loss causes vs distance).

Counters are exact. Delays are kept in one of two ways:

- ``exact`` (small runs): every delay, so that mean and percentiles are those of NumPy over the
  link's delays (``summary.json`` is then that of a computation over the whole log); past
  :data:`EXACT_DELAYS_MAX` delays (a long run) they are moved into the histograms, so memory stays
  bounded;
- ``histogram`` (large runs): a fixed-bin histogram of width ``delay_bin_s`` per link, with the
  exact mean (running sum) and maximum. A percentile is NumPy's ``linear`` one computed with
  each order statistic replaced by its bin's centre (clamped to the maximum), so it is within
  half a bin of the exact value.

Link counts are a dense (station × station × slot) array while that is small (its size is
bounded by the stations, :class:`~cosim.outputs.sparse_sums.LinkCounters`), sparse beyond;
(link, delay-bin) counts are sparse (sorted keys and values, merged a block at a time): their
size is bounded by the links that exist and the delay bins they use, not by frames.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from channel.protocols import LossCause
from cosim.net.frames import Frame
from cosim.outputs.frame_log import PER_RECEIVER
from cosim.outputs.link_stats import delay_stats
from cosim.outputs.sparse_sums import LINK_BASE, LinkCounters, SparseSums

BLOCK_ROWS = 65_536
"""Reception rows reduced at once."""
SLOTS = 16
"""Counter slots per link or distance bin: one per cause value, and :data:`RECEIVED`."""
RECEIVED = SLOTS - 1
BIN_BITS = 31
"""(link, delay bin) key = link << BIN_BITS | bin."""
LOSS_CAUSES = tuple(c for c in LossCause if c is not LossCause.NONE)
EXACT_DELAYS_MAX = 4_000_000
"""Most delays kept for exact percentiles (64 MB); beyond, the histograms take over."""


class RunAggregates:
    """Per-link and per-distance counters and delays of a run, fed as a frame subscriber.

    Parameters
    ----------
    distance_bin_m : float
        Width of the distance bins (m).
    exact_delays : bool
        Keep every delay (exact percentiles) instead of per-link histograms.
    delay_bin_s : float
        Histogram bin width (s) when ``exact_delays`` is False.
    """

    wants_out_of_range = False

    def __init__(
        self, distance_bin_m: float, *, exact_delays: bool = True, delay_bin_s: float = 1e-5
    ) -> None:
        self.distance_bin_m = float(distance_bin_m)
        self.exact_delays = exact_delays
        self.delay_bin_s = float(delay_bin_s)
        self._pending: list[tuple[Any, ...]] = []
        self._pending_rows = 0
        self._links = LinkCounters(SLOTS)
        self._distance = np.zeros((0, SLOTS), dtype=np.int64)
        self._distance_sum_m = np.zeros(0)
        self._delays: list[tuple[NDArray[np.int64], NDArray[np.float64]]] = []
        self._hist = SparseSums()
        self._delay_sum = SparseSums(np.float64)
        self._delay_max = SparseSums(np.float64, np.maximum)
        self._kept = 0

    def on_frame(self, frame: Frame, cause: LossCause = LossCause.NONE) -> None:
        """Frames alone are not aggregated here (station counters have them)."""

    def on_receptions(self, frame: Frame, *per_receiver: NDArray[Any]) -> None:
        """Buffer one frame's per-receiver arrays (those of :data:`PER_RECEIVER`)."""
        n = per_receiver[0].shape[0]
        if n == 0:
            return
        self._pending.append((frame.sender, frame.created_s, n, *per_receiver))
        self._pending_rows += n
        if self._pending_rows >= BLOCK_ROWS:
            self._flush()

    def _flush(self) -> None:
        pending = self._pending
        if not pending:
            return
        counts = [p[2] for p in pending]
        block = {
            "sender": np.repeat(np.asarray([p[0] for p in pending], dtype=np.int64), counts),
            "created_s": np.repeat(np.asarray([p[1] for p in pending], dtype=np.float64), counts),
        }
        for k, name in enumerate(PER_RECEIVER, start=3):
            block[name] = np.concatenate([p[k] for p in pending])
        self._pending = []
        self._pending_rows = 0
        self.add_block(block)

    def add_block(self, columns: dict[str, NDArray[Any]]) -> None:
        """Reduce a block of reception rows (``sender``, ``receiver``, ``created_s``,
        ``rx_time_s``, ``cause``, ``distance_m``, each shape (rows,)) into the aggregates."""
        sender = np.asarray(columns["sender"], dtype=np.int64)
        receiver = np.asarray(columns["receiver"], dtype=np.int64)
        if sender.size == 0:
            return
        if max(int(sender.max()), int(receiver.max())) >= LINK_BASE:
            raise ValueError(f"station indices must be below {LINK_BASE}")
        rx_time = np.asarray(columns["rx_time_s"], dtype=np.float64)
        cause = np.asarray(columns["cause"], dtype=np.int64)
        received = ~np.isnan(rx_time)
        link = sender * LINK_BASE + receiver
        self._links.add(sender, receiver, cause, received)
        distance = np.asarray(columns["distance_m"], dtype=np.float64)
        dist_bin = np.floor(distance / self.distance_bin_m).astype(np.int64)
        if dist_bin.size and dist_bin.max() >= self._distance.shape[0]:
            bins = int(dist_bin.max()) + 1
            grown = np.zeros((bins, SLOTS), dtype=np.int64)
            grown[: self._distance.shape[0]] = self._distance
            self._distance = grown
            self._distance_sum_m = np.pad(
                self._distance_sum_m, (0, bins - self._distance_sum_m.size)
            )
        self._distance_sum_m += np.bincount(
            dist_bin, weights=distance, minlength=self._distance_sum_m.size
        )
        flat = self._distance.reshape(-1)
        flat += np.bincount(dist_bin * SLOTS + cause, minlength=flat.size)
        flat += np.bincount(dist_bin[received] * SLOTS + RECEIVED, minlength=flat.size)
        created = np.asarray(columns["created_s"], dtype=np.float64)
        delay = rx_time[received] - created[received]
        got = link[received]
        if self.exact_delays:
            self._delays.append((got, delay))
            self._kept += delay.shape[0]
            if self._kept > EXACT_DELAYS_MAX:
                self._to_histograms()
            return
        self._add_to_histograms(got, delay)

    def _to_histograms(self) -> None:
        """Move the delays kept so far into the histograms and keep histograms from now on."""
        self.exact_delays = False
        for got, delay in self._delays:
            self._add_to_histograms(got, delay)
        self._delays = []
        self._kept = 0

    def _add_to_histograms(self, got: NDArray[np.int64], delay: NDArray[np.float64]) -> None:
        bins = np.floor(delay / self.delay_bin_s).astype(np.int64)
        k, c = np.unique((got << BIN_BITS) | bins, return_counts=True)
        self._hist.add(k, c, unique_sorted=True)
        self._delay_sum.add(got, delay)
        self._delay_max.add(got, delay)

    def finish(self) -> None:
        """Reduce the rows still buffered."""
        self._flush()

    def link_counts(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Links that had rows and their counters.

        Returns
        -------
        links : ndarray, shape (L, 2)
            (sender, receiver), sorted.
        counts : ndarray, shape (L, SLOTS)
            Rows per cause value, and received rows in column :data:`RECEIVED`.
        """
        self.finish()
        return self._links.counts()

    def links(self, names: Sequence[str]) -> list[dict[str, Any]]:
        """The ``links`` entries of ``summary.json`` (as :func:`~cosim.outputs.link_stats.
        link_summary` computes them from the whole log), sorted by (sender, receiver)."""
        links, counts = self.link_counts()
        delays = self._delay_stats(links)
        out: list[dict[str, Any]] = []
        for (s, r), row, stats in zip(links.tolist(), counts, delays, strict=True):
            sent = int(row[:RECEIVED].sum())
            got = int(row[RECEIVED])
            causes = {c.name.lower(): int(row[c.value]) for c in LOSS_CAUSES}
            out.append(
                {
                    "sender": names[s],
                    "receiver": names[r],
                    "frames_sent": sent,
                    "frames_received": got,
                    "packet_loss_ratio": (sent - got) / sent,
                    "delay_s": stats,
                    "lost_by_cause": {k: v for k, v in causes.items() if v},
                }
            )
        return out

    def _delay_stats(self, links: NDArray[np.int64]) -> list[dict[str, float] | None]:
        keys = links[:, 0] * LINK_BASE + links[:, 1]
        if self.exact_delays:
            return self._exact_stats(keys)
        return self._histogram_stats(keys)

    def _exact_stats(self, keys: NDArray[np.int64]) -> list[dict[str, float] | None]:
        if self._delays:
            link = np.concatenate([d[0] for d in self._delays])
            delay = np.concatenate([d[1] for d in self._delays])
        else:
            link, delay = np.empty(0, dtype=np.int64), np.empty(0)
        order = np.argsort(link, kind="stable")  # keeps the log's order within a link
        link, delay = link[order], delay[order]
        starts = np.searchsorted(link, keys, side="left")
        stops = np.searchsorted(link, keys, side="right")
        return [
            delay_stats(delay[a:b].copy())
            for a, b in zip(starts.tolist(), stops.tolist(), strict=True)
        ]

    def _histogram_stats(self, keys: NDArray[np.int64]) -> list[dict[str, float] | None]:
        hist_link = self._hist.keys >> BIN_BITS
        hist_bin = self._hist.keys & ((1 << BIN_BITS) - 1)
        starts = np.searchsorted(hist_link, keys, side="left")
        stops = np.searchsorted(hist_link, keys, side="right")
        at = np.searchsorted(self._delay_sum.keys, keys)
        out: list[dict[str, float] | None] = []
        for i, (a, b) in enumerate(zip(starts.tolist(), stops.tolist(), strict=True)):
            if b == a:
                out.append(None)
                continue
            counts = self._hist.values[a:b]
            n = int(counts.sum())
            top = float(self._delay_max.values[at[i]])
            p50, p99 = histogram_percentiles(
                hist_bin[a:b], counts, (50.0, 99.0), self.delay_bin_s, top
            )
            out.append(
                {
                    "mean": float(self._delay_sum.values[at[i]]) / n,
                    "p50": p50,
                    "p99": p99,
                    "max": top,
                }
            )
        return out

    def distance_table(self) -> dict[str, NDArray[Any]]:
        """Counters per distance bin (every bin from 0 to the farthest row).

        Returns
        -------
        dict of str to ndarray, each shape (bins,)
            ``distance_lo_m``, ``distance_hi_m``, ``distance_mean_m`` (of the bin's rows; NaN
            for none), ``rows``, ``received`` and ``lost_<cause>`` for every
            :class:`LossCause` but NONE.
        """
        self.finish()
        counts = self._distance
        edges = np.arange(counts.shape[0] + 1) * self.distance_bin_m
        rows = counts[:, :RECEIVED].sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_m = self._distance_sum_m / rows
        table: dict[str, NDArray[Any]] = {
            "distance_lo_m": edges[:-1],
            "distance_hi_m": edges[1:],
            "distance_mean_m": mean_m,
            "rows": rows,
            "received": counts[:, RECEIVED].copy(),
        }
        for c in LOSS_CAUSES:
            table[f"lost_{c.name.lower()}"] = counts[:, c.value].copy()
        return table

    @classmethod
    def of_table(
        cls,
        receptions: dict[str, NDArray[Any]],
        distance_bin_m: float,
        *,
        exact_delays: bool = True,
        delay_bin_s: float = 1e-5,
    ) -> RunAggregates:
        """Aggregates of a whole reception table (columns of
        :data:`cosim.net.frames.RECEPTION_COLUMNS`)."""
        missing = [c for c in ("sender", "created_s", *PER_RECEIVER) if c not in receptions]
        if missing:
            raise ValueError(f"reception table lacks {missing}")
        out = cls(distance_bin_m, exact_delays=exact_delays, delay_bin_s=delay_bin_s)
        n = np.asarray(receptions["sender"]).shape[0]
        for start in range(0, n, BLOCK_ROWS):
            out.add_block(
                {k: np.asarray(v)[start : start + BLOCK_ROWS] for k, v in receptions.items()}
            )
        return out


def histogram_percentiles(
    bins: NDArray[np.int64],
    counts: NDArray[np.int64],
    qs: Sequence[float],
    width: float,
    maximum: float,
) -> tuple[float, ...]:
    """Percentiles ``qs`` (0–100) of values known by a fixed-bin histogram.

    NumPy's ``linear`` percentile (interpolation between the order statistics at ranks
    ``floor(h)`` and ``ceil(h)``, ``h = q/100 · (n - 1)``), each order statistic taken as its
    bin's centre and clamped to ``maximum``: within ``width / 2`` of the exact percentile.

    Parameters
    ----------
    bins : ndarray of int, shape (B,)
        Bin indices (value in ``[bin·width, (bin+1)·width)``), increasing.
    counts : ndarray of int, shape (B,)
        Values per bin (> 0).
    qs : sequence of float
        Percentiles wanted.
    width : float
        Bin width (unit of the values).
    maximum : float
        Largest value.
    """
    cumulative = np.cumsum(counts)
    n = int(cumulative[-1])
    centres = np.minimum((bins + 0.5) * width, maximum)
    out = []
    for q in qs:
        h = q / 100.0 * (n - 1)
        lo, hi = int(np.floor(h)), int(np.ceil(h))
        v_lo = centres[np.searchsorted(cumulative, lo, side="right")]
        v_hi = centres[np.searchsorted(cumulative, hi, side="right")]
        out.append(float(v_lo + (h - lo) * (v_hi - v_lo)))
    return tuple(out)
