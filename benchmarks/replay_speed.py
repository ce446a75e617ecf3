"""Replay speed: shakes per second the replay backend serves, and recording the paper protocol.

    python benchmarks/replay_speed.py [--dataset DIR] [--record-paper]

Without noise a replayed shake is its clips' ids, the audio read only when asked for (a listener that knows
the clip never reads it); with noise every clip is read and mixed. Without ``--dataset`` a small
paper-protocol set is recorded into a temporary folder first. Goals: at least 5,000 replayed shakes per
second without noise; the paper protocol (1080 clips) recorded with 2 workers in at most 45 s.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from nico_shake_env import ShakeCommand
from nico_shake_env.backends import ReplayBackend
from nico_shake_env.cli import ArgumentParser, add_json_option, write_json
from nico_shake_env.record import record


def shakes_per_second(dataset: Path, *, noise_gain: float, n: int = 20_000) -> float:
    replay = ReplayBackend(dataset, seed=0, noise_gain=noise_gain)
    replay.load(replay.capsule_ids[0])
    command = ShakeCommand(0.0, 1.0, 1)
    start = time.perf_counter()
    for _ in range(n):
        replay.shake(command)
    return n / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> dict:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", type=Path)
    parser.add_argument("--record-paper", action="store_true", help="also time the full paper protocol")
    add_json_option(parser)
    args = parser.parse_args(argv)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        dataset = args.dataset or record(Path(tmp) / "small", capsules=["rice-2"], shakes=4, progress=False)
        for gain in (0.0, 0.1):
            results[f"shakes_per_s_noise_{gain}"] = rate = shakes_per_second(dataset, noise_gain=gain)
            print(f"replay, noise gain {gain}: {rate:,.0f} shakes/s (goal >= 5,000)")
        if args.record_paper:
            start = time.perf_counter()
            record(Path(tmp) / "paper", protocol="paper", workers=2, progress=False)
            results["paper_record_s"] = elapsed = time.perf_counter() - start
            print(f"paper protocol, 1080 clips, 2 workers: {elapsed:.0f} s (goal <= 45 s)")
    write_json(results, args.json)
    return results


if __name__ == "__main__":
    main()
