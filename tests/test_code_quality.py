"""The project's own bar, enforced in CI: ruff and mypy clean, no global random state."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = ("cosim", "channel", "agents")


def run(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", *argv], cwd=ROOT, capture_output=True, text=True, check=False
    )


def test_ruff_is_clean() -> None:
    result = run("ruff", "check", ".")
    assert result.returncode == 0, result.stdout + result.stderr


def test_mypy_is_clean() -> None:
    result = run("mypy")  # files and strictness from pyproject.toml
    assert result.returncode == 0, result.stdout + result.stderr


CHECKER_READS_GLOBAL_STATE = ("global numpy random state", "stdlib random")


def test_library_has_no_global_random_state_prints_or_asserts() -> None:
    banned = {
        "global numpy random state": re.compile(
            r"np\.random\.(?!Generator|SeedSequence|PCG64)\w+\("
        ),
        "stdlib random": re.compile(r"^\s*import random\b|(?<![.\w])random\.\w+\(", re.M),
        "print in library code": re.compile(r"^\s*print\(", re.M),
        "assert in library code": re.compile(r"^\s*assert ", re.M),
    }
    found = []
    for package in LIBRARY:
        for path in (ROOT / package).rglob("*.py"):
            text = path.read_text(encoding="utf-8")
            for what, pattern in banned.items():
                if what == "print in library code" and path.name in ("cli.py", "__main__.py"):
                    continue
                if what in CHECKER_READS_GLOBAL_STATE and path.relative_to(ROOT).as_posix() == (
                    "channel/checker.py"
                ):
                    # the plug-in checker seeds, reads and restores the global states to catch
                    # plug-ins that draw from them; it never draws from them itself
                    continue
                for match in pattern.finditer(text):
                    line = text.count("\n", 0, match.start()) + 1
                    found.append(f"{path.relative_to(ROOT)}:{line}: {what}")
    assert not found, "\n".join(found)
