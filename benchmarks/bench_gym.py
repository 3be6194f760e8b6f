"""Wall time of one gym step: emergency_stop (two carts, awareness) and the loaded scenario.

    python benchmarks/bench_gym.py [--steps 300] [--markdown docs/perf/gym.md]

One step is one beacon interval of the ego (100 ms simulated) with the "always observations"
policy and rendering off. For each scenario the same stretch of simulated time is also run by
``cosim run``'s path (:func:`cosim.run.simulate`'s Simulation with the awareness bank, no gym),
so what the gym adds — stopping the kernel every step, building the observation and the reward —
is the difference. Times are the best of ``--repeat`` passes (machine load is printed: the
machine is shared, so figures taken under load are upper bounds).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from cosim.awareness.bank import AwarenessBank
from cosim.engine.kernel import Simulation
from cosim.gym.env import AwarenessBudgetEnv
from cosim.gym.episode import Episode
from cosim.gym.policies import AlwaysObservations

ROOT = Path(__file__).resolve().parents[1]
WARMUP_STEPS = 20


def gym_step_s(env: AwarenessBudgetEnv, steps: int, seed: int) -> tuple[float, float]:
    """Mean wall and CPU time of ``steps`` steps after a warm-up (s)."""
    policy = AlwaysObservations(env.action_space)
    obs, _ = env.reset(seed=seed)
    for _ in range(WARMUP_STEPS):
        obs = env.step(policy(obs))[0]
    start, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        obs = env.step(policy(obs))[0]
    return (time.perf_counter() - start) / steps, (time.process_time() - cpu) / steps


def plain_run_s(env: AwarenessBudgetEnv, steps: int, seed: int) -> tuple[float, float]:
    """Wall and CPU time per 100 ms of the same stretch run straight through (s)."""
    gym = env.gym_scenario.with_seed(seed)
    if gym.gym.background.count:  # the same world and policies as the env, without stopping
        episode = Episode(
            gym,
            env.models,
            max_neighbours=1,
            age_cap_s=1.0,
            distance_cap_m=1.0,
            weights=env.weights,
        )
        sim = episode.sim
    else:
        sim = Simulation(gym.scenario, content_policy=AwarenessBank(env.models))
    t0 = WARMUP_STEPS * sim.period_s
    sim.run(until_s=t0)
    start, cpu = time.perf_counter(), time.process_time()
    sim.run(until_s=t0 + steps * sim.period_s)
    return (time.perf_counter() - start) / steps, (time.process_time() - cpu) / steps


def main() -> None:
    """Measure and print (and optionally write) the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--markdown", type=Path, default=None)
    args = parser.parse_args()
    duration = (WARMUP_STEPS + args.steps + 5) / 10
    rows = []
    for name in ("emergency_stop", "loaded"):
        env = AwarenessBudgetEnv(name, overrides=[f"scenario.duration_s={duration}"])
        step = min(gym_step_s(env, args.steps, seed=1) for _ in range(args.repeat))
        plain = min(plain_run_s(env, args.steps, seed=1) for _ in range(args.repeat))
        vehicles = len(env.episode.sim.names) if env.episode else 0
        rows.append((name, vehicles, 1e3 * step[0], 1e3 * step[1], 1e3 * plain[0], 1e3 * plain[1]))
    load = os.getloadavg()
    lines = [
        f"Gym step time, {args.steps} steps of 100 ms (best of {args.repeat}), always "
        f"observations, rendering off; load average "
        f"{load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} on {os.cpu_count()} cores.",
        "",
        "| scenario | vehicles | gym step, wall (ms) | CPU (ms) | without the gym, wall (ms) "
        "| CPU (ms) |",
        "|---|---|---|---|---|---|",
    ]
    for name, n, wall, cpu, plain_wall, plain_cpu in rows:
        lines.append(
            f"| {name} | {n} | {wall:.2f} | {cpu:.2f} | {plain_wall:.2f} | {plain_cpu:.2f} |"
        )
    lines += [
        "",
        "Wall time is what a training loop waits; CPU time is this process's own (less "
        "sensitive to other processes on a shared machine). 'Without the gym': the same 100 ms "
        "of simulated time run straight through by the kernel and the awareness bank.",
    ]
    text = "\n".join(lines)
    print(text)
    if args.markdown is not None:
        args.markdown.write_text("# Gym step time\n\n" + text + "\n")


if __name__ == "__main__":
    main()
