"""``python evaluate.py --model PATH --out DIR``: the learned policy against every rule, on the same episodes.

Two datasets of the data plan (:mod:`jobs.data`), recorded under ``--data-root`` on first use, play two parts:

- the **agent's training data** choose: the information-gain policy's confusion models are fitted there, the rule
  per fill heard picks its rules there, and the "best rule" is the rule with the highest mean return there;
- the **benchmark data** (clips neither the sensing core nor the agent heard) only measure: every policy plays
  the same episodes, each recorded hand-over of each capsule ``--episodes-per-handover`` times with its seeds.

The rules are fixed ``n`` shakes (1 .. budget), a belief threshold ``tau`` and NICO's vote rule, each at every
movement of the grid (``fixed-3@45deg-1.5Hz``), greedy information gain (``infogain``), the rule per fill heard
(``fill-rules``: one shake as the best of those rules, then the rule chosen for the material it names) and random.
For the learned policy, ``paired`` holds its mean difference of return and of accuracy against each of them with
a paired bootstrap 95 % interval that resamples whole hand-overs within each capsule (:mod:`jobs.stats`).

Writes ``benchmark.json``, ``benchmark.md``, ``confusions.json`` (fitted on the agent's data) and plots; with
``--noise-gains`` one set per gain (``g0.1/`` ...).
"""

from __future__ import annotations

import argparse
import json
import math
from collections import Counter
from pathlib import Path

import numpy as np

from nico_shake_env import MATERIALS, ShakeCommand
from nico_shake_env.backends import ReplayBackend
from policies import (
    Episode,
    FillRulePolicy,
    FixedPolicy,
    InfoGainPolicy,
    LearnedPolicy,
    RandomPolicy,
    ThresholdPolicy,
    VotePolicy,
    fit_confusions,
    rollout,
    rollout_one_movement,
    schedule,
)

from .cli import parse_pairs
from .data import AGENT, BENCHMARK, DATA_ROOT, ensure_dataset
from .plots import benchmark_plots
from .stats import paired_bootstrap

__all__ = ["THRESHOLDS", "agent_env_kwargs", "choose_rules", "fill_oracle", "learned_rows", "main", "measure",
           "movement_headroom", "paired", "play", "report", "rules", "summarise", "verdict", "write"]

THRESHOLDS = (0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 0.99)


