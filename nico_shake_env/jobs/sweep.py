"""``python -m nico_shake_env.jobs.sweep``: the learned-versus-rules claim over training seeds and benchmark data
seeds, and the trade-off over shaking costs.

    python -m nico_shake_env.jobs.sweep --seeds 5 --data-seeds 2 [--costs 0.05,0.1,0.2] [--timesteps N]
                                        [--workers 2] [--conf-file YML] [--executor ray [--ray-address ADDR]]

Trains one agent per (shaking cost, training seed) on the plan's agent data (resumable: a seed whose
``model.zip`` exists is not trained again), chooses the rules once on the agent's data at the task's cost (the
env's default, 0.05), then plays every rule and every agent on each benchmark data seed's episodes, and the agents
at the task's cost on their own training data too (what of their return there holds on grasps they never heard).
Writes to ``--out``: ``sweep.json`` (per run, the learned policy's row, its paired differences against the best
rule and the hindsight-best rule, the verdict, and its return on the agent's data; over runs, mean and IQM with
bootstrap intervals, and the paired differences with an interval that resamples training seeds and grasps alike;
per data seed, what knowing the fill is worth to the rules and what hearing it is,
:func:`nico_shake_env.evaluation.analyses.fill_oracle`), ``sweep.md`` and ``pareto.png`` (accuracy against mean
seconds: the learned agents at each cost against the rules' fronts).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import torch

from ..cli import ArgumentParser, at_least, refuses_bad_input
from ..evaluation.analyses import analyse, choose_rules, fill_oracle
from ..evaluation.play import learned_rows, measure
from ..evaluation.plots import pareto_plot
from ..parallel import EXECUTORS, ordered_map
from ..stats import seed_summary, seeds_and_grasps_bootstrap
from .cli import parse_pairs
from .data import AGENT, BENCHMARK, DATA_ROOT, PlannedDataset, ensure_dataset
from .zoo import ENV_ID

__all__ = ["benchmark_data", "main"]

TASK_COST = 0.05  # the env's default shaking cost: the task every policy is measured at


def benchmark_data(k: int) -> PlannedDataset:
    """The ``k``-th benchmark data seed of the plan (k = 0 is :data:`nico_shake_env.jobs.data.BENCHMARK`)."""
    return BENCHMARK if k == 0 else replace(BENCHMARK, name=f"benchmark-{k}", seed=BENCHMARK.seed + k)


def _train(job: tuple) -> Path:
    """One agent: (seed, cost, out, agent data, timesteps, env kwargs, conf file) -> its model.zip (trained unless it
    exists)."""
    from .train import train

    seed, cost, out, data, timesteps, env_kwargs, conf = job
    if (out / "model.zip").is_file():
        return out / "model.zip"
    return train(seed=seed, out=out, dataset=data, timesteps=timesteps, conf=conf,
                 env_kwargs={**env_kwargs, "cost_per_second": cost}, progress_bar=False)


def _run_row(result: dict, on_agent_data: dict) -> dict:
    rows, paired, v = result["policies"], result["paired"], result["verdict"]
    best, hindsight = v["best_rule"], v["hindsight_best"]
    return {"learned": rows["learned"], "best_rule": best, "hindsight_best": hindsight,
            "vs_best_rule": paired[best], "vs_hindsight_best": paired[hindsight], "verdict": v,
            "mean_return_on_agent_data": on_agent_data["mean_return"]}


def _costs(text: str) -> list[float]:
    """``--costs``: comma-separated shaking costs, finite numbers >= 0."""
    try:
        costs = [float(c) for c in text.split(",")]
    except ValueError:
        costs = []
    if not costs or not all(math.isfinite(c) and c >= 0 for c in costs):
        raise ValueError(f"--costs must be comma-separated finite numbers >= 0 (costs per second), got {text!r}")
    return costs


@refuses_bad_input
def main(argv: list[str] | None = None) -> dict:
    parser = ArgumentParser(prog="python -m nico_shake_env.jobs.sweep", description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="training seeds (default: %(default)s)")
    parser.add_argument("--data-seeds", type=int, default=2, help="benchmark data seeds (default: %(default)s)")
    parser.add_argument("--costs", default=f"{TASK_COST:g},0.1,0.2", help="shaking costs to train at (Pareto plot)")
    parser.add_argument("--cost-seeds", type=int, default=2,
                        help="training seeds at the costs other than the task's (default: %(default)s)")
    parser.add_argument("--timesteps", type=int, default=None, help="default: n_timesteps of the hyperparams")
    parser.add_argument("--episodes-per-handover", type=int, default=4)
    parser.add_argument("--conf-file", type=Path, default=None,
                        help="rl-zoo3 hyperparameters to train with (default: hyperparams/ppo.yml here)")
    parser.add_argument("--workers", type=int, default=2, help="agents trained at once, one CPU each")
    parser.add_argument("--executor", default="local", choices=EXECUTORS,
                        help="local processes, or Ray tasks (pip install 'nico-shake[scale]')")
    parser.add_argument("--ray-address", default=None, help="a running Ray cluster (default: start Ray here)")
    parser.add_argument("--data-root", type=Path, default=DATA_ROOT)
    parser.add_argument("--agent-data", type=Path, default=None, help="default: the plan's, under --data-root")
    parser.add_argument("--benchmark-data", default=None,
                        help="comma-separated folders, one per data seed (default: the plan's, under --data-root)")
    parser.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                        help="more of the task's arguments, for training and benchmark alike (not the cost)")
    parser.add_argument("--out", type=Path, default=Path("runs/sweep"))
    args = parser.parse_args(argv)
    for option in ("seeds", "data_seeds", "workers", "episodes_per_handover"):
        at_least(f"--{option.replace('_', '-')}", getattr(args, option))
    at_least("--cost-seeds", args.cost_seeds, minimum=0)
    if args.timesteps is not None:
        at_least("--timesteps", args.timesteps)
    costs = _costs(args.costs)
    torch.set_num_threads(1)
    if TASK_COST not in costs:
        costs.insert(0, TASK_COST)
    extra = parse_pairs(args.env_kwargs)
    if "cost_per_second" in extra:
        parser.error("--env-kwargs: the costs are --costs; the task's is the env's default")
    agent_data = args.agent_data or ensure_dataset(AGENT, args.data_root)
    jobs = [(seed, cost, args.out / f"cost{cost:g}" / f"seed{seed}", agent_data, args.timesteps, extra, args.conf_file)
            for cost in costs for seed in range(args.seeds if cost == TASK_COST else min(args.seeds, args.cost_seeds))]
    paths = list(ordered_map(_train, jobs, workers=args.workers, executor=args.executor, address=args.ray_address))
    datas = ([Path(p) for p in args.benchmark_data.split(",")] if args.benchmark_data else
             [ensure_dataset(benchmark_data(k), args.data_root) for k in range(args.data_seeds)])
    models = {f"learned@cost{cost:g}/seed{seed}": path for (seed, cost, *_), path in zip(jobs, paths, strict=True)}
    task = {"env_id": f"nico_shake_env:{ENV_ID}", **{k: v for k, v in extra.items() if k != "capsules"},
            "cost_per_second": TASK_COST}
    confusions, best_rule = choose_rules(agent_data, task, episodes=args.episodes_per_handover, seed=1)
    claimed = {n: p for n, p in models.items() if n.startswith(f"learned@cost{TASK_COST:g}/")}
    there = learned_rows(agent_data, task, claimed, episodes=args.episodes_per_handover, seed=1)
    runs, fronts, oracles = [], None, []
    pooled = {"best_rule": {n: [] for n in claimed}, "hindsight_best": {n: [] for n in claimed}}  # per-episode diffs
    grasps = []  # (data seed, capsule, hand-over) of each pooled episode
    for k, data in enumerate(datas):
        rows, episodes, plan = measure(data, agent_data, task, confusions, best_rule, models,
                                       episodes=args.episodes_per_handover)
        fronts = fronts or {n: r for n, r in rows.items() if r["kind"] != "learned"}
        grasps += [(k, capsule, handover) for capsule, handover, _ in plan]
        oracles.append({"data_seed": k, **fill_oracle(episodes, best_rule)})
        for name in models:
            cost, seed = name.split("@cost")[1].split("/seed")
            result, _ = analyse(rows, episodes, plan, best_rule, learned=name)
            row = {}
            if name in claimed:
                row = _run_row(result, there[name])
                for against, diffs in pooled.items():
                    diffs[name] += [a.ret - b.ret for a, b in zip(episodes[name], episodes[row[against]], strict=True)]
            runs.append({"cost": float(cost), "seed": int(seed), "data_seed": k, "accuracy": rows[name]["accuracy"],
                         "mean_seconds": rows[name]["mean_seconds"], "mean_return": rows[name]["mean_return"], **row})
    claim = [r for r in runs if r["cost"] == TASK_COST]
    summary = {
        "runs": len(claim), "training_seeds": args.seeds, "data_seeds": len(datas), "best_rule": best_rule,
        "learned_mean_return": seed_summary([r["mean_return"] for r in claim]),
        "learned_accuracy": seed_summary([r["accuracy"] for r in claim]),
        # each agent on its own training data, and how much of that it loses on a benchmark's grasps
        "learned_mean_return_on_agent_data": seed_summary([row["mean_return"] for row in there.values()]),
        "return_lost_on_benchmark": seed_summary([r["mean_return_on_agent_data"] - r["mean_return"] for r in claim]),
        "return_diff_vs_best_rule": seed_summary([r["vs_best_rule"]["return_diff"] for r in claim]),
        "return_diff_vs_hindsight_best": seed_summary([r["vs_hindsight_best"]["return_diff"] for r in claim]),
        "runs_whose_paired_interval_is_above_0": sum(r["vs_best_rule"]["return_diff_ci95"][0] > 0 for r in claim),
        "runs_whose_verdict_holds": sum(r["verdict"]["holds"] for r in claim),
        "fill_oracle": oracles,  # per data seed: what knowing the fill is worth to the rules
        # over training seeds and grasps at once: what a new agent would gain on new grasps of new recordings
        **{f"pooled_return_diff_vs_{against}": _pooled(diffs, grasps) for against, diffs in pooled.items()},
    }
    args.out.mkdir(parents=True, exist_ok=True)
    points = {cost: [(r["mean_seconds"], r["accuracy"]) for r in runs if r["cost"] == cost] for cost in costs}
    pareto_plot(fronts, points, args.out / "pareto.png")
    out = {"summary": summary, "runs": runs, "task": task, "costs": costs}
    (args.out / "sweep.json").write_text(json.dumps(out, indent=2) + "\n")
    (args.out / "sweep.md").write_text(_markdown(summary, claim))
    print(_markdown(summary, claim))
    return out


def _pooled(diffs: dict[str, list[float]], grasps: list[tuple]) -> dict:
    mean, ci = seeds_and_grasps_bootstrap(list(diffs.values()), grasps, [g[:2] for g in grasps])
    return {"mean": mean, "ci95": list(ci)}


def _markdown(summary: dict, claim: list[dict]) -> str:
    def fmt(s: dict) -> str:
        return (f"{s['mean']:+.3f} [{s['mean_ci95'][0]:+.3f}, {s['mean_ci95'][1]:+.3f}] (IQM {s['iqm']:+.3f} "
                f"[{s['iqm_ci95'][0]:+.3f}, {s['iqm_ci95'][1]:+.3f}])")

    lines = [f"{summary['runs']} runs ({summary['training_seeds']} training seeds x {summary['data_seeds']} benchmark "
             f"data seeds); best rule chosen on the agent's data: {summary['best_rule']['name']}", "",
             "| over runs (mean [95 % CI], IQM [95 % CI]) | |", "|---|---|",
             f"| learned mean return | {fmt(summary['learned_mean_return'])} |",
             f"| learned accuracy | {fmt(summary['learned_accuracy'])} |",
             f"| learned mean return on its own training data | {fmt(summary['learned_mean_return_on_agent_data'])} |",
             f"| return lost from there to the benchmark | {fmt(summary['return_lost_on_benchmark'])} |",
             f"| best rule's mean return on the agent's data | {summary['best_rule']['mean_return_there']:+.3f} |",
             f"| return, learned minus best rule | {fmt(summary['return_diff_vs_best_rule'])} |",
             f"| return, learned minus hindsight-best rule | {fmt(summary['return_diff_vs_hindsight_best'])} |",
             *(f"| return, learned minus {what}, resampling training seeds and grasps | {p['mean']:+.3f} "
               f"[{p['ci95'][0]:+.3f}, {p['ci95'][1]:+.3f}] |"
               for what, p in (("best rule", summary["pooled_return_diff_vs_best_rule"]),
                               ("hindsight-best rule", summary["pooled_return_diff_vs_hindsight_best"]))),
             f"| runs whose paired interval against the best rule is above 0 | "
             f"{summary['runs_whose_paired_interval_is_above_0']} of {summary['runs']} |",
             f"| runs whose verdict holds | {summary['runs_whose_verdict_holds']} of {summary['runs']} |",
             *(f"| data seed {o['data_seed']}: fill oracle (each material with its best rule on the agent's data) "
               f"minus best rule; the rule per fill heard | {o['fill_oracle']:.3f} - {o['best_rule']:.3f} = "
               f"{o['gap']:+.3f}; {o['fill-rules']:.3f} |" for o in summary["fill_oracle"]), "",
             "| seed | data seed | return | accuracy | vs best rule | 95 % CI | hindsight best | vs it |",
             "|---|---|---|---|---|---|---|---|"]
    for r in claim:
        b, h = r["vs_best_rule"], r["vs_hindsight_best"]
        lines.append(f"| {r['seed']} | {r['data_seed']} | {r['mean_return']:.3f} | {r['accuracy']:.3f} | "
                     f"{b['return_diff']:+.3f} | [{b['return_diff_ci95'][0]:+.3f}, {b['return_diff_ci95'][1]:+.3f}] | "
                     f"{r['hindsight_best']} | {h['return_diff']:+.3f} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
