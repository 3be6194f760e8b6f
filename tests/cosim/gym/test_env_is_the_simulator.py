"""The environment is the simulator: with "always observations" it reproduces ``cosim run``."""

from __future__ import annotations

from pathlib import Path

import pytest

from cosim.cli import main as cosim_main
from cosim.engine.completed import CompletedRun
from cosim.gym.env import AwarenessBudgetEnv
from cosim.gym.policies import AlwaysObservations
from cosim.outputs.results import build_summary, write_run

ROOT = Path(__file__).resolve().parents[3]
COMPARED = (
    "frames.csv",
    "transmissions.csv",
    "samples.csv",
    "awareness.csv",
    "roc.csv",
    "summary.json",
)


@pytest.mark.parametrize("seed", [3, 8])
def test_always_observations_gives_cosim_run_outputs(
    seed: int, model_cache: str, tmp_path: Path
) -> None:
    duration = "scenario.duration_s=8"
    scenario = ROOT / "scenarios" / "emergency_stop.toml"
    code = cosim_main(
        [
            "run",
            str(scenario),
            "--seed",
            str(seed),
            "--set",
            duration,
            "--set",
            model_cache,
            "--out",
            str(tmp_path / "cli"),
            "--no-progress",
        ]
    )
    assert code == 0
    env = AwarenessBudgetEnv(scenario, overrides=[duration, model_cache])
    policy = AlwaysObservations(env.action_space)
    obs, info = env.reset(seed=seed)
    assert info["seed"] == seed
    while not env.step(policy(obs))[3]:
        pass
    episode = env.episode
    assert episode is not None
    done = CompletedRun(episode.sim, episode.bank)
    (tmp_path / "gym").mkdir()
    write_run(done, tmp_path / "gym", build_summary(done), plots=False)
    for name in COMPARED:
        cli = (tmp_path / "cli" / name).read_bytes()
        assert (tmp_path / "gym" / name).read_bytes() == cli, name
    assert b'"seed": %d' % seed in (tmp_path / "gym" / "summary.json").read_bytes()
