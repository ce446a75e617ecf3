"""Policies, the benchmark and the training job, on small replay datasets."""

import json

import gymnasium as gym
import numpy as np
import pytest

import nico_shake_env  # noqa: F401
from nico_shake_env import MATERIALS, ShakeCommand
from nico_shake_env.evaluation.analyses import bin_of, choose_bins, fill_oracle, movement_headroom, paired
from nico_shake_env.evaluation.baselines import LOG_RATIOS, THRESHOLDS
from nico_shake_env.evaluation.benchmark import main as evaluate_main
from nico_shake_env.jobs.train import main as train_main
from nico_shake_env.record import record
from nico_shake_env.stats import group_bootstrap, iqm, paired_bootstrap, seed_summary, seeds_and_grasps_bootstrap
from policies import (
    ConditionRulePolicy,
    Episode,
    FillRulePolicy,
    FixedPolicy,
    InfoGainPolicy,
    LearnedPolicy,
    RandomPolicy,
    RoundsPolicy,
    SprtPolicy,
    ThresholdPolicy,
    VotePolicy,
    rollout,
    schedule,
)

CAPS = ("coins-2", "sand-2")  # an easy two-capsule setting
BUDGET = 4  # the tests' shake budget: the datasets hold 4 clips of every movement per hand-over


def _record(out, seed):
    record(out, protocol="grid", capsules=list(CAPS), shakes=36, handovers=2, seed=seed, progress=False)
    return out


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return _record(tmp_path_factory.mktemp("bench"), 9)


@pytest.fixture(scope="module")
def agent_data(tmp_path_factory):
    return _record(tmp_path_factory.mktemp("agent"), 8)


def _env(dataset, **kw):
    kw.setdefault("shake_budget", BUDGET)
    return gym.make("nico_shake_env:NicoShake-v1", backend="replay", dataset=str(dataset), capsules=CAPS, **kw)


def _plan(env, k):
    return schedule(env.unwrapped.capsule_ids, k, handovers=env.unwrapped.backend.handovers)


def test_each_policy_runs_and_keeps_its_rule(dataset):
    env = _env(dataset)
    plan = _plan(env, 2)
    assert [(c, h) for c, h, _ in plan] == [("coins-2", 0), ("coins-2", 1), ("sand-2", 0), ("sand-2", 1)] * 2
    assert len({seed for _, _, seed in plan}) == len(plan)
    fixed = rollout(FixedPolicy(env, 3, ShakeCommand(45, 1.5)), env, plan)
    assert all(e.shakes == 3 and e.commands == ((45.0, 1.5, 1),) * 3 for e in fixed)
    assert [(e.capsule, e.handover) for e in fixed] == [(c, h) for c, h, _ in plan]
    assert FixedPolicy(env, 3, ShakeCommand(45, 1.5)).name == "fixed-3@45deg-1.5Hz"
    eager = rollout(ThresholdPolicy(env, 0.5), env, plan)
    careful = rollout(ThresholdPolicy(env, 0.9999), env, plan)
    assert sum(e.shakes for e in careful) > sum(e.shakes for e in eager)
    votes = rollout(VotePolicy(env), env, plan)
    assert all(e.shakes >= 3 for e in votes)
    randoms = rollout(RandomPolicy(env, seed=1), env, plan)
    assert len({e.shakes for e in randoms}) > 1


def test_threshold_commits_as_soon_as_sure(dataset):
    env = _env(dataset)
    sure = rollout(ThresholdPolicy(env, 0.0), env, _plan(env, 1))
    assert all(e.shakes == 1 for e in sure)  # any belief after one shake passes tau = 0


def test_information_gain_shakes_where_the_model_tells_most_and_stops_when_sure(dataset):
    env = _env(dataset)
    k = len(MATERIALS)
    coins, sand = MATERIALS.index("coins"), MATERIALS.index("sand")
    telling, mute = np.eye(k) * 0.9 + 0.1 / k, np.full((k, k), 1.0 / k)  # one movement separates, one says nothing
    policy = InfoGainPolicy(env, {(0.0, 1.0): mute, (90.0, 0.75): telling})
    torn = np.zeros(k)
    torn[[coins, sand]] = 0.5
    best, gain, value = policy.choose(torn, 0.05)
    assert policy.moves[best] == (90.0, 0.75) and gain > 0.5 and value > 0
    assert policy.act(None, {"probs": torn, "cost_per_second": 0.05}) == 1 + env.unwrapped.commands.index(
        ShakeCommand(90.0, 0.75, 1))
    sure = np.zeros(k)
    sure[coins] = 1.0
    assert policy.act(None, {"probs": sure, "cost_per_second": 0.05}) == 0  # nothing left to learn: commit
    assert policy.act(None, {"probs": torn, "cost_per_second": 5.0}) == 0  # the answer is worth less than the shake


