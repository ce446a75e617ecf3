"""``python -m nico_shake_env.jobs.leaderboard``: every policy on the canonical benchmark, learned ones over seeds.

    python -m nico_shake_env.jobs.leaderboard baselines     # every rule's episodes: results/leaderboard/<task>/
    python -m nico_shake_env.jobs.leaderboard train --algos ppo,a2c,dqn,qrdqn,recurrent-ppo,maskable-ppo --seeds 5
                                                    [--workers 2] [--commit]
    python -m nico_shake_env.jobs.leaderboard page          # results/leaderboard.json, .md and _pareto.png
    python -m nico_shake_env.jobs.leaderboard score --model runs/agent/model.zip [--name NAME] [--json FILE]
    python -m nico_shake_env.jobs.leaderboard score --policy my_module:MyPolicy

Every policy plays the same episodes: each of the canonical benchmark's hand-overs :data:`EPISODES` times, with the
seeds of :func:`~nico_shake_env.evaluation.play.episode_plan` (plan seed 0), at the task's cost; the rules are
chosen on the canonical agent-train data (:func:`~nico_shake_env.evaluation.analyses.choose_rules`). ``train``
trains one agent per (algorithm, seed) with ``hyperparams/<algo's file>`` (:data:`~.zoo.CONF_FILES`) for its
``n_timesteps`` on the agent-train data, plays it, and writes ``results/leaderboard/<task>/<algo>/seed<k>.json``
(its episodes and configuration); a seed whose file exists is skipped, a ``model.zip`` of the same step budget
under ``runs/leaderboard`` is reused, and ``--commit`` commits each file as it is written, so a sweep that stops is
taken up again by the same command. ``page`` reads the committed files alone. ``score`` plays a policy of yours
(an SB3 zip, or a class with ``reset()`` and ``act(obs, info)``, made with the env if it takes an argument) and
prints its row. ``--task`` plays another env id's canonical data.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from policies import Episode

from ..cli import ArgumentParser, add_json_option, at_least, refuses_bad_input, write_json
from ..parallel import EXECUTORS, ordered_map
from ..stats import iqm, paired_bootstrap, seed_summary, seeds_and_grasps_bootstrap, wilson_interval
from .data import TASK, TASK_COST, TASKS, data_path
from .zoo import CONF_FILES, conf_file, read_hyperparams

__all__ = ["EPISODES", "RESULTS", "SEEDS", "baselines", "leaderboard_rows", "main", "page", "play_policies", "score"]

RESULTS = Path("results/leaderboard")  # relative to where the job runs (the repository's top)
RUNS = Path("runs/leaderboard")  # the trained models: not committed
EPISODES = 4  # per hand-over of the benchmark
PLAN_SEED = 0  # the benchmark's episode seeds (evaluate.py's --seed)
RULES_SEED = 1  # the episodes on the agent's data where the rules are chosen (evaluate.py's)
SEEDS = (100, 101, 102, 103, 104)  # training seeds: none of them a tuning trial's or confirmation's (0-9)
SB3_NAMES = {"ppo": "PPO", "a2c": "A2C", "dqn": "DQN", "qrdqn": "QRDQN", "recurrent-ppo": "RecurrentPPO",
             "maskable-ppo": "MaskablePPO"}
COLUMNS = ("ret", "correct", "shakes", "seconds")  # what a result file keeps of each episode
CONDITION_WORDS = {"cost_per_second": "cost", "room_level_dbfs": "room-level"}  # a condition's bins, on the page


def _task_kwargs(task: str) -> dict:
    return {"env_id": f"nico_shake_env:{task}", "cost_per_second": TASK_COST}


def _benchmark_env(task: str):
    from ..evaluation.play import replay_env

    return replay_env(data_path(task, "benchmark"), **_task_kwargs(task))


def _columns(episodes: list[Episode]) -> dict[str, list]:
    return {"ret": [round(e.ret, 6) for e in episodes], "correct": [int(e.correct) for e in episodes],
            "shakes": [e.shakes for e in episodes], "seconds": [round(e.seconds, 4) for e in episodes]}


def _plan_of(episodes: list[Episode]) -> list[list]:
    return [[e.capsule, e.handover, e.seed, e.material] for e in episodes]


@functools.cache
def _benchmark(task: str) -> dict:
    """Which benchmark: its folder in the repository (the wheel ships a copy) and its manifest's sha256 (read once
    per process: the canonical data are read-only)."""
    from ..dataset import open_dataset
    from ..envs import env_class

    return {"benchmark": f"recordings/canonical/{env_class(task).canonical_task}/benchmark",
            "benchmark_manifest_sha256": open_dataset(data_path(task, "benchmark")).manifest_sha256}


def play_policies(task: str, make_policies) -> tuple[dict[str, list[Episode]], dict[str, object]]:
    """``make_policies(env)``'s policies on the benchmark plan: ({name: episodes}, {name: policy})."""
    from ..evaluation.play import episode_plan, play

    env = _benchmark_env(task)
    try:
        policies = make_policies(env)
        runs = play(env, policies, episode_plan(env, EPISODES, PLAN_SEED))
    finally:
        env.close()
    return runs, {p.name: p for p in policies}


