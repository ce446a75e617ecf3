"""Resident memory of one env process over a long run: does it stay under 1.5 GiB and stop growing?

    python benchmarks/memory.py [--backend sim|replay] [--dataset data/agent-train] [--steps 2000]

Prints the resident set size (from /proc/self/status) every tenth of the run.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import nico_shake_env  # noqa: F401
from nico_shake_env.cli import ArgumentParser, add_json_option, write_json


def rss_mib() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def main(argv: list[str] | None = None) -> list[float]:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backend", default="sim", choices=("sim", "replay"))
    parser.add_argument("--dataset", type=Path, default=None)
    parser.add_argument("--steps", type=int, default=2000)
    add_json_option(parser)
    args = parser.parse_args(argv)
    env = gym.make("nico_shake_env:NicoShake-v1", backend=args.backend,
                   dataset=str(args.dataset) if args.dataset else None)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    readings = []
    for step in range(1, args.steps + 1):
        action = 0 if rng.random() < 0.3 else int(rng.integers(1, env.action_space.n))
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
        if step % max(args.steps // 10, 1) == 0:
            readings.append(rss_mib())
            print(f"step {step:6d}: {readings[-1]:7.0f} MiB resident")
    env.close()
    print(f"peak {max(readings):.0f} MiB (goal < 1536); growth over the last half "
          f"{readings[-1] - readings[len(readings) // 2]:+.0f} MiB")
    write_json(readings, args.json)
    return readings


if __name__ == "__main__":
    main()
