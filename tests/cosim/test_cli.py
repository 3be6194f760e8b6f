"""The CLI: exit codes, one message per problem naming file and key, outputs never overwritten."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest

from cosim.cli import main, reported_interrupt
from cosim.errors import Interrupted
from cosim.outputs.atomic import staged_directory

ROOT = Path(__file__).resolve().parents[2]
PARKED = ROOT / "scenarios" / "parked_pair.toml"


def run_cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("[radio\n", "not valid TOML"),
        (
            "[radio]\ndata_rate_mbs = 18\n",
            "radio.data_rate_mbs: unknown key (did you mean 'data_rate_mbps'?)",
        ),
        (
            "[radio]\ntx_power_dbm = 99\n",
            "radio.tx_power_dbm: 99.0 is out of range: expected ≤ 44.8",
        ),
        (
            '[channel]\nfading = "ricean"\n',
            "channel.fading: unknown model 'ricean'; did you mean 'rician'?",
        ),
        ('[channel]\nreception = "nosuch.module:Model"\n', "channel.reception"),
        ("[channel]\nk_factor = -1\n", "channel.k_factor"),
    ],
)
def test_bad_input_gives_one_message_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, expected: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    for argv in (["validate", str(path)], ["run", str(path), "--out", str(tmp_path / "o")]):
        code, _, err = run_cli(argv, capsys)
        assert code == 2
        assert "Traceback" not in err
        lines = err.strip().splitlines()
        assert len(lines) == 1, err
        assert lines[0].startswith(f"error: {path}: ")
        assert expected in lines[0]
    assert not (tmp_path / "o").exists()


def test_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli(["run", str(tmp_path / "nope.toml")], capsys)
    assert code == 2
    assert err.strip() == f"error: {tmp_path / 'nope.toml'}: file not found"


def test_bad_override(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli(["validate", str(PARKED), "--set", "channel.k_factr=1"], capsys)
    assert code == 2
    assert err.startswith("error: --set: channel.k_factr: ")
    assert "did you mean 'k_factor'" in err


def test_errors_in_set_and_seed_values_name_them_not_the_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The file says k_factor = 3.0 and seed = 11: the bad values came from the command line."""
    argv = ["run", str(PARKED), "--out", str(tmp_path / "o"), "--set", "channel.k_factor=abc"]
    code, _, err = run_cli([*argv, "--seed", "-1"], capsys)
    assert code == 2
    assert sorted(err.strip().splitlines()) == [
        "error: --seed: scenario.seed: -1 is out of range: expected ≥ 0",
        "error: --set: channel.k_factor: must be a number, got str 'abc'",
    ]
    # a problem of the file itself still names the file, next to one of --set
    path = tmp_path / "bad.toml"
    path.write_text("[radio]\ntx_power_dbm = 99\n", encoding="utf-8")
    code, _, err = run_cli(["validate", str(path), "--set", "channel.k_factor=-1"], capsys)
    assert code == 2
    lines = sorted(err.strip().splitlines())
    assert lines[0].startswith("error: --set: channel.k_factor: ")
    assert lines[1].startswith(f"error: {path}: radio.tx_power_dbm: ")
    assert not (tmp_path / "o").exists()