def baselines(task: str = TASK) -> dict:
    """Every rule on the benchmark, chosen on the agent-train data: the content of ``baselines.json``."""
    from ..evaluation.analyses import choose_rules
    from ..evaluation.baselines import rules

    confusions, best = choose_rules(data_path(task, "agent-train"), _task_kwargs(task), episodes=EPISODES,
                                    seed=RULES_SEED, validation_data=data_path(task, "validation"))
    runs, policies = play_policies(task, lambda env: rules(env, confusions, best))
    first = next(iter(runs.values()))
    conditions = best["conditions"] or {}
    kept = [k for k in ("cost_per_second", conditions.get("key"), conditions.get("truth", {}).get("key")) if k]
    return {"task": task, **_benchmark(task), "episodes_per_handover": EPISODES, "plan_seed": PLAN_SEED,
            "chosen_rule": best, "plan": _plan_of(first), **{k: [getattr(e, k) for e in first] for k in kept},
            "policies": {name: {"kind": policies[name].kind, **_columns(eps)} for name, eps in runs.items()}}


def _train_job(job: tuple) -> dict:
    """(task, algo, seed, conf file, timesteps or None, runs folder) -> the seed's result: trains (unless its model
    exists) and plays it."""
    from policies import LearnedPolicy

    from .train import train

    task, algo, seed, conf, timesteps, runs_root = job
    out = Path(runs_root) / task / algo / f"seed{seed}"
    model, config_file = out / "model.zip", out / "config.json"
    steps = timesteps or int(float(read_hyperparams(conf, task).get("n_timesteps", 2e5)))
    if not (model.is_file() and config_file.is_file() and json.loads(config_file.read_text())["timesteps"] == steps):
        train(algo=algo, env_id=task, seed=seed, out=out, conf=conf, timesteps=steps, progress_bar=False,
              overwrite=True)  # a model of another step budget is trained again
    config = json.loads(config_file.read_text())
    runs, _ = play_policies(task, lambda env: [LearnedPolicy(model, name=algo, env=env)])
    return {"task": task, "policy": algo, "algo": SB3_NAMES[algo], "seed": seed, "n_timesteps": config["timesteps"],
            "conf_file": str(conf), "hyperparams": config["hyperparams"], "train_seconds": config["train_seconds"],
            **_benchmark(task), "episodes_per_handover": EPISODES, "plan_seed": PLAN_SEED,
            "plan": _plan_of(runs[algo]), "episodes": _columns(runs[algo])}


def _write_seed(result: dict, results: Path) -> Path:
    path = results / result["task"] / result["policy"] / f"seed{result['seed']}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result) + "\n")
    return path


def _commit(path: Path, message: str) -> None:
    subprocess.run(["git", "add", "--", str(path)], check=True)
    subprocess.run(["git", "commit", "-q", "-m", message, "--", str(path)], check=True)


# ---- the page: rows from the committed files -------------------------------------------------------------------

def _groups(plan: list[list]) -> tuple[list, list]:
    """Each episode's hand-over (the unit resampled) and capsule (its stratum)."""
    return [(c, h) for c, h, *_ in plan], [c for c, *_ in plan]


def _return_terms(ret, correct, seconds, costs) -> dict:
    """Where a row's mean return goes (episodes' columns, any shape ending in the episodes; ``costs`` each
    episode's cost per second): ``material``, +1 right and -1 wrong (the env's reward and ``wrong_penalty``),
    ``time``, minus the cost of the seconds shaken, and ``weight``, the rest (minus half the relative weight
    error)."""
    material = float(np.mean(2.0 * np.asarray(correct, dtype=float) - 1.0))
    time = -float(np.mean(np.asarray(seconds, dtype=float) * np.asarray(costs, dtype=float)))
    return {"material": material, "weight": float(np.mean(ret)) - material - time, "time": time}


