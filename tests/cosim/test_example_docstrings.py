"""The scenario snippets in docs/examples' docstrings are accepted as written."""

from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

import pytest

from cosim.config.overrides import deep_copy
from cosim.config.scenario import read_toml, validate_table

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "docs" / "examples"


def toml_snippets(path: Path) -> list[str]:
    """The indented literal blocks after ``::`` in a module docstring."""
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    return [
        "\n".join(line[4:] for line in block.splitlines())
        for block in re.findall(r"::\n\n((?:    .*\n?)+)", doc)
    ]


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.py")), ids=lambda p: p.name)
def test_docstring_scenario_tables_validate(path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.syspath_prepend(str(EXAMPLES))
    snippets = toml_snippets(path)
    assert snippets, f"{path.name}: no scenario snippet in its docstring"
    base_path = ROOT / "scenarios" / "parked_pair.toml"
    for snippet in snippets:
        table = deep_copy(read_toml(base_path))
        pasted = tomllib.loads(snippet)
        for section, keys in pasted.items():
            # the snippet replaces the base's section, as a user pasting it would
            table[section] = keys
        scenario = validate_table(
            table, str(base_path), default_name="example", base_dir=base_path.parent
        )
        for stage in ("path_loss", "fading", "reception"):
            if stage in pasted.get("channel", {}):
                assert getattr(scenario.channel, stage) == pasted["channel"][stage]
