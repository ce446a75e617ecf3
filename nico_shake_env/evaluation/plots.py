"""The pictures the jobs write: the learning curve, and the benchmark's trade-off, per-material accuracy and the
learned policy's choice of movements. Every name, count and budget comes from the results, none is typed here."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from nico_shake_env import MATERIALS

__all__ = ["benchmark_plots", "learning_curve", "pareto_front", "pareto_plot"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def learning_curve(curve: list, path: Path) -> None:
    """``curve``: [(timesteps, accuracy, mean shakes, mean return)] of the evaluations, as three panels."""
    plt = _pyplot()
    steps, accuracy, shakes, reward = (np.array(c) for c in zip(*curve, strict=True))
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.2))
    for ax, values, label in zip(axes, (reward, accuracy, shakes), ("mean return", "accuracy", "mean shakes"),
                                 strict=True):
        ax.plot(steps, values, marker="o")
        ax.set_xlabel("timesteps")
        ax.set_title(label)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _save_tradeoff(plt, fig, ax, path: Path) -> None:
    """Label an accuracy-against-seconds plot and write it."""
    ax.set_xlabel("mean seconds of shaking per episode")
    ax.set_ylabel("material accuracy")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def pareto_front(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The (cost, accuracy) points no other point beats on both (less cost, more accuracy), by cost."""
    front: list[tuple[float, float]] = []
    for cost, acc in sorted(points, key=lambda p: (p[0], -p[1])):
        if not front or acc > front[-1][1]:
            front.append((cost, acc))
    return front


def benchmark_plots(result: dict, commands_by_material: dict[str, Counter] | None, out: Path) -> list[str]:
    """``tradeoff.png`` (accuracy against mean seconds: every rule, each kind's front, the learned policy),
    ``per_material.png`` and, given the learned policy's ``commands_by_material`` ({material: Counter of
    (angle_deg, frequency_hz) -> shakes}), ``learned_actions.png`` into ``out``.

    Returns the policies ``per_material.png`` compares: one and all the budget's shakes at the paper's movement,
    the best rule chosen on the agent's data, information gain and the learned policy, as far as results hold them.
    """
    plt = _pyplot()
    rows = result["policies"]
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for kind, color in (("fixed", "tab:blue"), ("threshold", "tab:orange"), ("sprt", "tab:red"), ("vote", "tab:green"),
                        ("rounds", "tab:purple")):
        pts = [(r["mean_seconds"], r["accuracy"]) for r in rows.values() if r["kind"] == kind]
        if pts:
            ax.plot(*zip(*pts, strict=True), ".", color=color, alpha=0.35)
            ax.plot(*zip(*pareto_front(pts), strict=True), "-", color=color, label=f"{kind}, front over movements")
    for kind, marker in (("infogain", "D"), ("fill-rules", "s"), ("random", "x"), ("learned", "*")):
        for name, r in rows.items():
            if r["kind"] == kind:
                ax.plot(r["mean_seconds"], r["accuracy"], marker, color="red" if kind == "learned" else "black",
                        markersize=16 if kind == "learned" else 8, label=name)
    best = (result.get("best_rule") or {}).get("name")
    if best in rows:
        ax.plot(rows[best]["mean_seconds"], rows[best]["accuracy"], "o", mfc="none", mec="black", markersize=12,
                label=f"best rule on the agent's data: {best}")
    _save_tradeoff(plt, fig, ax, out / "tradeoff.png")

    budget = max((int(n.split("@")[0].split("-")[1]) for n, r in rows.items() if r["kind"] == "fixed"), default=1)
    wanted = ["fixed-1@0deg-1Hz", f"fixed-{budget}@0deg-1Hz", best, "infogain", "learned"]
    shown = list(dict.fromkeys(n for n in wanted if n in rows))
    fig, ax = plt.subplots(figsize=(8, 3.5))
    width = 0.8 / len(shown)
    for k, name in enumerate(shown):
        acc = rows[name]["per_material_accuracy"]
        ax.bar(np.arange(len(MATERIALS)) + k * width, [acc.get(m, np.nan) for m in MATERIALS], width, label=name)
    ax.set_xticks(np.arange(len(MATERIALS)) + 0.4 - width / 2, MATERIALS, rotation=30)
    ax.set_ylabel("accuracy")
    ax.legend(fontsize=7, ncol=len(shown))
    fig.tight_layout()
    fig.savefig(out / "per_material.png", dpi=90)
    plt.close(fig)

    moves = sorted({k for c in (commands_by_material or {}).values() for k in c})
    if moves:
        materials = [m for m in MATERIALS if m in commands_by_material]
        grid = np.array([[commands_by_material[m][mv] for mv in moves] for m in materials], dtype=float)
        grid /= np.maximum(grid.sum(axis=1, keepdims=True), 1)
        fig, ax = plt.subplots(figsize=(max(4.5, 1.2 + 0.7 * len(moves)), 4))
        ax.imshow(grid, cmap="viridis", vmin=0, vmax=1, aspect="auto")
        ax.set_xticks(range(len(moves)), [f"{a:g} deg\n{f:g} Hz" for a, f in moves], fontsize=7)
        ax.set_yticks(range(len(materials)), materials, fontsize=8)
        ax.set_title("learned policy: share of shakes per movement", fontsize=9)
        fig.tight_layout()
        fig.savefig(out / "learned_actions.png", dpi=90)
        plt.close(fig)
    return shown


def pareto_plot(rules: dict, learned: dict[str, list[tuple[float, float]]], path: Path) -> None:
    """Accuracy against mean seconds: each rule kind's front over ``rules`` (rows by name), and the learned
    agents (``{label: [(mean seconds, accuracy) per run]}``) as their median with interquartile bars per label."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for kind, color in (("fixed", "tab:blue"), ("threshold", "tab:orange"), ("sprt", "tab:red"), ("vote", "tab:green"),
                        ("rounds", "tab:purple")):
        pts = [(r["mean_seconds"], r["accuracy"]) for r in rules.values() if r["kind"] == kind]
        if pts:
            ax.plot(*zip(*pareto_front(pts), strict=True), "-o", color=color, markersize=3, label=f"{kind} front")
    for name, r in rules.items():
        if r["kind"] in ("infogain", "fill-rules"):
            ax.plot(r["mean_seconds"], r["accuracy"], "D" if r["kind"] == "infogain" else "s", color="black",
                    label=name)
    for label, pts in learned.items():
        x, y = np.array(pts).T
        (x0, x1, x2), (y0, y1, y2) = np.percentile(x, [25, 50, 75]), np.percentile(y, [25, 50, 75])
        ax.errorbar(x1, y1, xerr=[[x1 - x0], [x2 - x1]], yerr=[[y1 - y0], [y2 - y1]], fmt="*", markersize=12,
                    label=label)
    _save_tradeoff(plt, fig, ax, path)
