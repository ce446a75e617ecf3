"""Simulated seconds per CPU second of the simulator, on one core, with its breakdown per stage and per movement.

For each material (sample 2): a first hand-over that is not timed (it compiles the scene), then one shake at
every movement of the env's grid (angles x frequencies, count 1, the wrist tilting between angles as the env
would), then a second, timed hand-over, as an episode starts with one. Times are CPU seconds of this process
(``time.process_time``, so other jobs on the machine do not count); wall seconds are printed next to them.
With ``--physics-stages`` it splits one MuJoCo step into MuJoCo's own stages (its timers, read through a
Python clock callback that adds about a microsecond per stage, so the shares are approximate). With
``--headroom`` it also counts the shakes that reach full scale (|x| >= 1) over every capsule at every
movement of the grid (one hand-over per capsule), the goal being at most 1 %.

    OMP_NUM_THREADS=1 python benchmarks/sim_speed.py [--repeats 1] [--physics-stages] [--headroom]
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, as the goal says

import itertools  # noqa: E402

import numpy as np  # noqa: E402

from nico_shake_env import CAPSULES, MATERIALS, ShakeCommand  # noqa: E402
from nico_shake_env.backends import SimBackend  # noqa: E402
from nico_shake_env.cli import ArgumentParser, add_json_option, write_json
from nico_shake_env.commands import DEFAULT_ANGLES_DEG, DEFAULT_FREQUENCIES_HZ  # noqa: E402

GOAL = 20.0
STAGES = ("physics", "synthesis", "ears_and_room", "noise")
GRID = tuple(itertools.product(DEFAULT_ANGLES_DEG, DEFAULT_FREQUENCIES_HZ))


def speed(repeats: int = 1, seed: int = 0) -> dict:
    backend = SimBackend(seed=seed)
    cpu = {k: 0.0 for k in STAGES + ("handover",)}
    wall_total = 0.0
    audio_s = 0.0
    per_move = {g: [0.0, 0.0] for g in GRID}  # CPU s, audio s
    per_material = {}
    for material in MATERIALS:
        capsule = next(c for c in CAPSULES if c.material == material and c.id.endswith("-2"))
        backend.load(capsule)  # compiles the scene: not timed
        m_cpu = m_audio = 0.0
        for _ in range(repeats):
            for angle, freq in GRID:
                rec = backend.shake(ShakeCommand(angle, freq, 1))
                seconds = len(rec.audio) / rec.sample_rate
                shake_cpu = sum(backend.cpu_timings[k] for k in STAGES)
                for k in STAGES:
                    cpu[k] += backend.cpu_timings[k]
                wall_total += sum(backend.timings[k] for k in STAGES)
                per_move[(angle, freq)][0] += shake_cpu
                per_move[(angle, freq)][1] += seconds
                m_cpu += shake_cpu
                m_audio += seconds
                audio_s += seconds
            backend.load(capsule)  # the next episode's hand-over: timed
            cpu["handover"] += backend.load_timings["cpu"]
            wall_total += backend.load_timings["wall"]
            m_cpu += backend.load_timings["cpu"]
        per_material[material] = m_audio / m_cpu
    backend.close()
    total = sum(cpu.values())
    print("x real time per CPU core, one shake at each grid movement, one hand-over per 9 shakes")
    print(f"{'material':10s} {'x real time':>12s}")
    for material, factor in per_material.items():
        print(f"{material:10s} {factor:12.1f}")
    print(f"{'movement':14s} {'x real time':>12s}   (shake stages only, all materials)")
    for (angle, freq), (c, a) in per_move.items():
        print(f"{angle:4.0f} deg {freq:4.2f} Hz {a / c:12.1f}")
    print(f"overall: {audio_s / total:.1f}x real time per CPU core (goal >= {GOAL:.0f}x); "
          f"wall clock {audio_s / wall_total:.1f}x")
    print("CPU ms per 1 s of shake:")
    for k, v in cpu.items():
        print(f"  {k:14s} {1000 * v / audio_s:6.1f} ms ({100 * v / total:4.1f} %)")
    return {"realtime_factor": audio_s / total, "wall_realtime_factor": audio_s / wall_total,
            "ms_per_s": {k: 1000 * v / audio_s for k, v in cpu.items()},
            "per_material": per_material, "per_movement": {f"{a:g}deg_{f:g}Hz": s / c for (a, f), (c, s) in
                                                           per_move.items()}}


PHYSICS_STAGES = {"collision, broad phase": "COL_BROAD", "collision, narrow phase": "COL_NARROW",
                  "constraint solver": "CONSTRAINT", "kinematics, inertia, constraint making": None}


def physics_stages(seed: int = 0) -> dict[str, float]:
    """Microseconds per MuJoCo step by stage, over one shake of every capsule at every grid movement, stepped one
    ``mj_step`` at a time (the same steps ``mujoco.rollout`` takes)."""
    import time

    import mujoco

    from nico_shake_env.physics.scene import build_scene
    from nico_shake_env.physics.shaker import Shaker
    from nico_shake_env.physics.trajectory import plan_shakes

    timer = {k: int(getattr(mujoco.mjtTimer, f"mjTIMER_{v}")) for k, v in PHYSICS_STAGES.items() if v}
    step_t, pos_t = int(mujoco.mjtTimer.mjTIMER_STEP), int(mujoco.mjtTimer.mjTIMER_POSITION)
    spent = dict.fromkeys([*PHYSICS_STAGES, "step"], 0.0)
    contacts = steps = 0
    mujoco.set_mjcb_time(lambda: time.perf_counter() * 1e6)
    try:
        for i, capsule in enumerate(CAPSULES):
            scene = build_scene(capsule)
            shaker, rng = Shaker(scene), np.random.default_rng([seed, i])
            shaker.handover(rng)
            m, d = scene.model, shaker.data
            for angle, freq in GRID:
                plan = plan_shakes(ShakeCommand(angle, freq, 1), wrist_now_rad=shaker.wrist_rad, dt=m.opt.timestep,
                                   rng=rng)
                d.timer.duration[:] = 0  # mj_step adds to them
                for elbow, wrist in zip(plan.elbow, plan.wrist, strict=True):
                    d.ctrl[:] = (elbow, wrist)
                    mujoco.mj_step(m, d)
                    contacts += d.ncon
                steps += len(plan.elbow)
                for k, i in timer.items():
                    spent[k] += d.timer[i].duration
                spent["kinematics, inertia, constraint making"] += (d.timer[pos_t].duration
                                                                   - d.timer[timer["collision, broad phase"]].duration
                                                                   - d.timer[timer["collision, narrow phase"]].duration)
                spent["step"] += d.timer[step_t].duration
    finally:
        mujoco.set_mjcb_time(None)
    per_step = {k: v / steps for k, v in spent.items()}
    per_step["other (velocity, actuation, integration, sensors)"] = per_step["step"] - sum(
        per_step[k] for k in PHYSICS_STAGES)
    print(f"one MuJoCo step: {per_step['step']:.0f} us with {contacts / steps:.1f} contacts on average")
    for k, v in per_step.items():
        if k != "step":
            print(f"  {k:48s} {v:6.1f} us ({100 * v / per_step['step']:4.1f} %)")
    return per_step


def headroom(seed: int = 0) -> float:
    """Share of shakes with any sample at full scale, over every capsule at every grid movement."""
    backend = SimBackend(seed=seed)
    clipped = total = 0
    worst: dict[str, float] = {}
    for capsule in CAPSULES:
        backend.load(capsule)
        for angle, freq in GRID:
            peak = float(np.abs(backend.shake(ShakeCommand(angle, freq, 1)).audio).max())
            clipped += peak >= 1.0
            total += 1
            worst[capsule.id] = max(worst.get(capsule.id, 0.0), peak)
    backend.close()
    loudest = sorted(worst, key=worst.get, reverse=True)[:5]
    print(f"headroom: {clipped} of {total} shakes reach full scale ({100 * clipped / total:.1f} %, goal <= 1 %); "
          "loudest peaks " + ", ".join(f"{c} {20 * np.log10(worst[c]):+.1f} dBFS" for c in loudest))
    return clipped / total


def main(argv: list[str] | None = None) -> dict:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--physics-stages", action="store_true")
    parser.add_argument("--headroom", action="store_true")
    add_json_option(parser)
    args = parser.parse_args(argv)
    out = speed(args.repeats, args.seed)
    if args.physics_stages:
        out["physics_us_per_step"] = physics_stages(args.seed)
    if args.headroom:
        out["clipped_share"] = headroom(args.seed)
    write_json(out, args.json)
    return out


if __name__ == "__main__":
    main()