def test_paired_bootstrap_recovers_a_known_difference():
    rng = np.random.default_rng(0)
    capsules = [f"c{i}" for i in range(30)]
    groups = [(c, h) for c in capsules for h in range(3) for _ in range(4)]
    strata = [g[0] for g in groups]
    shared = {g: rng.normal(0, 0.3) for g in set(groups)}  # what a hand-over's clips do to both policies alike
    base = np.array([shared[g] + rng.normal(0, 0.2) for g in groups])
    for true in (0.1, 0.0):
        diff = base + true + rng.normal(0, 0.05, len(groups)) - base
        mean, (lo, hi) = paired_bootstrap(diff, groups, strata)
        assert lo < true < hi and abs(mean - true) < 0.02
        assert (lo > 0) == (true > 0)
    with pytest.raises(ValueError, match="two strata"):
        paired_bootstrap([0.0, 1.0], ["g", "g"], ["a", "b"])
    assert iqm([0, 1, 2, 3, 100, 4, 5, 6]) == pytest.approx(3.5)
    summary = seed_summary([0.4, 0.5, 0.45, 0.42, 0.48])
    assert summary["mean_ci95"][0] <= summary["mean"] <= summary["mean_ci95"][1] and summary["n"] == 5


def test_the_hand_over_bootstrap_has_the_unbiased_variance_of_a_mean_with_two_hand_overs_a_capsule():
    # Drawing 2 of 2 hand-overs would give half of it: intervals 29 % too narrow on the main job's benchmark.
    rng = np.random.default_rng(1)
    values = rng.normal(0.0, 1.0, (30, 2)) + rng.normal(0.0, 3.0, (30, 1))  # capsules x hand-overs, one record each
    groups = [(c, h) for c in range(30) for h in range(2)]
    means = group_bootstrap(values.ravel(), groups, [c for c, _ in groups], rng, resamples=40_000)[:, 0]
    unbiased = np.sum((values[:, 0] - values[:, 1]) ** 2) / 60**2  # sum over strata of (1/30)^2 s_h^2 / 2
    assert np.var(means) == pytest.approx(unbiased, rel=0.05)
    assert np.mean(means) == pytest.approx(values.mean(), abs=0.01)


def test_a_sweeps_interval_resamples_training_seeds_and_grasps():
    rng = np.random.default_rng(2)
    groups = [(d, c, h) for d in range(2) for c in range(30) for h in range(4) for _ in range(2)]  # 2 episodes each
    strata = [g[:2] for g in groups]
    grasp = {g: rng.normal(0.0, 0.3) for g in set(groups)}
    diffs = 0.05 + np.array([[grasp[g] + rng.normal(0.0, 0.1) for g in groups] for _ in range(5)])
    seed_effects = np.array([[-0.1], [-0.05], [0.0], [0.05], [0.1]])
    mean, grasps_only = paired_bootstrap(diffs.mean(axis=0), groups, strata)
    same, (lo, hi) = seeds_and_grasps_bootstrap(diffs, groups, strata)
    assert same == pytest.approx(mean) and grasps_only[0] < lo + 0.01 and hi - 0.01 < grasps_only[1]  # no seed effects
    mean, (lo, hi) = seeds_and_grasps_bootstrap(diffs + seed_effects, groups, strata)
    assert lo < 0.05 < hi
    assert hi - lo > 1.5 * (grasps_only[1] - grasps_only[0])  # the training seeds' spread is in it


