"""Evaluate the gym's baseline policies over seeds on the loaded scenario and print a table.

Run it from the repository root as ``python docs/examples/gym_baselines.py --seeds 1 2 3 4 5``
(about 15 minutes on a loaded 2-core machine; ``--seeds`` and ``--duration`` shorten it). The
loaded scenario (``scenarios/gym/loaded.toml``) puts the two carts of the emergency stop beside
50 parked vehicles beaconing 1100 B frames at 6 Mbps: the CBR sits above the 0.6 target, so
every millisecond on the air costs the surcharge. No RL library is needed.

Any scenario key can be changed with ``--set``, e.g. the carts' data rate
(``--set radio.data_rate_mbps=6``), as if the file's table read::

    [radio]
    data_rate_mbps = 6.0
    tx_power_dbm = 20.0
"""

from __future__ import annotations

import argparse
import logging

from cosim.gym import AwarenessBudgetEnv
from cosim.gym.evaluate import evaluate, format_table
from cosim.gym.policies import BASELINES


def main() -> None:
    """Parse the arguments, evaluate every baseline, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="loaded")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    parser.add_argument("--duration", type=float, default=None, help="override duration_s (s)")
    parser.add_argument("--set", action="append", default=[], help="KEY=VALUE scenario override")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    overrides = [f"scenario.duration_s={args.duration}"] if args.duration else []
    overrides += args.set
    env = AwarenessBudgetEnv(args.scenario, overrides=overrides)
    results = evaluate(env, BASELINES, args.seeds)
    print(f"{args.scenario}: ego = {env.ego_name}, seeds {args.seeds}, mean ± 95 % CI over seeds")
    print(format_table(results))


if __name__ == "__main__":
    main()
