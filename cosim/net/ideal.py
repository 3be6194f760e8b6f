"""The no-loss reference (``radio.ideal = true``): every frame reaches every other vehicle.

Each frame goes on the air the moment it is handed over (no contention, no queueing) and
arrives at every other vehicle after its airtime plus the propagation delay d/c. This is the
paper's "no loss" row: perfect communication with the physical minimum of delay.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import cast

import numpy as np
import simpy
from numpy.typing import NDArray

from channel.protocols import LossCause, PathLossModel
from cosim.net.frames import Frame, FrameSubscriber, StationCounters
from cosim.net.phy import airtime_s, propagation_delay_s

DeliverCallback = Callable[[Frame, int, float], None]


class IdealNetwork:
    """Delivers every frame to every other station, on time, without loss.

    Parameters
    ----------
    env : simpy.Environment
    positions_m : callable () -> ndarray, shape (N, 2)
        Current positions (m), read at each transmission for d/c and the logged power.
    path_loss : PathLossModel
        Only for the logged mean received power (dBm).
    freq_hz, tx_power_dbm : float
        Carrier frequency (Hz) and transmit power (dBm), for the logged power.
    subscribers : sequence of FrameSubscriber
        Told of every frame and its receptions.
    on_deliver : callable
        ``on_deliver(frame, receiver, rx_time_s)`` at each arrival.
    """

    def __init__(
        self,
        env: simpy.Environment,
        positions_m: Callable[[], NDArray[np.float64]],
        path_loss: PathLossModel,
        freq_hz: float,
        tx_power_dbm: float,
        subscribers: Sequence[FrameSubscriber],
        on_deliver: DeliverCallback,
    ) -> None:
        self.env = env
        self.positions_m = positions_m
        self.path_loss = path_loss
        self.freq_hz = freq_hz
        self.tx_power_dbm = tx_power_dbm
        self.subscribers = tuple(subscribers)
        self.on_deliver = on_deliver
        self._next_id = 0

    def transmit(self, sender: int, size_bytes: int, rate_mbps: float, payload: object) -> Frame:
        """Put a frame on the air now and schedule its arrival at every other station."""
        now = self.env.now
        airtime = airtime_s(size_bytes, rate_mbps)
        frame = Frame(
            self._next_id,
            sender,
            size_bytes,
            rate_mbps,
            payload,
            now,
            tx_start_s=now,
            tx_end_s=now + airtime,
            tx_power_dbm=self.tx_power_dbm,
        )
        self._next_id += 1
        positions = self.positions_m()
        receivers = np.array([r for r in range(positions.shape[0]) if r != sender], dtype=np.intp)
        distance_m = np.maximum(
            np.linalg.norm(positions[receivers] - positions[sender], axis=1), 1e-3
        )
        arrival_s = frame.tx_end_s + propagation_delay_s(distance_m)
        cause = np.full(receivers.size, LossCause.NONE, dtype=np.int8)
        rx_power_dbm = self.tx_power_dbm + self.path_loss.gain_db(distance_m, self.freq_hz)
        sinr_db = np.full(receivers.size, np.inf)
        for subscriber in self.subscribers:
            subscriber.on_frame(frame, LossCause.NONE)
            subscriber.on_receptions(
                frame, receivers, arrival_s, cause, distance_m, rx_power_dbm, sinr_db
            )
        for r, t in zip(receivers.tolist(), arrival_s.tolist(), strict=True):
            event = self.env.timeout(t - now, value=(frame, r))
            event.callbacks.append(self._arrive)
        return frame

    def _arrive(self, event: simpy.Event) -> None:
        frame, receiver = cast(tuple[Frame, int], event.value)
        self.on_deliver(frame, receiver, self.env.now)


class IdealStation:
    """A vehicle's interface to the :class:`IdealNetwork`, shaped like an EDCA station."""

    def __init__(self, network: IdealNetwork, index: int, rate_mbps: float) -> None:
        self.network = network
        self.index = index
        self.rate_mbps = rate_mbps
        self.counters = StationCounters()

    def send(
        self,
        size_bytes: int,
        payload: object = None,
        *,
        rate_mbps: float | None = None,
        tx_power_dbm: float | None = None,
    ) -> Frame:
        """Transmit a frame now (an ideal link ignores the power; the rate sets the airtime)."""
        self.counters.queued += 1
        self.counters.transmitted += 1
        rate = self.rate_mbps if rate_mbps is None else rate_mbps
        return self.network.transmit(self.index, size_bytes, rate, payload)
