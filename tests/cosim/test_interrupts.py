"""SIGINT and SIGTERM to a real ``python -m cosim run/sweep``: one line, exit 130/143, nothing
half-written, no staging directory and no process left behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from cosim.sweep.execute import clean_stale

ROOT = Path(__file__).resolve().parents[2]
PARKED = ROOT / "scenarios" / "parked_pair.toml"
PROGRESS = "INFO cosim.progress"

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


def start(args: list[str], cwd: Path) -> subprocess.Popen[str]:
    """``python -m cosim ARGS`` in its own session (so its descendants can be found)."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    return subprocess.Popen(
        [sys.executable, "-m", "cosim", *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def wait_for(condition: Callable[[], bool], child: subprocess.Popen[str], what: str) -> None:
    deadline = time.monotonic() + 120.0
    while not condition():
        assert child.poll() is None, f"cosim ended before {what}: {child.communicate()}"
        assert time.monotonic() < deadline, f"no {what} in 120 s"
        time.sleep(0.05)


def session_processes(sid: int) -> list[int]:
    """Live (non-zombie) processes of session ``sid``, whoever their parent is now."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        fields = text[text.rfind(")") + 2 :].split()
        if int(fields[3]) == sid and fields[0] not in ("Z", "X"):
            found.append(int(stat.parent.name))
    return found


def finish(child: subprocess.Popen[str]) -> tuple[int, list[str]]:
    """Wait for ``child``; its exit code and stderr lines but progress (stdout must be empty).

    Fails if any of its processes outlive it.
    """
    try:
        out, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
    deadline = time.monotonic() + 10.0
    while session_processes(child.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = session_processes(child.pid)
    if left:
        os.killpg(child.pid, signal.SIGKILL)
    assert not left, f"processes left running after cosim exited: {left}"
    assert out == ""
    # progress lines (one per finished sweep run off a terminal) are not messages of the end
    lines = [line for line in err.strip().splitlines() if not line.startswith(PROGRESS)]
    return child.returncode, lines


def hidden(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name.startswith("."))


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_writes_nothing(tmp_path: Path, signum: int, code: int) -> None:
    child = start(
        ["run", str(PARKED), "--out", "res", "--set", "scenario.duration_s=3600", "--no-progress"],
        tmp_path,
    )
    wait_for(lambda: any(n.endswith(".staging") for n in hidden(tmp_path)), child, "staging")
    time.sleep(0.5)  # well inside the simulation
    child.send_signal(signum)
    returncode, lines = finish(child)
    assert (returncode, lines) == (code, ["interrupted; nothing written to res"])
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no results, staging or lock


def sweep_file(tmp_path: Path, duration_s: float) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(
        f'[sweep]\nname = "sig"\nbase = "{PARKED}"\nseeds = 3\n\n'
        f"[fixed]\nscenario.duration_s = {duration_s}\n\n[grid]\nchannel.k_factor = [0, 3]\n"
    )
    return path


def published(out: Path) -> list[str]:
    runs = out / "runs"
    return (
        sorted(p.name for p in runs.iterdir() if not p.name.startswith("."))
        if runs.is_dir()
        else []
    )


@pytest.mark.parametrize(
    ("signum", "group", "executor", "code"),
    [
        (signal.SIGTERM, False, ["--workers", "2"], 143),
        (signal.SIGINT, True, ["--workers", "2"], 130),
        (signal.SIGTERM, False, ["--workers", "2", "--dask", "local"], 143),
    ],
    ids=["pool-sigterm", "pool-ctrl-c", "dask-sigterm"],
)
def test_an_interrupted_sweep_stops_its_workers_and_can_resume(
    tmp_path: Path, signum: int, group: bool, executor: list[str], code: int
) -> None:
    """SIGTERM to the sweep alone, or SIGINT to its whole process group as a terminal's Ctrl-C
    sends it: the workers stop at once instead of going on with queued runs."""
    if "--dask" in executor:
        pytest.importorskip("distributed")
    path = sweep_file(tmp_path, 20.0)
    out = tmp_path / "out"
    child = start(["sweep", str(path), "--out", str(out), *executor, "--no-progress"], tmp_path)
    wait_for(lambda: len(published(out)) >= 1, child, "finished run")
    if group:
        os.killpg(child.pid, signum)
    else:
        child.send_signal(signum)
    returncode, lines = finish(child)
    done = published(out)
    assert returncode == code
    assert lines == [f"interrupted; {len(done)} of 6 runs finished, rerun to resume"]
    assert 1 <= len(done) < 6
    time.sleep(1.0)
    assert published(out) == done  # nothing goes on running and publishing
    for run in done:
        assert (out / "runs" / run / "summary.json").is_file()
    if "--dask" not in executor:
        assert hidden(out / "runs") == []  # the runs in flight removed their staging
    # Dask's nanny may kill a worker before its run has unwound: what it leaves belongs to a
    # dead process, which the next invocation removes
    clean_stale(out / "runs")
    assert hidden(out / "runs") == []


def test_a_sweep_interrupted_before_any_run_finished_leaves_no_directory(tmp_path: Path) -> None:
    path = sweep_file(tmp_path, 3600.0)
    out = tmp_path / "out"
    child = start(
        ["sweep", str(path), "--out", str(out), "--workers", "1", "--no-progress"], tmp_path
    )
    wait_for(lambda: (out / "runs").is_dir() and bool(hidden(out / "runs")), child, "run in flight")
    child.send_signal(signal.SIGINT)
    returncode, lines = finish(child)
    assert (returncode, lines) == (130, ["interrupted; nothing written"])
    assert not out.exists()