def _baseline_row(task: str, name: str, kind: str, cols: dict, plan: list, chosen: str, bench: dict,
                  rule: dict, costs: list) -> dict:
    """A rule's (or an oracle's) row, with its paired difference from ``rule`` (the chosen rule's columns) and
    where its return goes (:func:`_return_terms`, ``costs`` each episode's)."""
    groups, strata = _groups(plan)
    ret = np.asarray(cols["ret"], dtype=float)
    mean, ci = paired_bootstrap(ret, groups, strata)
    diff = paired_bootstrap(ret - np.asarray(rule["ret"], dtype=float), groups, strata)
    correct = int(np.sum(cols["correct"]))
    return {"task": task, "policy": name, "algo": None, "kind": kind, "seeds": 1, "n_timesteps": None,
            "mean_return": mean, "mean_return_ci95": list(ci), "iqm_return": mean, "iqm_return_ci95": list(ci),
            "accuracy": correct / len(ret), "accuracy_ci95": list(wilson_interval(correct, len(ret))),
            "mean_shakes": float(np.mean(cols["shakes"])), "mean_seconds": float(np.mean(cols["seconds"])),
            "episodes": len(ret), "chosen_rule": name == chosen, "vs_rule": chosen, "return_diff": diff[0],
            "return_diff_ci95": list(diff[1]),
            "return_terms": _return_terms(ret, cols["correct"], cols["seconds"], costs), **bench}


def _learned_row(task: str, algo: str, seeds: list[dict], rule: dict, plan: list, chosen: str, bench: dict,
                 costs: list) -> dict:
    groups, strata = _groups(plan)
    for s in seeds:
        if s["plan"] != plan or s["benchmark_manifest_sha256"] != bench["benchmark_manifest_sha256"]:
            raise ValueError(f"{task}/{algo}/seed{s['seed']}.json: played other episodes or another benchmark than "
                             "baselines.json; train it again (delete its file) or make the baselines again")
    ret = np.array([s["episodes"]["ret"] for s in seeds], dtype=float)  # (S, n)
    correct = np.array([s["episodes"]["correct"] for s in seeds], dtype=float)
    mean, ci = seeds_and_grasps_bootstrap(ret, groups, strata)
    acc, acc_ci = seeds_and_grasps_bootstrap(correct, groups, strata)
    diff, diff_ci = seeds_and_grasps_bootstrap(ret - np.asarray(rule["ret"], dtype=float)[None], groups, strata)
    per_seed = seed_summary(ret.mean(axis=1))
    steps = sorted({s["n_timesteps"] for s in seeds})
    if len(steps) != 1:
        raise ValueError(f"{task}/{algo}: its seeds trained for different step budgets {steps}")
    return {"task": task, "policy": algo, "algo": seeds[0]["algo"], "kind": "learned", "seeds": len(seeds),
            "n_timesteps": steps[0], "mean_return": mean, "mean_return_ci95": list(ci),
            "iqm_return": iqm(ret.mean(axis=1)), "iqm_return_ci95": per_seed["iqm_ci95"],
            "accuracy": acc, "accuracy_ci95": list(acc_ci),
            "mean_shakes": float(np.mean([s["episodes"]["shakes"] for s in seeds])),
            "mean_seconds": float(np.mean([s["episodes"]["seconds"] for s in seeds])),
            "episodes": ret.shape[1], "chosen_rule": False, "vs_rule": chosen, "return_diff": diff,
            "return_diff_ci95": list(diff_ci),
            "return_terms": _return_terms(ret, correct, [s["episodes"]["seconds"] for s in seeds], costs), **bench}


def _oracle(base: dict, bins: dict | None) -> dict:
    """An oracle's episodes: each material's episodes played by its best rule on the agent-train data (the fill
    oracle), per bin of ``bins`` (``{"key", "edges", "by_material_bin"}``: the chosen rule per condition's bins, or
    the truth's behind them for the noise oracle) where given."""
    from ..evaluation.analyses import bin_of

    if bins:
        of_bin = bin_of(base[bins["key"]], bins["edges"])
    cols = {k: [] for k in COLUMNS}
    for i, (*_, material) in enumerate(base["plan"]):
        name = bins["by_material_bin"][material][of_bin[i]] if bins else base["chosen_rule"]["by_material"][material]
        rule = base["policies"][name]
        for k in COLUMNS:
            cols[k].append(rule[k][i])
    return cols


