"""Containment stress: does any grain ever leave the capsule?

Every capsule, ``--seeds`` hand-overs each, every movement of the env's grid and the hardest, 2 Hz at 0 and
90 degrees, in a row (two shakes each, the wrist tilting between them). Prints the runs in which a grain ended
outside the interior, the 99.9th percentile grain speed relative to the capsule, and the physics speed.

    python benchmarks/containment.py [--seeds 1]
"""

from __future__ import annotations

import time

import numpy as np

from nico_shake_env import CAPSULES, ShakeCommand
from nico_shake_env.cli import ArgumentParser, add_json_option, write_json
from nico_shake_env.commands import DEFAULT_ANGLES_DEG, DEFAULT_FREQUENCIES_HZ
from nico_shake_env.physics.scene import build_scene
from nico_shake_env.physics.shaker import Shaker, interior_distance
from nico_shake_env.physics.trajectory import plan_shakes

COMMANDS = tuple(ShakeCommand(a, f, 2) for a in DEFAULT_ANGLES_DEG for f in DEFAULT_FREQUENCIES_HZ) + (
    ShakeCommand(0, 2.0, 2), ShakeCommand(90, 2.0, 2))


def main(argv: list[str] | None = None) -> dict:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=1)
    add_json_option(parser)
    args = parser.parse_args(argv)
    escapes, runs, wall, simulated, speeds = [], 0, 0.0, 0.0, []
    for seed in range(args.seeds):
        for capsule in CAPSULES:
            scene = build_scene(capsule)
            shaker = Shaker(scene)
            rng = np.random.default_rng(seed)
            shaker.handover(rng)
            dt = scene.model.opt.timestep
            for command in COMMANDS:
                plan = plan_shakes(command, wrist_now_rad=shaker.wrist_rad, dt=dt, rng=rng)
                start = time.perf_counter()
                log = shaker.run(plan)
                wall += time.perf_counter() - start
                simulated += log.steps * dt
                speeds.append(np.percentile(log.grain_speed, 99.9))
                runs += 1
                shell = scene.shell
                if interior_distance(shaker.grain_positions(), shell.inner_radius, shell.inner_half_length).max() > 0:
                    escapes.append((capsule.id, seed, command))
                    print("escape:", capsule.id, "seed", seed, command)
                    break
    print(f"{len(escapes)} escapes in {runs} runs; grain speed p99.9 {max(speeds):.2f} m/s; "
          f"physics {simulated / wall:.1f}x real time")
    result = {"escapes": len(escapes), "runs": runs}
    write_json(result, args.json)
    return result


if __name__ == "__main__":
    main()