def test_movement_headroom_is_the_gap_to_shaking_each_material_at_its_own_best_movement():
    def row(kind, sand, sugar):
        return {"kind": kind, "per_material_accuracy": {"sand": sand, "sugar": sugar}}

    rows = {"fixed-1@0deg-1Hz": row("fixed", 0.8, 0.2), "fixed-1@90deg-1Hz": row("fixed", 0.4, 0.8),
            "fixed-2@0deg-1Hz": row("fixed", 0.9, 0.5), "threshold-0.9@0deg-1Hz": row("threshold", 1.0, 1.0)}
    head = movement_headroom(rows)
    assert list(head) == ["1", "2"]  # only the fixed rules, by shake count
    assert head["1"] == pytest.approx({"best_movement": 0.6, "material_oracle": 0.8, "gap": 0.2})
    assert head["2"]["gap"] == 0  # one movement: nothing to choose


def test_the_fill_oracle_plays_each_material_with_the_rule_chosen_for_it_on_the_agents_data():
    def episodes(returns):  # one episode each of coins-1 and sand-1, with these returns
        return [Episode(f"{m}-1", 0, 0, m, m, True, 1.0, 1.0, 1, 1.0, r, (), 0.05)
                for m, r in zip(("coins", "sand"), returns, strict=True)]

    runs = {"a": episodes([0.9, 0.1]), "b": episodes([0.5, 0.7]), "learned": episodes([0.8, 0.6]),
            "fill-rules": episodes([0.9, 0.3])}
    chosen = {"name": "a", "by_material": {"coins": "a", "sand": "b"}}  # as choose_rules picks them
    head = fill_oracle(runs, chosen)
    assert head == pytest.approx({"best_rule": 0.5, "fill_oracle": 0.8, "gap": 0.3, "learned": 0.7,
                                  "fill-rules": 0.6})  # the rule per fill heard beside it
    assert "learned" not in fill_oracle({k: v for k, v in runs.items() if k != "learned"}, chosen)


def test_the_rule_per_fill_opens_with_one_rule_then_keeps_to_the_rule_of_the_fill_its_first_shake_names():
    class Rule:  # shakes with its action until the shake count reaches its length, then commits
        def __init__(self, action, length):
            self.action, self.length, self.resets = action, length, 0

        def reset(self):
            self.resets += 1

        def act(self, obs, info):
            return 0 if info["shakes"] >= self.length else self.action

    opening, coins, sand = Rule(5, 1), Rule(7, 2), Rule(9, 3)
    policy = FillRulePolicy(opening, {"coins": coins, "sand": sand})
    heard = [{"shakes": 0, "predicted_material": "coins"}, {"shakes": 1, "predicted_material": "sand"},
             {"shakes": 2, "predicted_material": "coins"}, {"shakes": 3, "predicted_material": "coins"}]
    assert [policy.act(None, i) for i in heard] == [5, 9, 9, 0]  # sand's rule after the first shake, to its end
    policy.reset()
    assert {opening.resets, coins.resets, sand.resets} == {2}  # every rule starts again with the episode
    assert [policy.act(None, i) for i in ({"shakes": 0}, {"shakes": 1, "predicted_material": "coins"})] == [5, 7]
    policy.reset()  # a fill it has no rule for: the opening rule goes on, and commits after its one shake
    assert [policy.act(None, i) for i in ({"shakes": 0}, {"shakes": 1, "predicted_material": "rice"})] == [5, 0]


def test_the_ratio_stop_and_nicos_rounds_commit_on_the_evidence_they_are_given(dataset):
    env = _env(dataset)
    sprt, rounds = SprtPolicy(env, np.log(4.0)), RoundsPolicy(env)
    shake = sprt._action
    assert sprt.name == "sprt-1.38629@0deg-1Hz" and rounds.name == "rounds-3x50@0deg-1Hz"
    k = len(MATERIALS)
    p = np.full(k, 0.1 / (k - 2))
    p[:2] = [0.6, 0.3]  # top twice the second: log ratio 0.69
    assert sprt.act(None, {"shakes": 0, "probs": p}) == shake
    assert sprt.act(None, {"shakes": 1, "probs": p}) == shake
    p[:2] = [0.8, 0.1]  # eight times
    assert sprt.act(None, {"shakes": 1, "probs": p}) == 0

    def heard(n, named, top=0.5, second=0.4):  # the info after shake n, which heard alone names material `named`
        alone = np.full(k, -10.0)
        alone[named] = -0.01
        probs = np.full(k, (1 - top - second) / (k - 2))
        probs[:2] = [top, second]
        return {"shakes": n, "probs": probs, "shake_log_probs": alone}

    rounds.reset()  # a round's shakes disagree and the belief is torn: another round; then they agree: commit
    assert [rounds.act(None, heard(n, m)) for n, m in enumerate((0, 0, 1, 2, 2, 2))] == [shake] * 6
    assert rounds.act(None, heard(6, 2)) == 0
    rounds.reset()  # they disagree but the belief's top is 50 times its second
    assert [rounds.act(None, heard(n, n, top=0.98, second=0.0196)) for n in range(3)] == [shake] * 3
    assert rounds.act(None, heard(3, 0, top=0.98, second=0.0196)) == 0


