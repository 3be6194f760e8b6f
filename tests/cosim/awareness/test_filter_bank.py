"""Every vehicle's filters see exactly what the radio delivered, when it delivered it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from awareness_paths import EMERGENCY, SHORT

from cosim.api import load_scenario
from cosim.awareness.bank import ABNORMALITY_PAYLOAD_BYTES
from cosim.awareness.views import ViewSource
from cosim.engine.completed import CompletedRun
from cosim.run import simulate

LEADER, FOLLOWER = 0, 1


def run(model_dir: Path, *overrides: str) -> CompletedRun:
    scenario = load_scenario(EMERGENCY, [*SHORT, f"awareness.model_dir={model_dir}", *overrides])
    return simulate(scenario)


def theta_by_step(done: CompletedRun, observer: int, observed: int) -> dict[int, float]:
    assert done.bank is not None
    v = done.bank.views.columns()
    rows = (v["observer"] == observer) & (v["observed"] == observed) & np.isfinite(v["theta"])
    return dict(zip(v["step"][rows].tolist(), v["theta"][rows].tolist(), strict=True))


def detection(done: CompletedRun, observer: str, observed: str) -> dict[str, object]:
    assert done.bank is not None
    metrics, _ = done.bank.evaluate()
    return next(m for m in metrics if (m["observer"], m["observed"]) == (observer, observed))


def test_ideal_channel_view_equals_the_leaders_own(model_dir: Path) -> None:
    done = run(model_dir, "radio.ideal=true")
    own = theta_by_step(done, LEADER, LEADER)
    seen = theta_by_step(done, FOLLOWER, LEADER)
    assert len(own) >= 590
    assert seen == own  # same samples, same rng stream, exactly the same numbers
    seen_auc = detection(done, "follower", "leader")["auc"]
    assert seen_auc == detection(done, "leader", "leader")["auc"]


def test_total_loss_means_predict_only(model_dir: Path) -> None:
    done = run(model_dir, "radio.tx_power_dbm=-30")  # ~ -96 dBm at 8 m: nothing decodes
    rec = done.sim.log.receptions()
    assert rec["rx_time_s"].size > 0 and np.isnan(rec["rx_time_s"]).all()
    assert theta_by_step(done, FOLLOWER, LEADER) == {}
    assert done.bank is not None
    v = done.bank.views.columns()
    assert not ((v["observer"] == FOLLOWER) & (v["observed"] == LEADER)).any()
    seen = detection(done, "follower", "leader")
    own = detection(done, "leader", "leader")
    assert seen["evidence_ratio"] == 0.0
    assert seen["auc"] == 0.5  # a constant score: chance
    assert isinstance(own["auc"], float) and own["auc"] > 0.8


def test_lost_frames_are_never_seen_and_late_ones_arrive_late(model_dir: Path) -> None:
    done = run(model_dir, "radio.tx_power_dbm=3", "channel.k_factor=0")
    rec = done.sim.log.receptions()
    from_leader = (rec["sender"] == LEADER) & (rec["receiver"] == FOLLOWER)
    delivered = from_leader & ~np.isnan(rec["rx_time_s"])
    assert 0.02 < 1 - delivered.sum() / from_leader.sum() < 0.5  # some, not all, lost
    seen = theta_by_step(done, FOLLOWER, LEADER)
    samples = done.sim.samples.columns()
    leader_k = samples["k"][samples["vehicle"] == LEADER]
    leader_t = samples["time_s"][samples["vehicle"] == LEADER]
    # the frame ids map to sample indices in order: the k-th frame of the leader carries sample k
    sent_k = {t: k for t, k in zip(leader_t.tolist(), leader_k.tolist(), strict=True)}
    got = {sent_k[t] for t in rec["created_s"][delivered].tolist()}
    assert set(seen) <= got and len(got - set(seen)) <= 1  # the first one initialises (no θ)
    assert done.bank is not None
    v = done.bank.views.columns()
    rows = (v["observer"] == FOLLOWER) & (v["observed"] == LEADER) & np.isfinite(v["theta"])
    created, arrived = rec["created_s"][delivered].tolist(), rec["rx_time_s"][delivered].tolist()
    arrival = dict(zip(created, arrived, strict=True))
    k_to_t = {k: t for t, k in sent_k.items()}
    for k, t in zip(v["step"][rows].tolist(), v["time_s"][rows].tolist(), strict=True):
        assert t == arrival[k_to_t[k]]  # computed at the frame's arrival time, not before


def test_abnormality_sharing_adopts_the_senders_theta(model_dir: Path) -> None:
    done = run(
        model_dir, "awareness.share=abnormality", "radio.tx_power_dbm=3", "channel.k_factor=0"
    )
    assert done.bank is not None
    v = done.bank.views.columns()
    own = theta_by_step(done, LEADER, LEADER)
    adopted = (v["observer"] == FOLLOWER) & (v["observed"] == LEADER)
    assert (v["source"][adopted] == ViewSource.ADOPTED).all()
    rec = done.sim.log.receptions()
    from_leader = (rec["sender"] == LEADER) & (rec["receiver"] == FOLLOWER)
    delivered = from_leader & ~np.isnan(rec["rx_time_s"])
    assert adopted.sum() == delivered.sum() < from_leader.sum()  # missing where lost
    for k, theta in zip(v["step"][adopted].tolist(), v["theta"][adopted].tolist(), strict=True):
        if k == 0:
            assert np.isnan(theta)  # the sender's filter initialises on its first sample
        else:
            assert theta == own[k]
    # delayed by the link: adoption time = sample time + access + airtime + d/c of that frame
    delays = np.sort(rec["rx_time_s"][delivered] - rec["created_s"][delivered])
    samples = done.sim.samples.columns()
    is_leader = samples["vehicle"] == LEADER
    t_sample = dict(
        zip(samples["k"][is_leader].tolist(), samples["time_s"][is_leader].tolist(), strict=True)
    )
    steps, times = v["step"][adopted].tolist(), v["time_s"][adopted].tolist()
    lag = np.sort([t - t_sample[k] for k, t in zip(steps, times, strict=True)])
    np.testing.assert_allclose(lag, delays, rtol=0, atol=1e-12)
    sizes = done.sim.log.frames()["size_bytes"]
    header = done.sim.scenario.traffic.header_bytes
    assert set(sizes.tolist()) == {header + ABNORMALITY_PAYLOAD_BYTES}


def test_adaptive_switches_with_the_link(model_dir: Path) -> None:
    good = run(model_dir, "awareness.share=adaptive")
    assert good.bank is not None and good.bank.sent_kinds["abnormality"] == 0
    bad = run(model_dir, "awareness.share=adaptive", "radio.tx_power_dbm=-2", "channel.k_factor=0")
    assert bad.bank is not None
    kinds = bad.bank.sent_kinds
    assert kinds["abnormality"] > kinds["observations"] > 0
    sizes = set(bad.sim.log.frames()["size_bytes"].tolist())
    header = bad.sim.scenario.traffic.header_bytes
    assert sizes == {header + 12, header + ABNORMALITY_PAYLOAD_BYTES}
    dead = run(model_dir, "awareness.share=adaptive", "radio.tx_power_dbm=-30")
    assert dead.bank is not None
    kinds = dead.bank.sent_kinds
    probes = 2 * (600 // dead.sim.scenario.awareness.adaptive_probe_every)
    assert kinds["observations"] <= probes + 2  # only the probes (and the first frames)
    assert kinds["abnormality"] >= 1200 - probes - 2
