"""A reproducible random run used by several tests: mixed distances, loads, sizes and ACs."""

from __future__ import annotations

import numpy as np
from net_builders import Network, make_network

ACS = ["AC_BE", "AC_VO", "AC_VI", "AC_BK"]


def random_run(
    seed: int = 42,
    n_stations: int = 10,
    duration_s: float = 4.0,
    rate_hz: float = 40.0,
    reception: str = "sinr",
) -> Network:
    """Stations scattered on 600 m × 40 m sending Poisson traffic of random sizes.

    Log-distance (exponent 2.5) with Rician K = 3: neighbours within ~40 m trip energy detection,
    ~100 m decode each other, the far ones are only interference (hidden terminals).
    """
    layout = np.random.default_rng(seed + 1000)
    pos = np.c_[layout.uniform(0.0, 600.0, n_stations), layout.uniform(0.0, 40.0, n_stations)]
    net = make_network(
        pos,
        seed=seed,
        path_loss=("log_distance", {"exponent": 2.5}),
        fading=("rician", {"k_factor": 3.0}),
        reception=(reception, {}),
        access_category=[ACS[i % 4] for i in range(n_stations)],
        rate_mbps=6.0,
        tx_power_dbm=23.0,
        queue_limit=4,
    )
    traffic = np.random.default_rng(seed + 2000)
    for i in range(n_stations):
        t = float(traffic.exponential(1.0 / rate_hz))
        while t < duration_s:
            net.send_at(t, i, size_bytes=int(traffic.integers(40, 400)))
            t += float(traffic.exponential(1.0 / rate_hz))
    net.env.run(until=duration_s + 0.1)
    return net
