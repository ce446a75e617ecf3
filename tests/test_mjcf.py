"""The MJCF assets, checked as mujoco_menagerie checks its models."""

import mujoco
import numpy as np
import pytest

from nico_shake_env import get_capsule
from nico_shake_env.physics.scene import SCENE_XML, build_scene


def _step_random(model: mujoco.MjModel, seconds: float, seed: int) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    rng = np.random.default_rng(seed)
    lo, hi = model.actuator_ctrlrange.T
    for _ in range(int(seconds / model.opt.timestep)):
        data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    return data


def test_scene_compiles_steps_and_names_nico_joints():
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    assert {model.joint(i).name for i in range(model.njnt)} == {"l_elbow_y", "l_wrist_z"}
    assert {model.actuator(i).name for i in range(model.nu)} == {"l_elbow_y", "l_wrist_z"}
    data = _step_random(model, 1.0, seed=0)
    assert all(w.number == 0 for w in data.warning)
    lo, hi = model.jnt_range[model.joint("l_elbow_y").id]
    assert lo - 0.05 <= data.qpos[0] <= hi + 0.05


@pytest.mark.parametrize("capsule_id", ["coins-3", "sand-1"])
def test_capsule_scene_steps_without_warnings(capsule_id):
    scene = build_scene(get_capsule(capsule_id))
    data = _step_random(scene.model, 1.0, seed=1)
    assert all(w.number == 0 for w in data.warning)