def _oracles(base: dict) -> dict[str, dict]:
    """The fill oracle's episodes, and on a task whose heard condition has a truth behind it the noise oracle's:
    {name: columns}."""
    conditions = base["chosen_rule"].get("conditions") or {}
    out = {"fill-oracle": _oracle(base, conditions or None)}
    if "truth" in conditions:
        out["noise-oracle"] = _oracle(base, conditions["truth"])
    return out


def leaderboard_rows(results: Path = RESULTS) -> list[dict]:
    """Every (task, policy) row of the leaderboard, from the files under ``results`` alone."""
    rows = []
    for base_file in sorted(results.glob("*/baselines.json")):
        base = json.loads(base_file.read_text())
        task, plan, chosen = base["task"], base["plan"], base["chosen_rule"]["name"]
        bench = {k: base[k] for k in ("benchmark", "benchmark_manifest_sha256")}
        for name, p in base["policies"].items():
            rows.append(_baseline_row(task, name, p["kind"], p, plan, chosen, bench, base["policies"][chosen],
                                      base["cost_per_second"]))
        for name, cols in _oracles(base).items():
            rows.append(_baseline_row(task, name, "oracle", cols, plan, chosen, bench, base["policies"][chosen],
                                      base["cost_per_second"]))
        for folder in sorted(p for p in base_file.parent.iterdir() if p.is_dir()):
            seeds = [json.loads(f.read_text()) for f in sorted(folder.glob("seed*.json"))]
            if seeds:
                rows.append(_learned_row(task, folder.name, seeds, base["policies"][chosen], plan, chosen, bench,
                                         base["cost_per_second"]))
    return rows


def _page(rows: list[dict], results: Path, claimed: dict) -> str:
    def ci(r, key):
        lo, hi = r[f"{key}_ci95"]
        return f"{r[key]:.3f} [{lo:.3f}, {hi:.3f}]"

    def diff(value, interval):
        return f"{value:+.3f} [{interval[0]:+.3f}, {interval[1]:+.3f}]"

    out = ["# Leaderboard", "",
           "Every policy on the canonical benchmark, the same episodes for all; made by "
           "`python -m nico_shake_env.jobs.leaderboard page` from the files in `results/leaderboard/` "
           "(the data: [`recordings/canonical/index.json`](../recordings/canonical/index.json); how it is made: "
           "[docs/leaderboard.md](../docs/leaderboard.md)).", ""]
    for task in dict.fromkeys(r["task"] for r in rows):
        mine = [r for r in rows if r["task"] == task]
        rule = next(r for r in mine if r["chosen_rule"])
        learned = sorted((r for r in mine if r["kind"] == "learned"), key=lambda r: -r["mean_return"])
        out += [f"## {task}", "", f"Benchmark `{rule['benchmark']}` (manifest "
                f"`{rule['benchmark_manifest_sha256'][:16]}`), {rule['episodes']} episodes; the rule chosen on the "
                f"agent-train data: `{rule['policy']}`, return {ci(rule, 'mean_return')}.", "",
                "| policy | algo | seeds | steps | return [95 % CI] | IQM [95 % CI] | accuracy [95 % CI] | shakes | "
                "seconds | minus the chosen rule [95 % CI] |", "|---|---|---|---|---|---|---|---|---|---|"]
        for r in learned:
            out.append(f"| {r['policy']} | {r['algo']} | {r['seeds']} | {r['n_timesteps']:,} | "
                       f"{ci(r, 'mean_return')} | {ci(r, 'iqm_return')} | {ci(r, 'accuracy')} | "
                       f"{r['mean_shakes']:.2f} | {r['mean_seconds']:.2f} | "
                       f"{diff(r['return_diff'], r['return_diff_ci95'])} |")
        best = {}  # the best rule of each kind, and every oracle
        for r in mine:
            kind = r["policy"] if r["kind"] == "oracle" else r["kind"]
            if r["kind"] != "learned" and (kind not in best or r["mean_return"] > best[kind]["mean_return"]):
                best[kind] = r
        shown = sorted(best.values(), key=lambda r: -r["mean_return"])
        if rule["policy"] != best.get(rule["kind"], rule)["policy"]:
            shown.append(rule)
        for r in shown:
            minus = "" if r["chosen_rule"] else diff(r["return_diff"], r["return_diff_ci95"])
            label = "chosen rule" if r["chosen_rule"] else "oracle" if r["kind"] == "oracle" else "best " + r["kind"]
            out.append(f"| {r['policy']} ({label}) | - | - | - "
                       f"| {ci(r, 'mean_return')} | - | {ci(r, 'accuracy')} | {r['mean_shakes']:.2f} | "
                       f"{r['mean_seconds']:.2f} | {minus} |")
        out += ["", "A learned row's intervals resample training seeds and hand-overs at once (a new seed on new "
                "hand-overs); a rule's resample hand-overs within each capsule. A difference whose interval holds 0 is "
                "a tie. The best rule of each kind is picked here on the benchmark itself (hindsight); only the "
                "chosen rule was picked without it. Every row is in "
                "[`results/leaderboard.json`](leaderboard.json).", ""]
        conditions = json.loads((results / task / "baselines.json").read_text())["chosen_rule"].get("conditions")
        if conditions:
            scores = ", ".join(f"{n}: {v:.3f}" for n, v in conditions["validation_return"].items())
            n, what = conditions["bins"], CONDITION_WORDS[conditions["key"]]
            out += [f"The rule per {what} bin (`{conditions['key']}-rules-{n}`) plays {n} bin{'s' if n > 1 else ''}: "
                    f"the first count whose doubling changes its validation return by less than 0.005 (the return "
                    f"by count of bins: {scores}).", ""]
            if "truth" in conditions:
                out += [f"The fill oracle plays each material's best rule per {what} bin; the noise oracle the same "
                        f"per bin of the true `{conditions['truth']['key']}`, which no policy is told.", ""]
        if task in claimed:
            c = claimed[task]
            gap = ("not defined: the oracle's gap is under 0.01 or its interval holds 0" if c["gap_closed"] is None
                   else f"{c['gap_closed']:.2f}")
            out += [f"**The claim** ([`results/claims.json`](claims.json)): {c['learned']['algorithm']}, the "
                    f"algorithm of highest validation return ({c['learned']['validation_return']:.3f}), minus the "
                    f"chosen rule: {diff(c['return_diff'], c['return_diff_ci95'])}; the oracle `{c['oracle']}` "
                    f"minus the chosen rule: {diff(c['oracle_gap'], c['oracle_gap_ci95'])}; share of that gap "
                    f"closed: {gap}.", ""]
        out += _terms_section(rule, [r for r in mine if r["kind"] == "oracle"], learned[:1],
                              [r for r in mine if r["kind"] == "fixed"])
        out += [f"![accuracy against seconds]({_pareto_name(results, task)})", ""]
        if task in TASKS and TASKS[task].core_reports:
            out += _core_section(Path(TASKS[task].core_reports), results.parent)
    return "\n".join(out)


