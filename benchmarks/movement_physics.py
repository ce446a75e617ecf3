"""How each movement of the grid moves the contents: the physics behind what a movement lets the core hear.

For every movement: the capsule's peak speed at the ear, the angle between its path and its long axis (0: the
contents travel the capsule's length, 90: across its diameter). For every material (its three capsules, one
hand-over each, one shake at each movement, as after a hand-over): shell impacts per shake and their median
and 90th-percentile approach speed, the share of impacts that are grain on grain, and the mean friction power of
the grains on the wall (mW), which grains that cannot roll (``MaterialModel.slides``) are heard by as a scrape.

    python benchmarks/movement_physics.py [--seed 0] [--json OUT]
"""

from __future__ import annotations

import numpy as np

from nico_shake_env import CAPSULES, ShakeCommand
from nico_shake_env.audio.friction import friction_power
from nico_shake_env.capsules import MATERIALS
from nico_shake_env.cli import ArgumentParser, add_json_option, write_json
from nico_shake_env.commands import DEFAULT_ANGLES_DEG, DEFAULT_FREQUENCIES_HZ
from nico_shake_env.physics.impacts import extract_impacts
from nico_shake_env.physics.scene import build_scene
from nico_shake_env.physics.shaker import Shaker
from nico_shake_env.physics.trajectory import plan_shakes

MOVEMENTS = tuple(ShakeCommand(a, f, 1) for a in DEFAULT_ANGLES_DEG for f in DEFAULT_FREQUENCIES_HZ)


def path_figures(capsule_pos: np.ndarray, axis: np.ndarray, dt: float) -> tuple[float, float]:
    """(peak speed m/s, angle in degrees between the path's main direction and ``axis``) of positions (steps, 3)."""
    speed = np.linalg.norm(np.diff(capsule_pos, axis=0), axis=1) / dt
    centred = capsule_pos - capsule_pos.mean(axis=0)
    direction = np.linalg.svd(centred, full_matrices=False)[2][0]
    cos = abs(float(direction @ axis)) / float(np.linalg.norm(axis))
    return float(speed.max()), float(np.degrees(np.arccos(min(cos, 1.0))))


def measure(seed: int = 0) -> dict:
    """{"movements": {name: {"peak_speed_m_s", "path_to_axis_deg"}}, "materials": {material: {movement:
    {"shell_impacts", "median_speed_m_s", "p90_speed_m_s", "grain_on_grain", "friction_mw"}}}}, averaged over
    capsules."""
    paths: dict[str, list] = {c.movement: [] for c in MOVEMENTS}
    per: dict[str, dict[str, list]] = {m: {c.movement: [] for c in MOVEMENTS} for m in MATERIALS}
    for capsule in CAPSULES:
        scene = build_scene(capsule)
        dt = scene.model.opt.timestep
        for command in MOVEMENTS:
            shaker = Shaker(scene)
            rng = np.random.default_rng([seed, MATERIALS.index(capsule.material)])
            shaker.handover(rng)
            plan = plan_shakes(command, wrist_now_rad=shaker.wrist_rad, dt=dt, rng=rng)
            log = shaker.run(plan)
            axis = shaker.data.xmat[scene.capsule_body].reshape(3, 3)[:, 2]
            paths[command.movement].append(path_figures(log.capsule_pos[plan.preroll:], axis, dt))
            hits = extract_impacts(log, scene.contents.proxy_mass, start_step=plan.preroll)
            shell = hits.speed[hits.on_shell]
            power = friction_power(log, capsule.model.friction, start_step=plan.preroll)
            per[capsule.material][command.movement].append(
                (len(shell), *(np.percentile(shell, [50, 90]) if len(shell) else (np.nan, np.nan)),
                 float((~hits.on_shell).mean()) if len(hits) else np.nan, 1e3 * float(power.mean())))
    keys = ("shell_impacts", "median_speed_m_s", "p90_speed_m_s", "grain_on_grain", "friction_mw")
    return {
        "movements": {mv: dict(zip(("peak_speed_m_s", "path_to_axis_deg"), np.mean(v, axis=0).tolist(), strict=True))
                      for mv, v in paths.items()},
        "materials": {m: {mv: dict(zip(keys, np.nanmean(v, axis=0).tolist(), strict=True)) for mv, v in row.items()}
                      for m, row in per.items()},
    }


def main(argv: list[str] | None = None) -> dict:
    parser = ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    add_json_option(parser)
    args = parser.parse_args(argv)
    res = measure(args.seed)
    names = [c.movement for c in MOVEMENTS]
    print("movement        " + " ".join(f"{n:>12}" for n in names))
    print("peak speed m/s  " + " ".join(f"{res['movements'][n]['peak_speed_m_s']:12.2f}" for n in names))
    print("path to axis deg" + " ".join(f"{res['movements'][n]['path_to_axis_deg']:12.0f}" for n in names))
    for key, label in (("shell_impacts", "shell impacts per shake"), ("median_speed_m_s", "median impact speed m/s"),
                       ("grain_on_grain", "share of impacts grain on grain"),
                       ("friction_mw", "friction power on the wall, mW")):
        print(f"\n{label}")
        for m, row in res["materials"].items():
            print(f"{m:16s}" + " ".join(f"{row[n][key]:12.2f}" for n in names))
    write_json(res, args.json)
    return res


if __name__ == "__main__":
    main()
