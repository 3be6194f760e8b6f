"""The kernel end to end: loss and delay emerge from event timing and match the channel physics."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import special, stats

from channel.protocols import LossCause
from cosim.api import run
from cosim.config.scenario import load_scenario
from cosim.engine.kernel import Simulation
from cosim.net.phy import airtime_s

ROOT = Path(__file__).resolve().parents[3]
SCENARIOS = ROOT / "scenarios"
C_MPS = 299_792_458.0
FRIIS_1M_DB = 20 * math.log10(4 * math.pi * 5.9e9 / C_MPS)  # 47.86 dB


def simulate(name: str, *overrides: str) -> Simulation:
    sim = Simulation(load_scenario(SCENARIOS / name, overrides))
    sim.run()
    return sim


def loss_ratio(sim: Simulation) -> float:
    rx = sim.log.receptions()["rx_time_s"]
    return float(np.isnan(rx).mean())


def rician_outage(k_factor: float, g: float) -> float:
    """P(ζ < g) for Rician power fading with mean 1 (Marcum-Q closed form)."""
    return float(stats.ncx2.cdf(2 * (k_factor + 1) * g, df=2, nc=2 * k_factor))


def test_same_seed_gives_byte_identical_summary(tmp_path: Path, model_cache: str) -> None:
    scenario = load_scenario(
        SCENARIOS / "emergency_stop.toml", ["scenario.duration_s=20", model_cache]
    )
    run(scenario, tmp_path / "a")
    run(scenario, tmp_path / "b")
    a = (tmp_path / "a" / "summary.json").read_bytes()
    assert a == (tmp_path / "b" / "summary.json").read_bytes()
    assert (tmp_path / "a" / "frames.csv").read_bytes() == (
        tmp_path / "b" / "frames.csv"
    ).read_bytes()
    other = load_scenario(
        SCENARIOS / "emergency_stop.toml",
        ["scenario.duration_s=20", "scenario.seed=2", model_cache],
    )
    run(other, tmp_path / "c")
    assert (tmp_path / "c" / "frames.csv").read_bytes() != (
        tmp_path / "a" / "frames.csv"
    ).read_bytes()


@pytest.mark.parametrize("k_factor", [0.0, 1.8, 2.6, 3.0])
def test_parked_loss_ratio_equals_rician_closed_form(k_factor: float) -> None:
    """System-level packet-loss ratio per K: two parked vehicles at a 5 dB mean margin."""
    margin_db = 5.0
    distance_m = 10 ** ((20.0 - (-73.0 + margin_db) - FRIIS_1M_DB) / 20)  # 321 m at 18 Mbps
    sim = simulate(
        "parked_pair.toml",
        f"mobility.parked.distance_m={distance_m}",
        f"channel.k_factor={k_factor}",
        "radio.data_rate_mbps=18",
        "scenario.duration_s=600",
    )
    rec = sim.log.receptions()
    assert rec["rx_time_s"].size >= 11_900  # 2 links × 10 Hz × 600 s, less the frames on air
    causes = {LossCause.NONE, LossCause.SEN, LossCause.PRO, LossCause.HALF_DUPLEX}
    assert set(np.unique(rec["cause"])) <= causes
    # Beacons of the two that start less than the collision window apart (phase difference
    # plus jitter) are lost to half duplex, a MAC loss: the channel's closed form is for the rest.
    channel = rec["cause"] != LossCause.HALF_DUPLEX
    assert channel.mean() > 0.95
    n = int(channel.sum())
    expected = rician_outage(k_factor, 10 ** (-margin_db / 10))
    tolerance = 4.5 * math.sqrt(expected * (1 - expected) / n)  # 4.5 binomial standard errors
    lost = float(np.isnan(rec["rx_time_s"][channel]).mean())
    assert lost == pytest.approx(expected, abs=tolerance)


@pytest.mark.parametrize("m", [1.0, 2.09])
def test_parked_loss_ratio_equals_nakagami_closed_form(tmp_path: Path, m: float) -> None:
    """The same system-level check for Nakagami-m fading: the regularised lower gamma."""
    margin_db = 10.0
    distance_m = 10 ** ((20.0 - (-80.0 + margin_db) - FRIIS_1M_DB) / 20)  # 9 Mbps
    path = tmp_path / "nakagami.toml"
    path.write_text(
        f"[scenario]\nduration_s = 600\n[radio]\ndata_rate_mbps = 9\n"
        f'[channel]\nfading = "nakagami"\nm = {m}\n'
        f'[mobility]\nkind = "parked"\n[mobility.parked]\ndistance_m = {distance_m}\n'
    )
    sim = Simulation(load_scenario(path))
    sim.run()
    n = sim.log.receptions()["rx_time_s"].size
    expected = float(special.gammainc(m, m * 10 ** (-margin_db / 10)))
    tolerance = 4.5 * math.sqrt(expected * (1 - expected) / n)
    assert loss_ratio(sim) == pytest.approx(expected, abs=tolerance)


def test_uncontended_delay_is_airtime_and_propagation(tmp_path: Path) -> None:
    # Beacons 100 ms apart find the medium idle for far longer than AIFS: immediate access,
    # sent at once (docs/mac-phy.md), so the delay is airtime + d/c.
    path = tmp_path / "no_fading.toml"
    path.write_text(
        '[scenario]\nduration_s = 10\n[channel]\nfading = "none"\n'
        '[mobility]\nkind = "parked"\n[mobility.parked]\ndistance_m = 150\n'
    )
    sim = Simulation(load_scenario(path))
    sim.run()
    rec = sim.log.receptions()
    ok = ~np.isnan(rec["rx_time_s"])
    delay = rec["rx_time_s"][ok] - rec["created_s"][ok]
    expected = airtime_s(74, 18.0) + 150.0 / C_MPS
    np.testing.assert_allclose(delay, expected, rtol=0, atol=1e-12)


def test_varying_distance_loss_grows_with_distance_and_orders_by_k_and_rate() -> None:
    losses: dict[tuple[float, float], float] = {}
    for rate in (18.0, 27.0):
        for k_factor in (0.0, 1.8, 2.6, 3.0):
            sim = simulate(
                "varying_distance.toml",
                f"channel.k_factor={k_factor}",
                f"radio.data_rate_mbps={rate}",
            )
            losses[(rate, k_factor)] = loss_ratio(sim)
            if (rate, k_factor) == (27.0, 0.0):
                rec = sim.log.receptions()
    for rate in (18.0, 27.0):
        by_k = [losses[(rate, k)] for k in (0.0, 1.8, 2.6, 3.0)]
        assert by_k == sorted(by_k, reverse=True) and len(set(by_k)) == 4, (rate, by_k)
    for k_factor in (0.0, 1.8, 2.6, 3.0):
        assert losses[(27.0, k_factor)] > losses[(18.0, k_factor)]
    assert rec["distance_m"].max() > 100.0 and rec["distance_m"].min() < 20.0
    lost = np.isnan(rec["rx_time_s"])
    edges = np.array([0.0, 40.0, 80.0, 100.0, 200.0])
    per_bin = [
        lost[(rec["distance_m"] >= a) & (rec["distance_m"] < b)].mean()
        for a, b in itertools.pairwise(edges)
    ]
    assert per_bin == sorted(per_bin), per_bin


def test_emergency_stop_motion_at_system_level() -> None:
    sim = simulate("emergency_stop.toml", "awareness.enabled=false")
    cols = sim.samples.columns()
    leader, follower = (cols["vehicle"] == i for i in (0, 1))
    t, v = cols["time_s"], cols["speed_mps"]
    assert v.min() >= 0.0
    ped_s = sim.scenario.mobility.pedestrian.time_s
    after = t > ped_s
    stopped_leader = leader & after & (v < 0.01)
    stopped_follower = follower & after & (v < 0.01)
    assert stopped_leader.any() and stopped_follower.any()
    assert (leader & (t > t[stopped_leader].max()) & (v > 1.6)).any()  # resumes to cruise
    assert (follower & (t > t[stopped_follower].max()) & (v > 1.5)).any()
    lap_m = sim.world.track.length_m  # type: ignore[attr-defined]
    gap = (cols["arc_m"][leader] - cols["arc_m"][follower]) % lap_m - 2.5  # bumper to bumper
    assert gap.min() > 0.5
    samples_per_lap = lap_m / sim.scenario.mobility.leader.cruise_speed_mps * 10.0
    assert samples_per_lap == pytest.approx(800, rel=0.01)
    abnormal = cols["abnormal"]
    assert abnormal[leader].any() and abnormal[follower].any()
    assert t[leader & abnormal].min() >= ped_s


def test_ideal_radio_delivers_everything_after_airtime_and_propagation() -> None:
    sim = simulate("parked_pair.toml", "scenario.duration_s=10", "radio.ideal=true")
    rec = sim.log.receptions()
    assert rec["rx_time_s"].size == 2 * 100
    assert not np.isnan(rec["rx_time_s"]).any()
    delay = rec["rx_time_s"] - rec["created_s"]
    np.testing.assert_allclose(delay, airtime_s(74, 18.0) + 150.0 / C_MPS, rtol=0, atol=1e-12)
