"""NicoShake-v1 steps per second in one process on one core, single-shake actions, with where the time goes.

    python benchmarks/env_speed.py [--steps 300]

Goals: at least 5 steps/s on the sim backend, at least 500 on the replay backend.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

import nico_shake_env  # noqa: E402, F401
from nico_shake_env.cli import ArgumentParser, add_json_option, write_json
from nico_shake_env.record import record  # noqa: E402

CAPSULES = ["coins-2", "rice-2", "sand-2"]


def steps_per_second(env: gym.Env, steps: int) -> tuple[float, dict]:
    """Single-shake actions (1 Hz), committing when the budget runs out; returns (steps/s, time split)."""
    inner = env.unwrapped
    shake_action = 1 + inner.commands.index(nico_shake_env.ShakeCommand(0.0, 1.0, 1))
    spent = {"backend": 0.0, "sensing": 0.0}
    backend_shake = inner.backend.shake

    def timed(name, fn):
        def wrapper(*a, **k):
            t = time.perf_counter()
            out = fn(*a, **k)
            spent[name] += time.perf_counter() - t
            return out
        return wrapper

    inner.backend.shake = timed("backend", backend_shake)
    inner.sensing.update_encoded = timed("sensing", inner.sensing.update_encoded)
    inner.sensing.encode = timed("sensing", inner.sensing.encode)
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(shake_action)
        if terminated or truncated:
            env.reset()
    total = time.perf_counter() - start
    split = {k: v / total for k, v in spent.items()}
    split["env"] = 1 - sum(split.values())
    return steps / total, split


def main(argv: list[str] | None = None) -> dict:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    add_json_option(parser)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        dataset = record(Path(tmp) / "grid", protocol="grid", capsules=CAPSULES, shakes=18, handovers=1,
                         progress=False)
        for backend, steps in (("sim", max(20, args.steps // 15)), ("replay", args.steps * 5)):
            env = gym.make("nico_shake_env:NicoShake-v1", backend=backend, capsules=CAPSULES,
                           dataset=dataset if backend == "replay" else None)
            rate, split = steps_per_second(env, steps)
            env.close()
            results[backend] = rate
            goal = 5 if backend == "sim" else 500
            print(f"{backend:6s} {rate:8.1f} steps/s (goal >= {goal}); time: "
                  + ", ".join(f"{k} {100 * v:.0f} %" for k, v in split.items()))
    write_json(results, args.json)
    return results


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
