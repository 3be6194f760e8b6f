"""Builders shared by the MAC/PHY tests: parked stations on a real channel (no mocks)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import simpy

from channel.registry import build
from cosim.net.frames import Frame
from cosim.net.medium import Medium
from cosim.net.station import Station
from cosim.outputs.frame_log import FrameLog


@dataclass
class Network:
    env: simpy.Environment
    medium: Medium
    stations: list[Station]
    log: FrameLog
    positions_m: np.ndarray
    deliveries: list[tuple[int, int, float, float]] = field(default_factory=list)
    """(frame_id, receiver, rx_time_s passed, env.now at the call)."""

    def at(self, t_s: float, fn: Callable[[], Any]) -> None:
        """Run ``fn()`` at absolute time ``t_s``."""
        ev = self.env.timeout(t_s - self.env.now)
        ev.callbacks.append(lambda _e: fn())

    def send_at(self, t_s: float, station: int, size_bytes: int = 74) -> list[Frame | None]:
        """Make ``station`` send a frame at ``t_s``; the returned list receives the frame."""
        box: list[Frame | None] = []
        self.at(t_s, lambda: box.append(self.stations[station].send(size_bytes, None)))
        return box


def make_network(
    positions_m: np.ndarray,
    *,
    seed: int = 1,
    path_loss: tuple[str, dict[str, object]] = ("friis", {}),
    fading: tuple[str, dict[str, object]] = ("none", {}),
    reception: tuple[str, dict[str, object]] = ("threshold", {}),
    access_category: str | list[str] = "AC_BE",
    rate_mbps: float = 6.0,
    tx_power_dbm: float | np.ndarray = 20.0,
    cca_threshold_dbm: float = -85.0,
    ed_threshold_dbm: float = -65.0,
    cca_time_s: float = 8e-6,
    rx_tx_turnaround_s: float = 2e-6,
    cutoff_dbm: float = -110.0,
    queue_limit: int = 16,
    wants_out_of_range: bool = False,
    freq_hz: float = 5.9e9,
    frame_capture_db: float | None = None,
) -> Network:
    """A medium and one station per row of ``positions_m`` (parked), all streams from ``seed``."""
    pos = np.asarray(positions_m, dtype=np.float64)
    n = pos.shape[0]
    env = simpy.Environment()
    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(3 * n)]
    log = FrameLog(wants_out_of_range=wants_out_of_range)
    power = np.broadcast_to(np.asarray(tx_power_dbm, dtype=np.float64), (n,)).copy()
    net_box: list[Network] = []

    def deliver(frame: Frame, receiver: int, rx_time_s: float) -> None:
        net_box[0].deliveries.append((frame.frame_id, receiver, rx_time_s, env.now))

    medium = Medium(
        env,
        lambda: pos,
        build("path_loss", path_loss[0], path_loss[1]),
        build("fading", fading[0], fading[1]),
        build("reception", reception[0], reception[1]),
        freq_hz,
        power,
        link_rngs=streams[:n],
        decision_rngs=streams[n : 2 * n],
        cca_threshold_dbm=cca_threshold_dbm,
        ed_threshold_dbm=ed_threshold_dbm,
        cca_time_s=cca_time_s,
        rx_tx_turnaround_s=rx_tx_turnaround_s,
        frame_capture_db=frame_capture_db,
        cutoff_dbm=cutoff_dbm,
        subscribers=(log,),
        on_deliver=deliver,
    )
    acs = [access_category] * n if isinstance(access_category, str) else access_category
    stations = [
        Station(
            env,
            medium,
            i,
            acs[i],
            rate_mbps,
            rng=streams[2 * n + i],
            queue_limit=queue_limit,
        )
        for i in range(n)
    ]
    net = Network(env, medium, stations, log, pos)
    net_box.append(net)
    return net


def station_rng(seed: int, n: int, index: int) -> np.random.Generator:
    """An independent replica of station ``index``'s backoff stream in :func:`make_network`."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(3 * n)[2 * n + index])


def link_rng(seed: int, n: int, sender: int) -> np.random.Generator:
    """An independent replica of ``sender``'s fading stream in :func:`make_network`."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(3 * n)[sender])
