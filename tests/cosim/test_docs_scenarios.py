"""docs/scenarios.md documents every scenario key."""

from __future__ import annotations

from pathlib import Path

from cosim.config.scenario import SECTIONS
from cosim.config.schema import describe

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"


def test_every_key_is_documented() -> None:
    text = DOC.read_text(encoding="utf-8")
    keys = [row[0] for name, cls in SECTIONS.items() for row in describe(cls, name)]
    assert len(keys) > 40
    missing = [key for key in keys if f"`{key}`" not in text]
    assert not missing, missing
