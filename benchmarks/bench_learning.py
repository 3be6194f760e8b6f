"""Benchmark: offline training of a switching DBN on 3200 samples of 4-D observations.

Run from the repository root: ``python benchmarks/bench_learning.py``. Prints a Markdown table
(best / median of the repeats) for the whole ``agents.learning.train`` call and its stages.
The data are the tests' synthetic cart laps (x, y, steering, power at 10 Hz).
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.learning import TrainConfig, train
from agents.learning.gng import fit_gng
from agents.learning.normalisation import fit_bounds
from agents.learning.null_force import null_force_filter
from tests.agents.learning.synthetic import DT_S, simulate_run

N_SAMPLES = 3200
REPEATS = 5


def _time(fn: object, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()  # type: ignore[operator]
        out.append(time.perf_counter() - t0)
    return out


def main() -> None:
    obs = simulate_run(4, np.random.default_rng(0)).observations[:N_SAMPLES]
    cfg = TrainConfig()
    z = fit_bounds(obs).normalise(obs)
    nf = null_force_filter(z, cfg.null_force_process_var, cfg.null_force_obs_var)
    states = nf.states[1:]
    rates = nf.innovations[1:] / DT_S
    rates_unit = fit_bounds(rates).normalise(rates)
    ws, wd = cfg.derivative_feature_weights
    deriv_feat = np.hstack([ws * states, wd * rates_unit])
    rows = {
        "train() total": _time(lambda: train(obs, DT_S, cfg, np.random.default_rng(1)), REPEATS),
        "null-force filter": _time(
            lambda: null_force_filter(z, cfg.null_force_process_var, cfg.null_force_obs_var),
            REPEATS,
        ),
        "GNG-U on states (35 nodes)": _time(
            lambda: fit_gng(states, cfg.state_gng, np.random.default_rng(1)), REPEATS
        ),
        "GNG-U on derivatives (35 nodes)": _time(
            lambda: fit_gng(deriv_feat, cfg.derivative_gng, np.random.default_rng(1)), REPEATS
        ),
    }
    model = train(obs, DT_S, cfg, np.random.default_rng(1))
    epochs_s = len(fit_gng(states, cfg.state_gng, np.random.default_rng(1)).quantisation_errors)
    print(f"## Learning: `agents.learning.train` on {obs.shape[0]} × {obs.shape[1]} samples")
    print()
    print(
        f"Model: {model.state_means.shape[0]} state letters, "
        f"{model.derivative_means.shape[0]} derivative letters, {model.n_words} words; "
        f"state GNG converged in {epochs_s} epochs. Best / median of {REPEATS} runs."
    )
    print()
    print("| stage | best (s) | median (s) |")
    print("|---|---:|---:|")
    for name, times in rows.items():
        print(f"| {name} | {min(times):.3f} | {statistics.median(times):.3f} |")


if __name__ == "__main__":
    main()