def _terms_section(rule: dict, oracles: list[dict], learned: list[dict], fixed: list[dict]) -> list[str]:
    """Where the return of the chosen rule, the oracles and the best learned row goes (:func:`_return_terms`), and
    each term at its best over the ``fixed`` rules (every shake count at every movement): their best accuracy and
    weight error at the time of the quickest, what the core's hearing leaves to gain from shaking better."""
    out = ["Where the return goes: +1 right and -1 wrong (material), minus half the relative weight error "
           "(weight), minus the cost of the seconds shaken (time).", "",
           "| policy | return | material | weight | time |", "|---|---|---|---|---|"]
    for r in [rule, *oracles, *learned]:
        t = r["return_terms"]
        out.append(f"| {r['policy']} | {r['mean_return']:.3f} | {t['material']:+.3f} | {t['weight']:+.3f} | "
                   f"{t['time']:+.3f} |")
    bound = {k: max(r["return_terms"][k] for r in fixed) for k in ("material", "weight", "time")}
    out.append(f"| bound: each term at its best over the fixed rules | {sum(bound.values()):.3f} | "
               f"{bound['material']:+.3f} | {bound['weight']:+.3f} | {bound['time']:+.3f} |")
    return [*out, "", "The last row takes each term at its best over the fixed rules (every shake count at every "
            "movement): their best accuracy and weight error at the time of one shake. It is "
            f"{sum(bound.values()) - rule['mean_return']:+.3f} over the chosen rule: what this core's hearing leaves "
            "to gain from shaking better, unless mixing movements hears more than any one movement does.", ""]


