"""The plug-in checker rejects each kind of broken model, warns on a non-monotone path loss, and
accepts the built-ins and the Weibull example; a run stops in one line on a misbehaving model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from channel.checker import check_model
from channel.errors import ChannelStageError
from channel.registry import STAGES, available
from cosim.cli import main

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parents[1] / "docs" / "examples"
SCENARIO = HERE.parents[1] / "scenarios" / "parked_pair.toml"


@pytest.fixture(autouse=True)
def plugins_on_path(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.syspath_prepend(str(HERE))
    monkeypatch.syspath_prepend(str(EXAMPLES))


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        ("broken_plugins:RaisingFading", "raised RuntimeError: deliberately broken"),
        ("broken_plugins:NaNFading", "non-finite"),
        ("broken_plugins:NegativeFading", "negative gain"),
        ("broken_plugins:ShortFading", "shape (0,), expected (1,)"),
        ("broken_plugins:IntegerFading", "dtype int64"),
        ("broken_plugins:BiasedFading", "standard errors from 1"),
        ("broken_plugins:GlobalStateFading", "global random state"),
        ("broken_plugins:PythonRandomFading", "global random state"),
        ("broken_plugins:NaNPathLoss", "non-finite"),
        ("broken_plugins:InfShadowing", "non-finite"),
        ("broken_plugins:UnseededLinkFading", "same seed gave different values"),
        ("nosuch_module:Thing", "cannot import 'nosuch_module'"),
    ],
)
def test_rejects_broken_plugins(spec: str, expected: str) -> None:
    report = check_model(spec)
    assert not report.ok
    assert any(expected in e for e in report.errors), report.errors


def test_global_state_left_as_found() -> None:
    np.random.seed(5)  # noqa: NPY002 -- the checker must restore it
    before = np.random.get_state(legacy=False)  # noqa: NPY002
    check_model("broken_plugins:GlobalStateFading")
    assert str(np.random.get_state(legacy=False)) == str(before)  # noqa: NPY002


def test_non_monotone_path_loss_is_a_warning() -> None:
    report = check_model("broken_plugins:RisingPathLoss")
    assert report.ok
    assert any("rises with distance" in w for w in report.warnings)


@pytest.mark.parametrize("stage", STAGES)
def test_accepts_every_builtin(stage: str) -> None:
    for name in available(stage):
        report = check_model(name, stage=stage)
        assert report.ok, report
        assert not report.warnings, report


def test_accepts_the_weibull_example() -> None:
    for shape in (1.2, 2.0, 3.5):
        report = check_model("weibull_fading:WeibullFading", {"shape": shape})
        assert report.ok and not report.warnings, report


def test_cli_check_exit_codes(capsys: pytest.CaptureFixture[str]) -> None:
    spec = "weibull_fading:WeibullFading"
    assert main(["channels", "--check", spec, "--param", "shape=1.5"]) == 0
    assert "fading model weibull_fading:WeibullFading: OK" in capsys.readouterr().out
    assert main(["channels", "--check", "broken_plugins:NaNFading"]) == 2
    assert "error" in capsys.readouterr().out
    assert main(["channels", "--check", spec, "--param", "shape=-1"]) == 2
    assert main(["channels", "--param", "shape=1"]) == 2
    assert "need --check" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        ("channel.fading=broken_plugins:NaNFading", "fading: model broken_plugins:NaNFading: "
                                                      "returned"),
        ("channel.fading=broken_plugins:ShortFading", "returned shape"),
        ("channel.fading=broken_plugins:RaisingFading", "raised RuntimeError"),
        ("channel.fading=broken_plugins:NegativeFading", "negative power gain"),
        ("channel.path_loss=broken_plugins:NaNPathLoss", "path_loss: model"),
        ("channel.shadowing=broken_plugins:InfShadowing", "shadowing: model"),
    ],
)  # fmt: skip
def test_run_stops_in_one_line(
    override: str, expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "pair.toml"
    scenario.write_text(SCENARIO.read_text().replace("k_factor = 3.0\n", ""))
    args = ["run", str(scenario), "--out", str(tmp_path / "out"), "--no-progress"]
    args += ["--set", override, "--set", "scenario.duration_s=1"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert expected in err[0]
    assert not (tmp_path / "out").exists()


def test_stage_error_is_typed() -> None:
    exc = ChannelStageError("fading", "m:C", "returned shape (3,), expected (4,)")
    assert exc.stage == "fading" and "m:C" in str(exc)
