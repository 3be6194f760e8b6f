"""Default vehicle names."""

from __future__ import annotations


def default_names(n_vehicles: int) -> tuple[str, ...]:
    """``("leader", "follower")`` for two vehicles, ``("leader", "follower_1", ...)`` otherwise."""
    if n_vehicles == 2:
        return ("leader", "follower")
    return ("leader", *(f"follower_{i}" for i in range(1, n_vehicles)))
