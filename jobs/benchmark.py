"""``python evaluate.py --model PATH --out DIR``: every policy on the same schedule, learned versus fixed.

The benchmark replays its own dataset of the data plan (:data:`jobs.data.BENCHMARK`), recorded from the
simulator under ``--data-root`` on first use, disjoint from the sensing core's and the agent's data.
Each capsule is played equally often and every policy sees the same (capsule, seed) schedule.

Writes ``benchmark.json``, ``benchmark.md`` and PNG plots: accuracy against mean shakes
(``tradeoff.png``), per-material accuracy (``per_material.png``) and the learned policy's choice of
movements per material (``learned_actions.png``); with ``--noise-gains`` one set per gain (``g0.1/`` ...).
"""

from __future__ import annotations

import argparse
import json
import math
from collections import Counter
from pathlib import Path

import numpy as np

from nico_shake_env import MATERIALS
from nico_shake_env.backends import ReplayBackend
from policies import Episode, FixedPolicy, LearnedPolicy, RandomPolicy, ThresholdPolicy, VotePolicy, rollout, schedule

from .data import BENCHMARK, DATA_ROOT, ensure_dataset
from .plots import benchmark_plots

__all__ = ["THRESHOLDS", "agent_env_kwargs", "main", "run_benchmark", "summarise"]

THRESHOLDS = (0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 0.99, 0.995)


