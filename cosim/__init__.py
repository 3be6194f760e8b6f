"""cosim: discrete-event co-simulation of connected vehicles and their collective awareness."""

__version__ = "0.1.0"
