"""The engine's extension points: what a run tells its subscribers, and who decides frame content.

A :class:`~cosim.engine.kernel.Simulation` takes a :class:`ContentPolicy` as a constructor argument
(default :class:`ObservationFrames`) and keeps subscriber lists, each filled through one
``subscribe_*`` method; nothing outside the kernel replaces its attributes.

========================  =================================================================
hook                      called
========================  =================================================================
sample subscribers        with every sensor sample, before the content policy sees it
content policy            with every sample: decides whether a frame is sent, what it
                          carries, and may set that frame's transmit power and data rate
delivery subscribers      ``(frame, receiver, rx_time_s)`` for every decoded frame, at arrival
frame subscribers         (:class:`cosim.net.frames.FrameSubscriber`, a constructor argument)
                          every frame on the air or dropped, and its per-receiver outcomes
tick subscribers          ``(now_s)`` after every motion step of the world
population subscribers    ``(active, entered, left, now_s)`` when vehicles enter or leave
========================  =================================================================
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
import simpy
from numpy.typing import NDArray

from agents.worlds.base import World
from cosim.config.scenario import Scenario
from cosim.engine.records import Sample, SampleRecorder
from cosim.engine.seeds import Streams
from cosim.net.frames import Frame

BoolArray = NDArray[np.bool_]

SampleSubscriber = Callable[[Sample], None]
DeliverySubscriber = Callable[[Frame, int, float], None]
TickSubscriber = Callable[[float], None]
PopulationSubscriber = Callable[[BoolArray, tuple[int, ...], tuple[int, ...], float], None]
"""``(active (N,), entered station indices, left station indices, now_s)``."""


@dataclass(frozen=True, slots=True)
class FrameRequest:
    """What a content policy asks a vehicle's radio to send now.

    Attributes
    ----------
    payload : object
        Delivered with the frame (a :class:`~cosim.engine.records.Sample`, an abnormality
        report, ...).
    size_bytes : int
        PSDU length on air (bytes), headers included.
    rate_mbps : float, optional
        Data rate of this frame (Mbps); ``None``: the scenario's ``radio.data_rate_mbps``.
    tx_power_dbm : float, optional
        Transmit power of this frame (dBm); ``None``: the scenario's ``radio.tx_power_dbm``.
    """

    payload: object
    size_bytes: int
    rate_mbps: float | None = None
    tx_power_dbm: float | None = None


class Engine(Protocol):
    """What a content policy may use of the running simulation (the kernel satisfies it).

    Attributes
    ----------
    env : simpy.Environment
    scenario : Scenario
    names : tuple of str
        Vehicle ids, in station order.
    streams : Streams
        The run's random streams (a policy takes its own purpose from them).
    samples : SampleRecorder
        Every sample so far.
    """

    env: simpy.Environment
    scenario: Scenario
    names: tuple[str, ...]
    streams: Streams
    samples: SampleRecorder

    def transmit(self, vehicle: int, request: FrameRequest) -> Frame | None:
        """Hand the frame ``request`` describes to ``vehicle``'s radio now."""
        ...

    def subscribe_deliveries(self, subscriber: DeliverySubscriber) -> None:
        """Call ``subscriber(frame, receiver, rx_time_s)`` for every decoded frame."""
        ...

    def subscribe_ticks(self, subscriber: TickSubscriber) -> None:
        """Call ``subscriber(now_s)`` after every motion step."""
        ...


class ContentPolicy(Protocol):
    """Decides, for every sensor sample, whether its vehicle sends a frame and what it carries.

    The simulation calls :meth:`attach` once, at the end of its constructor (so the policy can
    start processes and subscribe to deliveries), then :meth:`on_sample` for every sample. To
    send, the policy calls ``sim.transmit(vehicle, FrameRequest(...))`` — at once or later.
    """

    def attach(self, sim: Engine) -> None:
        """Bind to the simulation that will call :meth:`on_sample`."""
        ...

    def on_sample(self, sample: Sample) -> None:
        """A new sensor sample of ``sample.vehicle``."""
        ...


class ObservationFrames:
    """The default policy: every sample goes out at once in a frame of ``traffic`` size."""

    def __init__(self) -> None:
        self._sim: Engine | None = None
        self._frame_bytes = 0

    def attach(self, sim: Engine) -> None:
        """Remember the simulation and its frame size."""
        self._sim = sim
        self._frame_bytes = sim.scenario.traffic.frame_bytes

    def on_sample(self, sample: Sample) -> None:
        """Send ``sample`` now."""
        if self._sim is None:
            raise RuntimeError("ObservationFrames.on_sample called before attach")
        self._sim.transmit(sample.vehicle, FrameRequest(sample, self._frame_bytes))


@runtime_checkable
class ChangingPopulation(World, Protocol):
    """A world whose vehicles enter and leave during a run (recorded logs, SUMO).

    Station ``i`` exists while ``active()[i]``; a slot may be reused by another vehicle later,
    with another id in ``names`` (random streams are keyed by id, so the new one inherits
    nothing). Worlds without this method have every vehicle present for the whole run.
    """

    def active(self) -> BoolArray:
        """Which stations exist now, shape (N,)."""
        ...
