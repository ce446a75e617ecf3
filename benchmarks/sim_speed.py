"""Simulated seconds per wall second of the simulator, on one core, with its breakdown.

One 1 Hz shake of each material (sample 2), after a hand-over that is not timed, repeated ``--repeats``
times. The goal is at least 10x real time (the robot itself runs at 1x).

    python benchmarks/sim_speed.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, as the goal says

import numpy as np  # noqa: E402

from nico_shake_env import CAPSULES, MATERIALS, ShakeCommand  # noqa: E402
from nico_shake_env.backends import SimBackend  # noqa: E402


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    backend = SimBackend(seed=0)
    stages: dict[str, list[float]] = {}
    audio_s = 0.0
    print(f"{'material':10s} {'x real time':>12s}")
    for material in MATERIALS:
        capsule = next(c for c in CAPSULES if c.material == material and c.id.endswith("-2"))
        backend.load(capsule)
        wall = 0.0
        for _ in range(args.repeats):
            rec = backend.shake(ShakeCommand(0.0, 1.0, 1))
            for k, v in backend.timings.items():
                stages.setdefault(k, []).append(v)
            wall += sum(backend.timings.values())
            audio_s += len(rec.audio) / rec.sample_rate
        print(f"{material:10s} {args.repeats * 1.0 / wall:12.1f}")
    total = sum(sum(v) for v in stages.values())
    print(f"overall: {audio_s / total:.1f}x real time (goal >= 10x)")
    for k, v in stages.items():
        print(f"  {k:14s} {1000 * np.mean(v):6.1f} ms per 1 s shake ({100 * sum(v) / total:4.1f} %)")
    backend.close()
    return {k: float(np.mean(v)) for k, v in stages.items()} | {"realtime_factor": audio_s / total}


if __name__ == "__main__":
    main()
