"""What an action does to the ego's frames: content, size, rate, power, airtime."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim.awareness.models import ModelSet
from cosim.awareness.views import SharedAbnormality
from cosim.engine.records import Sample
from cosim.gym.env import AwarenessBudgetEnv
from cosim.gym.spaces import ABNORMALITY, OBSERVATIONS, SKIP
from cosim.net.phy import airtime_s

SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"


def test_content_actions(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetEnv("emergency_stop", overrides=short, models=models)
    env.reset(seed=2)
    bank = env.episode.bank  # type: ignore[union-attr]
    seen: dict[int, list[object]] = {}
    for action in [OBSERVATIONS, SKIP, ABNORMALITY] * 5:
        before = len(env.episode.sim.log.frames()["frame_id"])  # type: ignore[union-attr]
        _, _, _, _, info = env.step(action)
        log = env.episode.sim.log.frames()  # type: ignore[union-attr]
        mine = log["sender"][before:] == 0
        sizes = log["size_bytes"][before:][mine].tolist()
        seen.setdefault(action, []).append(sizes)
        assert info["frames_on_air"] == len(sizes)
        assert info["airtime_ms"] == pytest.approx(1e3 * sum(airtime_s(b, 18.0) for b in sizes))
    assert seen[OBSERVATIONS] == [[74]] * 5
    assert seen[SKIP] == [[]] * 5
    assert seen[ABNORMALITY] == [[70]] * 5  # 62 B of headers + 8 B abnormality payload
    assert bank.sent_kinds["skip"] == 5 and bank.sent_kinds["abnormality"] >= 5


def test_follower_receives_what_the_ego_chose(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetEnv("emergency_stop", overrides=short, models=models)
    env.reset(seed=2)
    payloads: list[object] = []
    env.episode.sim.subscribe_deliveries(  # type: ignore[union-attr]
        lambda frame, receiver, t: payloads.append(frame.payload) if frame.sender == 0 else None
    )
    env.step(ABNORMALITY)
    env.step(OBSERVATIONS)
    assert [type(p) for p in payloads] == [SharedAbnormality, Sample]
    shared = payloads[0]
    assert isinstance(shared, SharedAbnormality)
    own = [r for r in env.episode.bank.views.rows if r[:3] == (0, 0, shared.index)]  # type: ignore[union-attr]
    assert shared.vehicle == 0 and [r[4] for r in own] == [shared.theta]


@pytest.mark.parametrize("rate", [3.0, 12.0, 27.0])
def test_rate_action_sets_the_frame_rate_and_airtime(
    rate: float, short: list[str], models: ModelSet
) -> None:
    env = AwarenessBudgetEnv(
        "emergency_stop", overrides=short, models=models, rates_mbps=(3.0, 12.0, 27.0)
    )
    env.reset(seed=3)
    index = (3.0, 12.0, 27.0).index(rate)
    _, _, _, _, info = env.step(np.array([OBSERVATIONS, 0, index]))
    log = env.episode.sim.log.frames()  # type: ignore[union-attr]
    mine = log["sender"] == 0
    assert log["rate_mbps"][mine].tolist() == [rate]
    start, end = log["tx_start_s"][mine][0], log["tx_end_s"][mine][0]
    # the standard's airtime: 40 µs preamble + SIGNAL, then 8 µs symbols of rate × 8 µs bits
    symbols = int(np.ceil((16 + 8 * 74 + 6) / (8 * rate)))
    assert end - start == pytest.approx(40e-6 + 8e-6 * symbols, abs=1e-12)
    assert info["airtime_ms"] == pytest.approx(1e3 * (end - start))


def test_power_action_reaches_the_frame(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetEnv(
        "emergency_stop", overrides=short, models=models, tx_powers_dbm=(0.0, 23.0)
    )
    env.reset(seed=3)
    powers: list[float | None] = []
    env.episode.sim.subscribe_deliveries(  # type: ignore[union-attr]
        lambda frame, receiver, t: powers.append(frame.tx_power_dbm) if frame.sender == 0 else None
    )
    env.step(np.array([OBSERVATIONS, 1, 0]))
    env.step(np.array([OBSERVATIONS, 0, 0]))
    assert powers == [23.0, 0.0]


def test_decision_period_of_several_beacons(short: list[str], models: ModelSet) -> None:
    env = AwarenessBudgetEnv("emergency_stop", overrides=short, models=models, decision_samples=3)
    _, info = env.reset(seed=2)
    start = info["time_s"]
    _, _, _, _, info = env.step(OBSERVATIONS)
    assert info["frames_on_air"] == 3
    assert info["time_s"] - start == pytest.approx(0.3, abs=1e-9)
    _, _, _, _, info = env.step(SKIP)
    assert info["frames_on_air"] == 0
    steps = 2
    while not env.step(ABNORMALITY)[3]:
        steps += 1
    assert steps == pytest.approx(6.0 / 0.3, abs=1)


@pytest.mark.parametrize("power_dbm", [0.0, 10.0, 23.0])
def test_power_action_sets_the_received_power(
    power_dbm: float, short: list[str], models: ModelSet, tmp_path: Path
) -> None:
    """Without fading the follower receives P_tx + Friis gain at the logged distance."""
    text = (SCENARIOS / "emergency_stop.toml").read_text()
    text = text.replace('fading = "rician"\nk_factor = 3.0', 'fading = "none"')
    assert 'fading = "none"' in text
    path = tmp_path / "no_fading.toml"
    path.write_text(text)
    training = f"awareness.training={SCENARIOS / 'perimeter_monitoring.toml'}"
    env = AwarenessBudgetEnv(
        path,
        overrides=[*short, training],
        models=models,
        tx_powers_dbm=(0.0, 10.0, 23.0),
    )
    env.reset(seed=5)
    index = (0.0, 10.0, 23.0).index(power_dbm)
    for _ in range(3):
        env.step(np.array([OBSERVATIONS, index, 0]))
    episode = env.episode
    assert episode is not None
    rec = episode.sim.log.receptions()
    mine = (rec["sender"] == 0) & (rec["receiver"] == 1)
    distance = rec["distance_m"][mine]
    wavelength_m = 299_792_458.0 / 5.9e9
    friis_db = 20 * np.log10(wavelength_m / (4 * np.pi * distance))
    np.testing.assert_allclose(rec["rx_power_dbm"][mine], power_dbm + friis_db, atol=1e-9)
    assert mine.sum() == 3
