"""Results are published atomically, never silently overwritten, and --force replaces only what
cosim wrote; what a killed writer leaves is cleaned by the next one."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from cosim.errors import OutputDirectoryError, OutputExistsError
from cosim.outputs.atomic import (
    atomic_write_text,
    current_umask,
    signals_deferred,
    staged_directory,
)
from cosim.outputs.owners import Owner, process_start
from cosim.outputs.ownership import LEGACY_RUN_FILES, MARKER, inspect_directory

ROOT = Path(__file__).resolve().parents[3]


def write_results(final: Path, files: dict[str, str]) -> None:
    """Publish ``files`` into ``final`` as cosim does."""
    with staged_directory(final, force=True) as staging:
        for name, text in files.items():
            (staging / name).write_text(text)


def entries(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


def test_staged_directory_publishes_on_success_with_a_signed_list(tmp_path: Path) -> None:
    final = tmp_path / "out"
    with staged_directory(final) as staging:
        (staging / "a.txt").write_text("new")
        assert not final.exists()  # nothing visible until the end
    assert (final / "a.txt").read_text() == "new"
    assert entries(tmp_path) == ["out"]  # no staging or lock left behind
    marker = json.loads((final / MARKER).read_text())
    assert list(marker["files"]) == ["a.txt"] and marker["files"]["a.txt"]["bytes"] == 3
    assert inspect_directory(final).kind == "cosim"


def test_cosim_results_are_refused_without_force_and_replaced_with_it(tmp_path: Path) -> None:
    final = tmp_path / "out"
    write_results(final, {"old.txt": "old"})
    with (
        pytest.raises(OutputExistsError, match=r"already holds results cosim wrote.*--force"),
        staged_directory(final),
    ):
        pytest.fail("the body must not run")
    assert (final / "old.txt").read_text() == "old"
    with staged_directory(final, force=True) as staging:
        (staging / "new.txt").write_text("new")
    assert entries(final) == [MARKER, "new.txt"]
    assert entries(tmp_path) == ["out"]


@pytest.mark.parametrize("force", [False, True])
def test_a_directory_of_user_files_is_never_replaced(tmp_path: Path, force: bool) -> None:
    final = tmp_path / "thesis"
    final.mkdir()
    (final / "thesis.tex").write_text("\\chapter{One}")
    (final / "figs").mkdir()
    with pytest.raises(OutputExistsError) as info, staged_directory(final, force=force):
        pytest.fail("the body must not run")
    message = str(info.value)
    assert "holds files cosim did not write (figs/, thesis.tex)" in message
    assert "already holds results" not in message  # it never did
    assert (final / "thesis.tex").read_text() == "\\chapter{One}"
    assert entries(tmp_path) == ["thesis"]


def test_user_files_added_to_results_or_results_edited_are_kept(tmp_path: Path) -> None:
    final = tmp_path / "out"
    write_results(final, {"summary.json": "{}", "roc.csv": "fpr,tpr\n"})
    (final / "notes.md").write_text("mine")
    with pytest.raises(OutputExistsError, match=r"\(notes\.md\).*files added"):
        with staged_directory(final, force=True):
            pytest.fail("the body must not run")
    (final / "notes.md").unlink()
    (final / "roc.csv").write_text("fpr,tpr\n0,1\n")  # edited by hand
    with pytest.raises(OutputExistsError, match=r"changed since cosim wrote them: roc\.csv"):
        with staged_directory(final, force=True):
            pytest.fail("the body must not run")
    assert (final / "roc.csv").read_text() == "fpr,tpr\n0,1\n"


def test_a_forged_or_edited_marker_does_not_make_files_cosim_s(tmp_path: Path) -> None:
    final = tmp_path / "out"
    write_results(final, {"a.txt": "a"})
    marker = json.loads((final / MARKER).read_text())
    (final / "thesis.tex").write_text("mine")
    marker["files"]["thesis.tex"] = {"bytes": 4, "sha256": "0" * 64}  # signature now wrong
    (final / MARKER).write_text(json.dumps(marker))
    assert inspect_directory(final).kind == "foreign"


def legacy_summary() -> str:
    return json.dumps({"scenario": "s", "seed": 1, "links": []})


def test_results_of_earlier_versions_are_recognised_by_their_file_set(tmp_path: Path) -> None:
    final = tmp_path / "old_run"
    final.mkdir()
    for name in LEGACY_RUN_FILES:
        (final / name).write_text(legacy_summary() if name == "summary.json" else "x")
    with pytest.raises(OutputExistsError, match="already holds results"), staged_directory(final):
        pytest.fail("the body must not run")
    with staged_directory(final, force=True) as staging:
        (staging / "summary.json").write_text("{}")
    assert entries(final) == [MARKER, "summary.json"]
    # the same names with one extra file, or a summary.json that is not cosim's: refused
    for extra, summary in (("thesis.tex", legacy_summary()), (None, '{"mine": true}')):
        odd = tmp_path / f"odd_{extra}"
        odd.mkdir()
        (odd / "scenario.toml").write_text("x")
        (odd / "summary.json").write_text(summary)
        if extra:
            (odd / extra).write_text("x")
        with pytest.raises(OutputExistsError, match="did not write"):
            with staged_directory(odd, force=True):
                pytest.fail("the body must not run")
        assert (odd / "summary.json").read_text() == summary


def test_a_model_set_of_an_earlier_version_is_recognised(tmp_path: Path) -> None:
    final = tmp_path / "models"
    final.mkdir()
    (final / "manifest.json").write_text(
        json.dumps({"format_version": 1, "vehicles": ["leader", "follower"]})
    )
    (final / "leader.npz").write_bytes(b"x")
    (final / "follower.npz").write_bytes(b"y")
    assert inspect_directory(final).kind == "legacy"
    (final / "other.npz").write_bytes(b"z")  # not listed by its manifest
    assert inspect_directory(final).kind == "foreign"


def test_failure_keeps_old_results_and_removes_staging(tmp_path: Path) -> None:
    final = tmp_path / "out"
    write_results(final, {"old.txt": "old"})
    for error in (RuntimeError("failed"), KeyboardInterrupt()):
        with pytest.raises(type(error)), staged_directory(final, force=True) as staging:
            (staging / "half.txt").write_text("half")
            raise error
        assert entries(final) == [MARKER, "old.txt"]
        assert entries(tmp_path) == ["out"]


@pytest.mark.parametrize("where", ["/", ".", ".."])
def test_the_root_and_the_current_directory_are_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, where: str
) -> None:
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    with pytest.raises(OutputDirectoryError, match="cannot"), staged_directory(Path(where)):
        pytest.fail("the body must not run")
    assert entries(tmp_path) == ["work"] and entries(work) == []


def test_an_unwritable_place_is_one_error(tmp_path: Path) -> None:
    a_file = tmp_path / "file"
    a_file.write_text("x")
    for final in (Path("/proc/cosim-no-such-dir/out"), a_file / "out", a_file):
        with pytest.raises(OutputDirectoryError), staged_directory(final):
            pytest.fail("the body must not run")


def test_atomic_write_replaces_content_and_leaves_no_temp(tmp_path: Path) -> None:
    path = tmp_path / "f.json"
    atomic_write_text(path, "1")
    atomic_write_text(path, "2")
    assert path.read_text() == "2"
    assert entries(tmp_path) == ["f.json"]


def test_a_second_writer_is_refused_while_the_first_runs(tmp_path: Path) -> None:
    final = tmp_path / "out"
    with staged_directory(final) as first:
        (first / "a.txt").write_text("first")
        with (
            pytest.raises(OutputExistsError, match=f"another run .*PID {os.getpid()}"),
            staged_directory(final),
        ):
            pytest.fail("the body must not run")
    assert (final / "a.txt").read_text() == "first"
    assert entries(tmp_path) == ["out"]  # lock released


def dead_pid() -> int:
    finished = subprocess.Popen(["true"])
    finished.wait()  # its pid names no live process now
    return finished.pid


def test_stale_locks_are_taken_over_and_live_or_foreign_ones_respected(tmp_path: Path) -> None:
    final = tmp_path / "out"
    me = Owner.current()
    stale = [
        str(dead_pid()),  # an earlier version's lock: a bare PID
        Owner(me.host, dead_pid(), 123).to_json(),
        Owner(me.host, me.pid, me.start + 1).to_json(),  # this PID, reused by another process
    ]
    for text in stale:
        (tmp_path / ".out.lock").write_text(text)
        with staged_directory(final, force=True) as staging:
            (staging / "a.txt").write_text("new")
        assert entries(tmp_path) == ["out"]
    live = [me.to_json(), Owner("another-host", dead_pid(), 1).to_json()]
    for text in live:
        (tmp_path / ".out.lock").write_text(text)
        with pytest.raises(OutputExistsError, match="another run"), staged_directory(final):
            pytest.fail("the body must not run")


def test_a_killed_writer_s_staging_is_removed_by_the_next_run(tmp_path: Path) -> None:
    final = tmp_path / "out"
    code = (
        "import time, sys\n"
        "from pathlib import Path\n"
        "from cosim.outputs.atomic import staged_directory\n"
        f"with staged_directory(Path({str(final)!r})) as s:\n"
        "    (s / 'half.csv').write_text('x')\n"
        "    print('ready', flush=True)\n"
        "    time.sleep(60)\n"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, cwd=ROOT
    )
    assert child.stdout is not None and child.stdout.readline() == "ready\n"
    child.send_signal(signal.SIGKILL)
    child.wait()
    left = entries(tmp_path)
    assert ".out.lock" in left and any(n.endswith(".staging") for n in left)
    me = Owner.current()
    keep = [  # staging of a live writer, and of another host (its PIDs cannot be judged here)
        f".out.{me.token()}.abcdefgh.staging",
        f".out.{Owner('another-host', 1, 1).token()}.abcdefgh.staging",
        f".out.x.{Owner(me.host, dead_pid(), 1).token()}.abcdefgh.staging",  # of "out.x"
    ]
    gone = [
        f".out.{Owner(me.host, me.pid, me.start + 1).token()}.abcdefgh.staging",  # reused PID
        ".out.k3j4h5g6.staging",  # an earlier version's name
    ]
    for name in keep + gone:
        (tmp_path / name).mkdir()
    with staged_directory(final) as staging:
        (staging / "a.txt").write_text("new")
    assert entries(tmp_path) == sorted(["out", *keep])


def test_an_unfinished_swap_is_undone(tmp_path: Path) -> None:
    """A writer killed between the two renames of a --force leaves the old results complete."""
    final = tmp_path / "out"
    write_results(final, {"old.txt": "old"})
    old = tmp_path / f".out.{Owner(Owner.current().host, dead_pid(), 1).token()}.old"
    os.replace(final, old)
    with pytest.raises(OutputExistsError, match="already holds results"), staged_directory(final):
        pytest.fail("the body must not run")
    assert entries(tmp_path) == ["out"] and (final / "old.txt").read_text() == "old"


def test_keep_existing_keeps_the_first_complete_copy(tmp_path: Path) -> None:
    final = tmp_path / "cache"
    with staged_directory(final, keep_existing=True) as outer:
        (outer / "m.txt").write_text("outer")
        with staged_directory(final, keep_existing=True) as inner:  # lock held: dropped
            (inner / "m.txt").write_text("inner")
        assert not final.exists()
    assert (final / "m.txt").read_text() == "outer"
    with staged_directory(final, keep_existing=True) as late:
        (late / "m.txt").write_text("late")
    assert (final / "m.txt").read_text() == "outer"
    assert entries(tmp_path) == ["cache"]


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_results_get_the_user_s_umask(tmp_path: Path, umask: int) -> None:
    previous = os.umask(umask)
    try:
        final = tmp_path / "out"
        with staged_directory(final) as staging:
            atomic_write_text(staging / "f.csv", "x")
        assert current_umask() == umask
    finally:
        os.umask(previous)
    assert final.stat().st_mode & 0o777 == 0o777 & ~umask
    assert (final / "f.csv").stat().st_mode & 0o777 == 0o666 & ~umask
    assert (final / MARKER).stat().st_mode & 0o777 == 0o666 & ~umask


def test_an_interrupt_during_publishing_is_delivered_after_it() -> None:
    with pytest.raises(KeyboardInterrupt):
        with signals_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            done = True  # reached: the signal waits for the block to end
    assert done


def test_process_start_tells_processes_apart() -> None:
    assert process_start(os.getpid()) == Owner.current().start > 0
    assert process_start(dead_pid()) is None
    assert not Owner.current().is_dead() and Owner("h", dead_pid(), 0).is_dead() is False


def test_an_owned_place_is_replaced_whatever_it_holds(tmp_path: Path) -> None:
    """A cache entry cosim named by its key, corrupted: rebuilt with force, refused without."""
    final = tmp_path / "cache-entry"
    final.mkdir()
    (final / "manifest.json").write_text("{corrupt")
    with pytest.raises(OutputExistsError), staged_directory(final, owned=True):
        pytest.fail("the body must not run")
    with staged_directory(final, force=True, owned=True) as staging:
        (staging / "manifest.json").write_text("{}")
    assert entries(final) == [MARKER, "manifest.json"]


def test_a_symlinked_destination_is_replaced_where_it_points(tmp_path: Path) -> None:
    target = tmp_path / "disk" / "out"
    write_results(target, {"old.txt": "old"})
    link = tmp_path / "out"
    link.symlink_to(target)
    with staged_directory(link, force=True) as staging:
        (staging / "new.txt").write_text("new")
    assert link.is_symlink() and entries(target) == [MARKER, "new.txt"]
    assert entries(tmp_path) == ["disk", "out"] and entries(tmp_path / "disk") == ["out"]