def _core_section(folder: Path, page_dir: Path) -> list[str]:
    """A task's own sensing core, from its reports in ``folder`` (:class:`~.data.Task`'s ``core_reports``): its
    calibration per gain band on held-out hand-overs, and one shake's accuracy and weight error per noise gain beside
    the paper's Fig. 4, for each core reported; links relative to ``page_dir``."""
    def link(path: Path) -> str:
        return os.path.relpath(path, page_dir)

    calibration = folder / "calibration" / "report.json"
    cal = json.loads(calibration.read_text())
    shakes = list(next(iter(cal["by_gain_band"].values())))
    out = ["### Its sensing core", "",
           f"`{cal['checkpoint']}` (how it is trained and measured: "
           "[docs/paper.md](../docs/paper.md#the-noisy-rooms-core)). Accuracy / 15-bin calibration error of the top "
           "material after k shakes of a held-out hand-over, per "
           f"band of the gain it was recorded at ([`{link(calibration)}`]({link(calibration)})); the goal is an error "
           "of at most 0.05 in every band:", "",
           "| gain | " + " | ".join(f"{k} shake{'' if k == '1' else 's'}" for k in shakes) + " |",
           "|---|" + "---|" * len(shakes)]
    for band, by_k in cal["by_gain_band"].items():
        out.append(f"| {band} | " + " | ".join(f"{by_k[k]['accuracy']:.3f} / {by_k[k]['ece']:.3f}" for k in shakes)
                   + " |")
    files = sorted(folder.glob("fig4-*-core/report.json"))
    reports = {f.parent.name.removeprefix("fig4-").removesuffix("-core"): json.loads(f.read_text()) for f in files}
    unit = next(iter(reports.values()))["target"]["unit"]
    out += ["", "One shake heard alone, on a paper-protocol recording used nowhere else mixed with external noise at "
            "each gain, as the paper's Fig. 4 (its networks, trained again at every gain: above 0.75 accuracy up to "
            "0.15, a weight error of about 6 g at 0.1; 0.91 and 3.5 g at 0, its Table I): "
            + ", ".join(f"[`{link(f)}`]({link(f)})" for f in files), "",
            "| noise gain | " + " | ".join(f"{name} core: accuracy, weight MAE" for name in reports) + " |",
            "|---|" + "---|" * len(reports)]
    for gain in next(iter(reports.values()))["by_noise_gain"]:
        cells = [r["by_noise_gain"][gain] for r in reports.values()]
        out.append(f"| {gain} | " + " | ".join(f"{c['accuracy']:.3f}, {c['mae']:.2f} {unit}" for c in cells) + " |")
    return [*out, ""]


def claims(rows: list[dict], results: Path = RESULTS) -> dict:
    """Per task with learned rows, the claim that a learned agent shakes better than the rules: the learned row of
    the (algorithm, configuration) of highest mean validation return (its search's confirmed best,
    ``results/<task>/search/<algo>.json``), against the chosen rule, and the share of the gap from the rule to the
    oracle of highest return that it closes (None where that gap is under 0.01 or its interval holds 0)."""
    out = {}
    for task in dict.fromkeys(r["task"] for r in rows):
        mine = [r for r in rows if r["task"] == task]
        searched = {}
        for r in mine:
            path = results / task / "search" / f"{r['policy']}.json"
            if r["kind"] == "learned" and path.is_file():
                searched[r["policy"]] = (r, json.loads(path.read_text()))
        if not searched:
            continue
        row, search = max(searched.values(), key=lambda rs: rs[1]["best"]["value"])
        trained = json.loads(next((results / task / row["policy"]).glob("seed*.json")).read_text())
        rule = next(r for r in mine if r["chosen_rule"])
        oracle = max((r for r in mine if r["kind"] == "oracle"), key=lambda r: r["mean_return"])
        gap, (lo, hi) = oracle["return_diff"], oracle["return_diff_ci95"]
        closes = gap >= 0.01 and lo > 0
        out[task] = {"learned": {"algorithm": row["algo"], "policy": row["policy"],
                                 "configuration": trained["conf_file"],
                                 "hyperparams": trained["hyperparams"], "validation_return": search["best"]["value"],
                                 "search_trial": search["best"]["number"]},
                     "rule": rule["policy"], "oracle": oracle["policy"], "rule_return": rule["mean_return"],
                     "oracle_return": oracle["mean_return"], "learned_return": row["mean_return"],
                     "return_diff": row["return_diff"], "return_diff_ci95": row["return_diff_ci95"],
                     "oracle_gap": gap, "oracle_gap_ci95": [lo, hi],
                     "gap_closed": row["return_diff"] / gap if closes else None, "benchmark": row["benchmark"]}
    return out


def _pareto_name(results: Path, task: str) -> str:
    """The plot of ``task``'s rows: ``leaderboard_pareto.png`` for the quiet task, ``leaderboard_pareto_<task>.png``
    for another."""
    return f"{results.name}_pareto.png" if task == TASK else f"{results.name}_pareto_{task}.png"