def test_the_rule_per_condition_plays_the_rule_of_the_episodes_bin():
    class Rule:
        def __init__(self, action):
            self.action = action

        def reset(self):
            pass

        def act(self, obs, info):
            return self.action

    policy = ConditionRulePolicy("cost_per_second", [0.03, 0.08], [Rule(1), Rule(2), Rule(3)])
    assert policy.name == "cost_per_second-rules-3"
    for cost, action in ((0.01, 1), (0.03, 2), (0.05, 2), (0.1, 3)):
        policy.reset()
        assert policy.act(None, {"cost_per_second": cost}) == action
        assert policy.act(None, {"cost_per_second": 0.01}) == action  # chosen at the episode's start
    with pytest.raises(ValueError, match="cut 3 bins, not 2"):
        ConditionRulePolicy("cost_per_second", [0.03, 0.08], [Rule(1), Rule(2)])


def test_rules_per_cost_bin_are_chosen_at_each_bins_cost_and_counted_on_validation(dataset):
    env = gym.make("nico_shake_env:NicoShakeHurried-v0", backend="replay", dataset=str(dataset), capsules=CAPS)
    rng = np.random.default_rng(0)

    def runs(n):  # a long rule, more often right but slow, and a short one; the costs drawn as the env draws them
        costs = 0.05 * 10 ** rng.uniform(-0.5, 0.5, n)
        long = [Episode("coins-2", 0, i, "coins", "coins", True, 1, 1, 4, 4.0, 1.0 - 4.0 * c, (), c)
                for i, c in enumerate(costs)]
        short = [Episode("coins-2", 0, i, "coins", "coins", True, 1, 1, 1, 1.0, 0.8 - 1.0 * c, (), c)
                 for i, c in enumerate(costs)]
        return {"long": long, "short": short}

    chosen = choose_bins(env, runs(40), runs(400))
    # the long rule pays at a cost below 0.2 / 3 = 0.067 per second, the short one above: two bins tell them apart
    assert chosen["key"] == "cost_per_second" and chosen["bins"] >= 2
    assert chosen["by_bin"][0] == "long" and chosen["by_bin"][-1] == "short"
    assert set(chosen["validation_return"]) == {"1", "2", "4", "8", "16"}
    values = chosen["validation_return"]
    assert values["2"] > values["1"]
    n = chosen["bins"]
    assert abs(values[str(2 * n)] - values[str(n)]) < 0.005  # halving the bins changes the return by less
    env.close()


def test_rules_per_room_bin_are_chosen_on_each_bins_rooms_and_the_noise_oracle_on_the_true_gain():
    env = gym.make("nico_shake_env:NicoShakeNoisyRoom-v0", backend="replay")  # its canonical data
    rng = np.random.default_rng(0)

    def runs(n):  # one shake is right in a quiet room, wrong in a loud one; four shakes are often right in any
        gains = rng.uniform(0.0, 0.2, n)
        levels = 20 * np.log10(gains) - 20 + rng.normal(0.0, 1.0, n)  # heard with an error
        return {name: [Episode("coins-2", 0, i, "coins", "coins", True, 1, 1, 1, 1.0, ret(g), (), 0.05, g, level)
                       for i, (g, level) in enumerate(zip(gains, levels, strict=True))]
                for name, ret in (("long", lambda g: 0.6), ("short", lambda g: 0.9 if g < 0.1 else 0.0))}

    agent = runs(80)
    chosen = choose_bins(env, agent, runs(400))
    assert chosen["key"] == "room_level_dbfs" and chosen["bins"] >= 2
    assert chosen["by_bin"][0] == "short" and chosen["by_bin"][-1] == "long"
    values = chosen["validation_return"]
    assert max(values.values()) > values["1"] + 0.1  # a rule that hears the room beats one that does not
    levels = [e.room_level_dbfs for e in agent["long"]]
    counts = np.bincount(bin_of(levels, chosen["edges"]), minlength=chosen["bins"])
    assert counts.max() - counts.min() <= 1  # the bins hold as many of the agent data's rooms
    truth = chosen["truth"]  # the noise oracle's: the same number of bins of the gain, per material
    assert truth["key"] == "noise_gain" and len(truth["edges"]) == chosen["bins"] - 1
    assert truth["by_material_bin"]["coins"][0] == "short" and truth["by_material_bin"]["coins"][-1] == "long"
    env.close()