def wilson_ci(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion."""
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (centre - half, centre + half)


def summarise(policy, episodes: list[Episode]) -> dict:
    """The benchmark's row for one policy."""
    correct = sum(e.correct for e in episodes)
    errors = [abs(e.predicted_weight_g - e.weight_g) for e in episodes if not math.isnan(e.weight_g)]
    command = getattr(policy, "command", None)  # the one-movement rules'
    return {
        "kind": policy.kind,
        "movement": None if command is None else [command.angle_deg, command.frequency_hz],
        "accuracy": correct / len(episodes),
        "accuracy_ci95": list(wilson_ci(correct, len(episodes))),
        "weight_mae_g": float(np.mean(errors)) if errors else math.nan,
        "mean_shakes": float(np.mean([e.shakes for e in episodes])),
        "mean_seconds": float(np.mean([e.seconds for e in episodes])),
        "mean_return": float(np.mean([e.ret for e in episodes])),
        "episodes": len(episodes),
        "per_material_accuracy": {m: float(np.mean([e.correct for e in episodes if e.material == m]))
                                  for m in MATERIALS if any(e.material == m for e in episodes)},
    }


def rules(env, confusions: dict, fill: dict | None = None) -> list:
    """Every rule of the benchmark: fixed, threshold and vote at every movement of ``env``'s grid, information
    gain with ``confusions``, random, and with ``fill`` (``{"opening", "by_material"}``: rule names, as
    :func:`choose_rules` picks them) the rule per fill heard."""
    inner = env.unwrapped
    out = []
    for angle, freq in sorted({(c.angle_deg, c.frequency_hz) for c in inner.commands}):
        command = ShakeCommand(angle, freq, 1)
        out += [FixedPolicy(env, n, command) for n in range(1, inner.shake_budget + 1)]
        out += [ThresholdPolicy(env, tau, command) for tau in THRESHOLDS]
        out.append(VotePolicy(env, command=command))
    if fill is not None:
        out.append(_fill_rules(out, fill))
    return [*out, InfoGainPolicy(env, confusions), RandomPolicy(env, seed=0)]


def _fill_rules(one_movement: list, fill: dict) -> FillRulePolicy:
    """The :class:`~policies.FillRulePolicy` of ``fill``'s rule names, made of the policies ``one_movement``."""
    by_name = {p.name: p for p in one_movement}
    return FillRulePolicy(by_name[fill["opening"]], {m: by_name[n] for m, n in fill["by_material"].items()})


def _choose_fill(runs: dict[str, list[Episode]]) -> dict:
    """On ``runs``' episodes of the one-movement rules: the rule of highest mean return (the opening) and each
    material's rule of highest mean return there."""
    materials = sorted({e.material for r in runs.values() for e in r})
    return {"opening": max(runs, key=lambda n: _mean_return(runs[n])),
            "by_material": {m: max(runs, key=lambda n: _mean_return(runs[n], m)) for m in materials}}


def play(env, policies, plan) -> tuple[dict[str, dict], dict[str, list[Episode]]]:
    """Every policy on the same ``plan``: (rows by name, episodes by name). The one-movement rules of a movement
    are read off one trajectory per episode (:func:`~policies.rollout.rollout_one_movement`), the others rolled
    out one by one."""
    by_command: dict[ShakeCommand, list] = {}
    for policy in policies:
        if isinstance(policy, FixedPolicy | ThresholdPolicy | VotePolicy):
            by_command.setdefault(policy.command, []).append(policy)
    runs = {}
    for command, group in by_command.items():
        runs.update(rollout_one_movement(group, env, plan, command))
    for policy in policies:
        if policy.name not in runs:
            runs[policy.name] = rollout(policy, env, plan)
    rows = {p.name: summarise(p, runs[p.name]) for p in policies}
    return rows, {p.name: runs[p.name] for p in policies}


def paired(runs: dict[str, list[Episode]], of: str = "learned") -> dict[str, dict]:
    """For policy ``of`` against every other: mean difference of return and of accuracy on the same episodes,
    with paired bootstrap 95 % intervals over whole hand-overs, stratified by capsule."""
    mine = runs[of]
    groups = [(e.capsule, e.handover if e.handover is not None else e.seed) for e in mine]
    strata = [e.capsule for e in mine]
    out = {}
    for name, theirs in runs.items():
        if name == of:
            continue
        if [(e.capsule, e.handover, e.seed) for e in theirs] != [(e.capsule, e.handover, e.seed) for e in mine]:
            raise ValueError(f"{name} and {of} did not play the same episodes: no paired comparison")
        ret, ret_ci = paired_bootstrap([a.ret - b.ret for a, b in zip(mine, theirs, strict=True)], groups, strata)
        acc, acc_ci = paired_bootstrap([float(a.correct) - float(b.correct) for a, b in zip(mine, theirs, strict=True)],
                                       groups, strata)
        out[name] = {"return_diff": ret, "return_diff_ci95": list(ret_ci), "accuracy_diff": acc,
                     "accuracy_diff_ci95": list(acc_ci)}
    return out


def verdict(rows: dict, paired_rows: dict, best_rule: str) -> dict:
    """The claim: the learned policy's mean return is above every baseline's point estimate (the hindsight-best
    rule included), and its paired interval against the best rule chosen on the agent's data is above 0."""
    if "learned" not in rows:
        return {}
    learned = rows["learned"]["mean_return"]
    hindsight = max((n for n in rows if n != "learned"), key=lambda n: rows[n]["mean_return"])
    lo, hi = paired_rows[best_rule]["return_diff_ci95"]
    above_all = all(learned > r["mean_return"] for n, r in rows.items() if n != "learned")
    return {"learned_mean_return": learned, "best_rule": best_rule,
            "best_rule_mean_return": rows[best_rule]["mean_return"], "hindsight_best": hindsight,
            "hindsight_best_mean_return": rows[hindsight]["mean_return"],
            "return_diff_vs_best_rule_ci95": [lo, hi], "above_every_baseline": above_all,
            "paired_interval_above_0": lo > 0, "holds": bool(above_all and lo > 0)}


def movement_headroom(rows: dict) -> dict[str, dict]:
    """What choosing the movement could add, per shake count n of the fixed rules: ``best_movement``, the
    accuracy of the best single movement, and ``material_oracle``, that of shaking every material at its own
    best movement (the mean over materials of each one's best per-material accuracy). The oracle knows the
    answer, so its gap over the best movement is what picking one movement per fill could gain in accuracy with
    n shakes (a policy that mixes movements may combine more); it is measured on the rows given, not used to
    choose anything."""
    by_n: dict[str, list[dict]] = {}
    for name, row in rows.items():
        if row["kind"] == "fixed":
            by_n.setdefault(name.split("@")[0].removeprefix("fixed-"), []).append(row["per_material_accuracy"])
    out = {}
    for n, tables in sorted(by_n.items(), key=lambda kv: int(kv[0])):
        materials = list(tables[0])
        best = max(float(np.mean(list(t.values()))) for t in tables)
        oracle = float(np.mean([max(t[m] for t in tables) for m in materials]))
        out[n] = {"best_movement": best, "material_oracle": oracle, "gap": oracle - best}
    return out


def markdown(result: dict) -> str:
    lines = ["| policy | kind | accuracy | 95 % CI | weight MAE (g) | mean shakes | mean seconds | mean return |",
             "|---|---|---|---|---|---|---|---|"]
    for name, r in sorted(result["policies"].items(), key=lambda kv: -kv[1]["mean_return"]):
        lo, hi = r["accuracy_ci95"]
        lines.append(f"| {name} | {r['kind']} | {r['accuracy']:.3f} | {lo:.3f}-{hi:.3f} | {r['weight_mae_g']:.2f} | "
                     f"{r['mean_shakes']:.2f} | {r['mean_seconds']:.2f} | {r['mean_return']:.3f} |")
    if result.get("paired"):
        lines += ["", "Learned minus baseline, paired (95 % bootstrap over hand-overs):", "",
                  "| baseline | return diff | 95 % CI | accuracy diff | 95 % CI |", "|---|---|---|---|---|"]
        for name, d in sorted(result["paired"].items(), key=lambda kv: kv[1]["return_diff"])[:12]:
            (rl, rh), (al, ah) = d["return_diff_ci95"], d["accuracy_diff_ci95"]
            lines.append(f"| {name} | {d['return_diff']:+.3f} | [{rl:+.3f}, {rh:+.3f}] | {d['accuracy_diff']:+.3f} | "
                         f"[{al:+.3f}, {ah:+.3f}] |")
    if result.get("movement_headroom"):
        lines += ["", "What choosing the movement could add (fixed n shakes; the oracle shakes each material at its "
                  "own best movement):", "", "| n | best movement | material oracle | gap |", "|---|---|---|---|"]
        lines += [f"| {n} | {h['best_movement']:.3f} | {h['material_oracle']:.3f} | {h['gap']:+.3f} |"
                  for n, h in result["movement_headroom"].items()]
    if result.get("fill_oracle"):
        o = result["fill_oracle"]
        lines += ["", "What knowing the fill is worth to the rules (each material played with its best rule on the "
                  f"agent's data): fill oracle {o['fill_oracle']:.3f}, best rule {o['best_rule']:.3f}, "
                  f"gap {o['gap']:+.3f}" + "".join(f"; {n} {o[n]:.3f}" for n in (FillRulePolicy.name, "learned")
                                                   if n in o)]
    if result.get("verdict"):
        lines += ["", "Verdict: " + ", ".join(f"{k} = {v:.3f}" if isinstance(v, float) else f"{k} = {v}"
                                              for k, v in result["verdict"].items())]
    return "\n".join(lines) + "\n"


def commands_by_material(episodes: list[Episode]) -> dict[str, Counter]:
    """{material: Counter of (angle_deg, frequency_hz) -> shakes} over ``episodes``."""
    counts: dict[str, Counter] = {}
    for e in episodes:
        for angle, freq, count in e.commands:
            counts.setdefault(e.material, Counter())[(angle, freq)] += count
    return counts


def agent_env_kwargs(model: Path | None) -> dict:
    """The env id and arguments the agent was trained with (its ``config.json``), except where its data came
    from: the benchmark plays every policy by the rules the agent learned."""
    config = None if model is None else Path(model).parent / "config.json"
    if config is None or not config.is_file():
        return {}
    config = json.loads(config.read_text())
    kwargs = config.get("env_kwargs", {})
    kept = {k: v for k, v in kwargs.items() if k not in ("backend", "dataset", "noise_gain", "noise_dir", "capsules")}
    return {"env_id": f"nico_shake_env:{config.get('env_id', 'NicoShake-v0')}", **kept}


def _replay_env(data: Path, **kwargs):
    import gymnasium as gym

    env = gym.make(kwargs.pop("env_id", "nico_shake_env:NicoShake-v0"), backend="replay", dataset=str(data), **kwargs)
    if not isinstance(env.unwrapped.backend, ReplayBackend):
        raise ValueError(f"the benchmark replays a dataset; this env's backend is {env.unwrapped.backend.name!r}")
    return env


def _plan(env, episodes: int, seed: int) -> list[tuple[str, int, int]]:
    """Every recorded hand-over of every capsule of ``env``'s dataset, ``episodes`` times: [(capsule, hand-over,
    seed)]."""
    return schedule(env.unwrapped.capsule_ids, episodes, seed=seed, handovers=env.unwrapped.backend.handovers)


def _learned(env, models: dict[str, Path], trust: bool = False) -> list[LearnedPolicy]:
    """The policies of ``models`` ({name: model.zip}), each checked against ``env``'s spaces before its weights are
    read; ``trust``: loaded the SB3 way, which runs the code the files hold (:class:`~policies.LearnedPolicy`)."""
    return [LearnedPolicy(path, name=name, env=env, trust=trust) for name, path in models.items()]


def _check_benchmark_data(env, data: Path, agent_data: Path) -> None:
    """Refuse a benchmark that would flatter: clips heard twice in an episode, the core's or the agent's clips."""
    backend = env.unwrapped.backend
    fresh = backend.repetitions()
    if fresh < env.unwrapped.shake_budget:
        raise ValueError(f"{data} holds only {fresh} clips of some hand-over's movement, fewer than the shake budget "
                         f"({env.unwrapped.shake_budget}): a fixed policy would hear clips twice; record more shakes "
                         "per hand-over")
    sha = backend.dataset.manifest_sha256
    if (env.unwrapped.sensing.fingerprint or {}).get("data_sha256") == sha:
        raise ValueError(f"{data} is the dataset the sensing core was trained on: benchmark on other clips")
    if Path(agent_data).resolve() == Path(data).resolve():
        raise ValueError(f"{data} is the agent's training data: benchmark on other clips")


def choose_rules(agent_data: Path, task: dict, *, noise_gain: float = 0.0, capsules=None, episodes: int = 4,
                 seed: int = 1) -> tuple[dict, dict]:
    """On the agent's training data: the information-gain confusions, and the rule of highest mean return
    there, ``{"name", "chosen_on": "agent-train", "mean_return_there", "opening", "by_material"}``: ``opening``
    is the one-movement rule of highest return there and ``by_material`` each material's (the rule per fill heard
    plays them, :func:`fill_oracle` gives each material's episodes to its rule).

    The information-gain rule's and the rule per fill's returns there are cross-fitted: each hand-over's episodes
    are played with the confusions, or the rules, chosen on the other hand-overs, as the benchmark plays them on
    grasps they were never chosen on (fitted and scored on the same episodes, they would be chosen for having
    learnt their answers). Agent data of one hand-over per capsule leave both out of the choice.
    """
    env = _replay_env(agent_data, noise_gain=noise_gain, capsules=capsules, **task)
    plan = _plan(env, episodes, seed)
    confusions = fit_confusions(env, plan)
    policies = rules(env, confusions)
    one = [p for p in policies if isinstance(p, FixedPolicy | ThresholdPolicy | VotePolicy)]
    infogain = next(p for p in policies if isinstance(p, InfoGainPolicy))
    rows, runs = play(env, [p for p in policies if p is not infogain], plan)
    fill = _choose_fill({p.name: runs[p.name] for p in one})
    folds = sorted({h for _, h, _ in plan})
    if len(folds) > 1:  # with one hand-over per capsule they cannot be scored on grasps they were not chosen on
        crossed, heard = [], []
        for h in folds:
            fold = [e for e in plan if e[1] == h]
            crossed += rollout(InfoGainPolicy(env, fit_confusions(env, [e for e in plan if e[1] != h])), env, fold)
            others = {p.name: [e for e in runs[p.name] if e.handover != h] for p in one}
            heard += rollout(_fill_rules(one, _choose_fill(others)), env, fold)
        rows[infogain.name], runs[infogain.name] = summarise(infogain, crossed), crossed
        rows[FillRulePolicy.name], runs[FillRulePolicy.name] = summarise(_fill_rules(one, fill), heard), heard
    env.close()
    best = max(rows, key=lambda n: rows[n]["mean_return"])
    return confusions, {"name": best, "chosen_on": "agent-train", "mean_return_there": rows[best]["mean_return"],
                        **fill}


def _mean_return(episodes: list[Episode], material: str | None = None) -> float:
    """Mean return of ``episodes`` (of ``material``'s only, if given)."""
    return float(np.mean([e.ret for e in episodes if material is None or e.material == material]))


def fill_oracle(runs: dict[str, list[Episode]], best_rule: dict) -> dict:
    """What knowing the fill is worth to the rules: ``best_rule``'s mean return on ``runs``' episodes against the
    ``fill_oracle``'s, which plays every material's episodes with the rule of highest return on that material on
    the agent's data (``best_rule["by_material"]``, chosen by :func:`choose_rules`). It knows the answer, so its
    gap over the best rule is about what shaking each fill its own way can add, for a policy that knew the fill
    after its first shake; the returns of the rule per fill heard (``fill-rules``, which takes the fill from its
    first shake) and of the learned policy are shown beside them."""
    oracle = [e for m, rule in best_rule["by_material"].items() for e in runs[rule] if e.material == m]
    out = {"best_rule": _mean_return(runs[best_rule["name"]]), "fill_oracle": _mean_return(oracle)}
    out["gap"] = out["fill_oracle"] - out["best_rule"]
    for name in (FillRulePolicy.name, "learned"):
        if name in runs:
            out[name] = _mean_return(runs[name])
    return out


def learned_rows(data: Path, task: dict, models: dict[str, Path], *, noise_gain: float = 0.0, capsules=None,
                 episodes: int = 4, seed: int = 1, trust: bool = False) -> dict[str, dict]:
    """Each model of ``models`` alone on every hand-over of ``data``, ``episodes`` times (with ``seed``, the
    episodes :func:`choose_rules` plays on the agent's data): the agents on their own training data (how much of
    what they learnt holds on grasps they never heard), or on validation data (the search). Rows by name; ``trust``
    as :func:`_learned` takes it."""
    env = _replay_env(data, noise_gain=noise_gain, capsules=capsules, **task)
    plan = _plan(env, episodes, seed)
    rows = {p.name: summarise(p, rollout(p, env, plan)) for p in _learned(env, models, trust)}
    env.close()
    return rows


def measure(data: Path, agent_data: Path, task: dict, confusions: dict, best_rule: dict, models: dict[str, Path], *,
            noise_gain: float = 0.0, capsules=None, episodes: int = 4, seed: int = 0, trust: bool = False):
    """On the benchmark data: every rule (the rule per fill heard with ``best_rule``'s choice) and every model of
    ``models`` ({name: model.zip}, loaded with ``trust`` as :func:`_learned` takes it) on the same episodes.

    Returns (rows by name, episodes by name, the plan of (capsule, hand-over, seed))."""
    env = _replay_env(data, noise_gain=noise_gain, capsules=capsules, **task)
    _check_benchmark_data(env, data, agent_data)
    plan = _plan(env, episodes, seed)
    policies = rules(env, confusions, best_rule) + _learned(env, models, trust)
    rows, runs = play(env, policies, plan)
    env.close()
    return rows, runs, plan


def report(rows: dict, runs: dict, plan, best_rule: dict, *, learned: str | None = None, **context) -> dict:
    """The result of one benchmark: every rule's row, and for the model ``learned`` (named "learned" in it)
    its row, its paired differences against every rule and the verdict."""
    kept = {n: r for n, r in rows.items() if r["kind"] != "learned" or n == learned}
    kept_runs = {n: runs[n] for n in kept}
    if learned is not None:
        kept["learned"], kept_runs["learned"] = kept.pop(learned), kept_runs.pop(learned)
    result = {"policies": kept, "schedule": [list(p) for p in plan], **context, "best_rule": best_rule,
              "movement_headroom": movement_headroom(kept)}
    if learned is not None:
        result["paired"] = paired(kept_runs)
        result["verdict"] = verdict(kept, result["paired"], best_rule["name"])
    result["fill_oracle"] = fill_oracle(kept_runs, best_rule)
    return result, kept_runs


def write(result: dict, runs: dict, confusions: dict, out: Path) -> None:
    """``benchmark.json``, ``benchmark.md``, ``confusions.json`` and the plots into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    InfoGainPolicy.save_confusions(confusions, out / "confusions.json")
    learned = commands_by_material(runs["learned"]) if "learned" in runs else None
    result["plotted"] = benchmark_plots(result, learned, out)  # the policies per_material.png compares
    (out / "benchmark.json").write_text(json.dumps(result, indent=2) + "\n")
    (out / "benchmark.md").write_text(markdown(result))


def main(argv: list[str] | None = None) -> dict:
    import torch

    import nico_shake_env  # noqa: F401  (registers the envs)

    parser = argparse.ArgumentParser(prog="evaluate.py", description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=None, help="a train_agent.py model.zip (optional)")
    parser.add_argument("--trust-pickles", action="store_true",
                        help="load the model zip and vecnormalize.pkl the Stable-Baselines3 way, which RUNS CODE "
                             "from the files: only for files you trust (default: loaded without running any)")
    parser.add_argument("--out", type=Path, default=Path("runs/benchmark"))
    parser.add_argument("--dataset", type=Path, default=None,
                        help="benchmark data (default: the plan's benchmark under --data-root, recorded if missing)")
    parser.add_argument("--agent-data", type=Path, default=None,
                        help="the agent's training data, where rules are chosen (default: the plan's agent-train)")
    parser.add_argument("--data-root", type=Path, default=DATA_ROOT, help="folder of the plan's datasets")
    parser.add_argument("--episodes-per-handover", type=int, default=4)
    parser.add_argument("--capsules", default=None, help="comma-separated ids (default: all the dataset holds)")
    parser.add_argument("--noise-gains", default="0", help="comma-separated external noise gains, e.g. 0,0.05,0.1")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                        help="the task's arguments (default: the agent's, from its config.json; else the env's)")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    data = args.dataset or ensure_dataset(BENCHMARK, args.data_root)
    agent_data = args.agent_data or ensure_dataset(AGENT, args.data_root)
    task = {**agent_env_kwargs(args.model), **parse_pairs(args.env_kwargs)}
    capsules = args.capsules.split(",") if args.capsules else None
    models = {"learned": args.model} if args.model is not None else {}
    results = {}
    for gain in (float(g) for g in args.noise_gains.split(",")):
        common = {"noise_gain": gain, "capsules": capsules, "episodes": args.episodes_per_handover}
        confusions, best_rule = choose_rules(agent_data, task, seed=args.seed + 1, **common)
        rows, runs, plan = measure(data, agent_data, task, confusions, best_rule, models, seed=args.seed,
                                   trust=args.trust_pickles, **common)
        result, runs = report(rows, runs, plan, best_rule, learned="learned" if models else None, noise_gain=gain,
                              env_kwargs=task)  # the agent's rules every policy played by (its config.json)
        write(result, runs, confusions, args.out if gain == 0 else args.out / f"g{gain:g}")
        print(f"noise gain {gain:g}:\n{markdown(result)}")
        results[gain] = result
    return results