def page(results: Path = RESULTS) -> list[dict]:
    """Write ``results.json``, ``.md`` and each task's plot (:func:`_pareto_name`) beside ``results`` from its files,
    and ``claims.json`` (:func:`claims`); returns the rows."""
    from ..evaluation.plots import pareto_plot

    rows = leaderboard_rows(results)
    if not rows:
        raise ValueError(f"no {results}/<task>/baselines.json: run `python -m nico_shake_env.jobs.leaderboard "
                         "baselines` first")
    stem = results.parent / results.name
    stem.with_suffix(".json").write_text(json.dumps(rows, indent=1) + "\n")
    claimed = claims(rows, results)
    stem.with_suffix(".md").write_text(_page(rows, results, claimed))
    (results.parent / "claims.json").write_text(json.dumps(claimed, indent=1) + "\n")
    for task in dict.fromkeys(r["task"] for r in rows):
        per_seed = {}  # each learned row's seeds as (mean seconds, accuracy): the plot's spread
        for r in rows:
            if r["task"] == task and r["kind"] == "learned":
                files = sorted((results / task / r["policy"]).glob("seed*.json"))
                episodes = [json.loads(f.read_text())["episodes"] for f in files]
                per_seed[f"{r['policy']} ({r['seeds']} seeds)"] = [(float(np.mean(e["seconds"])),
                                                                    float(np.mean(e["correct"]))) for e in episodes]
        pareto_plot({r["policy"]: r for r in rows if r["task"] == task and r["kind"] not in ("learned", "oracle")},
                    per_seed, results.parent / _pareto_name(results, task))
    return rows


# ---- a policy of the user's --------------------------------------------------------------------------------------

def _user_policy(spec: str, env):
    """``module:Class`` made with ``env`` when its constructor takes an argument, else with none."""
    module, _, name = spec.partition(":")
    if not name:
        raise ValueError(f"--policy {spec!r}: give module:Class, e.g. my_policies:ShakeTwice")
    sys.path.insert(0, ".")  # the user's module, where the command runs
    cls = getattr(importlib.import_module(module), name, None)
    if cls is None or not callable(cls):
        raise ValueError(f"--policy {spec!r}: {module} has no class {name}")
    policy = cls(env) if inspect.signature(cls).parameters else cls()
    for method in ("reset", "act"):
        if not callable(getattr(policy, method, None)):
            raise ValueError(f"--policy {spec!r}: a policy needs reset() and act(obs, info); it has no {method}()")
    policy.name = getattr(policy, "name", None) or name
    return policy


def score(*, model: Path | None = None, policy: str | None = None, name: str | None = None, algo: str | None = None,
          task: str = TASK, trust: bool = False, results: Path = RESULTS) -> dict:
    """The leaderboard row of one policy of the user's on ``task``'s benchmark, paired against the chosen rule of
    ``results/<task>/baselines.json``."""
    from policies import LearnedPolicy

    base_file = results / task / "baselines.json"
    if not base_file.is_file():
        raise ValueError(f"{base_file}: missing; run from the repository's top, or make it with "
                         "`python -m nico_shake_env.jobs.leaderboard baselines`")
    if (model is None) == (policy is None):
        raise ValueError("give one of --model (an SB3 zip) and --policy (module:Class)")
    base = json.loads(base_file.read_text())

    def make(env):
        if model is not None:
            return [LearnedPolicy(model, algo=algo, name=name or "yours", env=env, trust=trust)]
        mine = _user_policy(policy, env)
        mine.name = name or mine.name
        return [mine]

    try:
        runs, made = play_policies(task, make)
    except KeyError as exc:  # a policy of yours asked its info for what the robot does not know
        raise ValueError(f"--policy {policy}: {exc.args[0]}") from None
    (label, episodes), = runs.items()
    bench = {k: base[k] for k in ("benchmark", "benchmark_manifest_sha256")}
    if _plan_of(episodes) != base["plan"]:
        raise ValueError(f"the benchmark's episodes differ from {base_file}'s: make the baselines again")
    chosen = base["chosen_rule"]["name"]
    row = _learned_row(task, label, [{"plan": base["plan"], "seed": 0, "n_timesteps": None, "episodes":
                                      _columns(episodes), "algo": None, **bench}],
                       base["policies"][chosen], base["plan"], chosen, bench, base["cost_per_second"])
    algo_name = getattr(made[label], "algo", None) if model is not None else None
    return {**row, "algo": SB3_NAMES.get(algo_name, algo_name), "kind": getattr(made[label], "kind", "yours")}


