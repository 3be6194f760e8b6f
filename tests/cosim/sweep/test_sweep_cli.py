"""`cosim sweep` on the command line: exit codes, messages, one sweep per directory."""

from __future__ import annotations

import importlib
import shutil
from pathlib import Path

import pytest
from sweep_files import EMERGENCY, MODEL_CACHE, ROOT, SCENARIOS, SMALL_SWEEP, write_sweep

from cosim.cli import main
from cosim.sweep import ExecutorError, expand, load_sweep, run_plan
from cosim.sweep.executors import DaskExecutor, SerialExecutor

expand_module = importlib.import_module("cosim.sweep.expand")  # the package exports expand()

ONE_RUN = SMALL_SWEEP.replace("seeds = 2", "seeds = 1").replace(
    "channel.k_factor = [0, 3]\nradio.data_rate_mbps = [18, 27]", "channel.k_factor = [3]"
)


def run_cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        (["--workers", "0"], "--workers"),
        (["--dask", "foo"], "--dask"),
        (["--dask", "http://x:y"], "--dask"),
    ],
)
def test_bad_options_exit_2_before_any_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], expected: str
) -> None:
    path = write_sweep(tmp_path, ONE_RUN)
    code, _, err = run_cli(["sweep", str(path), "--out", str(tmp_path / "o"), *extra], capsys)
    assert code == 2
    assert expected in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_out_must_be_a_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_sweep(tmp_path, ONE_RUN)
    a_file = tmp_path / "file"
    a_file.write_text("x")
    for out in (str(a_file), str(a_file / "sub"), "", "/", "/proc/cosim-nowhere/out"):
        code, _, err = run_cli(["sweep", str(path), "--out", out, "--workers", "1"], capsys)
        assert code == 2, (out, err)
        assert "error: " in err and "Traceback" not in err
        if out:  # (an empty one is argparse's, with its usage)
            assert err.startswith("error: ") and len(err.strip().splitlines()) == 1, err


def test_a_directory_holds_one_sweep(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    first = write_sweep(tmp_path, ONE_RUN, "first.toml")
    out = tmp_path / "out"
    code, stdout, _ = run_cli(["sweep", str(first), "--out", str(out), "--workers", "1"], capsys)
    assert code == 0 and "ran 1" in stdout
    manifest = (out / "manifest.json").read_bytes()
    code, stdout, _ = run_cli(["sweep", str(first), "--out", str(out), "--workers", "1"], capsys)
    assert code == 0 and "ran 0, 1 already finished" in stdout
    other = write_sweep(tmp_path, ONE_RUN.replace("[3]", "[0]"), "other.toml")
    code, _, err = run_cli(["sweep", str(other), "--out", str(out), "--workers", "1"], capsys)
    assert code == 2 and "another sweep" in err
    assert (out / "manifest.json").read_bytes() == manifest


def test_run_keys_do_not_depend_on_where_the_files_are(tmp_path: Path) -> None:
    here = expand(load_sweep(write_sweep(tmp_path, ONE_RUN)))
    moved = tmp_path / "moved"
    moved.mkdir()
    for name in ("emergency_stop.toml", "perimeter_monitoring.toml"):
        shutil.copy(SCENARIOS / name, moved / name)
    text = ONE_RUN.replace(str(EMERGENCY), str(moved / "emergency_stop.toml")).replace(
        str(MODEL_CACHE), str(tmp_path / "another-cache")
    )
    there = expand(load_sweep(write_sweep(moved, text)))
    assert [r.key for r in here.runs] == [r.key for r in there.runs]
    awareness = [r.scenario.awareness for r in (here.runs[0], there.runs[0])]
    assert awareness[0].training != awareness[1].training  # the paths did differ
    (moved / "perimeter_monitoring.toml").write_text(
        (SCENARIOS / "perimeter_monitoring.toml").read_text().replace("seed = 7", "seed = 8")
    )
    changed = expand(load_sweep(moved / "sweep.toml"))
    assert changed.runs[0].key != there.runs[0].key  # other training data: other results


def test_a_directory_of_user_files_is_refused_untouched(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_sweep(tmp_path, ONE_RUN)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("x")
    code, _, err = run_cli(["sweep", str(path), "--out", str(mine), "--workers", "1"], capsys)
    assert code == 2
    assert err == (
        f"error: {mine} holds files cosim did not write (thesis.tex); a sweep needs a new or "
        "empty directory, or one this sweep wrote: choose another --out\n"
    )
    assert sorted(p.name for p in mine.iterdir()) == ["thesis.tex"]  # not even a lock


def test_an_unreachable_scheduler_leaves_no_directory(tmp_path: Path) -> None:
    plan = expand(load_sweep(write_sweep(tmp_path, ONE_RUN)))
    out = tmp_path / "new"
    executor = DaskExecutor("tcp://127.0.0.1:1", 1, connect_timeout_s=0.5)
    with pytest.raises(ExecutorError, match="cannot reach the Dask scheduler"):
        run_plan(plan, out, executor)
    assert not out.exists()


def test_runs_of_other_code_are_never_reused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    path = write_sweep(tmp_path, ONE_RUN)
    out = tmp_path / "out"
    first = run_plan(expand(load_sweep(path)), out, SerialExecutor())
    assert (first.ran, first.skipped) == (1, 0)
    monkeypatch.setattr(expand_module, "results_code_digest", lambda: "other code")
    plan = expand(load_sweep(path))
    assert plan.runs[0].key != first.plan.runs[0].key
    second = run_plan(plan, out, SerialExecutor())
    assert (second.ran, second.skipped) == (1, 0)  # the same sweep, rerun: not refused
    assert "made by other code or inputs" in caplog.text


def test_the_code_digest_covers_what_makes_results(tmp_path: Path) -> None:
    files = {
        "cosim/net/medium.py": "a",
        "cosim/sweep/tables.py": "b",
        "cosim/cli.py": "c",
        "channel/fading.py": "d",
        "agents/kalman.py": "e",
    }
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    before = expand_module.code_digest(tmp_path)
    for name in files:
        (tmp_path / name).write_text(files[name] + " changed")
        changed = expand_module.code_digest(tmp_path) != before
        assert changed == (name not in ("cosim/sweep/tables.py", "cosim/cli.py")), name
        (tmp_path / name).write_text(files[name])
    assert expand_module.code_digest(tmp_path) == before
    assert expand_module.results_code_digest() == expand_module.code_digest(ROOT)
