"""What a benchmark writes: a policy's row (:func:`summarise`), the markdown table, and ``benchmark.json``,
``benchmark.md``, ``confusions.json`` and the plots (:mod:`.plots`)."""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path

import numpy as np

from policies import Episode, FillRulePolicy, InfoGainPolicy

from .. import MATERIALS
from ..stats import wilson_interval
from .plots import benchmark_plots

__all__ = ["commands_by_material", "markdown", "summarise", "write"]


def summarise(policy, episodes: list[Episode]) -> dict:
    """The benchmark's row for ``policy`` over its ``episodes``: accuracy with its Wilson interval, weight error,
    mean shakes, seconds and return, and accuracy per material."""
    correct = sum(e.correct for e in episodes)
    errors = [abs(e.predicted_weight_g - e.weight_g) for e in episodes if not math.isnan(e.weight_g)]
    command = getattr(policy, "command", None)  # the one-movement rules'
    return {
        "kind": policy.kind,
        "movement": None if command is None else [command.angle_deg, command.frequency_hz],
        "accuracy": correct / len(episodes),
        "accuracy_ci95": list(wilson_interval(correct, len(episodes))),
        "weight_mae_g": float(np.mean(errors)) if errors else math.nan,
        "mean_shakes": float(np.mean([e.shakes for e in episodes])),
        "mean_seconds": float(np.mean([e.seconds for e in episodes])),
        "mean_return": float(np.mean([e.ret for e in episodes])),
        "episodes": len(episodes),
        "per_material_accuracy": {m: float(np.mean([e.correct for e in episodes if e.material == m]))
                                  for m in MATERIALS if any(e.material == m for e in episodes)},
    }


def markdown(result: dict) -> str:
    """``result``'s tables (:func:`~nico_shake_env.evaluation.analyses.analyse`): the rows by mean return, the
    learned policy's paired differences, the movement headroom, the fill oracle and the verdict."""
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


def write(result: dict, runs: dict[str, list[Episode]], confusions: dict, out: Path) -> None:
    """``benchmark.json``, ``benchmark.md``, ``confusions.json`` and the plots into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    InfoGainPolicy.save_confusions(confusions, out / "confusions.json")
    learned = commands_by_material(runs["learned"]) if "learned" in runs else None
    result["plotted"] = benchmark_plots(result, learned, out)  # the policies per_material.png compares
    (out / "benchmark.json").write_text(json.dumps(result, indent=2) + "\n")
    (out / "benchmark.md").write_text(markdown(result))