def test_paired_refuses_policies_that_played_other_episodes():
    def episode(seed):
        return Episode("coins-2", 0, seed, "coins", "coins", True, 1.0, 1.0, 1, 1.0, 0.5, (), 0.05)

    with pytest.raises(ValueError, match="did not play the same episodes"):
        paired({"learned": [episode(0)], "fixed-1@0deg-1Hz": [episode(1)]})


def test_no_benchmark_clip_is_in_the_agent_or_the_core_data(tmp_path):
    from nico_shake_env.dataset import open_dataset
    from nico_shake_env.jobs.data import SENSING_DATA_SEED, TASKS

    seeds = {"sensing": {SENSING_DATA_SEED}}  # every task's splits (the noisy rooms' cores are trained on seed 1 too)
    for task in TASKS.values():
        for name, split in task.splits.items():
            seeds.setdefault(name, set()).update(p.seed for p in split.parts)
    every = [seed for of in seeds.values() for seed in of]
    assert len(every) == len(set(every))  # no two kinds of split share a recording seed
    clips = {}
    for name, of in seeds.items():
        clips[name] = set()
        for seed in of:
            record(tmp_path / f"{name}-{seed}", protocol="grid", capsules=["rice-1"], shakes=2, handovers=1,
                   seed=seed, progress=False)
            clips[name] |= {r.sha256 for r in open_dataset(tmp_path / f"{name}-{seed}").rows}
    assert not clips["benchmark"] & (clips["agent-train"] | clips["validation"] | clips["sensing"])
    assert not clips["validation"] & (clips["agent-train"] | clips["sensing"])
    with pytest.raises(ValueError, match="the agent's training data"):
        evaluate_main(["--dataset", str(tmp_path / "agent-train-22"), "--agent-data", str(tmp_path / "agent-train-22"),
                       "--out", str(tmp_path / "b"), "--env-kwargs", "shake_budget=1", "angles=(0,)",
                       "frequencies=(0.75,)", "counts=(1,)"])


def test_benchmark_writes_the_fields_and_plays_every_policy_on_the_same_episodes(dataset, agent_data, tmp_path):
    result = evaluate_main(["--dataset", str(dataset), "--agent-data", str(agent_data), "--out", str(tmp_path),
                            "--episodes-per-handover", "1", "--env-kwargs", f"shake_budget={BUDGET}"])[0.0]
    saved = json.loads((tmp_path / "benchmark.json").read_text())
    assert saved["schedule"] == [list(p) for p in result["schedule"]] and len(saved["schedule"]) == 4
    moves = {f"{a:g}deg-{f:g}Hz" for a in (0, 45, 90) for f in (0.75, 1, 1.5)}
    expected = ({f"fixed-{n}@{m}" for n in range(1, BUDGET + 1) for m in moves}
                | {f"threshold-{t:g}@{m}" for t in THRESHOLDS for m in moves} | {f"vote-3@{m}" for m in moves}
                | {f"sprt-{a:g}@{m}" for a in LOG_RATIOS for m in moves} | {f"rounds-3x50@{m}" for m in moves}
                | {"infogain", "fill-rules", "random"})
    assert set(saved["policies"]) == expected
    for name, row in saved["policies"].items():
        assert row["episodes"] == 4 and row["kind"] in ("fixed", "threshold", "sprt", "vote", "rounds", "infogain",
                                                         "fill-rules", "random"), name
        lo, hi = row["accuracy_ci95"]
        assert 0 <= lo <= row["accuracy"] <= hi <= 1
    assert saved["policies"]["fixed-2@45deg-1.5Hz"]["movement"] == [45.0, 1.5]
    assert saved["best_rule"]["chosen_on"] == "agent-train" and saved["best_rule"]["name"] in expected
    assert saved["fill_oracle"]["fill-rules"] == pytest.approx(saved["policies"]["fill-rules"]["mean_return"])
    assert (tmp_path / "benchmark.md").read_text().startswith("| policy |")
    assert (tmp_path / "tradeoff.png").stat().st_size > 0 and (tmp_path / "confusions.json").is_file()
    assert InfoGainPolicy.load_confusions(tmp_path / "confusions.json").keys() == {
        (float(a), float(f)) for a in (0, 45, 90) for f in (0.75, 1, 1.5)}


