"""The leaderboard: every baseline's episodes on the canonical benchmark as committed, a short real run of the
sweep, the page from its files, and a user's own policy scored in the same format."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from nico_shake_env.jobs import leaderboard
from nico_shake_env.jobs.leaderboard import RESULTS, baselines, leaderboard_rows
from nico_shake_env.jobs.leaderboard import main as leaderboard_main

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / RESULTS / "NicoShake-v1" / "baselines.json"
FLIPS = 0.005  # of a row's episodes may differ from the committed file (float32 beliefs crossing a threshold)
ROW_KEYS = {"task", "policy", "algo", "kind", "seeds", "n_timesteps", "mean_return", "mean_return_ci95", "iqm_return",
            "iqm_return_ci95", "accuracy", "accuracy_ci95", "mean_shakes", "mean_seconds", "episodes", "chosen_rule",
            "vs_rule", "return_diff", "return_diff_ci95", "return_terms", "benchmark", "benchmark_manifest_sha256"}


def _differing(mine: dict, theirs: dict) -> int:
    """Episodes whose return, success or shakes differ."""
    return sum(abs(a - b) > 1e-5 or c != d or s != t for a, b, c, d, s, t in zip(
        mine["ret"], theirs["ret"], mine["correct"], theirs["correct"], mine["shakes"], theirs["shakes"], strict=True))


@pytest.mark.parametrize("task", ["NicoShake-v1", "NicoShakeHurried-v0", "NicoShakeNoisyRoom-v0"])
def test_every_baseline_plays_the_committed_episodes_of_the_canonical_benchmark(task):
    committed = json.loads((ROOT / RESULTS / task / "baselines.json").read_text())
    now = baselines(task)
    assert now["chosen_rule"] == committed["chosen_rule"] and now["plan"] == committed["plan"]
    assert now["cost_per_second"] == committed["cost_per_second"]  # the costs each episode's seed draws
    for key in ("room_level_dbfs", "noise_gain"):  # the rooms each hand-over was recorded in
        assert now.get(key) == committed.get(key)
    assert now["benchmark_manifest_sha256"] == committed["benchmark_manifest_sha256"]
    assert set(now["policies"]) == set(committed["policies"])
    flips = {name: _differing(p, committed["policies"][name]) for name, p in now["policies"].items()}
    print(f"episodes that differ from {COMMITTED.name}: {sum(flips.values())} of "
          f"{len(flips) * len(now['plan'])}; by row: { {n: f for n, f in flips.items() if f} }")
    limit = FLIPS * len(now["plan"])
    assert all(f <= limit for f in flips.values()), {n: f for n, f in flips.items() if f > limit}


def test_the_committed_page_is_what_the_committed_files_make():
    rows = leaderboard_rows(ROOT / RESULTS)
    committed = json.loads((ROOT / RESULTS.with_suffix(".json")).read_text())
    assert [r["policy"] for r in rows] == [r["policy"] for r in committed]
    for mine, theirs in zip(rows, committed, strict=True):
        assert set(mine) == ROW_KEYS
        assert {k: v for k, v in mine.items() if not isinstance(v, float | list)} == \
               {k: v for k, v in theirs.items() if not isinstance(v, float | list)}
        assert mine["mean_return"] == pytest.approx(theirs["mean_return"], abs=1e-9)
        assert sum(mine["return_terms"].values()) == pytest.approx(mine["mean_return"], abs=1e-9)
    for task in {r["task"] for r in rows}:
        assert sum(r["chosen_rule"] for r in rows if r["task"] == task) == 1


@pytest.fixture
def results(tmp_path, monkeypatch):
    """A results folder holding the committed baselines alone; the job runs in ``tmp_path``."""
    folder = tmp_path / "results" / "leaderboard"
    (folder / "NicoShake-v1").mkdir(parents=True)
    shutil.copy(COMMITTED, folder / "NicoShake-v1")
    monkeypatch.chdir(ROOT)  # the hyperparameter files are read from where the job runs
    return folder


def test_a_short_leaderboard_sweep_trains_plays_resumes_and_makes_its_page(results, tmp_path, capsys):
    runs = tmp_path / "runs"
    argv = ["--results", str(results), "train", "--algos", "ppo,dqn", "--seeds", "2", "--timesteps", "300",
            "--workers", "2", "--runs", str(runs)]
    written = leaderboard_main(argv)
    assert [p.relative_to(results).as_posix() for p in written] == [
        "NicoShake-v1/ppo/seed100.json", "NicoShake-v1/ppo/seed101.json",
        "NicoShake-v1/dqn/seed100.json", "NicoShake-v1/dqn/seed101.json"]
    seed = json.loads(written[0].read_text())
    assert seed["n_timesteps"] == 300 and seed["algo"] == "PPO" and len(seed["episodes"]["ret"]) == 960
    assert leaderboard_main(argv) == []  # every file there: nothing trained again
    rows = leaderboard_main(["--results", str(results), "page"])
    by_name = {r["policy"]: r for r in rows}
    rule = next(r for r in rows if r["chosen_rule"])
    ppo = by_name["ppo"]
    assert set(ppo) == ROW_KEYS and ppo["seeds"] == 2 and ppo["vs_rule"] == rule["policy"]
    ret = np.mean([json.loads(p.read_text())["episodes"]["ret"] for p in written[:2]])
    assert ppo["mean_return"] == pytest.approx(ret)
    assert ppo["return_diff"] == pytest.approx(ret - rule["mean_return"])
    assert ppo["return_diff_ci95"][0] <= ppo["return_diff"] <= ppo["return_diff_ci95"][1]
    assert by_name["fill-oracle"]["kind"] == "oracle"
    page = (results.parent / "leaderboard.md").read_text()
    assert "| ppo | PPO | 2 | 300 |" in page and (results.parent / "leaderboard_pareto.png").stat().st_size > 0
    capsys.readouterr()
    mine = leaderboard_main(["--results", str(results), "score", "--model", str(runs / "NicoShake-v1" / "ppo" /
                                                                                 "seed100" / "model.zip")])
    assert set(mine) == ROW_KEYS and mine["algo"] == "PPO"
    assert mine["mean_return"] == pytest.approx(np.mean(seed["episodes"]["ret"]))  # the same agent, the same score


def test_a_users_class_with_reset_and_act_gets_a_row(results, tmp_path, monkeypatch):
    (tmp_path / "my_policies.py").write_text(
        "class ShakeTwice:\n"
        "    def __init__(self, env):\n        self.shaken = 0\n"
        "    def reset(self):\n        self.shaken = 0\n"
        "    def act(self, obs, info):\n        self.shaken += 1\n        return 1 if self.shaken <= 2 else 0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    row = leaderboard.score(policy="my_policies:ShakeTwice", results=results)
    fixed = next(r for r in leaderboard_rows(results) if r["policy"] == "fixed-2@0deg-0.75Hz")
    assert row["policy"] == "ShakeTwice" and row["mean_shakes"] == 2
    assert row["mean_return"] == pytest.approx(fixed["mean_return"])  # action 1 is 0 deg, 0.75 Hz: fixed-2's


def test_a_users_policy_sees_what_the_robot_knows_not_the_answer(results, tmp_path, monkeypatch):
    (tmp_path / "cheats.py").write_text(
        "class ReadsTheAnswer:\n"
        "    def reset(self):\n        pass\n"
        "    def act(self, obs, info):\n        return 0 if info['material'] else 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ValueError, match="cheats:ReadsTheAnswer: info\\['material'\\]: not what the robot knows"):
        leaderboard.score(policy="cheats:ReadsTheAnswer", results=results)
