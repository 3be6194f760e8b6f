"""Every command block of the README works as written, in a fresh copy of the repository.

The ```bash blocks are run in order, in a temporary copy of the working tree (the files git
tracks or would track), with ``cosim`` as ``python -m cosim`` of that copy. Skipped: ``pip``
commands (the environment is already installed) and ``python -m pytest`` (this suite). Runs are
shortened only with the overrides the README documents for that purpose:
``--set scenario.duration_s=…`` for ``run`` and ``train``, ``--set sweep.seeds=1 --set
fixed.scenario.duration_s=…`` for ``sweep``. The model cache is copied from this checkout when
present (it is keyed by content, so a stale one is simply not used) and then shared by every
command, so the models are learned at most once.
"""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
RUN_S = 3.0
TRAIN_S = 40.0
SHORTEN = {
    "run": ["--set", f"scenario.duration_s={RUN_S:g}"],
    "train": ["--set", f"scenario.duration_s={TRAIN_S:g}"],
    "sweep": ["--set", "sweep.seeds=1", "--set", f"fixed.scenario.duration_s={RUN_S:g}"],
}


def readme_commands(text: str) -> list[list[str]]:
    """The commands of every ```bash block: continuations joined, comments dropped, split at &&."""
    commands = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            words = shlex.split(line, comments=True)
            while words:
                cut = words.index("&&") if "&&" in words else len(words)
                if words[:cut]:
                    commands.append(words[:cut])
                words = words[cut + 1 :]
    return commands


def runnable(command: list[str]) -> bool:
    """False for the installation and for the test suite itself."""
    return command[0] != "pip" and command[:3] != ["python", "-m", "pytest"]


def as_executed(command: list[str]) -> list[str]:
    """``cosim …`` as ``python -m cosim …``, shortened with the documented overrides."""
    if command[0] != "cosim":
        raise ValueError(f"the README test does not know how to run {command[0]!r}")
    sub = next((word for word in command[1:] if not word.startswith("-")), "")
    return [sys.executable, "-m", "cosim", *command[1:], *SHORTEN.get(sub, [])]


def copy_checkout(dest: Path) -> None:
    """The working tree's tracked and untracked-but-not-ignored files, and the model cache."""
    listed = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    )
    for name in listed.stdout.decode().split("\0"):
        source = ROOT / name
        if name and source.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, dest / name)
    cache = ROOT / "scenarios" / ".cosim-cache"
    if cache.is_dir():
        shutil.copytree(cache, dest / "scenarios" / ".cosim-cache")


def test_the_readme_parser_sees_the_documented_commands() -> None:
    commands = readme_commands(README.read_text(encoding="utf-8"))
    subs = {c[1] for c in commands if c[0] == "cosim"}
    assert {"run", "validate", "train", "sweep", "channels"} <= subs
    assert ["pip", "install", "-e", "."] in commands
    joined = next(c for c in commands if "--out" in c and "results/es" in c)
    assert "radio.data_rate_mbps=27" in joined  # the continuation line was joined


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(), reason="no git")
def test_every_readme_command_works_as_written(tmp_path: Path) -> None:
    clone = tmp_path / "cosim"
    clone.mkdir()
    copy_checkout(clone)
    commands = [c for c in readme_commands(README.read_text(encoding="utf-8")) if runnable(c)]
    assert len(commands) >= 10
    for command in commands:
        done = subprocess.run(
            as_executed(command), cwd=clone, capture_output=True, text=True, timeout=600
        )
        assert done.returncode == 0, f"{shlex.join(command)}\n{done.stdout}\n{done.stderr}"
    results = clone / "results"
    for name in ("emergency_stop", "es", "varying_distance-seed4", "es-ideal", "paper_tables"):
        assert (results / name).is_dir(), name
    summary = (results / "es-ideal" / "summary.json").read_text(encoding="utf-8")
    assert '"packet_loss_ratio": 0.0' in summary  # radio.ideal really applied
    assert (clone / "models").is_dir()
    assert (results / "paper_tables" / "tables.md").is_file()