def test_the_best_rule_scores_information_gain_and_the_rule_per_fill_on_grasps_they_were_not_chosen_on(
        agent_data, monkeypatch):
    import nico_shake_env.evaluation.analyses as analyses

    fitted, chosen, scored = [], [], {"infogain": [], "fill-rules": []}
    fit, choose, roll = analyses.fit_confusions, analyses._choose_fill, analyses.rollout

    def spy_fit(env, plan, **kw):
        fitted.append({h for _, h, _ in plan})
        return fit(env, plan, **kw)

    def spy_choose(runs):
        chosen.append({e.handover for r in runs.values() for e in r})
        return choose(runs)

    def spy_rollout(policy, env, plan):
        if policy.name in scored:
            scored[policy.name].append({h for _, h, _ in plan})
        return roll(policy, env, plan)

    monkeypatch.setattr(analyses, "fit_confusions", spy_fit)
    monkeypatch.setattr(analyses, "_choose_fill", spy_choose)
    monkeypatch.setattr(analyses, "rollout", spy_rollout)
    task = {"env_id": "nico_shake_env:NicoShake-v1", "shake_budget": BUDGET}
    confusions, best = analyses.choose_rules(agent_data, task, capsules=CAPS, episodes=1)
    assert fitted[0] == {0, 1} and len(confusions) == 9  # what the benchmark plays hears every agent hand-over
    assert chosen[0] == {0, 1}  # and so are the rules per fill it plays
    for name in scored:  # each scored hand-over left out of its choice
        assert scored[name] == [{0}, {1}]
    assert fitted[1:] == [{1}, {0}] and chosen[1:] == [{1}, {0}]
    assert best["chosen_on"] == "agent-train"
    assert set(best["by_material"]) == {"coins", "sand"}  # a rule for each material, for the fill oracle
    assert "@" in best["opening"] and all("@" in rule for rule in best["by_material"].values())  # one movement each


def test_tiny_ppo_beats_random_and_is_benchmarked(dataset, agent_data, tmp_path):
    model = train_main(["--dataset", str(agent_data), "--timesteps", "3000", "--n-envs", "2", "--out", str(tmp_path),
                        "--eval-freq", "1500", "--no-progress",
                        "--env-kwargs", f"capsules={list(CAPS)!r}", f"shake_budget={BUDGET}", "cost_per_second=0.05"])
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["algo"] == "ppo" and config["timesteps"] == 3000 and config["env_kwargs"]["capsules"] == list(CAPS)
    assert (tmp_path / "learning_curve.png").is_file() and list((tmp_path / "tb").iterdir())
    env = _env(dataset, cost_per_second=0.05)  # the setting it trained in, on clips it never heard
    plan = _plan(env, 5)
    learned = np.mean([e.ret for e in rollout(LearnedPolicy(model), env, plan)])
    randoms = np.mean([e.ret for e in rollout(RandomPolicy(env, seed=0), env, plan)])
    assert learned > randoms
    result = evaluate_main(["--dataset", str(dataset), "--agent-data", str(agent_data), "--model", str(model),
                            "--out", str(tmp_path / "bench"), "--episodes-per-handover", "1"])[0.0]
    assert result["policies"]["learned"]["kind"] == "learned" and result["env_kwargs"]["shake_budget"] == BUDGET
    fixed = {int(name.split("@")[0].split("-")[1]) for name in result["policies"] if name.startswith("fixed-")}
    assert fixed == set(range(1, BUDGET + 1))  # the benchmark plays by the agent's rules: its shake budget
    assert set(result["paired"]) == set(result["policies"]) - {"learned"}
    for d in result["paired"].values():
        assert d["return_diff_ci95"][0] <= d["return_diff"] <= d["return_diff_ci95"][1]
    rows, best = result["policies"], result["best_rule"]["name"]
    gap = rows["learned"]["mean_return"] - rows[best]["mean_return"]
    assert result["paired"][best]["return_diff"] == pytest.approx(gap)
    v = result["verdict"]
    assert v["holds"] == (v["above_every_baseline"] and v["paired_interval_above_0"])
    assert v["above_every_baseline"] == all(rows["learned"]["mean_return"] > r["mean_return"]
                                            for n, r in rows.items() if n != "learned")
    assert result["plotted"][-1] == "learned" and (tmp_path / "bench" / "learned_actions.png").is_file()


