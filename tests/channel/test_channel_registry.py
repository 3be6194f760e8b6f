"""Registry: names, parameter listings, typed errors listing every problem, plug-ins."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pytest

from channel import listing as describe_module
from channel import registry
from channel.errors import ChannelParameterError, UnknownModelError
from channel.fading import RicianFading
from channel.link import Channel
from channel.protocols import FadingModel, PathLossModel, ReceptionModel
from channel.registry import available, build, parameters, register, resolve
from channel.stages import LinkFadingModel, ShadowingModel

PROTOCOLS: dict[str, tuple[type, ...]] = {
    "path_loss": (PathLossModel,),
    "shadowing": (ShadowingModel,),
    "fading": (FadingModel, LinkFadingModel),
    "reception": (ReceptionModel,),
}


class FixedLossPathLoss:
    """A plug-in in the nested-``Params`` style: the same loss at every distance."""

    @dataclass(frozen=True)
    class Params:
        loss_db: float = field(default=100.0, metadata={"doc": "loss at any distance (dB, ≥ 0)"})

    def __init__(self, params: Params) -> None:
        self.params = params

    def validate(self) -> list[tuple[str, str]]:
        if self.params.loss_db < 0:
            return [("loss_db", f"must be ≥ 0 dB, got {self.params.loss_db!r}")]
        return []

    def gain_db(self, distance_m: np.ndarray, freq_hz: float) -> np.ndarray:
        return np.full(np.shape(distance_m), -self.params.loss_db)


class NotAFadingModel:
    def draw(self) -> float:
        return 1.0


def test_builtin_names_per_stage() -> None:
    assert available("path_loss") == ["friis", "log_distance", "two_ray", "winner_b1"]
    assert available("shadowing") == ["log_normal", "none"]
    assert available("fading") == [
        "correlated_rayleigh",
        "correlated_rician",
        "nakagami",
        "none",
        "rayleigh",
        "rician",
    ]
    assert available("reception") == ["sinr", "threshold"]


@pytest.mark.parametrize("stage", ["path_loss", "shadowing", "fading", "reception"])
def test_every_builtin_builds_with_defaults_and_documents_its_parameters(stage: str) -> None:
    for name in available(stage):
        model = build(stage, name, {})
        assert isinstance(model, PROTOCOLS[stage])
        for key, (kind, default, doc) in parameters(stage, name).items():
            assert isinstance(kind, type)
            assert default is not dataclasses.MISSING
            assert doc and "(" in doc, (name, key)  # a unit or range in parentheses


def test_parameters_listing() -> None:
    assert parameters("fading", "rician") == {
        "k_factor": (
            float,
            3.0,
            "Rician K factor, line-of-sight to scattered power (see k_convention)",
        ),
        "k_convention": (
            str,
            "linear",
            "how k_factor is read: linear, db, amplitude (K_eff = K, 10^(K/10), K²)",
        ),
    }
    assert parameters("fading", "none") == {}
    assert parameters("reception", "sinr")["noise_figure_db"][:2] == (float, 7.0)


def test_build_coerces_integers_and_accepts_none_for_optional() -> None:
    model = build("fading", "rician", {"k_factor": 2})
    assert isinstance(model, RicianFading)
    assert isinstance(model.k_factor, float) and model.k_factor == 2.0
    assert build("reception", "threshold", {"sensitivity_dbm": None}).sensitivity_dbm is None
    assert build("fading", "nakagami", {"m": np.float32(1.5)}).m == 1.5
    assert build("fading", "nakagami", {"m": np.int64(2)}).m == 2.0


def test_build_lists_every_problem_at_once() -> None:
    with pytest.raises(ChannelParameterError) as info:
        build(
            "path_loss",
            "log_distance",
            {"exponnet": 2, "reference_distance_m": -1.0, "tx_antenna_gain_dbi": "high"},
        )
    problems = dict(info.value.problems)
    assert set(problems) == {"exponnet", "reference_distance_m", "tx_antenna_gain_dbi"}
    assert "did you mean 'exponent'?" in problems["exponnet"]
    assert "valid parameters: exponent, reference_distance_m" in problems["exponnet"]
    assert "> 0" in problems["reference_distance_m"]
    assert "must be a number, got str 'high'" in problems["tx_antenna_gain_dbi"]


@pytest.mark.parametrize(
    ("stage", "name", "params", "key", "expected"),
    [
        ("fading", "rician", {"k_factor": -1.0}, "k_factor", "≥ 0"),
        ("fading", "nakagami", {"m": 0.3}, "m", "≥ 0.5"),
        ("path_loss", "friis", {"path_loss_exponent": 0}, "path_loss_exponent", "> 0"),
        ("fading", "rician", {"k_factor": True}, "k_factor", "must be a number, got bool"),
        ("fading", "nakagami", {"m": None}, "m", "got None"),
        ("reception", "threshold", {"capture_per": 0.0}, "capture_per", "(0, 1)"),
    ],
)
def test_bad_values_name_the_key_and_what_was_expected(
    stage: str, name: str, params: dict[str, object], key: str, expected: str
) -> None:
    with pytest.raises(ChannelParameterError) as info:
        build(stage, name, params)
    ((got_key, message),) = info.value.problems
    assert got_key == key
    assert expected in message


def test_unknown_model_lists_names_and_suggests() -> None:
    with pytest.raises(UnknownModelError) as info:
        build("fading", "rican", {})
    ((key, message),) = info.value.problems
    assert key == "fading"
    assert "did you mean 'rician'?" in message
    assert (
        "registered: correlated_rayleigh, correlated_rician, nakagami, none, rayleigh, rician"
        in message
    )


def test_unknown_stage() -> None:
    with pytest.raises(
        ChannelParameterError, match="expected one of path_loss, shadowing, fading, reception"
    ):
        available("weather")


@pytest.mark.parametrize(
    ("stage", "spec", "expected"),
    [
        ("fading", "no_such_package.models:Fancy", "cannot import 'no_such_package.models'"),
        ("fading", "channel.fading:Missing", "has no attribute 'Missing'"),
        ("path_loss", "channel.fading:RicianFading", "does not satisfy PathLossModel"),
        ("fading", f"{__name__}:NotAFadingModel", "missing method(s) power_gain"),
        ("fading", "math:pi", "is not a class"),
    ],
)
def test_bad_plugin_strings_raise_unknown_model(stage: str, spec: str, expected: str) -> None:
    with pytest.raises(UnknownModelError) as info:
        build(stage, spec, {})
    assert expected in info.value.problems[0][1]


def test_nested_params_plugin_by_module_class_string() -> None:
    spec = f"{__name__}:FixedLossPathLoss"
    assert parameters("path_loss", spec) == {
        "loss_db": (float, 100.0, "loss at any distance (dB, ≥ 0)")
    }
    model = build("path_loss", spec, {"loss_db": 90})
    np.testing.assert_array_equal(model.gain_db(np.array([1.0, 500.0]), 5.9e9), [-90.0, -90.0])
    with pytest.raises(ChannelParameterError) as info:
        build("path_loss", spec, {"loss_db": -3.0, "loss": 1.0})
    assert {k for k, _ in info.value.problems} == {"loss_db", "loss"}


def test_register_decorator(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(registry._REGISTRY, "path_loss", dict(registry._REGISTRY["path_loss"]))
    register("path_loss", "fixed")(FixedLossPathLoss)
    assert "fixed" in available("path_loss")
    assert resolve("path_loss", "fixed") is FixedLossPathLoss
    with pytest.raises(UnknownModelError, match="does not satisfy FadingModel"):
        register("fading", "bad")(NotAFadingModel)


def test_channel_from_names_prefixes_problems_by_stage() -> None:
    with pytest.raises(ChannelParameterError) as info:
        Channel.from_names(
            "friis",
            "nakagami",
            "sinr",
            fading_params={"m": 0.2},
            reception_params={"noise_figure": 3.0},
        )
    keys = [k for k, _ in info.value.problems]
    assert keys == ["fading.m", "reception.noise_figure"]
    assert not isinstance(info.value, UnknownModelError)
    with pytest.raises(UnknownModelError):
        Channel.from_names("fris")


def test_describe_lists_every_model_and_parameter() -> None:
    text = describe_module.describe()
    for stage in ("path_loss", "fading", "reception"):
        assert f"{stage}:" in text
        for name in available(stage):
            assert f"  {name} — " in text
            for key in parameters(stage, name):
                assert f"      {key} (" in text
    assert "k_factor (float, default 3.0)" in text
    catalogue = describe_module.catalogue()
    assert catalogue["fading"]["rician"]["parameters"] == parameters("fading", "rician")
