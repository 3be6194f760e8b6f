"""The examples of docs/api.md run as written and print what they say."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "api.md").read_text(), re.S)


def test_api_examples_run() -> None:
    found = blocks()
    assert len(found) == 2
    outputs = []
    for code in found:
        result = subprocess.run(
            [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=False
        )
        assert result.returncode == 0, result.stderr
        outputs.append(result.stdout)
    # 150 m apart at 27 Mbps with Rayleigh fading: most frames are lost, some arrive
    match = re.search(r"loss ratio ([0-9.]+)", outputs[0])
    assert match and 0.5 < float(match.group(1)) < 1.0
    arrivals = re.search(r"(\d+) frames arrived", outputs[1])
    assert arrivals and int(arrivals.group(1)) > 0
