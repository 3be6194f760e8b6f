"""Detection quality per observer–target distance bin (``summary.json``: ``detection_by_distance``).

The distance of a pair is the median true distance between the two vehicles at the observed
vehicle's abnormal samples (at all their common samples when it has none): the geometry the
radio had while there was something to detect. Pairs are grouped in bins of
:data:`DISTANCE_BIN_M`; each bin reports how many pairs it holds and, over them, the mean AUC,
the mean TPR at FPR ≤ 0.05, how many detected the event, the median and mean detection delay of
those that did, the mean false alarms per minute and the mean evidence ratio (share of samples
the observer had θ for). A vehicle's view of itself (distance 0, no radio) is reported apart,
as ``own``. Every figure is computed per pair by :func:`agents.evaluation.detection_metrics`;
this module only groups them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

DISTANCE_BIN_M = 25.0
"""Width of the distance bins (m), as the highway validation's PDR bins."""


def pair_distance_m(samples: Mapping[str, NDArray[Any]], observer: int, observed: int) -> float:
    """Median true distance (m) between two vehicles at the observed one's abnormal samples.

    Samples are matched by index ``k`` (every vehicle samples at the same rate); NaN if the two
    share no sample.
    """
    mine = samples["vehicle"] == observer
    theirs = samples["vehicle"] == observed
    k_mine, k_theirs = samples["k"][mine], samples["k"][theirs]
    common, at_mine, at_theirs = np.intersect1d(k_mine, k_theirs, return_indices=True)
    if common.size == 0:
        return math.nan
    dx = samples["x_m"][mine][at_mine] - samples["x_m"][theirs][at_theirs]
    dy = samples["y_m"][mine][at_mine] - samples["y_m"][theirs][at_theirs]
    distance_m = np.hypot(dx, dy)
    abnormal = samples["abnormal"][theirs][at_theirs].astype(bool)
    return float(np.median(distance_m[abnormal] if abnormal.any() else distance_m))


def _mean(values: Sequence[float | None]) -> float | None:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(finite)) if finite else None


def summarise(entries: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The bin's figures over its pairs' ``detection`` entries."""
    scored = [e for e in entries if e.get("auc") is not None]
    delays = [
        float(e["detection_delay_s"])
        for e in scored
        if e.get("detected") and e.get("detection_delay_s") is not None
    ]
    return {
        "pairs": len(entries),
        "scored_pairs": len(scored),
        "auc_mean": _mean([e["auc"] for e in scored]),
        "auc_min": min((float(e["auc"]) for e in scored), default=None),
        "tpr_at_fpr_0.05_mean": _mean([e.get("tpr_at_fpr_0.05") for e in scored]),
        "detected": sum(1 for e in scored if e.get("detected")),
        "detection_delay_s_median": float(np.median(delays)) if delays else None,
        "detection_delay_s_mean": _mean(delays),
        "false_alarms_per_minute_mean": _mean([e.get("false_alarms_per_minute") for e in scored]),
        "evidence_ratio_mean": _mean([e.get("evidence_ratio") for e in entries]),
    }


def detection_by_distance(
    metrics: Sequence[Mapping[str, Any]],
    samples: Mapping[str, NDArray[Any]],
    names: Sequence[str],
    bin_m: float = DISTANCE_BIN_M,
) -> dict[str, Any]:
    """Group the per-pair ``detection`` entries of a run by observer–target distance.

    Parameters
    ----------
    metrics : the run's ``detection`` entries (``observer``, ``observed`` names, figures)
    samples : the sample log's columns (true ``x_m``, ``y_m``, ``abnormal``, ``vehicle``, ``k``)
    names : vehicle names in station order
    bin_m : bin width (m)

    Returns
    -------
    dict
        ``bin_m``, ``own`` (the vehicles' views of themselves), ``bins`` (one dict per
        non-empty bin: ``from_m``, ``to_m`` and :func:`summarise`'s figures, nearest first) and
        ``pairs`` (observer, observed, distance_m of every pair).
    """
    index = {name: i for i, name in enumerate(names)}
    own: list[Mapping[str, Any]] = []
    binned: dict[int, list[Mapping[str, Any]]] = {}
    pairs = []
    for entry in metrics:
        i, j = index[entry["observer"]], index[entry["observed"]]
        if i == j:
            own.append(entry)
            continue
        distance_m = pair_distance_m(samples, i, j)
        pairs.append(
            {"observer": entry["observer"], "observed": entry["observed"], "distance_m": distance_m}
        )
        if math.isfinite(distance_m):
            binned.setdefault(int(distance_m // bin_m), []).append(entry)
    bins = [
        {"from_m": b * bin_m, "to_m": (b + 1) * bin_m, **summarise(binned[b])}
        for b in sorted(binned)
    ]
    return {"bin_m": bin_m, "own": summarise(own), "bins": bins, "pairs": pairs}
