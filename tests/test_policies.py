"""Policies, the benchmark and the training job, on a small replay dataset."""

import json

import gymnasium as gym
import numpy as np
import pytest

import nico_shake_env  # noqa: F401
from jobs.benchmark import THRESHOLDS
from jobs.benchmark import main as evaluate_main
from jobs.train import main as train_main
from nico_shake_env.record import record
from policies import (
    FixedPolicy,
    LearnedPolicy,
    RandomPolicy,
    ThresholdPolicy,
    VotePolicy,
    rollout,
    schedule,
)

CAPS = ("coins-2", "sand-2")  # an easy two-capsule setting


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("grid")
    record(out, protocol="grid", capsules=list(CAPS), shakes=18, handovers=4, seed=9, progress=False)  # 8 per movement
    return out


def _env(dataset, **kw):
    return gym.make("nico_shake_env:NicoShake-v0", backend="replay", dataset=str(dataset), capsules=CAPS, **kw)


def test_each_policy_runs_and_keeps_its_rule(dataset):
    env = _env(dataset)
    plan = schedule(CAPS, 3)
    assert plan == [("coins-2", 0), ("sand-2", 1), ("coins-2", 1000), ("sand-2", 1001), ("coins-2", 2000),
                    ("sand-2", 2001)]
    assert all(e.shakes == 3 for e in rollout(FixedPolicy(env, 3), env, plan))
    eager = rollout(ThresholdPolicy(env, 0.5), env, plan)
    careful = rollout(ThresholdPolicy(env, 0.9999), env, plan)
    assert sum(e.shakes for e in careful) > sum(e.shakes for e in eager)
    votes = rollout(VotePolicy(env), env, plan)
    assert all(e.shakes >= 3 for e in votes)
    randoms = rollout(RandomPolicy(env, seed=1), env, plan)
    assert len({e.shakes for e in randoms}) > 1
    assert [e.capsule for e in randoms] == [c for c, _ in plan]


def test_threshold_commits_as_soon_as_sure(dataset):
    env = _env(dataset)
    plan = schedule(CAPS, 2)
    sure = rollout(ThresholdPolicy(env, 0.0), env, plan)
    assert all(e.shakes == 1 for e in sure)  # any belief after one shake passes tau = 0


def test_benchmark_writes_the_fields_and_uses_one_schedule(dataset, tmp_path):
    result = evaluate_main(["--dataset", str(dataset), "--out", str(tmp_path), "--episodes-per-capsule", "2"])[0.0]
    saved = json.loads((tmp_path / "benchmark.json").read_text())
    assert saved["schedule"] == [list(p) for p in schedule(CAPS, 2)] == result["schedule"]
    for name, row in saved["policies"].items():
        assert {"kind", "accuracy", "accuracy_ci95", "weight_mae_g", "mean_shakes", "mean_seconds", "mean_return",
                "episodes"} <= row.keys(), name
        assert row["kind"] in ("fixed", "threshold", "vote", "random", "learned") and row["episodes"] == 4
        lo, hi = row["accuracy_ci95"]
        assert 0 <= lo <= row["accuracy"] <= hi <= 1
    assert {f"fixed-{n}" for n in range(1, 9)} <= saved["policies"].keys()
    assert (tmp_path / "benchmark.md").read_text().startswith("| policy |")
    assert (tmp_path / "tradeoff.png").stat().st_size > 0 and (tmp_path / "per_material.png").is_file()


def test_tiny_ppo_beats_random_and_is_benchmarked(dataset, tmp_path):
    model = train_main(["--dataset", str(dataset), "--timesteps", "3000", "--n-envs", "2", "--out", str(tmp_path),
                        "--eval-freq", "1500", "--no-progress",
                        "--env-kwargs", f"capsules={list(CAPS)!r}", "shake_budget=6", "cost_per_second=0.05"])
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["algo"] == "ppo" and config["timesteps"] == 3000 and config["env_kwargs"]["capsules"] == list(CAPS)
    assert (tmp_path / "learning_curve.png").is_file() and list((tmp_path / "tb").iterdir())
    env = _env(dataset, shake_budget=6, cost_per_second=0.05)  # the setting it trained in
    plan = schedule(CAPS, 10, seed=500)
    learned = np.mean([e.ret for e in rollout(LearnedPolicy(model), env, plan)])
    randoms = np.mean([e.ret for e in rollout(RandomPolicy(env, seed=0), env, plan)])
    assert learned > randoms
    result = evaluate_main(["--dataset", str(dataset), "--model", str(model), "--out", str(tmp_path / "bench"),
                            "--episodes-per-capsule", "2"])[0.0]
    assert result["policies"]["learned"]["kind"] == "learned" and "on_or_above_threshold_curve" in result["verdict"]
    fixed = sorted(int(name.split("-")[1]) for name in result["policies"] if name.startswith("fixed-"))
    assert fixed == list(range(1, 7))  # the benchmark plays by the agent's rules: its shake budget of 6
    assert result["env_kwargs"]["shake_budget"] == 6
    assert result["plotted"] == ["fixed-1", "fixed-6", f"threshold-{max(THRESHOLDS):g}", "vote-3", "learned"]
    assert (tmp_path / "bench" / "learned_actions.png").is_file()


def test_benchmark_refuses_data_that_would_repeat_clips(tmp_path):
    record(tmp_path / "thin", protocol="grid", capsules=["coins-2"], shakes=18, handovers=1, seed=9, progress=False)
    with pytest.raises(SystemExit, match="only 2 clips of some capsule's movement, fewer than the shake budget"):
        evaluate_main(["--dataset", str(tmp_path / "thin"), "--out", str(tmp_path / "b")])


def test_normalized_training_saves_its_statistics_and_the_policy_applies_them(dataset, tmp_path):
    model = train_main(["--dataset", str(dataset), "--timesteps", "256", "--n-envs", "1", "--out", str(tmp_path),
                        "--eval-freq", "256", "--no-progress", "--env-kwargs", f"capsules={list(CAPS)!r}",
                        "--hyperparams", "normalize=True", "n_steps=128", "batch_size=64"])
    assert (tmp_path / "vecnormalize.pkl").is_file()
    policy = LearnedPolicy(model)
    env = _env(dataset)
    obs, info = env.reset(seed=0)
    normalized = policy._normalize.normalize_obs(obs)
    assert not np.allclose(normalized, obs)  # the statistics moved the observation
    expected, _ = policy.model.predict(normalized, deterministic=True)
    assert policy._normalize is not None and policy.act(obs, info) == int(expected)
    with pytest.raises(ValueError, match="trained with action_space"):
        policy.check_spaces(_env(dataset, counts=(1,)))
    with pytest.raises(ValueError, match=r"\['n_stepz'\] are not arguments of ppo"):
        train_main(["--dataset", str(dataset), "--out", str(tmp_path / "x"), "--hyperparams", "n_stepz=3"])


def test_the_robot_trains_as_one_env(tmp_path):
    with pytest.raises(ValueError, match="the real robot is one env"):
        train_main(["--backend", "nico", "--n-envs", "2", "--out", str(tmp_path)])


def test_missing_model_says_how_to_train(tmp_path):
    with pytest.raises(FileNotFoundError, match="train_agent.py"):
        LearnedPolicy(tmp_path / "nope.zip")