def test_benchmark_refuses_data_that_would_repeat_clips(agent_data, tmp_path):
    record(tmp_path / "thin", protocol="grid", capsules=["coins-2"], shakes=18, handovers=1, seed=9, progress=False)
    with pytest.raises(ValueError, match="only 2 clips of some hand-over's movement, fewer than the shake budget"):
        evaluate_main(["--dataset", str(tmp_path / "thin"), "--agent-data", str(agent_data),
                       "--out", str(tmp_path / "b"), "--capsules", "coins-2"])


def test_normalized_training_saves_its_statistics_and_the_policy_applies_them(dataset, tmp_path):
    model = train_main(["--dataset", str(dataset), "--timesteps", "256", "--n-envs", "1", "--out", str(tmp_path),
                        "--eval-freq", "256", "--no-progress", "--env-kwargs", f"capsules={list(CAPS)!r}",
                        "--hyperparams", "normalize=True", "n_steps=128", "batch_size=64"])
    assert (tmp_path / "vecnormalize.pkl").is_file()
    policy = LearnedPolicy(model)
    env = _env(dataset, shake_budget=8)
    obs, info = env.reset(seed=0)
    normalized = policy._normalize.normalize_obs(obs)
    assert not np.allclose(normalized, obs)  # the statistics moved the observation
    expected, _ = policy.model.predict(normalized, deterministic=True)
    assert policy._normalize is not None and policy.act(obs, info) == int(expected)
    with pytest.raises(ValueError, match="trained with action_space"):
        policy.check_spaces(_env(dataset, shake_budget=8, counts=(1,)))
    noisy = train_main(["--dataset", str(dataset), "--timesteps", "256", "--n-envs", "1", "--out", str(tmp_path / "n"),
                        "--eval-freq", "256", "--no-progress", "--env-kwargs", f"capsules={list(CAPS)!r}",
                        "--hyperparams", "n_steps=128", "batch_size=64",
                        "env_wrapper=[{'nico_shake_env.wrappers.BeliefNoise': {'sigma': 0.3}}]"])
    config = json.loads((noisy.parent / "config.json").read_text())
    assert config["hyperparams"]["env_wrapper"] == [{"nico_shake_env.wrappers.BeliefNoise": {"sigma": 0.3}}]
    with pytest.raises(ValueError, match="env_wrapper 'nico_shake_env.wrappers.Nope': not a class"):
        train_main(["--dataset", str(dataset), "--out", str(tmp_path / "x"), "--hyperparams",
                    "env_wrapper=nico_shake_env.wrappers.Nope"])
    with pytest.raises(ValueError, match=r"\['n_stepz'\] are not arguments of ppo"):
        train_main(["--dataset", str(dataset), "--out", str(tmp_path / "x"), "--hyperparams", "n_stepz=3"])


def test_the_robot_trains_as_one_env(tmp_path):
    with pytest.raises(ValueError, match="the real robot is one env"):
        train_main(["--backend", "nico", "--n-envs", "2", "--out", str(tmp_path)])


def test_missing_model_says_how_to_train(tmp_path):
    with pytest.raises(FileNotFoundError, match="train_agent.py"):
        LearnedPolicy(tmp_path / "nope.zip")


