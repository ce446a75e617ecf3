"""The pictures the jobs write: the learning curve, and the benchmark's trade-off, per-material accuracy and the
learned policy's choice of movements. Every name, count and budget comes from the results, none is typed here."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from nico_shake_env import MATERIALS

__all__ = ["benchmark_plots", "learning_curve"]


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


def _extremes(rows: dict, kind: str) -> list[str]:
    """The first and last policy of ``kind`` by their parameter (``fixed-1`` .. ``fixed-<budget>``)."""
    names = sorted((n for n, r in rows.items() if r["kind"] == kind), key=lambda n: float(n.split("-")[1]))
    return names[:1] + names[-1:] if len(names) > 1 else names


def benchmark_plots(result: dict, commands_by_material: dict[str, Counter] | None, out: Path) -> list[str]:
    """``tradeoff.png``, ``per_material.png`` and, given the learned policy's ``commands_by_material``
    ({material: Counter of (angle_deg, frequency_hz) -> shakes}), ``learned_actions.png`` into ``out``.

    Returns the policies ``per_material.png`` compares: the fewest and most fixed shakes, the most careful
    threshold, the vote rule and the learned policy, as far as the results hold them."""
    plt = _pyplot()
    rows = result["policies"]
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for kind, style in (("fixed", "o"), ("threshold", "-s")):
        pts = sorted((r["mean_shakes"], r["accuracy"]) for r in rows.values() if r["kind"] == kind)
        if pts:
            swept = f"n = 1..{len(pts)}" if kind == "fixed" else "tau swept"
            ax.plot(*zip(*pts, strict=True), style, label=f"{kind} ({swept})")
    for kind, marker in (("vote", "^"), ("random", "x"), ("learned", "*")):
        for name, r in rows.items():
            if r["kind"] == kind:
                ax.plot(r["mean_shakes"], r["accuracy"], marker, markersize=16 if kind == "learned" else 9,
                        label=name)
    ax.set_xlabel("mean shakes per episode")
    ax.set_ylabel("material accuracy")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "tradeoff.png", dpi=90)
    plt.close(fig)

    shown = _extremes(rows, "fixed") + _extremes(rows, "threshold")[-1:]
    shown += [n for n, r in rows.items() if r["kind"] in ("vote", "learned")]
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
