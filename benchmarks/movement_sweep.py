"""Fixed and threshold shaking with every movement of the env's grid: where to shake, apart from when to stop.

    python benchmarks/movement_sweep.py [--dataset data/benchmark] [--model runs/agent/model.zip]

``evaluate.py``'s baselines shake with the paper's movement (0 degrees, 1 Hz). This plays the same
baselines with each (angle, frequency) of the grid on the benchmark's schedule, so a learned policy can be
read against the best single movement too. Prints a Markdown table per movement: accuracy / mean return
(and mean shakes for the threshold rule); with ``--model``, the learned policy's on the same schedule.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import torch  # noqa: E402

import nico_shake_env  # noqa: E402, F401
from jobs.benchmark import agent_env_kwargs, summarise  # noqa: E402
from jobs.data import BENCHMARK  # noqa: E402
from nico_shake_env import ShakeCommand  # noqa: E402
from policies import FixedPolicy, LearnedPolicy, ThresholdPolicy, rollout, schedule  # noqa: E402

FIXED_N = (1, 2, 4, 8)
THRESHOLDS = (0.7, 0.9, 0.98)


def main(argv: list[str] | None = None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", type=Path, default=BENCHMARK.path())
    parser.add_argument("--model", type=Path, default=None, help="a train_agent.py model.zip: plays by its rules")
    parser.add_argument("--episodes-per-capsule", type=int, default=10)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    env = gym.make("nico_shake_env:NicoShake-v0", backend="replay", dataset=str(args.dataset),
                   **agent_env_kwargs(args.model))
    plan = schedule(env.unwrapped.capsule_ids, args.episodes_per_capsule, seed=0)  # evaluate.py's schedule
    moves = sorted({(c.angle_deg, c.frequency_hz) for c in env.unwrapped.commands})
    rows = []
    for angle, freq in moves:
        command = ShakeCommand(angle, freq, 1)
        row = {"angle_deg": angle, "frequency_hz": freq}
        for policy in [FixedPolicy(env, n, command) for n in FIXED_N] + [ThresholdPolicy(env, t, command)
                                                                        for t in THRESHOLDS]:
            row[policy.name] = summarise(policy.kind, rollout(policy, env, plan))
        rows.append(row)
    names = [f"fixed-{n}" for n in FIXED_N] + [f"threshold-{t:g}" for t in THRESHOLDS]
    print("| movement | " + " | ".join(names) + " |\n|" + "---|" * (len(names) + 1))
    for row in rows:
        cells = [f"{row[k]['accuracy']:.3f} / {row[k]['mean_return']:.2f}"
                 + (f" ({row[k]['mean_shakes']:.2f})" if k.startswith("threshold") else "") for k in names]
        print(f"| {row['angle_deg']:g} deg, {row['frequency_hz']:g} Hz | " + " | ".join(cells) + " |")
    if args.model is not None:
        policy = LearnedPolicy(args.model)
        policy.check_spaces(env)
        learned = summarise("learned", rollout(policy, env, plan))
        print(f"\nlearned: accuracy {learned['accuracy']:.3f}, mean return {learned['mean_return']:.3f}, "
              f"{learned['mean_shakes']:.2f} shakes")
        rows.append({"learned": learned})
    env.close()
    return rows


if __name__ == "__main__":
    main()
