"""A finished simulation and, when awareness is on, its bank of filters: what outputs read."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from cosim.engine.kernel import Simulation

if TYPE_CHECKING:  # the bank imports the engine, never the other way at run time
    from cosim.awareness.bank import AwarenessBank
    from cosim.outputs.motion_log import MotionRecorder, PopulationHistory


@dataclass
class CompletedRun:
    """A finished simulation and, when awareness is on, its bank of filters."""

    sim: Simulation
    bank: AwarenessBank | None = None
    models_origin: str | None = None
    population: PopulationHistory | None = None
    motion: MotionRecorder | None = None
