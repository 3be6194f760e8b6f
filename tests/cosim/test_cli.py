"""The CLI: exit codes, one message per problem naming file and key, outputs never overwritten."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cosim.cli import main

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
    assert "channel.k_factr" in err and "did you mean 'k_factor'" in err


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
    assert code == 2 and "--force" in err
    assert (out_dir / "summary.json").read_bytes() == before
    code, _, _ = run_cli([*argv, "--force", "--seed", "5"], capsys)
    assert code == 0
    assert json.loads((out_dir / "summary.json").read_text())["seed"] == 5
