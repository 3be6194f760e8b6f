"""Detection quality per observer–target distance on the highway platoon (docs/awareness.md).

Run from the repository root: ``python benchmarks/platoon_by_distance.py [--seeds 5 6 7]``. It
runs ``scenarios/highway_platoon.toml`` (twelve vehicles on a straight road, emergency stop of
the leader, filters for neighbours heard within 150 m) once per seed, pools every
(observer, observed) pair of every seed by its distance bin (``summary.json``'s
``detection_by_distance``) and writes ``benchmarks/results/platoon_by_distance.json`` and the
figure ``docs/figures/highway_platoon_by_distance.png``: per 25 m bin the pairs' AUC, TPR at
FPR ≤ 0.05, detection delay, false alarms per minute and evidence ratio (each pair a dot, the
bin's mean a line). Models are learned once from ``highway_platoon_training.toml`` into a
temporary cache.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim.awareness.by_distance import DISTANCE_BIN_M, pair_distance_m  # noqa: E402
from cosim.config.scenario import load_scenario  # noqa: E402
from cosim.run import simulate  # noqa: E402

PLATOON = ROOT / "scenarios" / "highway_platoon.toml"
FIGURES = (
    ("auc", "AUC", (0.0, 1.02)),
    ("tpr_at_fpr_0.05", "TPR at FPR ≤ 0.05", (0.0, 1.02)),
    ("detection_delay_s", "detection delay (s)", None),
    ("false_alarms_per_minute", "false alarms per minute", None),
    ("evidence_ratio", "evidence ratio", (0.0, 1.02)),
)


def run_seed(seed: int, cache: Path) -> list[dict[str, Any]]:
    """Every remote pair of one run: its figures and distance."""
    scenario = load_scenario(PLATOON, [f"scenario.seed={seed}", f"awareness.cache_dir={cache}"])
    done = simulate(scenario)
    assert done.bank is not None
    metrics, _ = done.bank.evaluate()
    samples = done.sim.samples.columns()
    names = done.sim.names
    out = []
    for m in metrics:
        i, j = names.index(m["observer"]), names.index(m["observed"])
        own = i == j
        distance_m = 0.0 if own else pair_distance_m(samples, i, j)
        out.append({**m, "seed": seed, "own": own, "distance_m": distance_m})
    return out


def per_bin(pairs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Mean and standard deviation of each figure over the pairs of each bin."""
    rows = []
    bins = sorted({int(p["distance_m"] // DISTANCE_BIN_M) for p in pairs})
    for b in bins:
        inside = [p for p in pairs if int(p["distance_m"] // DISTANCE_BIN_M) == b]
        row: dict[str, Any] = {
            "from_m": b * DISTANCE_BIN_M,
            "to_m": (b + 1) * DISTANCE_BIN_M,
            "pairs": len(inside),
            "scored_pairs": sum(1 for p in inside if p.get("auc") is not None),
            "detected": sum(1 for p in inside if p.get("detected")),
        }
        for key, _, _ in FIGURES:
            values = [p[key] for p in inside if p.get(key) is not None]
            if key == "detection_delay_s":
                values = [p[key] for p in inside if p.get("detected")]
            row[f"{key}_mean"] = float(np.mean(values)) if values else None
            row[f"{key}_std"] = float(np.std(values)) if values else None
        rows.append(row)
    return rows


def figure(pairs: list[dict[str, Any]], rows: list[dict[str, Any]], path: Path) -> None:
    """One panel per figure: pairs as dots, the bin means as a line."""
    fig, axes = plt.subplots(len(FIGURES), 1, figsize=(7.0, 11.0), sharex=True)
    centres = np.array([(r["from_m"] + r["to_m"]) / 2 for r in rows])
    for ax, (key, label, ylim) in zip(axes, FIGURES, strict=True):
        for own, fmt, style in ((False, "o", {}), (True, "^", {"color": "C3", "alpha": 0.8})):
            chosen = [
                p
                for p in pairs
                if p["own"] == own
                and p.get(key) is not None
                and (key != "detection_delay_s" or p.get("detected"))
            ]
            kind = "the target's own view (0 m, no radio)" if own else "one pair (one seed)"
            ax.plot(
                [p["distance_m"] for p in chosen],
                [p[key] for p in chosen],
                fmt,
                ms=3,
                **{"color": "0.6", "alpha": 0.6, **style},
                label=kind,
            )
        means = [r[f"{key}_mean"] for r in rows]
        ok = [m is not None for m in means]
        ax.plot(
            centres[ok],
            [m for m in means if m is not None],
            "-s",
            color="C0",
            lw=2,
            label=f"mean per {DISTANCE_BIN_M:g} m bin",
        )
        ax.set_ylabel(label)
        if ylim is not None:
            ax.set_ylim(*ylim)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("observer–target distance while the target brakes (m)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=3, frameon=False, fontsize=8)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[5, 6, 7])
    parser.add_argument(
        "--out", type=Path, default=ROOT / "benchmarks/results/platoon_by_distance.json"
    )
    parser.add_argument(
        "--figure", type=Path, default=ROOT / "docs/figures/highway_platoon_by_distance.png"
    )
    args = parser.parse_args()
    t0 = time.perf_counter()
    pairs: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in args.seeds:
            pairs.extend(run_seed(seed, Path(tmp)))
    rows = per_bin([p for p in pairs if not p["own"]])
    own_rows = per_bin([p for p in pairs if p["own"]])
    keep = (
        "seed",
        "observer",
        "observed",
        "own",
        "distance_m",
        "detected",
        *(k for k, _, _ in FIGURES),
    )
    result = {
        "seeds": args.seeds,
        "own": own_rows[0] if own_rows else None,
        "bins": rows,
        "pairs": [{k: p.get(k) for k in keep} for p in pairs],
        "wall_s": time.perf_counter() - t0,
        "load_average": list(os.getloadavg()),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    figure(pairs, rows, args.figure)
    for r in [*own_rows, *rows]:
        print(
            f"{r['from_m']:5.0f}-{r['to_m']:3.0f} m  pairs {r['pairs']:3d}  "
            f"AUC {r['auc_mean']}  TPR {r['tpr_at_fpr_0.05_mean']}  "
            f"delay {r['detection_delay_s_mean']}  FA/min {r['false_alarms_per_minute_mean']}  "
            f"evidence {r['evidence_ratio_mean']}  detected {r['detected']}/{r['scored_pairs']}"
        )


if __name__ == "__main__":
    main()