def test_an_empty_scenario_file_is_refused_with_a_minimal_example(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "empty.toml"
    for text in ("", "\n  \n# only a comment\n"):
        path.write_text(text, encoding="utf-8")
        code, _, err = run_cli(["run", str(path), "--out", str(tmp_path / "o")], capsys)
        assert code == 2
        (line,) = err.strip().splitlines()
        assert line.startswith(f"error: {path}: the file is empty")
        assert "'[scenario]' and 'duration_s = 20'" in line
    assert not (tmp_path / "o").exists()
    path.write_text("[scenario]\nduration_s = 20\n", encoding="utf-8")  # the example is valid
    assert run_cli(["validate", str(path)], capsys)[0] == 0


def test_a_byte_order_mark_is_accepted(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + PARKED.read_bytes())
    code, out, _ = run_cli(["validate", str(path)], capsys)
    assert code == 0 and "seed 11" in out


def test_a_frame_of_zero_bytes_is_one_error(capsys: pytest.CaptureFixture[str]) -> None:
    zero = ["--set", "traffic.payload_bytes=0", "--set", "traffic.header_bytes=0"]
    code, _, err = run_cli(["validate", str(PARKED), *zero], capsys)
    assert code == 2
    assert err == (
        "error: --set: traffic.payload_bytes: a frame of 0 bytes (payload_bytes + header_bytes "
        "= 0): expected ≥ 1 byte\n"
    )
    code, _, _ = run_cli(["validate", str(PARKED), "--set", "traffic.payload_bytes=0"], capsys)
    assert code == 0  # a header-only frame is a frame


@pytest.mark.parametrize("out", [".", "/", "..", "/proc/cosim-nowhere/res", "file/res"])
def test_unusable_output_directories_are_one_line(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    out: str,
) -> None:
    work = tmp_path / "work"
    work.mkdir()
    (work / "file").write_text("x")
    (work / "mine.txt").write_text("mine")
    monkeypatch.chdir(work)
    argv = ["run", str(PARKED), "--out", out, "--set", "scenario.duration_s=1", "--force"]
    code, stdout, err = run_cli(argv, capsys)
    assert code == 2 and stdout == ""
    (line,) = err.strip().splitlines()
    assert line.startswith(f"error: {out}: cannot ")
    assert sorted(p.name for p in work.iterdir()) == ["file", "mine.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["work"]


def test_force_never_replaces_a_directory_of_user_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "thesis.tex").write_text("\\chapter{One}")
    for force in ([], ["--force"]):
        argv = ["run", str(PARKED), "--out", str(thesis), "--set", "scenario.duration_s=1"]
        code, _, err = run_cli([*argv, *force], capsys)
        assert code == 2
        (line,) = err.strip().splitlines()
        assert line == (
            f"error: {thesis} holds files cosim did not write (thesis.tex); --force replaces "
            "only results cosim wrote: choose another --out"
        )
    assert sorted(p.name for p in thesis.iterdir()) == ["thesis.tex"]
    assert (thesis / "thesis.tex").read_text() == "\\chapter{One}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]


def test_validate_ok(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(["validate", str(PARKED)], capsys)
    assert code == 0
    assert "valid" in out


def test_channels_lists_models(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(["channels"], capsys)
    assert code == 0
    for name in (
        "friis",
        "log_distance",
        "two_ray",
        "rician",
        "rayleigh",
        "nakagami",
        "none",
        "threshold",
        "sinr",
        "k_factor",
    ):
        assert name in out


def test_run_writes_results_and_refuses_to_overwrite(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out_dir = tmp_path / "res"
    argv = ["run", str(PARKED), "--out", str(out_dir), "--set", "scenario.duration_s=5"]
    code, out, _ = run_cli(argv, capsys)
    assert code == 0
    assert "leader -> follower" in out
    names = {p.name for p in out_dir.iterdir()}
    assert {
        "scenario.toml",
        "samples.csv",
        "frames.csv",
        "summary.json",
        "distance.png",
        "delay.png",
        "rx_power.png",
    } <= names
    before = (out_dir / "summary.json").read_bytes()
    code, _, err = run_cli(argv, capsys)
    assert code == 2
    assert err == (
        f"error: {out_dir} already holds results cosim wrote; choose another --out or pass "
        "--force to replace them\n"
    )
    assert (out_dir / "summary.json").read_bytes() == before
    code, _, _ = run_cli([*argv, "--force", "--seed", "5"], capsys)
    assert code == 0
    assert json.loads((out_dir / "summary.json").read_text())["seed"] == 5
    # results are shared like any other file: the mode follows the umask, not 0700
    mask = os.umask(0o022)
    os.umask(mask)
    assert out_dir.stat().st_mode & 0o777 == 0o777 & ~mask
    assert {(p.stat().st_mode & 0o777) for p in out_dir.iterdir()} == {0o666 & ~mask}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]  # no staging, lock or .old


def test_an_interrupt_says_whether_the_results_were_published(tmp_path: Path) -> None:
    """Publishing holds signals, so an interrupt lands before it (nothing) or after it (all)."""
    out = tmp_path / "res"
    with pytest.raises(Interrupted) as info, reported_interrupt(out):
        raise KeyboardInterrupt
    assert (info.value.signum, info.value.what) == (signal.SIGINT, f"nothing written to {out}")
    with pytest.raises(Interrupted) as info, reported_interrupt(out):
        with staged_directory(out) as staging:
            (staging / "summary.json").write_text("{}")
        raise Interrupted(signal.SIGTERM)
    assert (info.value.signum, info.value.what) == (signal.SIGTERM, f"results written to {out}")
    with pytest.raises(Interrupted) as info, reported_interrupt(out):  # the same bytes again
        with staged_directory(out, force=True) as staging:
            (staging / "summary.json").write_text("{}")
        raise KeyboardInterrupt
    assert info.value.what == f"results written to {out}"
    with pytest.raises(Interrupted) as info, reported_interrupt(out):
        raise KeyboardInterrupt
    assert info.value.what == f"nothing written to {out}"


def test_the_command_restores_the_signal_handlers(capsys: pytest.CaptureFixture[str]) -> None:
    before = [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)]
    assert run_cli(["channels"], capsys)[0] == 0
    assert [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)] == before