@refuses_bad_input
def main(argv: list[str] | None = None):
    parser = ArgumentParser(prog="python -m nico_shake_env.jobs.leaderboard", description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=RESULTS, help="the result files' folder (default: %(default)s)")
    parser.add_argument("--task", default=TASK, help="the env id whose data are played (default: %(default)s)")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("baselines", help="play every rule on the canonical benchmark; write its episodes")
    train = sub.add_parser("train", help="train and play the learned agents, one result file per (algo, seed)")
    train.add_argument("--timesteps", type=int, default=None,
                       help="per agent (default: each yml's n_timesteps, the leaderboard's budget)")
    train.add_argument("--runs", type=Path, default=RUNS, help="where the models are kept (default: %(default)s)")
    train.add_argument("--algos", default=",".join(CONF_FILES), help="comma-separated (default: %(default)s)")
    train.add_argument("--seeds", type=int, default=len(SEEDS), help=f"the first N of {SEEDS} (default: all)")
    train.add_argument("--workers", type=int, default=2, help="agents trained at once, one CPU each")
    train.add_argument("--commit", action="store_true", help="git-commit each result file as it is written")
    train.add_argument("--executor", default="local", choices=EXECUTORS,
                       help="local processes, or Ray tasks (pip install 'nico-shake[scale]')")
    train.add_argument("--ray-address", default=None, help="a running Ray cluster (default: start Ray here)")
    sub.add_parser("page", help="results/leaderboard.json, .md and _pareto.png from the committed files")
    mine = sub.add_parser("score", help="play a policy of yours on the benchmark and print its row")
    mine.add_argument("--model", type=Path, default=None, help="an SB3 model zip")
    mine.add_argument("--algo", default=None, help="its algorithm, if no config.json beside it says")
    mine.add_argument("--trust-pickles", action="store_true", help="load the zip the SB3 way (runs its code)")
    mine.add_argument("--policy", default=None, help="module:Class with reset() and act(obs, info)")
    mine.add_argument("--name", default=None)
    add_json_option(mine)
    args = parser.parse_args(argv)
    if args.command == "baselines":
        result = baselines(args.task)
        path = args.results / args.task / "baselines.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, separators=(",", ":")) + "\n")
        print(f"{len(result['policies'])} rules, {len(result['plan'])} episodes each: {path}; chosen on the "
              f"agent-train data: {result['chosen_rule']['name']}")
    elif args.command == "train":
        at_least("--seeds", args.seeds)
        at_least("--workers", args.workers)
        if args.timesteps is not None:
            at_least("--timesteps", args.timesteps)
        if args.seeds > len(SEEDS):
            raise ValueError(f"--seeds {args.seeds}: the leaderboard's seeds are {SEEDS}")
        algos = args.algos.split(",")
        if unknown := sorted(set(algos) - set(CONF_FILES)):
            raise ValueError(f"--algos: unknown {unknown}; valid: {', '.join(CONF_FILES)}")
        for algo in algos:
            read_hyperparams(conf_file(algo), args.task)  # a bad yml fails now, before hours of training
        jobs = [(args.task, a, s, conf_file(a), args.timesteps, args.runs) for a in algos for s in SEEDS[:args.seeds]
                if not (args.results / args.task / a / f"seed{s}.json").is_file()]
        print(f"{len(jobs)} (algorithm, seed) runs to do")
        written = []
        for result in ordered_map(_train_job, jobs, workers=args.workers, executor=args.executor,
                                  address=args.ray_address):
            path = _write_seed(result, args.results)
            written.append(path)
            mean = float(np.mean(result["episodes"]["ret"]))
            print(f"{path}: mean return {mean:.3f}")
            if args.commit:
                _commit(path, f"leaderboard: {result['task']} {result['policy']} seed {result['seed']} "
                              f"({result['n_timesteps']} steps), mean return {mean:.3f} on the canonical benchmark")
        return written
    elif args.command == "page":
        rows = page(args.results)
        print(f"{len(rows)} rows: {args.results.with_suffix('.json')}, {args.results.with_suffix('.md')}")
        return rows
    else:
        row = score(model=args.model, policy=args.policy, name=args.name, algo=args.algo, trust=args.trust_pickles,
                    task=args.task, results=args.results)
        print(json.dumps(row, indent=1))
        write_json(row, args.json)
        return row


if __name__ == "__main__":
    main()
