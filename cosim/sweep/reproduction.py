"""The paper's tables, mechanism by mechanism, from a finished ``paper_reproduction`` sweep.

``python -m cosim.sweep.reproduction SWEEP_DIR`` reads the sweep's ``manifest.json`` and every
run, and writes ``reproduction.json`` (every number), ``reproduction.md`` (the tables quoted
in ``docs/results.md``) and ``auc_drop_vs_loss.png`` into ``SWEEP_DIR``:

- **Packet-loss table** (the paper's Table "packet loss ratio"): the distance study's
  leader → follower losses per K convention, K and data rate, pooled over seeds, with the exact
  (Clopper–Pearson) binomial 95 % interval; the K = 0 / K = 3 ratio against the paper's
  and against the deep-fade bound of i.i.d. Rician fading with a threshold receiver,
  ``(K0 + 1) e^(−K0) / ((K3 + 1) e^(−K3))`` for the effective K of each convention.
- **ROC tables** (AUC and ACC per K and rate): the emergency-stop runs re-scored from their
  records (:mod:`cosim.awareness.rescore`) under each scoring-only lost-sample policy and each
  evaluation window, the live zero-observation runs, and the no-loss reference; mean over seeds
  with the sweep's logit-scale t-interval, and the AUC drop from no loss paired by seed.

Nothing is simulated here; every number comes from the run directories.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim.awareness.rescore import DEFAULT_WINDOWS, clean, read_run_records, score_records
from cosim.errors import CosimError
from cosim.outputs.atomic import atomic_write_text
from cosim.outputs.table_read import read_table
from cosim.sweep.intervals import Interval, mean_ci, metric_ci
from cosim.sweep.loss_ratio import loss_interval
from cosim.sweep.paper_values import (
    K_VALUES,
    PAPER_ACC,
    PAPER_AUC,
    PAPER_PLR,
    RATES,
    effective_k,
)
from cosim.sweep.reproduction_figure import plot_auc_drop
from cosim.sweep.reproduction_tables import distance_markdown, loss_markdown, roc_markdown

logger = logging.getLogger(__name__)

LOSS_REFERENCE = ""
"""The distance study is the sweep's grid (no reference)."""


class ReproductionError(CosimError):
    """The directory is not a finished ``paper_reproduction`` sweep."""


@dataclass(frozen=True)
class Run:
    """One run of the manifest."""

    path: Path
    reference: str
    axes: dict[str, Any]
    seed: int


