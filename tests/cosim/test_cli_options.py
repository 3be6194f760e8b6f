"""CLI options and feedback: --version, -v anywhere, sweep files in validate, --seed's default
directory, and the progress a user sees while cosim works."""

from __future__ import annotations

import itertools
import logging
from pathlib import Path

import pytest

from cosim import __version__, api
from cosim.cli import build_parser, main
from cosim.progress import RunBar, RunLog, activity, run_in_chunks
from cosim.sweep.progress import SweepProgress

ROOT = Path(__file__).resolve().parents[2]
PARKED = ROOT / "scenarios" / "parked_pair.toml"
SMOKE = ROOT / "scenarios" / "sweep_smoke.toml"


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"cosim {__version__}"


@pytest.mark.parametrize(
    ("argv", "verbose"),
    [
        (["-v", "validate", "x.toml"], True),
        (["validate", "x.toml", "-v"], True),
        (["validate", "-v", "x.toml"], True),
        (["validate", "x.toml"], False),
        (["run", "x.toml", "--verbose"], True),
        (["sweep", "s.toml", "--out", "d", "-v"], True),
        (["channels", "-v"], True),
    ],
)
def test_verbose_before_or_after_the_sub_command(argv: list[str], verbose: bool) -> None:
    assert build_parser().parse_args(argv).verbose is verbose


def test_validate_argument_has_help(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        build_parser().parse_args(["validate", "-h"])
    text = capsys.readouterr().out
    assert "FILE" in text and "scenario TOML file, or a sweep file" in text


def test_validate_detects_and_checks_a_sweep_file(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(SMOKE)]) == 0
    out = capsys.readouterr().out
    assert "valid sweep (sweep_smoke: 6 configurations × 2 seeds = 12 runs" in out
    assert main(["validate", str(SMOKE), "--set", "sweep.seeds=1"]) == 0
    assert "× 1 seed = 6 runs" in capsys.readouterr().out


def test_validate_reports_an_expanded_scenario_problem_of_a_sweep(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep = tmp_path / "bad.toml"
    sweep.write_text(
        f'[sweep]\nbase = "{PARKED}"\n[grid]\nchannel.k_factor = [0, -1]\n', encoding="utf-8"
    )
    assert main(["validate", str(sweep)]) == 2
    err = capsys.readouterr().err
    assert "channel.k_factor" in err and "Traceback" not in err
    assert main(["validate", str(SMOKE), "--set", "fixed.scenario.duraton_s=3"]) == 2
    assert "fixed.scenario.duraton_s: unknown key (did you mean 'duration_s'?)" in (
        capsys.readouterr().err
    )


def test_seed_changes_the_default_output_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    short = ["--set", "scenario.duration_s=0.5", "--no-progress"]
    assert main(["run", str(PARKED), *short]) == 0
    assert main(["run", str(PARKED), "--seed", "4", *short]) == 0
    assert main(["run", str(PARKED), "--seed", "5", *short]) == 0
    capsys.readouterr()
    made = sorted(p.name for p in (tmp_path / "results").iterdir())
    assert made == ["parked_pair", "parked_pair-seed4", "parked_pair-seed5"]
    assert '"seed": 4' in (tmp_path / "results" / "parked_pair-seed4" / "summary.json").read_text()
    scenario = api.load_scenario(PARKED)
    assert api.default_out_dir(scenario) == Path("results/parked_pair")
    assert api.default_out_dir(scenario, 4) == Path("results/parked_pair-seed4")


def test_progress_messages_are_shown_without_verbose(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(PARKED)]) == 0
    assert logging.getLogger("cosim.progress").getEffectiveLevel() == logging.INFO
    assert logging.getLogger("cosim.progress.sweep").isEnabledFor(logging.INFO)


def test_activity_logs_start_and_end_off_a_terminal(caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.INFO, logger="cosim.progress"), activity("learning", bar=False):
        pass
    assert caplog.records[0].getMessage() == "learning ..."
    assert caplog.records[1].getMessage().startswith("learning: done in ")


def test_sweep_logs_one_line_per_finished_run(caplog: pytest.LogCaptureFixture) -> None:
    with (
        caplog.at_level(logging.INFO, logger="cosim.progress"),
        SweepProgress(3, bar=False) as progress,
    ):
        for name, ok in (("a", True), ("b", False), ("c", True)):
            progress.advance(name, ok)
    lines = [r.getMessage() for r in caplog.records if r.name == "cosim.progress.sweep"]
    assert len(lines) == 3
    assert lines[0].startswith("run 1/3 a: done (about ") and lines[0].endswith(" left)")
    assert lines[1].startswith("run 2/3 b: FAILED")
    assert lines[2] == "run 3/3 c: done (all done)"


def test_chunks_reach_the_end_exactly_in_increasing_steps() -> None:
    targets: list[float] = []
    reports: list[float] = []
    run_in_chunks(targets.append, 0.0, 86_400.0, lambda now, wall: reports.append(now))
    assert targets == reports
    assert targets[-1] == 86_400.0
    assert all(b > a for a, b in itertools.pairwise(targets))
    # an instant simulation grows its chunks ×4 each time: from 1/10 000 of the run, few chunks
    assert len(targets) <= 10


def test_run_bar_prints_an_early_estimate_for_long_runs(capsys: pytest.CaptureFixture[str]) -> None:
    bar = RunBar("long", 86_400.0, estimate_after_s=3.0, long_s=30.0)
    bar(100.0, 1.0)  # too early for an estimate
    bar(200.0, 4.0)  # 4 s for 200 of 86 400 s: about 29 min
    bar(400.0, 8.0)
    bar.close()
    err = capsys.readouterr().err
    assert err.count("will take about") == 1
    assert "long: 86400 s simulated will take about 28.8 min" in err
    short = RunBar("short", 10.0)
    short(5.0, 3.5)
    short.close()
    assert "will take" not in capsys.readouterr().err


def test_running_in_wall_time_chunks_changes_no_result(tmp_path: Path) -> None:
    scenario = api.load_scenario(PARKED, ["scenario.duration_s=5"])
    api.run(scenario, tmp_path / "plain", plots=False)
    api.run(scenario, tmp_path / "bar", plots=False, progress=True)
    for name in ("summary.json", "frames.csv", "transmissions.csv", "samples.csv"):
        assert (tmp_path / "plain" / name).read_bytes() == (tmp_path / "bar" / name).read_bytes()


def test_run_log_estimates_a_long_run_early_then_logs_its_quarters(
    caplog: pytest.LogCaptureFixture,
) -> None:
    with caplog.at_level(logging.INFO, logger="cosim.progress"):
        log = RunLog("day", 86_400.0)
        for now_s, wall_s in ((100.0, 1.0), (200.0, 4.0), (30_000.0, 600.0), (70_000.0, 1400.0)):
            log(now_s, wall_s)
        quiet = RunLog("short", 10.0)
        for now_s, wall_s in ((5.0, 3.5), (10.0, 7.0)):
            quiet(now_s, wall_s)
    lines = [r.getMessage() for r in caplog.records if r.name == "cosim.progress.run"]
    assert lines == [
        "day: 86400 s simulated will take about 28.8 min of wall time at the pace so far",
        "day: 25 % simulated after 10.0 min",
        "day: 75 % simulated after 23.3 min",
    ]