def test_rules_read_off_one_trajectory_equal_their_own_rollouts(dataset):
    from policies import rollout_one_movement

    env = _env(dataset)
    plan = _plan(env, 2)
    command = ShakeCommand(90.0, 0.75)
    rules = [FixedPolicy(env, 1, command), FixedPolicy(env, BUDGET, command), ThresholdPolicy(env, 0.9, command),
             ThresholdPolicy(env, 0.0, command), VotePolicy(env, command=command)]
    shared = rollout_one_movement(rules, env, plan, command)
    for policy in rules:
        assert shared[policy.name] == rollout(policy, env, plan), policy.name  # the same episodes, to the bit
    with pytest.raises(ValueError, match="not only"):
        rollout_one_movement([FixedPolicy(env, 2, ShakeCommand(0.0, 1.0))], env, plan, command)


def test_the_agent_search_scores_each_trial_on_the_validation_data_and_writes_a_yml_that_trains(dataset, agent_data,
                                                                                                tmp_path, capsys):
    from nico_shake_env.evaluation.play import learned_rows
    from nico_shake_env.jobs.search import main as search_main
    from nico_shake_env.jobs.zoo import algo_kwargs, read_hyperparams

    def argv(validation=dataset):
        return ["--trials", "2", "--timesteps", "256", "--workers", "1", "--agent-data", str(agent_data),
                "--validation-data", str(validation), "--episodes-per-handover", "1", "--out", str(tmp_path),
                "--env-kwargs", f"shake_budget={BUDGET}", "--confirm", "2", "--confirm-seeds", "1"]

    def replay(model):
        task = {"env_id": "nico_shake_env:NicoShake-v1", "shake_budget": BUDGET, "cost_per_second": 0.05}
        return learned_rows(dataset, task, {"learned": model}, episodes=1)["learned"]["mean_return"]

    result = search_main(argv())
    trials = result["trials"]
    assert [t["number"] for t in trials] == [0, 1] and trials[0]["hyperparams"] != trials[1]["hyperparams"]
    assert trials[1]["value"] == pytest.approx(replay(tmp_path / "trials" / "1" / "model.zip"))  # a replay of it
    # both trials trained again with seed 2 (the first after the trials'), and the better new agent's values win
    confirmed = {c["number"]: c for c in result["confirmed"]}
    assert set(confirmed) == {0, 1} and all(c["seeds"] == [2] for c in confirmed.values())
    for number, c in confirmed.items():
        assert c["values"] == [pytest.approx(replay(tmp_path / "trials" / str(number) / "seed2" / "model.zip"))]
    best = max(confirmed.values(), key=lambda c: c["mean"])
    assert result["best"]["number"] == best["number"] and result["best"]["value"] == best["mean"]
    params = read_hyperparams(tmp_path / "best.yml")
    assert {k: params[k] for k in best["hyperparams"]} == best["hyperparams"] and params["n_envs"] == 4
    algo_kwargs("ppo", params)  # what train_agent.py --conf-file OUT/best.yml reads
    assert search_main(argv())["trials_per_worker"] == [0]  # resumed: the study holds its 2 trials
    with pytest.raises(SystemExit):
        search_main(argv(validation=agent_data))
    assert "the agent's training data cannot validate it" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        search_main(argv()[:-4] + ["--confirm", "2", "--confirm-seeds", "0"])
    assert "--confirm 2 --confirm-seeds 0" in capsys.readouterr().err


def test_a_maskable_ppo_agent_acts_only_among_the_actions_the_env_allows(tmp_path):
    model = train_main(["--algo", "maskable-ppo", "--timesteps", "256", "--out", str(tmp_path), "--no-progress",
                        "--hyperparams", "n_steps=64", "batch_size=64"])  # the canonical agent-train data
    env = gym.make("nico_shake_env:NicoShake-v1", backend="replay", shake_budget=3)
    policy = LearnedPolicy(model, env=env)
    masked = 0
    for seed in range(20):
        obs, info = env.reset(seed=seed)
        policy.reset()
        done = False
        while not done:
            allowed = env.unwrapped.action_masks()
            action = policy.act(obs, info)
            assert allowed[action], (seed, action)
            masked += not allowed.all()
            obs, _, done, _, info = env.step(action)
            assert info.get("shakes_clipped", 0) == 0
    env.close()
    assert masked  # some steps had actions masked out
    with pytest.raises(ValueError, match="acts with the env's action_masks"):
        LearnedPolicy(model)