def load_runs(sweep_dir: Path) -> list[Run]:
    """Every run the sweep's manifest lists (:class:`ReproductionError` if one is missing)."""
    try:
        manifest = json.loads((sweep_dir / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise ReproductionError(f"{sweep_dir}/manifest.json: not readable ({exc})") from None
    configs = {c["label"]: c for c in manifest["configurations"]}
    runs = []
    for entry in manifest["runs"]:
        config = configs[entry["configuration"]]
        path = sweep_dir / entry["dir"]
        if not (path / "summary.json").is_file():
            raise ReproductionError(f"{path}: unfinished run (re-run the sweep to finish it)")
        runs.append(Run(path, config["reference"], dict(config["axes"]), int(entry["seed"])))
    return runs


def link_counts(summary: dict[str, Any], sender: str, receiver: str) -> tuple[int, int]:
    """(frames sent, frames received) on the ``sender → receiver`` link of a run."""
    for link in summary["links"]:
        if link["sender"] == sender and link["receiver"] == receiver:
            return int(link["frames_sent"]), int(link["frames_received"])
    raise ReproductionError(f"no {sender} -> {receiver} link in the run")


def loss_table(runs: Iterable[Run], observer: str, observed: str) -> list[dict[str, Any]]:
    """The distance study's pooled loss per (convention, K, rate) with exact binomial intervals."""
    pooled: dict[tuple[str, float, int], list[int]] = {}
    for run in runs:
        if run.reference != LOSS_REFERENCE:
            continue
        summary = json.loads((run.path / "summary.json").read_text(encoding="utf-8"))
        sent, received = link_counts(summary, observed, observer)
        key = (
            str(run.axes["channel.k_convention"]),
            float(run.axes["channel.k_factor"]),
            int(run.axes["radio.data_rate_mbps"]),
        )
        counts = pooled.setdefault(key, [0, 0, 0])
        counts[0] += sent
        counts[1] += sent - received
        counts[2] += 1
    rows = []
    for (convention, k, rate), (sent, lost, seeds) in sorted(pooled.items()):
        low, high = loss_interval(lost, sent)
        rows.append(
            {
                "convention": convention,
                "k_factor": k,
                "k_effective": effective_k(k, convention),
                "data_rate_mbps": rate,
                "seeds": seeds,
                "sent": sent,
                "lost": lost,
                "packet_loss_ratio": lost / sent,
                "low": low,
                "high": high,
                "paper": PAPER_PLR.get(rate, {}).get(k),
            }
        )
    return rows


def distance_table(runs: Iterable[Run]) -> list[dict[str, Any]]:
    """Losses per distance bin (both directions, pooled over seeds) of the distance study."""
    pooled: dict[tuple[str, float, int, float, float], list[int]] = {}
    for run in runs:
        if run.reference != LOSS_REFERENCE:
            continue
        bins = read_table(run.path / "distance_bins.csv")
        key = (
            str(run.axes["channel.k_convention"]),
            float(run.axes["channel.k_factor"]),
            int(run.axes["radio.data_rate_mbps"]),
        )
        for lo, hi, rows, received in zip(
            bins["distance_lo_m"],
            bins["distance_hi_m"],
            bins["rows"],
            bins["received"],
            strict=True,
        ):
            counts = pooled.setdefault((*key, float(lo), float(hi)), [0, 0])
            counts[0] += int(rows)
            counts[1] += int(rows) - int(received)
    out = []
    for (convention, k, rate, lo, hi), (sent, lost) in sorted(pooled.items()):
        low, high = loss_interval(lost, sent)
        out.append(
            {
                "convention": convention,
                "k_factor": k,
                "data_rate_mbps": rate,
                "distance_lo_m": lo,
                "distance_hi_m": hi,
                "sent": sent,
                "lost": lost,
                "packet_loss_ratio": lost / sent if sent else math.nan,
                "low": low,
                "high": high,
            }
        )
    return out


def detection_rows(runs: Iterable[Run], windows: Sequence[int]) -> list[dict[str, Any]]:
    """Every emergency-stop run's follower → leader figures per mechanism and window."""
    rows = []
    for run in runs:
        if run.reference == LOSS_REFERENCE:
            continue
        records = read_run_records(run.path)
        scored = score_records(records, windows=windows)
        summary = json.loads((run.path / "summary.json").read_text(encoding="utf-8"))
        sent, received = link_counts(summary, "leader", "follower")
        for row in scored["rows"]:
            if (row["observer"], row["observed"]) != ("follower", "leader"):
                continue
            rows.append(
                {
                    "reference": run.reference,
                    "k_factor": float(run.axes.get("channel.k_factor", math.nan)),
                    "data_rate_mbps": int(run.axes["radio.data_rate_mbps"]),
                    "seed": run.seed,
                    "policy": row["policy"],
                    "window": row["window_samples"],
                    "auc": row.get("auc"),
                    "acc": row.get("acc"),
                    "acc_never_fire": row.get("acc_never_fire"),
                    "balanced_accuracy": row.get("balanced_accuracy"),
                    "loss_ratio": 1.0 - received / sent,
                }
            )
    return rows


def interval_dict(interval: Interval) -> dict[str, float]:
    """An interval as JSON numbers."""
    return {"mean": interval.mean, "low": interval.low, "high": interval.high, "n": interval.n}


def roc_table(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Mean and interval of AUC, ACC and the paired AUC drop per mechanism, window, K, rate."""

    def value(r: dict[str, Any], key: str) -> float:
        v = r.get(key)
        return math.nan if v is None else float(v)

    no_loss = {
        (r["data_rate_mbps"], r["seed"], r["window"]): r
        for r in rows
        if r["reference"] == "no_loss" and r["policy"] == "hold"
    }
    groups: dict[tuple[str, int, str, int], list[dict[str, Any]]] = {}
    for r in rows:
        if r["reference"] == "no_loss":
            if r["policy"] != "hold":
                continue
            key = ("no loss", r["window"], "no loss", r["data_rate_mbps"])
        else:
            mechanism = "zero_observation" if r["reference"] == "zero_observation" else r["policy"]
            key = (mechanism, r["window"], f"{r['k_factor']:g}", r["data_rate_mbps"])
        groups.setdefault(key, []).append(r)
    out = []
    for (mechanism, window, k, rate), members in sorted(groups.items()):
        drops = [
            value(no_loss[(rate, m["seed"], window)], "auc") - value(m, "auc")
            for m in members
            if (rate, m["seed"], window) in no_loss
        ]
        paper_key: str | float = k if k == "no loss" else float(k)
        paper_auc = PAPER_AUC[rate].get(paper_key)
        paper_drop = None if paper_auc is None else PAPER_AUC[rate]["no loss"] - paper_auc
        out.append(
            {
                "mechanism": mechanism,
                "window": window,
                "k_factor": k,
                "data_rate_mbps": rate,
                "auc": interval_dict(metric_ci("auc", [value(m, "auc") for m in members])),
                "acc": interval_dict(metric_ci("acc", [value(m, "acc") for m in members])),
                "acc_never_fire": interval_dict(
                    mean_ci([value(m, "acc_never_fire") for m in members])
                ),
                "auc_drop": interval_dict(mean_ci(drops)),
                "loss_ratio": interval_dict(mean_ci([m["loss_ratio"] for m in members])),
                "paper_auc": paper_auc,
                "paper_acc": PAPER_ACC[rate].get(paper_key),
                "paper_auc_drop": paper_drop,
            }
        )
    return out


def write_reproduction(
    sweep_dir: str | Path, windows: Sequence[int] = DEFAULT_WINDOWS
) -> tuple[Path, Path]:
    """Write ``reproduction.json`` and ``reproduction.md`` into ``sweep_dir``; their paths."""
    root = Path(sweep_dir)
    runs = load_runs(root)
    losses = loss_table(runs, "follower", "leader")
    by_distance = distance_table(runs)
    roc = roc_table(detection_rows(runs, windows))
    data = {
        "packet_loss": losses,
        "packet_loss_by_distance": by_distance,
        "roc": roc,
        "windows": list(windows),
    }
    json_path, md_path = root / "reproduction.json", root / "reproduction.md"
    atomic_write_text(
        json_path, json.dumps(clean(data), indent=2, sort_keys=True, allow_nan=False) + "\n"
    )
    text = (
        f"# The paper's tables, mechanism by mechanism ({root.name})\n\n"
        "Mean ±half-width of the 95 % interval over seeds (logit-scale t for AUC and ACC, t for "
        "differences); losses pooled over seeds with the exact binomial (Clopper–Pearson) "
        "interval; loss-ratio ratios with the Katz log interval.\n\n"
        "## Packet-loss ratio: distance study, 20 dBm, leader → follower\n\n"
        + loss_markdown(losses)
        + "\n### By distance (25 m bins, both directions, linear K)\n\n"
        + distance_markdown(by_distance)
        + "\n## ROC features: emergency stop, 4 dBm, follower's view of the leader\n\n"
        + roc_markdown(roc, windows)
    )
    atomic_write_text(md_path, text)
    paper = {
        rate: {
            k: (PAPER_PLR[rate][k], PAPER_AUC[rate]["no loss"] - PAPER_AUC[rate][k])
            for k in K_VALUES
        }
        for rate in RATES
    }
    plot_auc_drop(roc, paper, root)
    return json_path, md_path


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m cosim.sweep.reproduction SWEEP_DIR``; exit 2 with one line on bad input."""
    parser = argparse.ArgumentParser(prog="python -m cosim.sweep.reproduction")
    parser.add_argument("sweep_dir", type=Path, help="a finished paper_reproduction sweep")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        paths = write_reproduction(args.sweep_dir)
    except CosimError as exc:
        logger.error("error: %s", exc)
        return 2
    for path in paths:
        logger.info("wrote %s", path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