def wilson_ci(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion."""
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (centre - half, centre + half)


def summarise(kind: str, episodes: list[Episode]) -> dict:
    """The benchmark's row for one policy."""
    correct = sum(e.correct for e in episodes)
    errors = [abs(e.predicted_weight_g - e.weight_g) for e in episodes if not math.isnan(e.weight_g)]
    return {
        "kind": kind,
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


def _policies(env, model: Path | None):
    yield from (FixedPolicy(env, n) for n in range(1, env.unwrapped.shake_budget + 1))
    yield from (ThresholdPolicy(env, tau) for tau in THRESHOLDS)
    yield VotePolicy(env)
    yield RandomPolicy(env, seed=0)
    if model is not None:
        learned = LearnedPolicy(model)
        learned.check_spaces(env)
        yield learned


def run_benchmark(env, plan, *, model: Path | None) -> tuple[dict, dict[str, list[Episode]]]:
    """All policies on ``plan``; returns (``{"policies": {name: row}, "schedule": plan}``, episodes by name)."""
    rows, runs = {}, {}
    for policy in _policies(env, model):
        runs[policy.name] = episodes = rollout(policy, env, plan)
        rows[policy.name] = summarise(policy.kind, episodes)
    return {"policies": rows, "schedule": [list(p) for p in plan]}, runs


def verdict(rows: dict) -> dict:
    """The goal: the learned policy within 0.02 of the best fixed accuracy with at most half its shakes,
    and on or above the threshold rule's curve (accuracy at least the curve's, interpolated at its shakes)."""
    if "learned" not in rows:
        return {}
    fixed = [r for r in rows.values() if r["kind"] == "fixed"]
    best = max(fixed, key=lambda r: (r["accuracy"], -r["mean_shakes"]))
    learned = rows["learned"]
    curve = sorted((r["mean_shakes"], r["accuracy"]) for r in rows.values() if r["kind"] == "threshold")
    xs, ys = zip(*curve, strict=True)
    on_curve = float(np.interp(learned["mean_shakes"], xs, np.maximum.accumulate(ys)))
    return {
        "best_fixed_accuracy": best["accuracy"], "best_fixed_mean_shakes": best["mean_shakes"],
        "learned_accuracy": learned["accuracy"], "learned_mean_shakes": learned["mean_shakes"],
        "accuracy_within_0.02": learned["accuracy"] >= best["accuracy"] - 0.02,
        "at_most_half_the_shakes": learned["mean_shakes"] <= best["mean_shakes"] / 2,
        "threshold_curve_accuracy_at_learned_shakes": on_curve,
        "on_or_above_threshold_curve": learned["accuracy"] >= on_curve - 1e-9,
    }


def markdown(result: dict) -> str:
    lines = ["| policy | kind | accuracy | 95 % CI | weight MAE (g) | mean shakes | mean seconds | mean return |",
             "|---|---|---|---|---|---|---|---|"]
    for name, r in result["policies"].items():
        lo, hi = r["accuracy_ci95"]
        lines.append(f"| {name} | {r['kind']} | {r['accuracy']:.3f} | {lo:.3f}-{hi:.3f} | {r['weight_mae_g']:.2f} | "
                     f"{r['mean_shakes']:.2f} | {r['mean_seconds']:.2f} | {r['mean_return']:.3f} |")
    if result.get("verdict"):
        lines += ["", "Goal: " + ", ".join(f"{k} = {v:.3f}" if isinstance(v, float) else f"{k} = {v}"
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
    """The env arguments the agent was trained with (its ``config.json``), except where its data came from:
    the benchmark plays every policy by the rules the agent learned."""
    config = None if model is None else Path(model).parent / "config.json"
    if config is None or not config.is_file():
        return {}
    kwargs = json.loads(config.read_text()).get("env_kwargs", {})
    return {k: v for k, v in kwargs.items() if k not in ("backend", "dataset", "noise_gain", "noise_dir", "capsules")}


def _check_benchmark_data(env, data: Path) -> None:
    """Refuse a benchmark that would flatter: clips heard twice in an episode, or the core's own training clips."""
    if not isinstance(env.backend, ReplayBackend):
        raise SystemExit(f"the benchmark replays a dataset; this env's backend is {env.backend.name!r}")
    fresh = env.backend.repetitions()
    if fresh < env.shake_budget:
        raise SystemExit(f"{data} holds only {fresh} clips of some capsule's movement, fewer than the shake budget "
                         f"({env.shake_budget}): a fixed policy would hear clips twice; record more hand-overs")
    trained_on = (getattr(env.sensing, "fingerprint", None) or {}).get("data_sha256")
    if trained_on is not None and trained_on == env.backend.dataset.manifest_sha256:
        raise SystemExit(f"{data} is the dataset the sensing core was trained on: benchmark on other clips")


def main(argv: list[str] | None = None) -> dict:
    import gymnasium as gym
    import torch

    import nico_shake_env  # noqa: F401  (registers NicoShake-v0)

    parser = argparse.ArgumentParser(prog="evaluate.py", description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=None, help="a train_agent.py model.zip (optional)")
    parser.add_argument("--out", type=Path, default=Path("runs/benchmark"))
    parser.add_argument("--dataset", type=Path, default=None,
                        help="replay dataset (default: the plan's benchmark under --data-root, recorded if missing)")
    parser.add_argument("--data-root", type=Path, default=DATA_ROOT, help="folder of the plan's datasets")
    parser.add_argument("--episodes-per-capsule", type=int, default=10)
    parser.add_argument("--capsules", default=None, help="comma-separated ids (default: all the dataset holds)")
    parser.add_argument("--noise-gains", default="0", help="comma-separated external noise gains, e.g. 0,0.05,0.1")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    data = args.dataset or ensure_dataset(BENCHMARK, args.data_root)
    trained_with = agent_env_kwargs(args.model)
    results = {}
    for gain in (float(g) for g in args.noise_gains.split(",")):
        env = gym.make("nico_shake_env:NicoShake-v0", backend="replay", dataset=str(data), noise_gain=gain,
                       capsules=args.capsules.split(",") if args.capsules else None, **trained_with)
        _check_benchmark_data(env.unwrapped, data)
        plan = schedule(env.unwrapped.capsule_ids, args.episodes_per_capsule, seed=args.seed)
        result, runs = run_benchmark(env, plan, model=args.model)
        env.close()
        result["noise_gain"] = gain
        result["env_kwargs"] = trained_with  # the agent's rules every policy played by (its config.json)
        result["verdict"] = verdict(result["policies"])
        out = args.out if gain == 0 else args.out / f"g{gain:g}"
        out.mkdir(parents=True, exist_ok=True)
        learned = commands_by_material(runs["learned"]) if "learned" in runs else None
        result["plotted"] = benchmark_plots(result, learned, out)  # the policies per_material.png compares
        (out / "benchmark.json").write_text(json.dumps(result, indent=2) + "\n")
        (out / "benchmark.md").write_text(markdown(result))
        print(f"noise gain {gain:g}:\n{markdown(result)}")
        results[gain] = result
    return results
