"""``cosim score RUN_DIR``: a finished run re-scored from its files equals what the run reported."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest
from awareness_paths import EMERGENCY, SHORT

from cosim import api
from cosim.awareness.rescore import score_run
from cosim.cli import main

# lossy (≈ 30 % of the leader's frames lost), so the policies differ
LOSSY = (*SHORT, "radio.tx_power_dbm=3", "channel.k_factor=0", "radio.data_rate_mbps=27")
FIGURES = ("auc", "acc", "balanced_accuracy", "tpr_at_fpr_0.05", "detection_delay_s")
# CSV keeps 10 significant digits of θ and times: the re-scored figures agree to ~1e-9 (relative)
TOL = 1e-8


@pytest.fixture(scope="module")
def runs(model_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("score")
    out = {}
    for name, extra in (("whole", []), ("window", ["awareness.evaluation_samples=300"])):
        scenario = api.load_scenario(
            EMERGENCY, [*LOSSY, f"awareness.model_dir={model_dir}", *extra]
        )
        out[name] = api.run(scenario, root / name, progress=False).out_dir
    return out


def rows_of(scores: dict[str, Any], **match: Any) -> list[dict[str, Any]]:
    return [r for r in scores["rows"] if all(r[k] == v for k, v in match.items())]


def same(a: Any, b: Any) -> bool:
    if a is None or b is None or isinstance(a, bool | str):
        return a == b
    return abs(float(a) - float(b)) <= TOL * max(1.0, abs(float(b)))


def test_rescored_files_equal_the_runs_own_figures(runs: dict[str, Path]) -> None:
    run_dir = runs["whole"]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert main(["score", str(run_dir), "--window", "0", "--window", "300"]) == 0
    scores = json.loads((run_dir / "scores.json").read_text())
    assert scores["live_policy"] is None
    for entry in summary["detection"]:
        pair = {"observer": entry["observer"], "observed": entry["observed"]}
        (main_row,) = rows_of(scores, policy="hold", window_samples=0, **pair)
        for key, value in entry.items():
            if key != "lost_sample_policies":
                assert same(main_row[key], value), (pair, key)
        for policy, figures in entry["lost_sample_policies"].items():
            (row,) = rows_of(scores, policy=policy, window_samples=0, **pair)
            for key in FIGURES:
                assert same(row[key], figures[key]), (pair, policy, key)
    # the leader's frames to the follower were lost: the policies really differ there
    aucs = {
        r["policy"]: r["auc"]
        for r in rows_of(scores, window_samples=0, observer="follower", observed="leader")
    }
    assert len(set(aucs.values())) == 3, aucs
    # a window re-scored afterwards equals a run that scored that window itself
    windowed = json.loads((runs["window"] / "summary.json").read_text())
    for entry in windowed["detection"]:
        pair = {"observer": entry["observer"], "observed": entry["observed"]}
        (row,) = rows_of(scores, policy="hold", window_samples=300, **pair)
        assert row["samples"] == 300
        for key in (*FIGURES, "abnormal_samples", "evidence_ratio", "false_alarms"):
            assert same(row[key], entry[key]), (pair, key)


def test_fixed_thresholds_and_new_files_never_overwrite(runs: dict[str, Path]) -> None:
    run_dir = runs["whole"]
    first = score_run(run_dir, thresholds=["run", 0.5], windows=[0], policies=["zero"])
    second = score_run(run_dir, windows=[0])
    assert first != second and first.parent == second.parent == run_dir
    kept = first.read_text()
    third = score_run(run_dir, windows=[0])
    assert third.name not in (first.name, second.name)
    assert first.read_text() == kept
    scores = json.loads(first.read_text())
    assert {r["threshold_rule"] for r in scores["rows"]} == {"paper", "0.5"}
    fixed = rows_of(scores, threshold_rule="0.5", observer="follower", observed="leader")
    assert fixed[0]["threshold"] == 0.5
    for path in (first, second, third):
        if path.name != "scores.json":
            path.unlink()


def broken_dirs(runs: dict[str, Path], tmp_path: Path) -> dict[str, tuple[list[str], str]]:
    good = runs["whole"]
    no_summary = tmp_path / "no_summary"
    no_summary.mkdir()
    off = tmp_path / "off"
    off.mkdir()
    (off / "summary.json").write_text('{"vehicles": ["a"]}')
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "summary.json").write_text("{not json")
    no_views = tmp_path / "no_views"
    shutil.copytree(good, no_views)
    (no_views / "awareness.csv").unlink()
    taken = tmp_path / "taken.json"
    taken.write_text("mine")
    return {
        "missing": ([str(tmp_path / "nothing")], "not a directory"),
        "no_summary": ([str(no_summary)], "summary.json: missing"),
        "off": ([str(off)], "no awareness results"),
        "corrupt": ([str(corrupt)], "not readable JSON"),
        "no_views": ([str(no_views)], "awareness.csv missing"),
        "taken": ([str(good), "--out", str(taken)], "exists; cosim score never replaces"),
        "window": ([str(good), "--window", "-1"], "--window: expected an integer ≥ 0"),
        "window_text": ([str(good), "--window", "wide"], "--window: expected an integer"),
        "threshold": ([str(good), "--threshold", "1.5"], "--threshold: expected 'run'"),
        "policy": ([str(good), "--policy", "guess"], "--policy: expected one of hold"),
        "out_dir": ([str(good), "--out", str(tmp_path / "no" / "x.json")], "no such directory"),
    }


@pytest.mark.parametrize(
    "case",
    [
        "missing",
        "no_summary",
        "off",
        "corrupt",
        "no_views",
        "taken",
        "window",
        "window_text",
        "threshold",
        "policy",
        "out_dir",
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    runs: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str
) -> None:
    args, message = broken_dirs(runs, tmp_path)[case]
    before = sorted(p.name for p in runs["whole"].iterdir())
    assert main(["score", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and message in err[0], err
    assert sorted(p.name for p in runs["whole"].iterdir()) == before  # nothing written
    if case == "taken":
        assert (tmp_path / "taken.json").read_text() == "mine"
