"""Benchmark: detection quality of the calibrated defaults over seeds, and on variants.

Run from the repository root: ``python benchmarks/bench_detection.py [--out FILE]``. It runs
``scenarios/emergency_stop.toml`` with no loss (``radio.ideal = true``) and scores the
follower's view of the leader, mean and 95 % t-interval over five seeds, for the base case and
for variants the defaults were not tuned on:

- ``base``: seeds 1–5;
- ``seeds``: seeds 6–10;
- ``pedestrian``: the pedestrian at 70 s instead of 110 s, seeds 1–5;
- ``laps2``, ``laps6``: models learned from 2 or 6 training laps instead of 4, seeds 1–5;
- ``noise``: the test run's sensor noise doubled (training unchanged), seeds 1–5.

Beside the per-sample ACC it reports the ACC of the alarm state the m-consecutive rule
declares (``acc_alarm_state``, :func:`agents.evaluation.alarm_state`), a different decision
rule: the one behind the detection delay and the false alarms per minute.
Run the families in two processes with ``--only``, e.g. ``--only base seeds pedestrian`` and
``--only laps2 laps6 noise`` with different ``--out`` files, then merge them with ``--merge``.

Models are learned once per training variant into a cache under a temporary directory. The
figures are written as JSON (default ``benchmarks/results/detection.json``) and printed as a
Markdown table; docs/awareness.md quotes them. Not a timed benchmark: wall time is printed for
information only.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim.config.scenario import load_scenario  # noqa: E402
from cosim.run import simulate  # noqa: E402

EMERGENCY = ROOT / "scenarios" / "emergency_stop.toml"
TRAINING = ROOT / "scenarios" / "perimeter_monitoring.toml"
LAP_S = 82.5
"""Duration of one training lap in perimeter_monitoring.toml (330 s for 4 laps)."""

KEYS = (
    "auc",
    "tpr_at_fpr_0.05",
    "balanced_accuracy",
    "acc",
    "acc_never_fire",
    "acc_alarm_state",
    "mean_theta_normal",
    "detection_delay_s",
    "false_alarms_per_minute",
    "threshold",
)

NOISE = ("sensing.position_noise_m=0.04", "sensing.steering_noise_rad=0.004")
NOISE_POWER = "sensing.power_noise_w=20.0"


def training_file(tmp: Path, laps: int) -> Path:
    """The training scenario with ``laps`` laps, written beside a cache in ``tmp``."""
    text = TRAINING.read_text(encoding="utf-8")
    text = text.replace("duration_s = 330.0", f"duration_s = {laps * LAP_S}")
    path = tmp / f"training_{laps}laps.toml"
    path.write_text(text, encoding="utf-8")
    return path


def families(tmp: Path) -> dict[str, list[list[str]]]:
    """Override lists per family, one per seed."""
    cache = f"awareness.cache_dir={tmp / 'cache'}"
    base = ["radio.ideal=true", cache]
    four = f"awareness.training={training_file(tmp, 4)}"
    out: dict[str, list[list[str]]] = {
        "base": [[*base, four, f"scenario.seed={s}"] for s in range(1, 6)],
        "seeds": [[*base, four, f"scenario.seed={s}"] for s in range(6, 11)],
        "pedestrian": [
            [*base, four, f"scenario.seed={s}", "mobility.pedestrian.time_s=70.0"]
            for s in range(1, 6)
        ],
        "noise": [[*base, four, f"scenario.seed={s}", *NOISE, NOISE_POWER] for s in range(1, 6)],
    }
    for laps in (2, 6):
        train = f"awareness.training={training_file(tmp, laps)}"
        out[f"laps{laps}"] = [[*base, train, f"scenario.seed={s}"] for s in range(1, 6)]
    return out


def pair_metrics(overrides: list[str]) -> dict[str, Any]:
    """The follower's view of the leader in one run."""
    done = simulate(load_scenario(EMERGENCY, overrides))
    if done.bank is None:
        raise RuntimeError("awareness is off")
    metrics, _ = done.bank.evaluate()
    (pair,) = [m for m in metrics if (m["observer"], m["observed"]) == ("follower", "leader")]
    return pair


def interval(values: list[float]) -> dict[str, float]:
    """Mean and 95 % t-interval half width."""
    a = np.asarray(values, dtype=np.float64)
    half = float(stats.t.ppf(0.975, a.size - 1) * a.std(ddof=1) / np.sqrt(a.size))
    return {"mean": float(a.mean()), "ci95": half, "min": float(a.min()), "max": float(a.max())}


def run_families(only: list[str] | None) -> dict[str, Any]:
    """Run the families (all, or those named in ``only``) and summarise each."""
    start = time.perf_counter()
    results: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp_name:
        for family, runs in families(Path(tmp_name)).items():
            if only and family not in only:
                continue
            rows = [pair_metrics(overrides) for overrides in runs]
            summary: dict[str, Any] = {"runs": rows, "not_detected": 0}
            for key in KEYS:
                values = [r[key] for r in rows if r.get(key) is not None]
                if values:
                    summary[key] = interval([float(v) for v in values])
            for key in ("acc", "acc_alarm_state"):
                summary[f"{key}_minus_never_fire"] = interval(
                    [float(r[key]) - float(r["acc_never_fire"]) for r in rows]
                )
            summary["not_detected"] = sum(1 for r in rows if not r["detected"])
            results[family] = summary
            print(f"{family}: done ({time.perf_counter() - start:.0f} s)", file=sys.stderr)
    return results


TABLE = (
    ("auc", 3),
    ("tpr_at_fpr_0.05", 3),
    ("balanced_accuracy", 3),
    ("acc", 3),
    ("acc_never_fire", 3),
    ("acc_minus_never_fire", 4),
    ("acc_alarm_state", 3),
    ("acc_alarm_state_minus_never_fire", 4),
    ("mean_theta_normal", 3),
    ("detection_delay_s", 3),
    ("false_alarms_per_minute", 2),
)


def table(results: dict[str, Any]) -> str:
    """The summaries as a Markdown table (mean ± 95 % half width)."""
    lines = [
        "| family | AUC | TPR@FPR≤0.05 | bal. acc | ACC | never-fire ACC | ACC − never-fire |"
        " ACC alarm state | alarm state − never-fire | θ normal | delay s | false alarms/min |"
        " not detected |",
        "|" + "---|" * (len(TABLE) + 2),
    ]
    for family, s in results.items():
        cells = [
            f"{s[k]['mean']:.{d}f} ± {s[k]['ci95']:.{d}f}" if k in s else "-" for k, d in TABLE
        ]
        runs = len(s["runs"])
        lines.append(f"| {family} | " + " | ".join(cells) + f" | {s['not_detected']}/{runs} |")
    return "\n".join(lines)


def main() -> int:
    """Run every family (or merge earlier outputs) and write the JSON figures."""
    parser = argparse.ArgumentParser(description="detection benchmark over seeds and variants")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/detection.json")
    parser.add_argument("--only", nargs="*", help="families to run (default: all)")
    parser.add_argument(
        "--merge", nargs="*", type=Path, help="merge these outputs into --out instead of running"
    )
    args = parser.parse_args()
    start = time.perf_counter()
    if args.merge:
        results: dict[str, Any] = {}
        for path in args.merge:
            results.update(json.loads(path.read_text(encoding="utf-8")))
        order = ("base", "seeds", "pedestrian", "noise", "laps2", "laps6")
        results = {k: results[k] for k in sorted(results, key=order.index)}
    else:
        results = run_families(args.only)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    print(table(results))
    print(f"wall {time.perf_counter() - start:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
