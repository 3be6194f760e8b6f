"""--set parsing: TOML values, bare words as strings, nested keys created."""

from __future__ import annotations

import pytest

from cosim.config.overrides import apply_overrides, parse_value
from cosim.errors import ScenarioError


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("3", 3),
        ("1.8", 1.8),
        ("true", True),
        ('"x"', "x"),
        ("rician", "rician"),
        ("[1, 2]", [1, 2]),
    ],
)
def test_values_parse_as_toml(text: str, value: object) -> None:
    assert parse_value(text) == value


def test_nested_keys_and_copy() -> None:
    base = {"channel": {"k_factor": 3}}
    out = apply_overrides(base, ["channel.k_factor=0", "mobility.parked.distance_m=50"])
    assert out == {"channel": {"k_factor": 0}, "mobility": {"parked": {"distance_m": 50}}}
    assert base == {"channel": {"k_factor": 3}}


@pytest.mark.parametrize("bad", ["novalue", "=3", "a..b=1"])
def test_malformed_assignment(bad: str) -> None:
    with pytest.raises(ScenarioError, match="KEY=VALUE"):
        apply_overrides({}, [bad])


def test_value_is_not_a_table() -> None:
    with pytest.raises(ScenarioError, match="not a table"):
        apply_overrides({"radio": {"ideal": True}}, ["radio.ideal.x=1"])
