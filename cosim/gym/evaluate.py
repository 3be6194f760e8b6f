"""Evaluate policies on a gym scenario over seeds and print a table (no RL library needed)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from cosim.gym.env import AwarenessBudgetEnv
from cosim.gym.policies import Policy

PolicyFactory = Callable[[spaces.Space[Any]], Policy]


@dataclass(frozen=True)
class EpisodeResult:
    """What one episode of one policy gave.

    Attributes
    ----------
    policy : str
        Name of the policy.
    seed : int
        The scenario seed.
    mean_reward : float
        Mean reward per step.
    theta_error : float
        Mean of ``|θ_observer(ego) − θ_ego(ego)|`` over steps.
    position_error_m : float
        Mean error of the observers' last known position of the ego (m).
    airtime_ms_per_s : float
        The ego's time on the air per simulated second (ms/s).
    cbr : float
        Mean channel busy ratio at the ego.
    auc : float
        AUC of the first other member's view of the ego (NaN when labels are one class).
    """

    policy: str
    seed: int
    mean_reward: float
    theta_error: float
    position_error_m: float
    airtime_ms_per_s: float
    cbr: float
    auc: float


METRICS = ("mean_reward", "theta_error", "position_error_m", "airtime_ms_per_s", "cbr", "auc")


def run_episode(env: AwarenessBudgetEnv, policy: Policy, name: str, seed: int) -> EpisodeResult:
    """Run one episode of ``policy`` with ``reset(seed=seed)``."""
    obs, _ = env.reset(seed=seed)
    policy.reset()
    rewards, theta, position, cbr = [], [], [], []
    airtime_ms = 0.0
    while True:
        obs, reward, _, truncated, info = env.step(policy(obs))
        rewards.append(float(reward))
        theta.append(info["theta_error"])
        position.append(info["position_error_m"])
        cbr.append(info["cbr"])
        airtime_ms += info["airtime_ms"]
        if truncated:
            break
    episode = env.episode
    if episode is None:
        raise RuntimeError("episode vanished")
    observer = 1 if env.ego == 0 else 0
    metrics, _ = episode.bank.evaluate()
    names = episode.sim.names
    auc = next(
        (
            m["auc"]
            for m in metrics
            if m["observer"] == names[observer] and m["observed"] == names[env.ego]
        ),
        None,
    )
    return EpisodeResult(
        name,
        seed,
        float(np.mean(rewards)),
        float(np.mean(theta)),
        float(np.mean(position)),
        airtime_ms / episode.duration_s,
        float(np.mean(cbr)),
        math.nan if auc is None else float(auc),
    )


def evaluate(
    env: AwarenessBudgetEnv, policies: Mapping[str, PolicyFactory], seeds: Sequence[int]
) -> list[EpisodeResult]:
    """Every policy over every seed (the same seeds for all: common random numbers)."""
    return [
        run_episode(env, factory(env.action_space), name, seed)
        for name, factory in policies.items()
        for seed in seeds
    ]


def summarise(results: Sequence[EpisodeResult]) -> dict[str, dict[str, tuple[float, float]]]:
    """Per policy and metric: mean and 95 % half-width over seeds (t quantile)."""
    from scipy import stats

    out: dict[str, dict[str, tuple[float, float]]] = {}
    for name in dict.fromkeys(r.policy for r in results):
        rows = [r for r in results if r.policy == name]
        out[name] = {}
        for metric in METRICS:
            values = np.array([getattr(r, metric) for r in rows], dtype=float)
            values = values[np.isfinite(values)]
            if values.size == 0:
                out[name][metric] = (math.nan, math.nan)
                continue
            half = (
                float(
                    stats.t.ppf(0.975, values.size - 1)
                    * values.std(ddof=1)
                    / math.sqrt(values.size)
                )
                if values.size > 1
                else math.nan
            )
            out[name][metric] = (float(values.mean()), half)
    return out


def format_table(results: Sequence[EpisodeResult]) -> str:
    """A Markdown table: one row per policy, mean ± 95 % half-width over seeds."""
    summary = summarise(results)
    header = [
        "policy",
        "reward/step",
        "θ error",
        "position error (m)",
        "airtime (ms/s)",
        "CBR",
        "AUC",
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name, metrics in summary.items():
        cells = [name]
        for metric in METRICS:
            mean, half = metrics[metric]
            cells.append(
                "—"
                if not math.isfinite(mean)
                else f"{mean:.4f}"
                if not math.isfinite(half)
                else f"{mean:.4f} ± {half:.4f}"
            )
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
